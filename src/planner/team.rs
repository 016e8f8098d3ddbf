//! What a fleet's returned trajectories amount to as a team: the measured separation and
//! conflicts, and the λ2 history of the communication graph with relay suggestions. Computed from
//! the result's trajectories alone, so every coordination mode is measured the same way.

use crate::coordination::connectivity::best_relay_link;
use crate::coordination::history::lambda2_history;
use crate::coordination::motion::{Motion, TimedPoint};
use crate::coordination::separation::{measure_separation, Body};
use crate::result::{Conflict, Lambda2Point, RelaySuggestion, RobotPlan, TimeSpan};
use crate::scenario::{Parameters, Robot};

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
    let history = lambda2_history(&team, range, parameters.lambda2_step, parameters.lambda_min);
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
