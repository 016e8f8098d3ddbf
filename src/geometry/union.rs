//! Union of inflated obstacle pieces with i_overlay's integer engine, on a grid chosen so that the
//! snapping can neither break conservativeness nor the exactness of the output.
//!
//! Coordinates are mapped to `i64` as `round(x / step)` with `step` a power of two close to one
//! unit in the last place of the largest coordinate, without offset. Every grid point is then an
//! exactly representable `f64`, so the output rings are *exactly* the engine's valid integer
//! contours (no crossing edges created by converting back), and the exact predicates see the same
//! topology as the engine. Inputs move by at most half a step when snapped and the engine snaps
//! intersection points to nearby endpoints within a few steps; [`UnionGrid::margin`] (2²⁰ steps)
//! bounds all of that with a wide safety factor, and callers grow obstacles by that margin.

use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay::{IntOverlayOptions, Overlay, ShapeType};
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::core::solver::Solver;
use i_overlay::i_float::int::point::IntPoint;
use i_overlay::i_shape::int::shape::IntShape;

use super::polygon::{all_collinear, clip_to_box, is_counter_clockwise, Aabb};
use super::ring::Ring;
use super::Point;
use crate::deadline::Deadline;
#[cfg(test)]
use crate::deadline::NO_DEADLINE;
use crate::error::{LimitError, PlanError};

/// Bits of integer coordinate used: grid points with |i| ≤ 2⁵² are exact `f64` values.
const MANTISSA_BITS: i32 = 52;
/// Safety factor between the grid step and the extra inflation margin, as a power of two.
const MARGIN_BITS: i32 = 20;
/// Smallest supported coordinate magnitude for the grid (keeps the step a normal `f64`).
const SMALLEST_EXTENT: f64 = 1e-280;

/// The integer grid of one union: `step` metres per integer unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnionGrid {
    step: f64,
}

impl UnionGrid {
    /// The grid for coordinates of magnitude at most `max_abs_coordinate` metres.
    pub fn covering(max_abs_coordinate: f64) -> Self {
        let extent = if max_abs_coordinate.is_finite() {
            max_abs_coordinate.max(SMALLEST_EXTENT)
        } else {
            SMALLEST_EXTENT
        };
        let exponent = extent.log2().ceil() as i32;
        Self {
            step: 2f64.powi(exponent - MANTISSA_BITS),
        }
    }

    /// Metres per integer unit (a power of two).
    #[cfg(test)]
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Extra inflation, metres, that absorbs snapping and rounding: 2²⁰ grid steps, i.e. between
    /// 2.3e-10 and 4.7e-10 times the largest coordinate of the union's window.
    pub fn margin(&self) -> f64 {
        self.step * 2f64.powi(MARGIN_BITS)
    }

    fn to_integer(self, point: Point) -> IntPoint<i64> {
        IntPoint::new(
            (point.x / self.step).round() as i64,
            (point.y / self.step).round() as i64,
        )
    }

    fn to_point(self, point: IntPoint<i64>) -> Point {
        Point::new(point.x as f64 * self.step, point.y as f64 * self.step)
    }
}

/// Pieces' points unioned in one call of the engine; larger inputs are unioned in leaves of about
/// this many points whose results are merged pairwise. Bounds the engine's working memory on
/// heavily overlapping input (its intersections grow with the overlap within one call) and gives
/// [`union_of_pieces_until`] a deadline check between calls.
const LEAF_POINTS: usize = 8192;

/// Union of the counter-clockwise `pieces`, restricted to the closed box `window`, as rings with
/// the interior on the left: outer contours counter-clockwise, holes clockwise. Pieces are clipped
/// to the window first, so geometry far outside costs nothing; every coordinate of the window must
/// be at most the magnitude `grid` was made for. Rings with fewer than three points or no area are
/// dropped.
#[cfg(test)]
pub fn union_of_pieces(pieces: &[Vec<Point>], window: &Aabb, grid: UnionGrid) -> Vec<Ring> {
    union_of_pieces_until(pieces, window, grid, &NO_DEADLINE, usize::MAX)
        .expect("a union without deadline or point limit runs to completion")
}

/// [`union_of_pieces`] that stops with [`PlanError::DeadlineExceeded`] once `deadline` expires
/// (checked between engine calls of at most about [`LEAF_POINTS`] input points) and with
/// [`PlanError::LimitExceeded`] when the partial unions held at once would exceed `max_points`
/// points.
pub fn union_of_pieces_until(
    pieces: &[Vec<Point>],
    window: &Aabb,
    grid: UnionGrid,
    deadline: &Deadline,
    max_points: usize,
) -> Result<Vec<Ring>, PlanError> {
    if window.is_empty() {
        return Ok(Vec::new());
    }
    let mut merger = Merger {
        deadline,
        max_points,
        held_points: 0,
        levels: Vec::new(),
    };
    let mut leaf: Vec<Vec<IntPoint<i64>>> = Vec::new();
    let mut leaf_points = 0;
    for piece in pieces {
        let aabb = Aabb::of_points(piece);
        if aabb.is_empty() || !aabb.intersects(window) {
            continue;
        }
        let mut contour: Vec<IntPoint<i64>> = if window.contains_box(&aabb) {
            piece.iter().map(|&point| grid.to_integer(point)).collect()
        } else {
            clip_to_box(piece, window)
                .iter()
                .map(|&point| grid.to_integer(point))
                .collect()
        };
        contour.dedup();
        while contour.len() > 1 && contour.first() == contour.last() {
            contour.pop();
        }
        if contour.len() >= 3 {
            leaf_points += contour.len();
            leaf.push(contour);
        }
        if leaf_points >= LEAF_POINTS {
            merger.push_leaf(std::mem::take(&mut leaf))?;
            leaf_points = 0;
        }
    }
    if !leaf.is_empty() {
        merger.push_leaf(leaf)?;
    }
    let shapes = merger.finish()?;
    Ok(rings_of(shapes, grid))
}

/// Partial unions by level, merged like a binary counter: at most one per level, so at most
/// log₂(leaves) are held at once.
struct Merger<'a> {
    deadline: &'a Deadline,
    max_points: usize,
    held_points: usize,
    levels: Vec<(u32, Vec<IntShape<i64>>)>,
}

impl Merger<'_> {
    fn push_leaf(&mut self, contours: Vec<Vec<IntPoint<i64>>>) -> Result<(), PlanError> {
        let shapes = self.union(contours.iter().map(Vec::as_slice))?;
        self.hold(0, shapes)?;
        while let [.., (a, _), (b, _)] = self.levels.as_slice() {
            if a != b {
                break;
            }
            let (level, second) = self.levels.pop().expect("two levels");
            let (_, first) = self.levels.pop().expect("two levels");
            self.held_points -= points_of(&first) + points_of(&second);
            let merged = self.union(first.iter().chain(&second).flatten().map(Vec::as_slice))?;
            self.hold(level + 1, merged)?;
        }
        Ok(())
    }

    fn finish(mut self) -> Result<Vec<IntShape<i64>>, PlanError> {
        while self.levels.len() > 1 {
            let (_, second) = self.levels.pop().expect("two levels");
            let (level, first) = self.levels.pop().expect("two levels");
            self.held_points -= points_of(&first) + points_of(&second);
            let merged = self.union(first.iter().chain(&second).flatten().map(Vec::as_slice))?;
            self.hold(level + 1, merged)?;
        }
        Ok(self.levels.pop().map(|(_, shapes)| shapes).unwrap_or_default())
    }

    fn hold(&mut self, level: u32, shapes: Vec<IntShape<i64>>) -> Result<(), PlanError> {
        self.held_points += points_of(&shapes);
        if self.held_points > self.max_points {
            return Err(LimitError::UnionPoints {
                max_points: self.max_points,
            }
            .into());
        }
        self.levels.push((level, shapes));
        Ok(())
    }

    /// One engine call: the non-zero union of `contours` (outer contours counter-clockwise and
    /// holes clockwise, as the engine writes them, so earlier results can be fed back).
    fn union<'c>(
        &self,
        contours: impl Iterator<Item = &'c [IntPoint<i64>]> + Clone,
    ) -> Result<Vec<IntShape<i64>>, PlanError> {
        if self.deadline.is_expired() {
            return Err(PlanError::DeadlineExceeded);
        }
        let capacity = contours.clone().map(<[_]>::len).sum();
        let mut overlay =
            Overlay::<i64>::new_custom(capacity, IntOverlayOptions::default(), Solver::default());
        for contour in contours {
            overlay.add_contour(contour, ShapeType::Subject);
        }
        Ok(overlay.overlay(OverlayRule::Subject, FillRule::NonZero))
    }
}

fn points_of(shapes: &[IntShape<i64>]) -> usize {
    shapes.iter().flatten().map(Vec::len).sum()
}

/// The engine's shapes as rings, back on the metre grid.
fn rings_of(shapes: Vec<IntShape<i64>>, grid: UnionGrid) -> Vec<Ring> {
    let mut rings = Vec::new();
    for shape in shapes {
        for (position, integer_contour) in shape.into_iter().enumerate() {
            let (points, _) = super::polygon::without_consecutive_duplicates(
                &integer_contour
                    .into_iter()
                    .map(|point| grid.to_point(point))
                    .collect::<Vec<_>>(),
            );
            if points.len() < 3 || all_collinear(&points) {
                continue;
            }
            let outer = position == 0;
            let mut points = points;
            if is_counter_clockwise(&points) != outer {
                points.reverse();
            }
            rings.push(Ring::with_interior_on_left(points));
        }
    }
    rings
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::ring::twice_signed_area;

    fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point> {
        vec![p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1)]
    }

    fn window() -> Aabb {
        Aabb {
            min: p(-10.0, -10.0),
            max: p(20.0, 20.0),
        }
    }

    #[test]
    fn the_grid_is_exact_for_coordinates_and_the_margin_dwarfs_its_step() {
        let grid = UnionGrid::covering(20.0);
        assert_eq!(grid.step(), 2f64.powi(5 - 52));
        assert!(grid.margin() >= 1e6 * grid.step());
        assert!(grid.margin() <= 1e-9 * 20.0);
        for x in [0.1, 3.7, -19.99, 1.0 / 3.0] {
            let snapped = grid.to_point(grid.to_integer(p(x, x)));
            assert!((snapped.x - x).abs() <= grid.step() / 2.0);
            assert_eq!(
                grid.to_point(grid.to_integer(snapped)),
                snapped,
                "grid points round-trip"
            );
        }
        assert!(UnionGrid::covering(0.0).step() > 0.0);
        assert!(UnionGrid::covering(f64::NAN).step() > 0.0);
    }

    #[test]
    fn overlapping_pieces_merge_and_touching_pieces_merge_along_the_shared_edge() {
        let overlapping = [rectangle(0.0, 0.0, 2.0, 2.0), rectangle(1.0, 1.0, 3.0, 3.0)];
        let rings = union_of_pieces(&overlapping, &window(), UnionGrid::covering(20.0));
        assert_eq!(rings.len(), 1);
        assert_eq!(rings[0].len(), 8);
        assert!((twice_signed_area(rings[0].points()) - 14.0).abs() < 1e-12);

        let touching = [rectangle(0.0, 0.0, 1.0, 1.0), rectangle(1.0, 0.0, 2.0, 1.0)];
        let rings = union_of_pieces(&touching, &window(), UnionGrid::covering(20.0));
        assert_eq!(rings.len(), 1);
        assert_eq!(rings[0].len(), 4, "collinear vertices are merged");
    }

    #[test]
    fn a_ring_of_four_rectangles_leaves_a_clockwise_hole() {
        let frame = [
            rectangle(0.0, 0.0, 5.0, 1.0),
            rectangle(4.0, 0.0, 5.0, 5.0),
            rectangle(0.0, 4.0, 5.0, 5.0),
            rectangle(0.0, 0.0, 1.0, 5.0),
        ];
        let rings = union_of_pieces(&frame, &window(), UnionGrid::covering(20.0));
        assert_eq!(rings.len(), 2);
        let areas: Vec<f64> = rings
            .iter()
            .map(|ring| twice_signed_area(ring.points()) / 2.0)
            .collect();
        assert!(areas.contains(&25.0) && areas.contains(&-9.0), "{areas:?}");
    }

    #[test]
    fn pieces_are_clipped_to_the_window_and_degenerate_ones_dropped() {
        let pieces = [
            rectangle(-100.0, -100.0, 100.0, 0.0),
            vec![p(0.0, 5.0), p(1.0, 5.0), p(2.0, 5.0)],
            rectangle(50.0, 50.0, 60.0, 60.0),
        ];
        let rings = union_of_pieces(&pieces, &window(), UnionGrid::covering(20.0));
        assert_eq!(rings.len(), 1);
        assert!((twice_signed_area(rings[0].points()) / 2.0 - 300.0).abs() < 1e-9);
        assert!(union_of_pieces(&[], &window(), UnionGrid::covering(20.0)).is_empty());
    }
}
