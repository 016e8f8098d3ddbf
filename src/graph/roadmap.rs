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
    ///
    /// # Panics
    /// When `a` or `b` is not a vertex index.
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

    /// Every undirected edge once, as (a, b, cost) with a ≤ b.
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        self.neighbours.iter().enumerate().flat_map(|(a, list)| {
            list.iter()
                .filter(move |&&(b, _)| a < b)
                .map(move |&(b, cost)| (a, b, cost))
        })
    }

    pub fn vertex_count(&self) -> usize {
        self.points.len()
    }

    pub fn edge_count(&self) -> usize {
        self.edge_count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_are_undirected_and_counted_once() {
        let mut roadmap = Roadmap::new(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)]);
        let c = roadmap.add_vertex(Point::new(1.0, 1.0));
        roadmap.add_edge(0, 1, 1.0);
        roadmap.add_edge(c, 1, 1.0);
        assert_eq!(roadmap.vertex_count(), 3);
        assert_eq!(roadmap.edge_count(), 2);
        assert_eq!(roadmap.neighbours(1), &[(0, 1.0), (2, 1.0)]);
        assert_eq!(
            roadmap.edges().collect::<Vec<_>>(),
            vec![(0, 1, 1.0), (1, 2, 1.0)]
        );
    }
}
