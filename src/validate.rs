//! Validation of scenario documents: every rejection names the offending field.
//!
//! Supported range: coordinates within ±[`MAX_COORDINATE`] m (10⁶ m); radii, safety distances
//! and clearances at most [`MAX_LENGTH`] m. Checks run in document order (bounds, obstacles,
//! robots, parameters) and the first failure is reported.

use std::collections::HashMap;

use crate::error::{format_point, FieldPath, InvalidInput, Number};
use crate::geometry::cspace::ARC_SEGMENTS;
use crate::geometry::polygon::{all_collinear, without_consecutive_duplicates};
use crate::geometry::simplicity::{find_simplicity_defect, SimplicityDefect};
use crate::geometry::Point;
use crate::scenario::{Bounds, Coordination, Obstacle, Parameters, Robot, Scenario, Workspace};

/// Largest accepted coordinate magnitude, metres.
pub const MAX_COORDINATE: f64 = 1e6;
/// Largest accepted radius, safety distance or clearance, metres.
pub const MAX_LENGTH: f64 = 1e6;
/// Largest accepted departure time, seconds (about 11.6 days).
pub const MAX_TIME: f64 = 1e6;
/// Smallest accepted `lambda2_step`, seconds; the history also has at most
/// [`crate::coordination::history::MAX_STEP_SAMPLES`] fixed-step samples.
pub const MIN_LAMBDA2_STEP: f64 = 1e-3;
/// Largest accepted `max_restarts`.
pub const MAX_RESTARTS: u32 = 1000;
/// Largest accepted `max_expansions`.
pub const MAX_EXPANSIONS: u32 = 10_000_000;
/// Largest accepted `ccbs_time_limit_ms` (one minute).
pub const MAX_CCBS_TIME_LIMIT_MS: u32 = 60_000;
/// Largest accepted `max_refinement_rounds`.
pub const MAX_REFINEMENT_ROUNDS: u32 = 64;
/// Slowest accepted robot speed, metres per second (1 mm/s): slower robots would take years
/// to cross a large map.
pub const MIN_SPEED: f64 = 1e-3;
/// Fastest accepted robot speed, metres per second.
pub const MAX_SPEED: f64 = 1e3;
/// Most characters of a robot id (the same rule as reservations' fleet and robot names).
pub const MAX_ROBOT_ID_CHARS: usize = 200;

/// Checks a workspace on its own (as a map registry does): bounds, then every obstacle (unique
/// ids, simple polygons of non-zero area, finite coordinates in range); `field` is where the
/// workspace sits in the document (`workspace` in a scenario, the root for a bare map).
pub fn validate_workspace(workspace: &Workspace, field: &FieldPath) -> Result<(), InvalidInput> {
    validate_bounds(&workspace.bounds, &field.key("bounds"))?;
    let obstacles = field.key("obstacles");
    let mut obstacle_ids: HashMap<&str, usize> = HashMap::new();
    for (index, obstacle) in workspace.obstacles.iter().enumerate() {
        let field = obstacles.index(index);
        validate_id(
            &obstacle.id,
            index,
            &mut obstacle_ids,
            &field.key("id"),
            &obstacles,
        )?;
        validate_obstacle(obstacle, &field.key("vertices"))?;
    }
    Ok(())
}

/// Checks everything about a scenario that does not need the configuration space: finite
/// numbers, polygon simplicity and area, bounds, unique ids, radii, speeds and parameter ranges.
pub fn validate_scenario(scenario: &Scenario) -> Result<(), InvalidInput> {
    validate_workspace(&scenario.workspace, &FieldPath::root().key("workspace"))?;
    validate_fleet(scenario)
}

/// [`validate_scenario`] without the workspace checks, for a workspace validated before (a
/// registered map): robots, parameters and spacing.
pub fn validate_fleet(scenario: &Scenario) -> Result<(), InvalidInput> {
    let bounds = &scenario.workspace.bounds;
    let robots = FieldPath::root().key("robots");
    if scenario.robots.is_empty() {
        return Err(InvalidInput::new(robots, "at least one robot is required"));
    }
    let mut robot_ids: HashMap<&str, usize> = HashMap::new();
    for (index, robot) in scenario.robots.iter().enumerate() {
        let field = robots.index(index);
        validate_id(&robot.id, index, &mut robot_ids, &field.key("id"), &robots)?;
        let length = robot.id.chars().count();
        if length > MAX_ROBOT_ID_CHARS {
            return Err(InvalidInput::new(
                field.key("id"),
                format!("must be at most {MAX_ROBOT_ID_CHARS} characters, got {length}"),
            ));
        }
        validate_robot(robot, bounds, &field)?;
    }
    validate_parameters(&scenario.parameters, &FieldPath::root().key("parameters"))?;
    if matches!(
        scenario.parameters.coordination,
        Coordination::Reservations | Coordination::Ccbs
    ) {
        validate_spacing(scenario, &robots)?;
    }
    Ok(())
}

/// With reservations every pair of robots must keep r_i + r_j + margin apart at all times, so two
/// starts (where both stand at t = 0) or two goals (where both stay parked) closer than that
/// make the request impossible.
fn validate_spacing(scenario: &Scenario, robots: &FieldPath) -> Result<(), InvalidInput> {
    let margin = scenario.parameters.separation_margin;
    let fleet = &scenario.robots;
    for (key, place) in [
        ("start", (|r: &Robot| r.start) as fn(&Robot) -> Point),
        ("goal", |r| r.goal),
    ] {
        for j in 1..fleet.len() {
            for i in 0..j {
                let required = fleet[i].radius + fleet[j].radius + margin;
                let gap = crate::geometry::distance(place(&fleet[i]), place(&fleet[j]));
                if gap < required {
                    return Err(InvalidInput::new(
                        robots.index(j).key(key),
                        format!(
                            "{} is {} m from the {key} {} of robots[{i}] ({}), closer than their \
                             radii plus separation_margin ({} m): with reservations or ccbs both \
                             robots cannot stand there",
                            format_point(place(&fleet[j])),
                            Number(gap),
                            format_point(place(&fleet[i])),
                            fleet[i].id,
                            Number(required)
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// A finite point within the supported coordinate range.
fn validate_point(point: Point, field: &FieldPath) -> Result<(), InvalidInput> {
    if !(point.x.is_finite() && point.y.is_finite()) {
        return Err(InvalidInput::new(
            field.clone(),
            format!(
                "coordinates must be finite numbers (non-finite numbers are not allowed), got {}",
                format_point(point)
            ),
        ));
    }
    if point.x.abs() > MAX_COORDINATE || point.y.abs() > MAX_COORDINATE {
        return Err(InvalidInput::new(
            field.clone(),
            format!(
                "coordinates must be within ±{MAX_COORDINATE} m, got {}",
                format_point(point)
            ),
        ));
    }
    Ok(())
}

fn validate_bounds(bounds: &Bounds, field: &FieldPath) -> Result<(), InvalidInput> {
    validate_point(bounds.min, &field.key("min"))?;
    validate_point(bounds.max, &field.key("max"))?;
    if !(bounds.min.x < bounds.max.x && bounds.min.y < bounds.max.y) {
        return Err(InvalidInput::new(
            field.clone(),
            format!(
                "min must be less than max on both axes, got min {} and max {}",
                format_point(bounds.min),
                format_point(bounds.max)
            ),
        ));
    }
    Ok(())
}

/// A non-empty id not used by an earlier element of the same list (`list`).
fn validate_id<'a>(
    id: &'a str,
    index: usize,
    seen: &mut HashMap<&'a str, usize>,
    field: &FieldPath,
    list: &FieldPath,
) -> Result<(), InvalidInput> {
    if id.trim().is_empty() {
        return Err(InvalidInput::new(field.clone(), "id must not be empty"));
    }
    if !crate::scenario::is_valid_name(id) {
        return Err(InvalidInput::new(
            field.clone(),
            "id must not contain control characters",
        ));
    }
    if let Some(&earlier) = seen.get(id) {
        return Err(InvalidInput::new(
            field.clone(),
            format!("duplicate id {id:?}, already used by {}", list.index(earlier)),
        ));
    }
    seen.insert(id, index);
    Ok(())
}

/// A simple polygon with at least three distinct vertices and non-zero area; consecutive
/// duplicate vertices are tolerated. Vertex numbers in messages are indices into `vertices`.
fn validate_obstacle(obstacle: &Obstacle, field: &FieldPath) -> Result<(), InvalidInput> {
    for (index, &vertex) in obstacle.vertices.iter().enumerate() {
        validate_point(vertex, &field.index(index))?;
    }
    let (points, original_index) = without_consecutive_duplicates(&obstacle.vertices);
    if points.len() < 3 {
        return Err(InvalidInput::new(
            field.clone(),
            format!("polygon needs at least 3 distinct vertices, got {}", points.len()),
        ));
    }
    if all_collinear(&points) {
        return Err(InvalidInput::new(
            field.clone(),
            "polygon has zero area: all vertices are collinear",
        ));
    }
    let vertex = |index: usize| original_index[index];
    let next = |index: usize| original_index[(index + 1) % points.len()];
    let message = match find_simplicity_defect(&points) {
        None => return Ok(()),
        Some(SimplicityDefect::RepeatedVertex {
            earlier,
            vertex: later,
        }) => format!(
            "polygon touches itself at vertex {}: it repeats vertex {}",
            vertex(later),
            vertex(earlier)
        ),
        Some(SimplicityDefect::Spike { vertex: at }) => format!(
            "polygon self-intersects at vertex {}: its two edges there fold back onto each other",
            vertex(at)
        ),
        Some(SimplicityDefect::EdgesMeet { first, second }) => format!(
            "polygon self-intersects at vertex {}: edge {}→{} meets edge {}→{}",
            vertex(second),
            vertex(second),
            next(second),
            vertex(first),
            next(first)
        ),
    };
    Err(InvalidInput::new(field.clone(), message))
}

fn validate_robot(robot: &Robot, bounds: &Bounds, field: &FieldPath) -> Result<(), InvalidInput> {
    for (key, point) in [("start", robot.start), ("goal", robot.goal)] {
        validate_point(point, &field.key(key))?;
        let inside = point.x >= bounds.min.x
            && point.x <= bounds.max.x
            && point.y >= bounds.min.y
            && point.y <= bounds.max.y;
        if !inside {
            return Err(InvalidInput::new(
                field.key(key),
                format!(
                    "{} is outside the workspace bounds [{}, {}] × [{}, {}]",
                    format_point(point),
                    Number(bounds.min.x),
                    Number(bounds.max.x),
                    Number(bounds.min.y),
                    Number(bounds.max.y)
                ),
            ));
        }
    }
    if !(robot.radius.is_finite() && (0.0..=MAX_LENGTH).contains(&robot.radius)) {
        return Err(InvalidInput::new(
            field.key("radius"),
            format!(
                "must be a finite distance between 0 and {MAX_LENGTH} m, got {}",
                Number(robot.radius)
            ),
        ));
    }
    if !(robot.speed.is_finite() && (MIN_SPEED..=MAX_SPEED).contains(&robot.speed)) {
        return Err(InvalidInput::new(
            field.key("speed"),
            format!(
                "must be a finite speed between {MIN_SPEED} and {MAX_SPEED} m/s, got {}",
                Number(robot.speed)
            ),
        ));
    }
    if !(robot.departure.is_finite() && (0.0..=MAX_TIME).contains(&robot.departure)) {
        return Err(InvalidInput::new(
            field.key("departure"),
            format!(
                "must be a finite time between 0 and {MAX_TIME} s, got {}",
                Number(robot.departure)
            ),
        ));
    }
    Ok(())
}

fn validate_parameters(parameters: &Parameters, field: &FieldPath) -> Result<(), InvalidInput> {
    let safety = parameters.safety_distance;
    if !(safety.is_finite() && (0.0..=MAX_LENGTH).contains(&safety)) {
        return Err(InvalidInput::new(
            field.key("safety_distance"),
            format!(
                "must be a finite distance between 0 and {MAX_LENGTH} m, got {}",
                Number(safety)
            ),
        ));
    }
    let clearance = parameters.clearance;
    if !(clearance.is_finite() && clearance > 0.0 && clearance <= MAX_LENGTH) {
        return Err(InvalidInput::new(
            field.key("clearance"),
            format!(
                "must be a finite distance greater than 0 and at most {MAX_LENGTH} m, got {}",
                Number(clearance)
            ),
        ));
    }
    for (key, weight) in [("alpha", parameters.alpha), ("beta", parameters.beta)] {
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(InvalidInput::new(
                field.key(key),
                format!("must be a finite number of at least 0, got {}", Number(weight)),
            ));
        }
    }
    if parameters.alpha + parameters.beta <= 0.0 {
        return Err(InvalidInput::new(
            field.key("alpha"),
            "alpha and beta must not both be 0: the edge cost would vanish",
        ));
    }
    if !ARC_SEGMENTS.contains(&parameters.arc_segments) {
        return Err(InvalidInput::new(
            field.key("arc_segments"),
            format!(
                "must be between {} and {}, got {}",
                ARC_SEGMENTS.start(),
                ARC_SEGMENTS.end(),
                parameters.arc_segments
            ),
        ));
    }
    if parameters.max_refinement_rounds > MAX_REFINEMENT_ROUNDS {
        return Err(InvalidInput::new(
            field.key("max_refinement_rounds"),
            format!(
                "must be at most {MAX_REFINEMENT_ROUNDS}, got {}",
                parameters.max_refinement_rounds
            ),
        ));
    }
    validate_coordination(parameters, field)
}

fn validate_coordination(parameters: &Parameters, field: &FieldPath) -> Result<(), InvalidInput> {
    let margin = parameters.separation_margin;
    if !(margin.is_finite() && (0.0..=MAX_LENGTH).contains(&margin)) {
        return Err(InvalidInput::new(
            field.key("separation_margin"),
            format!(
                "must be a finite distance between 0 and {MAX_LENGTH} m, got {}",
                Number(margin)
            ),
        ));
    }
    if parameters.max_restarts > MAX_RESTARTS {
        return Err(InvalidInput::new(
            field.key("max_restarts"),
            format!("must be at most {MAX_RESTARTS}, got {}", parameters.max_restarts),
        ));
    }
    let range = parameters.communication_range;
    if !(range.is_finite() && range > 0.0 && range <= 2.0 * MAX_COORDINATE * std::f64::consts::SQRT_2) {
        return Err(InvalidInput::new(
            field.key("communication_range"),
            format!(
                "must be a finite distance greater than 0 m, got {}",
                Number(range)
            ),
        ));
    }
    for (key, value) in [
        ("lambda_min", parameters.lambda_min),
        ("penalty_weight", parameters.penalty_weight),
    ] {
        if !(value.is_finite() && (0.0..=1e6).contains(&value)) {
            return Err(InvalidInput::new(
                field.key(key),
                format!(
                    "must be a finite number between 0 and 1000000, got {}",
                    Number(value)
                ),
            ));
        }
    }
    let step = parameters.lambda2_step;
    if !(step.is_finite() && (MIN_LAMBDA2_STEP..=MAX_TIME).contains(&step)) {
        return Err(InvalidInput::new(
            field.key("lambda2_step"),
            format!(
                "must be a finite time between {MIN_LAMBDA2_STEP} and {MAX_TIME} s, got {}",
                Number(step)
            ),
        ));
    }
    if !(1..=MAX_EXPANSIONS).contains(&parameters.max_expansions) {
        return Err(InvalidInput::new(
            field.key("max_expansions"),
            format!(
                "must be between 1 and {MAX_EXPANSIONS}, got {}",
                parameters.max_expansions
            ),
        ));
    }
    if !(1..=MAX_CCBS_TIME_LIMIT_MS).contains(&parameters.ccbs_time_limit_ms) {
        return Err(InvalidInput::new(
            field.key("ccbs_time_limit_ms"),
            format!(
                "must be between 1 and {MAX_CCBS_TIME_LIMIT_MS} ms, got {}",
                parameters.ccbs_time_limit_ms
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::sample_maps::paper_scenario;

    /// The error of validating the paper scenario after `change`, as "field: message".
    fn error_after(change: impl FnOnce(&mut Scenario)) -> String {
        let mut scenario = paper_scenario();
        change(&mut scenario);
        match validate_scenario(&scenario) {
            Ok(()) => "ok".to_owned(),
            Err(error) => error.to_string(),
        }
    }

    #[test]
    fn the_sample_scenarios_are_valid() {
        assert_eq!(validate_scenario(&paper_scenario()), Ok(()));
        assert_eq!(
            validate_scenario(&crate::sample_maps::warehouse_scenario(25, 20, 10)),
            Ok(())
        );
    }

    #[test]
    fn non_finite_and_out_of_range_numbers_name_their_field() {
        let error =
            error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[3].vertices[2].x = f64::NAN);
        assert!(error.starts_with("workspace.obstacles[3].vertices[2]: coordinates must be finite"));
        let error = error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).bounds.max.y = f64::INFINITY);
        assert!(error.starts_with("workspace.bounds.max: "), "{error}");
        let error =
            error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[0].vertices[0].y = -2e6);
        assert!(error.contains("within ±1000000 m"), "{error}");
        let error = error_after(|s| s.robots[1].goal = p(f64::NAN, 1.0));
        assert!(
            error.starts_with("robots[1].goal: coordinates must be finite"),
            "{error}"
        );
    }

    #[test]
    fn bounds_must_not_be_empty_or_inverted() {
        let error = error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).bounds.max.x = 0.0);
        assert!(
            error.starts_with("workspace.bounds: min must be less than max"),
            "{error}"
        );
        let error = error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).bounds.min.y = 20.0);
        assert!(error.starts_with("workspace.bounds: "), "{error}");
    }

    #[test]
    fn degenerate_and_self_intersecting_polygons_are_rejected() {
        let error = error_after(|s| {
            std::sync::Arc::make_mut(&mut s.workspace).obstacles[3].vertices = vec![p(1.0, 1.0), p(2.0, 2.0)]
        });
        assert_eq!(
            error,
            "workspace.obstacles[3].vertices: polygon needs at least 3 distinct vertices, got 2"
        );
        let error = error_after(|s| {
            std::sync::Arc::make_mut(&mut s.workspace).obstacles[3].vertices =
                vec![p(1.0, 1.0), p(1.0, 1.0), p(2.0, 2.0), p(1.0, 1.0)]
        });
        assert!(error.contains("at least 3 distinct vertices, got 2"), "{error}");
        let error = error_after(|s| {
            std::sync::Arc::make_mut(&mut s.workspace).obstacles[0].vertices =
                vec![p(1.0, 1.0), p(2.0, 2.0), p(3.0, 3.0)]
        });
        assert!(error.contains("zero area"), "{error}");
        let error = error_after(|s| {
            std::sync::Arc::make_mut(&mut s.workspace).obstacles[3].vertices =
                vec![p(1.0, 1.0), p(3.0, 1.0), p(1.0, 3.0), p(3.0, 3.0)]
        });
        assert_eq!(
            error,
            "workspace.obstacles[3].vertices: polygon self-intersects at vertex 3: edge 3→0 meets edge 1→2"
        );
        let error = error_after(|s| {
            std::sync::Arc::make_mut(&mut s.workspace).obstacles[5].vertices = vec![
                p(1.0, 1.0),
                p(2.0, 1.0),
                p(2.0, 2.0),
                p(3.0, 2.0),
                p(3.0, 3.0),
                p(2.0, 3.0),
                p(2.0, 2.0),
                p(1.0, 2.0),
            ]
        });
        assert_eq!(
            error,
            "workspace.obstacles[5].vertices: polygon touches itself at vertex 6: it repeats vertex 2"
        );
    }

    #[test]
    fn consecutive_duplicates_are_tolerated_and_reported_with_original_indices() {
        let error = error_after(|s| {
            std::sync::Arc::make_mut(&mut s.workspace).obstacles[0].vertices = vec![
                p(1.0, 1.0),
                p(1.0, 1.0),
                p(3.0, 3.0),
                p(3.0, 1.0),
                p(3.0, 1.0),
                p(1.0, 3.0),
                p(1.0, 1.0),
            ]
        });
        assert_eq!(
            error,
            "workspace.obstacles[0].vertices: polygon self-intersects at vertex 3: edge 3→5 meets edge 0→2"
        );
        assert_eq!(
            error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[0]
                .vertices
                .push(p(1.0, 1.0))),
            "ok",
            "closing vertex repeated"
        );
    }

    #[test]
    fn ids_must_be_unique_and_present() {
        let error =
            error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[4].id = "O1".to_owned());
        assert_eq!(
            error,
            "workspace.obstacles[4].id: duplicate id \"O1\", already used by workspace.obstacles[0]"
        );
        let error = error_after(|s| s.robots[2].id = String::new());
        assert_eq!(error, "robots[2].id: id must not be empty");
        let error = error_after(|s| s.robots[3].id = "R1".to_owned());
        assert!(error.starts_with("robots[3].id: duplicate id"), "{error}");
        assert_eq!(
            error_after(|s| s.robots.clear()),
            "robots: at least one robot is required"
        );
    }

    #[test]
    fn robots_need_a_sane_radius_speed_and_endpoints_inside_the_bounds() {
        let error = error_after(|s| s.robots[0].radius = -0.1);
        assert_eq!(
            error,
            "robots[0].radius: must be a finite distance between 0 and 1000000 m, got -0.1"
        );
        let error = error_after(|s| s.robots[0].radius = f64::NAN);
        assert!(error.starts_with("robots[0].radius: "), "{error}");
        let error = error_after(|s| s.robots[2].departure = -1.0);
        assert_eq!(
            error,
            "robots[2].departure: must be a finite time between 0 and 1000000 s, got -1"
        );
        let error = error_after(|s| s.robots[4].speed = 0.0);
        assert_eq!(
            error,
            "robots[4].speed: must be a finite speed between 0.001 and 1000 m/s, got 0"
        );
        let error = error_after(|s| s.robots[4].speed = 1e-300);
        assert_eq!(
            error,
            "robots[4].speed: must be a finite speed between 0.001 and 1000 m/s, got 1e-300"
        );
        assert!(error_after(|s| s.robots[4].speed = 1e308).ends_with("got 1e308"));
        assert_eq!(error_after(|s| s.robots[4].speed = MIN_SPEED), "ok");
        assert_eq!(error_after(|s| s.robots[4].speed = MAX_SPEED), "ok");
        let error = error_after(|s| s.robots[2].id = "r".repeat(201));
        assert_eq!(error, "robots[2].id: must be at most 200 characters, got 201");
        assert_eq!(error_after(|s| s.robots[2].id = "é".repeat(200)), "ok");
        let error =
            error_after(|s| std::sync::Arc::make_mut(&mut s.workspace).obstacles[0].vertices[0].x = 1e308);
        assert!(error.ends_with("got [1e308, 1]"), "{error}");
        let error = error_after(|s| s.robots[1].start = p(11.0, 3.0));
        assert_eq!(
            error,
            "robots[1].start: [11, 3] is outside the workspace bounds [0, 10] × [0, 9]"
        );
        assert_eq!(
            error_after(|s| s.robots[1].start = p(10.0, 9.0)),
            "ok",
            "bounds are closed"
        );
    }

    /// A change to the parameters and the start of the error it must cause.
    type ParameterCase = (fn(&mut Parameters), &'static str);

    #[test]
    fn parameters_out_of_range_are_rejected() {
        let cases: [ParameterCase; 18] = [
            (|p| p.safety_distance = -1.0, "parameters.safety_distance: "),
            (|p| p.clearance = 0.0, "parameters.clearance: "),
            (|p| p.alpha = -1.0, "parameters.alpha: "),
            (|p| p.beta = f64::NAN, "parameters.beta: "),
            (
                |p| {
                    p.alpha = 0.0;
                    p.beta = 0.0
                },
                "parameters.alpha: alpha and beta must not both be 0",
            ),
            (
                |p| p.arc_segments = 3,
                "parameters.arc_segments: must be between 4 and 1024, got 3",
            ),
            (|p| p.arc_segments = 1025, "parameters.arc_segments: "),
            (
                |p| p.max_refinement_rounds = 65,
                "parameters.max_refinement_rounds: must be at most 64, got 65",
            ),
            (|p| p.separation_margin = -0.1, "parameters.separation_margin: "),
            (
                |p| p.max_restarts = 1001,
                "parameters.max_restarts: must be at most 1000, got 1001",
            ),
            (
                |p| p.communication_range = 0.0,
                "parameters.communication_range: ",
            ),
            (|p| p.lambda_min = f64::INFINITY, "parameters.lambda_min: "),
            (|p| p.penalty_weight = -1.0, "parameters.penalty_weight: "),
            (|p| p.lambda2_step = 0.0, "parameters.lambda2_step: "),
            (
                |p| p.max_expansions = 0,
                "parameters.max_expansions: must be between 1",
            ),
            (
                |p| p.ccbs_time_limit_ms = 0,
                "parameters.ccbs_time_limit_ms: must be between 1 and 60000 ms, got 0",
            ),
            (
                |p| p.ccbs_time_limit_ms = 60_001,
                "parameters.ccbs_time_limit_ms: must be between 1 and 60000 ms, got 60001",
            ),
            (|p| p.lambda2_step = f64::NAN, "parameters.lambda2_step: "),
        ];
        for (change, expected) in cases {
            let error = error_after(|s| change(&mut s.parameters));
            assert!(
                error.starts_with(expected),
                "{error} should start with {expected}"
            );
        }
        assert_eq!(error_after(|s| s.parameters.alpha = 0.0), "ok");
        assert_eq!(error_after(|s| s.parameters.arc_segments = 4), "ok");
        assert_eq!(error_after(|s| s.parameters.max_refinement_rounds = 64), "ok");
    }

    #[test]
    fn starts_or_goals_too_close_for_reservations_are_rejected_naming_both_robots() {
        let error = error_after(|s| s.robots[3].start = s.robots[1].start + nalgebra::Vector2::new(0.3, 0.0));
        assert!(error.starts_with("robots[3].start: "), "{error}");
        assert!(
            error.contains("robots[1] (R2)") && error.contains("(0.5 m)"),
            "{error}"
        );
        let error = error_after(|s| s.robots[2].goal = s.robots[0].goal);
        assert!(error.starts_with("robots[2].goal: "), "{error}");
        let independent = error_after(|s| {
            s.parameters.coordination = Coordination::None;
            s.robots[2].goal = s.robots[0].goal;
        });
        assert_eq!(
            independent, "ok",
            "without reservations a conflict is reported, not refused"
        );
    }

    #[test]
    fn a_large_valid_polygon_validates_quickly() {
        let circle: Vec<Point> = (0..20_000)
            .map(|i| {
                let angle = i as f64 * std::f64::consts::TAU / 20_000.0;
                p(5.0 + angle.cos() * 2.0, 4.5 + angle.sin() * 2.0)
            })
            .collect();
        assert_eq!(
            error_after(
                |s| std::sync::Arc::make_mut(&mut s.workspace).obstacles = vec![Obstacle {
                    id: "C".into(),
                    vertices: circle
                }]
            ),
            "ok"
        );
    }
}
