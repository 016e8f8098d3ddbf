//! A robot's route ([`Route`]) converted into the result document: length, clearance from the
//! original obstacles, and the timed trajectory of a robot planned alone (time = distance /
//! speed).

use super::fleet::{Coordinated, FleetRun};
use super::route::{Route, Unreachable};
use super::team::TeamReport;
use crate::geometry::{distance, ConfigurationSpace, Point};
use crate::result::{Objective, RobotPlan, RobotStatus, Summary, TrajectoryPoint};
use crate::scenario::Robot;

/// Euclidean length of a polyline, metres.
pub fn path_length(waypoints: &[Point]) -> f64 {
    waypoints.windows(2).map(|pair| distance(pair[0], pair[1])).sum()
}

/// Smallest distance from the polyline to the obstacles of `original` (the uninflated
/// workspace), metres; `None` without obstacles.
pub fn min_clearance(waypoints: &[Point], original: &ConfigurationSpace) -> Option<f64> {
    match waypoints {
        [] => None,
        [only] => original.clearance(*only, *only),
        _ => waypoints.windows(2).fold(None, |best: Option<f64>, pair| {
            let limit = best.unwrap_or(f64::INFINITY);
            match original.clearance_below(pair[0], pair[1], limit) {
                Some(clearance) if clearance < limit => Some(clearance),
                _ => best,
            }
        }),
    }
}

/// One (t, x, y) per waypoint, t in seconds at constant `speed` (m/s) from `departure` seconds.
pub fn trajectory(waypoints: &[Point], speed: f64, departure: f64) -> Vec<TrajectoryPoint> {
    let mut travelled = 0.0;
    let mut previous = waypoints.first().copied();
    waypoints
        .iter()
        .map(|&point| {
            if let Some(before) = previous {
                travelled += distance(before, point);
            }
            previous = Some(point);
            TrajectoryPoint {
                t: departure + travelled / speed,
                x: point.x,
                y: point.y,
            }
        })
        .collect()
}

/// The result entry of `robot` for `route`; clearance is measured in `original`.
pub fn robot_plan(robot: &Robot, route: Route, original: &ConfigurationSpace) -> RobotPlan {
    let Route {
        waypoints,
        graph,
        refinement_rounds,
        fallback,
        candidate_waypoints,
        graph_build: _,
        reduced_graph: _,
        attachment: _,
    } = route;
    match waypoints {
        Some(waypoints) => {
            let length = path_length(&waypoints);
            RobotPlan {
                id: robot.id.clone(),
                status: RobotStatus::Planned,
                length,
                min_clearance: min_clearance(&waypoints, original),
                departure: robot.departure,
                arrival_time: Some(robot.departure + length / robot.speed),
                wait_time: Some(0.0),
                trajectory: trajectory(&waypoints, robot.speed, robot.departure),
                waypoints,
                graph: graph.into(),
                refinement_rounds,
                fallback,
                candidate_waypoints,
                reason: None,
                solver: None,
            }
        }
        None => RobotPlan {
            id: robot.id.clone(),
            status: RobotStatus::Unreachable,
            waypoints: Vec::new(),
            length: 0.0,
            min_clearance: None,
            departure: robot.departure,
            arrival_time: None,
            wait_time: None,
            trajectory: standing(robot.start),
            graph: graph.into(),
            refinement_rounds,
            fallback,
            candidate_waypoints,
            reason: Some(Unreachable::SeparateRegions { radius: robot.radius }.to_string()),
            solver: None,
        },
    }
}

/// The trajectory of a robot that stays at `start`.
fn standing(start: Point) -> Vec<TrajectoryPoint> {
    vec![TrajectoryPoint {
        t: 0.0,
        x: start.x,
        y: start.y,
    }]
}

/// `plan` (the robot's independent entry) changed by what coordination decided.
pub fn coordinated_plan(
    robot: &Robot,
    mut plan: RobotPlan,
    coordinated: Coordinated,
    original: &ConfigurationSpace,
) -> RobotPlan {
    match coordinated {
        Coordinated::Independent => {}
        Coordinated::Timed(timed) => {
            let mut waypoints: Vec<Point> = timed.motion.points().iter().map(|p| p.point).collect();
            waypoints.dedup();
            if waypoints != plan.waypoints {
                plan.min_clearance = min_clearance(&waypoints, original);
            }
            plan.length = timed.length;
            plan.arrival_time = Some(timed.arrival_time);
            plan.wait_time = Some(timed.wait_time);
            plan.trajectory = timed
                .motion
                .points()
                .iter()
                .map(|p| TrajectoryPoint {
                    t: p.t,
                    x: p.point.x,
                    y: p.point.y,
                })
                .collect();
            plan.waypoints = waypoints;
        }
        Coordinated::Failed(reason) => {
            plan.status = RobotStatus::Failed;
            plan.waypoints = Vec::new();
            plan.length = 0.0;
            plan.min_clearance = None;
            plan.arrival_time = None;
            plan.wait_time = None;
            plan.trajectory = standing(robot.start);
            plan.reason = Some(reason);
        }
    }
    plan
}

/// Totals over the planned robots, with the fleet's planning order and measured separation.
pub fn summary(plans: &[RobotPlan], run: &FleetRun, team: &TeamReport) -> Summary {
    let planned: Vec<&RobotPlan> = plans
        .iter()
        .filter(|plan| plan.status == RobotStatus::Planned)
        .collect();
    let count = |status: RobotStatus| plans.iter().filter(|plan| plan.status == status).count();
    let total_length: f64 = planned.iter().map(|plan| plan.length).sum();
    let arrivals = planned.iter().filter_map(|plan| plan.arrival_time);
    Summary {
        total_length,
        average_length: if planned.is_empty() {
            0.0
        } else {
            total_length / planned.len() as f64
        },
        planned: planned.len(),
        unreachable: count(RobotStatus::Unreachable),
        failed: count(RobotStatus::Failed),
        makespan: arrivals.clone().fold(0.0, f64::max),
        sum_of_arrival_times: arrivals.sum(),
        sequence: run
            .sequence
            .iter()
            .map(|&index| plans[index].id.clone())
            .collect(),
        restarts: u32::try_from(run.restarts).unwrap_or(u32::MAX),
        min_separation: team.min_separation,
        conflicts: team.conflicts.clone(),
        objective: Objective::default(),
        ccbs: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::Ring;
    use crate::scenario::Bounds;

    fn robot(speed: f64) -> Robot {
        Robot {
            id: "R1".to_owned(),
            start: p(0.0, 0.0),
            goal: p(3.0, 4.0),
            radius: 0.2,
            speed,
            departure: 0.0,
        }
    }

    fn original() -> ConfigurationSpace {
        let bounds = Bounds {
            min: p(-10.0, -10.0),
            max: p(10.0, 10.0),
        };
        let square = Ring::outer(vec![p(1.0, -3.0), p(2.0, -3.0), p(2.0, -2.0), p(1.0, -2.0)]);
        ConfigurationSpace::from_rings(bounds, 0.0, vec![square])
    }

    #[test]
    fn a_planned_route_is_timed_at_the_robot_speed() {
        let route = Route {
            waypoints: Some(vec![p(0.0, 0.0), p(3.0, 0.0), p(3.0, 4.0)]),
            ..Route::default()
        };
        let plan = robot_plan(&robot(2.0), route, &original());
        assert_eq!(plan.status, RobotStatus::Planned);
        assert_eq!(plan.length, 7.0);
        assert_eq!(plan.arrival_time, Some(3.5));
        let times: Vec<f64> = plan.trajectory.iter().map(|point| point.t).collect();
        assert_eq!(times, vec![0.0, 1.5, 3.5]);
        assert_eq!((plan.trajectory[1].x, plan.trajectory[1].y), (3.0, 0.0));
        assert!((plan.min_clearance.unwrap() - 2.0).abs() < 1e-12);
        assert!(plan.reason.is_none());
    }

    #[test]
    fn an_unreachable_route_has_a_reason_and_no_path() {
        let plan = robot_plan(&robot(1.0), Route::default(), &original());
        assert_eq!(plan.status, RobotStatus::Unreachable);
        assert!(plan.waypoints.is_empty());
        assert_eq!(plan.trajectory.len(), 1, "it stands at its start");
        assert_eq!((plan.arrival_time, plan.min_clearance), (None, None));
        assert!(plan.reason.unwrap().contains("radius 0.2 m"));
    }

    #[test]
    fn a_stationary_robot_arrives_at_once() {
        let plan = robot_plan(&robot(1.0), Route::stationary(p(0.0, 0.0)), &original());
        assert_eq!(plan.length, 0.0);
        assert_eq!(plan.arrival_time, Some(0.0));
        assert_eq!(plan.trajectory.len(), 1);
        assert!((plan.min_clearance.unwrap() - 5.0_f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn the_summary_counts_only_planned_robots() {
        let planned = Route {
            waypoints: Some(vec![p(0.0, 0.0), p(3.0, 4.0)]),
            ..Route::default()
        };
        let plans = vec![
            robot_plan(&robot(1.0), planned.clone(), &original()),
            robot_plan(&robot(1.0), Route::default(), &original()),
            robot_plan(&robot(1.0), planned, &original()),
        ];
        let run = FleetRun::independent(3);
        let summary = summary(&plans, &run, &TeamReport::default());
        assert_eq!((summary.planned, summary.unreachable, summary.failed), (2, 1, 0));
        assert_eq!(summary.total_length, 10.0);
        assert_eq!(summary.average_length, 5.0);
        assert_eq!((summary.makespan, summary.sum_of_arrival_times), (5.0, 10.0));
        assert_eq!(summary.sequence, vec!["R1"; 3]);
        let nobody = FleetRun::independent(0);
        assert_eq!(
            self::summary(&[], &nobody, &TeamReport::default()).average_length,
            0.0
        );
    }

    #[test]
    fn a_departure_shifts_the_whole_trajectory() {
        let mut late = robot(1.0);
        late.departure = 4.0;
        let route = Route {
            waypoints: Some(vec![p(0.0, 0.0), p(3.0, 4.0)]),
            ..Route::default()
        };
        let plan = robot_plan(&late, route, &original());
        assert_eq!(plan.arrival_time, Some(9.0));
        assert_eq!(plan.trajectory[0].t, 4.0);
        assert_eq!(plan.departure, 4.0);
    }

    #[test]
    fn a_failed_robot_stands_at_its_start_with_its_reason() {
        let route = Route {
            waypoints: Some(vec![p(0.0, 0.0), p(3.0, 4.0)]),
            ..Route::default()
        };
        let independent = robot_plan(&robot(1.0), route, &original());
        let failed = Coordinated::Failed("blocked".to_owned());
        let plan = coordinated_plan(&robot(1.0), independent, failed, &original());
        assert_eq!(plan.status, RobotStatus::Failed);
        assert_eq!(plan.reason.as_deref(), Some("blocked"));
        assert_eq!(
            (plan.arrival_time, plan.wait_time, plan.length),
            (None, None, 0.0)
        );
        assert_eq!((plan.trajectory[0].x, plan.trajectory[0].y), (0.0, 0.0));
    }
}
