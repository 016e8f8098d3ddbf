//! Exact geometric predicates.
//!
//! [`orient`] is Shewchuk's adaptive-precision orientation test: its sign is exact for any finite
//! `f64` input, so collinear, touching and pass-through-a-vertex configurations are decided
//! correctly rather than by a tolerance.

use super::Point;

/// Turn direction of the triple (a, b, c).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// c lies to the left of the directed line a→b.
    CounterClockwise,
    /// c lies to the right of a→b.
    Clockwise,
    /// a, b and c are collinear (or two of them coincide).
    Collinear,
}

fn coord(p: Point) -> robust::Coord<f64> {
    robust::Coord { x: p.x, y: p.y }
}

/// Exact orientation of (a, b, c).
pub fn orient(a: Point, b: Point, c: Point) -> Orientation {
    let determinant = robust::orient2d(coord(a), coord(b), coord(c));
    if determinant > 0.0 {
        Orientation::CounterClockwise
    } else if determinant < 0.0 {
        Orientation::Clockwise
    } else {
        Orientation::Collinear
    }
}

/// Sign of the exact orientation of (a, b, c): +1 left turn, −1 right turn, 0 collinear.
pub fn orient_sign(a: Point, b: Point, c: Point) -> i8 {
    match orient(a, b, c) {
        Orientation::CounterClockwise => 1,
        Orientation::Clockwise => -1,
        Orientation::Collinear => 0,
    }
}

/// For a point `v` already known to be collinear with `p` and `q` (p ≠ q): is it strictly between
/// them? Exact: compares coordinates along the axis on which p and q differ.
pub fn strictly_between_collinear(p: Point, q: Point, v: Point) -> bool {
    if p.x != q.x {
        (p.x < v.x && v.x < q.x) || (q.x < v.x && v.x < p.x)
    } else {
        (p.y < v.y && v.y < q.y) || (q.y < v.y && v.y < p.y)
    }
}

/// Is `v` on the open segment (p, q), endpoints excluded? Exact.
pub fn on_open_segment(p: Point, q: Point, v: Point) -> bool {
    orient(p, q, v) == Orientation::Collinear && strictly_between_collinear(p, q, v)
}

/// Is `v` on the closed segment [p, q]? Exact.
pub fn on_closed_segment(p: Point, q: Point, v: Point) -> bool {
    v == p || v == q || on_open_segment(p, q, v)
}

/// Do the segments (a, b) and (c, d) cross at a single point interior to both? Touching at an
/// endpoint and collinear overlap are not proper crossings. Exact.
pub fn segments_cross_properly(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o1 = orient_sign(a, b, c);
    let o2 = orient_sign(a, b, d);
    let o3 = orient_sign(c, d, a);
    let o4 = orient_sign(c, d, b);
    o1 * o2 < 0 && o3 * o4 < 0
}

/// Do the closed segments [a, b] and [c, d] share at least one point? Exact.
pub fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    if segments_cross_properly(a, b, c, d) {
        return true;
    }
    on_closed_segment(a, b, c)
        || on_closed_segment(a, b, d)
        || on_closed_segment(c, d, a)
        || on_closed_segment(c, d, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;

    #[test]
    fn orientation_signs() {
        assert_eq!(
            orient(p(0.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)),
            Orientation::CounterClockwise
        );
        assert_eq!(
            orient(p(0.0, 0.0), p(1.0, 0.0), p(0.0, -1.0)),
            Orientation::Clockwise
        );
        assert_eq!(
            orient(p(0.0, 0.0), p(1.0, 1.0), p(3.0, 3.0)),
            Orientation::Collinear
        );
    }

    #[test]
    fn orientation_is_exact_where_naive_arithmetic_fails() {
        // Nearly collinear points whose naive cross product rounds to the wrong sign or to zero.
        let a = p(0.5, 0.5);
        let b = p(12.0, 12.0);
        let c = p(24.0, 24.0);
        assert_eq!(orient(a, b, c), Orientation::Collinear);
        let nudged = p(0.5 + f64::EPSILON, 0.5);
        assert_eq!(orient(nudged, b, c), Orientation::Clockwise);
    }

    #[test]
    fn proper_crossing_excludes_touching_and_collinear() {
        assert!(segments_cross_properly(
            p(0.0, 0.0),
            p(2.0, 2.0),
            p(0.0, 2.0),
            p(2.0, 0.0)
        ));
        // T-junction: c lies on (a, b).
        assert!(!segments_cross_properly(
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 1.0)
        ));
        assert!(segments_intersect(
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 1.0)
        ));
        // Shared endpoint.
        assert!(!segments_cross_properly(
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 0.0),
            p(1.0, 1.0)
        ));
        // Collinear overlap.
        assert!(!segments_cross_properly(
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(1.0, 0.0),
            p(3.0, 0.0)
        ));
        assert!(segments_intersect(
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(1.0, 0.0),
            p(3.0, 0.0)
        ));
        // Collinear, disjoint.
        assert!(!segments_intersect(
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(2.0, 0.0),
            p(3.0, 0.0)
        ));
    }

    #[test]
    fn betweenness_on_vertical_segments() {
        assert!(on_open_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 2.0)));
        assert!(!on_open_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 4.0)));
        assert!(on_closed_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 4.0)));
        assert!(!on_open_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 5.0)));
    }
}
