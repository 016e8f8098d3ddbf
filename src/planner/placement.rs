//! Placement of robots: every start and goal must be free in the robot's configuration space
//! (obstacles inflated by its radius, bounds shrunk by it). A rejection names the field
//! (`robots[i].start` or `robots[i].goal`) and what is too close, measured against the original
//! polygons and walls so the message speaks of the obstacles the user wrote.

use std::f64::consts::PI;

use crate::error::{format_point, FieldPath, InvalidInput};
use crate::geometry::cspace::point_segment_distance;
use crate::geometry::{ConfigurationSpace, Point, Ring};
use crate::scenario::{Robot, Scenario};

/// At most this many obstacles are named in one message.
const NAMED_OBSTACLES: usize = 5;

/// Checks that the start and the goal of robot `index` are free in `space`, its configuration
/// space (inflated by its radius).
pub fn check_placement(
    scenario: &Scenario,
    index: usize,
    space: &ConfigurationSpace,
) -> Result<(), InvalidInput> {
    let Some(robot) = scenario.robots.get(index) else {
        return Ok(());
    };
    for (key, point) in [("start", robot.start), ("goal", robot.goal)] {
        if !space.point_is_free(point) {
            let field = FieldPath::root().key("robots").index(index).key(key);
            return Err(InvalidInput::new(field, explain(scenario, robot, key, point)));
        }
    }
    Ok(())
}

/// Why `point` is not free for `robot`: the original obstacles and walls closer than its radius,
/// and those only within the conservative polygonal approximation of the round inflation.
fn explain(scenario: &Scenario, robot: &Robot, key: &str, point: Point) -> String {
    let radius = robot.radius;
    let arc_segments = scenario.parameters.arc_segments.max(3);
    // A circumscribed polygon reaches up to radius / cos(π / n) from the corner it rounds.
    let approximated_radius = radius / (PI / f64::from(arc_segments)).cos() * (1.0 + 1e-9) + 1e-12;
    let mut reasons = Vec::new();
    let mut obstacles: Vec<(Nearness, &str)> = scenario
        .workspace
        .obstacles
        .iter()
        .filter(|obstacle| obstacle.vertices.len() >= 3)
        .map(|obstacle| (polygon_nearness(&obstacle.vertices, point), obstacle.id.as_str()))
        .filter(|(nearness, _)| nearness.distance() < approximated_radius)
        .collect();
    obstacles.sort_by(|a, b| a.0.nearest_first(&b.0));
    for &(nearness, id) in obstacles.iter().take(NAMED_OBSTACLES) {
        let distance = nearness.distance();
        reasons.push(if nearness == Nearness::Inside {
            format!("inside obstacle {id}")
        } else if nearness == Nearness::OnBoundary {
            format!("on the boundary of obstacle {id}")
        } else if distance < radius {
            format!("{distance:.3} m from obstacle {id}")
        } else {
            format!(
                "{distance:.3} m from obstacle {id}, within its inflation's polygonal approximation of \
                 round corners (arc_segments = {arc_segments})"
            )
        });
    }
    if obstacles.len() > NAMED_OBSTACLES {
        reasons.push(format!(
            "and {} more obstacles",
            obstacles.len() - NAMED_OBSTACLES
        ));
    }
    let bounds = scenario.workspace.bounds;
    let wall = (point.x - bounds.min.x)
        .min(bounds.max.x - point.x)
        .min(point.y - bounds.min.y)
        .min(bounds.max.y - point.y);
    if wall < radius {
        reasons.push(format!("{:.3} m from the workspace boundary", wall.max(0.0)));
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
    /// Outside, this far from the polygon, metres.
    Outside(f64),
}

impl Nearness {
    fn distance(self) -> f64 {
        match self {
            Nearness::Inside | Nearness::OnBoundary => 0.0,
            Nearness::Outside(distance) => distance,
        }
    }

    fn rank(self) -> u8 {
        match self {
            Nearness::Inside => 0,
            Nearness::OnBoundary => 1,
            Nearness::Outside(_) => 2,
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
        Some(0) => Nearness::Outside(
            ring.edges()
                .map(|(a, b)| point_segment_distance(point, a, b))
                .fold(f64::INFINITY, f64::min),
        ),
        Some(_) => Nearness::Inside,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Bounds, Obstacle, Parameters, Workspace};

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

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
            },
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
            Ok(())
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
        shared.workspace.obstacles[1].vertices = vec![p(4.0, 4.0), p(6.0, 4.0), p(6.0, 6.0), p(4.0, 6.0)];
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
    fn a_point_only_within_the_polygonal_approximation_says_so() {
        // 0.51 m from the corner (4, 6) of `left`: outside the exact disc, inside a coarse
        // circumscribed polygon.
        let mut coarse = scenario(p(4.0 + 0.51 * 0.6, 6.0 + 0.51 * 0.8), p(9.0, 9.0));
        coarse.parameters.arc_segments = 4;
        let error = check_placement(&coarse, 0, &space()).unwrap_err();
        assert!(
            error.message.contains("0.510 m from obstacle left"),
            "{}",
            error.message
        );
        assert!(error.message.contains("arc_segments = 4"), "{}", error.message);
    }
}
