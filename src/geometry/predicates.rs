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
    if !boxes_overlap(a, b, c, d) || orient_sign(a, b, c) * orient_sign(a, b, d) >= 0 {
        return false;
    }
    orient_sign(c, d, a) * orient_sign(c, d, b) < 0
}

/// Do the closed axis-parallel boxes of the segments [a, b] and [c, d] overlap? Exact (only
/// comparisons); segments whose boxes are apart share no point, which settles most pairs a
/// query meets before any orientation is computed.
fn boxes_overlap(a: Point, b: Point, c: Point, d: Point) -> bool {
    a.x.max(b.x) >= c.x.min(d.x)
        && c.x.max(d.x) >= a.x.min(b.x)
        && a.y.max(b.y) >= c.y.min(d.y)
        && c.y.max(d.y) >= a.y.min(b.y)
}

/// Do the closed segments [a, b] and [c, d] share at least one point? Exact.
pub fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    if !boxes_overlap(a, b, c, d) {
        return false;
    }
    // c and d strictly on one side of the line through a and b (or a and b of the line through
    // c and d): no common point.
    let (o1, o2) = (orient_sign(a, b, c), orient_sign(a, b, d));
    if o1 * o2 > 0 {
        return false;
    }
    let (o3, o4) = (orient_sign(c, d, a), orient_sign(c, d, b));
    if o3 * o4 > 0 {
        return false;
    }
    if o1 * o2 < 0 && o3 * o4 < 0 {
        return true;
    }
    // An end on the other segment's line: they meet exactly when it lies on that segment (for
    // collinear segments also when either holds an end of the other).
    (o1 == 0 && on_closed_segment(a, b, c))
        || (o2 == 0 && on_closed_segment(a, b, d))
        || (o3 == 0 && on_closed_segment(c, d, a))
        || (o4 == 0 && on_closed_segment(c, d, b))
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

    /// The definitions, without the early exits: a proper crossing, or an end of one segment on
    /// the other.
    fn intersect_by_definition(a: Point, b: Point, c: Point, d: Point) -> bool {
        cross_by_definition(a, b, c, d)
            || on_closed_segment(a, b, c)
            || on_closed_segment(a, b, d)
            || on_closed_segment(c, d, a)
            || on_closed_segment(c, d, b)
    }

    fn cross_by_definition(a: Point, b: Point, c: Point, d: Point) -> bool {
        orient_sign(a, b, c) * orient_sign(a, b, d) < 0 && orient_sign(c, d, a) * orient_sign(c, d, b) < 0
    }

    proptest::proptest! {
        /// Points on a coarse grid, so that shared ends, collinear overlaps, touching ends,
        /// zero-length segments and axis-parallel boxes that just touch are common.
        #[test]
        fn the_early_exits_answer_as_the_definitions(
            coordinates in proptest::collection::vec(-3i32..=3, 8),
            scale in proptest::sample::select(vec![1.0, 0.1, 1e-9, 3.7e5]),
        ) {
            let point = |i: usize| p(coordinates[2 * i] as f64 * scale, coordinates[2 * i + 1] as f64 * scale);
            let (a, b, c, d) = (point(0), point(1), point(2), point(3));
            for (a, b, c, d) in [(a, b, c, d), (c, d, a, b), (b, a, d, c)] {
                proptest::prop_assert_eq!(segments_intersect(a, b, c, d), intersect_by_definition(a, b, c, d));
                proptest::prop_assert_eq!(segments_cross_properly(a, b, c, d), cross_by_definition(a, b, c, d));
            }
        }
    }

    #[test]
    fn betweenness_on_vertical_segments() {
        assert!(on_open_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 2.0)));
        assert!(!on_open_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 4.0)));
        assert!(on_closed_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 4.0)));
        assert!(!on_open_segment(p(1.0, 0.0), p(1.0, 4.0), p(1.0, 5.0)));
    }
}
