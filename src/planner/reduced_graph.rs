//! The reduced graph of CA/OCA: candidate pairs of its vertices, evaluated lazily, the search on
//! it, and completion.
//!
//! Edges are evaluated lazily by default: the search (Dijkstra, or A*) runs on the dense graph of
//! all candidate pairs as lazy weighted A*: an untested pair waits in the queue at the lower bound
//! of its cost and is tested only when it comes first. The path found costs the same as on the
//! fully evaluated graph; pairs the search never needed stay untested, so the reported graph
//! counts the edges known to be visible. [`EdgeEvaluation::All`] tests every pair, for callers that
//! need the whole graph.
//!
//! Completion: when the search fails, every pair from a vertex the start reaches to one it does
//! not has been tested. The blocked ones are candidate baselines, the most promising first (cost
//! to reach the near end, plus lower bounds across and on to the goal): the obstacles each one
//! crosses get the baseline step's detour waypoints, [`BASELINES_PER_ROUND`] baselines per round,
//! for at most `max_refinement_rounds` rounds and [`MAX_VERTICES`] vertices.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::baseline::BaselineStep;
use super::central_query::{CentralQuery, EdgeCost, EdgeEvaluation, GOAL, START};
use crate::geometry::{distance, Point};
use crate::graph::search::Search;
use crate::graph::{GraphSize, Roadmap};

/// Completion adds no waypoint beyond this many vertices, which bounds the work per robot
/// (at most 2,016 candidate pairs to test) whatever the map.
pub const MAX_VERTICES: usize = 64;
/// Blocked candidate edges used as baselines in one completion round (counting those that added
/// waypoints), the most promising first.
const BASELINES_PER_ROUND: usize = 4;

/// The reduced graph of a query and the path found on it.
#[derive(Debug, Clone)]
pub struct ReducedGraph {
    /// Vertex [`START`], vertex [`GOAL`], then the detour waypoints, with the edges known to be
    /// visible weighted by their cost (all visible edges with [`EdgeEvaluation::All`]).
    pub roadmap: Roadmap,
    /// Vertices of the cheapest path from start to goal, when one was found.
    pub path: Option<Vec<usize>>,
    /// Completion rounds that added waypoints.
    pub refinement_rounds: u32,
}

impl ReducedGraph {
    pub fn size(&self) -> GraphSize {
        GraphSize {
            vertices: self.roadmap.vertex_count(),
            edges: self.roadmap.edge_count(),
        }
    }

    /// The path's corners, metres.
    pub fn waypoints(&self) -> Option<Vec<Point>> {
        let path = self.path.as_ref()?;
        Some(path.iter().map(|&vertex| self.roadmap.point(vertex)).collect())
    }

    /// Every detour waypoint that entered the graph.
    pub fn candidate_waypoints(&self) -> Vec<Point> {
        self.roadmap.points().get(2..).unwrap_or_default().to_vec()
    }
}

/// Builds the reduced graph of `query` with edge costs from `cost`, completes it as needed and
/// searches it. Never falls back: see [`plan_central`](super::central::plan_central) for the
/// complete planner.
#[cfg(test)]
pub fn reduced_graph_search(query: &CentralQuery<'_>, cost: &dyn EdgeCost) -> ReducedGraph {
    reduced_graph_search_with(query, cost, &mut || true)
}

/// [`reduced_graph_search`], asking `proceed` once, when the first search failed and completion
/// would start, whether to go on with it (`false` skips it, for example because start and goal are
/// known not to be connected in the detour space).
pub fn reduced_graph_search_with(
    query: &CentralQuery<'_>,
    cost: &dyn EdgeCost,
    proceed: &mut dyn FnMut() -> bool,
) -> ReducedGraph {
    let mut builder = Builder::new(query, cost);
    if builder.evaluate(START, GOAL) == Pair::Blocked {
        builder.set(START, GOAL, Pair::Refined);
    }
    for waypoint in builder
        .step
        .detour_waypoints(query.start, query.goal, query.clearance)
    {
        builder.add_waypoint(waypoint);
    }
    let mut refinement_rounds = 0;
    let path = loop {
        if let Some(path) = builder.search() {
            break Some(path);
        }
        let go_on = refinement_rounds < query.max_refinement_rounds && (refinement_rounds > 0 || proceed());
        if !go_on || builder.refine() == 0 {
            break None;
        }
        refinement_rounds += 1;
    };
    ReducedGraph {
        roadmap: builder.roadmap(),
        path,
        refinement_rounds,
    }
}

/// What is known about a candidate pair of vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pair {
    /// Not tested yet; assumed to cost its lower bound.
    Untested,
    /// Visible, with its cost.
    Visible(f64),
    /// Not visible (or rejected by the cost), not yet used as a baseline.
    Blocked,
    /// Not visible and already used as a baseline.
    Refined,
}

/// An entry of the search queue: `vertex` reached from `parent` at `cost`, ordered by `key` (cost
/// plus heuristic), smallest first. Untested entries carry the edge's lower bound.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    key: f64,
    cost: f64,
    vertex: usize,
    parent: usize,
    tested: bool,
}

impl PartialEq for Candidate {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Candidate {}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Candidate {
    /// Reversed, so that [`BinaryHeap`] pops the smallest key; ties go to tested entries, then to
    /// the lower vertex index, for deterministic paths.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .key
            .total_cmp(&self.key)
            .then(self.tested.cmp(&other.tested))
            .then(other.vertex.cmp(&self.vertex))
    }
}

/// Position of the pair {a, b} (a ≠ b) in the triangular pair table; stable as vertices are added.
fn pair_slot(a: usize, b: usize) -> usize {
    let (low, high) = if a < b { (a, b) } else { (b, a) };
    high * (high - 1) / 2 + low
}

/// Incrementally built reduced graph.
struct Builder<'q> {
    query: &'q CentralQuery<'q>,
    cost: &'q dyn EdgeCost,
    step: BaselineStep<'q>,
    points: Vec<Point>,
    pairs: Vec<Pair>,
    /// Start and goal that are not free in the detour space: their edges use the endpoint space.
    endpoint_only: [bool; 2],
    separate_spaces: bool,
    /// Per vertex, the cost at which the last failed search reached it (infinite: not reached).
    reached: Vec<f64>,
}

impl<'q> Builder<'q> {
    fn new(query: &'q CentralQuery<'q>, cost: &'q dyn EdgeCost) -> Self {
        Self {
            query,
            cost,
            step: BaselineStep::new(query.detour_space),
            points: vec![query.start, query.goal],
            pairs: vec![Pair::Untested],
            endpoint_only: [
                !query.detour_space.point_is_free(query.start),
                !query.detour_space.point_is_free(query.goal),
            ],
            separate_spaces: !std::ptr::eq(query.detour_space, query.endpoint_space),
            reached: Vec::new(),
        }
    }

    fn get(&self, a: usize, b: usize) -> Pair {
        self.pairs[pair_slot(a, b)]
    }

    fn set(&mut self, a: usize, b: usize, pair: Pair) {
        self.pairs[pair_slot(a, b)] = pair;
    }

    /// Adds `point` as a vertex unless it is not free, already present or the graph is full.
    /// Returns whether it was added.
    fn add_waypoint(&mut self, point: Point) -> bool {
        let free = self.query.detour_space.point_is_free(point)
            && (!self.separate_spaces || self.query.endpoint_space.point_is_free(point));
        if self.points.len() >= MAX_VERTICES || !free || self.points.contains(&point) {
            return false;
        }
        let vertex = self.points.len();
        self.points.push(point);
        self.pairs.extend(std::iter::repeat_n(Pair::Untested, vertex));
        if self.query.edges == EdgeEvaluation::All {
            for other in 0..vertex {
                self.evaluate(other, vertex);
            }
        }
        true
    }

    /// Tests the pair {a, b} if it is untested, and returns what is known about it.
    fn evaluate(&mut self, a: usize, b: usize) -> Pair {
        if self.get(a, b) != Pair::Untested {
            return self.get(a, b);
        }
        let (p, q) = (self.points[a], self.points[b]);
        let endpoint_only = |vertex: usize| vertex <= GOAL && self.endpoint_only[vertex];
        let space = if endpoint_only(a) || endpoint_only(b) {
            self.query.endpoint_space
        } else {
            self.query.detour_space
        };
        let pair = match space
            .segment_is_free(p, q)
            .then(|| self.cost.cost(p, q))
            .flatten()
        {
            Some(cost) => Pair::Visible(cost),
            None => Pair::Blocked,
        };
        self.set(a, b, pair);
        pair
    }

    /// Dijkstra (or A* with the cost's lower bound per metre) on the dense candidate graph, with
    /// lazy edge tests (lazy weighted A*): a pair not known to be visible waits in the queue at
    /// the lower bound of its cost and is tested only when it comes first, so that a vertex costs
    /// tests only until its cheapest visible edge is found. A settled vertex sorts its candidate
    /// successors by that bound (plus heuristic) and keeps only the next one queued, which keeps
    /// the queue short. Returns the cheapest path, or else records in `reached` the cost of every
    /// vertex the start reaches (infinite for the others) for [`Self::refine`].
    fn search(&mut self) -> Option<Vec<usize>> {
        let count = self.points.len();
        let per_metre = self.cost.per_metre_bound();
        let goal = self.points[GOAL];
        let heuristic: Vec<f64> = match self.query.search {
            Search::Astar => self
                .points
                .iter()
                .map(|&point| per_metre * distance(point, goal))
                .collect(),
            Search::Dijkstra => vec![0.0; count],
        };
        let mut cost = vec![f64::INFINITY; count];
        let mut parent = vec![usize::MAX; count];
        let mut successors: Vec<Vec<(f64, usize)>> = vec![Vec::new(); count];
        let mut cursor = vec![0usize; count];
        let mut queue = BinaryHeap::new();
        queue.push(Candidate {
            key: heuristic[START],
            cost: 0.0,
            vertex: START,
            parent: START,
            tested: true,
        });
        while let Some(candidate) = queue.pop() {
            let (vertex, from) = (candidate.vertex, candidate.parent);
            if !candidate.tested {
                let list = &successors[from];
                while cursor[from] < list.len() && cost[list[cursor[from]].1].is_finite() {
                    cursor[from] += 1;
                }
                if let Some(&(offset, next)) = list.get(cursor[from]) {
                    cursor[from] += 1;
                    queue.push(Candidate {
                        key: cost[from] + offset,
                        cost: cost[from] + offset - heuristic[next],
                        vertex: next,
                        parent: from,
                        tested: false,
                    });
                }
                if cost[vertex].is_finite() {
                    continue;
                }
                if let Pair::Visible(weight) = self.evaluate(from, vertex) {
                    queue.push(Candidate {
                        key: cost[from] + weight + heuristic[vertex],
                        cost: cost[from] + weight,
                        tested: true,
                        ..candidate
                    });
                }
                continue;
            }
            if cost[vertex].is_finite() {
                continue;
            }
            cost[vertex] = candidate.cost;
            parent[vertex] = from;
            if vertex == GOAL {
                break;
            }
            let mut next: Vec<(f64, usize)> = (0..count)
                .filter(|&other| !cost[other].is_finite())
                .filter(|&other| matches!(self.get(vertex, other), Pair::Untested | Pair::Visible(_)))
                .map(|other| {
                    let bound = per_metre * distance(self.points[vertex], self.points[other]);
                    (bound + heuristic[other], other)
                })
                .collect();
            next.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            if let Some(&(offset, first)) = next.first() {
                cursor[vertex] = 1;
                queue.push(Candidate {
                    key: candidate.cost + offset,
                    cost: candidate.cost + offset - heuristic[first],
                    vertex: first,
                    parent: vertex,
                    tested: false,
                });
            }
            successors[vertex] = next;
        }
        if !cost[GOAL].is_finite() {
            self.reached = cost;
            return None;
        }
        let mut path = vec![GOAL];
        while let Some(&last) = path.last() {
            if last == START || path.len() > count {
                break;
            }
            path.push(parent[last]);
        }
        path.reverse();
        (path.first() == Some(&START)).then_some(path)
    }

    /// One completion round after a failed search: blocked pairs from a vertex the start reaches
    /// to one it does not are candidate baselines, the most promising first (cost to reach, plus
    /// lower bounds across and on to the goal). Each one used becomes refined; the obstacles it
    /// crosses get detour waypoints. Stops after [`BASELINES_PER_ROUND`] baselines that added
    /// waypoints. Returns the waypoints added (0 when no candidate adds any).
    fn refine(&mut self) -> usize {
        let per_metre = self.cost.per_metre_bound();
        let goal = self.points[GOAL];
        let mut candidates = Vec::new();
        for b in 1..self.points.len() {
            for a in 0..b {
                let (near, far) = match (self.reached[a].is_finite(), self.reached[b].is_finite()) {
                    (true, false) => (a, b),
                    (false, true) => (b, a),
                    _ => continue,
                };
                if self.get(a, b) == Pair::Blocked {
                    let (p, q) = (self.points[near], self.points[far]);
                    let score = self.reached[near] + per_metre * (distance(p, q) + distance(q, goal));
                    candidates.push((score, near, far));
                }
            }
        }
        candidates.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
        let mut added = 0;
        let mut productive = 0;
        for (_, a, b) in candidates {
            if productive >= BASELINES_PER_ROUND || self.points.len() >= MAX_VERTICES {
                break;
            }
            self.set(a, b, Pair::Refined);
            let (p, q) = (self.points[a], self.points[b]);
            let before = added;
            for waypoint in self.step.detour_waypoints(p, q, self.query.clearance) {
                if self.add_waypoint(waypoint) {
                    added += 1;
                }
            }
            if added > before {
                productive += 1;
            }
        }
        added
    }

    /// The graph of the points with the edges known to be visible.
    fn roadmap(&self) -> Roadmap {
        let mut roadmap = Roadmap::new(self.points.clone());
        for b in 1..self.points.len() {
            for a in 0..b {
                if let Pair::Visible(cost) = self.get(a, b) {
                    roadmap.add_edge(a, b, cost);
                }
            }
        }
        roadmap
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::{ConfigurationSpace, Ring};
    use crate::planner::central::LengthCost;
    use crate::planner::report::path_length;
    use crate::scenario::Bounds;

    fn boxes() -> ConfigurationSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(20.0, 20.0),
        };
        let rings = vec![
            Ring::rectangle(4.0, 8.0, 6.0, 12.5),
            Ring::rectangle(9.0, 6.0, 11.0, 11.0),
            Ring::rectangle(14.0, 9.0, 15.0, 14.0),
            Ring::rectangle(7.0, 12.0, 8.0, 13.0),
        ];
        ConfigurationSpace::from_rings(bounds, 0.0, rings)
    }

    fn query(space: &ConfigurationSpace, search: Search, edges: EdgeEvaluation) -> CentralQuery<'_> {
        CentralQuery {
            detour_space: space,
            endpoint_space: space,
            start: p(1.0, 10.0),
            goal: p(19.0, 10.5),
            clearance: 0.3,
            max_refinement_rounds: 8,
            search,
            edges,
        }
    }

    #[test]
    fn pair_slots_are_distinct_and_dense() {
        let mut slots: Vec<usize> = (1..12)
            .flat_map(|b| (0..b).map(move |a| pair_slot(a, b)))
            .collect();
        assert_eq!(pair_slot(3, 7), pair_slot(7, 3));
        slots.sort_unstable();
        assert_eq!(slots, (0..66).collect::<Vec<_>>());
    }

    #[test]
    fn the_queue_pops_the_smallest_key_and_prefers_tested_entries_on_ties() {
        let entry = |key: f64, vertex: usize, tested: bool| Candidate {
            key,
            cost: key,
            vertex,
            parent: 0,
            tested,
        };
        let mut queue: BinaryHeap<Candidate> = [
            entry(3.0, 1, true),
            entry(1.0, 2, false),
            entry(1.0, 3, true),
            entry(2.0, 4, true),
        ]
        .into();
        let order: Vec<usize> = std::iter::from_fn(|| queue.pop().map(|entry| entry.vertex)).collect();
        assert_eq!(order, vec![3, 2, 4, 1]);
    }

    #[test]
    fn lazy_evaluation_finds_the_same_cost_with_fewer_tests() {
        let space = boxes();
        for search in [Search::Dijkstra, Search::Astar] {
            let lazy = reduced_graph_search(&query(&space, search, EdgeEvaluation::Lazy), &LengthCost);
            let all = reduced_graph_search(&query(&space, search, EdgeEvaluation::All), &LengthCost);
            let length = |graph: &ReducedGraph| path_length(&graph.waypoints().unwrap());
            assert!((length(&lazy) - length(&all)).abs() < 1e-9);
            assert_eq!(lazy.roadmap.vertex_count(), all.roadmap.vertex_count());
            assert!(lazy.roadmap.edge_count() <= all.roadmap.edge_count());
            let points = all.roadmap.points();
            let visible = (1..points.len())
                .flat_map(|b| (0..b).map(move |a| (a, b)))
                .filter(|&(a, b)| space.segment_is_free(points[a], points[b]))
                .count();
            assert_eq!(all.roadmap.edge_count(), visible);
        }
    }

    #[test]
    fn every_path_edge_is_visible_and_the_path_joins_start_to_goal() {
        let space = boxes();
        let graph = reduced_graph_search(
            &query(&space, Search::Dijkstra, EdgeEvaluation::Lazy),
            &LengthCost,
        );
        let path = graph.path.clone().unwrap();
        assert_eq!((path.first(), path.last()), (Some(&START), Some(&GOAL)));
        let waypoints = graph.waypoints().unwrap();
        assert!(waypoints
            .windows(2)
            .all(|pair| space.segment_is_free(pair[0], pair[1])));
    }
}
