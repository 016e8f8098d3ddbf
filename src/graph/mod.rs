//! Roadmaps over the configuration space and shortest-path search on them.

pub mod roadmap;
pub mod search;
pub mod visibility;

pub use roadmap::Roadmap;
pub use search::{shortest_path, PathSearch};
pub use visibility::{QueryRoadmap, RoadmapPath, VisibilityGraph};
