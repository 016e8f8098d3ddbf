//! A closed boundary ring of a configuration-space obstacle.
//!
//! Convention: the obstacle's interior lies to the **left** of every directed edge. Outer boundaries
//! are therefore counter-clockwise and boundaries of holes (enclosed free pockets) clockwise. With
//! that single convention every local test (convex corner, "does this direction enter the
//! obstacle?") is the same for outer rings and holes.

use super::predicates::{orient, Orientation};
use super::Point;

/// An axis-parallel ray from a query point, for winding numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ray {
    PositiveX,
    NegativeX,
    PositiveY,
    NegativeY,
}

impl Ray {
    pub const ALL: [Ray; 4] = [Ray::PositiveX, Ray::NegativeX, Ray::PositiveY, Ray::NegativeY];
}

/// A closed polygonal ring with the obstacle interior on its left. The closing edge from the last
/// point to the first is implicit.
#[derive(Debug, Clone, PartialEq)]
pub struct Ring {
    points: Vec<Point>,
}

/// Twice the signed area (shoelace); positive for counter-clockwise rings.
pub fn twice_signed_area(points: &[Point]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let a = points[i];
            let b = points[(i + 1) % n];
            a.x * b.y - b.x * a.y
        })
        .sum()
}

impl Ring {
    /// Ring of an outer boundary (obstacle on the inside): reoriented counter-clockwise.
    pub fn outer(mut points: Vec<Point>) -> Self {
        if twice_signed_area(&points) < 0.0 {
            points.reverse();
        }
        Self { points }
    }

    /// Ring of a hole (free pocket enclosed by an obstacle): reoriented clockwise.
    pub fn hole(mut points: Vec<Point>) -> Self {
        if twice_signed_area(&points) > 0.0 {
            points.reverse();
        }
        Self { points }
    }

    /// Ring of points that already follow the convention (interior on the left of every edge),
    /// taken as given. For callers that know the orientation exactly, e.g. from a polygon engine.
    pub fn with_interior_on_left(points: Vec<Point>) -> Self {
        Self { points }
    }

    /// The outer ring of the axis-aligned rectangle [x0, x1] × [y0, y1] (metres).
    pub fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self::outer(vec![
            Point::new(x0, y0),
            Point::new(x1, y0),
            Point::new(x1, y1),
            Point::new(x0, y1),
        ])
    }

    pub fn points(&self) -> &[Point] {
        &self.points
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    pub fn point(&self, index: usize) -> Point {
        self.points[index]
    }

    pub fn previous(&self, index: usize) -> Point {
        self.points[(index + self.points.len() - 1) % self.points.len()]
    }

    pub fn next(&self, index: usize) -> Point {
        self.points[(index + 1) % self.points.len()]
    }

    /// Directed edges (a, b) with the interior on the left.
    pub fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.points.len();
        (0..n).map(move |i| (self.points[i], self.points[(i + 1) % n]))
    }

    /// Is the corner at `index` convex as seen from the free side (the obstacle bulges out there)?
    /// Only convex corners can lie on shortest paths.
    pub fn is_convex_corner(&self, index: usize) -> bool {
        orient(self.previous(index), self.point(index), self.next(index)) == Orientation::CounterClockwise
    }

    /// Does the ray from the corner at `index` towards `target` start into the obstacle's interior?
    /// Rays along either boundary edge are on the boundary and do not count. Exact.
    pub fn direction_enters_interior(&self, index: usize, target: Point) -> bool {
        let before = self.previous(index);
        let corner = self.point(index);
        let after = self.next(index);
        // Interior is left of corner→after and left of before→corner (= right of corner→before).
        let left_of_outgoing = orient(corner, after, target) == Orientation::CounterClockwise;
        let right_of_incoming_reversed = orient(corner, before, target) == Orientation::Clockwise;
        match orient(before, corner, after) {
            Orientation::CounterClockwise => left_of_outgoing && right_of_incoming_reversed,
            Orientation::Clockwise => left_of_outgoing || right_of_incoming_reversed,
            // Straight corner: the interior is the open half-plane left of the boundary line. A
            // doubled-back spike (after on the ray towards before) has an empty interior.
            Orientation::Collinear => {
                let doubled_back = (after - corner).dot(&(before - corner)) > 0.0;
                !doubled_back && left_of_outgoing
            }
        }
    }

    /// Contribution of this ring to the winding number of `point`, or `None` when the point lies
    /// on the ring. Exact (orientation tests only).
    pub fn winding_number(&self, point: Point) -> Option<i32> {
        let mut winding = 0;
        for index in 0..self.points.len() {
            winding += self.edge_winding(index, point, Ray::PositiveX)?;
        }
        Some(winding)
    }

    /// Contribution of the edge from corner `index` to the next corner to the winding number of
    /// `point`, counting signed crossings of the axis-parallel `ray` from `point`, or `None` when
    /// the point lies on that edge. Non-zero only for edges that cross the ray; summed over a ring
    /// it gives the same winding number for every ray. Exact (orientation tests only).
    pub fn edge_winding(&self, index: usize, point: Point, ray: Ray) -> Option<i32> {
        let a = self.point(index);
        let b = self.next(index);
        let side = orient(a, b, point);
        if side == Orientation::Collinear && super::predicates::on_closed_segment(a, b, point) {
            return None;
        }
        // Half-open rule across the ray's line: an edge counts when it goes from at-or-below
        // (left-of) to above (right-of) the point's coordinate, or back.
        let (start, end, at) = match ray {
            Ray::PositiveX | Ray::NegativeX => (a.y, b.y, point.y),
            Ray::PositiveY | Ray::NegativeY => (a.x, b.x, point.x),
        };
        let rising = start <= at && end > at;
        let falling = start > at && end <= at;
        let left = side == Orientation::CounterClockwise;
        let right = side == Orientation::Clockwise;
        let contribution = match ray {
            Ray::PositiveX => i32::from(rising && left) - i32::from(falling && right),
            Ray::NegativeX => i32::from(falling && left) - i32::from(rising && right),
            Ray::PositiveY => i32::from(falling && left) - i32::from(rising && right),
            Ray::NegativeY => i32::from(rising && left) - i32::from(falling && right),
        };
        Some(contribution)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;

    fn unit_square_clockwise() -> Vec<Point> {
        vec![p(0.0, 0.0), p(0.0, 1.0), p(1.0, 1.0), p(1.0, 0.0)]
    }

    #[test]
    fn outer_rings_are_counter_clockwise_and_holes_clockwise() {
        assert!(twice_signed_area(Ring::outer(unit_square_clockwise()).points()) > 0.0);
        assert!(twice_signed_area(Ring::hole(unit_square_clockwise()).points()) < 0.0);
    }

    #[test]
    fn square_corners_are_convex_and_l_shape_has_one_reflex_corner() {
        let square = Ring::outer(unit_square_clockwise());
        assert!((0..4).all(|i| square.is_convex_corner(i)));
        let l_shape = Ring::outer(vec![
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.0),
            p(0.0, 2.0),
        ]);
        let reflex: Vec<usize> = (0..6).filter(|&i| !l_shape.is_convex_corner(i)).collect();
        assert_eq!(reflex, vec![3]);
    }

    #[test]
    fn entering_directions_at_convex_reflex_and_straight_corners() {
        let square = Ring::outer(vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)]);
        assert!(square.direction_enters_interior(0, p(0.5, 0.5)));
        assert!(
            !square.direction_enters_interior(0, p(2.0, 0.0)),
            "along an edge is boundary"
        );
        assert!(!square.direction_enters_interior(0, p(-1.0, -1.0)));
        assert!(!square.direction_enters_interior(0, p(-1.0, 0.5)));

        let l_shape = Ring::outer(vec![
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.0),
            p(0.0, 2.0),
        ]);
        assert!(
            !l_shape.direction_enters_interior(3, p(2.0, 2.0)),
            "reflex corner, free quadrant"
        );
        assert!(l_shape.direction_enters_interior(3, p(0.0, 0.0)));
        assert!(l_shape.direction_enters_interior(3, p(2.0, 0.5)));
        assert!(
            !l_shape.direction_enters_interior(3, p(3.0, 1.0)),
            "along the edge"
        );

        let with_straight_corner = Ring::outer(vec![p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0), p(2.0, 1.0)]);
        assert!(with_straight_corner.direction_enters_interior(1, p(1.0, 0.5)));
        assert!(!with_straight_corner.direction_enters_interior(1, p(1.0, -0.5)));
    }

    #[test]
    fn winding_number_inside_outside_and_on_boundary() {
        let square = Ring::outer(unit_square_clockwise());
        assert_eq!(square.winding_number(p(0.5, 0.5)), Some(1));
        assert_eq!(square.winding_number(p(1.5, 0.5)), Some(0));
        assert_eq!(square.winding_number(p(1.0, 0.5)), None);
        assert_eq!(square.winding_number(p(0.0, 0.0)), None);
        let hole = Ring::hole(unit_square_clockwise());
        assert_eq!(hole.winding_number(p(0.5, 0.5)), Some(-1));
    }

    #[test]
    fn every_ray_direction_gives_the_same_winding_number() {
        // A spiral-like ring with collinear and axis-parallel edges, probed on a lattice that hits
        // vertices and edges exactly.
        let ring = Ring::outer(vec![
            p(0.0, 0.0),
            p(4.0, 0.0),
            p(4.0, 4.0),
            p(1.0, 4.0),
            p(1.0, 2.0),
            p(2.0, 2.0),
            p(2.0, 3.0),
            p(3.0, 3.0),
            p(3.0, 1.0),
            p(0.0, 1.0),
        ]);
        for i in -2..=18 {
            for j in -2..=18 {
                let point = p(f64::from(i) * 0.25, f64::from(j) * 0.25);
                let expected = ring.winding_number(point);
                for ray in Ray::ALL {
                    let winding: Option<i32> =
                        (0..ring.len()).map(|k| ring.edge_winding(k, point, ray)).sum();
                    assert_eq!(winding, expected, "{point:?} {ray:?}");
                }
            }
        }
    }
}
