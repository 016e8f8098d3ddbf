//! A borrowed [`SpatialGraph`] with extra vertices and edges laid over it, without copying it:
//! how a robot's roadmap gets the side-step vertices where it can give way to others.

use rustc_hash::FxHashMap;

use super::SpatialGraph;
use crate::geometry::Point;

/// `base` plus vertices numbered from `base.vertex_count()` on and extra undirected edges (between
/// any two vertices, old or new).
#[derive(Debug)]
pub struct ExtendedGraph<'g> {
    base: &'g dyn SpatialGraph,
    base_count: usize,
    points: Vec<Point>,
    extra: FxHashMap<usize, Vec<(usize, f64)>>,
}

impl<'g> ExtendedGraph<'g> {
    pub fn new(base: &'g dyn SpatialGraph) -> Self {
        Self {
            base,
            base_count: base.vertex_count(),
            points: Vec::new(),
            extra: FxHashMap::default(),
        }
    }

    /// Adds a vertex at `point` and returns its index.
    pub fn add_vertex(&mut self, point: Point) -> usize {
        self.points.push(point);
        self.base_count + self.points.len() - 1
    }

    /// Adds the undirected edge {a, b} with cost `weight` (metres for length-weighted graphs).
    pub fn add_edge(&mut self, a: usize, b: usize, weight: f64) {
        self.extra.entry(a).or_default().push((b, weight));
        self.extra.entry(b).or_default().push((a, weight));
    }

    /// Number of vertices added over the base.
    pub fn added_vertices(&self) -> usize {
        self.points.len()
    }
}

impl SpatialGraph for ExtendedGraph<'_> {
    fn vertex_count(&self) -> usize {
        self.base_count + self.points.len()
    }

    fn point(&self, vertex: usize) -> Point {
        match vertex.checked_sub(self.base_count) {
            Some(added) => self.points[added],
            None => self.base.point(vertex),
        }
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        if vertex < self.base_count {
            self.base.neighbours_into(vertex, out);
        } else {
            out.clear();
        }
        if let Some(extra) = self.extra.get(&vertex) {
            out.extend_from_slice(extra);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Roadmap;

    #[test]
    fn added_vertices_and_edges_show_from_both_ends() {
        let mut base = Roadmap::new(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)]);
        base.add_edge(0, 1, 1.0);
        let mut graph = ExtendedGraph::new(&base);
        let side = graph.add_vertex(Point::new(0.5, 1.0));
        graph.add_edge(0, side, 1.2);
        graph.add_edge(side, 1, 1.3);
        assert_eq!((side, graph.vertex_count(), graph.added_vertices()), (2, 3, 1));
        assert_eq!(graph.point(side), Point::new(0.5, 1.0));
        assert_eq!(graph.point(1), Point::new(1.0, 0.0));
        let mut out = Vec::new();
        graph.neighbours_into(0, &mut out);
        assert_eq!(out, vec![(1, 1.0), (2, 1.2)]);
        graph.neighbours_into(side, &mut out);
        assert_eq!(out, vec![(0, 1.2), (1, 1.3)]);
    }
}
