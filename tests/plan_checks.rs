//! Deterministic planner checks, verified independently of the planners' own decisions:
//!
//! - the paper map for MRPP, CA and OCA: every segment keeps at least the radius from the ORIGINAL
//!   obstacles (distance recomputed here) and stays inside the bounds shrunk by the radius; OCA keeps
//!   radius + safety distance where it can; reported lengths, clearances, arrival times and
//!   trajectories are consistent; MRPP is optimal (brute-force oracle) and no longer than CA / OCA;
//! - the 500-rack warehouse with MRPP: every robot planned, every segment free;
//! - hand-made degenerate maps with closed-form optimal lengths (grazing corners, sliding along
//!   edges, starting on an edge or a corner, pinch points, collinear chains of obstacles);
//! - the paper's CA construction on a single square (waypoints u ± (N + δ)·n̂) and its completion
//!   (refinement rounds, fallback).
//!
//! These are single-robot properties, so the fleets are planned with `coordination: none`
//! (robots here may share starts); tests/fleet.rs checks coordinated fleets.

mod common;

use common::{close, distance, in_box, path_clearance, path_length, pt, OracleGraph, Region};
use fleetplan::geometry::{ConfigurationSpace, Point};
use fleetplan::result::{PlanResult, RobotPlan, RobotStatus};
use fleetplan::scenario::{
    Algorithm, Bounds, Coordination, Obstacle, Parameters, Robot, Scenario, Workspace,
};

use fleetplan::planner::plan;

fn plan_with(scenario: &Scenario, algorithm: Algorithm) -> PlanResult {
    let mut s = scenario.clone();
    s.algorithm = algorithm;
    s.parameters.coordination = Coordination::None;
    plan(&s).unwrap_or_else(|e| panic!("{algorithm:?}: plan failed: {e}"))
}

fn polygons(workspace: &Workspace) -> Vec<Vec<Point>> {
    workspace.obstacles.iter().map(|o| o.vertices.clone()).collect()
}

/// Everything that must hold for a planned robot, checked against the original obstacles:
/// endpoints, bounds shrunk by the radius, distance ≥ `required` from every obstacle, reported
/// length / clearance / arrival / trajectory consistent. Returns the recomputed clearance.
fn check_planned(
    name: &str,
    workspace: &Workspace,
    robot: &Robot,
    plan: &RobotPlan,
    required: f64,
) -> Option<f64> {
    assert_eq!(plan.id, robot.id, "{name}");
    assert_eq!(plan.status, RobotStatus::Planned, "{name}: {:?}", plan.reason);
    let w = &plan.waypoints;
    assert!(w.len() >= 2, "{name}: {w:?}");
    assert_eq!(w[0], robot.start, "{name}: first waypoint");
    assert_eq!(*w.last().unwrap(), robot.goal, "{name}: last waypoint");
    let r = robot.radius;
    let lo = pt(workspace.bounds.min.x + r, workspace.bounds.min.y + r);
    let hi = pt(workspace.bounds.max.x - r, workspace.bounds.max.y - r);
    for p in w {
        assert!(
            p.x >= lo.x - 1e-9 && p.x <= hi.x + 1e-9 && p.y >= lo.y - 1e-9 && p.y <= hi.y + 1e-9,
            "{name}: waypoint {p:?} leaves the bounds shrunk by the radius"
        );
    }
    let originals = polygons(workspace);
    let obstacles = Region::from_polygons(&originals);
    for (i, s) in w.windows(2).enumerate() {
        assert!(
            obstacles.segment_is_free(s[0], s[1]),
            "{name}: segment {i} {:?} -> {:?} enters an original obstacle",
            s[0],
            s[1]
        );
        if let Some(c) = path_clearance(s, &originals) {
            assert!(
                c >= required - 1e-9,
                "{name}: segment {i} {:?} -> {:?} comes within {c} of an obstacle (required {required})",
                s[0],
                s[1]
            );
        }
    }
    let length = path_length(w);
    assert!(
        close(plan.length, length, 1e-9),
        "{name}: length {} != {length}",
        plan.length
    );
    let clearance = path_clearance(w, &originals);
    match (clearance, plan.min_clearance) {
        (None, None) => {}
        (Some(mine), Some(reported)) => assert!(
            (mine - reported).abs() <= 1e-9,
            "{name}: min_clearance {reported} != recomputed {mine}"
        ),
        (mine, reported) => panic!("{name}: min_clearance {reported:?}, recomputed {mine:?}"),
    }
    let arrival = plan.arrival_time.expect("arrival time of a planned robot");
    assert!(
        close(arrival, length / robot.speed, 1e-9),
        "{name}: arrival {arrival} != {}",
        length / robot.speed
    );
    assert_eq!(
        plan.trajectory.len(),
        w.len(),
        "{name}: one trajectory point per waypoint"
    );
    let mut travelled = 0.0;
    for (j, (t, p)) in plan.trajectory.iter().zip(w).enumerate() {
        if j > 0 {
            travelled += distance(w[j - 1], *p);
        }
        assert!(t.x == p.x && t.y == p.y, "{name}: trajectory point {j}");
        assert!(
            close(t.t, travelled / robot.speed, 1e-9),
            "{name}: trajectory time {j}"
        );
    }
    if plan.graph.vertices < 2 {
        panic!("{name}: graph size {:?} lacks start and goal", plan.graph);
    }
    clearance
}

fn check_summary(result: &PlanResult) {
    let planned: Vec<&RobotPlan> = result
        .robots
        .iter()
        .filter(|r| r.status == RobotStatus::Planned)
        .collect();
    assert_eq!(result.summary.planned, planned.len());
    assert_eq!(result.summary.unreachable, result.robots.len() - planned.len());
    let total: f64 = planned.iter().map(|r| r.length).sum();
    assert!(close(result.summary.total_length, total, 1e-9));
    let average = if planned.is_empty() {
        0.0
    } else {
        total / planned.len() as f64
    };
    assert!(close(result.summary.average_length, average, 1e-9));
}

/// Is the point at least `d` from every obstacle and inside the bounds shrunk by `d`?
fn has_room(workspace: &Workspace, p: Point, d: f64) -> bool {
    let b = &workspace.bounds;
    let inside = in_box(p, pt(b.min.x + d, b.min.y + d), pt(b.max.x - d, b.max.y - d));
    inside && path_clearance(&[p], &polygons(workspace)).is_none_or(|c| c >= d + 1e-6)
}

// ---------------------------------------------------------------------------------------------
// The paper map
// ---------------------------------------------------------------------------------------------

#[test]
fn paper_map_all_algorithms_are_collision_free_and_consistent() {
    let scenario = fleetplan::sample_maps::paper_scenario();
    let ws = &scenario.workspace;
    let safety = scenario.parameters.safety_distance;
    let mut lengths = std::collections::HashMap::new();
    for algorithm in Algorithm::ALL {
        let result = plan_with(&scenario, algorithm);
        assert_eq!(result.algorithm, algorithm);
        assert_eq!(result.robots.len(), scenario.robots.len());
        check_summary(&result);
        for (robot, plan) in scenario.robots.iter().zip(&result.robots) {
            let name = format!("{algorithm:?} {}", robot.id);
            let clearance = check_planned(&name, ws, robot, plan, robot.radius).unwrap();
            assert!(clearance >= robot.radius - 1e-9, "{name}");
            if algorithm == Algorithm::Oca {
                let room = robot.radius + safety;
                let start_ok = has_room(ws, robot.start, room);
                let goal_ok = has_room(ws, robot.goal, room);
                if start_ok && goal_ok && !plan.fallback {
                    assert!(
                        clearance >= room - 1e-6,
                        "{name}: OCA clearance {clearance} < radius + safety distance {room} without fallback"
                    );
                }
            } else if algorithm == Algorithm::Mrpp {
                assert!(
                    !plan.fallback && plan.refinement_rounds == 0,
                    "{name}: MRPP has no fallback"
                );
            }
            lengths.insert((algorithm, robot.id.clone()), plan.length);
        }
    }
    for robot in &scenario.robots {
        let mrpp = lengths[&(Algorithm::Mrpp, robot.id.clone())];
        for algorithm in [Algorithm::Ca, Algorithm::Oca] {
            let other = lengths[&(algorithm, robot.id.clone())];
            assert!(
                mrpp <= other + 1e-9,
                "{}: MRPP {mrpp} longer than {algorithm:?} {other}",
                robot.id
            );
        }
    }
}

#[test]
fn paper_map_mrpp_is_optimal_against_the_brute_force_oracle() {
    let scenario = fleetplan::sample_maps::paper_scenario();
    let result = plan_with(&scenario, Algorithm::Mrpp);
    let radius = scenario.robots[0].radius;
    assert!(scenario.robots.iter().all(|r| r.radius == radius));
    let cspace = ConfigurationSpace::build(&scenario.workspace, radius, scenario.parameters.arc_segments)
        .expect("C-space of the paper map");
    let region = Region::from_rings(cspace.rings());
    let b = cspace.bounds();
    let oracle = OracleGraph::new(&region, b.min, b.max);
    for (robot, plan) in scenario.robots.iter().zip(&result.robots) {
        let expected = oracle.shortest_path(robot.start, robot.goal).expect("reachable");
        assert!(
            close(plan.length, expected.length, 1e-9),
            "{}: MRPP {} via {:?}, oracle {} via {:?}",
            robot.id,
            plan.length,
            plan.waypoints,
            expected.length,
            expected.waypoints
        );
        region
            .path_is_free(&plan.waypoints)
            .unwrap_or_else(|e| panic!("{}: {e}", robot.id));
    }
}

// ---------------------------------------------------------------------------------------------
// The 500-rack warehouse
// ---------------------------------------------------------------------------------------------

#[test]
fn warehouse_500_racks_mrpp_plans_every_robot_collision_free() {
    let scenario = fleetplan::sample_maps::warehouse_scenario(25, 20, 12);
    assert_eq!(scenario.workspace.obstacles.len(), 500);
    let result = plan_with(&scenario, Algorithm::Mrpp);
    check_summary(&result);
    let radius = scenario.robots[0].radius;
    let cspace = ConfigurationSpace::build(&scenario.workspace, radius, scenario.parameters.arc_segments)
        .expect("C-space of the warehouse");
    let rings = Region::from_rings(cspace.rings());
    for (robot, plan) in scenario.robots.iter().zip(&result.robots) {
        assert_eq!(robot.radius, radius);
        check_planned(&robot.id, &scenario.workspace, robot, plan, radius);
        rings
            .path_is_free(&plan.waypoints)
            .unwrap_or_else(|e| panic!("{}: {e}", robot.id));
        assert!(plan.length >= distance(robot.start, robot.goal) - 1e-9);
    }
}

// ---------------------------------------------------------------------------------------------
// Degenerate maps with closed-form answers
// ---------------------------------------------------------------------------------------------

fn rect(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
    Obstacle {
        id: id.into(),
        vertices: vec![pt(x0, y0), pt(x1, y0), pt(x1, y1), pt(x0, y1)],
    }
}

fn scenario_of(obstacles: Vec<Obstacle>, queries: &[(Point, Point)], radius: f64) -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(12.0, 10.0),
            },
            obstacles,
        }
        .into(),
        robots: queries
            .iter()
            .enumerate()
            .map(|(i, &(start, goal))| Robot {
                id: format!("R{i}"),
                start,
                goal,
                radius,
                speed: 1.0,
                departure: 0.0,
            })
            .collect(),
        algorithm: Algorithm::Mrpp,
        parameters: Parameters::default(),
    }
}

/// Plans with all three algorithms; MRPP must hit `expected` exactly (1e-9 relative), CA and OCA
/// must be collision-free and no shorter.
fn check_closed_form(name: &str, scenario: &Scenario, expected: &[f64]) {
    let ws = &scenario.workspace;
    let safety = scenario.parameters.safety_distance;
    for algorithm in Algorithm::ALL {
        let result = plan_with(scenario, algorithm);
        check_summary(&result);
        for ((robot, plan), &optimum) in scenario.robots.iter().zip(&result.robots).zip(expected) {
            let label = format!("{name} {algorithm:?} {}", robot.id);
            check_planned(&label, ws, robot, plan, robot.radius);
            if algorithm == Algorithm::Mrpp {
                assert!(
                    close(plan.length, optimum, 1e-9),
                    "{label}: length {} via {:?}, expected {optimum}",
                    plan.length,
                    plan.waypoints
                );
            } else {
                assert!(
                    plan.length >= optimum - 1e-9,
                    "{label}: {} shorter than the optimum {optimum}",
                    plan.length
                );
            }
            if algorithm == Algorithm::Oca
                && !plan.fallback
                && has_room(ws, robot.start, robot.radius + safety)
                && has_room(ws, robot.goal, robot.radius + safety)
            {
                let c = plan.min_clearance.unwrap();
                assert!(c >= robot.radius + safety - 1e-6, "{label}: OCA clearance {c}");
            }
        }
    }
}

#[test]
fn grazing_corners_and_sliding_along_edges() {
    let s5 = 5.0_f64.sqrt();
    let scenario = scenario_of(
        vec![rect("A", 4.0, 4.0, 6.0, 6.0)],
        &[
            // Around the square over two corners.
            (pt(2.0, 5.0), pt(8.0, 5.0)),
            // Straight along the bottom edge.
            (pt(2.0, 4.0), pt(8.0, 4.0)),
            // Straight through the corner (4,4) only touching it.
            (pt(2.0, 6.0), pt(6.0, 2.0)),
            // From the corner (4,4) to the opposite side: over (6,4) or (4,6).
            (pt(4.0, 4.0), pt(8.0, 8.0)),
            // From the middle of the bottom edge to above the square.
            (pt(5.0, 4.0), pt(5.0, 7.0)),
        ],
        0.0,
    );
    check_closed_form(
        "square",
        &scenario,
        &[
            2.0 + 2.0 * s5,
            6.0,
            32.0_f64.sqrt(),
            2.0 + 2.0 * s5,
            3.0 + 2.0_f64.sqrt(),
        ],
    );
}

#[test]
fn pinch_between_touching_squares_and_collinear_chain() {
    let scenario = scenario_of(
        vec![
            rect("A", 2.0, 2.0, 4.0, 4.0),
            rect("B", 4.0, 4.0, 6.0, 6.0),
            rect("C", 7.0, 1.0, 8.0, 2.0),
            rect("D", 9.0, 1.0, 10.0, 3.0),
        ],
        &[
            // Through the pinch point (4,4) where A and B touch.
            (pt(2.0, 6.0), pt(6.0, 2.0)),
            // Along y = 1: under C and D, sliding on their bottom edges.
            (pt(6.0, 1.0), pt(11.0, 1.0)),
            // Along y = 2 from the left: touches the top of C then the left side of D at (9,2):
            // straight, since (9,2) lies on D's edge.
            (pt(6.5, 2.0), pt(9.0, 2.0)),
        ],
        0.0,
    );
    check_closed_form("pinch", &scenario, &[32.0_f64.sqrt(), 5.0, 2.5]);
}

#[test]
fn start_and_goal_on_corners_of_an_l_shape() {
    let l_shape = Obstacle {
        id: "L".into(),
        vertices: vec![
            pt(2.0, 2.0),
            pt(6.0, 2.0),
            pt(6.0, 4.0),
            pt(4.0, 4.0),
            pt(4.0, 6.0),
            pt(2.0, 6.0),
        ],
    };
    let scenario = scenario_of(
        vec![l_shape],
        &[
            // From the reflex corner out of the notch.
            (pt(4.0, 4.0), pt(8.0, 8.0)),
            // From the reflex corner to below the L: around (6,4) → (6,2).
            (pt(4.0, 4.0), pt(7.0, 1.0)),
            // Corner to corner along the boundary.
            (pt(2.0, 2.0), pt(6.0, 4.0)),
        ],
        0.0,
    );
    check_closed_form(
        "L",
        &scenario,
        &[32.0_f64.sqrt(), 2.0 + 10.0_f64.sqrt(), 4.0 + 2.0],
    );
}

// ---------------------------------------------------------------------------------------------
// CA: the paper's construction and its completion
// ---------------------------------------------------------------------------------------------

fn contains_point(points: &[Point], p: Point) -> bool {
    points.iter().any(|q| distance(*q, p) <= 1e-9)
}

#[test]
fn ca_on_one_square_follows_the_paper_construction() {
    // CB y = 5 crosses the square [4,6]² at u = (4,5) and (6,5); N = 1, δ = 0.1, so the four
    // waypoints are (4, 5 ± 1.1) and (6, 5 ± 1.1), and the best path is start → (4, 6.1) →
    // (6, 6.1) → goal (or its mirror image).
    let mut scenario = scenario_of(
        vec![rect("A", 4.0, 4.0, 6.0, 6.0)],
        &[(pt(2.0, 5.0), pt(8.0, 5.0))],
        0.0,
    );
    scenario.parameters.clearance = 0.1;
    let result = plan_with(&scenario, Algorithm::Ca);
    let plan = &result.robots[0];
    check_planned("CA square", &scenario.workspace, &scenario.robots[0], plan, 0.0);
    for w in [pt(4.0, 6.1), pt(4.0, 3.9), pt(6.0, 6.1), pt(6.0, 3.9)] {
        assert!(
            contains_point(&plan.candidate_waypoints, w),
            "waypoint {w:?} missing from {:?}",
            plan.candidate_waypoints
        );
    }
    let expected = 2.0 + 2.0 * (4.0_f64 + 1.1 * 1.1).sqrt();
    assert!(
        close(plan.length, expected, 1e-9),
        "CA length {} via {:?}, expected {expected}",
        plan.length,
        plan.waypoints
    );
    assert_eq!(plan.refinement_rounds, 0);
    assert!(!plan.fallback);
}

#[test]
fn ca_refines_when_the_detours_are_blocked_by_obstacles_off_the_baseline() {
    // Small blocks C and D sit between the start and the first detour waypoints (4, 6.1) and
    // (4, 3.9) without touching the baseline y = 5: the first reduced graph has no path, so CA
    // must refine (or, failing that, fall back) and still return a collision-free path.
    let scenario = scenario_of(
        vec![
            rect("A", 4.0, 4.0, 6.0, 6.0),
            rect("C", 2.9, 5.4, 3.1, 5.9),
            rect("D", 2.9, 4.1, 3.1, 4.6),
        ],
        &[(pt(2.0, 5.0), pt(8.0, 5.0))],
        0.0,
    );
    let mrpp = plan_with(&scenario, Algorithm::Mrpp).robots[0].length;
    let result = plan_with(&scenario, Algorithm::Ca);
    let plan = &result.robots[0];
    check_planned(
        "CA refinement",
        &scenario.workspace,
        &scenario.robots[0],
        plan,
        0.0,
    );
    assert!(
        plan.refinement_rounds >= 1 || plan.fallback,
        "round 0 has no path (start is isolated), yet refinement_rounds = 0 and no fallback: {:?}",
        plan.waypoints
    );
    assert!(plan.refinement_rounds <= scenario.parameters.max_refinement_rounds);
    assert!(plan.length >= mrpp - 1e-9);
    if plan.fallback {
        assert!(
            close(plan.length, mrpp, 1e-9),
            "fallback to the visibility graph is optimal"
        );
    }
}

#[test]
fn ca_falls_back_to_the_visibility_graph_when_nothing_can_be_added() {
    // Every detour waypoint of A lies inside B or B', which the baseline does not cross; with no
    // refinement rounds allowed, CA must use the visibility graph and say so. (Not OCA: with the
    // safety distance, A, B and B' merge into one obstacle whose detours are free.)
    let mut scenario = scenario_of(
        vec![
            rect("A", 4.0, 4.0, 6.0, 6.0),
            rect("B", 3.5, 6.05, 6.5, 6.5),
            rect("B'", 3.5, 3.5, 6.5, 3.95),
        ],
        &[(pt(2.0, 5.0), pt(8.0, 5.0))],
        0.0,
    );
    scenario.parameters.max_refinement_rounds = 0;
    let mrpp = plan_with(&scenario, Algorithm::Mrpp).robots[0].length;
    let result = plan_with(&scenario, Algorithm::Ca);
    let plan = &result.robots[0];
    check_planned("CA fallback", &scenario.workspace, &scenario.robots[0], plan, 0.0);
    assert_eq!(plan.refinement_rounds, 0);
    assert!(plan.fallback, "no detour waypoint is free, so CA must fall back");
    assert!(
        close(plan.length, mrpp, 1e-9),
        "the visibility graph fallback is optimal"
    );
    let oca = plan_with(&scenario, Algorithm::Oca);
    check_planned(
        "OCA",
        &scenario.workspace,
        &scenario.robots[0],
        &oca.robots[0],
        0.0,
    );
}

// ---------------------------------------------------------------------------------------------
// Scale and translation
// ---------------------------------------------------------------------------------------------

fn transformed(scenario: &Scenario, scale: f64, offset: f64) -> Scenario {
    let mut s = scenario.clone();
    let t = |p: Point| pt(p.x * scale + offset, p.y * scale + offset);
    std::sync::Arc::make_mut(&mut s.workspace).bounds = Bounds {
        min: t(s.workspace.bounds.min),
        max: t(s.workspace.bounds.max),
    };
    for o in &mut std::sync::Arc::make_mut(&mut s.workspace).obstacles {
        for v in &mut o.vertices {
            *v = t(*v);
        }
    }
    for r in &mut s.robots {
        r.start = t(r.start);
        r.goal = t(r.goal);
        r.radius *= scale;
    }
    s.parameters.safety_distance *= scale;
    s.parameters.clearance *= scale;
    s
}

#[test]
fn paper_map_scaled_and_translated_plans_the_same_routes() {
    // Within the documented range (|coordinates| ≤ 1e6) a scaled or translated map has the same
    // solutions, scaled. The union grows obstacles by a documented snapping margin of at most
    // 4.7e-10 × the largest coordinate M, so lengths may differ by a few margins per corner:
    // allow 1e-8 · M.
    let base = fleetplan::sample_maps::paper_scenario();
    let reference = plan_with(&base, Algorithm::Mrpp);
    for (scale, offset) in [
        (1e-3, 0.0),
        (1e-6, 0.0),
        (1e3, 0.0),
        (1e5, 0.0),
        (1.0, 999_980.0),
        (1.0, -999_990.0),
        (1e-2, 123_456.75),
    ] {
        let scenario = transformed(&base, scale, offset);
        let b = &scenario.workspace.bounds;
        let magnitude = [b.min.x, b.min.y, b.max.x, b.max.y]
            .iter()
            .fold(0.0_f64, |m, c| m.max(c.abs()));
        let tolerance = 1e-8 * magnitude;
        let result = plan_with(&scenario, Algorithm::Mrpp);
        let originals = polygons(&scenario.workspace);
        let obstacles = Region::from_polygons(&originals);
        for ((robot, plan), expected) in scenario.robots.iter().zip(&result.robots).zip(&reference.robots) {
            let name = format!("scale {scale} offset {offset} {}", robot.id);
            assert_eq!(plan.status, RobotStatus::Planned, "{name}: {:?}", plan.reason);
            obstacles
                .path_is_free(&plan.waypoints)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let clearance = path_clearance(&plan.waypoints, &originals).unwrap();
            assert!(
                clearance >= robot.radius - 1e-12 * magnitude,
                "{name}: clearance {clearance} < radius {}",
                robot.radius
            );
            assert!(
                (plan.length - expected.length * scale).abs() <= tolerance,
                "{name}: length {} != {} × {scale} (tolerance {tolerance})",
                plan.length,
                expected.length
            );
        }
    }
}

#[test]
fn two_rooms_touching_at_a_single_point_are_connected() {
    // Bounds [0,4]², obstacles in the bottom-right and top-left quadrants: the free space is two
    // rooms that meet only at (2,2). Boundaries are free, so the diagonal through the pinch is the
    // shortest path (length 2√2).
    let mut scenario = scenario_of(
        vec![rect("BR", 2.0, 0.0, 4.0, 2.0), rect("TL", 0.0, 2.0, 2.0, 4.0)],
        &[(pt(1.0, 1.0), pt(3.0, 3.0)), (pt(0.5, 1.5), pt(3.5, 2.5))],
        0.0,
    );
    std::sync::Arc::make_mut(&mut scenario.workspace).bounds = Bounds {
        min: pt(0.0, 0.0),
        max: pt(4.0, 4.0),
    };
    let second = 2.0 * (1.5_f64 * 1.5 + 0.5 * 0.5).sqrt();
    check_closed_form("pinch rooms", &scenario, &[8.0_f64.sqrt(), second]);
}

#[test]
fn two_enclosed_pockets_touching_at_a_single_point_are_connected() {
    // A closed frame whose inner room is split by two squares into two pockets that meet only at
    // (5,5): the union of the obstacles has two holes sharing a vertex, which is a reflex corner
    // of both holes. The path (3.5,4.5) → (5,5) → (5.5,6.5) must bend at the pinch: the pinch
    // is a vertex of shortest paths although it is not a convex corner of either ring.
    let scenario = scenario_of(
        vec![
            rect("bottom", 1.0, 1.0, 9.0, 3.0),
            rect("top", 1.0, 7.0, 9.0, 9.0),
            rect("left", 1.0, 3.0, 3.0, 7.0),
            rect("right", 7.0, 3.0, 9.0, 7.0),
            rect("TL", 3.0, 5.0, 5.0, 7.0),
            rect("BR", 5.0, 3.0, 7.0, 5.0),
        ],
        &[(pt(3.5, 4.5), pt(5.5, 6.5)), (pt(4.0, 4.0), pt(6.0, 6.0))],
        0.0,
    );
    let cspace = ConfigurationSpace::build(&scenario.workspace, 0.0, 32).unwrap();
    let region = Region::from_rings(cspace.rings());
    let b = cspace.bounds();
    let oracle = OracleGraph::new(&region, b.min, b.max)
        .shortest_path(pt(3.5, 4.5), pt(5.5, 6.5))
        .expect("the oracle connects the pockets through (5,5)");
    let bent = 2.0 * 2.5_f64.sqrt();
    assert!(close(oracle.length, bent, 1e-12));
    let graph = fleetplan::graph::VisibilityGraph::build(&cspace);
    let (path, _) = graph.shortest_path(
        &cspace,
        pt(3.5, 4.5),
        pt(5.5, 6.5),
        fleetplan::scenario::Search::Dijkstra,
    );
    assert!(
        path.is_some(),
        "VisibilityGraph::shortest_path finds no path through the pinch (5,5); rings: {:?}",
        cspace
            .rings()
            .iter()
            .map(|r| r.points().to_vec())
            .collect::<Vec<_>>()
    );
    check_closed_form("pinch pockets", &scenario, &[bent, 8.0_f64.sqrt()]);
}

/// Inside a closed frame, the triangle (3,3),(7,3),(7,7) and the square [3,5]×[5,7] leave two
/// pockets above the diagonal y = x that meet only at (5,5), where the square's corner touches the
/// triangle's hypotenuse: the union has two holes sharing the vertex (5,5).
fn corner_on_edge_pockets() -> Scenario {
    scenario_of(
        vec![
            rect("bottom", 1.0, 1.0, 9.0, 3.0),
            rect("top", 1.0, 7.0, 9.0, 9.0),
            rect("left", 1.0, 3.0, 3.0, 7.0),
            rect("right", 7.0, 3.0, 9.0, 7.0),
            rect("square", 3.0, 5.0, 5.0, 7.0),
            Obstacle {
                id: "triangle".into(),
                vertices: vec![pt(3.0, 3.0), pt(7.0, 3.0), pt(7.0, 7.0)],
            },
        ],
        &[(pt(3.5, 4.5), pt(5.5, 6.5))],
        0.0,
    )
}

#[test]
fn pockets_meeting_where_a_corner_touches_an_edge_are_connected() {
    // The shortest path (3.5,4.5) → (5,5) → (5.5,6.5) bends at the pinch (length 2√2.5).
    let scenario = corner_on_edge_pockets();
    let (start, goal) = (scenario.robots[0].start, scenario.robots[0].goal);
    let bent = 2.0 * 2.5_f64.sqrt();
    let cspace = ConfigurationSpace::build(&scenario.workspace, 0.0, 32).unwrap();
    let region = Region::from_rings(cspace.rings());
    let b = cspace.bounds();
    let oracle = OracleGraph::new(&region, b.min, b.max)
        .shortest_path(start, goal)
        .expect("the oracle connects the pockets through (5,5)");
    assert!(close(oracle.length, bent, 1e-12));
    check_closed_form("corner on edge", &scenario, &[bent]);
}

#[test]
fn segments_inside_a_pocket_ending_where_two_holes_touch_are_free() {
    // Root cause of the test above: each segment lies inside one pocket and ends at its corner
    // (5,5), which is also a vertex of the other hole.
    let scenario = corner_on_edge_pockets();
    let cspace = ConfigurationSpace::build(&scenario.workspace, 0.0, 32).unwrap();
    let rings: Vec<Vec<Point>> = cspace.rings().iter().map(|r| r.points().to_vec()).collect();
    let region = Region::from_rings(cspace.rings());
    for (p, q) in [
        (pt(3.5, 4.5), pt(5.0, 5.0)),
        (pt(5.0, 5.0), pt(5.5, 6.5)),
        (pt(4.0, 4.5), pt(5.0, 5.0)),
        (pt(5.0, 5.0), pt(3.0, 5.0)),
    ] {
        assert!(region.segment_is_free(p, q), "checker: {p:?} -> {q:?}");
        assert!(
            cspace.segment_is_free(p, q),
            "ConfigurationSpace::segment_is_free blocks {p:?} -> {q:?}, which lies inside one pocket; rings {rings:?}"
        );
    }
}

/// Radius of the touching tests: 5/8 m, so that 3-4-5 offsets (3/8, 4/8) are exact binary numbers.
const TOUCHING_RADIUS: f64 = 0.625;

/// A 2 m square `A` and a 1 mm wide wall `W` (x from 8 to 8.001, y from 2 to 8).
fn touching_obstacles() -> Vec<Obstacle> {
    vec![rect("A", 4.0, 4.0, 6.0, 6.0), rect("W", 8.0, 2.0, 8.001, 8.0)]
}

#[test]
fn starts_and_goals_touching_obstacles_at_the_radius_are_planned_clear_of_the_true_obstacles() {
    let r = TOUCHING_RADIUS;
    let queries = [
        // Exactly r from A's flat left edge; the goal exactly r above its flat top edge.
        (pt(4.0 - r, 5.0), pt(11.0, 9.0)),
        (pt(1.0, 1.0), pt(5.0, 6.0 + r)),
        // r + 1e-9 from flat edges.
        (pt(4.0 - r - 1e-9, 5.0), pt(5.0, 4.0 - r - 1e-9)),
        // A corner's tangent point (r along the top edge's normal at its end (6, 6)) and a point
        // of the corner's arc (offset (3/8, 4/8) from the corner: exactly r).
        (pt(6.0, 6.0 + r), pt(6.375, 6.5)),
        (pt(6.375, 6.5), pt(1.0, 9.0)),
        // Touching the 1 mm wall: its flat side, then its end cap.
        (pt(8.0 - r, 5.0), pt(8.0005, 8.0 + r)),
        (pt(11.0, 1.0), pt(8.0 - r, 3.0)),
    ];
    let scenario = scenario_of(touching_obstacles(), &queries, r);
    for algorithm in Algorithm::ALL {
        let result = plan_with(&scenario, algorithm);
        check_summary(&result);
        for (robot, plan) in scenario.robots.iter().zip(&result.robots) {
            let label = format!("{algorithm:?} {}", robot.id);
            let clearance = check_planned(&label, &scenario.workspace, robot, plan, r);
            assert!(clearance.unwrap() >= r - 1e-9, "{label}: clearance {clearance:?}");
        }
    }
}

#[test]
fn a_start_or_goal_closer_than_the_radius_by_1e_9_is_refused_naming_the_field() {
    let r = TOUCHING_RADIUS;
    let too_close = [
        (
            pt(4.0 - r + 1e-9, 5.0),
            pt(11.0, 9.0),
            "robots[0].start",
            "obstacle A",
        ),
        (
            pt(1.0, 1.0),
            pt(5.0, 6.0 + r - 1e-9),
            "robots[0].goal",
            "obstacle A",
        ),
        (
            pt(1.0, 1.0),
            pt(6.375 - 1e-9, 6.5),
            "robots[0].goal",
            "obstacle A",
        ),
        (
            pt(8.0 - r + 1e-9, 5.0),
            pt(1.0, 1.0),
            "robots[0].start",
            "obstacle W",
        ),
    ];
    for (start, goal, field, obstacle) in too_close {
        let scenario = scenario_of(touching_obstacles(), &[(start, goal)], r);
        for algorithm in Algorithm::ALL {
            let mut scenario = scenario.clone();
            scenario.algorithm = algorithm;
            let error = plan(&scenario)
                .expect_err("a point closer than the radius")
                .to_string();
            assert!(error.contains(field), "{algorithm:?}: {error}");
            assert!(
                error.contains("m from") && error.contains(obstacle),
                "{algorithm:?}: {error}"
            );
            assert!(error.contains("0.62499999"), "{algorithm:?}: {error}");
        }
    }
}
