//! The view of a roadmap that the space-time planner searches: vertices with positions and
//! neighbour lists, implemented by [`Roadmap`] and by a visibility graph with a query's start and
//! goal attached without copying it ([`crate::graph::AttachedQuery`]).

use std::fmt::Debug;

use super::Roadmap;
use crate::geometry::Point;

/// A graph whose vertices are points of the plane, as the searches see it: the edges leaving each
/// vertex with their costs (a [`Roadmap`] offers every edge in both directions).
pub trait SpatialGraph: Debug {
    fn vertex_count(&self) -> usize;

    /// Position of `vertex`, metres (also the A* heuristic's).
    fn point(&self, vertex: usize) -> Point;

    /// Replaces the contents of `out` with the neighbours of `vertex` and the edge costs (the
    /// form a `dyn SpatialGraph` offers).
    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>);

    /// Calls `visit(neighbour, cost)` for every edge leaving `vertex`: the statically dispatched
    /// form of [`neighbours_into`](Self::neighbours_into) the shortest-path searches use, without
    /// a list in between where the graph can avoid it.
    fn for_each_neighbour<F: FnMut(usize, f64)>(&self, vertex: usize, mut visit: F)
    where
        Self: Sized,
    {
        let mut neighbours = Vec::new();
        self.neighbours_into(vertex, &mut neighbours);
        for (neighbour, cost) in neighbours {
            visit(neighbour, cost);
        }
    }
}

impl SpatialGraph for Roadmap {
    fn vertex_count(&self) -> usize {
        Roadmap::vertex_count(self)
    }

    fn point(&self, vertex: usize) -> Point {
        Roadmap::point(self, vertex)
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        out.extend_from_slice(self.neighbours(vertex));
    }

    fn for_each_neighbour<F: FnMut(usize, f64)>(&self, vertex: usize, mut visit: F) {
        for &(neighbour, cost) in self.neighbours(vertex) {
            visit(neighbour, cost);
        }
    }
}
