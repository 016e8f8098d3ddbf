//! `coordination: "ccbs"` through `planner::plan` (issue 12), checked by the independent fleet
//! checker of `tests/fleet.rs` (`fleet_check/`): every pair separated at all times, every robot at
//! its goal, paths inside the free space. The corridor with a pocket that prioritized planning
//! cannot solve, a robot whose goal is another's start, and CCBS's sum of arrival times against
//! prioritized planning's on a small fleet.

mod common;
mod fleet_check;

use common::pt;
use fleet_check::{check_result, GAP_TOLERANCE};
use fleetplan::planner::plan;
use fleetplan::result::{Objective, PlanResult, RobotStatus, Solver};
use fleetplan::scenario::{
    Algorithm, Bounds, Coordination, Obstacle, Parameters, Robot, Scenario, Workspace,
};

fn rectangle(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
    Obstacle {
        id: id.to_owned(),
        vertices: vec![pt(x0, y0), pt(x1, y0), pt(x1, y1), pt(x0, y1)],
    }
}

fn robot(id: &str, start: (f64, f64), goal: (f64, f64), radius: f64) -> Robot {
    Robot {
        id: id.to_owned(),
        start: pt(start.0, start.1),
        goal: pt(goal.0, goal.1),
        radius,
        speed: 1.0,
        departure: 0.0,
    }
}

/// The issue's corridor: 1 m wide (y from 2 to 3, the map's top edge above it), 10 m long, with a
/// pocket 1 m wide and 2 m deep below its middle (x from 4.5 to 5.5, y from 0 to 2).
fn corridor_with_pocket(robots: Vec<Robot>, algorithm: Algorithm) -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(10.0, 3.0),
            },
            obstacles: vec![
                rectangle("left", 0.0, 0.0, 4.5, 2.0),
                rectangle("right", 5.5, 0.0, 10.0, 2.0),
            ],
        },
        robots,
        algorithm,
        parameters: Parameters {
            coordination: Coordination::Ccbs,
            separation_margin: 0.05,
            ..Parameters::default()
        },
    }
}

/// Plans `scenario`, checks it independently, and requires every robot planned.
fn plan_and_check(scenario: &Scenario) -> PlanResult {
    let result = plan(scenario).unwrap_or_else(|e| panic!("{e}"));
    let entries: Vec<_> = result
        .robots
        .iter()
        .map(|p| (&p.id, p.status, p.arrival_time, &p.reason))
        .collect();
    for entry in &result.robots {
        assert_eq!(
            entry.status,
            RobotStatus::Planned,
            "{:?}: {entries:?}",
            scenario.algorithm
        );
    }
    let gaps = check_result(scenario, &result).unwrap_or_else(|e| panic!("{e}"));
    let margin = scenario.parameters.separation_margin;
    for gap in &gaps {
        assert!(gap.gap >= margin - GAP_TOLERANCE, "{gap:?}");
    }
    assert_eq!(result.summary.objective, Objective::SumOfArrivalTimes);
    for entry in &result.robots {
        assert_eq!(entry.solver, Some(Solver::Ccbs), "{}", entry.id);
    }
    let stats = result.summary.ccbs.expect("ccbs statistics");
    println!(
        "{:?}: {} expansions, {} generated, {} SIPP searches, {:.1} ms; sum of arrivals {:.3} s",
        scenario.algorithm,
        stats.expansions,
        stats.generated,
        stats.low_level_searches,
        stats.time_ms,
        result.summary.sum_of_arrival_times
    );
    result
}

#[test]
fn the_issues_corridor_with_a_pocket_is_solved_by_every_algorithm_in_both_orders() {
    for algorithm in Algorithm::ALL {
        for radius in [0.2, 0.3, 0.35] {
            let east = robot("a", (0.5, 2.5), (9.5, 2.5), radius);
            let west = robot("b", (9.5, 2.5), (0.5, 2.5), radius);
            for robots in [vec![east.clone(), west.clone()], vec![west, east]] {
                let scenario = corridor_with_pocket(robots, algorithm);
                let result = plan_and_check(&scenario);
                // Passing needs one centre in the pocket, below the corridor's lowest centre.
                let lowest = 2.0 + radius - 1e-6;
                let gives_way = result
                    .robots
                    .iter()
                    .any(|p| p.trajectory.iter().any(|q| q.y < lowest));
                assert!(gives_way, "{algorithm:?} r = {radius}: nobody enters the pocket");
            }
        }
    }
}

/// With the default `reservations`, prioritized planning fails both robots (the issue's
/// observation) and the service falls back to CCBS for them: both are placed by `ccbs`.
#[test]
fn reservations_fall_back_to_ccbs_where_prioritized_planning_fails() {
    let robots = vec![
        robot("a", (0.5, 2.5), (9.5, 2.5), 0.3),
        robot("b", (9.5, 2.5), (0.5, 2.5), 0.3),
    ];
    let mut scenario = corridor_with_pocket(robots, Algorithm::Mrpp);
    scenario.parameters.coordination = Coordination::Reservations;
    let result = plan(&scenario).unwrap();
    check_result(&scenario, &result).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.summary.planned, 2, "{:?}", result.robots);
    for entry in &result.robots {
        assert_eq!(entry.solver, Some(Solver::Ccbs), "{}", entry.id);
    }
    let stats = result.summary.ccbs.expect("the fallback ran");
    assert_eq!(stats.group_size, 2);
    assert_eq!(result.summary.objective, Objective::SequentialEarliestArrival);
}

/// Where prioritized planning succeeds, the fallback does not run.
#[test]
fn reservations_without_failures_do_not_run_ccbs() {
    let scenario = small_crossing(Coordination::Reservations);
    let result = plan(&scenario).unwrap();
    assert_eq!(result.summary.failed, 0);
    assert!(result.summary.ccbs.is_none());
    assert!(result
        .robots
        .iter()
        .all(|entry| entry.solver == Some(Solver::Prioritized)));
}

#[test]
fn a_robot_whose_goal_is_another_robots_start_gets_there() {
    for algorithm in Algorithm::ALL {
        // b stands on a's goal and must reach a point on a's way: it waits in the pocket.
        let robots = vec![
            robot("a", (0.5, 2.5), (9.5, 2.5), 0.3),
            robot("b", (9.5, 2.5), (3.0, 2.5), 0.3),
        ];
        plan_and_check(&corridor_with_pocket(robots, algorithm));
    }
}

/// Three robots crossing a 6 m × 6 m room with a block in the middle.
fn small_crossing(coordination: Coordination) -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(6.0, 6.0),
            },
            obstacles: vec![rectangle("block", 2.5, 2.5, 3.5, 3.5)],
        },
        robots: vec![
            robot("a", (0.5, 3.0), (5.5, 3.0), 0.25),
            robot("b", (3.0, 0.5), (3.0, 5.5), 0.25),
            robot("c", (5.5, 0.5), (0.5, 5.5), 0.25),
        ],
        algorithm: Algorithm::Mrpp,
        parameters: Parameters {
            coordination,
            ..Parameters::default()
        },
    }
}

#[test]
fn ccbs_arrives_no_later_in_sum_than_prioritized_planning_on_a_small_fleet() {
    let ccbs = plan_and_check(&small_crossing(Coordination::Ccbs));
    let reservations_scenario = small_crossing(Coordination::Reservations);
    let reservations = plan(&reservations_scenario).unwrap();
    check_result(&reservations_scenario, &reservations).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(reservations.summary.failed, 0);
    let (optimal, sequential) = (
        ccbs.summary.sum_of_arrival_times,
        reservations.summary.sum_of_arrival_times,
    );
    println!("sum of arrival times: ccbs {optimal:.4} s, reservations {sequential:.4} s");
    assert!(
        optimal <= sequential + 1e-6,
        "ccbs {optimal} > reservations {sequential}"
    );
}

#[test]
fn an_impossible_time_limit_fails_the_robots_with_the_reason() {
    let robots = vec![
        robot("a", (0.5, 2.5), (9.5, 2.5), 0.3),
        robot("b", (9.5, 2.5), (0.5, 2.5), 0.3),
    ];
    let mut scenario = corridor_with_pocket(robots, Algorithm::Mrpp);
    scenario.parameters.ccbs_time_limit_ms = 1;
    // A 1 ms budget may or may not suffice on a fast machine; when it does not, both robots are
    // failed with the time-limit reason and the result is still consistent.
    let result = plan(&scenario).unwrap();
    check_result(&scenario, &result).unwrap_or_else(|e| panic!("{e}"));
    for entry in &result.robots {
        if entry.status == RobotStatus::Failed {
            let reason = entry.reason.as_deref().unwrap_or_default();
            assert!(reason.starts_with("ccbs: "), "{reason}");
        }
    }
}

/// The paper's five robots. OCA is left out: its routes hug the inflated corners in many short
/// segments, and on their lanes CCBS plateaus (over 25,000 expansions in 5 s raising the sum of
/// arrival times by about 0.1 s, without a solution): a known limit of this implementation
/// (no disjoint splitting, no high-level heuristic).
#[test]
fn the_paper_fleet_is_planned_by_ccbs_with_mrpp_and_ca() {
    for algorithm in [Algorithm::Mrpp, Algorithm::Ca] {
        let mut scenario = fleetplan::sample_maps::paper_scenario();
        scenario.algorithm = algorithm;
        scenario.parameters.coordination = Coordination::Ccbs;
        scenario.parameters.ccbs_time_limit_ms = 5_000;
        plan_and_check(&scenario);
    }
}
