//! What the reduced graph of CA/OCA is built and searched for: the query (spaces, start, goal,
//! settings), the cost of its edges, and its fixed start and goal vertices. Shared by the central
//! planner ([`super::central`]) and the reduced graph ([`super::reduced_graph`]).

use crate::geometry::{ConfigurationSpace, Point};
use crate::graph::search::Search;

/// Reduced-graph vertex of the start.
pub const START: usize = 0;
/// Reduced-graph vertex of the goal.
pub const GOAL: usize = 1;

/// Which candidate pairs of the reduced graph are tested for visibility.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EdgeEvaluation {
    /// Only those the search needs (same path cost, much less work).
    #[default]
    Lazy,
    /// Every pair, so that the reduced graph is complete (for space-time coordination on it).
    All,
}

/// One CA query.
#[derive(Debug, Clone, Copy)]
pub struct CentralQuery<'a> {
    /// Space the baselines are intersected with and in which waypoints and the edges between them
    /// must be free: the robot's space for CA, the safety-inflated one for OCA.
    pub detour_space: &'a ConfigurationSpace,
    /// The robot's own space (inflated by its radius). Waypoints must be free here too; edges at a
    /// start or goal that is not free in `detour_space` are tested here instead (OCA robots that
    /// start or stop within the safety distance of an obstacle).
    pub endpoint_space: &'a ConfigurationSpace,
    pub start: Point,
    pub goal: Point,
    /// δ, the waypoints' offset beyond the obstacle's extent, metres.
    pub clearance: f64,
    pub max_refinement_rounds: u32,
    pub search: Search,
    pub edges: EdgeEvaluation,
}

/// Cost of reduced-graph edges.
pub trait EdgeCost {
    /// Cost of the visible edge from→to, or `None` to leave it out of the graph.
    fn cost(&self, from: Point, to: Point) -> Option<f64>;
    /// A lower bound of cost per metre of straight-line distance: the cost assumed for pairs not
    /// yet tested, and the A* heuristic's factor.
    fn per_metre_bound(&self) -> f64;
}
