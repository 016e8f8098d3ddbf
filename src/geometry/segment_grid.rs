//! A uniform grid over segments, so that queries near a segment or along a ray look only at the
//! segments near it instead of every one: over the edges of the configuration-space rings
//! ([`EdgeGrid`], for segment, point and clearance queries) and over a route's segments (which
//! reserved motions come near a new route).
//!
//! The grid is only a conservative filter: every segment is registered in every cell that contains
//! a point within a small tolerance of it, and a query visits every cell that contains a point
//! within the tolerance (plus any requested reach) of the query. Two segments that share a point
//! therefore always meet in a visited cell; the decision about a candidate is then made by the
//! caller with the exact predicates. Cell lookups are floating point; the tolerance (10⁻¹² of the
//! largest coordinate served) is far above their rounding error and far below a cell.

use std::ops::ControlFlow;

use super::polygon::Aabb;
use super::ring::{Ray, Ring};
use super::Point;

/// Edge `edge` (from corner `edge` to the next corner) of ring `ring`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EdgeRef {
    pub ring: u32,
    pub edge: u32,
}

/// The grid over the edges of rings, each filed as its [`EdgeRef`].
pub type EdgeGrid = SegmentGrid<EdgeRef>;

/// Largest number of cells along one axis.
const MAX_CELLS_PER_AXIS: usize = 2048;
/// Cells per segment aimed for (a cell then holds about one or two segments).
const CELLS_PER_EDGE: f64 = 1.0;
/// Registrations allowed per segment on average before the grid is judged useless (very long
/// segments crossing the whole map); the queries then scan all segments instead.
const MAX_ENTRIES_PER_EDGE: usize = 64;

/// Uniform grid of segment registrations in compressed rows: the segments of cell `c` are
/// `entries[cell_start[c]..cell_start[c + 1]]`, each filed as the `T` it was given with.
#[derive(Clone)]
pub struct SegmentGrid<T> {
    origin: Point,
    cell_size: f64,
    columns: usize,
    rows: usize,
    cell_start: Vec<u32>,
    entries: Vec<T>,
    /// Widening of every registration and query, metres.
    tolerance: f64,
    /// Box of all segment ends.
    extent: Aabb,
    /// Queries are answered by the grid only inside this box (the extent grown by its size), where
    /// coordinates are small enough for the tolerance to dominate rounding.
    served: Aabb,
}

impl<T> std::fmt::Debug for SegmentGrid<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SegmentGrid")
            .field("columns", &self.columns)
            .field("rows", &self.rows)
            .field("cell_size", &self.cell_size)
            .field("entries", &self.entries.len())
            .finish_non_exhaustive()
    }
}

impl EdgeGrid {
    /// The grid over all edges of `rings`, or `None` when there are no edges, a coordinate is not
    /// finite, or the edges are too long for a grid to help.
    pub fn new(rings: &[Ring]) -> Option<Self> {
        if rings.len() > u32::MAX as usize {
            return None;
        }
        Self::over(|| {
            rings.iter().enumerate().flat_map(|(ring_index, ring)| {
                ring.edges().enumerate().map(move |(edge_index, (a, b))| {
                    let edge = EdgeRef {
                        ring: ring_index as u32,
                        edge: edge_index as u32,
                    };
                    (edge, a, b)
                })
            })
        })
    }
}

impl<T: Copy> SegmentGrid<T> {
    /// The grid over the segments `segments()` yields (each as (what it is filed as, one end,
    /// the other end); called several times, it must yield the same each time), or `None` when
    /// there are none, a coordinate is not finite, or the segments are too long for a grid to
    /// help.
    pub fn over<I: Iterator<Item = (T, Point, Point)>>(segments: impl Fn() -> I) -> Option<Self> {
        let (first, _, _) = segments().next()?;
        let edge_count = segments().count();
        let all_finite = segments()
            .all(|(_, a, b)| a.x.is_finite() && a.y.is_finite() && b.x.is_finite() && b.y.is_finite());
        let mut extent = Aabb::empty();
        for (_, a, b) in segments() {
            extent.include(a);
            extent.include(b);
        }
        if !all_finite || extent.is_empty() || !extent.max_abs_coordinate().is_finite() {
            return None;
        }
        let width = extent.max.x - extent.min.x;
        let height = extent.max.y - extent.min.y;
        let size = width.max(height);
        let target_cells = (edge_count as f64 * CELLS_PER_EDGE).max(1.0);
        let mut cell_size = (width * height / target_cells).sqrt();
        if cell_size.is_nan() || cell_size <= 0.0 {
            cell_size = size / target_cells.min(MAX_CELLS_PER_AXIS as f64);
        }
        cell_size = cell_size.max(size / MAX_CELLS_PER_AXIS as f64);
        if !(cell_size > 0.0 && cell_size.is_finite()) {
            cell_size = size / MAX_CELLS_PER_AXIS as f64;
        }
        if !(cell_size > 0.0 && cell_size.is_finite()) {
            cell_size = 1.0;
        }
        let columns = ((width / cell_size) as usize + 1).clamp(1, MAX_CELLS_PER_AXIS);
        let rows = ((height / cell_size) as usize + 1).clamp(1, MAX_CELLS_PER_AXIS);
        let served = extent.expanded(size + cell_size);
        let tolerance = served.max_abs_coordinate() * 1e-12;
        let mut grid = Self {
            origin: extent.min,
            cell_size,
            columns,
            rows,
            cell_start: vec![0; columns * rows + 1],
            entries: Vec::new(),
            tolerance,
            extent,
            served,
        };
        let limit = edge_count
            .saturating_mul(MAX_ENTRIES_PER_EDGE)
            .saturating_add(1 << 20);
        let mut counts = vec![0usize; columns * rows];
        let mut total = 0usize;
        for (_, a, b) in segments() {
            let _ = grid.visit_cells(a, b, tolerance, |cell| {
                counts[cell] += 1;
                total += 1;
                if total > limit {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
            if total > limit {
                return None;
            }
        }
        if total > u32::MAX as usize {
            return None;
        }
        let mut running = 0usize;
        for (cell, &count) in counts.iter().enumerate() {
            grid.cell_start[cell] = running as u32;
            running += count;
        }
        grid.cell_start[columns * rows] = running as u32;
        let mut fill: Vec<u32> = grid.cell_start[..columns * rows].to_vec();
        let mut entries = vec![first; total];
        for (segment, a, b) in segments() {
            let _ = grid.visit_cells(a, b, tolerance, |cell| {
                entries[fill[cell] as usize] = segment;
                fill[cell] += 1;
                ControlFlow::Continue(())
            });
        }
        grid.entries = entries;
        Some(grid)
    }

    /// Side of a cell, metres.
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }

    /// Can the grid answer queries about the segment [p, q] (both ends in the served region)?
    pub fn serves(&self, p: Point, q: Point) -> bool {
        let inside = |v: Point| {
            v.x >= self.served.min.x
                && v.x <= self.served.max.x
                && v.y >= self.served.min.y
                && v.y <= self.served.max.y
        };
        inside(p) && inside(q)
    }

    /// Does the region within `reach` of [p, q] cover the whole box of the segment ends?
    pub fn reach_covers_everything(&self, p: Point, q: Point, reach: f64) -> bool {
        let size = (self.extent.max - self.extent.min).norm();
        let far_corner = [
            self.extent.min,
            self.extent.max,
            Point::new(self.extent.min.x, self.extent.max.y),
            Point::new(self.extent.max.x, self.extent.min.y),
        ]
        .iter()
        .map(|&corner| (corner - p).norm().min((corner - q).norm()))
        .fold(0.0, f64::max);
        reach >= far_corner.max(size)
    }

    /// Number of registrations (segment, cell); a measure of the grid's memory.
    #[cfg(test)]
    pub fn entry_count(&self) -> usize {
        self.entries.len()
    }

    fn column(&self, x: f64) -> usize {
        let cell = ((x - self.origin.x) / self.cell_size).floor();
        if cell >= self.columns as f64 {
            self.columns - 1
        } else if cell >= 0.0 {
            cell as usize
        } else {
            0
        }
    }

    fn row(&self, y: f64) -> usize {
        let cell = ((y - self.origin.y) / self.cell_size).floor();
        if cell >= self.rows as f64 {
            self.rows - 1
        } else if cell >= 0.0 {
            cell as usize
        } else {
            0
        }
    }

    /// Calls `visit` with every cell that contains a point within `reach` of [p, q] (and possibly
    /// a few more). Cells beyond the grid are folded into its border cells.
    fn visit_cells(
        &self,
        p: Point,
        q: Point,
        reach: f64,
        mut visit: impl FnMut(usize) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let (segment_low, segment_high) = (p.x.min(q.x), p.x.max(q.x));
        let reach_box = Aabb {
            min: Point::new(segment_low - reach, p.y.min(q.y) - reach),
            max: Point::new(segment_high + reach, p.y.max(q.y) + reach),
        };
        if !reach_box.intersects(&self.extent.expanded(self.tolerance)) {
            return ControlFlow::Continue(());
        }
        let first_column = self.column(reach_box.min.x);
        let last_column = self.column(reach_box.max.x);
        let y_at = |x: f64| {
            if p.x == q.x {
                return (p.y.min(q.y), p.y.max(q.y));
            }
            let t = ((x - p.x) / (q.x - p.x)).clamp(0.0, 1.0);
            let y = p.y + t * (q.y - p.y);
            (y, y)
        };
        for column in first_column..=last_column {
            let column_low = if column == 0 {
                f64::NEG_INFINITY
            } else {
                self.origin.x + column as f64 * self.cell_size - reach
            };
            let column_high = if column + 1 == self.columns {
                f64::INFINITY
            } else {
                self.origin.x + (column + 1) as f64 * self.cell_size + reach
            };
            let mut low = column_low.max(segment_low);
            let mut high = column_high.min(segment_high);
            if low > high {
                std::mem::swap(&mut low, &mut high);
            }
            let (y_low_a, y_high_a) = y_at(low);
            let (y_low_b, y_high_b) = y_at(high);
            let first_row = self.row(y_low_a.min(y_low_b) - reach);
            let last_row = self.row(y_high_a.max(y_high_b) + reach);
            for row in first_row..=last_row {
                visit(row * self.columns + column)?;
            }
        }
        ControlFlow::Continue(())
    }

    /// Calls `visit` with every segment registered in a cell within `reach` of [p, q]; a segment
    /// may be visited more than once. Every segment with a point within `reach` of [p, q] is
    /// visited. Stops early when `visit` breaks.
    pub fn visit_near_segment(
        &self,
        p: Point,
        q: Point,
        reach: f64,
        mut visit: impl FnMut(T) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.visit_cells(p, q, reach + self.tolerance, |cell| {
            let range = self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize;
            for &edge in &self.entries[range] {
                visit(edge)?;
            }
            ControlFlow::Continue(())
        })
    }

    /// The axis-parallel ray from `point` that leaves the box of the segment ends soonest.
    pub fn shortest_ray(&self, point: Point) -> Ray {
        let lengths = [
            (self.extent.max.x - point.x, Ray::PositiveX),
            (point.x - self.extent.min.x, Ray::NegativeX),
            (self.extent.max.y - point.y, Ray::PositiveY),
            (point.y - self.extent.min.y, Ray::NegativeY),
        ];
        lengths
            .into_iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map_or(Ray::PositiveX, |(_, ray)| ray)
    }

    /// Every segment (once, sorted) that may meet `ray` from `point`, including every segment
    /// through `point`.
    pub fn on_ray(&self, point: Point, ray: Ray) -> Vec<T>
    where
        T: Ord,
    {
        let far = match ray {
            Ray::PositiveX => Point::new(self.extent.max.x.max(point.x), point.y),
            Ray::NegativeX => Point::new(self.extent.min.x.min(point.x), point.y),
            Ray::PositiveY => Point::new(point.x, self.extent.max.y.max(point.y)),
            Ray::NegativeY => Point::new(point.x, self.extent.min.y.min(point.y)),
        };
        let mut edges = Vec::new();
        let _ = self.visit_near_segment(point, far, 0.0, |edge| {
            edges.push(edge);
            ControlFlow::Continue(())
        });
        edges.sort_unstable();
        edges.dedup();
        edges
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;

    fn squares(count: usize) -> Vec<Ring> {
        (0..count)
            .map(|i| {
                let x = (i % 10) as f64 * 3.0;
                let y = (i / 10) as f64 * 3.0;
                Ring::outer(vec![p(x, y), p(x + 1.0, y), p(x + 1.0, y + 1.0), p(x, y + 1.0)])
            })
            .collect()
    }

    fn edges_near(grid: &EdgeGrid, a: Point, b: Point, reach: f64) -> Vec<EdgeRef> {
        let mut edges = Vec::new();
        let _ = grid.visit_near_segment(a, b, reach, |edge| {
            edges.push(edge);
            ControlFlow::Continue(())
        });
        edges.sort_unstable();
        edges.dedup();
        edges
    }

    #[test]
    fn every_edge_touching_a_segment_is_a_candidate_and_far_edges_are_not() {
        let rings = squares(100);
        let grid = EdgeGrid::new(&rings).unwrap();
        // Passes exactly through the corners (1,1), (4,4), ... of the squares on the diagonal.
        let edges = edges_near(&grid, p(-1.0, -1.0), p(30.0, 30.0), 0.0);
        for k in 0..10 {
            let ring = (k * 10 + k) as u32;
            assert!(
                (0..4).all(|edge| edges.contains(&EdgeRef { ring, edge })),
                "square {k}"
            );
        }
        assert!(
            !edges.iter().any(|e| e.ring == 9),
            "the square at (27, 0) is far away"
        );
        assert!(edges.len() < 4 * 100 / 2);
    }

    #[test]
    fn reach_widens_the_candidates() {
        let rings = squares(100);
        let grid = EdgeGrid::new(&rings).unwrap();
        let near = edges_near(&grid, p(1.5, 0.0), p(1.5, 1.0), 0.0);
        assert!(near.iter().all(|e| e.ring != 0));
        let wider = edges_near(&grid, p(1.5, 0.0), p(1.5, 1.0), 0.6);
        assert!(wider.contains(&EdgeRef { ring: 0, edge: 1 }));
    }

    #[test]
    fn the_ray_finds_edges_along_it_once_each() {
        let rings = squares(100);
        let grid = EdgeGrid::new(&rings).unwrap();
        assert_eq!(grid.shortest_ray(p(0.5, 0.5)), Ray::NegativeX);
        assert_eq!(grid.shortest_ray(p(14.0, 26.5)), Ray::PositiveY);
        let edges = grid.on_ray(p(0.5, 0.5), Ray::PositiveX);
        for i in 0..10u32 {
            assert!(edges.contains(&EdgeRef { ring: i, edge: 1 }));
            assert!(edges.contains(&EdgeRef { ring: i, edge: 3 }));
        }
        let mut unique = edges.clone();
        unique.dedup();
        assert_eq!(unique, edges);
    }

    #[test]
    fn degenerate_and_non_finite_rings_do_not_panic() {
        assert!(EdgeGrid::new(&[]).is_none());
        let point_ring = Ring::outer(vec![p(1.0, 1.0); 3]);
        assert!(EdgeGrid::new(&[point_ring]).is_some());
        let bad = Ring::outer(vec![p(0.0, 0.0), p(f64::NAN, 1.0), p(1.0, 1.0)]);
        assert!(EdgeGrid::new(&[bad]).is_none());
        let huge = Ring::outer(vec![p(-1e300, -1e300), p(1e300, -1e300), p(0.0, 1e300)]);
        let grid = EdgeGrid::new(&[huge]);
        assert!(grid.is_none() || grid.is_some_and(|g| g.cell_size() > 0.0));
    }
}
