//! Prioritized planning: robots are planned one at a time, each with SIPP against the reserved
//! motions of those planned before it. A robot that cannot be planned is moved to the front and
//! planning restarts (bounded); robots that still fail are reported and stay parked at their
//! starts, where the others avoid them.

use super::history::lambda2_history;
use super::motion::Motion;
use super::safe_intervals::MovingDisc;
use super::sipp::{plan_earliest_arrival, SippFailure, SippQuery, TimedPlan};
use crate::geometry::distance;
use crate::graph::{QueryRoadmap, Roadmap};
use crate::scenario::Robot;

/// One robot of the fleet with the roadmap it moves on (vertices free for its radius).
#[derive(Debug, Clone, Copy)]
pub struct FleetMember<'a> {
    pub id: &'a str,
    pub roadmap: &'a Roadmap,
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
    pub fn departing_now(robot: &'a Robot, query: &'a QueryRoadmap) -> Self {
        Self {
            id: &robot.id,
            roadmap: &query.roadmap,
            start: query.start,
            goal: query.goal,
            radius: robot.radius,
            speed: robot.speed,
            departure: 0.0,
        }
    }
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
    /// planned held at their starts); ties by longer straight-line distance, then id.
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
}

/// Outcome of planning a fleet.
#[derive(Debug, Clone, PartialEq)]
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

fn plan_member(
    member: &FleetMember<'_>,
    reserved: &[MovingDisc],
    settings: &FleetSettings,
) -> Result<TimedPlan, SippFailure> {
    plan_earliest_arrival(&SippQuery {
        roadmap: member.roadmap,
        start: member.start,
        goal: member.goal,
        radius: member.radius,
        speed: member.speed,
        departure: member.departure,
        margin: settings.separation_margin,
        reserved,
        max_expansions: settings.max_expansions,
    })
}

/// Minimum λ2 of the team when `planned` robots follow their plans and all others wait at their
/// starts.
fn team_min_lambda2(
    members: &[FleetMember<'_>],
    motions: &[Option<Motion>],
    settings: &FleetSettings,
) -> f64 {
    let parked: Vec<Motion> = members.iter().map(parked_at_start).collect();
    let all: Vec<&Motion> = motions
        .iter()
        .zip(&parked)
        .map(|(motion, parked)| motion.as_ref().unwrap_or(parked))
        .collect();
    lambda2_history(&all, settings.communication_range, settings.lambda2_step, 0.0).min_lambda2
}

/// Plans every member in sequence against the reservations of those before it.
///
/// A robot that still fails once the restarts are used up is given up: it stays parked at its
/// start for the whole plan, so planning starts over with it reserved there from the beginning
/// (robots planned before it in an attempt might otherwise drive through it). Every attempt
/// either uses a restart or gives up one more robot, so this ends.
pub fn plan_fleet(members: &[FleetMember<'_>], settings: &FleetSettings) -> FleetOutcome {
    plan_fleet_among(members, &[], settings)
}

/// [`plan_fleet`] around `parked` bodies that are not planned but occupy the floor all along
/// (robots that cannot reach their goals, standing at their starts).
pub fn plan_fleet_among(
    members: &[FleetMember<'_>],
    parked: &[MovingDisc],
    settings: &FleetSettings,
) -> FleetOutcome {
    let mut front: Vec<usize> = Vec::new();
    let mut given_up: Vec<(usize, SippFailure)> = Vec::new();
    let mut restarts = 0;
    loop {
        let mut attempt = plan_in_order(members, parked, settings, &front, &given_up);
        let Some(&(member, failure)) = attempt.failures.first() else {
            attempt.failures = given_up;
            return FleetOutcome { restarts, ..attempt };
        };
        if restarts < settings.max_restarts && front.first().is_none_or(|&m| m != member) {
            front.retain(|&m| m != member);
            front.insert(0, member);
            restarts += 1;
        } else {
            front.retain(|&m| m != member);
            given_up.push((member, failure));
        }
    }
}

/// One attempt: the `parked` bodies and the `given_up` robots parked at their starts throughout, members in `front`
/// first (in that order), then the rest by the policy. Reports only new failures.
fn plan_in_order(
    members: &[FleetMember<'_>],
    parked: &[MovingDisc],
    settings: &FleetSettings,
    front: &[usize],
    given_up: &[(usize, SippFailure)],
) -> FleetOutcome {
    let n = members.len();
    let is_given_up = |member: usize| given_up.iter().any(|&(m, _)| m == member);
    let mut plans: Vec<Option<TimedPlan>> = vec![None; n];
    let mut motions: Vec<Option<Motion>> = vec![None; n];
    let mut reserved: Vec<MovingDisc> = parked.to_vec();
    reserved.extend(given_up.iter().map(|&(member, _)| MovingDisc {
        motion: parked_at_start(&members[member]),
        radius: members[member].radius,
    }));
    let mut failures = Vec::new();
    let mut sequence = Vec::new();
    let mut remaining: Vec<usize> = (0..n)
        .filter(|&m| !front.contains(&m) && !is_given_up(m))
        .collect();
    match settings.sequence {
        SequencePolicy::Given | SequencePolicy::Lambda2 => {}
        SequencePolicy::LongestFirst => remaining.sort_by(|&a, &b| {
            straight_line(&members[b])
                .total_cmp(&straight_line(&members[a]))
                .then(members[a].id.cmp(members[b].id))
        }),
    }
    let mut queue: Vec<usize> = front.to_vec();
    loop {
        let (member, planned) = if let Some(member) = queue.first().copied() {
            queue.remove(0);
            (member, plan_member(&members[member], &reserved, settings))
        } else if remaining.is_empty() {
            break;
        } else if settings.sequence == SequencePolicy::Lambda2 {
            pick_by_lambda2(members, settings, &reserved, &motions, &mut remaining)
        } else {
            let member = remaining.remove(0);
            (member, plan_member(&members[member], &reserved, settings))
        };
        sequence.push(member);
        match planned {
            Ok(plan) => {
                reserved.push(MovingDisc {
                    motion: plan.motion.clone(),
                    radius: members[member].radius,
                });
                motions[member] = Some(plan.motion.clone());
                plans[member] = Some(plan);
            }
            Err(failure) => {
                reserved.push(MovingDisc {
                    motion: parked_at_start(&members[member]),
                    radius: members[member].radius,
                });
                failures.push((member, failure));
            }
        }
    }
    FleetOutcome {
        plans,
        failures,
        sequence,
        restarts: 0,
    }
}

/// Plans every remaining candidate and keeps the one whose plan leaves the highest team λ2.
fn pick_by_lambda2(
    members: &[FleetMember<'_>],
    settings: &FleetSettings,
    reserved: &[MovingDisc],
    motions: &[Option<Motion>],
    remaining: &mut Vec<usize>,
) -> (usize, Result<TimedPlan, SippFailure>) {
    let mut best: Option<(usize, f64, Result<TimedPlan, SippFailure>)> = None;
    for (position, &member) in remaining.iter().enumerate() {
        let planned = plan_member(&members[member], reserved, settings);
        let score = match &planned {
            Ok(plan) => {
                let mut trial = motions.to_vec();
                trial[member] = Some(plan.motion.clone());
                team_min_lambda2(members, &trial, settings)
            }
            Err(_) => f64::NEG_INFINITY,
        };
        let better = match &best {
            None => true,
            Some((current_position, current_score, _)) => {
                let current = remaining[*current_position];
                score > *current_score + 1e-12
                    || ((score - *current_score).abs() <= 1e-12
                        && (straight_line(&members[member]) > straight_line(&members[current])
                            || (straight_line(&members[member]) == straight_line(&members[current])
                                && members[member].id < members[current].id)))
            }
        };
        if better {
            best = Some((position, score, planned));
        }
    }
    let (position, _, planned) = best.expect("remaining is not empty");
    (remaining.remove(position), planned)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::closest_approach;
    use crate::geometry::Point;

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

    fn settings(sequence: SequencePolicy) -> FleetSettings {
        FleetSettings {
            separation_margin: 0.1,
            max_restarts: 4,
            sequence,
            communication_range: 5.0,
            lambda2_step: 0.5,
            max_expansions: 50_000,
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
            .map(|(id, (start, goal))| FleetMember {
                id,
                roadmap: &roadmap,
                start,
                goal,
                radius: 0.3,
                speed: 1.0,
                departure: 0.0,
            })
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
    fn a_blocked_robot_is_reported_and_the_others_planned() {
        let roadmap = grid_roadmap(3, 1.0);
        let members = [
            FleetMember {
                id: "A",
                roadmap: &roadmap,
                start: 0,
                goal: 8,
                radius: 0.3,
                speed: 1.0,
                departure: 0.0,
            },
            FleetMember {
                id: "B",
                roadmap: &roadmap,
                start: 2,
                goal: 8,
                radius: 0.3,
                speed: 1.0,
                departure: 0.0,
            },
        ];
        let outcome = plan_fleet(&members, &settings(SequencePolicy::Given));
        assert_eq!(outcome.failures.len(), 1);
        assert_eq!(outcome.plans.iter().filter(|p| p.is_some()).count(), 1);
        assert!(outcome.restarts >= 1);
    }
}
