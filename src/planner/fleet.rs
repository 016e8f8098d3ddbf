//! The roadmap each robot of a fleet moves on, and sequential space-time reservations on them.
//!
//! MRPP robots move on the visibility graph of their configuration space with start and goal
//! attached (borrowed, not copied); CA and OCA robots on their reduced graph (every visible edge
//! evaluated), or on the visibility graph they fell back to. For reservations each roadmap gets
//! side-step vertices beside the robot's own path ([`with_side_steps`]): a roadmap of shortest
//! paths has no room to give way (in an open room it is the single start–goal edge), and a robot
//! that can pull over lets others pass instead of failing. The reservation planner ([`plan_fleet_among`]) minimises
//! each robot's arrival time on that roadmap, so a CA/OCA robot may leave its single-robot path
//! for another route of the same reduced graph when that one arrives earlier.

use std::sync::OnceLock;

use super::ccbs_lane::{ccbs_lane, Lane};
use super::central::{path_is_free, GOAL, START};
use super::side_steps::{path_vertices, with_side_steps, SideStepCache};
use super::{PreparedScenario, PreparedSpace, Route};
use crate::coordination::ccbs::{plan_ccbs, CcbsError, CcbsSettings, CcbsStats, ACTION_SPLIT_EXPANSIONS};
use crate::coordination::motion::Motion;
use crate::coordination::prioritized::{
    plan_fleet_among, FleetMember, FleetSettings, SequencePolicy, WiderRoadmap,
};
use crate::coordination::safe_intervals::{segment_distance, MovingDisc};
use crate::coordination::sipp::{SippFailure, TimedPlan};
use crate::deadline::Deadline;
use crate::error::PlanError;
use crate::geometry::{ConfigurationSpace, Point};
use crate::graph::{AttachedQuery, ExtendedGraph, Roadmap, SpatialGraph};
use crate::scenario::{Algorithm, Robot, Scenario, Sequence};

/// Where a robot's roadmap lives.
#[derive(Debug)]
pub enum RoadmapBase<'g> {
    /// A small graph of its own (a CA/OCA reduced graph).
    Owned(Roadmap),
    /// A shared visibility graph with the robot's start and goal attached.
    Attached(AttachedQuery<'g>),
}

/// A roadmap with the robot's start and goal vertices.
#[derive(Debug)]
pub struct RobotRoadmap<'g> {
    pub base: RoadmapBase<'g>,
    pub start: usize,
    pub goal: usize,
    /// A lower bound on edge cost per metre of edge length (1 for length weights, OCA's α on its
    /// reduced graph), for the A* heuristic.
    pub cost_per_metre: f64,
}

impl RobotRoadmap<'_> {
    pub fn graph(&self) -> &dyn SpatialGraph {
        match &self.base {
            RoadmapBase::Owned(roadmap) => roadmap,
            RoadmapBase::Attached(query) => query,
        }
    }
}

/// What coordination decided for one robot.
#[derive(Debug, Clone, PartialEq)]
pub enum Coordinated {
    /// The single-robot route, timed from the departure without waits.
    Independent,
    /// A coordinated timed plan on the robot's roadmap.
    Timed(TimedPlan),
    /// No conflict-free plan; the robot stays at its start. The reason, for the result.
    Failed(String),
}

/// Coordination of a whole fleet.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetRun {
    /// Per robot, in scenario order.
    pub robots: Vec<Coordinated>,
    /// Robot indices in planning order.
    pub sequence: Vec<usize>,
    pub restarts: usize,
    /// `ccbs`, or the CCBS fallback of reservations: what the conflict-based search did.
    pub ccbs: Option<CcbsStats>,
    /// Robots planned together by CCBS (0 when it did not run).
    pub ccbs_group_size: usize,
    /// Robot indices whose plan CCBS made.
    pub placed_by_ccbs: Vec<usize>,
    /// Robot indices whose waits had to be placed in the radius space: OCA robots for which CCBS
    /// found no plan with side steps and wait points in the safety space, so the safety distance
    /// was given up while coordinating (reported as `fallback`).
    pub safety_given_up: Vec<usize>,
}

impl FleetRun {
    /// Every robot on its own route, in input order.
    pub fn independent(robots: usize) -> Self {
        Self {
            robots: vec![Coordinated::Independent; robots],
            sequence: (0..robots).collect(),
            restarts: 0,
            ccbs: None,
            ccbs_group_size: 0,
            placed_by_ccbs: Vec::new(),
            safety_given_up: Vec::new(),
        }
    }
}

/// The planner's sequence policy for a scenario's `sequence` setting.
pub fn sequence_policy(sequence: Sequence) -> SequencePolicy {
    match sequence {
        Sequence::Lambda2 => SequencePolicy::Lambda2,
        Sequence::Given => SequencePolicy::Given,
        Sequence::LongestFirst => SequencePolicy::LongestFirst,
    }
}

/// The fleet planner's settings from the scenario's parameters.
pub fn fleet_settings(scenario: &Scenario) -> FleetSettings {
    let parameters = &scenario.parameters;
    FleetSettings {
        separation_margin: parameters.separation_margin,
        max_restarts: parameters.max_restarts as usize,
        sequence: sequence_policy(parameters.sequence_for(scenario.algorithm)),
        communication_range: parameters.communication_range,
        lambda2_step: parameters.lambda2_step,
        max_expansions: parameters.max_expansions as usize,
        goal_hold: f64::INFINITY,
    }
}

/// The roadmap robot `index` of a prepared scenario moves on; `None` when its route found no path
/// (the robot is unreachable).
pub fn robot_roadmap<'g>(
    scenario: &Scenario,
    prepared: &'g PreparedScenario,
    index: usize,
    route: &Route,
) -> Option<RobotRoadmap<'g>> {
    let waypoints = route.waypoints.as_ref()?;
    let robot = &scenario.robots[index];
    let spaces = &prepared.robots[index];
    if scenario.algorithm != Algorithm::Mrpp && !route.fallback {
        if let Some(reduced) = route
            .reduced_graph
            .as_ref()
            .filter(|reduced| reduced.path.is_some())
        {
            let cost_per_metre = match scenario.algorithm {
                Algorithm::Oca => scenario.parameters.alpha,
                Algorithm::Mrpp | Algorithm::Ca => 1.0,
            };
            return Some(RobotRoadmap {
                base: RoadmapBase::Owned(reduced.roadmap.clone()),
                start: START,
                goal: GOAL,
                cost_per_metre,
            });
        }
    }
    let space = spaces
        .safety
        .as_ref()
        .filter(|safety| route.fallback && path_is_free(safety.cspace(), waypoints))
        .unwrap_or(&spaces.robot);
    let graph = space.visibility_graph();
    let query = route
        .attachment
        .as_deref()
        .and_then(|attachment| graph.attach_again(attachment, robot.start, robot.goal))
        .or_else(|| graph.attach(space.cspace(), robot.start, robot.goal))?;
    Some(RobotRoadmap {
        start: query.start,
        goal: query.goal,
        base: RoadmapBase::Attached(query),
        cost_per_metre: 1.0,
    })
}

/// The roadmap a robot on a shared visibility graph is coordinated on first: its own route
/// (`path`, free segments) with side steps beside it ([`with_side_steps`]), as one small graph of
/// its own. Start is vertex 0, the goal the last vertex of the route. Searching this corridor
/// instead of the whole visibility graph keeps a fleet's space-time searches small; the whole
/// graph is searched only for the robots that find no conflict-free plan in their corridor.
pub fn corridor(
    path: &[Point],
    cspace: &ConfigurationSpace,
    spacing: f64,
    cache: Option<&SideStepCache>,
) -> RobotRoadmap<'static> {
    let mut route = Roadmap::new(path.to_vec());
    for (index, pair) in path.windows(2).enumerate() {
        route.add_edge(index, index + 1, crate::geometry::distance(pair[0], pair[1]));
    }
    let on_route = RobotRoadmap {
        base: RoadmapBase::Owned(route),
        start: 0,
        goal: path.len().saturating_sub(1),
        cost_per_metre: 1.0,
    };
    let extended = with_side_steps(on_route.graph(), on_route.start, path, cspace, spacing, cache);
    let mut flat = Roadmap::new((0..extended.vertex_count()).map(|v| extended.point(v)).collect());
    let mut neighbours = Vec::new();
    for vertex in 0..extended.vertex_count() {
        extended.neighbours_into(vertex, &mut neighbours);
        for &(next, weight) in &neighbours {
            if vertex < next {
                flat.add_edge(vertex, next, weight);
            }
        }
    }
    RobotRoadmap {
        base: RoadmapBase::Owned(flat),
        ..on_route
    }
}

/// The roadmaps one robot is coordinated on: `first` (with its start and goal) and, for a robot
/// on a shared visibility graph, the whole graph with side steps beside its route as `wider`.
/// The whole graph is glued together on first use: most robots find their plan in the corridor.
#[derive(Debug)]
pub struct CoordinationRoadmaps<'g> {
    corridor: Option<RobotRoadmap<'static>>,
    /// The graph the whole roadmap extends.
    graph: &'g dyn SpatialGraph,
    /// The corridor's route vertices on `graph`, in corridor numbering (empty without corridor).
    on_route: Vec<usize>,
    /// `graph` with the corridor's side steps; set at once when there is no corridor.
    whole: OnceLock<ExtendedGraph<'g>>,
    start: usize,
    goal: usize,
}

impl<'g> CoordinationRoadmaps<'g> {
    /// The roadmaps of a robot on `roadmap` with its route `path`, side steps `spacing` metres
    /// apart in `space`. On a shared visibility graph the side steps are placed once, in the
    /// corridor (from the space's [`SideStepCache`]), and laid over the whole graph at the
    /// route's vertices when it is first needed.
    pub fn new(roadmap: &'g RobotRoadmap<'_>, path: &[Point], space: &PreparedSpace, spacing: f64) -> Self {
        let cspace = space.cspace();
        let graph = roadmap.graph();
        let glued = match &roadmap.base {
            RoadmapBase::Attached(_) => path_vertices(graph, roadmap.start, path),
            RoadmapBase::Owned(_) => None,
        };
        let (corridor, on_route, whole) = match glued {
            Some(on_route) => (
                Some(corridor(path, cspace, spacing, Some(space.side_steps()))),
                on_route,
                OnceLock::new(),
            ),
            None => (
                None,
                Vec::new(),
                OnceLock::from(with_side_steps(graph, roadmap.start, path, cspace, spacing, None)),
            ),
        };
        Self {
            corridor,
            graph,
            on_route,
            whole,
            start: roadmap.start,
            goal: roadmap.goal,
        }
    }

    /// The whole roadmap: the corridor's side steps laid over the shared graph, made on first use.
    fn whole(&self) -> &ExtendedGraph<'g> {
        self.whole.get_or_init(|| {
            let mut whole = ExtendedGraph::new(self.graph);
            // Without a corridor `whole` was set in `new`.
            let Some(corridor) = &self.corridor else {
                return whole;
            };
            let lane = corridor.graph();
            let on_route = &self.on_route;
            let in_whole: Vec<usize> = (0..lane.vertex_count())
                .map(|vertex| match on_route.get(vertex) {
                    Some(&shared) => shared,
                    None => whole.add_vertex(lane.point(vertex)),
                })
                .collect();
            let mut neighbours = Vec::new();
            for vertex in 0..lane.vertex_count() {
                lane.neighbours_into(vertex, &mut neighbours);
                for &(next, weight) in &neighbours {
                    let both_on_route = vertex < on_route.len() && next < on_route.len();
                    if vertex < next && !both_on_route {
                        whole.add_edge(in_whole[vertex], in_whole[next], weight);
                    }
                }
            }
            whole
        })
    }

    /// The member planned first on its corridor (or its own small roadmap) and, where there is
    /// one, the wider roadmap it falls back to.
    pub fn member<'a>(&'a self, robot: &'a Robot) -> (FleetMember<'a>, Option<WiderRoadmap<'a>>) {
        let whole = |roadmap: &'a dyn SpatialGraph| WiderRoadmap {
            roadmap,
            start: self.start,
            goal: self.goal,
        };
        let (first, wider) = match &self.corridor {
            Some(corridor) => (
                WiderRoadmap {
                    roadmap: corridor.graph(),
                    start: corridor.start,
                    goal: corridor.goal,
                },
                Some(whole(self)),
            ),
            None => (whole(self.whole()), None),
        };
        let member = FleetMember {
            id: &robot.id,
            roadmap: first.roadmap,
            start: first.start,
            goal: first.goal,
            radius: robot.radius,
            speed: robot.speed,
            departure: robot.departure,
        };
        (member, wider)
    }
}

/// The whole roadmap ([`CoordinationRoadmaps::whole`]), so a robot's wider roadmap is glued only
/// when its corridor has no plan.
impl SpatialGraph for CoordinationRoadmaps<'_> {
    fn vertex_count(&self) -> usize {
        self.whole().vertex_count()
    }

    fn point(&self, vertex: usize) -> Point {
        self.whole().point(vertex)
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        self.whole().neighbours_into(vertex, out)
    }
}

/// Plans the fleet with sequential space-time reservations: robots with a roadmap are planned in
/// the scenario's sequence, each against those before it, first in their corridor and then, if
/// need be, on their whole roadmap ([`CoordinationRoadmaps`]); robots without one stand at their
/// starts throughout and are avoided.
pub fn reserve(
    scenario: &Scenario,
    prepared: &PreparedScenario,
    routes: &[Route],
    roadmaps: &[Option<RobotRoadmap<'_>>],
    deadline: &Deadline,
) -> Result<FleetRun, PlanError> {
    let largest_radius = scenario
        .robots
        .iter()
        .map(|robot| robot.radius)
        .fold(0.0, f64::max);
    let margin = scenario.parameters.separation_margin;
    let graphs: Vec<Option<CoordinationRoadmaps<'_>>> = roadmaps
        .iter()
        .zip(routes)
        .zip(scenario.robots.iter().zip(&prepared.robots))
        .map(|((roadmap, route), (robot, spaces))| {
            let roadmap = roadmap.as_ref()?;
            let path = route.waypoints.as_deref()?;
            let spacing = SIDE_STEP_SLACK * (robot.radius + largest_radius + margin);
            Some(CoordinationRoadmaps::new(
                roadmap,
                path,
                spaces.coordination_prepared(route),
                spacing,
            ))
        })
        .collect();
    let mut member_of = Vec::new();
    let mut members = Vec::new();
    let mut wider = Vec::new();
    let mut parked = Vec::new();
    for (index, (robot, graphs)) in scenario.robots.iter().zip(&graphs).enumerate() {
        match graphs {
            Some(graphs) => {
                let (member, fallback) = graphs.member(robot);
                member_of.push(index);
                members.push(member);
                wider.push(fallback);
            }
            None => parked.push(MovingDisc::for_ever(Motion::parked(robot.start), robot.radius)),
        }
    }
    let outcome = plan_fleet_among(
        &members,
        &wider,
        &parked,
        None,
        &fleet_settings(scenario),
        deadline,
    );
    if outcome
        .failures
        .iter()
        .any(|&(_, failure)| failure == SippFailure::DeadlineExceeded)
    {
        return Err(PlanError::DeadlineExceeded);
    }
    let mut outcome = outcome;
    let mut sequence: Vec<usize> = outcome.sequence.iter().map(|&member| member_of[member]).collect();
    let mut fallback = None;
    if !outcome.failures.is_empty() {
        let group = ccbs_group(scenario, routes, &member_of, &members, &outcome);
        let run = ccbs_fallback(
            scenario, prepared, routes, &member_of, &group, &outcome, &parked, deadline,
        )?;
        if let Some(placed) = &run.placed {
            for (&member, plan) in group.iter().zip(placed) {
                if outcome.plans[member].is_none() {
                    sequence.push(member_of[member]);
                }
                outcome.plans[member] = Some(plan.clone());
            }
            outcome.failures.clear();
        }
        fallback = Some((run, group));
    }
    let mut robots = vec![Coordinated::Independent; scenario.robots.len()];
    for (member, plan) in outcome.plans.into_iter().enumerate() {
        if let Some(plan) = plan {
            robots[member_of[member]] = Coordinated::Timed(plan);
        }
    }
    for (member, failure) in outcome.failures {
        robots[member_of[member]] = Coordinated::Failed(failure_reason(failure));
    }
    let placed_by_ccbs = match &fallback {
        Some((run, group)) if run.placed.is_some() => group.iter().map(|&member| member_of[member]).collect(),
        _ => Vec::new(),
    };
    Ok(FleetRun {
        robots,
        sequence,
        restarts: outcome.restarts,
        ccbs: fallback.as_ref().map(|(run, _)| run.stats),
        ccbs_group_size: fallback.as_ref().map_or(0, |(_, group)| group.len()),
        safety_given_up: fallback
            .as_ref()
            .map_or_else(Vec::new, |(run, _)| run.safety_given_up.clone()),
        placed_by_ccbs,
    })
}

/// The members CCBS plans together when prioritized planning failed some: the failed ones and
/// every planned member whose path comes within separation distance (both radii and the margin)
/// of a failed member's route, in member order.
fn ccbs_group(
    scenario: &Scenario,
    routes: &[Route],
    member_of: &[usize],
    members: &[FleetMember<'_>],
    outcome: &crate::coordination::prioritized::FleetOutcome,
) -> Vec<usize> {
    let margin = scenario.parameters.separation_margin;
    let route_of = |member: usize| routes[member_of[member]].waypoints.as_deref().unwrap_or(&[]);
    let failed: Vec<usize> = outcome.failures.iter().map(|&(member, _)| member).collect();
    (0..members.len())
        .filter(|member| {
            if failed.contains(member) {
                return true;
            }
            let Some(plan) = &outcome.plans[*member] else {
                return false;
            };
            let path: Vec<Point> = plan.motion.points().iter().map(|p| p.point).collect();
            failed.iter().any(|&other| {
                let reach = members[*member].radius + members[other].radius + margin;
                polyline_distance(&path, route_of(other)) < reach
            })
        })
        .collect()
}

/// Smallest distance between two polylines, metres (∞ when one is empty).
fn polyline_distance(a: &[Point], b: &[Point]) -> f64 {
    let segments = |line: &[Point]| -> Vec<(Point, Point)> {
        match line {
            [] => Vec::new(),
            [only] => vec![(*only, *only)],
            _ => line.windows(2).map(|pair| (pair[0], pair[1])).collect(),
        }
    };
    let (a, b) = (segments(a), segments(b));
    a.iter()
        .flat_map(|&(p, q)| b.iter().map(move |&(r, s)| segment_distance(p, q, r, s)))
        .fold(f64::INFINITY, f64::min)
}

/// What the CCBS fallback of reservations did: the group's plans (in group order) when it placed
/// them all, and its statistics.
struct Fallback {
    placed: Option<Vec<TimedPlan>>,
    stats: CcbsStats,
    /// Robot indices placed on lanes in their radius space (see [`FleetRun::safety_given_up`]).
    safety_given_up: Vec<usize>,
}

/// CCBS for `group` (member indices) on their lanes, holding the plans of the other planned
/// members and the `parked` bodies fixed; within `ccbs_time_limit_ms` and the deadline.
#[allow(clippy::too_many_arguments)]
fn ccbs_fallback(
    scenario: &Scenario,
    prepared: &PreparedScenario,
    routes: &[Route],
    member_of: &[usize],
    group: &[usize],
    outcome: &crate::coordination::prioritized::FleetOutcome,
    parked: &[MovingDisc],
    deadline: &Deadline,
) -> Result<Fallback, PlanError> {
    let parameters = &scenario.parameters;
    let margin = parameters.separation_margin;
    let largest_radius = scenario
        .robots
        .iter()
        .map(|robot| robot.radius)
        .fold(0.0, f64::max);
    let mut fixed = parked.to_vec();
    for (member, plan) in outcome.plans.iter().enumerate() {
        if let (Some(plan), false) = (plan, group.contains(&member)) {
            let radius = scenario.robots[member_of[member]].radius;
            fixed.push(MovingDisc::for_ever(plan.motion.clone(), radius));
        }
    }
    let indices: Vec<usize> = group.iter().map(|&member| member_of[member]).collect();
    let lanes_in = |keep_safety: bool| -> Vec<Lane> {
        indices
            .iter()
            .map(|&index| {
                let robot = &scenario.robots[index];
                let path = routes[index].waypoints.as_deref().unwrap_or(&[]);
                let spacing = SIDE_STEP_SLACK * (robot.radius + largest_radius + margin);
                ccbs_lane(path, lane_space(prepared, routes, index, keep_safety), spacing)
            })
            .collect()
    };
    let solve = |lanes: &[Lane]| {
        let members: Vec<FleetMember<'_>> = indices
            .iter()
            .zip(lanes)
            .map(|(&index, lane)| lane_member(&scenario.robots[index], lane))
            .collect();
        plan_ccbs(&members, &fixed, &ccbs_settings(scenario), deadline)
    };
    let (outcome, safety_given_up) = solve_keeping_safety(prepared, routes, &indices, lanes_in, solve)?;
    let placed = outcome
        .failures
        .is_empty()
        .then(|| outcome.plans.into_iter().collect::<Option<Vec<TimedPlan>>>())
        .flatten();
    Ok(Fallback {
        safety_given_up: if placed.is_some() {
            safety_given_up
        } else {
            Vec::new()
        },
        placed,
        stats: outcome.stats,
    })
}

/// The space robot `index`'s lane is built in: its coordination space
/// ([`super::RobotSpaces::coordination_space`]) when `keep_safety`, else its radius space.
fn lane_space<'p>(
    prepared: &'p PreparedScenario,
    routes: &[Route],
    index: usize,
    keep_safety: bool,
) -> &'p ConfigurationSpace {
    let spaces = &prepared.robots[index];
    if keep_safety {
        spaces.coordination_space(&routes[index])
    } else {
        spaces.robot.cspace()
    }
}

/// A CCBS member on its lane.
fn lane_member<'a>(robot: &'a Robot, lane: &'a Lane) -> FleetMember<'a> {
    FleetMember {
        id: &robot.id,
        roadmap: &lane.roadmap,
        start: lane.start,
        goal: lane.goal,
        radius: robot.radius,
        speed: robot.speed,
        departure: robot.departure,
    }
}

/// Runs `solve` on the lanes of `indices` built in their coordination spaces and, when that
/// fails and some lane kept an OCA safety distance, once more on lanes in the radius spaces
/// (a second `ccbs_time_limit_ms`, still within the request deadline). Returns the outcome used
/// and the robot indices whose safety distance was given up (empty unless the second run placed
/// every robot).
fn solve_keeping_safety(
    prepared: &PreparedScenario,
    routes: &[Route],
    indices: &[usize],
    lanes_in: impl Fn(bool) -> Vec<Lane>,
    solve: impl Fn(&[Lane]) -> crate::coordination::ccbs::CcbsOutcome,
) -> Result<(crate::coordination::ccbs::CcbsOutcome, Vec<usize>), PlanError> {
    let expired = |outcome: &crate::coordination::ccbs::CcbsOutcome| {
        outcome
            .failures
            .iter()
            .any(|&(_, failure)| failure == CcbsError::DeadlineExceeded)
    };
    let outcome = solve(&lanes_in(true));
    if expired(&outcome) {
        return Err(PlanError::DeadlineExceeded);
    }
    let kept_safety: Vec<usize> = indices
        .iter()
        .copied()
        .filter(|&index| {
            !std::ptr::eq(
                lane_space(prepared, routes, index, true),
                lane_space(prepared, routes, index, false),
            )
        })
        .collect();
    if outcome.failures.is_empty() || kept_safety.is_empty() {
        return Ok((outcome, Vec::new()));
    }
    let retried = solve(&lanes_in(false));
    if expired(&retried) {
        return Err(PlanError::DeadlineExceeded);
    }
    if retried.failures.is_empty() {
        Ok((retried, kept_safety))
    } else {
        Ok((outcome, Vec::new()))
    }
}

/// CCBS settings from the scenario's parameters.
fn ccbs_settings(scenario: &Scenario) -> CcbsSettings {
    let parameters = &scenario.parameters;
    CcbsSettings {
        separation_margin: parameters.separation_margin,
        time_limit: std::time::Duration::from_millis(u64::from(parameters.ccbs_time_limit_ms)),
        max_expansions: CCBS_MAX_EXPANSIONS,
        sipp_max_expansions: parameters.max_expansions as usize,
        action_split_expansions: ACTION_SPLIT_EXPANSIONS,
    }
}

/// Most high-level expansions of one CCBS run (the time limit usually stops it first).
pub const CCBS_MAX_EXPANSIONS: usize = 1_000_000;

/// Plans the fleet with continuous-time conflict-based search ([`plan_ccbs`]), minimising the
/// sum of arrival times: every robot with a roadmap on the lane of its route with side steps and
/// wait points ([`ccbs_lane`]); robots without one stand at their starts throughout and are
/// avoided. When the
/// search fails (time limit, expansion limit, no solution) every robot it planned is `failed`
/// with the reason; the request deadline gives [`PlanError::DeadlineExceeded`].
pub fn ccbs(
    scenario: &Scenario,
    prepared: &PreparedScenario,
    routes: &[Route],
    roadmaps: &[Option<RobotRoadmap<'_>>],
    deadline: &Deadline,
) -> Result<FleetRun, PlanError> {
    let largest_radius = scenario
        .robots
        .iter()
        .map(|robot| robot.radius)
        .fold(0.0, f64::max);
    let parameters = &scenario.parameters;
    let margin = parameters.separation_margin;
    let mut member_of = Vec::new();
    let mut parked = Vec::new();
    for (index, (robot, (roadmap, route))) in scenario
        .robots
        .iter()
        .zip(roadmaps.iter().zip(routes))
        .enumerate()
    {
        match (roadmap, route.waypoints.as_deref()) {
            (Some(_), Some(_)) => member_of.push(index),
            _ => parked.push(MovingDisc::for_ever(Motion::parked(robot.start), robot.radius)),
        }
    }
    let lanes_in = |keep_safety: bool| -> Vec<Lane> {
        member_of
            .iter()
            .map(|&index| {
                let robot = &scenario.robots[index];
                let path = routes[index].waypoints.as_deref().unwrap_or(&[]);
                let spacing = SIDE_STEP_SLACK * (robot.radius + largest_radius + margin);
                ccbs_lane(path, lane_space(prepared, routes, index, keep_safety), spacing)
            })
            .collect()
    };
    let solve = |lanes: &[Lane]| {
        let members: Vec<FleetMember<'_>> = member_of
            .iter()
            .zip(lanes)
            .map(|(&index, lane)| lane_member(&scenario.robots[index], lane))
            .collect();
        plan_ccbs(&members, &parked, &ccbs_settings(scenario), deadline)
    };
    let (outcome, safety_given_up) = solve_keeping_safety(prepared, routes, &member_of, lanes_in, solve)?;
    let mut robots = vec![Coordinated::Independent; scenario.robots.len()];
    for (member, plan) in outcome.plans.into_iter().enumerate() {
        if let Some(plan) = plan {
            robots[member_of[member]] = Coordinated::Timed(plan);
        }
    }
    for (member, failure) in outcome.failures {
        robots[member_of[member]] = Coordinated::Failed(format!("ccbs: {failure}"));
    }
    let placed_by_ccbs = robots
        .iter()
        .enumerate()
        .filter(|(_, robot)| matches!(robot, Coordinated::Timed(_)))
        .map(|(index, _)| index)
        .collect();
    Ok(FleetRun {
        robots,
        ccbs_group_size: member_of.len(),
        sequence: member_of,
        restarts: 0,
        ccbs: Some(outcome.stats),
        placed_by_ccbs,
        safety_given_up,
    })
}

/// Side steps sit this many times the separation distance (r_i + largest radius + margin) from
/// the path, so that a robot waiting there keeps clear of one passing on the path with slack.
pub(crate) const SIDE_STEP_SLACK: f64 = 1.1;

fn failure_reason(failure: SippFailure) -> String {
    format!("no plan keeps clear of the other robots' reservations, also after restarts: {failure}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::closest_approach;
    use crate::planner::{plan_robot_with, prepare, EdgeEvaluation, RequestSpaces};
    use crate::sample_maps::paper_scenario;

    /// Plans `scenario` with reservations; `drop` robots lose their roadmap first.
    fn reserved(scenario: &Scenario, drop: &[usize]) -> FleetRun {
        let prepared = prepare(scenario, &RequestSpaces::new()).unwrap();
        let routes: Vec<Route> = (0..scenario.robots.len())
            .map(|index| {
                plan_robot_with(
                    &scenario.robots[index],
                    scenario.algorithm,
                    &scenario.parameters,
                    &prepared.robots[index],
                    EdgeEvaluation::All,
                )
            })
            .collect();
        let roadmaps: Vec<Option<RobotRoadmap<'_>>> = routes
            .iter()
            .enumerate()
            .map(|(index, route)| {
                robot_roadmap(scenario, &prepared, index, route).filter(|_| !drop.contains(&index))
            })
            .collect();
        reserve(scenario, &prepared, &routes, &roadmaps, &Deadline::none()).unwrap()
    }

    /// Every robot's timed plan; panics naming `algorithm` when one was not planned in time.
    fn timed_plans(run: &FleetRun, algorithm: Algorithm) -> Vec<&TimedPlan> {
        run.robots
            .iter()
            .map(|robot| match robot {
                Coordinated::Timed(plan) => plan,
                other => panic!("{algorithm:?}: {other:?}"),
            })
            .collect()
    }

    #[test]
    fn every_algorithm_reserves_the_paper_fleet_without_conflicts() {
        for algorithm in Algorithm::ALL {
            let scenario = Scenario {
                algorithm,
                ..paper_scenario()
            };
            let run = reserved(&scenario, &[]);
            let mut sequence = run.sequence.clone();
            sequence.sort_unstable();
            assert_eq!(sequence, vec![0, 1, 2, 3, 4], "{algorithm:?}");
            let plans = timed_plans(&run, algorithm);
            let required = 0.2 + 0.2 + scenario.parameters.separation_margin;
            for i in 0..plans.len() {
                for j in (i + 1)..plans.len() {
                    let approach = closest_approach(&plans[i].motion, &plans[j].motion);
                    assert!(approach.distance >= required - 1e-6, "{algorithm:?} {i} {j}");
                }
            }
        }
    }

    #[test]
    fn two_robots_swap_places_in_an_empty_room_by_side_steps() {
        use crate::scenario::{Bounds, Parameters, Workspace};
        let robot = |id: &str, start: Point, goal: Point| Robot {
            id: id.to_owned(),
            start,
            goal,
            radius: 0.2,
            speed: 1.0,
            departure: 0.0,
        };
        for algorithm in Algorithm::ALL {
            let scenario = Scenario {
                workspace: Workspace {
                    bounds: Bounds {
                        min: Point::new(0.0, 0.0),
                        max: Point::new(10.0, 10.0),
                    },
                    obstacles: Vec::new(),
                }
                .into(),
                robots: vec![
                    robot("A", Point::new(1.0, 5.0), Point::new(9.0, 5.0)),
                    robot("B", Point::new(9.0, 5.0), Point::new(1.0, 5.0)),
                ],
                algorithm,
                parameters: Parameters::default(),
            };
            let run = reserved(&scenario, &[]);
            let plans = timed_plans(&run, algorithm);
            let approach = closest_approach(&plans[0].motion, &plans[1].motion);
            assert!(approach.distance >= 0.5 - 1e-6, "{algorithm:?}: {approach:?}");
            assert!(
                plans.iter().any(|plan| plan.length > 8.0 + 1e-6),
                "someone stepped aside"
            );
        }
    }

    #[test]
    fn a_robot_without_a_roadmap_is_avoided_where_it_stands() {
        let mut scenario = paper_scenario();
        scenario.algorithm = Algorithm::Mrpp;
        let run = reserved(&scenario, &[0]);
        assert_eq!(run.robots[0], Coordinated::Independent);
        let standing = Motion::parked(scenario.robots[0].start);
        for robot in &run.robots[1..] {
            let Coordinated::Timed(plan) = robot else {
                panic!("{robot:?}");
            };
            assert!(closest_approach(&plan.motion, &standing).distance >= 0.5 - 1e-6);
        }
    }
}
