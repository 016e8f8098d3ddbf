//! The view of a roadmap that the space-time planner searches: vertices with positions and
//! neighbour lists, implemented by [`Roadmap`] and by a visibility graph with a query's start and
//! goal attached without copying it ([`crate::graph::AttachedQuery`]).

use std::fmt::Debug;

use super::Roadmap;
use crate::geometry::Point;

/// An undirected graph whose vertices are points of the plane, with edge costs in metres.
pub trait SpatialGraph: Debug {
    fn vertex_count(&self) -> usize;

    /// Position of `vertex`, metres.
    fn point(&self, vertex: usize) -> Point;

    /// Replaces the contents of `out` with the neighbours of `vertex` and the edge costs.
    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>);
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
}
