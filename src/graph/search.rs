//! Shortest paths on a [`Roadmap`]: Dijkstra and A*.

use super::Roadmap;
use crate::scenario::Search;

/// A shortest path found on a roadmap: vertex indices from start to goal and the total cost.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSearch {
    pub vertices: Vec<usize>,
    pub cost: f64,
}

/// Cheapest path from `start` to `goal`, or `None` when the goal is not reachable.
/// For [`Search::Astar`] the heuristic is `heuristic_per_metre` × Euclidean distance to the goal;
/// it must not exceed the true remaining cost (1.0 for length-weighted roadmaps).
pub fn shortest_path(
    roadmap: &Roadmap,
    start: usize,
    goal: usize,
    search: Search,
    heuristic_per_metre: f64,
) -> Option<PathSearch> {
    let _ = (roadmap, start, goal, search, heuristic_per_metre);
    unimplemented!("graph::search::shortest_path")
}
