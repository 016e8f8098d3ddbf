//! An undirected weighted graph whose vertices are points of the plane.

use crate::geometry::Point;

/// Undirected graph on points; edge weights are costs (metres for length-weighted roadmaps).
#[derive(Debug, Clone, Default)]
pub struct Roadmap {
    points: Vec<Point>,
    neighbours: Vec<Vec<(usize, f64)>>,
    edge_count: usize,
}

impl Roadmap {
    pub fn new(points: Vec<Point>) -> Self {
        let neighbours = vec![Vec::new(); points.len()];
        Self {
            points,
            neighbours,
            edge_count: 0,
        }
    }

    /// Adds a vertex and returns its index.
    pub fn add_vertex(&mut self, point: Point) -> usize {
        self.points.push(point);
        self.neighbours.push(Vec::new());
        self.points.len() - 1
    }

    /// Adds the undirected edge {a, b} with cost `weight`.
    pub fn add_edge(&mut self, a: usize, b: usize, weight: f64) {
        self.neighbours[a].push((b, weight));
        self.neighbours[b].push((a, weight));
        self.edge_count += 1;
    }

    pub fn points(&self) -> &[Point] {
        &self.points
    }

    pub fn point(&self, vertex: usize) -> Point {
        self.points[vertex]
    }

    /// Neighbours of `vertex` with edge costs.
    pub fn neighbours(&self, vertex: usize) -> &[(usize, f64)] {
        &self.neighbours[vertex]
    }

    pub fn vertex_count(&self) -> usize {
        self.points.len()
    }

    pub fn edge_count(&self) -> usize {
        self.edge_count
    }
}
