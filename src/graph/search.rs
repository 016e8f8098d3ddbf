//! Shortest paths on weighted graphs of points: Dijkstra and A*.
//!
//! Hand-written on dense per-vertex arrays and an indexed 4-ary heap with decrease-key rather
//! than `pathfinding`'s `dijkstra`/`astar`, which key their bookkeeping by hashing vertices: on
//! the cached 2,000-rack visibility graph (8,000 corners, 196 k edges, ~390 k relaxations and
//! ~150 k decrease-keys for a query across the floor) `pathfinding` took 20–44 ms for Dijkstra
//! against 3–4 ms here, and a lazy-deletion `BinaryHeap` or a radix heap took longer than the
//! indexed heap (2–6×). Both searches stop when the goal is settled. [`search_with`] takes any
//! admissible heuristic, such as the landmark bounds of
//! [`VisibilityGraph`](super::VisibilityGraph).

mod heap;

use heap::IndexedHeap;

use super::Roadmap;
use super::SpatialGraph;
use crate::geometry::distance;

/// Which search a shortest-path query runs. The scenario document names it as
/// [`crate::scenario::Search`], which converts into this.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Search {
    /// Dijkstra's algorithm.
    Dijkstra,
    /// A* with an admissible heuristic (the Euclidean distance, or landmark bounds where prepared).
    #[default]
    Astar,
}

/// A shortest path found on a roadmap: vertex indices from start to goal and the total cost.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSearch {
    pub vertices: Vec<usize>,
    pub cost: f64,
}

/// Cheapest path from `start` to `goal`, or `None` when the goal is not reachable (or either index
/// is out of range). For [`Search::Astar`] the heuristic is `heuristic_per_metre` × Euclidean
/// distance to the goal; it must not exceed the true remaining cost (1.0 for length-weighted
/// roadmaps). Edges with a negative or NaN cost are ignored. `search` may also be the scenario
/// document's [`crate::scenario::Search`].
pub fn shortest_path(
    roadmap: &Roadmap,
    start: usize,
    goal: usize,
    search: impl Into<Search>,
    heuristic_per_metre: f64,
) -> Option<PathSearch> {
    search_graph(roadmap, start, goal, search.into(), heuristic_per_metre)
}

/// Relative amount by which the A* heuristic is shrunk so that rounding in the edge lengths
/// (each computed separately) can never make it exceed the true remaining length.
const HEURISTIC_SHRINK: f64 = 1e-12;

/// [`shortest_path`] on any [`SpatialGraph`].
pub fn search_graph<G: SpatialGraph>(
    graph: &G,
    start: usize,
    goal: usize,
    search: Search,
    heuristic_per_metre: f64,
) -> Option<PathSearch> {
    let vertex_count = graph.vertex_count();
    if start >= vertex_count || goal >= vertex_count {
        return None;
    }
    let heuristic_scale = match search {
        Search::Dijkstra => 0.0,
        Search::Astar if heuristic_per_metre.is_finite() && heuristic_per_metre > 0.0 => {
            heuristic_per_metre * (1.0 - HEURISTIC_SHRINK)
        }
        Search::Astar => 0.0,
    };
    if heuristic_scale == 0.0 {
        return search_with(graph, start, goal, |_| 0.0);
    }
    let goal_point = graph.point(goal);
    search_with(graph, start, goal, |vertex| {
        heuristic_scale * distance(graph.point(vertex), goal_point)
    })
}

/// A* from `start` to `goal` with `heuristic(vertex)`, a lower bound (metres, or the graph's cost
/// unit) on the cost from `vertex` to the goal; a constant 0 makes it Dijkstra. A vertex whose
/// cost improves after it was expanded is expanded again, so a heuristic that is admissible but
/// not exactly consistent (rounding, landmark tables) still gives the cheapest path. Non-finite or
/// negative heuristic values count as 0. `None` when the goal is unreachable or an index is out of
/// range; edges with a negative or NaN cost are ignored.
pub fn search_with<G: SpatialGraph, H: Fn(usize) -> f64>(
    graph: &G,
    start: usize,
    goal: usize,
    heuristic: H,
) -> Option<PathSearch> {
    let vertex_count = graph.vertex_count();
    if start >= vertex_count || goal >= vertex_count {
        return None;
    }
    let estimate = |vertex: usize| {
        let value = heuristic(vertex);
        if value.is_finite() && value > 0.0 {
            value
        } else {
            0.0
        }
    };
    let mut cost = vec![f64::INFINITY; vertex_count];
    let mut parent = vec![usize::MAX; vertex_count];
    // The heuristic of every vertex reached, computed once when it is first reached.
    let mut remaining = vec![0.0; vertex_count];
    let mut queue = IndexedHeap::new(vertex_count);
    cost[start] = 0.0;
    queue.push_or_decrease(start, estimate(start));
    while let Some(vertex) = queue.pop() {
        if vertex == goal {
            return Some(PathSearch {
                vertices: walk_back(&parent, start, goal),
                cost: cost[goal],
            });
        }
        let base = cost[vertex];
        graph.for_each_neighbour(vertex, |neighbour, weight| {
            let usable_weight = weight >= 0.0; // false for NaN
            if neighbour >= vertex_count || !usable_weight {
                return;
            }
            let candidate = base + weight;
            if candidate < cost[neighbour] {
                if cost[neighbour] == f64::INFINITY {
                    remaining[neighbour] = estimate(neighbour);
                }
                cost[neighbour] = candidate;
                parent[neighbour] = vertex;
                queue.push_or_decrease(neighbour, candidate + remaining[neighbour]);
            }
        });
    }
    None
}

/// Cost of the cheapest path from `source` to every vertex (infinity where unreachable), by a
/// full Dijkstra.
pub fn distances_from<G: SpatialGraph>(graph: &G, source: usize) -> Vec<f64> {
    let vertex_count = graph.vertex_count();
    let mut cost = vec![f64::INFINITY; vertex_count];
    if source >= vertex_count {
        return cost;
    }
    let mut queue = IndexedHeap::new(vertex_count);
    cost[source] = 0.0;
    queue.push_or_decrease(source, 0.0);
    while let Some(vertex) = queue.pop() {
        let base = cost[vertex];
        graph.for_each_neighbour(vertex, |neighbour, weight| {
            let usable_weight = weight >= 0.0; // false for NaN
            if neighbour >= vertex_count || !usable_weight {
                return;
            }
            let candidate = base + weight;
            if candidate < cost[neighbour] {
                cost[neighbour] = candidate;
                queue.push_or_decrease(neighbour, candidate);
            }
        });
    }
    cost
}

fn walk_back(parent: &[usize], start: usize, goal: usize) -> Vec<usize> {
    let mut vertices = vec![goal];
    let mut vertex = goal;
    while vertex != start {
        vertex = parent[vertex];
        vertices.push(vertex);
    }
    vertices.reverse();
    vertices
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;

    /// Adds an edge weighted by its Euclidean length.
    fn connect(roadmap: &mut Roadmap, a: usize, b: usize) {
        let length = distance(roadmap.point(a), roadmap.point(b));
        roadmap.add_edge(a, b, length);
    }

    /// A 6 × 6 grid of unit spacing with 4-neighbour edges and a few diagonals.
    fn grid() -> Roadmap {
        let mut roadmap = Roadmap::new((0..36).map(|i| p((i % 6) as f64, (i / 6) as f64)).collect());
        for i in 0..36 {
            if i % 6 < 5 {
                connect(&mut roadmap, i, i + 1);
            }
            if i < 30 {
                connect(&mut roadmap, i, i + 6);
            }
            if i % 6 < 5 && i < 30 && i % 4 == 0 {
                connect(&mut roadmap, i, i + 7);
            }
        }
        roadmap
    }

    #[test]
    fn dijkstra_finds_the_cheapest_path() {
        let mut roadmap = Roadmap::new(vec![p(0.0, 0.0), p(1.0, 1.0), p(2.0, 0.0), p(1.0, -5.0)]);
        connect(&mut roadmap, 0, 1);
        connect(&mut roadmap, 1, 2);
        connect(&mut roadmap, 0, 3);
        connect(&mut roadmap, 3, 2);
        let found = shortest_path(&roadmap, 0, 2, Search::Dijkstra, 1.0).unwrap();
        assert_eq!(found.vertices, vec![0, 1, 2]);
        assert!((found.cost - 2.0 * 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn dijkstra_and_astar_give_the_same_costs() {
        let roadmap = grid();
        for start in 0..36 {
            for goal in 0..36 {
                let dijkstra = shortest_path(&roadmap, start, goal, Search::Dijkstra, 1.0).unwrap();
                let astar = shortest_path(&roadmap, start, goal, Search::Astar, 1.0).unwrap();
                assert!((dijkstra.cost - astar.cost).abs() <= 1e-9 * dijkstra.cost.max(1.0));
                assert_eq!(astar.vertices.first(), Some(&start));
                assert_eq!(astar.vertices.last(), Some(&goal));
            }
        }
    }

    #[test]
    fn an_admissible_heuristic_that_is_not_consistent_still_gives_the_cheapest_path() {
        // s = 0, a = 1, b = 2, g = 3: the heuristic at a (4, below its true 11) delays a, so b is
        // first expanded at cost 4 through the direct edge and must be expanded again at 2.
        let mut roadmap = Roadmap::new(vec![p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0), p(3.0, 0.0)]);
        roadmap.add_edge(0, 1, 1.0);
        roadmap.add_edge(0, 2, 4.0);
        roadmap.add_edge(1, 2, 1.0);
        roadmap.add_edge(2, 3, 10.0);
        let found = search_with(&roadmap, 0, 3, |v| if v == 1 { 4.0 } else { 0.0 }).unwrap();
        assert_eq!(found.cost, 12.0);
        assert_eq!(found.vertices, vec![0, 1, 2, 3]);
    }

    #[test]
    fn distances_from_a_vertex_match_single_pair_searches() {
        let roadmap = grid();
        let distances = distances_from(&roadmap, 8);
        for (goal, &length) in distances.iter().enumerate() {
            let found = shortest_path(&roadmap, 8, goal, Search::Dijkstra, 1.0).unwrap();
            assert_eq!(length, found.cost);
        }
        let mut split = Roadmap::new(vec![p(0.0, 0.0), p(1.0, 0.0), p(5.0, 5.0)]);
        connect(&mut split, 0, 1);
        assert_eq!(distances_from(&split, 0), vec![0.0, 1.0, f64::INFINITY]);
        assert_eq!(distances_from(&split, 7), vec![f64::INFINITY; 3]);
    }

    #[test]
    fn start_equal_to_goal_is_a_single_vertex_path() {
        let found = shortest_path(&grid(), 7, 7, Search::Astar, 1.0).unwrap();
        assert_eq!(found.vertices, vec![7]);
        assert_eq!(found.cost, 0.0);
    }

    #[test]
    fn unreachable_and_out_of_range_vertices_give_none() {
        let mut roadmap = Roadmap::new(vec![p(0.0, 0.0), p(1.0, 0.0), p(5.0, 5.0)]);
        connect(&mut roadmap, 0, 1);
        assert_eq!(shortest_path(&roadmap, 0, 2, Search::Dijkstra, 1.0), None);
        assert_eq!(shortest_path(&roadmap, 0, 2, Search::Astar, 1.0), None);
        assert_eq!(shortest_path(&roadmap, 0, 9, Search::Dijkstra, 1.0), None);
    }

    #[test]
    fn negative_and_nan_costs_are_ignored_and_bad_heuristics_fall_back_to_dijkstra() {
        let mut roadmap = Roadmap::new(vec![p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0)]);
        roadmap.add_edge(0, 1, -1.0);
        roadmap.add_edge(0, 1, f64::NAN);
        roadmap.add_edge(0, 2, 3.0);
        roadmap.add_edge(1, 2, 1.0);
        let found = shortest_path(&roadmap, 0, 1, Search::Dijkstra, 1.0).unwrap();
        assert_eq!(found.cost, 4.0);
        for scale in [f64::NAN, f64::INFINITY, -1.0] {
            let found = shortest_path(&roadmap, 0, 1, Search::Astar, scale).unwrap();
            assert_eq!(found.cost, 4.0);
        }
    }
}
