//! Multi-robot coordination in continuous time: timed motions, exact closest approach between
//! robots, and the algebraic connectivity λ2 of the team's communication graph. Pure, no I/O.

pub mod ccbs;
pub mod connectivity;
pub mod detour;
pub mod history;
pub mod motion;
pub mod prioritized;
pub mod safe_intervals;
pub mod separation;
pub mod sipp;

pub use connectivity::{best_relay_link, connectivity, Connectivity, RelaySuggestion};
pub use motion::{closest_approach, ClosestApproach, Motion, TimedPoint};
