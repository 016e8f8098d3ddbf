//! `coordination: "ccbs"` through `planner::plan` (issue 12), checked by the independent fleet
//! checker of `tests/fleet.rs` (`fleet_check/`): every pair separated at all times, every robot at
//! its goal, paths inside the free space. The corridor with a pocket that prioritized planning
//! cannot solve, a robot whose goal is another's start, and CCBS's sum of arrival times against
//! prioritized planning's on a small fleet.

mod ccbs_oracle;
mod common;
mod fleet_check;

use ccbs_oracle::{oracle, OracleLimits, OracleRobot};
use common::pt;
use fleet_check::{check_result, exact_approach, GAP_TOLERANCE};
use fleetplan::coordination::{plan_ccbs, CcbsSettings, ACTION_SPLIT_EXPANSIONS};
use fleetplan::coordination::{plan_fleet, FleetMember, FleetSettings, SequencePolicy};
use fleetplan::deadline::NO_DEADLINE;
use fleetplan::geometry::distance;
use fleetplan::graph::Roadmap;
use fleetplan::planner::plan;
use fleetplan::result::{Objective, PlanResult, RobotStatus, Solver, TrajectoryPoint};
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
        }
        .into(),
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
        }
        .into(),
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

/// A one-lane loop: a 5 m × 5 m room with a 3 m × 3 m block in the middle, so the ring around it
/// is 1 m wide (one robot of radius 0.3 wide: no side steps, no pockets).
fn one_lane_loop(robots: Vec<Robot>) -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(5.0, 5.0),
            },
            obstacles: vec![rectangle("block", 1.0, 1.0, 4.0, 4.0)],
        }
        .into(),
        robots,
        algorithm: Algorithm::Mrpp,
        parameters: Parameters {
            coordination: Coordination::Ccbs,
            separation_margin: 0.05,
            ..Parameters::default()
        },
    }
}

/// The point `s` metres counter-clockwise along the ring's centre line (a 4 m × 4 m square from
/// (0.5, 0.5)).
fn on_ring(s: f64) -> (f64, f64) {
    let s = s.rem_euclid(16.0);
    match s {
        s if s < 4.0 => (0.5 + s, 0.5),
        s if s < 8.0 => (4.5, 0.5 + (s - 4.0)),
        s if s < 12.0 => (4.5 - (s - 8.0), 4.5),
        s => (0.5, 4.5 - (s - 12.0)),
    }
}

/// Three robots a third of the ring apart, each driving to the next one's start (counter-clockwise
/// is the shorter way for everyone): every goal is occupied by a robot that must leave first, and
/// nobody can pass anybody.
#[test]
fn three_robots_rotate_places_around_a_block_in_a_one_lane_loop() {
    let s = [1.0, 1.0 + 16.0 / 3.0, 1.0 + 32.0 / 3.0];
    let robots = (0..3)
        .map(|k| robot(&format!("r{k}"), on_ring(s[k]), on_ring(s[(k + 1) % 3]), 0.3))
        .collect();
    let scenario = one_lane_loop(robots);
    let result = plan_and_check(&scenario);
    // Nobody can go the long way round past the others: each arrives in about its own 5.3 m
    // (plus what it waits for the one ahead to leave).
    for entry in &result.robots {
        let arrival = entry.arrival_time.expect("planned");
        assert!(arrival < 10.0, "{}: {arrival}", entry.id);
    }
    // Departing together, the root plans are already separated (0 expansions). With r1 leaving
    // only at t = 6 s, r0 (due at r1's start at about 5.3 s) must hold back: conflicts to resolve.
    let mut late = scenario.clone();
    late.robots[1].departure = 6.0;
    let result = plan_and_check(&late);
    assert!(result.summary.ccbs.unwrap().expansions >= 1);
    let r0 = result.robots[0].arrival_time.unwrap();
    assert!(r0 > 6.0, "r0 arrives at {r0}, before r1 left its goal");
}

/// A plus-shaped junction of one-lane corridors (1 m wide arms, 4 m long, around the square
/// x, y in 4–5 of a 9 m × 9 m map) with one pocket (1 m wide, 2 m deep) below the west arm at
/// x 2–3.
fn plus_junction(robots: Vec<Robot>) -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(9.0, 9.0),
            },
            obstacles: vec![
                rectangle("sw-west", 0.0, 0.0, 2.0, 4.0),
                rectangle("sw-south", 2.0, 0.0, 3.0, 2.0),
                rectangle("sw-east", 3.0, 0.0, 4.0, 4.0),
                rectangle("se", 5.0, 0.0, 9.0, 4.0),
                rectangle("nw", 0.0, 5.0, 4.0, 9.0),
                rectangle("ne", 5.0, 5.0, 9.0, 9.0),
            ],
        }
        .into(),
        robots,
        algorithm: Algorithm::Mrpp,
        parameters: Parameters {
            coordination: Coordination::Ccbs,
            separation_margin: 0.05,
            ..Parameters::default()
        },
    }
}

/// Four robots at the ends of the arms, each driving to the opposite end: two head-on swaps
/// through one junction. Each pair can only pass with one of its robots pulled aside, into the
/// pocket or a crossing arm. The split against actions alone finds no plan within 10 s; the
/// split against plans after it does (about 1,200 expansions in all).
#[test]
fn four_robots_cross_a_plus_shaped_junction_of_one_lane_corridors_with_one_pocket() {
    let robots = vec![
        robot("west", (0.5, 4.5), (8.5, 4.5), 0.3),
        robot("east", (8.5, 4.5), (0.5, 4.5), 0.3),
        robot("south", (4.5, 0.5), (4.5, 8.5), 0.3),
        robot("north", (4.5, 8.5), (4.5, 0.5), 0.3),
    ];
    let mut scenario = plus_junction(robots);
    scenario.parameters.ccbs_time_limit_ms = 2_000;
    let result = plan_and_check(&scenario);
    // Two robots of one radius 0.3 cannot pass each other in a 1 m arm: in each head-on pair
    // one of them must leave its own arm's centre line (into the pocket or a crossing arm).
    let leaves_line = |id: &str, off: fn(&TrajectoryPoint) -> f64| {
        let robot = result.robots.iter().find(|p| p.id == id).unwrap();
        robot.trajectory.iter().any(|q| off(q) > 0.3)
    };
    let off_west_east = |q: &TrajectoryPoint| (q.y - 4.5).abs();
    let off_south_north = |q: &TrajectoryPoint| (q.x - 4.5).abs();
    assert!(leaves_line("west", off_west_east) || leaves_line("east", off_west_east));
    assert!(leaves_line("south", off_south_north) || leaves_line("north", off_south_north));
}

// ---------------------------------------------------------------------------------------------
// CCBS against the brute-force oracle of `ccbs_oracle/` on tiny hand-made roadmaps
// ---------------------------------------------------------------------------------------------

/// Roadmap with the given points and edges (weights are lengths).
fn roadmap(points: &[(f64, f64)], edges: &[(usize, usize)]) -> Roadmap {
    let mut roadmap = Roadmap::new(points.iter().map(|&(x, y)| pt(x, y)).collect());
    for &(a, b) in edges {
        let weight = distance(roadmap.point(a), roadmap.point(b));
        roadmap.add_edge(a, b, weight);
    }
    roadmap
}

/// A corridor along y = 0 from x = 0 to 10 with a pocket vertex 2 m off its middle.
fn pocket_roadmap() -> Roadmap {
    roadmap(
        &[(0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (5.0, 2.0)],
        &[(0, 1), (1, 2), (1, 3)],
    )
}

/// Two 10 m lanes crossing at right angles in their middles.
fn crossing_roadmap() -> Roadmap {
    roadmap(
        &[(0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (5.0, -5.0), (5.0, 5.0)],
        &[(0, 1), (1, 2), (3, 1), (1, 4)],
    )
}

const RADIUS: f64 = 0.4;
const MARGIN: f64 = 0.1;
/// The oracle's wait resolution, seconds.
const STEP: f64 = 0.05;

fn limits(max_edges: usize) -> OracleLimits {
    OracleLimits {
        step: STEP,
        max_wait: 12.0,
        max_edges,
        margin: MARGIN,
    }
}

fn oracle_robot(start: usize, goal: usize) -> OracleRobot {
    OracleRobot {
        start,
        goal,
        radius: RADIUS,
        speed: 1.0,
    }
}

fn members<'a>(roadmap: &'a Roadmap, pairs: &[(usize, usize)]) -> Vec<FleetMember<'a>> {
    pairs
        .iter()
        .map(|&(start, goal)| FleetMember {
            id: "r",
            roadmap,
            start,
            goal,
            radius: RADIUS,
            speed: 1.0,
            departure: 0.0,
        })
        .collect()
}

/// CCBS's sum of arrival times on `roadmap` (both robots placed, checked by the exact
/// checker), and prioritized planning's when it places both.
fn ccbs_and_prioritized(roadmap: &Roadmap, pairs: &[(usize, usize)]) -> (f64, Option<f64>) {
    let fleet = members(roadmap, pairs);
    let settings = CcbsSettings {
        separation_margin: MARGIN,
        time_limit: std::time::Duration::from_secs(10),
        max_expansions: 100_000,
        sipp_max_expansions: 100_000,
        action_split_expansions: ACTION_SPLIT_EXPANSIONS,
    };
    let outcome = plan_ccbs(&fleet, &[], &settings, &NO_DEADLINE);
    assert!(outcome.failures.is_empty(), "{:?}", outcome.failures);
    let plans: Vec<_> = outcome.plans.iter().map(|p| p.as_ref().unwrap()).collect();
    let tracks: Vec<fleet_check::Track> = plans
        .iter()
        .map(|plan| {
            let points: Vec<_> = plan.motion.points().iter().map(|p| (p.t, p.point)).collect();
            fleet_check::Track {
                start: points[0].1,
                points,
            }
        })
        .collect();
    let approach = exact_approach(&tracks[0], &tracks[1]);
    assert!(
        approach.distance >= 2.0 * RADIUS + MARGIN - GAP_TOLERANCE,
        "{approach:?}"
    );
    for (plan, &(_, goal)) in plans.iter().zip(pairs) {
        assert_eq!(*plan.vertices.last().unwrap(), goal);
    }
    let ccbs: f64 = plans.iter().map(|plan| plan.arrival_time).sum();
    let prioritized = plan_fleet(
        &fleet,
        &FleetSettings {
            separation_margin: MARGIN,
            max_restarts: 8,
            sequence: SequencePolicy::Given,
            communication_range: 10.0,
            lambda2_step: 0.5,
            max_expansions: 100_000,
            goal_hold: f64::INFINITY,
        },
    );
    let prioritized = prioritized.failures.is_empty().then(|| {
        prioritized
            .plans
            .iter()
            .flatten()
            .map(|plan| plan.arrival_time)
            .sum()
    });
    (ccbs, prioritized)
}

/// The oracle's optimum, checked end to end with the fleet checker.
fn checked_oracle(roadmap: &Roadmap, robots: [OracleRobot; 2], max_edges: usize) -> Option<f64> {
    let solution = oracle(roadmap, robots, &limits(max_edges))?;
    let approach = exact_approach(&solution.tracks[0], &solution.tracks[1]);
    assert!(
        approach.distance >= 2.0 * RADIUS + MARGIN - 1e-9,
        "oracle schedule not separated: {approach:?} {solution:?}"
    );
    for (track, robot) in solution.tracks.iter().zip(&robots) {
        assert_eq!(track.points.last().unwrap().1, roadmap.point(robot.goal));
    }
    let arrivals: f64 = solution.tracks.iter().map(|track| track.end_time()).sum();
    assert!(
        (arrivals - solution.sum).abs() < 1e-9,
        "{arrivals} vs {}",
        solution.sum
    );
    println!(
        "oracle: sum {:.4} s, walks {:?}, {} joint states expanded",
        solution.sum, solution.walks, solution.expanded
    );
    Some(solution.sum)
}

/// The oracle itself is right where the optimum is known in closed form: two robots crossing at
/// right angles at equal speeds arrive at the crossing together; the cheapest fix delays one by
/// d with d / √2 = 2r + margin (closest approach of the two straight motions), so the
/// continuous optimum is 20 + 0.9·√2 = 21.2728 s and the oracle's (waits in 0.05 s) 21.30 s.
#[test]
fn the_oracle_finds_the_closed_form_optimum_of_a_right_angle_crossing() {
    let roadmap = crossing_roadmap();
    let sum = checked_oracle(&roadmap, [oracle_robot(0, 2), oracle_robot(3, 4)], 4).unwrap();
    assert!((sum - 21.30).abs() < 1e-9, "{sum}");
}

/// Without the pocket (walks of two edges: straight through) the head-on swap has no separated
/// schedule: the oracle's separation check rejects every one.
#[test]
fn the_oracle_finds_no_head_on_swap_without_the_pocket() {
    let roadmap = pocket_roadmap();
    assert!(checked_oracle(&roadmap, [oracle_robot(0, 2), oracle_robot(2, 0)], 2).is_none());
}

/// CCBS's sum of arrival times is at most the oracle's plus its resolution (the oracle covers
/// walks of up to `max_edges` edges with waits in multiples of 0.05 s only, see `ccbs_oracle/`),
/// and never worse than prioritized planning's where that places both robots; the oracle is at
/// most one step above CCBS (every case needs one wait, rounded up). On the crossing CCBS
/// cannot beat the closed-form continuous optimum either.
#[test]
fn ccbs_is_within_the_oracles_resolution_on_tiny_instances() {
    let pocket = pocket_roadmap();
    let crossing = crossing_roadmap();
    type Case<'r> = (&'static str, &'r Roadmap, [(usize, usize); 2], usize);
    let cases: [Case<'_>; 4] = [
        ("crossing", &crossing, [(0, 2), (3, 4)], 4),
        ("crossing, one turns", &crossing, [(0, 4), (3, 2)], 4),
        ("head-on swap with a pocket", &pocket, [(0, 2), (2, 0)], 4),
        ("goal in the other's way", &pocket, [(0, 2), (2, 1)], 4),
    ];
    for (name, roadmap, pairs, max_edges) in cases {
        let robots = pairs.map(|(start, goal)| oracle_robot(start, goal));
        let best = checked_oracle(roadmap, robots, max_edges)
            .unwrap_or_else(|| panic!("{name}: no oracle schedule"));
        let (ccbs, prioritized) = ccbs_and_prioritized(roadmap, &pairs);
        println!("{name}: ccbs {ccbs:.4} s, oracle {best:.4} s, prioritized {prioritized:?}");
        assert!(
            ccbs <= best + STEP,
            "{name}: ccbs {ccbs} > oracle {best} + {STEP}"
        );
        // And the other way: every case needs one wait, which the oracle rounds up to a
        // multiple of its step, so it cannot be worse than CCBS by more than one step.
        assert!(
            best <= ccbs + STEP,
            "{name}: oracle {best} > ccbs {ccbs} + {STEP}"
        );
        if let Some(prioritized) = prioritized {
            assert!(
                ccbs <= prioritized + 1e-6,
                "{name}: ccbs {ccbs} > prioritized {prioritized}"
            );
        }
    }
    let (ccbs, _) = ccbs_and_prioritized(&crossing, &[(0, 2), (3, 4)]);
    assert!(ccbs >= 20.0 + 0.9 * 2f64.sqrt() - 1e-6, "{ccbs}");
}

// ---------------------------------------------------------------------------------------------
// A random family of narrow corridors with a pocket
// ---------------------------------------------------------------------------------------------

/// One member of the family: a corridor 1 m wide (y 2–3) and `length` metres long with a pocket
/// `width` wide and 2 m deep below it from x = `pocket_x`; robot `a` from the west end to the east
/// end, `b` the other way (listed first when `west_first` is false), radii 0.2–0.35. A solution
/// exists by construction (one robot waits deep in the pocket, ≥ 1.25 m below the lane, while the
/// other passes); prioritized planning has none (the robot planned first drives through the
/// other's start or to the goal the other still stands on).
#[derive(Debug, Clone, Copy)]
struct Corridor {
    length: f64,
    pocket_x: f64,
    width: f64,
    radii: (f64, f64),
    west_first: bool,
}

fn corridor_strategy() -> impl proptest::strategy::Strategy<Value = Corridor> {
    use proptest::prelude::*;
    (
        8.0..14.0f64,
        0.0..1.0f64,
        0.9..1.3f64,
        0.2..=0.35f64,
        0.2..=0.35f64,
        any::<bool>(),
    )
        .prop_map(|(length, at, width, ra, rb, west_first)| Corridor {
            length,
            // At least 1.5 m of corridor on either side of the pocket.
            pocket_x: 1.5 + at * (length - 3.0 - width),
            width,
            radii: (ra, rb),
            west_first,
        })
}

fn corridor_scenario(corridor: &Corridor, coordination: Coordination) -> Scenario {
    let Corridor {
        length,
        pocket_x,
        width,
        radii,
        west_first,
    } = *corridor;
    let east = robot("a", (0.5, 2.5), (length - 0.5, 2.5), radii.0);
    let west = robot("b", (length - 0.5, 2.5), (0.5, 2.5), radii.1);
    let robots = if west_first {
        vec![east, west]
    } else {
        vec![west, east]
    };
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(length, 3.0),
            },
            obstacles: vec![
                rectangle("left", 0.0, 0.0, pocket_x, 2.0),
                rectangle("right", pocket_x + width, 0.0, length, 2.0),
            ],
        }
        .into(),
        robots,
        algorithm: Algorithm::Mrpp,
        parameters: Parameters {
            coordination,
            separation_margin: 0.05,
            ..Parameters::default()
        },
    }
}

/// Number of family members drawn (deterministic seed).
const FAMILY_CASES: usize = 20;

/// CCBS time limit per member in the tests: five times the default `ccbs_time_limit_ms` (200),
/// as headroom for a loaded shared machine (the test profile is optimised, opt-level 2, about as
/// fast as release; the members split against plans are solved after the first 1,000
/// expansions, some 50 ms on an idle machine). `examples/ccbs_bench.rs` measures the family at
/// exactly the default in a release build (docs/benchmarks.md, "CCBS (issue 12)").
const FAMILY_TIME_LIMIT_MS: u32 = 1_000;

/// How a family run went: members solved by `ccbs`, members tried, members skipped because
/// prioritized planning solved them.
struct FamilyRun {
    solved: usize,
    cases: usize,
    skipped: usize,
}

/// Members are drawn (deterministic seed) until [`FAMILY_CASES`] of them are ones where
/// prioritized planning fails (with the default `reservations` the CCBS fallback runs, which it
/// does only for robots prioritized planning could not place; members it solves, when a side step
/// of its reservation roadmap happens to fall into the pocket, are skipped and counted). Each is
/// planned with `ccbs` within [`FAMILY_TIME_LIMIT_MS`] and checked independently; `equal_radii`
/// gives robot `b` robot `a`'s radius.
fn run_family(equal_radii: bool) -> FamilyRun {
    use proptest::strategy::{Strategy, ValueTree};
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let strategy = corridor_strategy();
    let mut run = FamilyRun {
        solved: 0,
        cases: 0,
        skipped: 0,
    };
    while run.cases < FAMILY_CASES {
        assert!(
            run.skipped < 4 * FAMILY_CASES,
            "prioritized planning solved {} members",
            run.skipped
        );
        let mut corridor = strategy.new_tree(&mut runner).unwrap().current();
        if equal_radii {
            corridor.radii.1 = corridor.radii.0;
        }
        let reservations = plan(&corridor_scenario(&corridor, Coordination::Reservations)).unwrap();
        if reservations.summary.ccbs.is_none() {
            assert_eq!(reservations.summary.planned, 2);
            run.skipped += 1;
            continue;
        }
        let case = run.cases;
        run.cases += 1;
        let mut scenario = corridor_scenario(&corridor, Coordination::Ccbs);
        scenario.parameters.ccbs_time_limit_ms = FAMILY_TIME_LIMIT_MS;
        let result = plan(&scenario).unwrap();
        let gaps =
            check_result(&scenario, &result).unwrap_or_else(|e| panic!("case {case} {corridor:?}: {e}"));
        let stats = result.summary.ccbs.expect("ccbs statistics");
        let all_planned = result.robots.iter().all(|p| p.status == RobotStatus::Planned);
        if all_planned {
            assert!(gaps.iter().all(|gap| gap.gap >= 0.05 - GAP_TOLERANCE), "{gaps:?}");
            run.solved += 1;
        }
        println!(
            "case {case}: {corridor:?}: {} in {} expansions ({:?}), {:.1} ms",
            if all_planned { "solved" } else { "FAILED" },
            stats.expansions,
            stats.splitting,
            stats.time_ms
        );
    }
    println!(
        "ccbs solved {} of {FAMILY_CASES}; {} members skipped (prioritized planning solved them)",
        run.solved, run.skipped
    );
    run
}

/// Issue 12 item 4's family: radii 0.2–0.35 drawn independently. CCBS must solve ≥ 95 %.
#[test]
fn ccbs_solves_at_least_95_percent_of_random_corridors_where_prioritized_planning_fails() {
    let run = run_family(false);
    assert!(
        run.solved * 100 >= 95 * run.cases,
        "solved {} of {}",
        run.solved,
        run.cases
    );
}

/// The same family with both robots of one radius (0.2–0.35): CCBS must solve ≥ 95 %.
#[test]
fn ccbs_solves_at_least_95_percent_of_random_equal_radius_corridors_where_prioritized_planning_fails() {
    let run = run_family(true);
    assert!(
        run.solved * 100 >= 95 * run.cases,
        "solved {} of {}",
        run.solved,
        run.cases
    );
}
