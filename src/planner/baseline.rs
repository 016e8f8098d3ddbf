//! The central-baseline step of CA (paper Appendix A.4). For a straight baseline (start→goal, or
//! during completion a blocked candidate edge) and every obstacle ring whose interior it enters:
//! the entry and exit points u, the obstacle's extent N (largest perpendicular distance from the
//! baseline's line to a vertex of the ring) and the detour waypoints u ± (N + δ)·n̂, with n̂ the
//! unit normal of the baseline and δ the clearance parameter.

use nalgebra::Vector2;

use crate::geometry::cspace::edge_blocks_segment;
use crate::geometry::predicates::{orient, segments_intersect, Orientation};
use crate::geometry::ring::twice_signed_area;
use crate::geometry::{ConfigurationSpace, Point, Ring};

/// How a baseline crosses one obstacle ring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Index of the ring in [`ConfigurationSpace::rings`].
    pub ring: usize,
    /// First point of the baseline on the ring's boundary (metres). For a non-convex ring the
    /// baseline may leave and re-enter in between; only the first entry and the last exit count.
    pub entry: Point,
    /// Last point of the baseline on the ring's boundary (metres).
    pub exit: Point,
    /// N: the largest perpendicular distance from the baseline's line to a vertex of the ring,
    /// metres. A detour offset beyond it clears the whole ring.
    pub extent: f64,
}

/// Unit vector to the left of the direction from→to (the paper's û⊥), or `None` for a degenerate
/// or overflowing baseline.
pub fn unit_normal(from: Point, to: Point) -> Option<Vector2<f64>> {
    let direction = to - from;
    let length = direction.norm();
    if length > 0.0 && length.is_finite() {
        Some(Vector2::new(-direction.y, direction.x) / length)
    } else {
        None
    }
}

/// The baseline step over one configuration space, with the rings' bounding boxes computed once
/// so that repeated baselines (completion rounds) skip distant rings cheaply.
#[derive(Debug, Clone)]
pub struct BaselineStep<'a> {
    space: &'a ConfigurationSpace,
    boxes: Vec<(Vector2<f64>, Vector2<f64>)>,
}

impl<'a> BaselineStep<'a> {
    pub fn new(space: &'a ConfigurationSpace) -> Self {
        let boxes = space.rings().iter().map(bounding_box).collect();
        Self { space, boxes }
    }

    /// The rings whose interior the segment from→to enters, in the order the segment enters them.
    pub fn crossings(&self, from: Point, to: Point) -> Vec<Crossing> {
        let Some(normal) = unit_normal(from, to) else {
            return Vec::new();
        };
        let segment = (from.coords.inf(&to.coords), from.coords.sup(&to.coords));
        let from_blocked = !self.space.point_is_free(from);
        let to_blocked = !self.space.point_is_free(to);
        let mut found = Vec::new();
        for (index, (ring, ring_box)) in self.space.rings().iter().zip(&self.boxes).enumerate() {
            if ring.len() < 3 || !boxes_meet(*ring_box, segment) {
                continue;
            }
            let Some((mut first, mut last)) = crossing_parameters(ring, from, to, segment) else {
                continue;
            };
            // A baseline that starts or ends inside the obstacle (an OCA start within the safety
            // distance) enters or leaves it at that end.
            if from_blocked && encloses(ring, from) {
                first = 0.0;
            }
            if to_blocked && encloses(ring, to) {
                last = 1.0;
            }
            let extent = ring
                .points()
                .iter()
                .map(|&vertex| normal.dot(&(vertex - from)).abs())
                .fold(0.0, f64::max);
            found.push((
                first,
                Crossing {
                    ring: index,
                    entry: from + (to - from) * first,
                    exit: from + (to - from) * last,
                    extent,
                },
            ));
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.ring.cmp(&b.1.ring)));
        found.into_iter().map(|(_, crossing)| crossing).collect()
    }

    /// The paper's four waypoints per crossed ring, in the order entry + d·n̂, entry − d·n̂,
    /// exit + d·n̂, exit − d·n̂ with d = N + `clearance` (metres). Not filtered: callers keep
    /// those in free space.
    pub fn detour_waypoints(&self, from: Point, to: Point, clearance: f64) -> Vec<Point> {
        let Some(normal) = unit_normal(from, to) else {
            return Vec::new();
        };
        self.crossings(from, to)
            .iter()
            .flat_map(|crossing| {
                let offset = normal * (crossing.extent + clearance);
                [
                    crossing.entry + offset,
                    crossing.entry - offset,
                    crossing.exit + offset,
                    crossing.exit - offset,
                ]
            })
            .collect()
    }
}

/// Is `ring` an outer boundary with `point` strictly inside it? Holes never enclose: which outer
/// ring a hole belongs to is not recorded, so a blocked point inside an outer ring is taken to be
/// in that obstacle's material.
fn encloses(ring: &Ring, point: Point) -> bool {
    twice_signed_area(ring.points()) > 0.0 && ring.winding_number(point).is_some_and(|winding| winding != 0)
}

/// Smallest and largest corner of the ring's bounding box.
fn bounding_box(ring: &Ring) -> (Vector2<f64>, Vector2<f64>) {
    let mut low = Vector2::repeat(f64::INFINITY);
    let mut high = Vector2::repeat(f64::NEG_INFINITY);
    for point in ring.points() {
        low = low.inf(&point.coords);
        high = high.sup(&point.coords);
    }
    (low, high)
}

/// Do two closed boxes (smallest corner, largest corner) share a point? Exact: comparisons only.
fn boxes_meet(a: (Vector2<f64>, Vector2<f64>), b: (Vector2<f64>, Vector2<f64>)) -> bool {
    a.0.x <= b.1.x && b.0.x <= a.1.x && a.0.y <= b.1.y && b.0.y <= a.1.y
}

/// When the segment from→to (with bounding box `segment`) enters the ring's interior: the smallest
/// and largest parameter t ∈ [0, 1] of its contacts with the ring's boundary. Entering is decided
/// exactly edge by edge ([`edge_blocks_segment`]), the parameters measured in floating point.
/// Edges strictly on one side of the segment's line, or whose bounding box misses the segment's,
/// can neither touch nor block it and are skipped.
fn crossing_parameters(
    ring: &Ring,
    from: Point,
    to: Point,
    segment: (Vector2<f64>, Vector2<f64>),
) -> Option<(f64, f64)> {
    let sides: Vec<Orientation> = ring
        .points()
        .iter()
        .map(|&vertex| orient(from, to, vertex))
        .collect();
    let mut enters = false;
    let mut range: Option<(f64, f64)> = None;
    let mut include = |t: f64| {
        if t.is_finite() {
            let t = t.clamp(0.0, 1.0);
            range = Some(range.map_or((t, t), |(low, high)| (low.min(t), high.max(t))));
        }
    };
    for (index, (a, b)) in ring.edges().enumerate() {
        let (side_a, side_b) = (sides[index], sides[(index + 1) % sides.len()]);
        if side_a == side_b && side_a != Orientation::Collinear {
            continue;
        }
        if !boxes_meet((a.coords.inf(&b.coords), a.coords.sup(&b.coords)), segment) {
            continue;
        }
        enters = enters || edge_blocks_segment(ring, index, from, to);
        if !segments_intersect(from, to, a, b) {
            continue;
        }
        let collinear = side_a == Orientation::Collinear && side_b == Orientation::Collinear;
        match (!collinear).then(|| line_parameter(from, to, a, b)).flatten() {
            Some(t) => include(t),
            None => {
                include(projection_parameter(from, to, a));
                include(projection_parameter(from, to, b));
            }
        }
    }
    if enters {
        range
    } else {
        None
    }
}

/// Parameter along from→to of its intersection with the line through a and b, when the two are
/// not parallel in floating point.
fn line_parameter(from: Point, to: Point, a: Point, b: Point) -> Option<f64> {
    let direction = to - from;
    let edge = b - a;
    let denominator = direction.perp(&edge);
    let t = (a - from).perp(&edge) / denominator;
    t.is_finite().then_some(t)
}

/// Parameter of the orthogonal projection of `point` onto the line from→to.
fn projection_parameter(from: Point, to: Point, point: Point) -> f64 {
    let direction = to - from;
    (point - from).dot(&direction) / direction.norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::scenario::Bounds;

    fn space(rings: Vec<Ring>) -> ConfigurationSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(20.0, 20.0),
        };
        ConfigurationSpace::from_rings(bounds, 0.0, rings)
    }

    fn assert_close(actual: Point, expected: Point) {
        assert!(
            (actual - expected).norm() < 1e-12,
            "{actual:?} is not {expected:?}"
        );
    }

    #[test]
    fn a_square_across_a_horizontal_baseline_gives_four_waypoints() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let found = BaselineStep::new(&cspace).crossings(p(1.0, 5.0), p(9.0, 5.0));
        assert_eq!(found.len(), 1);
        assert_close(found[0].entry, p(4.0, 5.0));
        assert_close(found[0].exit, p(6.0, 5.0));
        assert!((found[0].extent - 1.0).abs() < 1e-12);
        let waypoints = BaselineStep::new(&cspace).detour_waypoints(p(1.0, 5.0), p(9.0, 5.0), 0.1);
        let expected = [p(4.0, 6.1), p(4.0, 3.9), p(6.0, 6.1), p(6.0, 3.9)];
        assert_eq!(waypoints.len(), 4);
        for (actual, expected) in waypoints.iter().zip(expected) {
            assert_close(*actual, expected);
        }
    }

    #[test]
    fn a_diagonal_baseline_offsets_along_its_left_normal() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let found = BaselineStep::new(&cspace).crossings(p(1.0, 1.0), p(9.0, 9.0));
        assert_eq!(found.len(), 1);
        assert_close(found[0].entry, p(4.0, 4.0));
        assert_close(found[0].exit, p(6.0, 6.0));
        assert!((found[0].extent - 2.0_f64.sqrt()).abs() < 1e-12);
        // d = √2 + 0.1 along n̂ = (−1, 1)/√2: each coordinate moves by 1 + 0.1/√2.
        let shift = 1.0 + 0.1 / 2.0_f64.sqrt();
        let waypoints = BaselineStep::new(&cspace).detour_waypoints(p(1.0, 1.0), p(9.0, 9.0), 0.1);
        let expected = [
            p(4.0 - shift, 4.0 + shift),
            p(4.0 + shift, 4.0 - shift),
            p(6.0 - shift, 6.0 + shift),
            p(6.0 + shift, 6.0 - shift),
        ];
        for (actual, expected) in waypoints.iter().zip(expected) {
            assert_close(*actual, expected);
        }
    }

    #[test]
    fn grazing_touching_and_distant_rings_are_not_crossed() {
        let cspace = space(vec![
            Ring::rectangle(4.0, 5.0, 6.0, 7.0),
            Ring::rectangle(7.0, 2.0, 8.0, 4.0),
            Ring::rectangle(10.0, 10.0, 11.0, 11.0),
        ]);
        assert!(BaselineStep::new(&cspace)
            .crossings(p(1.0, 5.0), p(9.0, 5.0))
            .is_empty());
        assert!(
            BaselineStep::new(&cspace)
                .crossings(p(1.0, 1.0), p(9.0, 5.0))
                .is_empty(),
            "through the corner (7, 4)"
        );
    }

    #[test]
    fn a_non_convex_ring_uses_its_first_entry_and_last_exit() {
        // A U shape open to the top: the baseline at y = 5 enters the left arm, leaves into the
        // notch, re-enters the right arm and leaves.
        let u_shape = Ring::outer(vec![
            p(4.0, 2.0),
            p(10.0, 2.0),
            p(10.0, 6.0),
            p(8.0, 6.0),
            p(8.0, 4.0),
            p(6.0, 4.0),
            p(6.0, 6.0),
            p(4.0, 6.0),
        ]);
        let cspace = space(vec![u_shape]);
        let found = BaselineStep::new(&cspace).crossings(p(1.0, 5.0), p(12.0, 5.0));
        assert_eq!(found.len(), 1);
        assert_close(found[0].entry, p(4.0, 5.0));
        assert_close(found[0].exit, p(10.0, 5.0));
        assert!((found[0].extent - 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_baseline_along_an_edge_and_then_into_the_interior() {
        // From a point on the left edge into the square: entry is the start itself.
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let found = BaselineStep::new(&cspace).crossings(p(4.0, 5.0), p(9.0, 5.0));
        assert_eq!(found.len(), 1);
        assert_close(found[0].entry, p(4.0, 5.0));
        assert_close(found[0].exit, p(6.0, 5.0));
        assert!(
            BaselineStep::new(&cspace)
                .crossings(p(2.0, 4.0), p(8.0, 4.0))
                .is_empty(),
            "along the bottom edge"
        );
    }

    #[test]
    fn a_baseline_starting_inside_a_ring_enters_it_at_its_start() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let found = BaselineStep::new(&cspace).crossings(p(5.0, 5.0), p(9.0, 5.0));
        assert_eq!(found.len(), 1);
        assert_close(found[0].entry, p(5.0, 5.0));
        assert_close(found[0].exit, p(6.0, 5.0));
        let found = BaselineStep::new(&cspace).crossings(p(1.0, 5.0), p(5.5, 5.0));
        assert_close(found[0].entry, p(4.0, 5.0));
        assert_close(found[0].exit, p(5.5, 5.0));
    }

    #[test]
    fn a_baseline_into_a_pocket_crosses_the_outer_ring_and_the_hole() {
        let outer = Ring::rectangle(5.0, 5.0, 15.0, 15.0);
        let hole = Ring::hole(vec![p(8.0, 8.0), p(12.0, 8.0), p(12.0, 12.0), p(8.0, 12.0)]);
        let cspace = space(vec![outer, hole]);
        let found = BaselineStep::new(&cspace).crossings(p(2.0, 10.0), p(10.0, 10.0));
        assert_eq!(found.len(), 2);
        assert_close(found[0].entry, p(5.0, 10.0));
        assert_close(found[0].exit, p(5.0, 10.0));
        assert_close(found[1].entry, p(8.0, 10.0));
        assert_close(found[1].exit, p(8.0, 10.0));
    }

    #[test]
    fn crossings_come_in_the_order_the_baseline_enters_them() {
        let cspace = space(vec![
            Ring::rectangle(12.0, 4.0, 13.0, 6.0),
            Ring::rectangle(4.0, 4.0, 5.0, 6.0),
            Ring::rectangle(8.0, 4.0, 9.0, 6.0),
        ]);
        let rings: Vec<usize> = BaselineStep::new(&cspace)
            .crossings(p(1.0, 5.0), p(15.0, 5.0))
            .iter()
            .map(|crossing| crossing.ring)
            .collect();
        assert_eq!(rings, vec![1, 2, 0]);
        let backwards: Vec<usize> = BaselineStep::new(&cspace)
            .crossings(p(15.0, 5.0), p(1.0, 5.0))
            .iter()
            .map(|crossing| crossing.ring)
            .collect();
        assert_eq!(backwards, vec![0, 2, 1]);
    }

    #[test]
    fn degenerate_baselines_give_nothing() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        assert!(BaselineStep::new(&cspace)
            .detour_waypoints(p(5.0, 5.0), p(5.0, 5.0), 0.1)
            .is_empty());
        let huge = p(-f64::MAX, 5.0);
        assert!(BaselineStep::new(&cspace)
            .detour_waypoints(huge, p(f64::MAX, 5.0), 0.1)
            .is_empty());
    }
}
