//! The vertices of the visibility graph: the distinct convex corners of the configuration space,
//! each with the obstacle wedges that meet there, and the tangency test that prunes edges.

use std::cmp::Ordering;

use crate::geometry::predicates::orient_sign;
use crate::geometry::{ConfigurationSpace, Point};

/// Distinct convex corners (inside the bounds) in lexicographic (x, y) order. A point where two
/// obstacles touch is one corner with two wedges.
#[derive(Debug, Clone, Default)]
pub(super) struct CornerSet {
    points: Vec<Point>,
    /// `wedges[wedge_start[i]..wedge_start[i + 1]]` are the (previous, next) ring neighbours of
    /// the obstacle corners at `points[i]`.
    wedge_start: Vec<usize>,
    wedges: Vec<[Point; 2]>,
}

/// Lexicographic order of points; `-0.0` and `0.0` compare equal, as in `==`.
pub(super) fn lexicographic(a: &Point, b: &Point) -> Ordering {
    (a.x + 0.0)
        .total_cmp(&(b.x + 0.0))
        .then_with(|| (a.y + 0.0).total_cmp(&(b.y + 0.0)))
}

impl CornerSet {
    /// The convex ring corners of `cspace` inside its bounds, plus the convex obstacle wedges at
    /// other points (where rings meet) given as (apex, [previous, next]).
    pub(super) fn new(cspace: &ConfigurationSpace, meeting_wedges: &[(Point, [Point; 2])]) -> Self {
        let rings = cspace.rings();
        let mut entries: Vec<(Point, [Point; 2])> = cspace
            .corners()
            .into_iter()
            .map(|corner| {
                let ring = &rings[corner.ring];
                (
                    corner.point,
                    [ring.previous(corner.index), ring.next(corner.index)],
                )
            })
            .chain(
                meeting_wedges
                    .iter()
                    .copied()
                    .filter(|&(apex, _)| cspace.in_bounds(apex)),
            )
            .filter(|(apex, _)| apex.x.is_finite() && apex.y.is_finite())
            .collect();
        let order = |a: &(Point, [Point; 2]), b: &(Point, [Point; 2])| {
            lexicographic(&a.0, &b.0)
                .then_with(|| lexicographic(&a.1[0], &b.1[0]))
                .then_with(|| lexicographic(&a.1[1], &b.1[1]))
        };
        entries.sort_by(order);
        entries.dedup_by(|a, b| order(a, b).is_eq());
        let mut set = Self::default();
        for (point, wedge) in entries {
            if set.points.last() != Some(&point) {
                set.points.push(point);
                set.wedge_start.push(set.wedges.len());
            }
            set.wedges.push(wedge);
        }
        set.wedge_start.push(set.wedges.len());
        set
    }

    pub(super) fn len(&self) -> usize {
        self.points.len()
    }

    pub(super) fn points(&self) -> &[Point] {
        &self.points
    }

    pub(super) fn point(&self, corner: usize) -> Point {
        self.points[corner]
    }

    /// Index of the corner at exactly `point`, if there is one.
    #[cfg(test)]
    pub(super) fn find(&self, point: Point) -> Option<usize> {
        self.points
            .binary_search_by(|probe| lexicographic(probe, &point))
            .ok()
    }

    /// The (previous, next) ring neighbours of the corner when exactly one obstacle corner lies
    /// there.
    pub(super) fn single_wedge(&self, corner: usize) -> Option<[Point; 2]> {
        let wedges = &self.wedges[self.wedge_start[corner]..self.wedge_start[corner + 1]];
        match wedges {
            [only] => Some(*only),
            _ => None,
        }
    }

    /// Is the line through the corner and `other` tangent to an obstacle at the corner: both ring
    /// neighbours of one of its wedges on the same closed side of the line? Only such lines can
    /// carry a shortest path that bends at, or ends on, the corner. Exact.
    pub(super) fn is_tangent(&self, corner: usize, other: Point) -> bool {
        let apex = self.points[corner];
        if other == apex {
            return true;
        }
        self.wedges[self.wedge_start[corner]..self.wedge_start[corner + 1]]
            .iter()
            .any(|&[previous, next]| orient_sign(apex, other, previous) * orient_sign(apex, other, next) >= 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::Ring;
    use crate::scenario::Bounds;

    impl CornerSet {
        fn new_for_test(cspace: &ConfigurationSpace) -> Self {
            Self::new(cspace, &[])
        }
    }

    fn space(rings: Vec<Ring>) -> ConfigurationSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(10.0, 10.0),
        };
        ConfigurationSpace::from_rings(bounds, 0.0, rings)
    }

    #[test]
    fn corners_are_sorted_and_touching_corners_merged() {
        let corners = CornerSet::new_for_test(&space(vec![
            Ring::rectangle(1.0, 1.0, 2.0, 2.0),
            Ring::rectangle(2.0, 2.0, 3.0, 3.0),
        ]));
        assert_eq!(corners.len(), 7);
        let shared = corners.find(p(2.0, 2.0)).unwrap();
        assert_eq!(corners.wedge_start[shared + 1] - corners.wedge_start[shared], 2);
        assert!(corners
            .points()
            .windows(2)
            .all(|w| lexicographic(&w[0], &w[1]).is_lt()));
        assert_eq!(corners.find(p(5.0, 5.0)), None);
    }

    #[test]
    fn tangency_at_a_square_corner() {
        let corners = CornerSet::new_for_test(&space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]));
        let corner = corners.find(p(4.0, 4.0)).unwrap();
        assert!(
            corners.is_tangent(corner, p(1.0, 5.0)),
            "grazing towards the north-west"
        );
        assert!(
            corners.is_tangent(corner, p(5.0, 1.0)),
            "grazing towards the south-east"
        );
        assert!(corners.is_tangent(corner, p(4.0, 0.0)), "along the extended edge");
        assert!(corners.is_tangent(corner, p(6.0, 4.0)), "along the edge itself");
        assert!(
            !corners.is_tangent(corner, p(1.0, 1.0)),
            "straight away from the obstacle"
        );
        assert!(!corners.is_tangent(corner, p(1.0, 2.0)));
    }
}
