//! Safe Interval Path Planning (SIPP) with continuous time and waits on a roadmap: the earliest
//! arrival of one robot that keeps clear of every reserved motion (Phillips & Likhachev 2011;
//! continuous-time variant as in AA-SIPP and the low level of CCBS).
//!
//! A search state is a roadmap vertex together with one of its safe intervals; its cost is the
//! earliest arrival time there. From a state the robot may wait (within the interval) and then
//! traverse an edge at its constant speed, departing at the earliest time whose whole traversal
//! is conflict-free and that reaches a safe interval of the next vertex. The heuristic is the
//! exact roadmap distance to the goal divided by the speed, so it is admissible and consistent.

use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap};

use rustc_hash::FxHashMap;

use super::motion::{Motion, TimedPoint};
use super::safe_intervals::{complement, earliest_free_time, merge, Interval, ReservationIndex};
use crate::deadline::Deadline;
use crate::geometry::distance;
use crate::graph::SpatialGraph;

/// Expansions between two looks at the deadline.
pub const DEADLINE_CHECK_INTERVAL: usize = 256;

/// One robot's space-time planning problem on a roadmap whose vertices are free for its radius.
#[derive(Debug, Clone, Copy)]
pub struct SippQuery<'a> {
    /// A [`crate::graph::Roadmap`], or a visibility graph with start and goal attached.
    pub roadmap: &'a dyn SpatialGraph,
    pub start: usize,
    pub goal: usize,
    /// Disc radius, metres.
    pub radius: f64,
    /// Constant travel speed, metres per second (> 0).
    pub speed: f64,
    /// Time the robot leaves its start, seconds; it sits there from t = 0 until then.
    pub departure: f64,
    /// How long the robot must be able to stay at its goal after arriving, seconds:
    /// `f64::INFINITY` for good (a fleet plan's robots park there), a reservation's hold at the
    /// goal otherwise (its reservation ends then, so later motions may pass).
    pub goal_hold: f64,
    /// Extra separation required beyond the sum of radii, metres.
    pub margin: f64,
    /// Upper bound on state expansions (guards against pathological inputs).
    pub max_expansions: usize,
    /// Weight on the heuristic, ≥ 1: 1 finds the earliest arrival; w > 1 is weighted A*, whose
    /// plan arrives at most w times as late as the earliest and which expands far fewer states
    /// when the robot has to wait long or detour (the exact search expands every state whose
    /// arrival plus remaining distance is below the earliest arrival).
    pub heuristic_weight: f64,
    /// The search gives up when this expires (checked every [`DEADLINE_CHECK_INTERVAL`] expansions).
    pub deadline: &'a Deadline,
}

/// A timed plan: positions at every waypoint and at each wait's start and end.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPlan {
    pub motion: Motion,
    /// Roadmap vertices visited, start to goal.
    pub vertices: Vec<usize>,
    /// Arrival time at the goal, seconds.
    pub arrival_time: f64,
    /// Total time spent waiting (including at the start after `departure`), seconds.
    pub wait_time: f64,
    /// Distance travelled, metres.
    pub length: f64,
}

/// Why no conflict-free plan was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SippFailure {
    #[error("another robot's reserved motion reaches the start before the robot can leave it")]
    StartOccupied,
    #[error("no conflict-free route to the goal where the robot can stay parked")]
    NoConflictFreePath,
    #[error("search stopped after the maximum number of expansions")]
    ExpansionLimit,
    #[error("the planning deadline expired")]
    DeadlineExceeded,
}

/// A heap entry: a search state to expand or, with `next`, the edge from an expanded state to
/// vertex `next`, whose safe departures are computed only when it is popped (lazy successors:
/// `estimate` is then a lower bound on the estimates of the states it leads to, so states are
/// still expanded in estimate order, and edges that cannot lie on a plan before the earliest
/// arrival are never checked against the reservations).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    estimate: f64,
    arrival: f64,
    state: usize,
    /// The edge's far vertex, or [`NO_EDGE`] for a state entry.
    next: usize,
}

/// [`Entry::next`] of an entry that is a state.
const NO_EDGE: usize = usize::MAX;

/// Seconds by which the earliest possible arrival at a vertex (straight line, full speed) is
/// moved earlier before reservations ending before it are left out: far above the rounding of
/// summed travel times.
const EARLIEST_ARRIVAL_SLACK: f64 = 1e-6;

impl Eq for Entry {}

impl Ord for Entry {
    /// Smallest estimate first, then the later arrival, then states before edges (a goal state
    /// ends the search before edges of equal estimate are checked), then the older entry.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .estimate
            .total_cmp(&self.estimate)
            .then_with(|| self.arrival.total_cmp(&other.arrival))
            .then_with(|| (other.next != NO_EDGE).cmp(&(self.next != NO_EDGE)))
            .then_with(|| other.state.cmp(&self.state))
            .then_with(|| other.next.cmp(&self.next))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A search state: a vertex and the index of one of its safe intervals.
#[derive(Debug, Clone, Copy)]
struct State {
    vertex: usize,
    interval: Interval,
    arrival: f64,
    /// Previous state and the departure time from it.
    parent: Option<(usize, f64)>,
}

/// Roadmap distance from every vertex to `goal`, metres (∞ when unreachable): the exact
/// heuristic of the space-time search, which planners that query the same robot repeatedly
/// compute once and pass to [`plan_earliest_arrival_indexed`].
pub fn distances_to(roadmap: &dyn SpatialGraph, goal: usize) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; roadmap.vertex_count()];
    // Non-negative distances order like their bit patterns, which compare faster than floats.
    let mut heap: BinaryHeap<Reverse<(u64, usize)>> = BinaryHeap::new();
    best[goal] = 0.0;
    heap.push(Reverse((0.0f64.to_bits(), goal)));
    let mut neighbours = Vec::new();
    while let Some(Reverse((bits, vertex))) = heap.pop() {
        let settled = f64::from_bits(bits);
        if settled > best[vertex] {
            continue;
        }
        let here = roadmap.point(vertex);
        roadmap.neighbours_into(vertex, &mut neighbours);
        for &(next, _) in &neighbours {
            let candidate = settled + distance(here, roadmap.point(next));
            if candidate < best[next] {
                best[next] = candidate;
                heap.push(Reverse((candidate.to_bits(), next)));
            }
        }
    }
    best
}

/// Earliest-arrival conflict-free plan for one robot among `reserved`, the motions of robots
/// planned before it (the tests' entry: planners keep an index and the distances).
#[cfg(test)]
fn plan_earliest_arrival(
    query: &SippQuery<'_>,
    reserved: &[super::safe_intervals::MovingDisc],
) -> Result<TimedPlan, SippFailure> {
    let to_goal = distances_to(query.roadmap, query.goal);
    plan_earliest_arrival_indexed(query, &ReservationIndex::new(reserved), &to_goal)
}

/// Earliest-arrival conflict-free plan for one robot against `reserved`, an index of the motions
/// of the robots planned before it (kept by a planner that reserves robot after robot), with
/// the roadmap distances to the goal already computed (`to_goal` =
/// [`distances_to`]`(query.roadmap, query.goal)`).
pub fn plan_earliest_arrival_indexed(
    query: &SippQuery<'_>,
    reserved: &ReservationIndex,
    to_goal: &[f64],
) -> Result<TimedPlan, SippFailure> {
    plan_earliest_arrival_constrained(query, reserved, to_goal, &Forbidden::default())
}

/// Times one robot may not use, beyond the reservations: the constraints of a conflict-based
/// search ([`crate::coordination::ccbs`]), honoured the way reservations are.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Forbidden {
    /// Per vertex, times (seconds) at which the robot may not be there (neither arrive nor wait).
    pub vertices: HashMap<usize, Vec<Interval>>,
    /// Per directed edge (from, to), departure times (seconds) at which it may not start along it.
    pub departures: HashMap<(usize, usize), Vec<Interval>>,
}

/// [`plan_earliest_arrival_indexed`] that also keeps out of the `forbidden` vertex times and edge
/// departures: they are merged into the vertices' unsafe times and the edges' blocked departures.
pub fn plan_earliest_arrival_constrained(
    query: &SippQuery<'_>,
    reserved: &ReservationIndex,
    to_goal: &[f64],
    forbidden: &Forbidden,
) -> Result<TimedPlan, SippFailure> {
    let roadmap = query.roadmap;
    if !to_goal[query.start].is_finite() {
        return Err(SippFailure::NoConflictFreePath);
    }
    let start_point = roadmap.point(query.start);
    // No arrival at `vertex` is earlier than the straight line from the start at full speed
    // allows (less a slack for rounding); before then only the start is occupied.
    let earliest_arrival_at = |vertex: usize| {
        if vertex == query.start {
            f64::NEG_INFINITY
        } else {
            query.departure + distance(start_point, roadmap.point(vertex)) / query.speed
                - EARLIEST_ARRIVAL_SLACK
        }
    };
    let mut intervals: FxHashMap<usize, Vec<Interval>> = FxHashMap::default();
    // Safe intervals from the earliest arrival on: the one holding it may start earlier than it
    // would with every reservation counted, which no arrival can tell apart.
    let mut intervals_of = |vertex: usize| -> Vec<Interval> {
        intervals
            .entry(vertex)
            .or_insert_with(|| {
                let mut unsafe_times = reserved.unsafe_times_from(
                    roadmap.point(vertex),
                    query.radius,
                    query.margin,
                    earliest_arrival_at(vertex),
                );
                if let Some(extra) = forbidden.vertices.get(&vertex) {
                    unsafe_times.extend_from_slice(extra);
                    unsafe_times = merge(unsafe_times);
                }
                complement(&unsafe_times)
            })
            .clone()
    };
    let start_interval = intervals_of(query.start)
        .into_iter()
        .find(|interval| interval.start <= 0.0 && interval.end >= query.departure)
        .ok_or(SippFailure::StartOccupied)?;
    // A goal never free for the hold can only end in an exhausted search; saying so at once
    // spares flooding the roadmap.
    let goal_reached = earliest_arrival_at(query.goal);
    if !intervals_of(query.goal)
        .iter()
        .any(|interval| holds_goal(interval, interval.start.max(goal_reached), query.goal_hold))
    {
        return Err(SippFailure::NoConflictFreePath);
    }

    let mut states = vec![State {
        vertex: query.start,
        interval: start_interval,
        arrival: query.departure,
        parent: None,
    }];
    let mut state_index: FxHashMap<(usize, u64), usize> = FxHashMap::default();
    state_index.insert((query.start, start_interval.start.to_bits()), 0);
    let mut closed = vec![false];
    let mut heap = BinaryHeap::new();
    let heuristic = |vertex: usize| query.heuristic_weight.max(1.0) * to_goal[vertex] / query.speed;
    heap.push(Entry {
        estimate: query.departure + heuristic(query.start),
        arrival: query.departure,
        state: 0,
        next: NO_EDGE,
    });
    // Per edge, the departure times between which its blocked departures are complete, and those.
    let mut blocked_edges: FxHashMap<(usize, usize), (f64, f64, Vec<Interval>)> = FxHashMap::default();
    let mut expansions = 0usize;
    let mut neighbours = Vec::new();

    while let Some(Entry {
        arrival, state, next, ..
    }) = heap.pop()
    {
        if next != NO_EDGE {
            let current = states[state];
            let from = roadmap.point(current.vertex);
            let to = roadmap.point(next);
            let duration = distance(from, to) / query.speed;
            let next_intervals = intervals_of(next);
            let improvable = next_intervals.iter().any(|interval| {
                let arrival = (current.arrival + duration).max(interval.start);
                arrival <= interval.end
                    && state_index
                        .get(&(next, interval.start.to_bits()))
                        .is_none_or(|&index| !closed[index] && arrival < states[index].arrival)
            });
            if !improvable {
                continue;
            }
            let known = blocked_edges.entry((current.vertex, next)).or_insert((
                f64::INFINITY,
                f64::NEG_INFINITY,
                Vec::new(),
            ));
            if known.0 > current.arrival || known.1 < current.interval.end {
                let mut blocked = reserved.unsafe_departures_within(
                    from,
                    to,
                    duration,
                    query.radius,
                    query.margin,
                    current.arrival,
                    current.interval.end,
                );
                if let Some(extra) = forbidden.departures.get(&(current.vertex, next)) {
                    blocked.extend_from_slice(extra);
                    blocked = merge(blocked);
                }
                *known = (current.arrival, current.interval.end, blocked);
            }
            let blocked = &known.2;
            for interval in next_intervals {
                let earliest = current.arrival.max(interval.start - duration);
                let latest = current.interval.end.min(interval.end - duration);
                if earliest > latest {
                    continue;
                }
                let Some(depart) = earliest_free_time(blocked, earliest, latest) else {
                    continue;
                };
                let next_arrival = depart + duration;
                let key = (next, interval.start.to_bits());
                let index = *state_index.entry(key).or_insert_with(|| {
                    states.push(State {
                        vertex: next,
                        interval,
                        arrival: f64::INFINITY,
                        parent: None,
                    });
                    closed.push(false);
                    states.len() - 1
                });
                if !closed[index] && next_arrival < states[index].arrival {
                    states[index].arrival = next_arrival;
                    states[index].parent = Some((state, depart));
                    heap.push(Entry {
                        estimate: next_arrival + heuristic(next),
                        arrival: next_arrival,
                        state: index,
                        next: NO_EDGE,
                    });
                }
            }
            continue;
        }
        if closed[state] || arrival > states[state].arrival {
            continue;
        }
        closed[state] = true;
        let current = states[state];
        if current.vertex == query.goal && holds_goal(&current.interval, current.arrival, query.goal_hold) {
            return Ok(reconstruct(query, &states, state));
        }
        expansions += 1;
        if expansions.is_multiple_of(DEADLINE_CHECK_INTERVAL) && query.deadline.is_expired() {
            return Err(SippFailure::DeadlineExceeded);
        }
        if expansions > query.max_expansions {
            return Err(SippFailure::ExpansionLimit);
        }
        roadmap.neighbours_into(current.vertex, &mut neighbours);
        let from = roadmap.point(current.vertex);
        for &(next, _) in &neighbours {
            if !to_goal[next].is_finite() {
                continue;
            }
            let earliest_arrival = current.arrival + distance(from, roadmap.point(next)) / query.speed;
            heap.push(Entry {
                estimate: earliest_arrival + heuristic(next),
                arrival: earliest_arrival,
                state,
                next,
            });
        }
    }
    Err(SippFailure::NoConflictFreePath)
}

/// Whether a robot arriving at `arrival` in the safe `interval` can stay `hold` seconds
/// (`f64::INFINITY`: for good).
fn holds_goal(interval: &Interval, arrival: f64, hold: f64) -> bool {
    interval.end == f64::INFINITY || interval.end - arrival >= hold
}

fn reconstruct(query: &SippQuery<'_>, states: &[State], goal_state: usize) -> TimedPlan {
    let mut chain = vec![(goal_state, None)];
    let mut cursor = goal_state;
    while let Some((parent, depart)) = states[cursor].parent {
        chain.push((parent, Some(depart)));
        cursor = parent;
    }
    chain.reverse();
    // chain[i] = (state, departure time from the previous state in the chain... shifted by one).
    let mut points = vec![TimedPoint {
        t: query.departure,
        point: query.roadmap.point(query.start),
    }];
    let mut vertices = vec![query.start];
    let mut length = 0.0;
    for window in chain.windows(2) {
        let (from_state, _) = window[0];
        let (to_state, _) = window[1];
        let depart = states[to_state]
            .parent
            .map_or(states[from_state].arrival, |(_, depart)| depart);
        let from = query.roadmap.point(states[from_state].vertex);
        let to = query.roadmap.point(states[to_state].vertex);
        if depart > states[from_state].arrival {
            points.push(TimedPoint {
                t: depart,
                point: from,
            });
        }
        points.push(TimedPoint {
            t: states[to_state].arrival,
            point: to,
        });
        vertices.push(states[to_state].vertex);
        length += distance(from, to);
    }
    let arrival_time = states[goal_state].arrival;
    let motion = Motion::new(points).unwrap_or_else(|| Motion::parked(query.roadmap.point(query.start)));
    TimedPlan {
        motion,
        vertices,
        arrival_time,
        wait_time: (arrival_time - query.departure - length / query.speed).max(0.0),
        length,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::closest_approach;
    use crate::coordination::safe_intervals::MovingDisc;
    use crate::deadline::NO_DEADLINE;
    use crate::geometry::p;
    use crate::graph::Roadmap;

    /// A corridor along y = 0 from x = 0 to x = 10 with a side pocket at (7, 2).
    fn corridor_with_pocket() -> Roadmap {
        let mut roadmap = Roadmap::new(vec![p(0.0, 0.0), p(7.0, 0.0), p(10.0, 0.0), p(7.0, 2.0)]);
        for (a, b) in [(0, 1), (1, 2), (1, 3)] {
            let weight = distance(roadmap.point(a), roadmap.point(b));
            roadmap.add_edge(a, b, weight);
        }
        roadmap
    }

    fn query<'a>(roadmap: &'a Roadmap, start: usize, goal: usize) -> SippQuery<'a> {
        SippQuery {
            roadmap,
            start,
            goal,
            radius: 0.4,
            speed: 1.0,
            departure: 0.0,
            goal_hold: f64::INFINITY,
            margin: 0.1,
            max_expansions: 10_000,
            heuristic_weight: 1.0,
            deadline: &NO_DEADLINE,
        }
    }

    #[test]
    fn alone_the_robot_drives_straight_to_the_goal() {
        let roadmap = corridor_with_pocket();
        let plan = plan_earliest_arrival(&query(&roadmap, 0, 2), &[]).unwrap();
        assert!((plan.arrival_time - 10.0).abs() < 1e-9);
        assert_eq!(plan.vertices, vec![0, 1, 2]);
        assert_eq!(plan.wait_time, 0.0);
    }

    #[test]
    fn head_on_swap_steps_into_the_pocket() {
        let roadmap = corridor_with_pocket();
        let first = plan_earliest_arrival(&query(&roadmap, 0, 2), &[]).unwrap();
        let reserved = [MovingDisc::for_ever(first.motion.clone(), 0.4)];
        let second = plan_earliest_arrival(&query(&roadmap, 2, 0), &reserved).unwrap();
        assert!(
            second.vertices.contains(&3),
            "must give way in the pocket: {:?}",
            second.vertices
        );
        let approach = closest_approach(&first.motion, &second.motion);
        assert!(approach.distance >= 0.9, "{approach:?}");
        assert!(second.motion.max_speed() <= 1.0 + 1e-9);
    }

    #[test]
    fn a_departure_blocked_by_a_robot_arriving_later_waits_for_it_too() {
        // One edge of 5 m at 1 m/s, reach 0.9 m. Robot `a` stands on its middle until t = 24
        // (departures up to about 22.5 s blocked); robot `b` comes onto it at t = 25.3 and stays
        // until t = 60, its pieces starting more than a traversal after `a`'s last blocked
        // departure: a departure at 22.5 s clears `a` and drives into `b`.
        let mut edge = Roadmap::new(vec![p(0.0, 0.0), p(5.0, 0.0)]);
        edge.add_edge(0, 1, 5.0);
        let at = |t: f64, x: f64, y: f64| TimedPoint { t, point: p(x, y) };
        let a = Motion::new(vec![at(0.0, 2.5, 0.0), at(24.0, 2.5, 0.0), at(24.5, 2.5, 10.0)]).unwrap();
        let b = Motion::new(vec![
            at(0.0, 2.5, 30.0),
            at(25.2, 2.5, 30.0),
            at(25.3, 2.5, 0.0),
            at(60.0, 2.5, 0.0),
            at(61.0, 2.5, 30.0),
        ])
        .unwrap();
        let reserved = [
            MovingDisc::for_ever(a.clone(), 0.4),
            MovingDisc::for_ever(b.clone(), 0.4),
        ];
        let plan = plan_earliest_arrival(&query(&edge, 0, 1), &reserved).unwrap();
        for other in [&a, &b] {
            let approach = closest_approach(&plan.motion, other);
            assert!(approach.distance >= 0.9 - 1e-9, "{approach:?}");
        }
        assert!(
            plan.arrival_time > 60.0,
            "departs before b leaves: {}",
            plan.arrival_time
        );
        assert!(
            plan.arrival_time < 64.0,
            "waits longer than b stays: {}",
            plan.arrival_time
        );
    }

    #[test]
    fn goal_occupied_forever_is_a_failure() {
        let roadmap = corridor_with_pocket();
        let parked = [MovingDisc::for_ever(Motion::parked(p(10.0, 0.0)), 0.4)];
        assert_eq!(
            plan_earliest_arrival(&query(&roadmap, 0, 2), &parked),
            Err(SippFailure::NoConflictFreePath)
        );
    }

    #[test]
    fn start_run_over_before_departure_is_reported() {
        let roadmap = corridor_with_pocket();
        let passing = Motion::new(vec![
            TimedPoint {
                t: 0.0,
                point: p(-3.0, 0.0),
            },
            TimedPoint {
                t: 6.0,
                point: p(3.0, 0.0),
            },
        ])
        .unwrap();
        let reserved = [MovingDisc::for_ever(passing, 0.4)];
        let mut late = query(&roadmap, 0, 2);
        late.departure = 5.0;
        assert_eq!(
            plan_earliest_arrival(&late, &reserved),
            Err(SippFailure::StartOccupied)
        );
    }

    #[test]
    fn a_robot_planned_between_two_planned_against_it_finds_its_own_route_again() {
        // One lane, vertices 1 m apart; reach 0.9 m. The leader stands at x = 4 until t = 2, the
        // middle robot queues behind it and follows it as closely as allowed, the last one
        // queues behind the middle one and follows it as closely: the middle robot's window is
        // its own departures and nothing more.
        let mut lane = Roadmap::new((0..=12).map(|x| p(f64::from(x), 0.0)).collect());
        for x in 0..12 {
            lane.add_edge(x, x + 1, 1.0);
        }
        let mut leader_query = query(&lane, 4, 12);
        leader_query.departure = 2.0;
        let leader = plan_earliest_arrival(&leader_query, &[]).unwrap();
        let leader = MovingDisc::for_ever(leader.motion, 0.4);
        let middle = plan_earliest_arrival(&query(&lane, 2, 11), std::slice::from_ref(&leader)).unwrap();
        assert!(middle.wait_time > 0.5, "the middle robot queues: {middle:?}");
        let middle_disc = MovingDisc::for_ever(middle.motion.clone(), 0.4);
        let last = plan_earliest_arrival(&query(&lane, 1, 10), &[leader.clone(), middle_disc]).unwrap();
        assert!(last.wait_time > 0.5, "the last robot queues: {last:?}");
        let last = MovingDisc::for_ever(last.motion, 0.4);

        let again = plan_earliest_arrival(&query(&lane, 2, 11), &[leader, last]);
        let again = again.expect("its own route is still free");
        assert!(
            (again.arrival_time - middle.arrival_time).abs() < 1e-5,
            "{} against {}",
            again.arrival_time,
            middle.arrival_time
        );
    }

    /// A 6 × 6 grid roadmap 1 m apart.
    fn grid() -> Roadmap {
        let mut roadmap = Roadmap::new((0..36).map(|i| p((i % 6) as f64, (i / 6) as f64)).collect());
        for i in 0..36 {
            if i % 6 < 5 {
                roadmap.add_edge(i, i + 1, 1.0);
            }
            if i < 30 {
                roadmap.add_edge(i, i + 6, 1.0);
            }
        }
        roadmap
    }

    #[test]
    fn weighted_plans_keep_clear_and_arrive_within_the_weight() {
        let roadmap = grid();
        // Robots planned one after another corner to corner and across, each against the others.
        let trips = [(0, 35), (35, 0), (5, 30), (30, 5), (2, 33), (12, 17), (20, 15)];
        let mut reserved: Vec<MovingDisc> = Vec::new();
        for (start, goal) in trips {
            let mut exact = query(&roadmap, start, goal);
            exact.radius = 0.3;
            let best = plan_earliest_arrival(&exact, &reserved).expect("an exact plan");
            for weight in [1.5, 3.0] {
                let weighted = plan_earliest_arrival(
                    &SippQuery {
                        heuristic_weight: weight,
                        ..exact
                    },
                    &reserved,
                )
                .expect("a weighted plan");
                assert!(weighted.arrival_time >= best.arrival_time - 1e-9);
                assert!(weighted.arrival_time <= weight * best.arrival_time + 1e-9);
                for other in &reserved {
                    let gap = closest_approach(&weighted.motion, &other.motion).distance;
                    assert!(gap >= 0.3 + other.radius + 0.1 - 1e-9, "{gap}");
                }
            }
            reserved.push(MovingDisc::for_ever(best.motion, 0.3));
        }
    }

    #[test]
    fn a_goal_taken_for_good_fails_without_a_search() {
        let roadmap = grid();
        let parked = [MovingDisc::for_ever(Motion::parked(p(5.0, 5.0)), 0.3)];
        let mut blocked = query(&roadmap, 0, 35);
        blocked.max_expansions = 0;
        // With no expansion allowed, only the up-front check can tell the goal is taken.
        assert_eq!(
            plan_earliest_arrival(&blocked, &parked),
            Err(SippFailure::NoConflictFreePath)
        );
    }
}
