//! What a single-robot planner (MRPP, CA, OCA) found for one robot: the path, the roadmap it was
//! found on, and what CA/OCA's completion did; and why a robot has no route.

use std::sync::Arc;
use std::time::Duration;

use super::reduced_graph::ReducedGraph;
use crate::geometry::Point;
use crate::graph::{Attachment, GraphSize};

/// What a single-robot planner found.
#[derive(Debug, Clone, Default)]
pub struct Route {
    /// Path corners from start to goal (metres); `None` when no path joins them.
    pub waypoints: Option<Vec<Point>>,
    /// Roadmap the final search ran on (the reduced graph, or the visibility graph on fallback).
    pub graph: GraphSize,
    /// CA/OCA: completion rounds that added waypoints.
    pub refinement_rounds: u32,
    /// CA/OCA: the reduced graph found no path and the visibility graph was searched instead.
    pub fallback: bool,
    /// CA/OCA: every detour waypoint that entered the reduced graph.
    pub candidate_waypoints: Vec<Point>,
    /// Time spent building a shared roadmap (a lazily built visibility graph) while planning this
    /// robot; belongs to `graph_build`, not to `search`.
    pub graph_build: Duration,
    /// CA/OCA: the reduced graph (also when the path came from the fallback), the roadmap on
    /// which coordination can plan this robot in space-time.
    pub reduced_graph: Option<ReducedGraph>,
    /// MRPP: how start and goal joined the visibility graph the path was found on, so that
    /// coordination attaches them to it without working that out again.
    pub attachment: Option<Arc<Attachment>>,
}

impl Route {
    /// The trivial route of a robot whose start is its goal.
    pub fn stationary(point: Point) -> Self {
        Self {
            waypoints: Some(vec![point]),
            graph: GraphSize {
                vertices: 1,
                edges: 0,
            },
            ..Self::default()
        }
    }
}

/// Why a robot has no route at all on the map, whatever the schedule holds.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Unreachable {
    /// Start and goal lie in different free regions of the configuration space of a robot of
    /// `radius` metres.
    #[error(
        "no collision-free path joins start and goal for a robot of radius {radius} m: they lie in \
         different free regions of the configuration space"
    )]
    SeparateRegions { radius: f64 },
    /// The route found cannot be joined to the roadmap coordination plans on.
    #[error("no collision-free path joins start and goal")]
    OffRoadmap,
}
