//! Plain polygon helpers shared by inflation, union and validation: clean-up of vertex lists,
//! exact orientation and convexity, bounding boxes and clipping to a rectangle.

use super::predicates::{orient, Orientation};
use super::ring::twice_signed_area;
use super::Point;

/// Axis-aligned box, metres. Empty boxes have `min > max` on some axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: Point,
    pub max: Point,
}

impl Aabb {
    /// The box that contains nothing; growing it by a point gives that point's box.
    pub fn empty() -> Self {
        Self {
            min: Point::new(f64::INFINITY, f64::INFINITY),
            max: Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Smallest box containing all `points` (empty for no points).
    pub fn of_points<'a>(points: impl IntoIterator<Item = &'a Point>) -> Self {
        let mut aabb = Self::empty();
        for point in points {
            aabb.include(*point);
        }
        aabb
    }

    pub fn include(&mut self, point: Point) {
        self.min.x = self.min.x.min(point.x);
        self.min.y = self.min.y.min(point.y);
        self.max.x = self.max.x.max(point.x);
        self.max.y = self.max.y.max(point.y);
    }

    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y)
    }

    /// Do the closed boxes share a point?
    pub fn intersects(&self, other: &Aabb) -> bool {
        self.min.x <= other.max.x
            && other.min.x <= self.max.x
            && self.min.y <= other.max.y
            && other.min.y <= self.max.y
    }

    /// Is `other` inside this closed box?
    pub fn contains_box(&self, other: &Aabb) -> bool {
        self.min.x <= other.min.x
            && self.min.y <= other.min.y
            && other.max.x <= self.max.x
            && other.max.y <= self.max.y
    }

    /// This box grown by `margin` metres on every side.
    pub fn expanded(&self, margin: f64) -> Self {
        Self {
            min: Point::new(self.min.x - margin, self.min.y - margin),
            max: Point::new(self.max.x + margin, self.max.y + margin),
        }
    }

    /// Distance between two non-empty closed boxes, metres (0 when they share a point): no
    /// point of one is closer than this to a point of the other.
    pub fn distance_to(&self, other: &Aabb) -> f64 {
        let dx = (other.min.x - self.max.x).max(self.min.x - other.max.x).max(0.0);
        let dy = (other.min.y - self.max.y).max(self.min.y - other.max.y).max(0.0);
        dx.hypot(dy)
    }

    /// Largest absolute coordinate of the box corners (0 for an empty box).
    pub fn max_abs_coordinate(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        self.min
            .x
            .abs()
            .max(self.min.y.abs())
            .max(self.max.x.abs())
            .max(self.max.y.abs())
    }
}

/// The polygon without consecutive duplicate vertices (the closing pair last → first included).
/// Returns the kept vertices and, for each, its index in `points`.
pub fn without_consecutive_duplicates(points: &[Point]) -> (Vec<Point>, Vec<usize>) {
    let mut kept: Vec<Point> = Vec::with_capacity(points.len());
    let mut indices = Vec::with_capacity(points.len());
    for (index, &point) in points.iter().enumerate() {
        if kept.last() != Some(&point) {
            kept.push(point);
            indices.push(index);
        }
    }
    while kept.len() > 1 && kept.first() == kept.last() {
        kept.pop();
        indices.pop();
    }
    (kept, indices)
}

/// Are all points on one line (or fewer than three distinct)? Exact.
pub fn all_collinear(points: &[Point]) -> bool {
    let Some(&first) = points.first() else {
        return true;
    };
    let Some(&second) = points.iter().find(|&&p| p != first) else {
        return true;
    };
    points
        .iter()
        .all(|&p| orient(first, second, p) == Orientation::Collinear)
}

/// Is the simple polygon `points` (no consecutive duplicates) counter-clockwise? Decided exactly at
/// the lexicographically smallest vertex, which is a convex corner of any simple polygon; falls back
/// to the sign of the shoelace area when that corner is degenerate (only for non-simple input).
pub fn is_counter_clockwise(points: &[Point]) -> bool {
    let n = points.len();
    if n < 3 {
        return true;
    }
    let lowest = (0..n)
        .min_by(|&i, &j| {
            let (a, b) = (points[i], points[j]);
            a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y))
        })
        .unwrap_or(0);
    let before = points[(lowest + n - 1) % n];
    let after = points[(lowest + 1) % n];
    match orient(before, points[lowest], after) {
        Orientation::CounterClockwise => true,
        Orientation::Clockwise => false,
        Orientation::Collinear => twice_signed_area(points) >= 0.0,
    }
}

/// Is the counter-clockwise polygon `points` convex: no right turn (exact) and a total turn of one
/// full revolution (which rules out star-shaped self-overlapping polygons)?
pub fn is_convex_counter_clockwise(points: &[Point]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    let mut total_turn = 0.0;
    for i in 0..n {
        let before = points[(i + n - 1) % n];
        let corner = points[i];
        let after = points[(i + 1) % n];
        if orient(before, corner, after) == Orientation::Clockwise {
            return false;
        }
        let incoming = corner - before;
        let outgoing = after - corner;
        total_turn += (incoming.perp(&outgoing)).atan2(incoming.dot(&outgoing));
    }
    (total_turn - std::f64::consts::TAU).abs() < 1.0
}

/// The part of `points` inside the closed box `window` (Sutherland–Hodgman). For a non-convex
/// polygon the result may contain zero-width connections along the window's sides; they enclose
/// no area and vanish in a union. Intersection points are measurements (floating point).
pub fn clip_to_box(points: &[Point], window: &Aabb) -> Vec<Point> {
    let mut polygon = points.to_vec();
    let sides: [(usize, f64, bool); 4] = [
        (0, window.min.x, true),
        (0, window.max.x, false),
        (1, window.min.y, true),
        (1, window.max.y, false),
    ];
    for (axis, limit, keep_above) in sides {
        if polygon.is_empty() {
            break;
        }
        let inside = |p: &Point| {
            if keep_above {
                p[axis] >= limit
            } else {
                p[axis] <= limit
            }
        };
        let mut clipped = Vec::with_capacity(polygon.len() + 4);
        for i in 0..polygon.len() {
            let current = polygon[i];
            let next = polygon[(i + 1) % polygon.len()];
            let (current_in, next_in) = (inside(&current), inside(&next));
            if current_in {
                clipped.push(current);
            }
            if current_in != next_in {
                let t = (limit - current[axis]) / (next[axis] - current[axis]);
                let mut crossing = current + (next - current) * t;
                crossing[axis] = limit;
                let other = 1 - axis;
                let (low, high) = if current[other] <= next[other] {
                    (current[other], next[other])
                } else {
                    (next[other], current[other])
                };
                crossing[other] = crossing[other].max(low).min(high);
                clipped.push(crossing);
            }
        }
        polygon = clipped;
    }
    polygon
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;

    #[test]
    fn consecutive_duplicates_and_the_closing_vertex_are_dropped() {
        let points = [
            p(0.0, 0.0),
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 1.0),
            p(1.0, 1.0),
            p(0.0, 0.0),
        ];
        let (kept, indices) = without_consecutive_duplicates(&points);
        assert_eq!(kept, vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)]);
        assert_eq!(indices, vec![0, 2, 3]);
        assert_eq!(
            without_consecutive_duplicates(&[p(1.0, 1.0); 4]).0,
            vec![p(1.0, 1.0)]
        );
    }

    #[test]
    fn orientation_and_convexity_are_exact_for_collinear_vertices() {
        let square_with_collinear_vertex = [p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0), p(2.0, 2.0), p(0.0, 2.0)];
        assert!(is_counter_clockwise(&square_with_collinear_vertex));
        assert!(is_convex_counter_clockwise(&square_with_collinear_vertex));
        let mut clockwise = square_with_collinear_vertex.to_vec();
        clockwise.reverse();
        assert!(!is_counter_clockwise(&clockwise));
        let l_shape = [
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.0),
            p(0.0, 2.0),
        ];
        assert!(!is_convex_counter_clockwise(&l_shape));
        assert!(all_collinear(&[p(0.0, 0.0), p(1.0, 1.0), p(3.0, 3.0)]));
        assert!(!all_collinear(&l_shape));
    }

    #[test]
    fn a_pentagram_turns_twice_and_is_not_convex() {
        let star: Vec<Point> = (0..5)
            .map(|i| {
                let angle = std::f64::consts::FRAC_PI_2 + i as f64 * 4.0 * std::f64::consts::PI / 5.0;
                p(angle.cos(), angle.sin())
            })
            .collect();
        assert!(!is_convex_counter_clockwise(&star));
    }

    #[test]
    fn clipping_keeps_the_part_inside_the_window() {
        let window = Aabb {
            min: p(0.0, 0.0),
            max: p(2.0, 2.0),
        };
        let clipped = clip_to_box(&[p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)], &window);
        assert!((twice_signed_area(&clipped) - 2.0).abs() < 1e-12);
        assert!(clip_to_box(&[p(5.0, 5.0), p(6.0, 5.0), p(6.0, 6.0)], &window).is_empty());
    }
}
