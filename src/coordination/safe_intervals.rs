//! Safe intervals: when a robot may stand at a point or start along an edge without coming too
//! close to robots whose motions are already reserved.
//!
//! Two discs conflict when their centres are closer than the sum of their radii plus a margin.
//! Standing still next to a piecewise-linear motion gives a quadratic per piece, solved in closed
//! form. Moving along an edge gives, per reserved piece, a convex function of the departure time
//! (minimum squared distance over the common time window, minus the squared reach), so the
//! departures that conflict form one interval, found by golden-section search and bisection.

use super::motion::{linear_closest_approach, Motion};
use crate::geometry::{distance, Point};

/// Extra reach added in planning so that float rounding cannot turn a plan into a touching
/// conflict, metres.
pub const PLANNING_SLACK: f64 = 1e-7;
/// Widening of computed unsafe departure intervals, seconds (covers bisection tolerance).
const DEPARTURE_SLACK: f64 = 1e-6;

/// A reserved motion of another robot of radius `radius` metres.
#[derive(Debug, Clone)]
pub struct MovingDisc {
    pub motion: Motion,
    pub radius: f64,
}

/// A closed time interval in seconds; `end` may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub start: f64,
    pub end: f64,
}

/// One linear piece of a reserved motion: from `from` at `t0` to `to` at `t1` (t0 may be −∞ and
/// t1 +∞ for the parked pieces before departure and after arrival, with `from == to`).
#[derive(Debug, Clone, Copy)]
struct Piece {
    t0: f64,
    t1: f64,
    from: Point,
    to: Point,
}

impl Piece {
    fn position(&self, t: f64) -> Point {
        if self.from == self.to || !self.t0.is_finite() || !self.t1.is_finite() || self.t1 <= self.t0 {
            return self.from;
        }
        let fraction = ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0);
        self.from + (self.to - self.from) * fraction
    }

    /// Distance of the piece's path from the segment [a, b] is at least this lower bound.
    fn far_from(&self, a: Point, b: Point, reach: f64) -> bool {
        let (min_x, max_x) = (
            self.from.x.min(self.to.x) - reach,
            self.from.x.max(self.to.x) + reach,
        );
        let (min_y, max_y) = (
            self.from.y.min(self.to.y) - reach,
            self.from.y.max(self.to.y) + reach,
        );
        a.x.max(b.x) < min_x || a.x.min(b.x) > max_x || a.y.max(b.y) < min_y || a.y.min(b.y) > max_y
    }
}

fn pieces(motion: &Motion) -> Vec<Piece> {
    let points = motion.points();
    let first = points[0];
    let last = points[points.len() - 1];
    let mut pieces = vec![Piece {
        t0: f64::NEG_INFINITY,
        t1: first.t,
        from: first.point,
        to: first.point,
    }];
    pieces.extend(
        points
            .windows(2)
            .filter(|pair| pair[1].t > pair[0].t)
            .map(|pair| Piece {
                t0: pair[0].t,
                t1: pair[1].t,
                from: pair[0].point,
                to: pair[1].point,
            }),
    );
    pieces.push(Piece {
        t0: last.t,
        t1: f64::INFINITY,
        from: last.point,
        to: last.point,
    });
    pieces
}

/// Sorts and merges overlapping intervals.
pub fn merge(mut intervals: Vec<Interval>) -> Vec<Interval> {
    intervals.sort_by(|a, b| a.start.total_cmp(&b.start));
    let mut merged: Vec<Interval> = Vec::with_capacity(intervals.len());
    for interval in intervals {
        match merged.last_mut() {
            Some(last) if interval.start <= last.end => last.end = last.end.max(interval.end),
            _ => merged.push(interval),
        }
    }
    merged
}

/// The complement of merged `unsafe_times` within [0, ∞).
pub fn complement(unsafe_times: &[Interval]) -> Vec<Interval> {
    let mut safe = Vec::new();
    let mut cursor = 0.0;
    for interval in unsafe_times {
        if interval.start > cursor {
            safe.push(Interval {
                start: cursor,
                end: interval.start,
            });
        }
        cursor = f64::max(cursor, interval.end);
    }
    if cursor.is_finite() {
        safe.push(Interval {
            start: cursor,
            end: f64::INFINITY,
        });
    }
    safe
}

/// Times (≥ 0) at which a disc of radius `radius` standing at `point` would conflict with a
/// reserved disc, merged.
pub fn unsafe_times_at(point: Point, radius: f64, reserved: &[MovingDisc], margin: f64) -> Vec<Interval> {
    let mut intervals = Vec::new();
    for disc in reserved {
        let reach = radius + disc.radius + margin + PLANNING_SLACK;
        for piece in pieces(&disc.motion) {
            if piece.far_from(point, point, reach) {
                continue;
            }
            if let Some((start, end)) = standing_conflict(&piece, point, reach) {
                if end >= 0.0 {
                    intervals.push(Interval {
                        start: start.max(0.0),
                        end,
                    });
                }
            }
        }
    }
    merge(intervals)
}

/// Safe intervals of a point: the complement of [`unsafe_times_at`].
pub fn safe_intervals_at(point: Point, radius: f64, reserved: &[MovingDisc], margin: f64) -> Vec<Interval> {
    complement(&unsafe_times_at(point, radius, reserved, margin))
}

/// Open time interval during which the piece comes closer than `reach` to the fixed `point`.
fn standing_conflict(piece: &Piece, point: Point, reach: f64) -> Option<(f64, f64)> {
    let moving = piece.from != piece.to && piece.t0.is_finite() && piece.t1.is_finite();
    if !moving {
        return (distance(piece.from, point) < reach).then_some((piece.t0, piece.t1));
    }
    let velocity = (piece.to - piece.from) / (piece.t1 - piece.t0);
    let offset = piece.from - point;
    let a = velocity.norm_squared();
    let b = offset.dot(&velocity);
    let c = offset.norm_squared() - reach * reach;
    let discriminant = b * b - a * c;
    if discriminant <= 0.0 {
        return None;
    }
    let root = discriminant.sqrt();
    let start = piece.t0 + (-b - root) / a;
    let end = piece.t0 + (-b + root) / a;
    let start = start.max(piece.t0);
    let end = end.min(piece.t1);
    (start < end).then_some((start, end))
}

/// Departure times (≥ 0) at which moving from `from` to `to` in `duration` seconds would conflict
/// with a reserved disc, merged and slightly widened.
pub fn unsafe_departures(
    from: Point,
    to: Point,
    duration: f64,
    radius: f64,
    reserved: &[MovingDisc],
    margin: f64,
) -> Vec<Interval> {
    let mut intervals = Vec::new();
    for disc in reserved {
        let reach = radius + disc.radius + margin + PLANNING_SLACK;
        for piece in pieces(&disc.motion) {
            if piece.far_from(from, to, reach) {
                continue;
            }
            if let Some(interval) = departure_conflict(&piece, from, to, duration, reach) {
                intervals.push(interval);
            }
        }
    }
    merge(intervals)
}

/// Minimum over the common time window of (squared distance − reach²) when departing at `depart`,
/// or `None` when the traversal and the piece do not overlap in time.
fn window_gap(piece: &Piece, from: Point, to: Point, duration: f64, reach: f64, depart: f64) -> Option<f64> {
    let start = depart.max(piece.t0);
    let end = (depart + duration).min(piece.t1);
    if start > end {
        return None;
    }
    let traveller = |t: f64| {
        if duration <= 0.0 {
            to
        } else {
            from + (to - from) * ((t - depart) / duration).clamp(0.0, 1.0)
        }
    };
    let approach = linear_closest_approach(
        traveller(start),
        traveller(end),
        piece.position(start),
        piece.position(end),
        start,
        end,
    );
    Some(approach.distance * approach.distance - reach * reach)
}

fn departure_conflict(piece: &Piece, from: Point, to: Point, duration: f64, reach: f64) -> Option<Interval> {
    // Departures whose traversal overlaps the piece in time; beyond the finite ends of the
    // parked pieces the gap no longer changes, so the search range is bounded.
    let low = (piece.t0 - duration).max(0.0);
    let finite_high = if piece.t1.is_finite() {
        piece.t1
    } else {
        piece.t0.max(0.0) + duration
    };
    let high = finite_high.max(low);
    let gap = |depart: f64| window_gap(piece, from, to, duration, reach, depart).unwrap_or(f64::INFINITY);

    let (mut left, mut right) = (low, high);
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        if right - left <= 1e-9 * (1.0 + right.abs()) {
            break;
        }
        let probe_left = right - golden * (right - left);
        let probe_right = left + golden * (right - left);
        if gap(probe_left) <= gap(probe_right) {
            right = probe_right;
        } else {
            left = probe_left;
        }
    }
    let candidates = [low, high, 0.5 * (left + right)];
    let (minimiser, minimum) = candidates
        .iter()
        .map(|&t| (t, gap(t)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((low, f64::INFINITY));
    if minimum >= 0.0 {
        return None;
    }
    let boundary = |mut inside: f64, mut outside: f64| {
        for _ in 0..80 {
            let middle = 0.5 * (inside + outside);
            if gap(middle) < 0.0 {
                inside = middle;
            } else {
                outside = middle;
            }
        }
        outside
    };
    let start = if gap(low) < 0.0 {
        low
    } else {
        boundary(minimiser, low)
    };
    let end = if gap(high) < 0.0 {
        if piece.t1.is_finite() {
            high
        } else {
            f64::INFINITY
        }
    } else {
        boundary(minimiser, high)
    };
    Some(Interval {
        start: (start - DEPARTURE_SLACK).max(0.0),
        end: end + DEPARTURE_SLACK,
    })
}

/// Earliest time in [earliest, latest] outside all of the merged `blocked` intervals.
pub fn earliest_free_time(blocked: &[Interval], earliest: f64, latest: f64) -> Option<f64> {
    let mut candidate = earliest;
    for interval in blocked {
        if interval.end < candidate {
            continue;
        }
        if interval.start > candidate {
            break;
        }
        candidate = interval.end;
    }
    (candidate <= latest).then_some(candidate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::motion::TimedPoint;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    fn crossing_robot() -> MovingDisc {
        // Moves along y = 0 from x = -5 to x = 5 between t = 0 and t = 10 (1 m/s), then parks.
        let motion = Motion::new(vec![
            TimedPoint {
                t: 0.0,
                point: p(-5.0, 0.0),
            },
            TimedPoint {
                t: 10.0,
                point: p(5.0, 0.0),
            },
        ])
        .unwrap();
        MovingDisc { motion, radius: 0.5 }
    }

    #[test]
    fn standing_next_to_a_passing_robot_is_unsafe_while_it_passes() {
        let unsafe_times = unsafe_times_at(p(0.0, 0.0), 0.5, &[crossing_robot()], 0.0);
        assert_eq!(unsafe_times.len(), 1);
        assert!((unsafe_times[0].start - 4.0).abs() < 1e-6 && (unsafe_times[0].end - 6.0).abs() < 1e-6);
        let safe = safe_intervals_at(p(0.0, 0.0), 0.5, &[crossing_robot()], 0.0);
        assert_eq!(safe.len(), 2);
        assert_eq!(safe[1].end, f64::INFINITY);
    }

    #[test]
    fn standing_at_the_parking_spot_is_unsafe_forever() {
        let safe = safe_intervals_at(p(5.0, 0.5), 0.2, &[crossing_robot()], 0.0);
        assert_eq!(safe.len(), 1);
        assert!(safe[0].end.is_finite());
    }

    #[test]
    fn crossing_the_path_is_unsafe_only_around_the_passing_time() {
        // Cross y = 0 at x = 0 going up from (0,-2) to (0,2) in 4 s: at mid-crossing t_d + 2.
        let blocked = unsafe_departures(p(0.0, -2.0), p(0.0, 2.0), 4.0, 0.5, &[crossing_robot()], 0.0);
        assert_eq!(blocked.len(), 1);
        let interval = blocked[0];
        assert!(interval.start > 0.5 && interval.start < 3.0, "{interval:?}");
        assert!(interval.end > 3.0 && interval.end < 6.0, "{interval:?}");
        let depart = earliest_free_time(&blocked, 0.0, 100.0).unwrap();
        assert_eq!(depart, 0.0);
        let later = earliest_free_time(&blocked, 3.0, 100.0).unwrap();
        assert!((later - interval.end).abs() < 1e-12);
        // Departing at the returned time keeps the discs apart (independent exact check).
        let traveller = Motion::new(vec![
            TimedPoint {
                t: later,
                point: p(0.0, -2.0),
            },
            TimedPoint {
                t: later + 4.0,
                point: p(0.0, 2.0),
            },
        ])
        .unwrap();
        let approach = crate::coordination::motion::closest_approach(&traveller, &crossing_robot().motion);
        assert!(approach.distance >= 1.0, "{approach:?}");
    }

    #[test]
    fn driving_into_a_parked_robot_is_unsafe_from_then_on() {
        let blocked = unsafe_departures(p(3.0, 0.0), p(5.0, 0.0), 2.0, 0.5, &[crossing_robot()], 0.0);
        assert_eq!(blocked.last().unwrap().end, f64::INFINITY);
    }

    #[test]
    fn merging_and_complement() {
        let merged = merge(vec![
            Interval { start: 3.0, end: 4.0 },
            Interval { start: 1.0, end: 2.0 },
            Interval { start: 1.5, end: 3.5 },
        ]);
        assert_eq!(merged, vec![Interval { start: 1.0, end: 4.0 }]);
        assert_eq!(
            complement(&merged),
            vec![
                Interval { start: 0.0, end: 1.0 },
                Interval {
                    start: 4.0,
                    end: f64::INFINITY
                }
            ]
        );
    }
}
