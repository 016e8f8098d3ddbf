//! The configuration space of a disc robot: obstacles inflated by the robot's radius (plus any
//! safety distance), merged where they overlap, inside bounds shrunk by the radius.
//!
//! A point robot at the disc's centre is collision-free exactly where it is outside the interior
//! of every ring. Boundaries count as free: shortest paths touch obstacle corners, and the
//! inflation is conservative, so touching the inflated boundary keeps the true clearance.

use std::ops::ControlFlow;

use super::pinch;
use super::polygon::Aabb;
use super::predicates::{
    on_closed_segment, on_open_segment, orient, segments_cross_properly, segments_intersect, Orientation,
};
use super::ring::Ring;
use super::segment_grid::EdgeGrid;
use super::{distance, Point};

pub use super::build::ARC_SEGMENTS;

/// A convex corner of a configuration-space obstacle: a candidate vertex of shortest paths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    pub point: Point,
    /// Index of the ring in [`ConfigurationSpace::rings`].
    pub ring: usize,
    /// Index of the corner within its ring.
    pub index: usize,
}

/// Obstacles of the configuration space and the region robots' centres may occupy.
///
/// Queries go through a uniform grid over the ring edges ([`EdgeGrid`]) that only preselects
/// candidate edges; every decision is made by the exact predicates, with the same result as the
/// `*_by_scan` reference methods that test every edge.
#[derive(Debug, Clone)]
pub struct ConfigurationSpace {
    inflation: f64,
    bounds: Aabb,
    rings: Vec<Ring>,
    index: Option<EdgeGrid>,
}

impl ConfigurationSpace {
    /// A configuration space from rings that already have pairwise disjoint interiors and follow
    /// the interior-on-the-left convention of [`Ring`]. `bounds` is the region allowed to the
    /// robot's centre (already shrunk by the inflation).
    pub fn from_rings(bounds: impl Into<Aabb>, inflation: f64, rings: Vec<Ring>) -> Self {
        let bounds = bounds.into();
        let index = EdgeGrid::new(&rings);
        Self {
            inflation,
            bounds,
            rings,
            index,
        }
    }

    /// Distance by which the obstacles were grown, metres.
    pub fn inflation(&self) -> f64 {
        self.inflation
    }

    /// Region the robot's centre must stay in.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    pub fn rings(&self) -> &[Ring] {
        &self.rings
    }

    /// Is `point` inside the closed bounds?
    pub fn in_bounds(&self, point: Point) -> bool {
        point.x >= self.bounds.min.x
            && point.x <= self.bounds.max.x
            && point.y >= self.bounds.min.y
            && point.y <= self.bounds.max.y
    }

    /// The spatial index, when one could be built, and only if it can answer about [p, q].
    fn index_for(&self, p: Point, q: Point) -> Option<&EdgeGrid> {
        self.index.as_ref().filter(|index| index.serves(p, q))
    }

    /// Is `point` in the closed free space: inside the bounds and not in any obstacle's interior?
    pub fn point_is_free(&self, point: Point) -> bool {
        if !self.in_bounds(point) {
            return false;
        }
        let Some(index) = self.index_for(point, point) else {
            return self.point_is_free_by_scan(point);
        };
        let ray = index.shortest_ray(point);
        let mut winding = 0;
        for edge in index.on_ray(point, ray) {
            match self.rings[edge.ring as usize].edge_winding(edge.edge as usize, point, ray) {
                None => return true,
                Some(w) => winding += w,
            }
        }
        winding == 0
    }

    /// [`Self::point_is_free`] by testing every ring: the reference for tests and benchmarks.
    pub fn point_is_free_by_scan(&self, point: Point) -> bool {
        if !self.in_bounds(point) {
            return false;
        }
        let mut winding = 0;
        for ring in &self.rings {
            match ring.winding_number(point) {
                None => return true,
                Some(w) => winding += w,
            }
        }
        winding == 0
    }

    /// Does the closed segment [p, q] stay in free space? Both endpoints must already be free
    /// (see [`Self::point_is_free`]); the bounds are convex, so the segment then stays inside them.
    /// Grazing a corner, sliding along an edge and starting on the boundary are free; any open
    /// piece of the segment inside an obstacle is not. Exact.
    pub fn segment_is_free(&self, p: Point, q: Point) -> bool {
        if p == q {
            return true;
        }
        let Some(index) = self.index_for(p, q) else {
            return self.segment_is_free_by_scan(p, q);
        };
        index
            .visit_near_segment(p, q, 0.0, |edge| {
                if edge_blocks_segment(&self.rings[edge.ring as usize], edge.edge as usize, p, q)
                    && !self.blocked_only_at_a_pinch(edge.ring as usize, edge.edge as usize, p, q)
                {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .is_continue()
    }

    /// Is the step from the free point `p` to `q` free: the segment [p, q] and its end `q`
    /// ([`Self::segment_is_free`] and [`Self::point_is_free`] of `q`)? When the segment touches
    /// obstacle edges at most at `p` and leaves none of them into an interior, (p, q] lies in one
    /// free face, and when `q` is on an edge it is on the boundary, which is free: then no ray
    /// needs casting (the common cases: short steps into open floor, also from a point on a
    /// boundary, and steps along a boundary). `p` must be free. Exact.
    pub fn step_is_free(&self, p: Point, q: Point) -> bool {
        if !self.in_bounds(q) {
            return false;
        }
        let Some(index) = self.index_for(p, q) else {
            return self.segment_is_free_by_scan(p, q) && self.point_is_free_by_scan(q);
        };
        let (mut touched, mut ends_on_boundary) = (false, false);
        let blocked = index
            .visit_near_segment(p, q, 0.0, |edge| {
                let ring = &self.rings[edge.ring as usize];
                let (a, b) = (ring.point(edge.edge as usize), ring.next(edge.edge as usize));
                if !segments_intersect(p, q, a, b) {
                    return ControlFlow::Continue(());
                }
                let only_at_p = on_closed_segment(a, b, p) && orient(a, b, q) != Orientation::Collinear;
                touched |= !only_at_p;
                ends_on_boundary |= on_closed_segment(a, b, q);
                if edge_blocks_segment(ring, edge.edge as usize, p, q)
                    && !self.blocked_only_at_a_pinch(edge.ring as usize, edge.edge as usize, p, q)
                {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .is_break();
        !blocked && (!touched || ends_on_boundary || self.point_is_free(q))
    }

    /// When one ring's edge or corner calls [p, q] blocked without a proper crossing, is the
    /// contact point a pinch where rings meet (or one ring meets itself) and where, taking all of them into account,
    /// the segment's directions in fact stay in free space?
    fn blocked_only_at_a_pinch(&self, ring_index: usize, edge: usize, p: Point, q: Point) -> bool {
        let ring = &self.rings[ring_index];
        let a = ring.point(edge);
        let b = ring.next(edge);
        if segments_cross_properly(p, q, a, b) {
            return false;
        }
        let (point, targets): (Point, Vec<Point>) = if a == p || on_open_segment(a, b, p) {
            (p, vec![q])
        } else if a == q || on_open_segment(a, b, q) {
            (q, vec![p])
        } else {
            (a, vec![p, q])
        };
        let contacts = self.contacts_at(point);
        if contacts.len() <= 1 {
            return false;
        }
        let base_winding = self.winding_excluding(point, &contacts);
        targets.into_iter().all(|target| {
            pinch::direction_enters_material(&self.rings, &contacts, base_winding, point, target)
                == Some(false)
        })
    }

    /// Every ring passing through `point`, with how it does.
    fn contacts_at(&self, point: Point) -> Vec<(usize, pinch::Contact)> {
        let mut contacts = Vec::new();
        let mut record = |ring: usize, edge: usize| {
            if let Some(contact) = pinch::contact(&self.rings[ring], edge, point) {
                if !contacts.contains(&(ring, contact)) {
                    contacts.push((ring, contact));
                }
            }
        };
        match self.index_for(point, point) {
            Some(index) => {
                let _ = index.visit_near_segment(point, point, 0.0, |edge| {
                    record(edge.ring as usize, edge.edge as usize);
                    ControlFlow::Continue(())
                });
            }
            None => {
                for (ring, edges) in self.rings.iter().enumerate() {
                    for edge in 0..edges.len() {
                        record(ring, edge);
                    }
                }
            }
        }
        contacts
    }

    /// Winding number at `point` of the rings that do not pass through it.
    fn winding_excluding(&self, point: Point, contacts: &[(usize, pinch::Contact)]) -> i32 {
        let passes = |ring: usize| contacts.iter().any(|&(other, _)| other == ring);
        self.rings
            .iter()
            .enumerate()
            .filter(|&(ring, _)| !passes(ring))
            .map(|(_, ring)| ring.winding_number(point).unwrap_or(0))
            .sum()
    }

    /// [`Self::segment_is_free`] by testing every edge: the reference for tests and benchmarks.
    pub fn segment_is_free_by_scan(&self, p: Point, q: Point) -> bool {
        if p == q {
            return true;
        }
        self.rings.iter().enumerate().all(|(ring_index, ring)| {
            (0..ring.len()).all(|edge| {
                !edge_blocks_segment(ring, edge, p, q) || self.blocked_only_at_a_pinch(ring_index, edge, p, q)
            })
        })
    }

    /// Smallest distance from the segment [p, q] to any obstacle boundary, metres (0 when it
    /// touches one); `None` when there are no obstacles.
    pub fn clearance(&self, p: Point, q: Point) -> Option<f64> {
        self.clearance_below(p, q, f64::INFINITY)
    }

    /// [`Self::clearance`] when it is below `limit` metres, else `None` (or a value ≥ `limit`):
    /// the smallest clearance of a polyline needs each segment's only where it beats the
    /// segments before, and the search around a segment stops growing at `limit`.
    pub fn clearance_below(&self, p: Point, q: Point, limit: f64) -> Option<f64> {
        let Some(index) = self.index_for(p, q) else {
            return self.clearance_by_scan(p, q);
        };
        let mut reach = index.cell_size().min(limit);
        loop {
            if index.reach_covers_everything(p, q, reach) {
                return self.clearance_by_scan(p, q);
            }
            let mut best = f64::INFINITY;
            let _ = index.visit_near_segment(p, q, reach, |edge| {
                let ring = &self.rings[edge.ring as usize];
                let a = ring.point(edge.edge as usize);
                let b = ring.next(edge.edge as usize);
                best = best.min(segment_distance(p, q, a, b));
                if best == 0.0 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
            if best <= reach {
                return Some(best);
            }
            if reach >= limit {
                return None;
            }
            reach = if best.is_finite() { best } else { reach * 4.0 }.min(limit);
        }
    }

    /// Smallest distance from `point` to any obstacle boundary, metres; `None` without obstacles.
    pub fn clearance_from_point(&self, point: Point) -> Option<f64> {
        self.clearance(point, point)
    }

    /// [`Self::clearance`] by measuring every edge: the reference for tests and benchmarks.
    pub fn clearance_by_scan(&self, p: Point, q: Point) -> Option<f64> {
        self.rings
            .iter()
            .flat_map(|ring| ring.edges())
            .map(|(a, b)| segment_distance(p, q, a, b))
            .min_by(f64::total_cmp)
    }

    /// Convex corners of all rings that lie inside the bounds.
    pub fn corners(&self) -> Vec<Corner> {
        let mut corners = Vec::new();
        for (ring_index, ring) in self.rings.iter().enumerate() {
            for index in 0..ring.len() {
                let point = ring.point(index);
                if ring.is_convex_corner(index) && self.in_bounds(point) {
                    corners.push(Corner {
                        point,
                        ring: ring_index,
                        index,
                    });
                }
            }
        }
        corners
    }
}

/// Does the ring make [p, q] (p ≠ q) enter its open interior at the edge from corner `index` to
/// the next corner, or at corner `index` itself? Every way of entering is caught at some edge or
/// corner, so the segment avoids the interior exactly when no index blocks it. Exact.
pub fn edge_blocks_segment(ring: &Ring, index: usize, p: Point, q: Point) -> bool {
    let a = ring.point(index);
    let b = ring.next(index);
    if segments_cross_properly(p, q, a, b) {
        return true;
    }
    // An endpoint of the segment on the open edge: the segment must not leave into the
    // interior, which is left of a→b.
    if on_open_segment(a, b, p) && orient(a, b, q) == Orientation::CounterClockwise {
        return true;
    }
    if on_open_segment(a, b, q) && orient(a, b, p) == Orientation::CounterClockwise {
        return true;
    }
    // A ring corner on the segment: neither direction along the segment may enter there.
    if a == p {
        ring.direction_enters_interior(index, q)
    } else if a == q {
        ring.direction_enters_interior(index, p)
    } else {
        on_open_segment(p, q, a)
            && (ring.direction_enters_interior(index, q) || ring.direction_enters_interior(index, p))
    }
}

/// Distance from point `v` to the segment [a, b], metres.
pub fn point_segment_distance(v: Point, a: Point, b: Point) -> f64 {
    distance(v, nearest_on_segment(v, a, b))
}

/// The point of the segment [a, b] nearest to `v`.
pub fn nearest_on_segment(v: Point, a: Point, b: Point) -> Point {
    let ab = b - a;
    let length_squared = ab.norm_squared();
    if length_squared == 0.0 {
        return a;
    }
    a + ab * ((v - a).dot(&ab) / length_squared).clamp(0.0, 1.0)
}

/// Distance between the segments [p, q] and [a, b], metres (0 when they intersect).
pub fn segment_distance(p: Point, q: Point, a: Point, b: Point) -> f64 {
    if segments_intersect(p, q, a, b) {
        return 0.0;
    }
    point_segment_distance(p, a, b)
        .min(point_segment_distance(q, a, b))
        .min(point_segment_distance(a, p, q))
        .min(point_segment_distance(b, p, q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;

    fn space(rings: Vec<Ring>) -> ConfigurationSpace {
        ConfigurationSpace::from_rings(
            Aabb {
                min: p(0.0, 0.0),
                max: p(10.0, 10.0),
            },
            0.0,
            rings,
        )
    }

    #[test]
    fn crossing_segment_is_blocked_and_passing_segment_is_free() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        assert!(!cspace.segment_is_free(p(1.0, 5.0), p(9.0, 5.0)));
        assert!(cspace.segment_is_free(p(1.0, 7.0), p(9.0, 7.0)));
    }

    #[test]
    fn grazing_a_corner_is_free_but_passing_through_two_opposite_corners_is_not() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        assert!(
            cspace.segment_is_free(p(2.0, 6.0), p(6.0, 2.0)),
            "touches only the corner (4,4)"
        );
        assert!(cspace.segment_is_free(p(3.0, 3.0), p(5.0, 3.0)));
        assert!(
            cspace.segment_is_free(p(2.0, 2.0), p(4.0, 4.0)),
            "ends at a corner from outside"
        );
        assert!(
            !cspace.segment_is_free(p(2.0, 2.0), p(8.0, 8.0)),
            "diagonal through the square"
        );
        assert!(
            !cspace.segment_is_free(p(4.0, 4.0), p(6.0, 6.0)),
            "corner to corner through the interior"
        );
        assert!(!cspace.segment_is_free(p(3.0, 7.0), p(7.0, 3.0)));
        assert!(!cspace.segment_is_free(p(2.0, 8.0), p(8.0, 2.0)));
        assert!(
            cspace.segment_is_free(p(3.0, 5.0), p(5.0, 3.0)),
            "grazes the corner (4,4)"
        );
        assert!(cspace.segment_is_free(p(3.0, 5.0), p(4.0, 4.0)));
        assert!(cspace.segment_is_free(p(2.0, 6.0), p(4.0, 4.0)));
        // Through corner (4,6) towards outside on both sides: only touches.
        assert!(cspace.segment_is_free(p(2.0, 4.0), p(6.0, 8.0)));
    }

    #[test]
    fn sliding_along_an_edge_is_free() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        assert!(cspace.segment_is_free(p(2.0, 4.0), p(8.0, 4.0)));
        assert!(cspace.segment_is_free(p(4.0, 4.0), p(6.0, 4.0)));
        assert!(cspace.segment_is_free(p(4.0, 1.0), p(4.0, 9.0)));
    }

    #[test]
    fn segments_starting_on_an_edge() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        assert!(
            cspace.segment_is_free(p(5.0, 4.0), p(5.0, 1.0)),
            "leaves to the free side"
        );
        assert!(
            !cspace.segment_is_free(p(5.0, 4.0), p(5.0, 9.0)),
            "enters the interior"
        );
        assert!(cspace.segment_is_free(p(5.0, 4.0), p(8.0, 4.0)), "along the edge");
    }

    #[test]
    fn reflex_corner_of_an_l_shaped_obstacle() {
        let l_shape = Ring::outer(vec![
            p(2.0, 2.0),
            p(6.0, 2.0),
            p(6.0, 4.0),
            p(4.0, 4.0),
            p(4.0, 6.0),
            p(2.0, 6.0),
        ]);
        let cspace = space(vec![l_shape]);
        assert!(
            cspace.segment_is_free(p(4.0, 4.0), p(8.0, 8.0)),
            "out of the notch"
        );
        assert!(
            !cspace.segment_is_free(p(4.0, 4.0), p(1.0, 1.0)),
            "into the material"
        );
        assert!(
            cspace.segment_is_free(p(3.0, 7.0), p(7.0, 3.0)),
            "corner (4,6), notch, corner (6,4)"
        );
        assert!(
            !cspace.segment_is_free(p(5.0, 5.0), p(1.0, 1.0)),
            "through the reflex corner into the material"
        );
        assert!(cspace.segment_is_free(p(5.0, 5.0), p(8.0, 5.0)));
    }

    #[test]
    fn holes_are_free_pockets() {
        let outer = Ring::outer(vec![p(1.0, 1.0), p(9.0, 1.0), p(9.0, 9.0), p(1.0, 9.0)]);
        let hole = Ring::hole(vec![p(3.0, 3.0), p(7.0, 3.0), p(7.0, 7.0), p(3.0, 7.0)]);
        let cspace = space(vec![outer, hole]);
        assert!(cspace.point_is_free(p(5.0, 5.0)));
        assert!(!cspace.point_is_free(p(2.0, 5.0)));
        assert!(cspace.point_is_free(p(0.5, 5.0)));
        assert!(cspace.segment_is_free(p(4.0, 4.0), p(6.0, 6.0)));
        assert!(!cspace.segment_is_free(p(5.0, 5.0), p(0.5, 5.0)));
        assert!(
            cspace.segment_is_free(p(3.0, 3.0), p(7.0, 3.0)),
            "along the hole's edge"
        );
    }

    #[test]
    fn corners_are_convex_and_inside_bounds() {
        let l_shape = Ring::outer(vec![
            p(2.0, 2.0),
            p(6.0, 2.0),
            p(6.0, 4.0),
            p(4.0, 4.0),
            p(4.0, 6.0),
            p(2.0, 6.0),
        ]);
        let sticking_out = Ring::rectangle(8.0, 8.0, 12.0, 9.0);
        let corners = space(vec![l_shape, sticking_out]).corners();
        let points: Vec<Point> = corners.iter().map(|c| c.point).collect();
        assert_eq!(points.len(), 5 + 2);
        assert!(!points.contains(&p(4.0, 4.0)));
        assert!(!points.contains(&p(12.0, 8.0)));
    }

    #[test]
    fn clearance_measures_distance_to_the_nearest_boundary() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let clearance = cspace.clearance(p(1.0, 7.0), p(9.0, 7.0)).unwrap();
        assert!((clearance - 1.0).abs() < 1e-12);
        assert_eq!(cspace.clearance(p(4.0, 1.0), p(4.0, 9.0)), Some(0.0));
        assert_eq!(space(vec![]).clearance(p(1.0, 1.0), p(2.0, 2.0)), None);
    }

    /// Deterministic pseudo-random numbers in [0, 1) (xorshift64*).
    struct Random(u64);

    impl Random {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }

        fn point_in(&mut self, bounds: Aabb) -> Point {
            p(
                bounds.min.x + self.next() * (bounds.max.x - bounds.min.x),
                bounds.min.y + self.next() * (bounds.max.y - bounds.min.y),
            )
        }
    }

    /// Query points that hit the special cases: ring corners, edge midpoints (exactly on the
    /// axis-parallel edges), points on the extension of edges, and random points.
    fn probe_points(cspace: &ConfigurationSpace, random: &mut Random, count: usize) -> Vec<Point> {
        let mut points = Vec::new();
        for ring in cspace.rings() {
            for (a, b) in ring.edges() {
                if random.next() < 0.2 {
                    points.extend([a, nalgebra::center(&a, &b), a + (b - a) * 2.0]);
                }
            }
        }
        points.extend((0..count).map(|_| random.point_in(cspace.bounds())));
        points
    }

    #[test]
    fn the_index_answers_exactly_like_the_scan() {
        let maps = [
            (
                std::sync::Arc::unwrap_or_clone(crate::sample_maps::paper_scenario().workspace),
                0.0,
            ),
            (
                std::sync::Arc::unwrap_or_clone(crate::sample_maps::paper_scenario().workspace),
                0.4,
            ),
            (crate::sample_maps::warehouse_workspace(6, 5), 0.0),
            (crate::sample_maps::warehouse_workspace(6, 5), 0.3),
        ];
        let mut random = Random(0x9e37_79b9_7f4a_7c15);
        for (workspace, inflation) in maps {
            let cspace = ConfigurationSpace::build(&workspace, inflation, 16).unwrap();
            assert!(cspace.index.is_some());
            let points = probe_points(&cspace, &mut random, 300);
            for &v in &points {
                assert_eq!(cspace.point_is_free(v), cspace.point_is_free_by_scan(v), "{v:?}");
                assert_eq!(
                    cspace.clearance_from_point(v),
                    cspace.clearance_by_scan(v, v),
                    "{v:?}"
                );
            }
            for _ in 0..3000 {
                let a = points[(random.next() * points.len() as f64) as usize];
                let b = points[(random.next() * points.len() as f64) as usize];
                assert_eq!(
                    cspace.segment_is_free(a, b),
                    cspace.segment_is_free_by_scan(a, b),
                    "{a:?} {b:?}"
                );
                let scanned = cspace.clearance_by_scan(a, b);
                assert_eq!(cspace.clearance(a, b), scanned, "{a:?} {b:?}");
                let limit = random.next() * 3.0;
                match (cspace.clearance_below(a, b, limit), scanned) {
                    (below, Some(exact)) if exact < limit => {
                        assert_eq!(below, Some(exact), "{a:?} {b:?} {limit}")
                    }
                    (Some(below), _) => assert!(below >= limit, "{a:?} {b:?} {limit}: {below}"),
                    (None, _) => {}
                }
                if cspace.point_is_free_by_scan(a) {
                    assert_eq!(
                        cspace.step_is_free(a, b),
                        cspace.segment_is_free_by_scan(a, b) && cspace.point_is_free_by_scan(b),
                        "{a:?} {b:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_step_is_free_only_when_its_segment_and_its_end_are() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        assert!(cspace.step_is_free(p(1.0, 1.0), p(2.0, 2.0)));
        assert!(!cspace.step_is_free(p(1.0, 5.0), p(5.0, 5.0)), "ends inside");
        assert!(!cspace.step_is_free(p(1.0, 5.0), p(9.0, 5.0)), "crosses");
        assert!(
            cspace.step_is_free(p(1.0, 5.0), p(4.0, 5.0)),
            "ends on the boundary"
        );
        assert!(
            cspace.step_is_free(p(4.0, 5.0), p(1.0, 5.0)),
            "leaves the boundary"
        );
        assert!(
            !cspace.step_is_free(p(4.0, 5.0), p(4.5, 5.0)),
            "enters from the boundary"
        );
        assert!(cspace.step_is_free(p(3.0, 3.0), p(4.0, 4.0)), "ends on a corner");
        assert!(!cspace.step_is_free(p(3.0, 3.0), p(5.0, 5.0)), "through a corner");
        assert!(!cspace.step_is_free(p(1.0, 1.0), p(1e9, 1.0)), "out of bounds");
    }

    #[test]
    fn queries_outside_the_indexed_region_fall_back_to_the_scan() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let far = p(1e9, 5.0);
        assert_eq!(cspace.clearance(p(1.0, 5.0), far), Some(0.0));
        assert!(!cspace.segment_is_free(p(1.0, 5.0), far));
        assert!(!cspace.point_is_free(p(f64::NAN, 5.0)));
        assert_eq!(cspace.clearance_from_point(p(5.0, 20.0)), Some(14.0));
    }

    /// The fastest of `rounds` runs of `run`: robust against other load on the machine.
    fn fastest<T>(rounds: u32, mut run: impl FnMut() -> T) -> (std::time::Duration, T) {
        let mut best = std::time::Duration::MAX;
        let mut result = None;
        for _ in 0..rounds {
            let start = std::time::Instant::now();
            let value = run();
            best = best.min(start.elapsed());
            result = Some(value);
        }
        (best, result.expect("at least one round"))
    }

    /// Build time and query throughput on the 2,000-rack warehouse, indexed against the scan;
    /// fastest of several runs.
    /// `cargo test --release --lib -- --ignored --nocapture query_speed_on_the_large_warehouse`
    #[test]
    #[ignore = "timing; run in release"]
    fn query_speed_on_the_large_warehouse() {
        use crate::geometry::{inflate, polygon::Aabb, union};
        let workspace = crate::sample_maps::warehouse_workspace(50, 40);
        let (build, cspace) = fastest(10, || ConfigurationSpace::build(&workspace, 0.3, 32).unwrap());
        let edges: usize = cspace.rings().iter().map(Ring::len).sum();
        eprintln!(
            "build 50x40 racks, inflation 0.3 m, 32 segments: {build:?} ({} rings, {edges} edges, {} index entries)",
            cspace.rings().len(),
            cspace.index.as_ref().map_or(0, EdgeGrid::entry_count)
        );
        let (inflation, pieces) = fastest(10, || {
            let mut pieces = Vec::new();
            for obstacle in &workspace.obstacles {
                inflate::inflation_pieces(&obstacle.vertices, 0.3, 32, &mut pieces);
            }
            pieces
        });
        let window = Aabb::of_points([&workspace.bounds.min, &workspace.bounds.max])
            .expanded(workspace.bounds.max.x.max(workspace.bounds.max.y));
        let grid = union::UnionGrid::covering(window.max_abs_coordinate());
        let (united, rings) = fastest(10, || union::union_of_pieces(&pieces, &window, grid));
        let (indexed, _) = fastest(10, || EdgeGrid::new(&rings));
        eprintln!("  of which inflation {inflation:?}, union {united:?}, edge grid {indexed:?}");

        let mut random = Random(42);
        let corners: Vec<Point> = cspace.corners().iter().map(|c| c.point).collect();
        let free: Vec<Point> = (0..20_000)
            .map(|_| random.point_in(cspace.bounds()))
            .filter(|&v| cspace.point_is_free(v))
            .take(4000)
            .collect();
        let pick = |random: &mut Random, from: &[Point]| from[(random.next() * from.len() as f64) as usize];
        let long: Vec<(Point, Point)> = (0..4000)
            .map(|_| (pick(&mut random, &free), pick(&mut random, &free)))
            .collect();
        let local: Vec<(Point, Point)> = (0..4000)
            .map(|_| {
                let a = pick(&mut random, &corners);
                let near: Vec<Point> = corners
                    .iter()
                    .copied()
                    .filter(|b| (b - a).norm() < 10.0)
                    .collect();
                (a, pick(&mut random, &near))
            })
            .collect();
        for (name, pairs) in [("random free points", &long), ("corners < 10 m apart", &local)] {
            let per_query = |rounds: u32, query: &dyn Fn(Point, Point) -> bool| {
                let (time, count) = fastest(rounds, || pairs.iter().filter(|&&(a, b)| query(a, b)).count());
                (time / pairs.len() as u32, count)
            };
            let (indexed, free_indexed) = per_query(5, &|a, b| cspace.segment_is_free(a, b));
            let (scanned, free_scanned) = per_query(2, &|a, b| cspace.segment_is_free_by_scan(a, b));
            assert_eq!(free_indexed, free_scanned);
            let (clear_indexed, _) = per_query(5, &|a, b| cspace.clearance(a, b).is_some());
            let (clear_scanned, _) = per_query(1, &|a, b| cspace.clearance_by_scan(a, b).is_some());
            eprintln!(
                "{name}: segment_is_free {indexed:?} indexed vs {scanned:?} scan ({free_indexed}/{} free); clearance {clear_indexed:?} vs {clear_scanned:?}",
                pairs.len()
            );
        }
        let (indexed, free_count) = fastest(5, || free.iter().filter(|&&v| cspace.point_is_free(v)).count());
        let (scanned, scanned_count) = fastest(2, || {
            free.iter().filter(|&&v| cspace.point_is_free_by_scan(v)).count()
        });
        assert_eq!(free_count, scanned_count);
        eprintln!(
            "point_is_free {:?} indexed vs {:?} scan",
            indexed / free.len() as u32,
            scanned / free.len() as u32
        );
    }
}
