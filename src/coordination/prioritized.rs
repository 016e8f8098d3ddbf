//! Prioritized planning: robots are planned one at a time, each with SIPP against the reserved
//! motions of those planned before it. A robot that cannot be planned is moved to the front and
//! planning restarts (bounded); robots that still fail are reported and stay parked at their
//! starts, where the others avoid them.
//!
//! Work shared between SIPP calls: each member's roadmap distances to its goal (the exact
//! heuristic) are computed once per [`plan_fleet`] call; under [`SequencePolicy::Lambda2`] a
//! candidate's plan is kept from one step to the next while it keeps clear of every newly
//! reserved motion (adding reservations cannot make an earliest arrival earlier, so the kept plan
//! still arrives as early as a new one would), and a candidate's λ2 score stops being evaluated
//! once it can no longer beat the best so far. A restart starts after the previous attempt's
//! picks that did not get in the failed robots' way, and the previous attempt's later plans are
//! kept the same way (see [`plan_in_order`]).

use std::cell::{Cell, OnceCell, RefCell};

use super::connectivity::{component_count, connectivity};
use super::detour::{path_is_clear, region_around, static_detour, ParkedDiscs};
use super::history::sample_times;
use super::motion::{closest_approach, Motion};
use super::safe_intervals::ReservationIndex;
use super::safe_intervals::{MovingDisc, ShiftedIndex, PLANNING_SLACK};
use super::separation::motion_box;
use super::sipp::{distances_to, plan_earliest_arrival_indexed, SippFailure, SippQuery, TimedPlan};
use crate::deadline::{Deadline, NO_DEADLINE};
use crate::geometry::polygon::Aabb;
use crate::geometry::{distance, Point};
use crate::graph::{AttachedQuery, QueryRoadmap, SpatialGraph};

/// What a fleet member takes from a robot: its name, disc radius and cruise speed. The scenario
/// document's [`crate::scenario::Robot`] is one.
pub trait RobotBody {
    fn id(&self) -> &str;
    /// Metres.
    fn radius(&self) -> f64;
    /// Metres per second.
    fn speed(&self) -> f64;
}

/// One robot of the fleet with the roadmap it moves on (vertices free for its radius): a
/// [`crate::graph::Roadmap`] (`&Roadmap` coerces) or a visibility graph with start and goal
/// attached ([`AttachedQuery`]).
#[derive(Debug, Clone, Copy)]
pub struct FleetMember<'a> {
    pub id: &'a str,
    pub roadmap: &'a dyn SpatialGraph,
    pub start: usize,
    pub goal: usize,
    /// Metres.
    pub radius: f64,
    /// Metres per second.
    pub speed: f64,
    /// Seconds.
    pub departure: f64,
}

impl<'a> FleetMember<'a> {
    /// A scenario robot departing at t = 0 on its visibility graph with start and goal attached.
    pub fn departing_now<R: RobotBody + ?Sized>(robot: &'a R, query: &'a QueryRoadmap) -> Self {
        Self::departing_now_on(robot, &query.roadmap, query.start, query.goal)
    }

    /// [`Self::departing_now`] on a visibility graph with start and goal attached without copying
    /// ([`crate::graph::VisibilityGraph::attach`]).
    pub fn departing_now_attached<R: RobotBody + ?Sized>(robot: &'a R, query: &'a AttachedQuery<'_>) -> Self {
        Self::departing_now_on(robot, query, query.start, query.goal)
    }

    fn departing_now_on<R: RobotBody + ?Sized>(
        robot: &'a R,
        roadmap: &'a dyn SpatialGraph,
        start: usize,
        goal: usize,
    ) -> Self {
        Self {
            id: robot.id(),
            roadmap,
            start,
            goal,
            radius: robot.radius(),
            speed: robot.speed(),
            departure: 0.0,
        }
    }
}

/// A larger roadmap for a member whose own roadmap (typically a corridor along its route) has no
/// conflict-free plan: it is planned again there. Start and goal are vertices of `roadmap`.
#[derive(Debug, Clone, Copy)]
pub struct WiderRoadmap<'a> {
    pub roadmap: &'a dyn SpatialGraph,
    pub start: usize,
    pub goal: usize,
}

/// Order in which robots are planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SequencePolicy {
    /// Input order.
    #[default]
    Given,
    /// Longest straight-line start–goal distance first.
    LongestFirst,
    /// Greedy: next the robot whose plan keeps the team's minimum λ2 highest (robots not yet
    /// planned held at their starts); ties by longer straight-line distance, then id. Only the
    /// first [`LAMBDA2_WINDOW`] remaining robots by that tie rule are scored at each step. The minimum
    /// is taken over the samples of [`crate::coordination::history::lambda2_history`] (every
    /// trajectory event and multiples of `lambda2_step`); robots that cannot be planned score −∞.
    Lambda2,
}

/// Settings of the fleet planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetSettings {
    /// Extra separation beyond the sum of radii, metres.
    pub separation_margin: f64,
    pub max_restarts: usize,
    pub sequence: SequencePolicy,
    /// Communication range for λ2, metres.
    pub communication_range: f64,
    /// λ2 sampling step, seconds.
    pub lambda2_step: f64,
    /// SIPP expansion bound per robot.
    pub max_expansions: usize,
    /// How long each robot must be able to stay at its goal after arriving, seconds:
    /// `f64::INFINITY` for a fleet plan (robots park there for good), a reservation's hold at the
    /// goal when one robot is fitted into a schedule. A planned robot is reserved at its goal
    /// for as long for the robots planned after it.
    pub goal_hold: f64,
}

impl FleetSettings {
    /// The reservation a planned robot makes for those planned after it: its motion, then its
    /// goal for [`Self::goal_hold`] seconds.
    fn planned(&self, motion: Motion, radius: f64) -> MovingDisc {
        MovingDisc {
            until: motion.end_time() + self.goal_hold,
            motion,
            radius,
        }
    }
}

/// Outcome of planning a fleet.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FleetOutcome {
    /// Plan per member index; `None` for robots that failed.
    pub plans: Vec<Option<TimedPlan>>,
    /// Members that could not be planned and why.
    pub failures: Vec<(usize, SippFailure)>,
    /// Member indices in the order they were planned in the final attempt.
    pub sequence: Vec<usize>,
    pub restarts: usize,
}

fn straight_line(member: &FleetMember<'_>) -> f64 {
    distance(
        member.roadmap.point(member.start),
        member.roadmap.point(member.goal),
    )
}

fn parked_at_start(member: &FleetMember<'_>) -> Motion {
    Motion::parked(member.roadmap.point(member.start))
}

/// The members and settings of one [`plan_fleet`] call with the per-member work shared by all
/// of its attempts.
struct FleetPlanner<'m, 'a> {
    members: &'m [FleetMember<'a>],
    settings: &'m FleetSettings,
    /// Bodies standing still all along that every member avoids.
    parked: &'m [MovingDisc],
    /// An index of exactly `parked`, kept by the caller.
    parked_index: Option<&'m ShiftedIndex>,
    /// When planning gives up.
    deadline: &'m Deadline,
    /// Per member, a wider roadmap to plan on when its own has no plan (empty: none for anyone).
    wider: &'m [Option<WiderRoadmap<'a>>],
    /// Roadmap distances to each member's goal, metres, computed on first use.
    to_goal: Vec<OnceCell<Vec<f64>>>,
    /// The same on each member's wider roadmap.
    wider_to_goal: Vec<OnceCell<Vec<f64>>>,
    /// Each member's last static detour on its wider roadmap ([`Self::plan_in_detour_region`]).
    detours: RefCell<Vec<Option<Vec<usize>>>>,
    /// Every member parked at its start, for the λ2 of teams whose members are not all planned.
    at_start: Vec<Motion>,
    /// Where λ2 scoring last found the team split, seconds (see [`team_min_lambda2`]).
    split_hint: Cell<Option<f64>>,
    /// Keep λ2 candidates' plans between steps while they stay conflict-free (off only to
    /// compare against replanning in tests).
    keep_candidate_plans: bool,
    /// Start an attempt after the previous one's picks that did not get in the failed robots'
    /// way ([`resume_point`]; off only to compare against starting over in tests).
    resume_attempts: bool,
}

impl<'m, 'a> FleetPlanner<'m, 'a> {
    fn new(members: &'m [FleetMember<'a>], settings: &'m FleetSettings) -> Self {
        Self {
            members,
            settings,
            parked: &[],
            parked_index: None,
            deadline: &NO_DEADLINE,
            wider: &[],
            to_goal: members.iter().map(|_| OnceCell::new()).collect(),
            wider_to_goal: members.iter().map(|_| OnceCell::new()).collect(),
            detours: RefCell::new(vec![None; members.len()]),
            at_start: members.iter().map(parked_at_start).collect(),
            split_hint: Cell::new(None),
            keep_candidate_plans: true,
            resume_attempts: true,
        }
    }

    /// Plan of `member` against `reserved`: the earliest arrival on its own roadmap or, when that
    /// has no conflict-free plan, on its wider roadmap: first the earliest arrival in the region
    /// of a static detour around the robots parked for ever ([`Self::plan_in_detour_region`]; the
    /// shortest path when none is), then on the whole of it by weighted A*
    /// ([`WHOLE_ROADMAP_WEIGHT`]). The regions also hold the places near the goal where a robot
    /// whose goal is busy waits: searched on the whole roadmap, such a wait expands every state
    /// the robot could reach before its goal frees (seconds on a busy 2,000-rack warehouse).
    fn plan(&self, member: usize, reserved: &Reserved) -> Result<TimedPlan, SippFailure> {
        let fleet_member = &self.members[member];
        let own = WiderRoadmap {
            roadmap: fleet_member.roadmap,
            start: fleet_member.start,
            goal: fleet_member.goal,
        };
        let planned = self.plan_on(member, &own, &self.to_goal[member], reserved, 1.0);
        let (Err(SippFailure::NoConflictFreePath | SippFailure::ExpansionLimit), Some(wider)) =
            (&planned, self.wider.get(member).copied().flatten())
        else {
            return planned;
        };
        for (near, ends) in DETOUR_REGIONS {
            if let Some(planned) = self.plan_in_detour_region(member, &wider, reserved, near, ends) {
                return planned;
            }
        }
        self.plan_on(
            member,
            &wider,
            &self.wider_to_goal[member],
            reserved,
            WHOLE_ROADMAP_WEIGHT,
        )
    }

    /// The plan of `member` in the region of its static detour on `wider` ([`region_around`]):
    /// the shortest path around the robots parked for ever, which is the shortest path itself
    /// when none is in the way, with the vertices `near` and the balls at its `ends` (both in
    /// reaches, [`DETOUR_REGIONS`]); `None` when there is no such detour or no plan in its
    /// region. The detour is kept between calls while the discs parked since leave it clear.
    fn plan_in_detour_region(
        &self,
        member: usize,
        wider: &WiderRoadmap<'_>,
        reserved: &Reserved,
        near: f64,
        ends: f64,
    ) -> Option<Result<TimedPlan, SippFailure>> {
        let fleet_member = &self.members[member];
        let (radius, margin) = (fleet_member.radius, self.settings.separation_margin);
        let mut detours = self.detours.borrow_mut();
        let kept = detours[member]
            .take()
            .filter(|path| path_is_clear(wider.roadmap, path, radius, margin, &reserved.parked));
        let path = match kept {
            Some(path) => path,
            None => static_detour(
                wider.roadmap,
                wider.start,
                wider.goal,
                radius,
                margin,
                &reserved.parked,
            )?,
        };
        let reach = 2.0 * radius + margin;
        let region = region_around(
            wider.roadmap,
            &path,
            radius,
            margin,
            &reserved.parked,
            near * reach,
            ends * reach,
        );
        detours[member] = Some(path);
        drop(detours);
        let narrowed = WiderRoadmap {
            roadmap: &region,
            ..*wider
        };
        let planned = self.plan_on(member, &narrowed, &OnceCell::new(), reserved, 1.0);
        match planned {
            Err(SippFailure::NoConflictFreePath | SippFailure::ExpansionLimit) => None,
            planned => Some(planned),
        }
    }

    fn plan_on(
        &self,
        member: usize,
        roadmap: &WiderRoadmap<'_>,
        to_goal: &OnceCell<Vec<f64>>,
        reserved: &Reserved,
        heuristic_weight: f64,
    ) -> Result<TimedPlan, SippFailure> {
        let fleet_member = &self.members[member];
        let to_goal = to_goal.get_or_init(|| distances_to(roadmap.roadmap, roadmap.goal));
        plan_earliest_arrival_indexed(
            &SippQuery {
                roadmap: roadmap.roadmap,
                start: roadmap.start,
                goal: roadmap.goal,
                radius: fleet_member.radius,
                speed: fleet_member.speed,
                departure: fleet_member.departure,
                goal_hold: self.settings.goal_hold,
                margin: self.settings.separation_margin,
                max_expansions: self.settings.max_expansions,
                heuristic_weight,
                deadline: self.deadline,
            },
            &reserved.index,
            to_goal,
        )
    }
}

/// Minimum λ2 of the team when `planned` robots follow their plans and all others wait at their
/// starts, or any value below `bar − 1e-12` once the minimum is known to be below it. A sample
/// whose communication graph is split has λ2 = 0, the smallest possible, so the samples are first
/// checked for a split (a graph search, no eigen-decomposition) and only a team connected at every
/// sample has its λ2 computed.
///
/// `at_start` holds every member parked at its start (for those not planned yet).
///
/// `base_times` are the [`sample_times`] of the team without `candidate`'s plan (every member
/// but those planned parked); the candidate's own sample times are merged into them, which is
/// [`sample_times`] of the whole team without sorting it again for every candidate.
///
/// `split_hint` is the last time at which a team was found split; it is tried first (one team
/// split there is usually split there with any other candidate too), and updated.
fn team_min_lambda2(
    at_start: &[Motion],
    motions: &[Option<Motion>],
    candidate: &Motion,
    base_times: &[f64],
    settings: &FleetSettings,
    bar: f64,
    split_hint: &Cell<Option<f64>>,
) -> f64 {
    let all: Vec<&Motion> = motions
        .iter()
        .zip(at_start)
        .map(|(motion, parked)| motion.as_ref().unwrap_or(parked))
        .collect();
    let mut positions = Vec::with_capacity(all.len());
    if let Some(t) = split_hint.get() {
        positions.extend(all.iter().map(|motion| motion.position(t)));
        if is_split(&positions, settings.communication_range) {
            return 0.0;
        }
    }
    let own_times = sample_times(&[candidate], settings.lambda2_step);
    let times = || merged(base_times, &own_times);
    let mut cursors: Vec<_> = all.iter().map(|motion| motion.cursor()).collect();
    let mut place = |t: f64, positions: &mut Vec<Point>| {
        positions.clear();
        positions.extend(cursors.iter_mut().map(|cursor| cursor.position(t)));
    };
    for t in times() {
        place(t, &mut positions);
        if is_split(&positions, settings.communication_range) {
            split_hint.set(Some(t));
            return 0.0;
        }
    }
    let mut cursors: Vec<_> = all.iter().map(|motion| motion.cursor()).collect();
    let mut place = |t: f64, positions: &mut Vec<Point>| {
        positions.clear();
        positions.extend(cursors.iter_mut().map(|cursor| cursor.position(t)));
    };
    let mut minimum = f64::INFINITY;
    for t in times() {
        place(t, &mut positions);
        minimum = minimum.min(connectivity(&positions, settings.communication_range).lambda2);
        if minimum < bar - 1e-12 {
            break;
        }
    }
    if minimum.is_finite() {
        minimum
    } else {
        0.0
    }
}

/// The union of two sorted, duplicate-free lists of times, sorted and duplicate-free.
fn merge_sorted(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut union = Vec::with_capacity(a.len() + b.len());
    union.extend(merged(a, b));
    union
}

/// The times of [`merge_sorted`], in order, without collecting them.
fn merged<'t>(a: &'t [f64], b: &'t [f64]) -> impl Iterator<Item = f64> + 't {
    let (mut i, mut j) = (0, 0);
    std::iter::from_fn(move || {
        let next = match (a.get(i), b.get(j)) {
            (Some(&x), Some(&y)) if x <= y => {
                i += 1;
                j += usize::from(x == y);
                x
            }
            (_, Some(&y)) => {
                j += 1;
                y
            }
            (Some(&x), None) => {
                i += 1;
                x
            }
            (None, None) => return None,
        };
        Some(next)
    })
}

/// Is the communication graph of robots at `positions` (links up to `range` metres, as in
/// [`crate::coordination::connectivity::adjacency`]) split into two or more components?
fn is_split(positions: &[Point], range: f64) -> bool {
    component_count(positions, range) > 1
}

/// Plans every member in sequence against the reservations of those before it.
///
/// When robots fail, planning restarts with all of them moved to the front, in the order they
/// failed (one restart for the lot: a large fleet re-planned once per failing robot would take
/// minutes). The front is the front of what is planned again: a restart keeps the failed
/// attempt's first picks that did not get in the failed robots' way ([`resume_point`]). A robot
/// that fails although it was planned first, and every robot that fails once the restarts are
/// used up, is given up: it stays parked at its start for the whole plan, so planning starts over
/// with it reserved there from the beginning (robots planned before it in an attempt might
/// otherwise drive through it; only the picks that keep clear of it are kept). Every attempt
/// either uses a restart or gives up at least one more robot, so this ends.
pub fn plan_fleet(members: &[FleetMember<'_>], settings: &FleetSettings) -> FleetOutcome {
    plan_fleet_with(&FleetPlanner::new(members, settings))
}

/// [`plan_fleet`] around `parked` bodies that are not planned but occupy the floor all along
/// (robots that cannot reach their goals, standing at their starts), giving up at `deadline`:
/// then the outcome's failures include [`SippFailure::DeadlineExceeded`] and planning stopped.
/// A member with a `wider` roadmap (same index; the slice may be empty) is planned there when
/// its own roadmap has no conflict-free plan. `parked_index`, when given, is an index kept
/// elsewhere of motions none of which stays for ever, searched as well: `parked` is then either
/// exactly those motions (not indexed again) or empty.
pub fn plan_fleet_among<'a>(
    members: &[FleetMember<'a>],
    wider: &[Option<WiderRoadmap<'a>>],
    parked: &[MovingDisc],
    parked_index: Option<&ShiftedIndex>,
    settings: &FleetSettings,
    deadline: &Deadline,
) -> FleetOutcome {
    let mut planner = FleetPlanner::new(members, settings);
    planner.wider = wider;
    planner.parked = parked;
    planner.parked_index = parked_index;
    planner.deadline = deadline;
    plan_fleet_with(&planner)
}

fn plan_fleet_with(planner: &FleetPlanner<'_, '_>) -> FleetOutcome {
    let mut front: Vec<usize> = Vec::new();
    let mut given_up: Vec<(usize, SippFailure)> = Vec::new();
    let mut restarts = 0;
    let mut previous = FleetOutcome::default();
    let mut resumed = 0;
    loop {
        let kept = &previous.sequence[..resumed];
        let first_queued = front.iter().copied().find(|m| !kept.contains(m));
        let mut attempt = plan_in_order(planner, &previous, resumed, &front, &given_up);
        let Some(&(member, failure)) = attempt.failures.first() else {
            attempt.failures = given_up;
            return FleetOutcome { restarts, ..attempt };
        };
        if attempt
            .failures
            .iter()
            .any(|&(_, failure)| failure == SippFailure::DeadlineExceeded)
        {
            attempt.failures.extend(given_up);
            return FleetOutcome { restarts, ..attempt };
        }
        let failed: Vec<usize> = attempt.failures.iter().map(|&(m, _)| m).collect();
        let first_failed = first_queued == Some(member);
        if first_failed && resumed == 0 {
            front.retain(|&m| m != member);
            given_up.push((member, failure));
            resumed = clear_prefix(planner, &attempt, &[member]);
        } else if restarts < planner.settings.max_restarts {
            front.retain(|m| !failed.contains(m));
            front.splice(0..0, failed.iter().copied());
            resumed = if first_failed {
                0
            } else {
                resume_point(planner, &attempt, &given_up, &front)
            };
            restarts += 1;
        } else {
            front.retain(|m| !failed.contains(m));
            given_up.extend(attempt.failures.iter().copied());
            resumed = clear_prefix(planner, &attempt, &failed);
        }
        previous = attempt;
    }
}

/// Where the attempt after `attempt` (whose failures move to the front) starts planning: its
/// picks before that are `attempt`'s, kept as they were (same reservations, same plans), so only
/// the rest is planned again. It is the most picks, never past the first failure, after which the
/// failed robots can still be planned, in their order: found by bisection (more reservations never
/// make a robot plannable), first for each failed robot alone, then checked for the whole
/// `front` of the next attempt (the failed robots first, then those moved to the front before),
/// without those of its members that the kept picks already hold. Without that last check two
/// robots can take turns failing behind the same kept picks until the restarts run out.
fn resume_point(
    planner: &FleetPlanner<'_, '_>,
    attempt: &FleetOutcome,
    given_up: &[(usize, SippFailure)],
    front: &[usize],
) -> usize {
    if !planner.resume_attempts {
        return 0;
    }
    let failed: Vec<usize> = attempt.failures.iter().map(|&(member, _)| member).collect();
    let first_failure = failed
        .iter()
        .filter_map(|&member| attempt.sequence.iter().position(|&m| m == member))
        .min()
        .unwrap_or(0);
    let plannable = |picks: usize, group: &[usize]| {
        let mut reserved = reserved_before(planner, given_up, &attempt.sequence[..picks], &attempt.plans);
        group.iter().all(|&member| match planner.plan(member, &reserved) {
            Ok(plan) => {
                let radius = planner.members[member].radius;
                reserved.push(planner.settings.planned(plan.motion, radius));
                true
            }
            Err(_) => false,
        })
    };
    // The most picks below `below` (0 at least) after which `group_after(picks)` is plannable.
    let last_plannable = |below: usize, group_after: &dyn Fn(usize) -> Vec<usize>| {
        let (mut yes, mut no) = (0, below);
        while no - yes > 1 {
            let mid = (yes + no) / 2;
            if plannable(mid, &group_after(mid)) {
                yes = mid;
            } else {
                no = mid;
            }
        }
        yes
    };
    let mut point = first_failure;
    for &member in &failed {
        if point > 0 && !plannable(point, &[member]) {
            point = last_plannable(point, &|_| vec![member]);
        }
    }
    let queued_after = |picks: usize| -> Vec<usize> {
        let kept = &attempt.sequence[..picks];
        front
            .iter()
            .copied()
            .filter(|member| !kept.contains(member))
            .collect()
    };
    let queued = queued_after(point);
    if queued.len() > 1 && point > 0 && !plannable(point, &queued) {
        point = last_plannable(point, &queued_after);
    }
    point
}

/// How many of `attempt`'s first picks can be kept when `newly_given_up` robots (failures of
/// `attempt`) are parked at their starts from the beginning: up to its first other failure,
/// while the motions planned before a given-up robot's pick keep clear of it (those after it were
/// planned with it parked there).
fn clear_prefix(planner: &FleetPlanner<'_, '_>, attempt: &FleetOutcome, newly_given_up: &[usize]) -> usize {
    if !planner.resume_attempts {
        return 0;
    }
    let members = planner.members;
    let margin = planner.settings.separation_margin;
    let parked: Vec<(usize, MovingDisc)> = newly_given_up
        .iter()
        .filter_map(|&m| {
            let pick = attempt.sequence.iter().position(|&s| s == m)?;
            Some((
                pick,
                MovingDisc::for_ever(parked_at_start(&members[m]), members[m].radius),
            ))
        })
        .collect();
    let mut kept = 0;
    for (pick, &member) in attempt.sequence.iter().enumerate() {
        let clear = match &attempt.plans[member] {
            None => newly_given_up.contains(&member),
            Some(plan) => parked.iter().filter(|(at, _)| *at > pick).all(|(_, disc)| {
                let reach = members[member].radius + disc.radius + margin + PLANNING_SLACK;
                closest_approach(&plan.motion, &disc.motion).distance >= reach
            }),
        };
        if !clear {
            break;
        }
        kept = pick + 1;
    }
    kept
}

/// The reservations before a member is planned: the `parked` bodies, the `given_up` robots at
/// their starts and the motions of `picks` (members with plans in `plans`), in that order.
fn reserved_before(
    planner: &FleetPlanner<'_, '_>,
    given_up: &[(usize, SippFailure)],
    picks: &[usize],
    plans: &[Option<TimedPlan>],
) -> Reserved {
    let members = planner.members;
    let largest = members
        .iter()
        .map(|member| member.radius)
        .chain(planner.parked.iter().map(|disc| disc.radius))
        .fold(0.0, f64::max);
    let reach = 2.0 * largest + planner.settings.separation_margin;
    let mut reserved = Reserved::holding(reach, planner.parked, planner.parked_index);
    for &(member, _) in given_up {
        reserved.push(MovingDisc::for_ever(
            parked_at_start(&members[member]),
            members[member].radius,
        ));
    }
    for &member in picks {
        if let Some(plan) = &plans[member] {
            reserved.push(
                planner
                    .settings
                    .planned(plan.motion.clone(), members[member].radius),
            );
        }
    }
    reserved
}

/// One attempt: the `parked` bodies and the `given_up` robots parked at their starts throughout,
/// the first `resumed` picks of the `previous` attempt with their plans (no search), then the
/// members in `front` (in that order), then the rest by the policy. Reports only new failures.
///
/// The `previous` attempt's plans (per member; empty in the first attempt) are kept as candidate
/// plans for the members not in `front` while they keep clear of every motion reserved in this
/// attempt, so a restart re-plans only the robots that the moved ones get in the way of. Such a
/// kept plan is conflict-free, but it may arrive later than a new search would now: the
/// reservations it was planned against (a failed robot parked at its start) can have moved away.
fn plan_in_order(
    planner: &FleetPlanner<'_, '_>,
    previous: &FleetOutcome,
    resumed: usize,
    front: &[usize],
    given_up: &[(usize, SippFailure)],
) -> FleetOutcome {
    let (members, settings) = (planner.members, planner.settings);
    let n = members.len();
    let is_given_up = |member: usize| given_up.iter().any(|&(m, _)| m == member);
    let kept_picks: Vec<usize> = previous.sequence[..resumed]
        .iter()
        .copied()
        .filter(|&m| !is_given_up(m))
        .collect();
    let front: Vec<usize> = front
        .iter()
        .copied()
        .filter(|m| !kept_picks.contains(m))
        .collect();
    let front = front.as_slice();
    let mut plans: Vec<Option<TimedPlan>> = vec![None; n];
    let mut motions: Vec<Option<Motion>> = vec![None; n];
    let mut reserved = reserved_before(planner, given_up, &kept_picks, &previous.plans);
    let mut candidates = CandidatePlans::new(n, planner.keep_candidate_plans);
    candidates.keep_previous(&previous.plans, |member| {
        !front.contains(&member) && !is_given_up(member) && !kept_picks.contains(&member)
    });
    for &(member, _) in given_up {
        let disc = MovingDisc::for_ever(parked_at_start(&members[member]), members[member].radius);
        candidates.forget_conflicting(members, &disc, settings.separation_margin);
    }
    let mut failures = Vec::new();
    let mut sequence = Vec::new();
    let mut remaining: Vec<usize> = (0..n)
        .filter(|&m| !front.contains(&m) && !is_given_up(m) && !kept_picks.contains(&m))
        .collect();
    match settings.sequence {
        SequencePolicy::Given | SequencePolicy::Lambda2 => {}
        SequencePolicy::LongestFirst => remaining.sort_by(|&a, &b| {
            straight_line(&members[b])
                .total_cmp(&straight_line(&members[a]))
                .then(members[a].id.cmp(members[b].id))
        }),
    }
    let mut team_times = sample_times(
        &planner.at_start.iter().collect::<Vec<_>>(),
        settings.lambda2_step,
    );
    // The kept picks' plans (reserved above) were made against the same reservations as now;
    // every kept candidate plan was made after them and keeps clear of them.
    for &member in &kept_picks {
        let plan = previous.plans[member].clone().expect("kept picks were planned");
        team_times = merge_sorted(&team_times, &sample_times(&[&plan.motion], settings.lambda2_step));
        motions[member] = Some(plan.motion.clone());
        plans[member] = Some(plan);
        sequence.push(member);
    }
    let mut queue: Vec<usize> = front.to_vec();
    loop {
        let (member, planned) = if let Some(member) = queue.first().copied() {
            queue.remove(0);
            (member, planner.plan(member, &reserved))
        } else if remaining.is_empty() {
            break;
        } else if settings.sequence == SequencePolicy::Lambda2 {
            pick_by_lambda2(
                planner,
                &mut candidates,
                &reserved,
                &motions,
                &team_times,
                &mut remaining,
            )
        } else {
            let member = remaining.remove(0);
            let planned = candidates.plan(planner, member, &reserved);
            candidates.take(member);
            (member, planned)
        };
        sequence.push(member);
        let radius = members[member].radius;
        let disc = match &planned {
            Ok(plan) => settings.planned(plan.motion.clone(), radius),
            Err(_) => MovingDisc::for_ever(parked_at_start(&members[member]), radius),
        };
        candidates.forget_conflicting(members, &disc, settings.separation_margin);
        reserved.push(disc);
        match planned {
            Ok(plan) => {
                team_times = merge_sorted(&team_times, &sample_times(&[&plan.motion], settings.lambda2_step));
                motions[member] = Some(plan.motion.clone());
                plans[member] = Some(plan);
            }
            Err(failure) => failures.push((member, failure)),
        }
    }
    FleetOutcome {
        plans,
        failures,
        sequence,
        restarts: 0,
    }
}

/// The regions around a static detour tried in turn before the whole roadmap: how far from the
/// detour's vertices each reaches and the radius of the balls around its ends that it takes in,
/// both in reaches (two radii and the margin). Corners and side steps within them are where a
/// robot on the detour can make way; the second, wider region catches most robots the first
/// one cannot place, for a fraction of a whole-roadmap search.
const DETOUR_REGIONS: [(f64, f64); 2] = [(4.0, 8.0), (12.0, 24.0)];
/// Heuristic weight of the search on a member's whole wider roadmap, the last resort: the
/// exact search floods tens of thousands of states when the robot must wait long (see
/// [`SippQuery::heuristic_weight`]); the plan arrives at most this factor later than the
/// earliest arrival there.
const WHOLE_ROADMAP_WEIGHT: f64 = 1.5;

/// The motions reserved so far: their index for the space-time searches and the places where
/// they stay for ever.
struct Reserved {
    index: ReservationIndex,
    parked: ParkedDiscs,
}

impl Reserved {
    /// `discs` reserved (indexed here, not copied, unless `kept` indexes exactly them already);
    /// searches will reach about `reach` metres (two radii and the margin).
    fn holding(reach: f64, discs: &[MovingDisc], kept: Option<&ShiftedIndex>) -> Self {
        let mut reserved = Self {
            index: kept.map_or_else(
                || ReservationIndex::with_reach(reach),
                |kept| ReservationIndex::on_base(reach, kept.clone()),
            ),
            parked: ParkedDiscs::with_reach(reach),
        };
        for disc in discs {
            if kept.is_none() {
                reserved.index.push(disc);
            }
            reserved.park(disc);
        }
        reserved
    }

    fn push(&mut self, disc: MovingDisc) {
        self.index.push(&disc);
        self.park(&disc);
    }

    /// Records where `disc` stays for ever, if it does.
    fn park(&mut self, disc: &MovingDisc) {
        if disc.until == f64::INFINITY {
            let end = disc.motion.points().last().map(|point| point.point);
            if let Some(end) = end {
                self.parked.push(end, disc.radius);
            }
        }
    }
}

/// λ2 candidates' plans (or failures) against the current reservations, per member index.
struct CandidatePlans {
    kept: Vec<Option<Result<TimedPlan, SippFailure>>>,
    /// Bounding box of each kept plan's path, metres (a reservation out of reach of it cannot
    /// conflict with the plan, so [`Self::forget_conflicting`] skips the exact test).
    boxes: Vec<Aabb>,
    enabled: bool,
}

impl CandidatePlans {
    fn new(members: usize, enabled: bool) -> Self {
        Self {
            kept: vec![None; members],
            boxes: vec![Aabb::empty(); members],
            enabled,
        }
    }

    /// The plan of `member` against `reserved`: the kept one, or a new one (then kept).
    fn plan(
        &mut self,
        planner: &FleetPlanner<'_, '_>,
        member: usize,
        reserved: &Reserved,
    ) -> Result<TimedPlan, SippFailure> {
        if let Some(kept) = &self.kept[member] {
            return kept.clone();
        }
        let planned = planner.plan(member, reserved);
        if self.enabled {
            self.keep(member, planned.clone());
        }
        planned
    }

    fn keep(&mut self, member: usize, planned: Result<TimedPlan, SippFailure>) {
        if let Ok(plan) = &planned {
            self.boxes[member] = motion_box(&plan.motion);
        }
        self.kept[member] = Some(planned);
    }

    /// Keeps the plans of `previous` (per member) of the members that `eligible` accepts.
    fn keep_previous(&mut self, previous: &[Option<TimedPlan>], eligible: impl Fn(usize) -> bool) {
        if !self.enabled {
            return;
        }
        for (member, plan) in previous.iter().enumerate() {
            if let Some(plan) = plan.as_ref().filter(|_| eligible(member)) {
                self.keep(member, Ok(plan.clone()));
            }
        }
    }

    /// Drops what a new reservation `disc` may change: plans that come closer to it than the
    /// radii, `margin` metres and [`PLANNING_SLACK`] (exact closest approach), and expansion-limit
    /// failures. A plan that keeps clear stays conflict-free and earliest (more reservations
    /// cannot make arrival earlier); other failures stay failures (more reservations only remove
    /// ways to the goal).
    fn forget_conflicting(&mut self, members: &[FleetMember<'_>], disc: &MovingDisc, margin: f64) {
        let disc_box = motion_box(&disc.motion);
        for (member, kept) in self.kept.iter_mut().enumerate() {
            let keep = match kept {
                None => continue,
                Some(Ok(plan)) => {
                    let reach = members[member].radius + disc.radius + margin + PLANNING_SLACK;
                    self.boxes[member].distance_to(&disc_box) >= reach
                        || closest_approach(&plan.motion, &disc.motion).distance >= reach
                }
                Some(Err(failure)) => *failure != SippFailure::ExpansionLimit,
            };
            if !keep {
                *kept = None;
            }
        }
    }

    /// Forgets the plan of a member that has been picked.
    fn take(&mut self, member: usize) {
        self.kept[member] = None;
    }
}

/// Is `candidate` preferred over `current` at equal λ2 (longer straight line, then smaller id)?
fn wins_tie(members: &[FleetMember<'_>], candidate: usize, current: usize) -> bool {
    let (mine, theirs) = (
        straight_line(&members[candidate]),
        straight_line(&members[current]),
    );
    mine > theirs || (mine == theirs && members[candidate].id < members[current].id)
}

/// Most candidates whose λ2 score is evaluated at one step of [`SequencePolicy::Lambda2`]: the
/// first remaining members by the tie rule. Every candidate of teams of up to this size; larger
/// fleets would cost a space-time plan and a λ2 history per remaining robot and step (quadratic
/// in the fleet), which warehouse fleets of hundreds cannot afford.
pub const LAMBDA2_WINDOW: usize = 16;

/// Picks, among the first [`LAMBDA2_WINDOW`] remaining candidates by the tie rule, the one whose
/// plan leaves the highest team λ2 (see [`SequencePolicy::Lambda2`]); when all fail, the first
/// of them with its failure.
///
/// When every robot departs at t ≥ 0 and the team at its starts is already split, every plan
/// scores λ2 = 0 at t = 0, so the pick is the first candidate by the tie rule that can be planned:
/// candidates are then planned in that order until one succeeds.
///
/// `team_times` are the [`sample_times`] of the team as planned so far (the members not planned
/// parked at their starts).
fn pick_by_lambda2(
    planner: &FleetPlanner<'_, '_>,
    candidates: &mut CandidatePlans,
    reserved: &Reserved,
    motions: &[Option<Motion>],
    team_times: &[f64],
    remaining: &mut Vec<usize>,
) -> (usize, Result<TimedPlan, SippFailure>) {
    let (members, settings) = (planner.members, planner.settings);
    let starts: Vec<Point> = members
        .iter()
        .zip(motions)
        .map(|(member, motion)| {
            motion
                .as_ref()
                .map_or(member.roadmap.point(member.start), |m| m.position(0.0))
        })
        .collect();
    let all_depart_later = remaining.iter().all(|&m| members[m].departure >= 0.0);
    if all_depart_later && is_split(&starts, settings.communication_range) {
        let mut by_tie_rule = remaining.clone();
        by_tie_rule.sort_by(|&a, &b| tie_order(members, a, b));
        for member in by_tie_rule {
            if let Ok(plan) = candidates.plan(planner, member, reserved) {
                candidates.take(member);
                remaining.retain(|&m| m != member);
                return (member, Ok(plan));
            }
        }
        let member = remaining.remove(0);
        let planned = candidates.plan(planner, member, reserved);
        candidates.take(member);
        return (member, planned);
    }
    let mut window = remaining.clone();
    window.sort_by(|&a, &b| tie_order(members, a, b));
    window.truncate(LAMBDA2_WINDOW);
    let mut best: Option<(usize, f64, Result<TimedPlan, SippFailure>)> = None;
    let mut trial = motions.to_vec();
    for member in window {
        let planned = candidates.plan(planner, member, reserved);
        let bar = best.as_ref().map_or(f64::NEG_INFINITY, |(_, score, _)| *score);
        let score = match &planned {
            Ok(plan) => {
                trial[member] = Some(plan.motion.clone());
                let score = team_min_lambda2(
                    &planner.at_start,
                    &trial,
                    &plan.motion,
                    team_times,
                    settings,
                    bar,
                    &planner.split_hint,
                );
                trial[member] = None;
                score
            }
            Err(_) => f64::NEG_INFINITY,
        };
        let better = match &best {
            None => true,
            Some((current, current_score, _)) => {
                score > *current_score + 1e-12
                    || ((score - *current_score).abs() <= 1e-12 && wins_tie(members, member, *current))
            }
        };
        if better {
            best = Some((member, score, planned));
        }
    }
    let (member, _, planned) = best.expect("remaining is not empty");
    remaining.retain(|&m| m != member);
    candidates.take(member);
    (member, planned)
}

/// The tie rule of [`wins_tie`] as an ordering: preferred members first.
fn tie_order(members: &[FleetMember<'_>], a: usize, b: usize) -> std::cmp::Ordering {
    if wins_tie(members, a, b) {
        std::cmp::Ordering::Less
    } else if wins_tie(members, b, a) {
        std::cmp::Ordering::Greater
    } else {
        std::cmp::Ordering::Equal
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Roadmap;

    fn grid_roadmap(size: usize, spacing: f64) -> Roadmap {
        let mut roadmap = Roadmap::new(Vec::new());
        for y in 0..size {
            for x in 0..size {
                roadmap.add_vertex(Point::new(x as f64 * spacing, y as f64 * spacing));
            }
        }
        for y in 0..size {
            for x in 0..size {
                let here = y * size + x;
                if x + 1 < size {
                    roadmap.add_edge(here, here + 1, spacing);
                }
                if y + 1 < size {
                    roadmap.add_edge(here, here + size, spacing);
                }
            }
        }
        roadmap
    }

    /// Robot `id` of radius 0.3 m at 1 m/s from `start` to `goal` on `roadmap`, leaving at once.
    fn member<'a>(id: &'a str, roadmap: &'a Roadmap, start: usize, goal: usize) -> FleetMember<'a> {
        FleetMember {
            id,
            roadmap,
            start,
            goal,
            radius: 0.3,
            speed: 1.0,
            departure: 0.0,
        }
    }

    fn settings(sequence: SequencePolicy) -> FleetSettings {
        FleetSettings {
            separation_margin: 0.1,
            max_restarts: 4,
            sequence,
            communication_range: 5.0,
            lambda2_step: 0.5,
            max_expansions: 50_000,
            goal_hold: f64::INFINITY,
        }
    }

    #[test]
    fn crossing_robots_keep_their_separation_under_every_policy() {
        let roadmap = grid_roadmap(5, 1.0);
        let ids = ["A", "B", "C", "D"];
        let pairs = [(0, 24), (24, 0), (4, 20), (20, 4)];
        let members: Vec<FleetMember<'_>> = ids
            .iter()
            .zip(pairs)
            .map(|(id, (start, goal))| member(id, &roadmap, start, goal))
            .collect();
        for policy in [
            SequencePolicy::Given,
            SequencePolicy::LongestFirst,
            SequencePolicy::Lambda2,
        ] {
            let outcome = plan_fleet(&members, &settings(policy));
            assert!(outcome.failures.is_empty(), "{policy:?}: {:?}", outcome.failures);
            assert_eq!(outcome.sequence.len(), 4);
            let motions: Vec<&Motion> = outcome
                .plans
                .iter()
                .map(|p| &p.as_ref().unwrap().motion)
                .collect();
            for i in 0..4 {
                for j in (i + 1)..4 {
                    let approach = closest_approach(motions[i], motions[j]);
                    assert!(
                        approach.distance >= 0.7 - 1e-9,
                        "{policy:?} {i} {j}: {approach:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_goal_held_for_a_while_frees_the_way_after_its_hold() {
        // One lane x = 0..5: A drives from x = 0 to its goal x = 2 (arriving at t = 2), B from
        // x = 5 to x = 0 through A's goal, planned after A.
        let mut roadmap = Roadmap::new((0..6).map(|x| Point::new(x as f64, 0.0)).collect());
        for x in 0..5 {
            roadmap.add_edge(x, x + 1, 1.0);
        }
        let members = [member("A", &roadmap, 0, 2), member("B", &roadmap, 5, 0)];
        let for_good = plan_fleet(&members, &settings(SequencePolicy::Given));
        assert!(for_good.plans[1].is_none(), "{for_good:?}");
        let held = FleetSettings {
            goal_hold: 3.0,
            ..settings(SequencePolicy::Given)
        };
        let outcome = plan_fleet(&members, &held);
        assert!(outcome.failures.is_empty(), "{:?}", outcome.failures);
        let a = &outcome.plans[0].as_ref().unwrap().motion;
        let b = &outcome.plans[1].as_ref().unwrap().motion;
        assert!((a.end_time() - 2.0).abs() < 1e-9, "{a:?}");
        // While A's reservation lasts (until 2 + 3 s), B keeps 0.3 + 0.3 + 0.1 m from it,
        // sampled every millisecond; B passes x = 2 only after it.
        for step in 0..=5000 {
            let t = step as f64 / 1000.0;
            let gap = distance(a.position(t), b.position(t));
            assert!(gap >= 0.7 - 1e-9, "t = {t}: {gap}");
        }
        assert!(b.end_time() > 5.0 + 2.0, "{b:?}");
    }

    #[test]
    fn a_blocked_robot_is_reported_and_the_others_planned() {
        let roadmap = grid_roadmap(3, 1.0);
        let members = [member("A", &roadmap, 0, 8), member("B", &roadmap, 2, 8)];
        let outcome = plan_fleet(&members, &settings(SequencePolicy::Given));
        assert_eq!(outcome.failures.len(), 1);
        assert_eq!(outcome.plans.iter().filter(|p| p.is_some()).count(), 1);
        assert!(outcome.restarts >= 1);
    }

    /// A one-lane line 0-6 with a pocket above vertex 1, and a separate lane far away: `C` on the
    /// far lane, `A` along the line from 0 to 6, `B` from 3 into the pocket, planned in that
    /// order. `A` drives through `B`'s start towards it, so `B` fails after `A` but not after `C`.
    fn line_with_pocket() -> Roadmap {
        let mut roadmap = Roadmap::new(Vec::new());
        for x in 0..7 {
            roadmap.add_vertex(Point::new(x as f64, 0.0));
        }
        for x in 0..6 {
            roadmap.add_edge(x, x + 1, 1.0);
        }
        let pocket = roadmap.add_vertex(Point::new(1.0, 1.0));
        roadmap.add_edge(1, pocket, 1.0);
        let (far_start, far_goal) = (
            roadmap.add_vertex(Point::new(0.0, 10.0)),
            roadmap.add_vertex(Point::new(5.0, 10.0)),
        );
        roadmap.add_edge(far_start, far_goal, 5.0);
        roadmap
    }

    /// `C`, `A` and `B` of [`line_with_pocket`], radius 0.3 m, 1 m/s, in that order.
    fn pocket_fleet(roadmap: &Roadmap) -> [FleetMember<'_>; 3] {
        [
            member("C", roadmap, 8, 9),
            member("A", roadmap, 0, 6),
            member("B", roadmap, 3, 7),
        ]
    }

    fn assert_separated(outcome: &FleetOutcome, members: &[FleetMember<'_>], margin: f64) {
        for i in 0..members.len() {
            for j in (i + 1)..members.len() {
                let (a, b) = (
                    &outcome.plans[i].as_ref().unwrap().motion,
                    &outcome.plans[j].as_ref().unwrap().motion,
                );
                let reach = members[i].radius + members[j].radius + margin;
                assert!(closest_approach(a, b).distance >= reach - 1e-9, "{i} {j}");
            }
        }
    }

    #[test]
    fn a_restart_keeps_the_picks_that_did_not_block_the_failed_robot() {
        let roadmap = line_with_pocket();
        let members = pocket_fleet(&roadmap);
        let settings = settings(SequencePolicy::Given);
        let resumed = plan_fleet_with(&FleetPlanner::new(&members, &settings));
        let mut over = FleetPlanner::new(&members, &settings);
        over.resume_attempts = false;
        let started_over = plan_fleet_with(&over);
        for outcome in [&resumed, &started_over] {
            assert!(outcome.failures.is_empty(), "{:?}", outcome.failures);
            assert_eq!(outcome.restarts, 1);
            assert_separated(outcome, &members, settings.separation_margin);
        }
        assert_eq!(
            resumed.sequence,
            vec![0, 2, 1],
            "C's pick is kept, B goes before A"
        );
        assert_eq!(started_over.sequence, vec![2, 0, 1]);
        assert_eq!(resumed.plans[0], started_over.plans[0]);
    }

    #[test]
    fn the_resume_point_is_the_last_one_the_failed_robots_can_be_planned_after() {
        let roadmap = line_with_pocket();
        let members = pocket_fleet(&roadmap);
        let settings = settings(SequencePolicy::Given);
        let planner = FleetPlanner::new(&members, &settings);
        let first = plan_in_order(&planner, &FleetOutcome::default(), 0, &[], &[]);
        assert_eq!(first.failures.iter().map(|f| f.0).collect::<Vec<_>>(), vec![2]);
        let point = resume_point(&planner, &first, &[], &[2]);
        assert_eq!(point, 1);
        let after = |picks: usize| {
            let reserved = reserved_before(&planner, &[], &first.sequence[..picks], &first.plans);
            planner.plan(2, &reserved).is_ok()
        };
        assert!(after(point) && !after(point + 1));
    }

    /// Plans `members` with and without keeping λ2 candidates' plans between steps.
    fn with_and_without_kept_plans(
        members: &[FleetMember<'_>],
        settings: &FleetSettings,
    ) -> (FleetOutcome, FleetOutcome) {
        let kept = plan_fleet_with(&FleetPlanner::new(members, settings));
        let mut replanning = FleetPlanner::new(members, settings);
        replanning.keep_candidate_plans = false;
        (kept, plan_fleet_with(&replanning))
    }

    #[test]
    fn kept_candidate_plans_give_the_outcome_of_replanning_every_candidate() {
        let roadmap = grid_roadmap(5, 1.0);
        let ids = ["A", "B", "C", "D", "E", "F"];
        let pairs = [(0, 24), (24, 0), (4, 20), (20, 4), (2, 22), (10, 14)];
        let members: Vec<FleetMember<'_>> = ids
            .iter()
            .zip(pairs)
            .map(|(id, (start, goal))| member(id, &roadmap, start, goal))
            .collect();
        for range in [2.0, 5.0, 100.0] {
            let mut settings = settings(SequencePolicy::Lambda2);
            settings.communication_range = range;
            let (kept, replanned) = with_and_without_kept_plans(&members, &settings);
            assert_eq!(kept.sequence, replanned.sequence, "range {range}");
            assert_eq!(kept.failures, replanned.failures, "range {range}");
            for (a, b) in kept.plans.iter().zip(&replanned.plans) {
                let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
                assert!((a.arrival_time - b.arrival_time).abs() < 1e-6, "range {range}");
            }
        }
    }

    #[test]
    fn kept_candidate_plans_give_the_same_paper_fleet_plans() {
        let scenario = crate::sample_maps::paper_scenario();
        let cspace = crate::geometry::ConfigurationSpace::build(&scenario.workspace, 0.2, 32).unwrap();
        let graph = crate::graph::VisibilityGraph::build(&cspace);
        let queries: Vec<AttachedQuery<'_>> = scenario
            .robots
            .iter()
            .map(|robot| graph.attach(&cspace, robot.start, robot.goal).unwrap())
            .collect();
        let members: Vec<FleetMember<'_>> = scenario
            .robots
            .iter()
            .zip(&queries)
            .map(|(robot, query)| FleetMember::departing_now_attached(robot, query))
            .collect();
        for range in [3.0, 5.0, 20.0] {
            let mut settings = settings(SequencePolicy::Lambda2);
            settings.communication_range = range;
            let (kept, replanned) = with_and_without_kept_plans(&members, &settings);
            assert_eq!(kept, replanned, "range {range}");
        }
    }

    #[test]
    fn merged_sample_times_are_the_sorted_union() {
        assert_eq!(
            merge_sorted(&[0.0, 1.0, 2.5], &[0.5, 1.0, 3.0]),
            vec![0.0, 0.5, 1.0, 2.5, 3.0]
        );
        assert_eq!(merge_sorted(&[], &[1.0]), vec![1.0]);
        assert_eq!(merge_sorted(&[2.0], &[]), vec![2.0]);
    }

    #[test]
    fn split_team_is_detected_without_eigenvalues() {
        let positions = [Point::new(0.0, 0.0), Point::new(1.0, 0.0), Point::new(3.0, 0.0)];
        assert!(is_split(&positions, 1.5));
        assert!(!is_split(&positions, 2.0));
        assert!(!is_split(&[], 1.0));
    }
}
