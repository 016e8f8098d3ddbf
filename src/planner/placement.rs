//! Placement of robots: every start and goal must keep the robot's radius from every original
//! obstacle polygon and from the bounds; touching (distance exactly r) is free, the same rule for
//! obstacles and bounds. A rejection names the field (`robots[i].start` or `robots[i].goal`) and
//! what is too close, measured against the original polygons and walls so the message speaks of
//! the obstacles the user wrote.
//!
//! The configuration space is conservative (round corners become circumscribed polygons, the
//! robust union adds an outward margin of a few nanometres), so an accepted point may lie inside
//! an inflated obstacle. Such a point gets an *escape point*: the nearest point of the free
//! configuration space, joined to it by a straight segment whose clearance from the original
//! obstacles is checked against the true geometry. The planners then plan from and to the escape
//! points, and [`Escapes`] puts the escape segments back at both ends of every plan.

use std::borrow::Cow;

use crate::error::{format_point, FieldPath, InvalidInput};
use crate::geometry::cspace::{nearest_on_segment, segment_distance};
use crate::geometry::{distance, ConfigurationSpace, Point, Ring};
use crate::result::{RobotPlan, RobotStatus, TrajectoryPoint};
use crate::scenario::{Robot, Scenario};

/// At most this many obstacles are named in one message.
const NAMED_OBSTACLES: usize = 5;

/// An escape segment may come this much closer than the radius to an original obstacle, metres:
/// the rounding of its floating-point distance computation, far below the 1e-9 m to which
/// clearances are reported.
const ESCAPE_SLACK: f64 = 1e-10;

/// At most this many nearest configuration-space boundary points are tried as escape points.
const ESCAPE_CANDIDATES: usize = 64;

/// Where robot `index` plans from and to when its start or goal touches an obstacle but is not
/// free in the conservative configuration space: the escape points (`None` when the point itself
/// is free there).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Placement {
    pub start: Option<Point>,
    pub goal: Option<Point>,
}

/// Checks that the start and the goal of robot `index` keep its radius from every original
/// obstacle and from the bounds (touching is free), and finds escape points for those that are
/// not free in `space`, its configuration space (inflated by its radius).
pub fn check_placement(
    scenario: &Scenario,
    index: usize,
    space: &ConfigurationSpace,
) -> Result<Placement, InvalidInput> {
    let Some(robot) = scenario.robots.get(index) else {
        return Ok(Placement::default());
    };
    let mut placement = Placement::default();
    for (key, point) in [("start", robot.start), ("goal", robot.goal)] {
        // The space is conservative: a point free in it keeps the radius from every obstacle,
        // and only the others need the exact test against the original polygons.
        if space.point_is_free(point) {
            continue;
        }
        let field = || FieldPath::root().key("robots").index(index).key(key);
        if !keeps_radius(scenario, robot.radius, point) {
            return Err(InvalidInput::new(field(), explain(scenario, robot, key, point)));
        }
        let Some(escape) = escape_point(scenario, robot.radius, point, space) else {
            return Err(InvalidInput::new(
                field(),
                format!(
                    "{key} {} keeps the radius {} m of robot {} from every obstacle, but lies inside \
                     the conservative inflation (arc_segments = {}) and no straight collision-free \
                     segment joins it to the free configuration space",
                    format_point(point),
                    robot.radius,
                    robot.id,
                    scenario.parameters.arc_segments
                ),
            ));
        };
        match key {
            "start" => placement.start = Some(escape),
            _ => placement.goal = Some(escape),
        }
    }
    Ok(placement)
}

/// Is `point` at least `radius` from the bounds and from every original obstacle (outside it)?
/// Distances to obstacles are compared squared, without a square root.
fn keeps_radius(scenario: &Scenario, radius: f64, point: Point) -> bool {
    wall_distance(scenario, point) >= radius
        && scenario
            .workspace
            .obstacles
            .iter()
            .filter(|obstacle| obstacle.vertices.len() >= 3)
            .all(|obstacle| !too_close(polygon_nearness(&obstacle.vertices, point), radius))
}

/// Distance from `point` to the nearest side of the workspace bounds, metres (negative outside).
fn wall_distance(scenario: &Scenario, point: Point) -> f64 {
    let bounds = scenario.workspace.bounds;
    (point.x - bounds.min.x)
        .min(bounds.max.x - point.x)
        .min(point.y - bounds.min.y)
        .min(bounds.max.y - point.y)
}

fn too_close(nearness: Nearness, radius: f64) -> bool {
    match nearness {
        Nearness::Inside => true,
        Nearness::OnBoundary => radius > 0.0,
        Nearness::Outside { squared } => squared < radius * radius,
    }
}

/// The point of the free part of `space` nearest to `point` (which is not free there) such that
/// the segment from `point` to it keeps `radius` (less [`ESCAPE_SLACK`]) from every original
/// obstacle and the bounds; `None` when none of the [`ESCAPE_CANDIDATES`] nearest boundary points
/// does.
///
/// The segment's clearance is measured, not inferred: distance to an obstacle is convex along a
/// segment only for convex obstacles, and even then convexity bounds it from above, so ≥ r at
/// both ends says nothing about the middle. The bounds are convex, so a segment between two
/// points inside the shrunk bounds stays inside them.
fn escape_point(scenario: &Scenario, radius: f64, point: Point, space: &ConfigurationSpace) -> Option<Point> {
    let bounds = space.bounds();
    let clamped = Point::new(
        point.x.clamp(bounds.min.x, bounds.max.x),
        point.y.clamp(bounds.min.y, bounds.max.y),
    );
    let mut candidates: Vec<(f64, Point)> = space
        .rings()
        .iter()
        .flat_map(Ring::edges)
        .map(|(a, b)| nearest_on_segment(point, a, b))
        .chain(std::iter::once(clamped))
        .map(|candidate| ((candidate - point).norm_squared(), candidate))
        .collect();
    let nearest = candidates.len().min(ESCAPE_CANDIDATES);
    if nearest == 0 {
        return None;
    }
    candidates.select_nth_unstable_by(nearest - 1, |a, b| a.0.total_cmp(&b.0));
    candidates.truncate(nearest);
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    let edges: Vec<(Point, Point)> = scenario
        .workspace
        .obstacles
        .iter()
        .filter(|obstacle| obstacle.vertices.len() >= 3)
        .flat_map(|obstacle| {
            let vertices = &obstacle.vertices;
            (0..vertices.len()).map(move |i| (vertices[i], vertices[(i + 1) % vertices.len()]))
        })
        .collect();
    let clear = |escape: Point| {
        wall_distance(scenario, escape) >= radius - ESCAPE_SLACK
            && edges
                .iter()
                .all(|&(a, b)| segment_distance(point, escape, a, b) >= radius - ESCAPE_SLACK)
    };
    candidates
        .into_iter()
        .filter_map(|(_, candidate)| free_beside(space, point, candidate))
        .find(|&escape| clear(escape))
}

/// `candidate` (a rounded point of the boundary of `space`) or, when rounding left it just
/// inside an obstacle, the first free point a few nanometres further along the direction from
/// `point` to it.
fn free_beside(space: &ConfigurationSpace, point: Point, candidate: Point) -> Option<Point> {
    if space.point_is_free(candidate) {
        return Some(candidate);
    }
    let along = candidate - point;
    let length = along.norm();
    if length == 0.0 {
        return None;
    }
    let direction = along / length;
    let scale = 1.0 + candidate.x.abs().max(candidate.y.abs());
    (0..24)
        .map(|k| candidate + direction * (1e-15 * scale * f64::from(1u32 << k)))
        .find(|&nudged| space.point_is_free(nudged))
}

/// The escape points of every robot of a scenario (see [`check_placement`]): how to plan it from
/// and to free points of the configuration space, and how to turn those plans back into plans
/// from the true starts to the true goals.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Escapes {
    /// Per robot, in scenario order.
    pub robots: Vec<Placement>,
}

impl Escapes {
    pub fn is_empty(&self) -> bool {
        self.robots
            .iter()
            .all(|placement| placement.start.is_none() && placement.goal.is_none())
    }

    /// Longest escape segment, metres (0 without escapes).
    pub fn longest(&self, scenario: &Scenario) -> f64 {
        scenario
            .robots
            .iter()
            .zip(&self.robots)
            .flat_map(|(robot, placement)| {
                [
                    placement.start.map(|q| distance(robot.start, q)),
                    placement.goal.map(|q| distance(robot.goal, q)),
                ]
            })
            .flatten()
            .fold(0.0, f64::max)
    }

    /// The scenario the planners work on: every start and goal moved to its escape point, each
    /// departure delayed by the time its start's escape segment takes at the robot's speed, and
    /// the separation margin widened by twice the longest escape segment. A robot's true
    /// position is never farther than its longest escape segment from its position in this
    /// scenario at the same time (at its start until the delayed departure, on the same path
    /// after it, and between the escape point and the goal after arrival), so two robots kept
    /// r_i + r_j + margin + 2·longest apart here keep r_i + r_j + margin in truth.
    pub fn planned_scenario<'s>(&self, scenario: &'s Scenario) -> Cow<'s, Scenario> {
        if self.is_empty() {
            return Cow::Borrowed(scenario);
        }
        let mut planned = scenario.clone();
        planned.parameters.separation_margin += 2.0 * self.longest(scenario);
        for (robot, placement) in planned.robots.iter_mut().zip(&self.robots) {
            if let Some(escape) = placement.start {
                robot.departure += distance(robot.start, escape) / robot.speed;
                robot.start = escape;
            }
            if let Some(escape) = placement.goal {
                robot.goal = escape;
            }
        }
        Cow::Owned(planned)
    }

    /// `plan`, made for robot `index` of [`Self::planned_scenario`], as a plan of the robot of
    /// `scenario`: the start's escape segment before the path (from the true departure), the
    /// goal's after it, lengths, arrival and clearance with them.
    pub fn restore(
        &self,
        scenario: &Scenario,
        index: usize,
        mut plan: RobotPlan,
        original: &ConfigurationSpace,
    ) -> RobotPlan {
        let (Some(robot), Some(&placement)) = (scenario.robots.get(index), self.robots.get(index)) else {
            return plan;
        };
        if placement.start.is_none() && placement.goal.is_none() {
            return plan;
        }
        plan.departure = robot.departure;
        let at = |t: f64, point: Point| TrajectoryPoint {
            t,
            x: point.x,
            y: point.y,
        };
        if plan.status != RobotStatus::Planned {
            plan.trajectory = vec![at(0.0, robot.start)];
            return plan;
        }
        if robot.start == robot.goal {
            plan.waypoints = vec![robot.start];
            plan.length = 0.0;
            plan.arrival_time = Some(robot.departure);
            plan.wait_time = Some(0.0);
            plan.trajectory = vec![at(robot.departure, robot.start)];
        } else {
            if let Some(escape) = placement.start {
                plan.waypoints.insert(0, robot.start);
                plan.trajectory.insert(0, at(robot.departure, robot.start));
                plan.length += distance(robot.start, escape);
            }
            if let Some(escape) = placement.goal {
                let duration = distance(escape, robot.goal) / robot.speed;
                let end = plan.trajectory.last().map_or(robot.departure, |point| point.t) + duration;
                plan.waypoints.push(robot.goal);
                plan.trajectory.push(at(end, robot.goal));
                plan.length += distance(escape, robot.goal);
                plan.arrival_time = plan.arrival_time.map(|arrival| arrival + duration);
            }
        }
        plan.min_clearance = super::report::min_clearance(&plan.waypoints, original);
        plan
    }
}

/// Why `point` is not free for `robot`: the original obstacles and walls closer than its radius.
fn explain(scenario: &Scenario, robot: &Robot, key: &str, point: Point) -> String {
    let radius = robot.radius;
    let mut reasons = Vec::new();
    let mut obstacles: Vec<(Nearness, &str)> = scenario
        .workspace
        .obstacles
        .iter()
        .filter(|obstacle| obstacle.vertices.len() >= 3)
        .map(|obstacle| (polygon_nearness(&obstacle.vertices, point), obstacle.id.as_str()))
        .filter(|&(nearness, _)| too_close(nearness, radius))
        .collect();
    obstacles.sort_by(|a, b| a.0.nearest_first(&b.0));
    for &(nearness, id) in obstacles.iter().take(NAMED_OBSTACLES) {
        reasons.push(match nearness {
            Nearness::Inside => format!("inside obstacle {id}"),
            Nearness::OnBoundary => format!("on the boundary of obstacle {id}"),
            Nearness::Outside { .. } => {
                format!("{} m from obstacle {id}", metres(nearness.distance(), radius))
            }
        });
    }
    if obstacles.len() > NAMED_OBSTACLES {
        reasons.push(format!(
            "and {} more obstacles",
            obstacles.len() - NAMED_OBSTACLES
        ));
    }
    let wall = wall_distance(scenario, point);
    if wall < radius {
        reasons.push(format!(
            "{} m from the workspace boundary",
            metres(wall.max(0.0), radius)
        ));
    }
    if reasons.is_empty() {
        reasons.push("inside the inflated obstacles".to_owned());
    }
    format!(
        "{key} {} is not free for robot {} of radius {radius} m: {}",
        format_point(point),
        robot.id,
        reasons.join("; ")
    )
}

/// Where a point lies relative to one obstacle polygon; ordered nearest first.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Nearness {
    Inside,
    OnBoundary,
    /// Outside, at this squared distance from the polygon, m².
    Outside {
        squared: f64,
    },
}

impl Nearness {
    fn distance(self) -> f64 {
        match self {
            Nearness::Inside | Nearness::OnBoundary => 0.0,
            Nearness::Outside { squared } => squared.sqrt(),
        }
    }

    fn rank(self) -> u8 {
        match self {
            Nearness::Inside => 0,
            Nearness::OnBoundary => 1,
            Nearness::Outside { .. } => 2,
        }
    }

    fn nearest_first(&self, other: &Self) -> std::cmp::Ordering {
        self.rank()
            .cmp(&other.rank())
            .then(self.distance().total_cmp(&other.distance()))
    }
}

/// Where `point` lies relative to the closed polygon `vertices`: inside, on its boundary (decided
/// exactly), or outside at some distance.
fn polygon_nearness(vertices: &[Point], point: Point) -> Nearness {
    let ring = Ring::outer(vertices.to_vec());
    match ring.winding_number(point) {
        None => Nearness::OnBoundary,
        Some(0) => Nearness::Outside {
            squared: ring
                .edges()
                .map(|(a, b)| (point - nearest_on_segment(point, a, b)).norm_squared())
                .fold(f64::INFINITY, f64::min),
        },
        Some(_) => Nearness::Inside,
    }
}

/// `distance` (shorter than `radius`) for a message: three decimals, or ten when three would
/// round it up to the radius or beyond (0.4999999990 m is not "0.500 m"), or every digit when
/// ten still would (6.3 − 6 is 0.2999999999999998 in floating point, not "0.3000000000 m").
fn metres(distance: f64, radius: f64) -> String {
    let reaches_radius = |text: &str| text.parse::<f64>().is_ok_and(|rounded| rounded >= radius);
    [format!("{distance:.3}"), format!("{distance:.10}")]
        .into_iter()
        .find(|text| !reaches_radius(text))
        .unwrap_or_else(|| distance.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::scenario::{Bounds, Obstacle, Parameters, Workspace};

    fn scenario(start: Point, goal: Point) -> Scenario {
        let square = |id: &str, x: f64| Obstacle {
            id: id.to_owned(),
            vertices: vec![p(x, 4.0), p(x + 2.0, 4.0), p(x + 2.0, 6.0), p(x, 6.0)],
        };
        Scenario {
            workspace: Workspace {
                bounds: Bounds {
                    min: p(0.0, 0.0),
                    max: p(10.0, 10.0),
                },
                obstacles: vec![square("left", 2.0), square("right", 6.0)],
            }
            .into(),
            robots: vec![Robot {
                id: "R1".to_owned(),
                start,
                goal,
                radius: 0.5,
                speed: 1.0,
                departure: 0.0,
            }],
            algorithm: Default::default(),
            parameters: Parameters::default(),
        }
    }

    /// The radius-0.5 space of `scenario`, inflated with square corners (enough for these tests).
    fn space() -> ConfigurationSpace {
        let grown = |x: f64| {
            Ring::outer(vec![
                p(x - 0.5, 3.5),
                p(x + 2.5, 3.5),
                p(x + 2.5, 6.5),
                p(x - 0.5, 6.5),
            ])
        };
        let bounds = Bounds {
            min: p(0.5, 0.5),
            max: p(9.5, 9.5),
        };
        ConfigurationSpace::from_rings(bounds, 0.5, vec![grown(2.0), grown(6.0)])
    }

    #[test]
    fn free_start_and_goal_pass() {
        assert_eq!(
            check_placement(&scenario(p(1.0, 1.0), p(9.0, 9.0)), 0, &space()),
            Ok(Placement::default())
        );
    }

    #[test]
    fn a_start_near_an_obstacle_names_the_field_the_obstacle_and_the_radius() {
        let error = check_placement(&scenario(p(4.2, 5.0), p(9.0, 9.0)), 0, &space()).unwrap_err();
        assert_eq!(error.field.to_string(), "robots[0].start");
        assert!(
            error.message.contains("0.200 m from obstacle left"),
            "{}",
            error.message
        );
        assert!(error.message.contains("radius 0.5 m"), "{}", error.message);
        assert!(!error.message.contains("right"), "{}", error.message);
    }

    #[test]
    fn a_goal_inside_an_obstacle_and_one_near_the_wall() {
        let inside = check_placement(&scenario(p(1.0, 1.0), p(7.0, 5.0)), 0, &space()).unwrap_err();
        assert_eq!(inside.field.to_string(), "robots[0].goal");
        assert!(
            inside.message.contains("inside obstacle right"),
            "{}",
            inside.message
        );
        let wall = check_placement(&scenario(p(1.0, 1.0), p(9.8, 9.0)), 0, &space()).unwrap_err();
        assert!(
            wall.message.contains("0.200 m from the workspace boundary"),
            "{}",
            wall.message
        );
    }

    #[test]
    fn a_start_on_the_edge_two_obstacles_share_is_on_their_boundaries_not_inside() {
        let mut shared = scenario(p(4.0, 5.0), p(9.0, 9.0));
        std::sync::Arc::make_mut(&mut shared.workspace).obstacles[1].vertices =
            vec![p(4.0, 4.0), p(6.0, 4.0), p(6.0, 6.0), p(4.0, 6.0)];
        let error = check_placement(&shared, 0, &space()).unwrap_err();
        assert_eq!(error.field.to_string(), "robots[0].start");
        assert!(
            error
                .message
                .ends_with("on the boundary of obstacle left; on the boundary of obstacle right"),
            "{}",
            error.message
        );
        assert!(!error.message.contains("inside"), "{}", error.message);
        assert!(
            error.message.starts_with("start [4, 5] is not free"),
            "{}",
            error.message
        );
    }

    #[test]
    fn a_point_only_within_the_polygonal_approximation_gets_an_escape_point() {
        // 0.51 m from the corner (4, 6) of `left`: outside the exact disc, inside the square
        // corner of `space`.
        let start = p(4.0 + 0.51 * 0.6, 6.0 + 0.51 * 0.8);
        let space = space();
        assert!(!space.point_is_free(start));
        let placement = check_placement(&scenario(start, p(9.0, 9.0)), 0, &space).unwrap();
        let escape = placement.start.expect("an escape point");
        assert_eq!(placement.goal, None);
        assert!(space.point_is_free(escape));
        assert!(distance(start, escape) < 0.1, "{escape:?}");
    }

    #[test]
    fn touching_at_the_radius_is_free_and_a_hair_closer_is_not() {
        let built = |scenario: &Scenario| {
            crate::planner::PreparedSpace::build(&scenario.workspace, 0.5, scenario.parameters.arc_segments)
                .unwrap()
        };
        for (start, free) in [
            (p(1.5, 5.0), true),
            (p(1.5 - 1e-9, 5.0), true),
            (p(1.5 + 1e-9, 5.0), false),
        ] {
            let scenario = scenario(start, p(9.0, 9.0));
            let prepared = built(&scenario);
            let placement = check_placement(&scenario, 0, prepared.cspace());
            assert_eq!(placement.is_ok(), free, "{start:?}: {placement:?}");
            if let Ok(Placement {
                start: Some(escape), ..
            }) = placement
            {
                assert!(prepared.cspace().point_is_free(escape));
            }
        }
        // Exactly r from the flat edge lies inside the conservative space: it needs an escape.
        let scenario = scenario(p(1.5, 5.0), p(9.0, 9.0));
        let prepared = built(&scenario);
        assert!(!prepared.cspace().point_is_free(p(1.5, 5.0)));
        assert!(check_placement(&scenario, 0, prepared.cspace())
            .unwrap()
            .start
            .is_some());
    }

    #[test]
    fn a_distance_just_short_of_the_radius_is_not_rounded_up_to_it() {
        let error = check_placement(&scenario(p(1.5 + 1e-9, 5.0), p(9.0, 9.0)), 0, &space()).unwrap_err();
        assert!(
            error.message.contains("0.4999999990 m from obstacle left"),
            "{}",
            error.message
        );
        assert_eq!(metres(6.3 - 6.0, 0.3), "0.2999999999999998");
        assert_eq!(metres(0.25, 0.3), "0.250");
    }
}
