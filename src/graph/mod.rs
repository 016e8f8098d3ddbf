//! Roadmaps over the configuration space and shortest-path search on them.

pub mod extended;
pub mod roadmap;
pub mod search;
pub mod spatial;
pub mod visibility;

pub use extended::ExtendedGraph;
pub use roadmap::Roadmap;
pub use search::{shortest_path, PathSearch};
pub use spatial::SpatialGraph;
pub use visibility::{AttachedQuery, QueryRoadmap, RoadmapPath, VisibilityGraph};
