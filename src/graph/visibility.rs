//! The visibility graph of a configuration space (MRPP's roadmap).

use crate::geometry::{ConfigurationSpace, Point};
use crate::result::GraphSize;
use crate::scenario::Search;

/// A path through the visibility graph between two free points.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadmapPath {
    /// Start, the corners passed, goal.
    pub waypoints: Vec<Point>,
    /// Euclidean length, metres.
    pub length: f64,
}

/// Visibility graph over the convex corners of a configuration space, built once per
/// (map, inflation) and reused by every query.
#[derive(Debug, Clone)]
pub struct VisibilityGraph {}

impl VisibilityGraph {
    pub fn build(cspace: &ConfigurationSpace) -> Self {
        let _ = cspace;
        unimplemented!("VisibilityGraph::build")
    }

    /// Vertices and edges of the corner graph (without any query's start and goal).
    pub fn size(&self) -> GraphSize {
        unimplemented!("VisibilityGraph::size")
    }

    /// Shortest collision-free path from `start` to `goal` (both free points of `cspace`, the
    /// space this graph was built from), or `None` when they are not connected. The returned
    /// size counts the corner graph plus start, goal and their connecting edges.
    pub fn shortest_path(
        &self,
        cspace: &ConfigurationSpace,
        start: Point,
        goal: Point,
        search: Search,
    ) -> (Option<RoadmapPath>, GraphSize) {
        let _ = (cspace, start, goal, search);
        unimplemented!("VisibilityGraph::shortest_path")
    }
}
