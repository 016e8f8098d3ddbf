//! fleetplan: collision-free route planning for fleets of mobile robots in 2D polygonal workspaces.
//!
//! The core is pure and synchronous: [`geometry`] (exact predicates, configuration space),
//! [`graph`] (visibility graphs, roadmaps, shortest paths) and [`planner`] (the paper's MRPP, CA and
//! OCA planners). [`scenario`] and [`result`] are the plain input and output documents.
//!
//! Names from the paper (Alwafi et al., Appendix A): MRPP = multi-robot path planning on the visibility
//! graph, CA = central algorithm (detours around obstacles crossed by the start–goal "central
//! baseline"), OCA = optimisation central algorithm (CA with safety-inflated obstacles and a
//! clearance-weighted edge cost), λ2 = algebraic connectivity of a graph Laplacian.
//!
//! # Layout
//!
//! Lower layers never import higher ones (`tests/layers.rs` checks it; its `DEBT` lists today's
//! exceptions, mostly the core still reading the documents).
//! Each layer is one module whose submodules are private to the crate (`pub(crate)`): what the
//! binary, the tests, the benches and the examples use is re-exported from the layer's `mod.rs`,
//! so a layer's inside can change without touching its users.
//!
//! - Foundation: [`error`] (typed errors with the field they name), [`deadline`] and [`budget`]
//!   (time and memory bounds of one request).
//! - Core, pure and synchronous, time injected: [`geometry`] (exact predicates, inflation, union,
//!   configuration space), [`graph`] (visibility graphs, roadmaps, searches), [`coordination`]
//!   (motions, safe intervals, SIPP, prioritized planning, CCBS, λ2), [`planner`] (MRPP, CA, OCA,
//!   the fleet and a single reservation's route, [`planner::reservation`], on top of them).
//! - Documents, above the core: [`scenario`] (input), [`result`] (output), [`validate`] (checks
//!   that need no geometry, with the field paths their messages name), [`map_hash`] (the content
//!   hash maps are cached and stored by), [`decode`] (JSON to documents, errors naming the field
//!   reached); then [`comparison`] (the three planners side by side),
//!   [`render`] (SVG drawings as strings), [`sample_maps`] (built-in maps).
//! - Storage: [`store`] (the durable schedule behind a trait, with each map's change stream;
//!   SQLite embedded or PostgreSQL shared by replicas, each map's active set kept in memory).
//! - Fleet manager: [`fleet`] (booking into a map's schedule, replacement, expiry, releases,
//!   progress reports, idempotent replays, per-map locks, each map's reservation index kept in
//!   memory; on the store it is given, at the time of an injected
//!   [`fleet::Clock`]; its own errors, no HTTP).
//! - Edges: [`api`] (the HTTP service: decoding, limits, the planning pool, problem+json, the
//!   fleet manager's errors as problems) and [`cli`] (the command line), which translate and call
//!   the layers below.

pub mod api;
pub mod budget;
pub mod cli;
pub mod comparison;
pub mod coordination;
pub mod deadline;
pub mod decode;
pub mod error;
pub mod fleet;
pub mod geometry;
pub mod graph;
pub mod map_hash;
pub mod planner;
pub mod render;
pub mod result;
pub mod sample_maps;
pub mod scenario;
pub mod store;
pub mod validate;

pub use error::{FieldPath, InvalidInput, PlanError};
pub use result::PlanResult;
pub use scenario::Scenario;
