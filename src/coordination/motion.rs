//! Timed piecewise-linear motion of a robot's centre and exact closest-approach computations.
//!
//! A robot sits at its first point until the first time stamp, moves linearly between
//! consecutive timed points, and stays parked at its last point afterwards. Two such motions are
//! compared interval by interval: on a common interval both velocities are constant, so the
//! squared distance is a quadratic in t whose minimum is found in closed form.

use crate::geometry::{distance, Point};

/// A robot centre position at time `t` (seconds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedPoint {
    pub t: f64,
    pub point: Point,
}

/// A timed path with non-decreasing time stamps. Waits are consecutive points at the same place.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    points: Vec<TimedPoint>,
}

/// The closest approach of two motions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestApproach {
    /// Smallest centre-to-centre distance, metres.
    pub distance: f64,
    /// A time at which it occurs, seconds.
    pub t: f64,
}

impl Motion {
    /// A motion through `points`; `None` when it is empty, a time is not finite, or times decrease.
    pub fn new(points: Vec<TimedPoint>) -> Option<Self> {
        let ordered = points.windows(2).all(|pair| pair[0].t <= pair[1].t);
        let finite = points
            .iter()
            .all(|p| p.t.is_finite() && p.point.x.is_finite() && p.point.y.is_finite());
        (!points.is_empty() && ordered && finite).then_some(Self { points })
    }

    /// A robot that never moves.
    pub fn parked(point: Point) -> Self {
        Self {
            points: vec![TimedPoint { t: 0.0, point }],
        }
    }

    pub fn points(&self) -> &[TimedPoint] {
        &self.points
    }

    /// Time of the last point (arrival), seconds.
    pub fn end_time(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.t)
    }

    /// Position at time `t`, seconds.
    pub fn position(&self, t: f64) -> Point {
        let first = self.points[0];
        if t <= first.t {
            return first.point;
        }
        for pair in self.points.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if t <= b.t {
                if b.t == a.t {
                    return b.point;
                }
                let fraction = (t - a.t) / (b.t - a.t);
                return a.point + (b.point - a.point) * fraction;
            }
        }
        self.points[self.points.len() - 1].point
    }

    /// A reader of positions at non-decreasing times, each in amortised constant time.
    pub fn cursor(&self) -> MotionCursor<'_> {
        MotionCursor {
            points: &self.points,
            window: 0,
        }
    }

    /// Highest speed over any segment, metres per second (infinite for a jump in zero time).
    pub fn max_speed(&self) -> f64 {
        self.points
            .windows(2)
            .map(|pair| {
                let length = distance(pair[0].point, pair[1].point);
                let duration = pair[1].t - pair[0].t;
                if length == 0.0 {
                    0.0
                } else if duration <= 0.0 {
                    f64::INFINITY
                } else {
                    length / duration
                }
            })
            .fold(0.0, f64::max)
    }
}

/// Positions of a [`Motion`] read at non-decreasing times: the same values as
/// [`Motion::position`], found by advancing through the points instead of scanning from the start.
#[derive(Debug, Clone)]
pub struct MotionCursor<'m> {
    points: &'m [TimedPoint],
    /// Index of the first point of the window that held the last time read.
    window: usize,
}

impl MotionCursor<'_> {
    /// Position at time `t`, seconds; `t` must not be earlier than the previous call's.
    pub fn position(&mut self, t: f64) -> Point {
        let points = self.points;
        if t <= points[0].t {
            return points[0].point;
        }
        while self.window + 1 < points.len() && t > points[self.window + 1].t {
            self.window += 1;
        }
        let Some(&b) = points.get(self.window + 1) else {
            return points[points.len() - 1].point;
        };
        let a = points[self.window];
        if b.t == a.t {
            return b.point;
        }
        a.point + (b.point - a.point) * ((t - a.t) / (b.t - a.t))
    }
}

/// Closest approach over [t0, t1] of two points moving linearly from `a0` (resp. `b0`) at t0 to
/// `a1` (resp. `b1`) at t1.
pub fn linear_closest_approach(
    a0: Point,
    a1: Point,
    b0: Point,
    b1: Point,
    t0: f64,
    t1: f64,
) -> ClosestApproach {
    let offset = a0 - b0;
    let relative_change = (a1 - a0) - (b1 - b0);
    let squared_speed = relative_change.norm_squared();
    let fraction = if squared_speed > 0.0 {
        (-offset.dot(&relative_change) / squared_speed).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ClosestApproach {
        distance: (offset + relative_change * fraction).norm(),
        t: t0 + (t1 - t0) * fraction,
    }
}

/// Closest approach of two motions over all time (both are parked after their ends).
pub fn closest_approach(first: &Motion, second: &Motion) -> ClosestApproach {
    let mut times: Vec<f64> = first.points.iter().chain(&second.points).map(|p| p.t).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let (mut a, mut b) = (first.cursor(), second.cursor());
    let (mut a0, mut b0) = (a.position(times[0]), b.position(times[0]));
    let mut best = ClosestApproach {
        distance: distance(a0, b0),
        t: times[0],
    };
    for window in times.windows(2) {
        let (t0, t1) = (window[0], window[1]);
        let (a1, b1) = (a.position(t1), b.position(t1));
        let approach = linear_closest_approach(a0, a1, b0, b1, t0, t1);
        if approach.distance < best.distance {
            best = approach;
        }
        (a0, b0) = (a1, b1);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timed(t: f64, x: f64, y: f64) -> TimedPoint {
        TimedPoint {
            t,
            point: Point::new(x, y),
        }
    }

    #[test]
    fn a_cursor_reads_the_positions_of_the_motion() {
        let motion = Motion::new(vec![
            timed(1.0, 0.0, 0.0),
            timed(3.0, 2.0, 0.0),
            timed(3.0, 2.0, 1.0),
            timed(4.0, 2.0, 1.0),
            timed(6.0, 0.0, 3.0),
        ])
        .unwrap();
        let mut cursor = motion.cursor();
        for k in 0..80 {
            let t = k as f64 * 0.1;
            assert_eq!(cursor.position(t), motion.position(t), "t = {t}");
            assert_eq!(cursor.position(t), motion.position(t), "again at t = {t}");
        }
    }

    #[test]
    fn position_interpolates_waits_and_parks() {
        let motion = Motion::new(vec![
            timed(1.0, 0.0, 0.0),
            timed(3.0, 2.0, 0.0),
            timed(4.0, 2.0, 0.0),
        ])
        .unwrap();
        assert_eq!(motion.position(0.0), Point::new(0.0, 0.0));
        assert_eq!(motion.position(2.0), Point::new(1.0, 0.0));
        assert_eq!(motion.position(3.5), Point::new(2.0, 0.0));
        assert_eq!(motion.position(99.0), Point::new(2.0, 0.0));
        assert!((motion.max_speed() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rejects_decreasing_times() {
        assert!(Motion::new(vec![timed(1.0, 0.0, 0.0), timed(0.5, 1.0, 0.0)]).is_none());
        assert!(Motion::new(vec![]).is_none());
    }

    #[test]
    fn head_on_robots_meet_in_the_middle() {
        let a = Motion::new(vec![timed(0.0, 0.0, 0.0), timed(4.0, 4.0, 0.0)]).unwrap();
        let b = Motion::new(vec![timed(0.0, 4.0, 0.0), timed(4.0, 0.0, 0.0)]).unwrap();
        let approach = closest_approach(&a, &b);
        assert!(approach.distance < 1e-12);
        assert!((approach.t - 2.0).abs() < 1e-12);
    }

    #[test]
    fn crossing_with_a_delay_keeps_distance() {
        let a = Motion::new(vec![timed(0.0, 0.0, 0.0), timed(2.0, 2.0, 0.0)]).unwrap();
        let b = Motion::new(vec![timed(0.0, 1.0, -1.0), timed(2.0, 1.0, 1.0)]).unwrap();
        let delayed_b = Motion::new(vec![
            timed(0.0, 1.0, -1.0),
            timed(3.0, 1.0, -1.0),
            timed(5.0, 1.0, 1.0),
        ])
        .unwrap();
        assert!(closest_approach(&a, &b).distance < 1e-12);
        let approach = closest_approach(&a, &delayed_b);
        // At t = 3 a is parked at (2, 0) and b starts moving up from (1, -1): closest when b is at y = 0.
        assert!((approach.distance - 1.0).abs() < 1e-12, "{approach:?}");
    }

    #[test]
    fn parked_robots_distance() {
        let approach = closest_approach(
            &Motion::parked(Point::new(0.0, 0.0)),
            &Motion::parked(Point::new(3.0, 4.0)),
        );
        assert!((approach.distance - 5.0).abs() < 1e-12);
    }
}
