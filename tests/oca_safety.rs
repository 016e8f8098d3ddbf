//! OCA keeps its safety distance under coordination (issue 12 item 5): the side steps and CCBS
//! wait points a coordinated OCA robot may use are placed in the space inflated by radius + safety
//! distance, so every planned OCA robot that did not fall back keeps radius + safety distance from
//! the ORIGINAL obstacles along its whole driven path (clearance recomputed here), whenever its
//! start and goal themselves have that much room. Checked on the paper map with small robots (the
//! case an outside tester found at 0.172 m < 0.25 m) and on random maps of rectangles.

mod common;

use common::{path_clearance, pt};
use fleetplan::geometry::Point;
use fleetplan::planner::plan;
use fleetplan::result::RobotStatus;
use fleetplan::scenario::{Algorithm, Bounds, Coordination, Obstacle, Robot, Scenario, Workspace};
use proptest::prelude::*;

fn polygons(workspace: &Workspace) -> Vec<Vec<Point>> {
    workspace.obstacles.iter().map(|o| o.vertices.clone()).collect()
}

/// Is `p` at least `room` from every obstacle and inside the bounds shrunk by `room`?
fn has_room(workspace: &Workspace, p: Point, room: f64) -> bool {
    let b = &workspace.bounds;
    let inside =
        p.x >= b.min.x + room && p.x <= b.max.x - room && p.y >= b.min.y + room && p.y <= b.max.y - room;
    inside && path_clearance(&[p], &polygons(workspace)).is_none_or(|c| c >= room + 1e-6)
}

/// Plans `scenario` with OCA under `coordination` and checks every eligible robot's clearance;
/// returns how many robots were checked.
fn check_oca_keeps_its_safety_distance(
    scenario: &Scenario,
    coordination: Coordination,
) -> Result<usize, String> {
    let mut scenario = scenario.clone();
    scenario.algorithm = Algorithm::Oca;
    scenario.parameters.coordination = coordination;
    let result = plan(&scenario).map_err(|error| format!("plan failed: {error}"))?;
    let safety = scenario.parameters.safety_distance;
    let originals = polygons(&scenario.workspace);
    let mut checked = 0;
    for (robot, planned) in scenario.robots.iter().zip(&result.robots) {
        let room = robot.radius + safety;
        if planned.status != RobotStatus::Planned
            || planned.fallback
            || !has_room(&scenario.workspace, robot.start, room)
            || !has_room(&scenario.workspace, robot.goal, room)
        {
            continue;
        }
        checked += 1;
        if let Some(clearance) = path_clearance(&planned.waypoints, &originals) {
            if clearance < room - 1e-6 {
                return Err(format!(
                    "{coordination:?}: robot {} came within {clearance} m of an obstacle, radius + safety \
                     distance is {room} m, without fallback; waypoints {:?}",
                    robot.id, planned.waypoints
                ));
            }
        }
    }
    Ok(checked)
}

#[test]
fn small_robots_on_the_paper_map_keep_the_safety_distance_under_every_coordination() {
    let mut scenario = fleetplan::sample_maps::paper_scenario();
    for robot in &mut scenario.robots {
        robot.radius = 0.15;
    }
    scenario.parameters.safety_distance = 0.1;
    let mut checked = 0;
    for coordination in [
        Coordination::Reservations,
        Coordination::Ccbs,
        Coordination::Penalty,
        Coordination::None,
    ] {
        checked += check_oca_keeps_its_safety_distance(&scenario, coordination).unwrap();
    }
    assert!(checked >= 8, "only {checked} robots had room at start and goal");
}

fn rectangle(id: usize, x: f64, y: f64, w: f64, h: f64) -> Obstacle {
    Obstacle {
        id: format!("O{id}"),
        vertices: vec![pt(x, y), pt(x + w, y), pt(x + w, y + h), pt(x, y + h)],
    }
}

/// 3-8 rectangles in a 12 m × 10 m room and up to 4 robots of radius 0.15-0.3 whose starts and
/// goals are places along the walls free at their radius, safety distance 0.05-0.3 m.
fn random_scenario() -> impl Strategy<Value = Scenario> {
    let rectangles = prop::collection::vec((1.5..9.0f64, 1.5..7.5f64, 0.3..2.0f64, 0.3..2.0f64), 3..8);
    let robots = prop::collection::vec((0usize..40, 0usize..40), 2..5);
    (rectangles, robots, 0.15..0.3f64, 0.05..0.3f64).prop_map(|(rectangles, robots, radius, safety)| {
        // Starts and goals on a ring of places along the walls, each used once.
        let places: Vec<Point> = (0..40)
            .map(|k| {
                let f = k as f64 / 10.0;
                match k / 10 {
                    0 => pt(0.6 + f * 10.8, 0.6),
                    1 => pt(11.4, 0.6 + (f - 1.0) * 8.8),
                    2 => pt(11.4 - (f - 2.0) * 10.8, 9.4),
                    _ => pt(0.6, 9.4 - (f - 3.0) * 8.8),
                }
            })
            .collect();
        let mut used = std::collections::HashSet::new();
        let robots = robots
            .into_iter()
            .enumerate()
            .filter_map(|(i, (s, g))| {
                let (s, g) = (s % 40, (g % 40 + if g % 40 == s % 40 { 1 } else { 0 }) % 40);
                (used.insert(s) && used.insert(g)).then(|| Robot {
                    id: format!("R{i}"),
                    start: places[s],
                    goal: places[g],
                    radius,
                    speed: 1.0,
                    departure: 0.0,
                })
            })
            .collect();
        let mut scenario = Scenario {
            workspace: Workspace {
                bounds: Bounds {
                    min: pt(0.0, 0.0),
                    max: pt(12.0, 10.0),
                },
                obstacles: rectangles
                    .into_iter()
                    .enumerate()
                    .map(|(i, (x, y, w, h))| rectangle(i, x, y, w, h))
                    .collect(),
            }
            .into(),
            robots,
            algorithm: Algorithm::Oca,
            parameters: Default::default(),
        };
        scenario.parameters.safety_distance = safety;
        // Only robots whose start and goal are free at their radius (a valid scenario).
        let workspace = scenario.workspace.clone();
        scenario.robots.retain(|robot| {
            has_room(&workspace, robot.start, robot.radius) && has_room(&workspace, robot.goal, robot.radius)
        });
        scenario
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn oca_keeps_its_safety_distance_on_random_maps_with_coordination(scenario in random_scenario()) {
        for coordination in [Coordination::Reservations, Coordination::Ccbs] {
            check_oca_keeps_its_safety_distance(&scenario, coordination).map_err(TestCaseError::fail)?;
        }
    }
}

/// Issue 12's corridor (1 m wide, a pocket 1 m wide and 2 m deep below its middle) with `a` and
/// `b` swapping ends, OCA under CCBS (the only way through is one robot waiting in the pocket).
fn corridor_swap(radius: f64, safety: f64) -> Scenario {
    let robot = |id: &str, start: Point, goal: Point| Robot {
        id: id.into(),
        start,
        goal,
        radius,
        speed: 1.0,
        departure: 0.0,
    };
    let wall = |id: usize, x0: f64, x1: f64| rectangle(id, x0, 0.0, x1 - x0, 2.0);
    let mut scenario = Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(10.0, 3.0),
            },
            obstacles: vec![wall(0, 0.0, 4.5), wall(1, 5.5, 10.0)],
        }
        .into(),
        robots: vec![
            robot("a", pt(0.5, 2.5), pt(9.5, 2.5)),
            robot("b", pt(9.5, 2.5), pt(0.5, 2.5)),
        ],
        algorithm: Algorithm::Oca,
        parameters: Default::default(),
    };
    scenario.parameters.safety_distance = safety;
    scenario.parameters.separation_margin = 0.05;
    scenario.parameters.coordination = Coordination::Ccbs;
    scenario
}

#[test]
fn the_corridor_swap_waits_in_the_pocket_at_the_safety_distance_when_it_fits() {
    // Radius 0.25 + safety 0.2 = 0.45 < 0.5: corridor and pocket stay open in the safety space.
    let scenario = corridor_swap(0.25, 0.2);
    let result = plan(&scenario).unwrap();
    let originals = polygons(&scenario.workspace);
    for planned in &result.robots {
        assert_eq!(planned.status, RobotStatus::Planned, "{:?}", planned.reason);
        assert!(
            !planned.fallback,
            "{}: fell back although 0.45 m fits",
            planned.id
        );
        let clearance = path_clearance(&planned.waypoints, &originals).unwrap();
        assert!(clearance >= 0.45 - 1e-6, "{}: clearance {clearance}", planned.id);
    }
    assert!(
        result
            .robots
            .iter()
            .any(|p| p.waypoints.iter().any(|w| w.y < 2.0)),
        "one robot must wait in the pocket"
    );
    // Radius 0.3 + safety 0.25 = 0.55 > 0.5: the corridor is closed at the safety distance, so
    // OCA falls back to the radius space and says so.
    let result = plan(&corridor_swap(0.3, 0.25)).unwrap();
    for planned in &result.robots {
        assert_eq!(planned.status, RobotStatus::Planned, "{:?}", planned.reason);
        assert!(
            planned.fallback,
            "{}: the safety distance cannot be kept here",
            planned.id
        );
    }
}
