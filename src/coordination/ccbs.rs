//! Continuous-time conflict-based search (CCBS; Andreychuk, Yakovlev, Surynek, Atzmon, Stern:
//! "Multi-agent pathfinding with continuous time", AIJ 2022): a fleet plan minimising the sum of
//! arrival times on the robots' roadmaps, every pair of discs kept `separation_margin` apart.
//!
//! The high level is a best-first search over a tree of constraint sets. A node holds one
//! earliest-arrival plan per robot honouring the robot's constraints (the low level is the
//! continuous-time SIPP of [`super::sipp`], with the constraints merged into its unsafe vertex
//! times and blocked edge departures). Each plan is cut into timed actions (a wait at a vertex or
//! a move along an edge); two robots conflict when two of their actions bring the discs closer
//! than the sum of radii plus the margin (exact closest approach of two linear motions). A node
//! with a conflict gets two children: in one, the first robot may not start its action during
//! the action's *unsafe interval* against the other's action as planned (a move: departures from
//! the same vertex along the same edge; a wait: presence at the vertex); in the other, the same
//! for the second robot. The unsafe intervals are computed in closed form from the roots of the
//! quadratic squared distance of the relative motion (see
//! [`super::safe_intervals::unsafe_departures_against`] and
//! [`super::safe_intervals::unsafe_times_against`]), widened by the planning slack so that a
//! child cannot reproduce the same conflict.
//!
//! Improvement used: conflicts are prioritised by cardinality (a conflict whose both children
//! cost more than the node is split first, then one where one child does, then the earliest).
//! Not used: disjoint splitting and a high-level heuristic (the open list is ordered by the sum
//! of arrival times, ties by fewer conflicts). The search stops at a time limit, an expansion
//! limit and the request deadline.
//!
//! Two ways of splitting ([`Splitting`]). Against the other robot's *action* (above, the
//! paper's) the sum of arrival times of the first conflict-free node is minimal; but where two
//! robots meet head-on in a one-lane passage each child only shifts one action by the overlap
//! with one action of the other (often about 0.1 s), the next action then conflicts, and the tree
//! grows exponentially before pulling into a pocket becomes the cheapest child. Against the
//! other robot's whole *plan*, a child forbids the action for as long as it would meet any part
//! of the other's plan (the connected unsafe times around its own), so one split moves a robot
//! out of the other's whole passage. That split may cut off the optimum, and all solutions where
//! the other robot's plan is not held (e.g. it parks for ever on the first robot's start), so it
//! runs second: the action split first for [`CcbsSettings::action_split_expansions`], then a
//! fresh tree split against plans, and when that one is exhausted the first tree resumes.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::rc::Rc;
use std::time::{Duration, Instant};

use super::motion::linear_closest_approach;
use super::prioritized::FleetMember;
use super::safe_intervals::{
    merge, unsafe_departures_against, unsafe_times_against, Interval, MovingDisc, ReservationIndex,
    PLANNING_SLACK,
};
use super::sipp::{
    distances_to, plan_earliest_arrival_constrained, Forbidden, SippFailure, SippQuery, TimedPlan,
};
use crate::deadline::{Deadline, NO_DEADLINE};
use crate::geometry::{distance, Point};
use crate::graph::SpatialGraph;

/// Conflicts whose two children are planned to judge their cardinality, per expansion.
const CARDINALITY_PROBES: usize = 4;
/// Costs (seconds) closer than this are equal.
const COST_TOLERANCE: f64 = 1e-9;
/// Two discs closer than the required distance by less than this (metres) do not conflict:
/// rounding, not a collision; the children's constraints keep [`PLANNING_SLACK`] more.
const CONFLICT_TOLERANCE: f64 = 1e-9;
/// Unsafe intervals against consecutive actions closer than this (seconds) are joined when
/// splitting against plans; each is widened by it.
const JOIN_TOLERANCE: f64 = 1e-6;

/// Limits and tolerances of one CCBS run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CcbsSettings {
    /// Extra gap required between two discs beyond the sum of their radii, metres.
    pub separation_margin: f64,
    /// Wall-clock budget of the whole search.
    pub time_limit: Duration,
    /// Most high-level nodes expanded.
    pub max_expansions: usize,
    /// Bound on state expansions of each low-level (SIPP) search.
    pub sipp_max_expansions: usize,
    /// High-level expansions split against actions before a tree split against plans is tried,
    /// or half of `time_limit` if that comes first (see the module documentation).
    pub action_split_expansions: usize,
}

/// High-level expansions split against actions before splitting against plans, by default. On
/// the narrow-corridor family of `tests/ccbs.rs` the action split solved 8 of 20 members, none
/// after 1,301 expansions; splitting against plans solved all 20 in at most 94.
pub const ACTION_SPLIT_EXPANSIONS: usize = 1_000;

/// How a CCBS node's conflict is split into two constraints (see the module documentation).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Splitting {
    /// Each child's constraint is the unsafe interval against the other robot's conflicting
    /// action: the first conflict-free node has the least sum of arrival times.
    #[default]
    AgainstActions,
    /// Each child's constraint is the unsafe interval against the other robot's whole plan:
    /// conflict-free, but its sum of arrival times is not proven least.
    AgainstPlans,
}

/// What a CCBS run did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CcbsStats {
    /// High-level nodes expanded.
    pub expansions: usize,
    /// High-level nodes generated (including the root).
    pub generated: usize,
    /// Low-level SIPP searches run.
    pub low_level_searches: usize,
    /// Wall-clock time of the run.
    pub elapsed: Duration,
    /// The splitting of the tree that found the plan (or was searched last).
    pub splitting: Splitting,
}

/// Why CCBS did not place a robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum CcbsError {
    #[error("no route for this robot even with only the robots that stand still in the way: {0}")]
    Unplannable(SippFailure),
    #[error("continuous-time conflict-based search found no conflict-free fleet plan within its time limit of {limit_ms} ms")]
    TimeLimit { limit_ms: u128 },
    #[error("continuous-time conflict-based search found no conflict-free fleet plan within {0} high-level expansions")]
    ExpansionLimit(usize),
    #[error("the planning deadline expired")]
    DeadlineExceeded,
    #[error("continuous-time conflict-based search tried every way of resolving the conflicts: no conflict-free fleet plan exists on these roadmaps")]
    Exhausted,
}

/// The result of [`plan_ccbs`].
#[derive(Debug, Clone, PartialEq)]
pub struct CcbsOutcome {
    /// Per member: its plan, or `None` when it was not placed (see `failures`).
    pub plans: Vec<Option<TimedPlan>>,
    /// Members not placed and why. When the search itself fails every member is listed.
    pub failures: Vec<(usize, CcbsError)>,
    pub stats: CcbsStats,
}

/// A constraint on one robot: a time interval in which it may not start a move or be at a vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Constraint {
    /// No presence at `vertex` during `interval` (seconds).
    Vertex { vertex: usize, interval: Interval },
    /// No departure from `from` along the edge to `to` during `interval` (seconds).
    Move {
        from: usize,
        to: usize,
        interval: Interval,
    },
}

/// One timed action of a plan: a wait (`from == to`, `p0 == p1`) or a move from `p0` at `t0`
/// to `p1` at `t1` (seconds, metres). The last wait of a plan lasts for ever (`t1` = ∞).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Action {
    pub from: usize,
    pub to: usize,
    pub wait: bool,
    pub t0: f64,
    pub t1: f64,
    pub p0: Point,
    pub p1: Point,
}

impl Action {
    /// Position at `t` (clamped to the action's interval), metres.
    fn position(&self, t: f64) -> Point {
        if self.wait || self.t1 <= self.t0 || !self.t1.is_finite() {
            return if t >= self.t1 { self.p1 } else { self.p0 };
        }
        let fraction = ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0);
        self.p0 + (self.p1 - self.p0) * fraction
    }
}

/// The actions of `plan` on `roadmap`, in time order: a wait at the start from t = 0 until the
/// first time stamp (when later), then per step of the motion a wait (same point, time passes)
/// or a move to the next visited vertex, and a wait at the goal for ever.
pub fn actions(plan: &TimedPlan, roadmap: &dyn SpatialGraph) -> Vec<Action> {
    let points = plan.motion.points();
    let mut vertex = plan.vertices.first().copied().unwrap_or(0);
    let mut step = 0;
    let mut list = Vec::with_capacity(points.len() + 2);
    let wait = |vertex: usize, t0: f64, t1: f64, point: Point| Action {
        from: vertex,
        to: vertex,
        wait: true,
        t0,
        t1,
        p0: point,
        p1: point,
    };
    if let Some(first) = points.first().filter(|first| first.t > 0.0) {
        list.push(wait(vertex, 0.0, first.t, first.point));
    }
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if a.point == b.point && b.t > a.t {
            list.push(wait(vertex, a.t, b.t, a.point));
            continue;
        }
        let next = plan.vertices.get(step + 1).copied().unwrap_or(vertex);
        let next = if roadmap.point(next) == b.point {
            next
        } else {
            vertex
        };
        list.push(Action {
            from: vertex,
            to: next,
            wait: false,
            t0: a.t,
            t1: b.t,
            p0: a.point,
            p1: b.point,
        });
        vertex = next;
        step += 1;
    }
    if let Some(last) = points.last() {
        list.push(wait(vertex, last.t, f64::INFINITY, last.point));
    }
    list
}

/// The closest approach of two actions over their common time window when the centres come
/// closer than `reach` metres there: the time (seconds) and the distance (metres).
pub fn action_conflict(a: &Action, b: &Action, reach: f64) -> Option<(f64, f64)> {
    let start = a.t0.max(b.t0);
    let end = a.t1.min(b.t1);
    if start > end {
        return None;
    }
    let (t, gap) = if end.is_finite() {
        let approach = linear_closest_approach(
            a.position(start),
            a.position(end),
            b.position(start),
            b.position(end),
            start,
            end,
        );
        (approach.t, approach.distance)
    } else {
        (start, distance(a.position(start), b.position(start)))
    };
    (gap < reach - CONFLICT_TOLERANCE).then_some((t, gap))
}

/// The constraint that keeps `action` (of a robot) out of conflict with `other` (another robot's
/// action, as planned): the closed-form unsafe interval for `reach` metres (radii, margin and
/// planning slack), always containing the action's own start (a move) or the conflict time `t`
/// (a wait), so that the constrained robot cannot repeat the conflict.
pub fn constraint_against(action: &Action, other: &Action, reach: f64, t: f64) -> Constraint {
    let (o0, o1) = (other.position(other.t0), other.p1);
    if action.wait {
        let computed = unsafe_times_against(action.p0, o0, o1, other.t0, other.t1, reach);
        let at = t.clamp(action.t0, action.t1);
        Constraint::Vertex {
            vertex: action.from,
            interval: containing(computed, at),
        }
    } else {
        let duration = action.t1 - action.t0;
        let computed =
            unsafe_departures_against(action.p0, action.p1, duration, o0, o1, other.t0, other.t1, reach);
        Constraint::Move {
            from: action.from,
            to: action.to,
            interval: containing(computed, action.t0),
        }
    }
}

/// [`constraint_against`] over `others`, the other robot's whole plan: the connected part,
/// around the action's own start (a move) or `t` (a wait), of the times at which the action
/// would come within `reach` of any of them. Unsafe intervals of consecutive actions of the
/// other robot that touch within [`JOIN_TOLERANCE`] are one.
pub fn constraint_against_plan(action: &Action, others: &[Action], reach: f64, t: f64) -> Constraint {
    let at = if action.wait {
        t.clamp(action.t0, action.t1)
    } else {
        action.t0
    };
    let mut unsafe_times: Vec<Interval> = others
        .iter()
        .filter_map(|other| {
            let (o0, o1) = (other.position(other.t0), other.p1);
            if action.wait {
                unsafe_times_against(action.p0, o0, o1, other.t0, other.t1, reach)
            } else {
                let duration = action.t1 - action.t0;
                unsafe_departures_against(action.p0, action.p1, duration, o0, o1, other.t0, other.t1, reach)
            }
        })
        .map(|interval| Interval {
            start: interval.start - JOIN_TOLERANCE,
            end: interval.end + JOIN_TOLERANCE,
        })
        .collect();
    unsafe_times.push(Interval { start: at, end: at });
    let interval = merge(unsafe_times)
        .into_iter()
        .find(|interval| interval.start <= at && at <= interval.end)
        .unwrap_or(Interval { start: at, end: at });
    if action.wait {
        Constraint::Vertex {
            vertex: action.from,
            interval,
        }
    } else {
        Constraint::Move {
            from: action.from,
            to: action.to,
            interval,
        }
    }
}

/// `interval` (or the single instant) grown to contain `t`.
fn containing(interval: Option<Interval>, t: f64) -> Interval {
    match interval {
        Some(interval) => Interval {
            start: interval.start.min(t),
            end: interval.end.max(t),
        },
        None => Interval { start: t, end: t },
    }
}

/// A conflict between the actions of two robots.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Conflict {
    robots: (usize, usize),
    actions: (Action, Action),
    /// Time of closest approach, seconds.
    t: f64,
}

/// Constraints of a node: a persistent list shared with its ancestors.
#[derive(Debug)]
struct ConstraintLink {
    robot: usize,
    constraint: Constraint,
    parent: Option<Rc<ConstraintLink>>,
}

/// A high-level node.
#[derive(Debug, Clone)]
struct Node {
    constraints: Option<Rc<ConstraintLink>>,
    plans: Vec<Option<Rc<TimedPlan>>>,
    /// Sum of arrival times of the placed robots, seconds.
    cost: f64,
    conflicts: Vec<Conflict>,
}

/// Open-list entry: lowest cost first, then fewest conflicts, then the newest node.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    cost: f64,
    conflicts: usize,
    node: usize,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        let cost = if (self.cost - other.cost).abs() <= COST_TOLERANCE {
            Ordering::Equal
        } else {
            other.cost.total_cmp(&self.cost)
        };
        cost.then_with(|| other.conflicts.cmp(&self.conflicts))
            .then_with(|| self.node.cmp(&other.node))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The fleet, the fixed obstacles to everyone, and the shared work of one run.
struct Search<'m, 'a> {
    members: &'m [FleetMember<'a>],
    settings: &'m CcbsSettings,
    parked: Vec<MovingDisc>,
    index: ReservationIndex,
    to_goal: Vec<Vec<f64>>,
    /// The request deadline capped by the time limit.
    limit: Deadline,
    stats: CcbsStats,
}

/// Why a low-level search did not return a plan.
enum Replan {
    /// No plan honours the constraints: the child is dropped.
    Infeasible(SippFailure),
    /// The time limit or the deadline expired: the run stops.
    Stopped,
}

impl Search<'_, '_> {
    /// Required centre distance of robots `i` and `j`, metres (no slack).
    fn required(&self, i: usize, j: usize) -> f64 {
        self.members[i].radius + self.members[j].radius + self.settings.separation_margin
    }

    /// Earliest-arrival plan of `robot` honouring its `constraints`.
    fn plan(&mut self, robot: usize, constraints: Option<&Rc<ConstraintLink>>) -> Result<TimedPlan, Replan> {
        let member = &self.members[robot];
        let mut forbidden = Forbidden::default();
        let mut link = constraints;
        while let Some(current) = link {
            if current.robot == robot {
                match current.constraint {
                    Constraint::Vertex { vertex, interval } => {
                        forbidden.vertices.entry(vertex).or_default().push(interval)
                    }
                    Constraint::Move { from, to, interval } => {
                        forbidden.departures.entry((from, to)).or_default().push(interval)
                    }
                }
            }
            link = current.parent.as_ref();
        }
        self.stats.low_level_searches += 1;
        let query = SippQuery {
            roadmap: member.roadmap,
            start: member.start,
            goal: member.goal,
            radius: member.radius,
            speed: member.speed,
            departure: member.departure,
            goal_hold: f64::INFINITY,
            margin: self.settings.separation_margin,
            max_expansions: self.settings.sipp_max_expansions,
            heuristic_weight: 1.0,
            deadline: &self.limit,
        };
        match plan_earliest_arrival_constrained(&query, &self.index, &self.to_goal[robot], &forbidden) {
            Ok(plan) => Ok(plan),
            Err(SippFailure::DeadlineExceeded) => Err(Replan::Stopped),
            Err(failure) => Err(Replan::Infeasible(failure)),
        }
    }

    /// The earliest conflict of every pair of placed robots, earliest first.
    fn conflicts(&self, plans: &[Option<Rc<TimedPlan>>]) -> Vec<Conflict> {
        let timed: Vec<Option<Vec<Action>>> = plans
            .iter()
            .zip(self.members)
            .map(|(plan, member)| plan.as_ref().map(|plan| actions(plan, member.roadmap)))
            .collect();
        let mut found = Vec::new();
        for i in 0..timed.len() {
            for j in (i + 1)..timed.len() {
                let (Some(first), Some(second)) = (&timed[i], &timed[j]) else {
                    continue;
                };
                if let Some(conflict) = first_conflict(first, second, self.required(i, j)) {
                    let (t, a, b) = conflict;
                    found.push(Conflict {
                        robots: (i, j),
                        actions: (a, b),
                        t,
                    });
                }
            }
        }
        found.sort_by(|a, b| a.t.total_cmp(&b.t));
        found
    }
}

/// The first conflict (time of closest approach and the two actions) between two robots' action
/// lists, sweeping their common time windows in order.
fn first_conflict(first: &[Action], second: &[Action], reach: f64) -> Option<(f64, Action, Action)> {
    let (mut x, mut y) = (0, 0);
    while let (Some(a), Some(b)) = (first.get(x), second.get(y)) {
        if let Some((t, _)) = action_conflict(a, b, reach) {
            return Some((t, *a, *b));
        }
        if a.t1 <= b.t1 {
            x += 1;
        } else {
            y += 1;
        }
    }
    None
}

fn sum_of_arrivals(plans: &[Option<Rc<TimedPlan>>]) -> f64 {
    plans.iter().flatten().map(|plan| plan.arrival_time).sum()
}

/// Plans `members` with CCBS around `parked` bodies that stand still all along, within
/// `settings.time_limit` and `deadline` (the request's). A member without a route even among the
/// parked bodies alone is reported ([`CcbsError::Unplannable`]) and stays parked at its start,
/// where the others avoid it. When the search fails, every other member is reported with the
/// reason and no plans are returned.
pub fn plan_ccbs(
    members: &[FleetMember<'_>],
    parked: &[MovingDisc],
    settings: &CcbsSettings,
    deadline: &Deadline,
) -> CcbsOutcome {
    let started = Instant::now();
    let largest = members
        .iter()
        .map(|member| member.radius)
        .chain(parked.iter().map(|disc| disc.radius))
        .fold(0.0, f64::max);
    let reach = 2.0 * largest + settings.separation_margin;
    let mut search = Search {
        members,
        settings,
        parked: parked.to_vec(),
        index: ReservationIndex::with_reach(reach),
        to_goal: members
            .iter()
            .map(|member| distances_to(member.roadmap, member.goal))
            .collect(),
        limit: deadline.capped(settings.time_limit),
        stats: CcbsStats::default(),
    };
    for disc in parked {
        search.index.push(disc);
    }
    let stopped = || {
        if deadline.is_expired() {
            CcbsError::DeadlineExceeded
        } else {
            CcbsError::TimeLimit {
                limit_ms: settings.time_limit.as_millis(),
            }
        }
    };
    let mut outcome = run(&mut search, stopped);
    outcome.stats = CcbsStats {
        elapsed: started.elapsed(),
        ..search.stats
    };
    outcome
}

/// The root (with unplannable members parked) and the best-first high level.
fn run(search: &mut Search<'_, '_>, stopped: impl Fn() -> CcbsError) -> CcbsOutcome {
    let n = search.members.len();
    let mut unplannable: Vec<(usize, CcbsError)> = Vec::new();
    let fail_all = |unplannable: &[(usize, CcbsError)], error: CcbsError| {
        let mut failures = unplannable.to_vec();
        failures.extend(
            (0..n)
                .filter(|m| unplannable.iter().all(|&(u, _)| u != *m))
                .map(|m| (m, error)),
        );
        CcbsOutcome {
            plans: vec![None; n],
            failures,
            stats: CcbsStats::default(),
        }
    };
    let root_plans = 'root: loop {
        let mut plans: Vec<Option<Rc<TimedPlan>>> = vec![None; n];
        for (robot, plan) in plans.iter_mut().enumerate() {
            if unplannable.iter().any(|&(u, _)| u == robot) {
                continue;
            }
            match search.plan(robot, None) {
                Ok(planned) => *plan = Some(Rc::new(planned)),
                Err(Replan::Stopped) => return fail_all(&unplannable, stopped()),
                Err(Replan::Infeasible(failure)) => {
                    unplannable.push((robot, CcbsError::Unplannable(failure)));
                    let member = &search.members[robot];
                    let disc = MovingDisc::for_ever(
                        crate::coordination::Motion::parked(member.roadmap.point(member.start)),
                        member.radius,
                    );
                    search.index.push(&disc);
                    search.parked.push(disc);
                    continue 'root;
                }
            }
        }
        break plans;
    };
    let conflicts = search.conflicts(&root_plans);
    let root = Node {
        constraints: None,
        cost: sum_of_arrivals(&root_plans),
        plans: root_plans,
        conflicts,
    };
    search.stats.generated = 1;
    let max_expansions = search.settings.max_expansions;
    let first_budget = search.settings.action_split_expansions.min(max_expansions);
    let first_half = search.limit.capped(search.settings.time_limit / 2);
    let mut by_actions = Tree::new(root.clone(), Splitting::AgainstActions);
    let mut grown = by_actions.grow(search, first_budget, &first_half);
    if grown == Grown::Budget && search.stats.expansions < max_expansions {
        let mut by_plans = Tree::new(root, Splitting::AgainstPlans);
        search.stats.generated += 1;
        grown = by_plans.grow(search, max_expansions, &NO_DEADLINE);
        if grown == Grown::Exhausted {
            grown = by_actions.grow(search, max_expansions, &NO_DEADLINE);
        }
    }
    match grown {
        Grown::Solved(plans) => CcbsOutcome {
            plans,
            failures: unplannable,
            stats: CcbsStats::default(),
        },
        Grown::Stopped => fail_all(&unplannable, stopped()),
        Grown::Budget => fail_all(&unplannable, CcbsError::ExpansionLimit(search.stats.expansions)),
        Grown::Exhausted => fail_all(&unplannable, CcbsError::Exhausted),
    }
}

/// How growing a tree ended.
#[derive(Debug, PartialEq)]
enum Grown {
    /// A conflict-free node's plans.
    Solved(Vec<Option<TimedPlan>>),
    /// The open list ran empty.
    Exhausted,
    /// The run's expansions reached the budget; the tree can grow on.
    Budget,
    /// The time limit or the deadline expired.
    Stopped,
}

/// A best-first high-level search tree, resumable.
struct Tree {
    splitting: Splitting,
    nodes: Vec<Node>,
    open: BinaryHeap<Open>,
}

impl Tree {
    fn new(root: Node, splitting: Splitting) -> Self {
        let open = BinaryHeap::from([Open {
            cost: root.cost,
            conflicts: root.conflicts.len(),
            node: 0,
        }]);
        Tree {
            splitting,
            nodes: vec![root],
            open,
        }
    }

    /// Expands the cheapest open node until one is conflict-free, the open list is empty, the
    /// run's expansions (all trees) reach `budget` or `pause` expires (both [`Grown::Budget`]),
    /// or the run's limit expires.
    fn grow(&mut self, search: &mut Search<'_, '_>, budget: usize, pause: &Deadline) -> Grown {
        search.stats.splitting = self.splitting;
        while let Some(&entry) = self.open.peek() {
            if search.limit.is_expired() {
                return Grown::Stopped;
            }
            let node = &self.nodes[entry.node];
            if node.conflicts.is_empty() {
                let plans = node
                    .plans
                    .iter()
                    .map(|plan| plan.as_ref().map(|plan| TimedPlan::clone(plan)))
                    .collect();
                return Grown::Solved(plans);
            }
            if search.stats.expansions >= budget || pause.is_expired() {
                return Grown::Budget;
            }
            self.open.pop();
            search.stats.expansions += 1;
            let Ok(children) = split(search, node, self.splitting) else {
                return Grown::Stopped;
            };
            for child in children.into_iter().flatten() {
                search.stats.generated += 1;
                self.open.push(Open {
                    cost: child.cost,
                    conflicts: child.conflicts.len(),
                    node: self.nodes.len(),
                });
                self.nodes.push(child);
            }
        }
        Grown::Exhausted
    }
}

/// The two children of `node` for the conflict chosen by cardinality among its first
/// [`CARDINALITY_PROBES`] conflicts; a child without a plan is `None`. `Err` when the time limit
/// or deadline stopped a low-level search.
fn split(search: &mut Search<'_, '_>, node: &Node, splitting: Splitting) -> Result<[Option<Node>; 2], ()> {
    let mut best: Option<(usize, [Option<Node>; 2])> = None;
    for conflict in node.conflicts.iter().take(CARDINALITY_PROBES) {
        let children = [
            child(search, node, conflict, true, splitting)?,
            child(search, node, conflict, false, splitting)?,
        ];
        let raised = children
            .iter()
            .filter(|child| {
                child
                    .as_ref()
                    .is_none_or(|child| child.cost > node.cost + COST_TOLERANCE)
            })
            .count();
        if best.as_ref().is_none_or(|(best_raised, _)| raised > *best_raised) {
            best = Some((raised, children));
        }
        if raised == 2 {
            break;
        }
    }
    Ok(best.map_or([None, None], |(_, children)| children))
}

/// The child of `node` constraining the first (`first`) or second robot of `conflict`, split as
/// `splitting` says.
fn child(
    search: &mut Search<'_, '_>,
    node: &Node,
    conflict: &Conflict,
    first: bool,
    splitting: Splitting,
) -> Result<Option<Node>, ()> {
    let (robot, other) = if first {
        (conflict.robots.0, conflict.robots.1)
    } else {
        (conflict.robots.1, conflict.robots.0)
    };
    let (action, against) = if first {
        (conflict.actions.0, conflict.actions.1)
    } else {
        (conflict.actions.1, conflict.actions.0)
    };
    let reach = search.required(robot, other) + PLANNING_SLACK;
    let constraint = match (splitting, &node.plans[other]) {
        (Splitting::AgainstPlans, Some(plan)) => {
            let others = actions(plan, search.members[other].roadmap);
            constraint_against_plan(&action, &others, reach, conflict.t)
        }
        _ => constraint_against(&action, &against, reach, conflict.t),
    };
    let constraints = Some(Rc::new(ConstraintLink {
        robot,
        constraint,
        parent: node.constraints.clone(),
    }));
    let plan = match search.plan(robot, constraints.as_ref()) {
        Ok(plan) => plan,
        Err(Replan::Infeasible(_)) => return Ok(None),
        Err(Replan::Stopped) => return Err(()),
    };
    let mut plans = node.plans.clone();
    plans[robot] = Some(Rc::new(plan));
    let conflicts = search.conflicts(&plans);
    Ok(Some(Node {
        constraints,
        cost: sum_of_arrivals(&plans),
        plans,
        conflicts,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::{closest_approach, Motion, TimedPoint};
    use crate::geometry::p;
    use crate::graph::Roadmap;

    fn moving(t0: f64, t1: f64, from: Point, to: Point) -> Action {
        Action {
            from: 0,
            to: 1,
            wait: false,
            t0,
            t1,
            p0: from,
            p1: to,
        }
    }

    fn waiting(t0: f64, t1: f64, at: Point) -> Action {
        Action {
            from: 2,
            to: 2,
            wait: true,
            t0,
            t1,
            p0: at,
            p1: at,
        }
    }

    /// Does `action` shifted to start at `t0` (same duration) come within `reach` of `other`?
    /// Sampled every millisecond of their common window: the test's independent reference.
    fn sampled_conflict(action: &Action, t0: f64, other: &Action, reach: f64) -> bool {
        let shifted = Action {
            t0,
            t1: t0 + (action.t1 - action.t0),
            ..*action
        };
        let start = shifted.t0.max(other.t0);
        let end = shifted.t1.min(other.t1).min(start + 100.0);
        let mut t = start;
        while t <= end {
            if distance(shifted.position(t), other.position(t)) < reach {
                return true;
            }
            t += 1e-3;
        }
        false
    }

    /// Checks a move's unsafe departure interval against sampling: departures sampled inside
    /// conflict (away from the ends), departures outside (by more than the sampling error) do not.
    fn check_departures(action: Action, other: Action, reach: f64) {
        let Constraint::Move { interval, .. } = constraint_against(&action, &other, reach, action.t0) else {
            panic!("a move gives a move constraint");
        };
        let mut checked_inside = 0;
        let mut depart = 0.0;
        while depart < 30.0 {
            let conflicting = sampled_conflict(&action, depart, &other, reach);
            if depart > interval.start + 1e-2 && depart < interval.end - 1e-2 {
                assert!(conflicting, "departure {depart} inside {interval:?} is safe");
                checked_inside += 1;
            }
            if depart < interval.start - 1e-2 || depart > interval.end + 1e-2 {
                assert!(!conflicting, "departure {depart} outside {interval:?} conflicts");
            }
            depart += 0.01;
        }
        assert!(checked_inside > 10, "{interval:?}");
    }

    #[test]
    fn unsafe_departures_of_a_move_against_a_crossing_move_match_sampling() {
        // Along x from (0, 0) to (4, 0) in 4 s, against a robot crossing x = 2 upwards in 4 s;
        // as planned both reach (2, 0) at t = 7.
        let action = moving(5.0, 9.0, p(0.0, 0.0), p(4.0, 0.0));
        let other = moving(5.0, 9.0, p(2.0, -2.0), p(2.0, 2.0));
        check_departures(action, other, 0.75);
    }

    #[test]
    fn unsafe_departures_of_a_head_on_move_match_sampling() {
        let action = moving(0.0, 5.0, p(0.0, 0.0), p(5.0, 0.0));
        let other = moving(2.0, 7.0, p(5.0, 0.1), p(0.0, 0.1));
        check_departures(action, other, 0.65);
    }

    #[test]
    fn unsafe_departures_of_a_move_past_a_waiting_robot_match_sampling() {
        // As planned the mover passes 0.5 m from the waiting robot at t = 4.
        let action = moving(1.5, 6.5, p(0.0, 0.0), p(5.0, 0.0));
        let other = waiting(4.0, 8.0, p(2.5, 0.5));
        check_departures(action, other, 0.65);
    }

    #[test]
    fn unsafe_times_of_a_wait_next_to_a_passing_robot_match_sampling() {
        let action = waiting(0.0, 20.0, p(2.0, 0.5));
        let other = moving(3.0, 9.0, p(-1.0, 0.0), p(5.0, 0.0));
        let reach = 0.8;
        let Constraint::Vertex { vertex, interval } = constraint_against(&action, &other, reach, 6.0) else {
            panic!("a wait gives a vertex constraint");
        };
        assert_eq!(vertex, 2);
        let mut t = 0.0;
        while t < 20.0 {
            let close = distance(action.p0, other.position(t)) < reach && t >= other.t0 && t <= other.t1;
            if t > interval.start + 1e-3 && t < interval.end - 1e-3 {
                assert!(close, "t = {t} inside {interval:?} is safe");
            }
            if t < interval.start - 1e-3 || t > interval.end + 1e-3 {
                assert!(!close, "t = {t} outside {interval:?} is close");
            }
            t += 1e-3;
        }
        // |(x − 2, −0.5)| < 0.8 for |x − 2| < 0.6245: x from 1.3755 to 2.6245, i.e. t + 2.3755 .. t + 3.6245.
        assert!((interval.start - 5.3755).abs() < 1e-3, "{interval:?}");
        assert!((interval.end - 6.6245).abs() < 1e-3, "{interval:?}");
    }

    /// A corridor along y = 0 from x = 0 to x = 10 with a side pocket at (5, 2).
    fn corridor_with_pocket() -> Roadmap {
        let mut roadmap = Roadmap::new(vec![p(0.0, 0.0), p(5.0, 0.0), p(10.0, 0.0), p(5.0, 2.0)]);
        for (a, b) in [(0, 1), (1, 2), (1, 3)] {
            let weight = distance(roadmap.point(a), roadmap.point(b));
            roadmap.add_edge(a, b, weight);
        }
        roadmap
    }

    fn member(roadmap: &Roadmap, start: usize, goal: usize) -> FleetMember<'_> {
        FleetMember {
            id: "r",
            roadmap,
            start,
            goal,
            radius: 0.4,
            speed: 1.0,
            departure: 0.0,
        }
    }

    fn settings() -> CcbsSettings {
        CcbsSettings {
            separation_margin: 0.1,
            time_limit: Duration::from_secs(10),
            max_expansions: 10_000,
            sipp_max_expansions: 100_000,
            action_split_expansions: ACTION_SPLIT_EXPANSIONS,
        }
    }

    #[test]
    fn a_head_on_swap_is_solved_by_waiting_in_the_pocket() {
        let roadmap = corridor_with_pocket();
        let members = [member(&roadmap, 0, 2), member(&roadmap, 2, 0)];
        let outcome = plan_ccbs(&members, &[], &settings(), &NO_DEADLINE);
        assert!(outcome.failures.is_empty(), "{:?}", outcome.failures);
        let plans: Vec<&TimedPlan> = outcome.plans.iter().map(|p| p.as_ref().unwrap()).collect();
        let approach = closest_approach(&plans[0].motion, &plans[1].motion);
        assert!(approach.distance >= 0.9 - 1e-9, "{approach:?}");
        assert!(plans.iter().any(|plan| plan.vertices.contains(&3)));
        assert!(outcome.stats.expansions >= 1);
        // At least 10 s + 14 s (one robot detours 2 × 2 m into the pocket); the other then waits
        // less than the 2 s it takes the first to climb out of the way.
        let sum: f64 = plans.iter().map(|plan| plan.arrival_time).sum();
        assert!((24.0 - 1e-9..26.0).contains(&sum), "sum of arrivals {sum}");
    }

    #[test]
    fn unsafe_departures_against_a_whole_plan_match_sampling_and_cover_the_single_action() {
        // Head-on along y = 0: the other robot drives from (9, 0) to (1, 0) in two moves of 4 s,
        // then 3 m out of the way and stays there; the action (0 → 4 m, 4 s) as planned departs
        // at 2 s.
        let action = moving(2.0, 6.0, p(0.0, 0.0), p(4.0, 0.0));
        let others = [
            moving(0.0, 4.0, p(9.0, 0.0), p(5.0, 0.0)),
            moving(4.0, 8.0, p(5.0, 0.0), p(1.0, 0.0)),
            moving(8.0, 11.0, p(1.0, 0.0), p(1.0, -3.0)),
            waiting(11.0, f64::INFINITY, p(1.0, -3.0)),
        ];
        let reach = 0.65;
        let Constraint::Move { interval, .. } = constraint_against_plan(&action, &others, reach, 2.0) else {
            panic!("a move gives a move constraint");
        };
        let Constraint::Move { interval: single, .. } = constraint_against(&action, &others[0], reach, 2.0)
        else {
            panic!("a move gives a move constraint");
        };
        assert!(interval.start <= single.start && interval.end >= single.end);
        assert!(interval.end < 20.0, "{interval:?}");
        assert!(interval.end > single.end + 1.0, "{interval:?} against {single:?}");
        let conflicting = |depart: f64| {
            others
                .iter()
                .any(|other| sampled_conflict(&action, depart, other, reach))
        };
        let mut depart = interval.start - 3.0;
        let mut inside = 0;
        while depart < interval.end + 3.0 {
            if depart > interval.start + 1e-2 && depart < interval.end - 1e-2 {
                assert!(
                    conflicting(depart),
                    "departure {depart} inside {interval:?} is safe"
                );
                inside += 1;
            }
            if (depart - interval.start).abs() > 1e-2
                && (depart - interval.end).abs() > 1e-2
                && (depart < interval.start || depart > interval.end)
                && (depart - interval.start).abs() < 0.5
            {
                assert!(
                    !conflicting(depart),
                    "departure {depart} just outside {interval:?} conflicts"
                );
            }
            depart += 0.01;
        }
        assert!(inside > 100, "{interval:?}");
    }

    /// The corridor with a pocket, its ends reached from spurs 2 m to either side: starts and
    /// goals are off the other robot's way (0 → 4 below, 0 → 7 above the west end; 2 → 5 below,
    /// 2 → 6 above the east end).
    fn corridor_with_spurs() -> Roadmap {
        let mut roadmap = Roadmap::new(vec![
            p(0.0, 0.0),
            p(5.0, 0.0),
            p(10.0, 0.0),
            p(5.0, 2.0),
            p(0.0, -2.0),
            p(10.0, -2.0),
            p(10.0, 2.0),
            p(0.0, 2.0),
        ]);
        for (a, b) in [(0, 1), (1, 2), (1, 3), (0, 4), (2, 5), (2, 6), (0, 7)] {
            let weight = distance(roadmap.point(a), roadmap.point(b));
            roadmap.add_edge(a, b, weight);
        }
        roadmap
    }

    #[test]
    fn splitting_against_plans_alone_solves_a_swap_and_says_so() {
        let roadmap = corridor_with_spurs();
        let members = [member(&roadmap, 4, 5), member(&roadmap, 6, 7)];
        let mut sums = Vec::new();
        for (first_budget, expected) in [
            (ACTION_SPLIT_EXPANSIONS, Splitting::AgainstActions),
            (0, Splitting::AgainstPlans),
        ] {
            let settings = CcbsSettings {
                action_split_expansions: first_budget,
                ..settings()
            };
            let outcome = plan_ccbs(&members, &[], &settings, &NO_DEADLINE);
            assert!(outcome.failures.is_empty(), "{:?}", outcome.failures);
            assert_eq!(outcome.stats.splitting, expected);
            let plans: Vec<&TimedPlan> = outcome.plans.iter().map(|p| p.as_ref().unwrap()).collect();
            let approach = closest_approach(&plans[0].motion, &plans[1].motion);
            assert!(approach.distance >= 0.9 - 1e-9, "{approach:?}");
            assert_eq!(plans[0].vertices.last(), Some(&5));
            assert_eq!(plans[1].vertices.last(), Some(&7));
            sums.push(plans.iter().map(|plan| plan.arrival_time).sum::<f64>());
        }
        // Both at least the free-flow 2 × 14 s; the split against actions is the least.
        assert!(sums.iter().all(|&sum| sum > 28.0), "{sums:?}");
        assert!(sums[0] <= sums[1] + 1e-9, "{sums:?}");
    }

    #[test]
    fn the_tree_split_against_actions_resumes_when_the_one_against_plans_runs_out() {
        // Robot 1 parks at the junction, on robot 0's way: against robot 1's plan (parked there
        // for ever) robot 0 can never pass, so the tree split against plans cuts off every plan.
        let roadmap = corridor_with_pocket();
        let members = [member(&roadmap, 0, 2), member(&roadmap, 2, 1)];
        let settings = CcbsSettings {
            action_split_expansions: 0,
            ..settings()
        };
        let outcome = plan_ccbs(&members, &[], &settings, &NO_DEADLINE);
        assert!(outcome.failures.is_empty(), "{:?}", outcome.failures);
        assert_eq!(outcome.stats.splitting, Splitting::AgainstActions);
        let plans: Vec<&TimedPlan> = outcome.plans.iter().map(|p| p.as_ref().unwrap()).collect();
        let approach = closest_approach(&plans[0].motion, &plans[1].motion);
        assert!(approach.distance >= 0.9 - 1e-9, "{approach:?}");
        assert_eq!(plans[0].vertices.last(), Some(&2));
        assert_eq!(plans[1].vertices.last(), Some(&1));
    }

    #[test]
    fn a_goal_blocked_for_ever_makes_the_robot_unplannable() {
        let roadmap = corridor_with_pocket();
        let parked = [MovingDisc::for_ever(Motion::parked(p(10.0, 0.0)), 0.4)];
        let members = [member(&roadmap, 0, 2)];
        let outcome = plan_ccbs(&members, &parked, &settings(), &NO_DEADLINE);
        assert_eq!(outcome.failures.len(), 1);
        assert!(matches!(outcome.failures[0].1, CcbsError::Unplannable(_)));
    }

    #[test]
    fn an_expired_deadline_is_reported() {
        let roadmap = corridor_with_pocket();
        let members = [member(&roadmap, 0, 2), member(&roadmap, 2, 0)];
        let expired = Deadline::within(Duration::ZERO);
        let outcome = plan_ccbs(&members, &[], &settings(), &expired);
        assert!(outcome
            .failures
            .iter()
            .all(|&(_, error)| error == CcbsError::DeadlineExceeded));
        assert_eq!(outcome.failures.len(), 2);
    }

    #[test]
    fn actions_cut_a_plan_into_waits_and_moves() {
        let roadmap = corridor_with_pocket();
        let plan = TimedPlan {
            motion: Motion::new(vec![
                TimedPoint {
                    t: 1.0,
                    point: p(0.0, 0.0),
                },
                TimedPoint {
                    t: 6.0,
                    point: p(5.0, 0.0),
                },
                TimedPoint {
                    t: 8.0,
                    point: p(5.0, 0.0),
                },
                TimedPoint {
                    t: 13.0,
                    point: p(10.0, 0.0),
                },
            ])
            .unwrap(),
            vertices: vec![0, 1, 2],
            arrival_time: 13.0,
            wait_time: 3.0,
            length: 10.0,
        };
        let list = actions(&plan, &roadmap);
        let kinds: Vec<(usize, usize, bool)> = list.iter().map(|a| (a.from, a.to, a.wait)).collect();
        assert_eq!(
            kinds,
            vec![
                (0, 0, true),
                (0, 1, false),
                (1, 1, true),
                (1, 2, false),
                (2, 2, true)
            ]
        );
        assert_eq!(list[4].t1, f64::INFINITY);
    }
}
