//! Fuzz and validation tests: random and garbage scenarios (huge and tiny coordinates, NaN and
//! infinities, duplicate and collinear points, zero-area polygons, spikes, bow-ties, touching and
//! nested polygons, inverted bounds, empty fleets, bad radii and speeds) go through
//! `validate::validate_scenario` and `planner::plan` for all three algorithms. Each must return a
//! result or an error, never panic, and finish within a time bound (each case runs in its own
//! thread; a hang fails the test instead of blocking CI).
//!
//! Table tests check that every validation class is rejected with `PlanError::Invalid` naming the
//! offending field, and that unreachable goals are a per-robot status, not an error.
//!
//! Case counts: `PROPTEST_CASES` overrides the defaults below.

mod common;

use std::sync::mpsc;
use std::time::Duration;

use common::{path_clearance, pt, Region};
use fleetplan::error::{InvalidInput, PlanError};
use fleetplan::geometry::Point;
use fleetplan::result::{PlanResult, RobotStatus};
use fleetplan::scenario::{
    Algorithm, Bounds, Coordination, Obstacle, Parameters, Robot, Scenario, Search, Workspace,
};
use fleetplan::validate::validate_scenario;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

use fleetplan::planner::plan;

/// Generous bound for one fuzz case (validation plus three planners).
const CASE_TIMEOUT: Duration = Duration::from_secs(20);

fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Runs `f` on its own thread; Err when it panics or does not finish within `timeout`.
fn run_bounded<T: Send + 'static>(
    timeout: Duration,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, String> {
    let (sender, receiver) = mpsc::channel();
    let handle = std::thread::Builder::new()
        .name("fuzz-case".into())
        .spawn(move || {
            let _ = sender.send(f());
        })
        .expect("spawn");
    match receiver.recv_timeout(timeout) {
        Ok(value) => {
            let _ = handle.join();
            Ok(value)
        }
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("did not finish within {timeout:?} (hang?)")),
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            let payload = handle.join().err();
            let message = payload
                .as_ref()
                .and_then(|p| {
                    p.downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                })
                .unwrap_or_else(|| "unknown panic".into());
            Err(format!("panicked: {message}"))
        }
    }
}

struct Outcome {
    validation: Result<(), InvalidInput>,
    plans: Vec<(Algorithm, Result<PlanResult, PlanError>)>,
}

fn run_everything(scenario: &Scenario) -> Result<Outcome, String> {
    let scenario = scenario.clone();
    run_bounded(CASE_TIMEOUT, move || {
        let validation = validate_scenario(&scenario);
        let plans = Algorithm::ALL
            .iter()
            .map(|&algorithm| {
                let mut s = scenario.clone();
                s.algorithm = algorithm;
                (algorithm, plan(&s))
            })
            .collect();
        Outcome { validation, plans }
    })
}

fn finite(p: Point) -> bool {
    p.x.is_finite() && p.y.is_finite()
}

fn coordinates(scenario: &Scenario) -> impl Iterator<Item = f64> + '_ {
    let b = &scenario.workspace.bounds;
    let obstacles = scenario
        .workspace
        .obstacles
        .iter()
        .flat_map(|o| o.vertices.iter());
    let robots = scenario.robots.iter().flat_map(|r| [&r.start, &r.goal]);
    [&b.min, &b.max]
        .into_iter()
        .chain(obstacles)
        .chain(robots)
        .flat_map(|p| [p.x, p.y])
}

/// Largest coordinate magnitude.
fn magnitude(scenario: &Scenario) -> f64 {
    coordinates(scenario).map(f64::abs).fold(0.0, f64::max)
}

/// Can the exact checker of `tests/common` decide this scenario (no product under- or overflows)?
fn tame(scenario: &Scenario) -> bool {
    coordinates(scenario).all(|c| c == 0.0 || (1e-100..=1e100).contains(&c.abs()))
}

/// What must hold whatever the input: no panic, no hang, validation errors are planning errors,
/// and results are well-formed.
fn check_outcome(scenario: &Scenario) -> Result<(), TestCaseError> {
    let outcome = run_everything(scenario).map_err(TestCaseError::fail)?;
    for (algorithm, planned) in &outcome.plans {
        match (&outcome.validation, planned) {
            (Err(invalid), Ok(_)) => {
                prop_assert!(
                    false,
                    "{algorithm:?}: validation rejects ({invalid}) but plan succeeds"
                )
            }
            (Err(_), Err(PlanError::Invalid(_))) => {}
            (Err(invalid), Err(other)) => {
                prop_assert!(
                    false,
                    "{algorithm:?}: validation rejects ({invalid}) but plan fails with {other}"
                )
            }
            (Ok(()), Err(PlanError::Invalid(e))) => {
                // Only what needs the configuration space may be rejected after validation.
                let field = e.field.to_string();
                prop_assert!(
                    field.starts_with("robots["),
                    "{algorithm:?}: validation passed, plan rejects a non-robot field: {e}"
                );
            }
            (Ok(()), Err(PlanError::Geometry(_))) => {}
            (Ok(()), Err(PlanError::DeadlineExceeded)) => {
                prop_assert!(false, "{algorithm:?}: planning without a deadline reports one")
            }
            (Ok(()), Err(PlanError::LimitExceeded(limit))) => {
                let message = limit.to_string();
                prop_assert!(
                    false,
                    "{algorithm:?}: planning without a budget reports {message}"
                )
            }
            (Ok(()), Ok(result)) => {
                prop_assert_eq!(result.algorithm, *algorithm);
                prop_assert_eq!(result.robots.len(), scenario.robots.len());
                let originals: Vec<Vec<Point>> = scenario
                    .workspace
                    .obstacles
                    .iter()
                    .map(|o| o.vertices.clone())
                    .collect();
                let exact = tame(scenario).then(|| Region::from_polygons(&originals));
                for (robot, plan) in scenario.robots.iter().zip(&result.robots) {
                    prop_assert_eq!(&plan.id, &robot.id);
                    if let (Some(region), RobotStatus::Planned) = (&exact, plan.status) {
                        if let Err(message) = region.path_is_free(&plan.waypoints) {
                            prop_assert!(
                                false,
                                "{algorithm:?} {}: {:?}: {message}",
                                robot.id,
                                plan.waypoints
                            );
                        }
                        let tolerance = 1e-9 + 1e-14 * magnitude(scenario);
                        if let Some(c) = path_clearance(&plan.waypoints, &originals) {
                            prop_assert!(
                                c >= robot.radius - tolerance,
                                "{algorithm:?} {}: clearance {c} < radius {}",
                                robot.id,
                                robot.radius
                            );
                        }
                    }
                    match plan.status {
                        RobotStatus::Planned => {
                            // A robot already at its goal may have the single waypoint [start].
                            let needed = if robot.start == robot.goal { 1 } else { 2 };
                            prop_assert!(
                                plan.waypoints.len() >= needed,
                                "{algorithm:?}: planned path too short"
                            );
                            prop_assert_eq!(plan.waypoints[0], robot.start);
                            prop_assert_eq!(*plan.waypoints.last().unwrap(), robot.goal);
                            prop_assert!(plan.waypoints.iter().all(|w| finite(*w)), "non-finite waypoint");
                            prop_assert!(plan.length.is_finite() && plan.length >= 0.0);
                            prop_assert!(plan.arrival_time.is_some_and(|t| t.is_finite() && t >= 0.0));
                        }
                        RobotStatus::Unreachable | RobotStatus::Failed => {
                            prop_assert!(plan.waypoints.is_empty());
                            prop_assert_eq!(plan.arrival_time, None);
                            prop_assert!(plan.reason.is_some());
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Garbage generators
// ---------------------------------------------------------------------------------------------

fn garbage_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        20 => (-40..=80i32).prop_map(|k| k as f64 * 0.25),
        10 => -1e3..1e3f64,
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(1e308), Just(f64::MAX), Just(f64::MIN)],
        1 => prop_oneof![Just(1e-300), Just(-1e-300), Just(5e-324), Just(f64::MIN_POSITIVE), Just(-0.0)],
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        1 => any::<f64>(),
    ]
}

fn garbage_point() -> impl Strategy<Value = Point> {
    (garbage_number(), garbage_number()).prop_map(|(x, y)| pt(x, y))
}

/// A rectangle-ish base polygon on the grid.
fn base_polygon() -> impl Strategy<Value = Vec<Point>> {
    (0..16i32, 0..16i32, 1..8i32, 1..8i32).prop_map(|(x, y, w, h)| {
        let g = |a: i32, b: i32| pt(a as f64 * 0.5, b as f64 * 0.5);
        vec![g(x, y), g(x + w, y), g(x + w, y + h), g(x, y + h)]
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    None,
    DuplicateConsecutive(usize),
    DuplicateNonConsecutive(usize),
    CollinearInsert(usize),
    Spike(usize, Point),
    BowTie,
    ZeroArea,
    Reverse,
    Truncate(usize),
    Replace(usize, Point),
    Scale(f64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => Just(Mutation::None),
        1 => (0..8usize).prop_map(Mutation::DuplicateConsecutive),
        1 => (0..8usize).prop_map(Mutation::DuplicateNonConsecutive),
        1 => (0..8usize).prop_map(Mutation::CollinearInsert),
        1 => ((0..8usize), garbage_point()).prop_map(|(i, p)| Mutation::Spike(i, p)),
        1 => Just(Mutation::BowTie),
        1 => Just(Mutation::ZeroArea),
        1 => Just(Mutation::Reverse),
        1 => (0..3usize).prop_map(Mutation::Truncate),
        1 => ((0..8usize), garbage_point()).prop_map(|(i, p)| Mutation::Replace(i, p)),
        1 => prop_oneof![Just(1e300), Just(1e-300), Just(1e150), Just(1e-150), Just(-1.0), Just(0.0)]
            .prop_map(Mutation::Scale),
    ]
}

fn apply(mut polygon: Vec<Point>, mutation: &Mutation) -> Vec<Point> {
    let n = polygon.len().max(1);
    match mutation {
        Mutation::None => {}
        Mutation::DuplicateConsecutive(i) => {
            let i = i % n;
            if let Some(&p) = polygon.get(i) {
                polygon.insert(i, p);
            }
        }
        Mutation::DuplicateNonConsecutive(i) => {
            if let Some(&p) = polygon.get(i % n) {
                polygon.insert((i + 2) % n, p);
            }
        }
        Mutation::CollinearInsert(i) => {
            let i = i % n;
            if polygon.len() >= 2 {
                let a = polygon[i];
                let b = polygon[(i + 1) % polygon.len()];
                polygon.insert(i + 1, pt((a.x + b.x) / 2.0, (a.y + b.y) / 2.0));
            }
        }
        Mutation::Spike(i, p) => {
            let i = i % n;
            if let Some(&a) = polygon.get(i) {
                polygon.insert(i + 1, *p);
                polygon.insert(i + 2, a);
            }
        }
        Mutation::BowTie => {
            if polygon.len() >= 4 {
                polygon.swap(1, 2);
            }
        }
        Mutation::ZeroArea => {
            let k = polygon.len();
            polygon = (0..k).map(|i| pt(i as f64, 2.0 * i as f64)).collect();
        }
        Mutation::Reverse => polygon.reverse(),
        Mutation::Truncate(k) => polygon.truncate(*k),
        Mutation::Replace(i, p) => {
            let i = i % n;
            if i < polygon.len() {
                polygon[i] = *p;
            }
        }
        Mutation::Scale(s) => {
            for p in polygon.iter_mut() {
                *p = pt(p.x * s, p.y * s);
            }
        }
    }
    polygon
}

fn obstacle_vertices() -> impl Strategy<Value = Vec<Point>> {
    prop_oneof![
        6 => (base_polygon(), mutation()).prop_map(|(p, m)| apply(p, &m)),
        1 => prop::collection::vec(garbage_point(), 0..10),
        // Nested: a rectangle well inside another one.
        1 => base_polygon().prop_map(|p| {
            let c = pt((p[0].x + p[2].x) / 2.0, (p[0].y + p[2].y) / 2.0);
            vec![pt(c.x - 0.1, c.y - 0.1), pt(c.x + 0.1, c.y - 0.1), pt(c.x + 0.1, c.y + 0.1), pt(c.x - 0.1, c.y + 0.1)]
        }),
    ]
}

fn bounds() -> impl Strategy<Value = Bounds> {
    prop_oneof![
        6 => Just(Bounds { min: pt(0.0, 0.0), max: pt(10.0, 10.0) }),
        1 => Just(Bounds { min: pt(10.0, 0.0), max: pt(0.0, 10.0) }),
        1 => Just(Bounds { min: pt(0.0, 5.0), max: pt(10.0, 5.0) }),
        1 => Just(Bounds { min: pt(-1e300, -1e300), max: pt(1e300, 1e300) }),
        1 => Just(Bounds { min: pt(0.0, 0.0), max: pt(1e-300, 1e-300) }),
        2 => (garbage_point(), garbage_point()).prop_map(|(min, max)| Bounds { min, max }),
    ]
}

fn robot() -> impl Strategy<Value = Robot> {
    let point = prop_oneof![
        4 => (0..=20i32, 0..=20i32).prop_map(|(x, y)| pt(x as f64 * 0.5, y as f64 * 0.5)),
        1 => garbage_point(),
    ];
    let radius = prop_oneof![
        4 => prop_oneof![Just(0.0), Just(0.1), Just(0.3), Just(1.0)],
        1 => prop_oneof![Just(-0.1), Just(1e10), Just(1e300), Just(f64::NAN), Just(f64::INFINITY), Just(1e-300)],
    ];
    let speed = prop_oneof![
        4 => prop_oneof![Just(1.0), Just(0.5), Just(2.0)],
        1 => prop_oneof![Just(0.0), Just(-1.0), Just(f64::NAN), Just(f64::INFINITY), Just(1e-300), Just(1e300)],
    ];
    let departure = prop_oneof![
        4 => Just(0.0),
        2 => 0.0..20.0f64,
        1 => prop_oneof![Just(-1.0), Just(f64::NAN), Just(f64::INFINITY), Just(1e300)],
    ];
    (0..4u8, point.clone(), point, radius, speed, departure).prop_map(
        |(id, start, goal, radius, speed, departure)| Robot {
            id: format!("R{id}"),
            start,
            goal,
            radius,
            speed,
            departure,
        },
    )
}

fn parameters() -> impl Strategy<Value = Parameters> {
    let value = prop_oneof![
        6 => Just(None),
        1 => prop_oneof![Just(-1.0), Just(0.0), Just(f64::NAN), Just(f64::INFINITY), Just(1e300), Just(1e-300)]
            .prop_map(Some),
    ];
    (
        value.clone(),
        value.clone(),
        value.clone(),
        value,
        prop_oneof![6 => Just(32u32), 1 => Just(0u32), 1 => Just(3u32), 1 => Just(4u32), 1 => Just(5000u32)],
        prop_oneof![Just(Search::Dijkstra), Just(Search::Astar)],
        prop_oneof![4 => Just(8u32), 1 => Just(0u32), 1 => Just(64u32), 1 => Just(1000u32)],
        prop_oneof![
            Just(Coordination::Reservations),
            Just(Coordination::Penalty),
            Just(Coordination::None)
        ],
    )
        .prop_map(
            |(safety, clearance, alpha, beta, arc_segments, search, rounds, coordination)| {
                let d = Parameters::default();
                Parameters {
                    safety_distance: safety.unwrap_or(d.safety_distance),
                    clearance: clearance.unwrap_or(d.clearance),
                    alpha: alpha.unwrap_or(d.alpha),
                    beta: beta.unwrap_or(d.beta),
                    arc_segments,
                    search,
                    max_refinement_rounds: rounds,
                    coordination,
                    ..d
                }
            },
        )
}

fn algorithm() -> impl Strategy<Value = Algorithm> {
    prop_oneof![Just(Algorithm::Mrpp), Just(Algorithm::Ca), Just(Algorithm::Oca)]
}

fn garbage_scenario() -> impl Strategy<Value = Scenario> {
    (
        bounds(),
        prop::collection::vec((0..6u8, obstacle_vertices()), 0..7),
        prop::collection::vec(robot(), 0..4),
        algorithm(),
        parameters(),
    )
        .prop_map(|(bounds, obstacles, robots, algorithm, parameters)| Scenario {
            workspace: Workspace {
                bounds,
                obstacles: obstacles
                    .into_iter()
                    .map(|(id, vertices)| Obstacle {
                        id: format!("O{id}"),
                        vertices,
                    })
                    .collect(),
            }
            .into(),
            robots,
            algorithm,
            parameters,
        })
}

/// Degenerate geometry in otherwise valid documents, so that most cases pass validation and
/// reach the planners: valid bounds, unique ids, sane robots and parameters, but obstacles with
/// duplicate, collinear and spike vertices, touching, nested and overlapping polygons.
fn degenerate_geometry_scenario() -> impl Strategy<Value = Scenario> {
    let point = (0..=20i32, 0..=20i32).prop_map(|(x, y)| pt(x as f64 * 0.5, y as f64 * 0.5));
    let robot = (
        point.clone(),
        point,
        prop_oneof![Just(0.0), Just(0.1), Just(0.25), Just(0.5)],
    );
    (
        prop::collection::vec(obstacle_vertices(), 0..8),
        prop::collection::vec(robot, 1..4),
        algorithm(),
        prop_oneof![Just(4u32), Just(8), Just(32)],
        prop_oneof![Just(Search::Dijkstra), Just(Search::Astar)],
    )
        .prop_map(|(obstacles, robots, algorithm, arc_segments, search)| Scenario {
            workspace: Workspace {
                bounds: Bounds {
                    min: pt(0.0, 0.0),
                    max: pt(10.0, 10.0),
                },
                obstacles: obstacles
                    .into_iter()
                    .enumerate()
                    .map(|(i, vertices)| Obstacle {
                        id: format!("O{i}"),
                        vertices,
                    })
                    .collect(),
            }
            .into(),
            robots: robots
                .into_iter()
                .enumerate()
                .map(|(i, (start, goal, radius))| Robot {
                    id: format!("R{i}"),
                    start,
                    goal,
                    radius,
                    speed: 1.0,
                    departure: 0.0,
                })
                .collect(),
            algorithm,
            parameters: Parameters {
                arc_segments,
                search,
                ..Parameters::default()
            },
        })
}

/// The paper map, scaled (huge and tiny), with a few robots: valid documents with extreme numbers.
fn scaled_paper_scenario() -> impl Strategy<Value = Scenario> {
    (
        prop_oneof![
            Just(1e300),
            Just(1e150),
            Just(1e6),
            Just(1e5),
            Just(1.0),
            Just(1e-3),
            Just(1e-6),
            Just(1e-9),
            Just(1e-150),
            Just(1e-300)
        ],
        prop_oneof![3 => Just(0.0), 1 => Just(999_980.0), 1 => Just(-999_990.0), 1 => Just(123_456.789)],
        algorithm(),
        prop::collection::vec(0..5usize, 1..3),
    )
        .prop_map(|(scale, offset, algorithm, robot_indices)| {
            let mut s = fleetplan::sample_maps::paper_scenario();
            let sc = |p: Point| pt(p.x * scale + offset, p.y * scale + offset);
            std::sync::Arc::make_mut(&mut s.workspace).bounds = Bounds {
                min: sc(s.workspace.bounds.min),
                max: sc(s.workspace.bounds.max),
            };
            for o in &mut std::sync::Arc::make_mut(&mut s.workspace).obstacles {
                for v in &mut o.vertices {
                    *v = sc(*v);
                }
            }
            let all = s.robots.clone();
            s.robots = robot_indices
                .iter()
                .enumerate()
                .map(|(k, &i)| {
                    let mut r = all[i].clone();
                    r.id = format!("{}-{k}", r.id);
                    r.start = sc(r.start);
                    r.goal = sc(r.goal);
                    r.radius *= scale;
                    r
                })
                .collect();
            s.parameters.safety_distance *= scale;
            s.parameters.clearance *= scale;
            s.algorithm = algorithm;
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(512), ..ProptestConfig::default() })]

    #[test]
    fn garbage_scenarios_never_panic_or_hang(scenario in garbage_scenario()) {
        check_outcome(&scenario)?;
    }

    #[test]
    fn degenerate_geometry_never_panics_or_hangs(scenario in degenerate_geometry_scenario()) {
        check_outcome(&scenario)?;
    }

    #[test]
    fn extreme_scale_scenarios_never_panic_or_hang(scenario in scaled_paper_scenario()) {
        check_outcome(&scenario)?;
    }
}

#[test]
fn timeout_guard_detects_a_hang_and_a_panic() {
    let hang = run_bounded(Duration::from_millis(50), || {
        std::thread::sleep(Duration::from_secs(5))
    });
    assert!(hang.is_err());
    let panic = run_bounded(Duration::from_secs(5), || -> () { panic!("boom") });
    assert!(panic.unwrap_err().contains("boom"));
    assert_eq!(run_bounded(Duration::from_secs(5), || 7).unwrap(), 7);
}

// ---------------------------------------------------------------------------------------------
// Validation table
// ---------------------------------------------------------------------------------------------

fn rectangle(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
    Obstacle {
        id: id.into(),
        vertices: vec![pt(x0, y0), pt(x1, y0), pt(x1, y1), pt(x0, y1)],
    }
}

fn base_scenario() -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(10.0, 9.0),
            },
            obstacles: vec![
                rectangle("O1", 1.0, 1.0, 2.0, 2.0),
                rectangle("O2", 5.0, 5.0, 6.0, 7.0),
            ],
        }
        .into(),
        robots: vec![
            Robot {
                id: "R1".into(),
                start: pt(0.5, 0.5),
                goal: pt(9.5, 8.5),
                radius: 0.2,
                speed: 1.0,
                departure: 0.0,
            },
            Robot {
                id: "R2".into(),
                start: pt(9.0, 0.5),
                goal: pt(0.5, 8.0),
                radius: 0.1,
                speed: 1.5,
                departure: 0.0,
            },
        ],
        algorithm: Algorithm::Mrpp,
        parameters: Parameters::default(),
    }
}

type Edit = fn(&mut Scenario);

/// (description, edit, expected field path prefix, whether `validate_scenario` alone must catch it).
fn invalid_cases() -> Vec<(&'static str, Edit, &'static str, bool)> {
    vec![
        (
            "NaN vertex",
            |s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[1].vertices[2].x = f64::NAN,
            "workspace.obstacles[1].vertices",
            true,
        ),
        (
            "infinite vertex",
            |s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[1].vertices[0].y = f64::INFINITY,
            "workspace.obstacles[1].vertices",
            true,
        ),
        (
            "two distinct vertices",
            |s| {
                std::sync::Arc::make_mut(&mut s.workspace).obstacles[1].vertices =
                    vec![pt(5.0, 5.0), pt(6.0, 6.0), pt(5.0, 5.0), pt(6.0, 6.0)]
            },
            "workspace.obstacles[1].vertices",
            true,
        ),
        (
            "two vertices",
            |s| {
                std::sync::Arc::make_mut(&mut s.workspace).obstacles[0]
                    .vertices
                    .truncate(2)
            },
            "workspace.obstacles[0].vertices",
            true,
        ),
        (
            "zero area",
            |s| {
                std::sync::Arc::make_mut(&mut s.workspace).obstacles[1].vertices =
                    vec![pt(5.0, 5.0), pt(6.0, 6.0), pt(7.0, 7.0)]
            },
            "workspace.obstacles[1].vertices",
            true,
        ),
        (
            "bow-tie",
            |s| {
                std::sync::Arc::make_mut(&mut s.workspace).obstacles[1].vertices =
                    vec![pt(5.0, 5.0), pt(6.0, 7.0), pt(6.0, 5.0), pt(5.0, 7.0)]
            },
            "workspace.obstacles[1].vertices",
            true,
        ),
        (
            "self-touching vertex",
            |s| {
                std::sync::Arc::make_mut(&mut s.workspace).obstacles[1].vertices = vec![
                    pt(5.0, 5.0),
                    pt(7.0, 5.0),
                    pt(6.0, 6.0),
                    pt(7.0, 7.0),
                    pt(5.0, 7.0),
                    pt(6.0, 6.0),
                ]
            },
            "workspace.obstacles[1].vertices",
            true,
        ),
        (
            "NaN bounds",
            |s| std::sync::Arc::make_mut(&mut s.workspace).bounds.min.x = f64::NAN,
            "workspace.bounds",
            true,
        ),
        (
            "infinite bounds",
            |s| std::sync::Arc::make_mut(&mut s.workspace).bounds.max.y = f64::INFINITY,
            "workspace.bounds",
            true,
        ),
        (
            "inverted bounds",
            |s| std::sync::Arc::make_mut(&mut s.workspace).bounds.min.x = 11.0,
            "workspace.bounds",
            true,
        ),
        (
            "empty bounds",
            |s| std::sync::Arc::make_mut(&mut s.workspace).bounds.max.y = 0.0,
            "workspace.bounds",
            true,
        ),
        (
            "start outside bounds",
            |s| s.robots[0].start = pt(-0.5, 0.5),
            "robots[0].start",
            false,
        ),
        (
            "goal outside bounds",
            |s| s.robots[1].goal = pt(0.5, 9.5),
            "robots[1].goal",
            false,
        ),
        (
            "NaN start",
            |s| s.robots[0].start.y = f64::NAN,
            "robots[0].start",
            true,
        ),
        (
            "start inside an obstacle",
            |s| s.robots[0].start = pt(1.5, 1.5),
            "robots[0].start",
            false,
        ),
        (
            "goal inside an obstacle inflated by the radius",
            |s| s.robots[0].goal = pt(2.1, 1.5),
            "robots[0].goal",
            false,
        ),
        (
            "start near a wall closer than the radius",
            |s| s.robots[0].start = pt(0.1, 4.0),
            "robots[0].start",
            false,
        ),
        (
            "duplicate robot id",
            |s| s.robots[1].id = "R1".into(),
            "robots[1].id",
            true,
        ),
        (
            "duplicate obstacle id",
            |s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[1].id = "O1".into(),
            "workspace.obstacles[1].id",
            true,
        ),
        (
            "negative radius",
            |s| s.robots[0].radius = -0.1,
            "robots[0].radius",
            true,
        ),
        (
            "NaN radius",
            |s| s.robots[1].radius = f64::NAN,
            "robots[1].radius",
            true,
        ),
        (
            "infinite radius",
            |s| s.robots[1].radius = f64::INFINITY,
            "robots[1].radius",
            true,
        ),
        ("zero speed", |s| s.robots[0].speed = 0.0, "robots[0].speed", true),
        (
            "negative speed",
            |s| s.robots[1].speed = -1.0,
            "robots[1].speed",
            true,
        ),
        (
            "NaN speed",
            |s| s.robots[0].speed = f64::NAN,
            "robots[0].speed",
            true,
        ),
        (
            "infinite speed",
            |s| s.robots[0].speed = f64::INFINITY,
            "robots[0].speed",
            true,
        ),
        (
            "negative safety distance",
            |s| s.parameters.safety_distance = -0.1,
            "parameters.safety_distance",
            true,
        ),
        (
            "zero clearance",
            |s| s.parameters.clearance = 0.0,
            "parameters.clearance",
            true,
        ),
        (
            "NaN clearance",
            |s| s.parameters.clearance = f64::NAN,
            "parameters.clearance",
            true,
        ),
        (
            "negative alpha",
            |s| s.parameters.alpha = -1.0,
            "parameters.alpha",
            true,
        ),
        (
            "NaN alpha",
            |s| s.parameters.alpha = f64::NAN,
            "parameters.alpha",
            true,
        ),
        (
            "negative beta",
            |s| s.parameters.beta = -0.5,
            "parameters.beta",
            true,
        ),
        (
            "infinite beta",
            |s| s.parameters.beta = f64::INFINITY,
            "parameters.beta",
            true,
        ),
        (
            "too few arc segments",
            |s| s.parameters.arc_segments = 3,
            "parameters.arc_segments",
            true,
        ),
        (
            "too many arc segments",
            |s| s.parameters.arc_segments = 1025,
            "parameters.arc_segments",
            true,
        ),
        (
            "too many refinement rounds",
            |s| s.parameters.max_refinement_rounds = 65,
            "parameters.max_refinement_rounds",
            true,
        ),
    ]
}

#[test]
fn base_scenario_is_valid_and_plans() {
    let scenario = base_scenario();
    assert_eq!(validate_scenario(&scenario), Ok(()));
    for algorithm in Algorithm::ALL {
        let mut s = scenario.clone();
        s.algorithm = algorithm;
        let result = plan(&s).unwrap_or_else(|e| panic!("{algorithm:?}: {e}"));
        assert!(result.robots.iter().all(|r| r.status == RobotStatus::Planned));
    }
}

fn field_of(error: &PlanError) -> Option<String> {
    match error {
        PlanError::Invalid(invalid) => Some(invalid.field.to_string()),
        PlanError::Geometry(_) | PlanError::DeadlineExceeded | PlanError::LimitExceeded(_) => None,
    }
}

#[test]
fn every_validation_class_names_its_field() {
    let mut failures = Vec::new();
    for (name, edit, expected, pure) in invalid_cases() {
        let mut scenario = base_scenario();
        edit(&mut scenario);
        let check_field =
            |field: &str| field.starts_with(expected) && !field.starts_with(&format!("{expected}_"));
        match validate_scenario(&scenario) {
            Err(e) => {
                let field = e.field.to_string();
                if !check_field(&field) {
                    failures.push(format!(
                        "{name}: validate_scenario names `{field}` ({e}), expected `{expected}`"
                    ));
                }
                if e.message.trim().is_empty() {
                    failures.push(format!("{name}: empty message"));
                }
                if !e.to_string().starts_with(&field) {
                    failures.push(format!("{name}: Display `{e}` does not start with the field"));
                }
            }
            Ok(()) if pure => failures.push(format!("{name}: validate_scenario accepts it")),
            Ok(()) => {}
        }
        for algorithm in Algorithm::ALL {
            let mut s = scenario.clone();
            s.algorithm = algorithm;
            match plan(&s) {
                Ok(_) => failures.push(format!("{name}: {algorithm:?} plans it")),
                Err(e) => match field_of(&e) {
                    Some(field) if check_field(&field) => {}
                    _ => failures.push(format!(
                        "{name}: {algorithm:?} fails with `{e}`, expected `{expected}`"
                    )),
                },
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn unknown_algorithm_and_search_are_rejected_with_their_path() {
    let base = serde_json::to_value(base_scenario()).unwrap();
    let mut unknown_algorithm = base.clone();
    unknown_algorithm["algorithm"] = serde_json::json!("rrt");
    let mut unknown_search = base.clone();
    unknown_search["parameters"]["search"] = serde_json::json!("bfs");
    let mut unknown_parameter = base;
    unknown_parameter["parameters"]["gamma"] = serde_json::json!(1.0);
    for (value, expected) in [
        (unknown_algorithm, "algorithm"),
        (unknown_search, "parameters.search"),
        (unknown_parameter, "parameters"),
    ] {
        let text = value.to_string();
        let mut deserializer = serde_json::Deserializer::from_str(&text);
        let error = serde_path_to_error::deserialize::<_, Scenario>(&mut deserializer)
            .expect_err("unknown value must be rejected");
        assert!(
            error.path().to_string().starts_with(expected),
            "path {} for {expected}",
            error.path()
        );
    }
}

#[test]
fn empty_fleet_is_not_a_failure_of_the_library() {
    let mut scenario = base_scenario();
    scenario.robots.clear();
    let outcome = run_everything(&scenario).expect("no panic, no hang");
    for (algorithm, planned) in outcome.plans {
        if let Ok(result) = planned {
            assert!(result.robots.is_empty(), "{algorithm:?}");
            assert_eq!(result.summary.planned, 0);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Unreachable goals are a per-robot status
// ---------------------------------------------------------------------------------------------

/// R1's goal is inside a closed box of four touching walls; R2 can reach its goal.
fn boxed_goal_scenario() -> Scenario {
    let mut s = base_scenario();
    std::sync::Arc::make_mut(&mut s.workspace).obstacles = vec![
        rectangle("south", 6.0, 6.0, 9.0, 6.5),
        rectangle("north", 6.0, 8.0, 9.0, 8.5),
        rectangle("west", 6.0, 6.5, 6.5, 8.0),
        rectangle("east", 8.5, 6.0, 9.0, 8.5),
    ];
    s.robots[0].goal = pt(7.5, 7.25);
    s
}

#[test]
fn unreachable_goal_is_a_status_not_an_error() {
    let scenario = boxed_goal_scenario();
    assert_eq!(validate_scenario(&scenario), Ok(()));
    for algorithm in Algorithm::ALL {
        let mut s = scenario.clone();
        s.algorithm = algorithm;
        let result = plan(&s).unwrap_or_else(|e| panic!("{algorithm:?}: {e}"));
        let boxed = &result.robots[0];
        assert_eq!(boxed.status, RobotStatus::Unreachable, "{algorithm:?}");
        assert!(boxed.waypoints.is_empty());
        let standing: Vec<Point> = boxed.trajectory.iter().map(|p| pt(p.x, p.y)).collect();
        assert_eq!(standing, vec![s.robots[0].start], "it stands at its start");
        assert_eq!(boxed.length, 0.0);
        assert_eq!(boxed.arrival_time, None);
        assert_eq!(boxed.min_clearance, None);
        assert!(
            boxed.reason.as_deref().is_some_and(|r| !r.is_empty()),
            "{algorithm:?}: no reason"
        );
        assert_eq!(result.robots[1].status, RobotStatus::Planned, "{algorithm:?}");
        assert_eq!(result.summary.planned, 1);
        assert_eq!(result.summary.unreachable, 1);
    }
}

#[test]
fn gap_narrower_than_the_robot_is_unreachable_but_wide_enough_for_a_point() {
    // A wall across the map with a 0.3 m gap: a point robot passes, a 0.2 m robot does not. Both
    // start at one place, so they are planned independently.
    let mut s = base_scenario();
    s.parameters.coordination = Coordination::None;
    std::sync::Arc::make_mut(&mut s.workspace).obstacles = vec![
        rectangle("left", -1.0, 4.0, 5.0, 4.5),
        rectangle("right", 5.3, 4.0, 11.0, 4.5),
    ];
    s.robots = vec![
        Robot {
            id: "point".into(),
            start: pt(2.0, 1.0),
            goal: pt(8.0, 8.0),
            radius: 0.0,
            speed: 1.0,
            departure: 0.0,
        },
        Robot {
            id: "disc".into(),
            start: pt(2.0, 1.0),
            goal: pt(8.0, 8.0),
            radius: 0.2,
            speed: 1.0,
            departure: 0.0,
        },
    ];
    for algorithm in Algorithm::ALL {
        s.algorithm = algorithm;
        let result = plan(&s).unwrap_or_else(|e| panic!("{algorithm:?}: {e}"));
        assert_eq!(result.robots[0].status, RobotStatus::Planned, "{algorithm:?}");
        assert_eq!(result.robots[1].status, RobotStatus::Unreachable, "{algorithm:?}");
    }
}
