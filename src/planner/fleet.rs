//! The roadmap each robot of a fleet moves on, and sequential space-time reservations on them.
//!
//! MRPP robots move on the visibility graph of their configuration space with start and goal
//! attached; CA and OCA robots on their reduced graph (every visible edge evaluated), or on the
//! visibility graph they fell back to. The reservation planner ([`plan_fleet_among`]) minimises
//! each robot's arrival time on that roadmap, so a CA/OCA robot may leave its single-robot path
//! for another route of the same reduced graph when that one arrives earlier.

use super::central::{path_is_free, GOAL, START};
use super::{PreparedScenario, Route};
use crate::coordination::motion::Motion;
use crate::coordination::prioritized::{plan_fleet_among, FleetMember, FleetSettings, SequencePolicy};
use crate::coordination::safe_intervals::MovingDisc;
use crate::coordination::sipp::{SippFailure, TimedPlan};
use crate::graph::Roadmap;
use crate::scenario::{Algorithm, Robot, Scenario, Sequence};

/// A roadmap with the robot's start and goal vertices.
#[derive(Debug, Clone)]
pub struct RobotRoadmap {
    pub roadmap: Roadmap,
    pub start: usize,
    pub goal: usize,
    /// A lower bound on edge cost per metre of edge length (1 for length weights, OCA's α on its
    /// reduced graph), for the A* heuristic.
    pub cost_per_metre: f64,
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
}

impl FleetRun {
    /// Every robot on its own route, in input order.
    pub fn independent(robots: usize) -> Self {
        Self {
            robots: vec![Coordinated::Independent; robots],
            sequence: (0..robots).collect(),
            restarts: 0,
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
    }
}

/// The roadmap robot `index` of a prepared scenario moves on; `None` when its route found no path
/// (the robot is unreachable).
pub fn robot_roadmap(
    scenario: &Scenario,
    prepared: &PreparedScenario,
    index: usize,
    route: &Route,
) -> Option<RobotRoadmap> {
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
                roadmap: reduced.roadmap.clone(),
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
    let query = space
        .visibility_graph()
        .query_roadmap(space.cspace(), robot.start, robot.goal)?;
    Some(RobotRoadmap {
        roadmap: query.roadmap,
        start: query.start,
        goal: query.goal,
        cost_per_metre: 1.0,
    })
}

/// Plans the fleet with sequential space-time reservations: robots with a roadmap are planned in
/// the scenario's sequence, each against those before it; robots without one stand at their
/// starts throughout and are avoided.
pub fn reserve(scenario: &Scenario, roadmaps: &[Option<RobotRoadmap>]) -> FleetRun {
    let mut member_of = Vec::new();
    let mut members = Vec::new();
    let mut parked = Vec::new();
    for (index, (robot, roadmap)) in scenario.robots.iter().zip(roadmaps).enumerate() {
        match roadmap {
            Some(roadmap) => {
                member_of.push(index);
                members.push(member(robot, roadmap));
            }
            None => parked.push(MovingDisc {
                motion: Motion::parked(robot.start),
                radius: robot.radius,
            }),
        }
    }
    let outcome = plan_fleet_among(&members, &parked, &fleet_settings(scenario));
    let mut robots = vec![Coordinated::Independent; scenario.robots.len()];
    for (member, plan) in outcome.plans.into_iter().enumerate() {
        if let Some(plan) = plan {
            robots[member_of[member]] = Coordinated::Timed(plan);
        }
    }
    for (member, failure) in outcome.failures {
        robots[member_of[member]] = Coordinated::Failed(failure_reason(failure));
    }
    FleetRun {
        robots,
        sequence: outcome
            .sequence
            .into_iter()
            .map(|member| member_of[member])
            .collect(),
        restarts: outcome.restarts,
    }
}

fn member<'a>(robot: &'a Robot, roadmap: &'a RobotRoadmap) -> FleetMember<'a> {
    FleetMember {
        id: &robot.id,
        roadmap: &roadmap.roadmap,
        start: roadmap.start,
        goal: roadmap.goal,
        radius: robot.radius,
        speed: robot.speed,
        departure: robot.departure,
    }
}

fn failure_reason(failure: SippFailure) -> String {
    format!("no plan keeps clear of the other robots' reservations, also after restarts: {failure}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::closest_approach;
    use crate::planner::{plan_robot_with, prepare, EdgeEvaluation, RequestSpaces};
    use crate::sample_maps::paper_scenario;

    fn roadmaps(scenario: &Scenario) -> Vec<Option<RobotRoadmap>> {
        let prepared = prepare(scenario, &RequestSpaces::new()).unwrap();
        (0..scenario.robots.len())
            .map(|index| {
                let route = plan_robot_with(
                    &scenario.robots[index],
                    scenario.algorithm,
                    &scenario.parameters,
                    &prepared.robots[index],
                    EdgeEvaluation::All,
                );
                robot_roadmap(scenario, &prepared, index, &route)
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
            let run = reserve(&scenario, &roadmaps(&scenario));
            let mut sequence = run.sequence.clone();
            sequence.sort_unstable();
            assert_eq!(sequence, vec![0, 1, 2, 3, 4], "{algorithm:?}");
            let plans: Vec<&TimedPlan> = run
                .robots
                .iter()
                .map(|robot| match robot {
                    Coordinated::Timed(plan) => plan,
                    other => panic!("{algorithm:?}: {other:?}"),
                })
                .collect();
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
    fn a_robot_without_a_roadmap_is_avoided_where_it_stands() {
        let mut scenario = paper_scenario();
        scenario.algorithm = Algorithm::Mrpp;
        let mut maps = roadmaps(&scenario);
        maps[0] = None;
        let run = reserve(&scenario, &maps);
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
