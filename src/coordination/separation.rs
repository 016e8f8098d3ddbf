//! Measured separation of a fleet: the smallest gap between any two robots' discs over the whole
//! plan, and every pair that comes closer than the required margin. Exact in continuous time
//! (closed-form closest approach per common linear piece), whatever produced the motions.

use super::motion::{closest_approach, Motion};
use crate::geometry::polygon::Aabb;

/// A robot's motion and disc radius (metres).
#[derive(Debug, Clone, Copy)]
pub struct Body<'a> {
    pub motion: &'a Motion,
    pub radius: f64,
}

/// Two robots whose gap fell below the margin, at their closest approach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairConflict {
    /// Indices of the two bodies, first < second.
    pub pair: (usize, usize),
    /// Seconds.
    pub t: f64,
    /// Gap between the discs (centre distance − both radii), metres.
    pub gap: f64,
}

/// The separation of a fleet.
#[derive(Debug, Clone, PartialEq)]
pub struct SeparationReport {
    /// Smallest gap over all pairs and times, metres; `None` with fewer than two bodies.
    pub min_gap: Option<f64>,
    /// Pairs with a gap below the margin, in pair order.
    pub conflicts: Vec<PairConflict>,
}

/// Relative tolerance on the required gap: the reservation planner keeps a slack of 1e-7 s of
/// motion; a gap this close to the margin is a rounding difference, not a conflict.
pub const GAP_TOLERANCE: f64 = 1e-6;

/// Smallest gap between every pair of `bodies` and the pairs closer than `margin` metres.
///
/// Pairs whose motions' bounding boxes stay farther apart than the margin are skipped: they
/// cannot conflict, and the smallest gap is then computed only among the pairs that might.
pub fn measure_separation(bodies: &[Body<'_>], margin: f64) -> SeparationReport {
    let boxes: Vec<Aabb> = bodies.iter().map(|body| motion_box(body.motion)).collect();
    let mut min_gap: Option<f64> = None;
    let mut conflicts = Vec::new();
    for i in 0..bodies.len() {
        for j in (i + 1)..bodies.len() {
            let radii = bodies[i].radius + bodies[j].radius;
            let lower_bound = boxes[i].distance_to(&boxes[j]) - radii;
            if lower_bound > margin && min_gap.is_some_and(|gap| gap <= lower_bound) {
                continue;
            }
            let approach = closest_approach(bodies[i].motion, bodies[j].motion);
            let gap = approach.distance - radii;
            min_gap = Some(min_gap.map_or(gap, |current| current.min(gap)));
            if gap < margin - GAP_TOLERANCE * margin.max(1.0) {
                conflicts.push(PairConflict {
                    pair: (i, j),
                    t: approach.t,
                    gap,
                });
            }
        }
    }
    SeparationReport { min_gap, conflicts }
}

/// Axis-aligned box around every position of a motion (its points, since it is piecewise linear).
pub fn motion_box(motion: &Motion) -> Aabb {
    Aabb::of_points(motion.points().iter().map(|timed| &timed.point))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::TimedPoint;
    use crate::geometry::Point;

    fn moving(from: (f64, f64), to: (f64, f64), duration: f64) -> Motion {
        Motion::new(vec![
            TimedPoint {
                t: 0.0,
                point: Point::new(from.0, from.1),
            },
            TimedPoint {
                t: duration,
                point: Point::new(to.0, to.1),
            },
        ])
        .unwrap()
    }

    #[test]
    fn crossing_robots_conflict_at_the_crossing_and_far_ones_do_not() {
        let east = moving((0.0, 0.0), (10.0, 0.0), 10.0);
        let north = moving((5.0, -5.0), (5.0, 5.0), 10.0);
        let far = Motion::parked(Point::new(50.0, 50.0));
        let bodies = [
            Body {
                motion: &east,
                radius: 0.3,
            },
            Body {
                motion: &north,
                radius: 0.2,
            },
            Body {
                motion: &far,
                radius: 0.5,
            },
        ];
        let report = measure_separation(&bodies, 0.1);
        assert_eq!(report.conflicts.len(), 1);
        let conflict = report.conflicts[0];
        assert_eq!(conflict.pair, (0, 1));
        assert!((conflict.t - 5.0).abs() < 1e-9);
        assert!((conflict.gap + 0.5).abs() < 1e-9, "they meet: gap = -(0.3 + 0.2)");
        assert_eq!(report.min_gap, Some(conflict.gap));
    }

    #[test]
    fn parallel_robots_keep_their_gap_and_it_is_the_minimum() {
        let low = moving((0.0, 0.0), (10.0, 0.0), 10.0);
        let high = moving((0.0, 1.0), (10.0, 1.0), 10.0);
        let bodies = [
            Body {
                motion: &low,
                radius: 0.3,
            },
            Body {
                motion: &high,
                radius: 0.3,
            },
        ];
        let report = measure_separation(&bodies, 0.1);
        assert!(report.conflicts.is_empty());
        assert!((report.min_gap.unwrap() - 0.4).abs() < 1e-12);
        assert!(!measure_separation(&bodies, 0.5).conflicts.is_empty());
    }

    #[test]
    fn one_robot_has_no_separation() {
        let alone = Motion::parked(Point::new(0.0, 0.0));
        let report = measure_separation(
            &[Body {
                motion: &alone,
                radius: 1.0,
            }],
            0.1,
        );
        assert_eq!(report.min_gap, None);
        assert!(report.conflicts.is_empty());
    }
}
