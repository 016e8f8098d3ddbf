//! λ2 along a fleet plan: the communication graph's algebraic connectivity sampled at every
//! trajectory event and at a fixed time step.

use super::connectivity::fast_connectivity;
use super::motion::Motion;
use super::safe_intervals::Interval;
use crate::geometry::Point;

/// λ2 and component count at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lambda2Sample {
    /// Seconds.
    pub t: f64,
    pub lambda2: f64,
    pub components: usize,
}

/// λ2 over a whole plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Lambda2History {
    pub samples: Vec<Lambda2Sample>,
    pub min_lambda2: f64,
    /// Maximal time spans (between samples) in which λ2 < `lambda_min`.
    pub below_minimum: Vec<Interval>,
}

/// Most fixed-step samples in one history; a longer plan is sampled at its events and the first
/// this many multiples of the step.
pub const MAX_STEP_SAMPLES: usize = 100_000;

/// Sample times: every trajectory event plus multiples of `step` seconds up to the last event.
pub fn sample_times(motions: &[&Motion], step: f64) -> Vec<f64> {
    let end = motions.iter().map(|m| m.end_time()).fold(0.0, f64::max);
    let mut times: Vec<f64> = motions
        .iter()
        .flat_map(|m| m.points().iter().map(|p| p.t))
        .collect();
    times.push(0.0);
    if step > 0.0 && step.is_finite() {
        let count = (end / step).floor().min(MAX_STEP_SAMPLES as f64) as usize;
        times.extend((0..=count).map(|k| k as f64 * step));
    }
    times.retain(|t| t.is_finite() && *t >= 0.0);
    times.sort_by(f64::total_cmp);
    times.dedup();
    times
}

/// Sample times at multiples of `step` seconds from 0 up to the last event, and the last event
/// itself (the team's final configuration): a history whose size depends on the plan's duration,
/// not on the number of trajectory events (thousands in a large fleet).
pub fn step_times(motions: &[&Motion], step: f64) -> Vec<f64> {
    let end = motions.iter().map(|m| m.end_time()).fold(0.0, f64::max);
    let mut times = vec![0.0];
    if step > 0.0 && step.is_finite() && end.is_finite() {
        let count = (end / step).floor().min(MAX_STEP_SAMPLES as f64) as usize;
        times.extend((1..=count).map(|k| k as f64 * step));
    }
    if end.is_finite() && end > *times.last().unwrap_or(&0.0) {
        times.push(end);
    }
    times
}

/// λ2 history of the team moving along `motions` with communication range `range` metres,
/// sampled at every trajectory event and every multiple of `step` ([`sample_times`]).
pub fn lambda2_history(motions: &[&Motion], range: f64, step: f64, lambda_min: f64) -> Lambda2History {
    lambda2_history_at(motions, range, &sample_times(motions, step), lambda_min)
}

/// λ2 history of the team sampled at `times` (ascending seconds, e.g. [`step_times`]).
pub fn lambda2_history_at(motions: &[&Motion], range: f64, times: &[f64], lambda_min: f64) -> Lambda2History {
    let mut cursors: Vec<_> = motions.iter().map(|m| m.cursor()).collect();
    let samples: Vec<Lambda2Sample> = times
        .iter()
        .copied()
        .map(|t| {
            let positions: Vec<Point> = cursors.iter_mut().map(|m| m.position(t)).collect();
            let spectrum = fast_connectivity(&positions, range);
            Lambda2Sample {
                t,
                lambda2: spectrum.lambda2,
                components: spectrum.components,
            }
        })
        .collect();
    let min_lambda2 = samples.iter().map(|s| s.lambda2).fold(f64::INFINITY, f64::min);
    let mut below_minimum: Vec<Interval> = Vec::new();
    let mut open: Option<f64> = None;
    for sample in &samples {
        match (sample.lambda2 < lambda_min, open) {
            (true, None) => open = Some(sample.t),
            (false, Some(start)) => {
                below_minimum.push(Interval { start, end: sample.t });
                open = None;
            }
            _ => {}
        }
    }
    if let Some(start) = open {
        below_minimum.push(Interval {
            start,
            end: samples.last().map_or(start, |s| s.t),
        });
    }
    Lambda2History {
        samples,
        min_lambda2: if min_lambda2.is_finite() { min_lambda2 } else { 0.0 },
        below_minimum,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::TimedPoint;

    #[test]
    fn step_times_are_the_multiples_of_the_step_and_the_end() {
        let a = Motion::new(vec![
            TimedPoint {
                t: 0.3,
                point: Point::new(0.0, 0.0),
            },
            TimedPoint {
                t: 2.2,
                point: Point::new(1.0, 0.0),
            },
        ])
        .unwrap();
        assert_eq!(step_times(&[&a], 1.0), vec![0.0, 1.0, 2.0, 2.2]);
        assert_eq!(
            step_times(&[&Motion::parked(Point::new(0.0, 0.0))], 1.0),
            vec![0.0]
        );
    }

    #[test]
    fn team_splitting_and_rejoining_is_reported() {
        let a = Motion::parked(Point::new(0.0, 0.0));
        let b = Motion::new(vec![
            TimedPoint {
                t: 0.0,
                point: Point::new(1.0, 0.0),
            },
            TimedPoint {
                t: 4.0,
                point: Point::new(5.0, 0.0),
            },
            TimedPoint {
                t: 8.0,
                point: Point::new(1.0, 0.0),
            },
        ])
        .unwrap();
        let history = lambda2_history(&[&a, &b], 2.0, 1.0, 0.5);
        assert_eq!(history.samples.len(), 9);
        assert_eq!(history.min_lambda2, 0.0);
        assert_eq!(history.samples[0].components, 1);
        assert_eq!(history.samples[4].components, 2);
        assert_eq!(history.below_minimum, vec![Interval { start: 2.0, end: 7.0 }]);
    }
}
