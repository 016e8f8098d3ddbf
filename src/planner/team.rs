//! What a fleet's returned trajectories amount to as a team: the measured separation and
//! conflicts, and the λ2 history of the communication graph with relay suggestions. Computed from
//! the result's trajectories alone, so every coordination mode is measured the same way.

use crate::coordination::connectivity::best_relay_link;
use crate::coordination::history::{lambda2_history_at, sample_times, step_times};
use crate::coordination::motion::{Motion, TimedPoint};
use crate::coordination::separation::{measure_separation, Body};
use crate::result::{Conflict, Lambda2Point, RelaySuggestion, RobotPlan, TimeSpan};
use crate::scenario::{Lambda2HistoryMode, Parameters, Robot};

/// Separation and connectivity of a planned fleet.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TeamReport {
    pub min_separation: Option<f64>,
    pub conflicts: Vec<Conflict>,
    pub lambda2_history: Vec<Lambda2Point>,
    pub min_lambda2: Option<f64>,
    pub lambda2_below_minimum: Vec<TimeSpan>,
    pub relay_suggestions: Vec<RelaySuggestion>,
}

/// The motion of a robot's result entry: its trajectory, or its start when it has none.
pub fn motion_of(robot: &Robot, plan: &RobotPlan) -> Motion {
    let points: Vec<TimedPoint> = plan
        .trajectory
        .iter()
        .map(|point| TimedPoint {
            t: point.t,
            point: crate::geometry::Point::new(point.x, point.y),
        })
        .collect();
    Motion::new(points).unwrap_or_else(|| Motion::parked(robot.start))
}

/// Measures the fleet `plans` (one per robot of `robots`, same order).
pub fn team_report(robots: &[Robot], plans: &[RobotPlan], parameters: &Parameters) -> TeamReport {
    let motions: Vec<Motion> = robots.iter().zip(plans).map(|(r, p)| motion_of(r, p)).collect();
    let bodies: Vec<Body<'_>> = motions
        .iter()
        .zip(robots)
        .map(|(motion, robot)| Body {
            motion,
            radius: robot.radius,
        })
        .collect();
    let margin = parameters.separation_margin;
    let separation = measure_separation(&bodies, margin);
    let conflicts = separation
        .conflicts
        .iter()
        .map(|conflict| Conflict {
            robots: [
                robots[conflict.pair.0].id.clone(),
                robots[conflict.pair.1].id.clone(),
            ],
            t: conflict.t,
            separation: conflict.gap,
            required: margin,
        })
        .collect();
    let mut report = TeamReport {
        min_separation: separation.min_gap,
        conflicts,
        ..TeamReport::default()
    };
    if robots.len() < 2 {
        return report;
    }
    let team: Vec<&Motion> = motions.iter().collect();
    let range = parameters.communication_range;
    let step = parameters.lambda2_step;
    let times = match parameters.lambda2_history {
        Lambda2HistoryMode::None => return report,
        Lambda2HistoryMode::Sampled => step_times(&team, step),
        Lambda2HistoryMode::Events => sample_times(&team, step),
    };
    let history = lambda2_history_at(&team, range, &times, parameters.lambda_min);
    report.min_lambda2 = Some(history.min_lambda2);
    report.lambda2_below_minimum = history
        .below_minimum
        .iter()
        .map(|span| TimeSpan {
            start: span.start,
            end: span.end,
        })
        .collect();
    let mut split = false;
    for sample in &history.samples {
        if sample.components > 1 && !split {
            let positions: Vec<_> = team.iter().map(|motion| motion.position(sample.t)).collect();
            if let Some(link) = best_relay_link(&positions, range) {
                report.relay_suggestions.push(RelaySuggestion {
                    t: sample.t,
                    robots: [robots[link.robots.0].id.clone(), robots[link.robots.1].id.clone()],
                    gap: link.gap,
                    lambda2_with_link: link.lambda2_with_link,
                });
            }
        }
        split = sample.components > 1;
    }
    report.lambda2_history = history
        .samples
        .iter()
        .map(|sample| Lambda2Point {
            t: sample.t,
            lambda2: sample.lambda2,
            components: sample.components,
        })
        .collect();
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point;
    use crate::result::{GraphSize, RobotStatus, TrajectoryPoint};

    fn robot(id: &str, start: (f64, f64)) -> Robot {
        Robot {
            id: id.to_owned(),
            start: Point::new(start.0, start.1),
            goal: Point::new(start.0, start.1),
            radius: 0.25,
            speed: 1.0,
            departure: 0.0,
        }
    }

    fn plan(id: &str, points: &[(f64, f64, f64)]) -> RobotPlan {
        RobotPlan {
            id: id.to_owned(),
            status: RobotStatus::Planned,
            waypoints: points.iter().map(|&(_, x, y)| Point::new(x, y)).collect(),
            length: 0.0,
            min_clearance: None,
            departure: 0.0,
            arrival_time: points.last().map(|point| point.0),
            wait_time: Some(0.0),
            trajectory: points
                .iter()
                .map(|&(t, x, y)| TrajectoryPoint { t, x, y })
                .collect(),
            graph: GraphSize::default(),
            refinement_rounds: 0,
            fallback: false,
            candidate_waypoints: Vec::new(),
            reason: None,
            solver: None,
        }
    }

    #[test]
    fn a_team_driving_apart_splits_and_a_relay_is_suggested_once() {
        let robots = [robot("A", (0.0, 0.0)), robot("B", (1.0, 0.0))];
        let plans = [
            plan("A", &[(0.0, 0.0, 0.0)]),
            plan("B", &[(0.0, 1.0, 0.0), (10.0, 11.0, 0.0)]),
        ];
        let parameters = Parameters {
            communication_range: 5.0,
            lambda2_step: 1.0,
            lambda_min: 1.0,
            ..Parameters::default()
        };
        let report = team_report(&robots, &plans, &parameters);
        let first = report.lambda2_history.first().unwrap();
        assert_eq!((first.t, first.lambda2, first.components), (0.0, 2.0, 1));
        let split = report.lambda2_history.iter().find(|s| s.components == 2).unwrap();
        assert_eq!(
            (split.t, split.lambda2),
            (5.0, 0.0),
            "5 m apart at t = 4, 6 m at t = 5"
        );
        assert_eq!(report.min_lambda2, Some(0.0));
        assert_eq!(
            report.lambda2_below_minimum,
            vec![TimeSpan {
                start: 5.0,
                end: 10.0
            }]
        );
        assert_eq!(report.relay_suggestions.len(), 1);
        let relay = &report.relay_suggestions[0];
        assert_eq!(relay.robots, ["A".to_owned(), "B".to_owned()]);
        assert_eq!((relay.t, relay.gap, relay.lambda2_with_link), (5.0, 6.0, 2.0));
        assert!(report.conflicts.is_empty());
        assert!((report.min_separation.unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn robots_meeting_head_on_are_a_conflict_at_the_meeting_time() {
        let robots = [robot("A", (0.0, 0.0)), robot("B", (10.0, 0.0))];
        let plans = [
            plan("A", &[(0.0, 0.0, 0.0), (10.0, 10.0, 0.0)]),
            plan("B", &[(0.0, 10.0, 0.0), (10.0, 0.0, 0.0)]),
        ];
        let report = team_report(&robots, &plans, &Parameters::default());
        assert_eq!(report.conflicts.len(), 1);
        let conflict = &report.conflicts[0];
        assert!((conflict.t - 5.0).abs() < 1e-12);
        assert!((conflict.separation + 0.5).abs() < 1e-12);
        assert_eq!(conflict.required, 0.1);
    }

    #[test]
    fn one_robot_has_no_history() {
        let report = team_report(
            &[robot("A", (0.0, 0.0))],
            &[plan("A", &[(0.0, 0.0, 0.0)])],
            &Parameters::default(),
        );
        assert_eq!(report, TeamReport::default());
    }
}
