//! The graph a query searches: the corner graph with the start and goal attached, stepping
//! between hubs ([`super::chains`]) so that chains of two-edge corners are passed in one step.
//!
//! A chain corner that sees the goal offers the goal on the way: chains holding one are walked
//! corner by corner in this query, the others use their precomputed arc. Chain corners seen from
//! the start are walked in both directions.

use super::chains::Rows;
use super::triangulation::NONE;
use super::{Connections, VisibilityGraph};
use crate::geometry::{distance, Point};
use crate::graph::search::{search_graph, search_with, Search};
use crate::graph::SpatialGraph;

/// Landmarks an A* query evaluates at most: those whose bound at the start is largest.
const ACTIVE_LANDMARKS: usize = 4;

/// A landmark is used only when its bound at the start exceeds the straight line by this factor.
const ACTIVE_LANDMARK_GAIN: f64 = 1.01;

/// How one step of the query graph runs through corners that are not search vertices: from
/// `entry` (reached from `previous`) along its chain up to and including `last`, or up to the
/// hub at its end when `last` is [`NONE`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct ChainRun {
    previous: u32,
    entry: u32,
    last: u32,
}

/// The corner graph with a query's start (index n) and goal (index n + 1) attached.
#[derive(Debug)]
pub(super) struct QueryGraph<'g> {
    graph: &'g VisibilityGraph,
    start: Point,
    goal: Point,
    connections: &'g Connections,
    /// Per corner: length of its edge to the goal, or infinity.
    to_goal: Vec<f64>,
    /// Per chain: one of its corners sees the goal.
    goal_on_chain: Vec<bool>,
}

impl<'g> QueryGraph<'g> {
    pub(super) fn new(
        graph: &'g VisibilityGraph,
        start: Point,
        goal: Point,
        connections: &'g Connections,
    ) -> Self {
        let mut to_goal = vec![f64::INFINITY; graph.corners.len()];
        let mut goal_on_chain = vec![false; graph.hubs.chain_count()];
        for &(corner, length) in &connections.to_goal {
            to_goal[corner as usize] = to_goal[corner as usize].min(length);
            if graph.hubs.on_chain(corner) {
                goal_on_chain[graph.hubs.chain_of(corner) as usize] = true;
            }
        }
        Self {
            graph,
            start,
            goal,
            connections,
            to_goal,
            goal_on_chain,
        }
    }

    /// Shortest path from start to goal as points, and its length in metres.
    pub(super) fn shortest_path(&self, search: Search) -> Option<(Vec<Point>, f64)> {
        let start = self.graph.corners.len();
        let found = match search {
            Search::Dijkstra => search_graph(self, start, start + 1, search, 1.0)?,
            Search::Astar => self.landmark_astar()?,
        };
        let mut waypoints = vec![self.start];
        for step in found.vertices.windows(2) {
            let (from, to) = (step[0], step[1]);
            let mut best: Option<(f64, Option<ChainRun>)> = None;
            self.steps_from(from, |target, length, run| {
                if target == to && best.is_none_or(|(shortest, _)| length < shortest) {
                    best = Some((length, run));
                }
            });
            if let Some((_, Some(run))) = best {
                self.walk_run(run, |corner| {
                    waypoints.push(self.graph.corners.point(corner as usize))
                });
            }
            waypoints.push(self.point(to));
        }
        Some((waypoints, found.cost))
    }

    /// A* with the larger of the straight-line and the landmark bound as heuristic. The goal
    /// bounds ignore paths through the start, which the search never takes.
    fn landmark_astar(&self) -> Option<crate::graph::PathSearch> {
        let corner_count = self.graph.corners.len();
        let landmarks = &self.graph.landmarks;
        let joined = self
            .connections
            .to_goal
            .iter()
            .map(|&(c, length)| (c as usize, length));
        let mut bounds = landmarks.goal_bounds(joined, None);
        let from_start: Vec<(usize, f64)> = self
            .connections
            .from_start
            .iter()
            .map(|&(c, length)| (c as usize, length))
            .collect();
        let shrink = 1.0 - super::STRAIGHT_LINE_SHRINK;
        let floor = ACTIVE_LANDMARK_GAIN * distance(self.start, self.goal);
        bounds.narrow(landmarks, &from_start, floor, ACTIVE_LANDMARKS);
        let use_landmarks = !bounds.is_empty();
        search_with(self, corner_count, corner_count + 1, |vertex| {
            if vertex >= corner_count {
                return 0.0;
            }
            let straight = shrink * distance(self.graph.corners.point(vertex), self.goal);
            if use_landmarks {
                straight.max(landmarks.lower_bound(vertex, &bounds))
            } else {
                straight
            }
        })
    }

    fn on_chain(&self, corner: u32) -> bool {
        self.graph.hubs.on_chain(corner)
    }

    fn onward(&self, corner: u32, previous: u32) -> (u32, f64) {
        let rows = Rows {
            edge_start: &self.graph.edge_start,
            neighbours: &self.graph.neighbours,
            lengths: &self.graph.lengths,
        };
        rows.onward(corner, previous)
    }

    /// Walks the chain from `entry` (reached from `previous` at `length` metres) to the hub at its
    /// end, offering the goal from every chain corner that sees it, then the hub.
    fn walk_chain<F: FnMut(usize, f64, Option<ChainRun>)>(
        &self,
        previous: u32,
        entry: u32,
        mut length: f64,
        visit: &mut F,
    ) {
        let goal = self.graph.corners.len() + 1;
        let (mut behind, mut corner) = (previous, entry);
        for _ in 0..self.graph.corners.len() {
            if !self.on_chain(corner) {
                let run = ChainRun {
                    previous,
                    entry,
                    last: behind,
                };
                visit(corner as usize, length, Some(run));
                return;
            }
            let to_goal = self.to_goal[corner as usize];
            if to_goal.is_finite() {
                let run = ChainRun {
                    previous,
                    entry,
                    last: corner,
                };
                visit(goal, length + to_goal, Some(run));
            }
            let (next, edge) = self.onward(corner, behind);
            (behind, corner, length) = (corner, next, length + edge);
            if corner == entry {
                return;
            }
        }
    }

    /// Calls `visit(corner)` for the corners of a chain run, in order.
    fn walk_run(&self, run: ChainRun, mut visit: impl FnMut(u32)) {
        let (mut behind, mut corner) = (run.previous, run.entry);
        for _ in 0..self.graph.corners.len() {
            if !self.on_chain(corner) {
                return;
            }
            visit(corner);
            if corner == run.last {
                return;
            }
            let (next, _) = self.onward(corner, behind);
            (behind, corner) = (corner, next);
        }
    }

    /// Every step out of `vertex`: to a search vertex, with its length and the chain corners it
    /// passes.
    fn steps_from<F: FnMut(usize, f64, Option<ChainRun>)>(&self, vertex: usize, mut visit: F) {
        let corner_count = self.graph.corners.len();
        let (start, goal) = (corner_count, corner_count + 1);
        if vertex < corner_count {
            for arc in self.graph.hubs.arcs(vertex) {
                if arc.entry == NONE {
                    visit(arc.target as usize, arc.length, None);
                } else if self.goal_on_chain[self.graph.hubs.chain_of(arc.entry) as usize] {
                    self.walk_chain(vertex as u32, arc.entry, arc.entry_length, &mut visit);
                } else {
                    let run = ChainRun {
                        previous: vertex as u32,
                        entry: arc.entry,
                        last: NONE,
                    };
                    visit(arc.target as usize, arc.length, Some(run));
                }
            }
            if self.to_goal[vertex].is_finite() {
                visit(goal, self.to_goal[vertex], None);
            }
        } else if vertex == start {
            for &(corner, length) in &self.connections.from_start {
                if self.on_chain(corner) {
                    let first = self.graph.edge_start[corner as usize];
                    for side in [first, first + 1] {
                        let behind = self.graph.neighbours[side];
                        self.walk_chain(behind, corner, length, &mut visit);
                    }
                } else {
                    visit(corner as usize, length, None);
                }
            }
            if self.connections.direct {
                visit(goal, distance(self.start, self.goal), None);
            }
        }
    }
}

impl SpatialGraph for QueryGraph<'_> {
    fn vertex_count(&self) -> usize {
        self.graph.corners.len() + 2
    }

    fn point(&self, vertex: usize) -> Point {
        let corner_count = self.graph.corners.len();
        match vertex {
            v if v < corner_count => self.graph.corners.point(v),
            v if v == corner_count => self.start,
            _ => self.goal,
        }
    }

    /// Steps out of `vertex`. The search runs from the start and stops at the goal, so steps into
    /// the start and out of the goal are never needed and not offered.
    fn for_each_neighbour<F: FnMut(usize, f64)>(&self, vertex: usize, mut visit: F) {
        self.steps_from(vertex, |target, length, _| visit(target, length));
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        self.for_each_neighbour(vertex, |neighbour, cost| out.push((neighbour, cost)));
    }
}
