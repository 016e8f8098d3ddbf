//! Roadmaps over the configuration space and shortest-path search on them. [`spatial_graph`] is the
//! view of a roadmap (positions and neighbour lists) that the space-time planners search.

pub(crate) mod extended;
pub(crate) mod roadmap;
pub(crate) mod search;
pub(crate) mod spatial_graph;
pub(crate) mod visibility;

pub use extended::ExtendedGraph;
pub use roadmap::Roadmap;
pub use search::{shortest_path, PathSearch};
pub use spatial_graph::SpatialGraph;
pub use visibility::{AttachedQuery, Attachment, QueryRoadmap, RoadmapPath, VisibilityGraph};

/// Size of a roadmap: its vertices and edges (a query's start and goal included where it says so).
/// The result document reports it as [`crate::result::GraphSize`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GraphSize {
    pub vertices: usize,
    pub edges: usize,
}
