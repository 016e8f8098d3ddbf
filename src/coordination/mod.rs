//! Multi-robot coordination in continuous time: timed motions, exact closest approach between
//! robots, and the algebraic connectivity λ2 of the team's communication graph. Pure, no I/O.

pub(crate) mod ccbs;
pub(crate) mod connectivity;
pub(crate) mod detour;
pub(crate) mod history;
pub(crate) mod motion;
pub(crate) mod prioritized;
pub(crate) mod safe_intervals;
pub(crate) mod separation;
pub(crate) mod sipp;

pub use ccbs::{plan_ccbs, CcbsSettings, ACTION_SPLIT_EXPANSIONS};
pub use connectivity::{best_relay_link, connectivity, Connectivity, RelaySuggestion};
pub use motion::{closest_approach, ClosestApproach, Motion, TimedPoint};
pub use prioritized::{plan_fleet, FleetMember, FleetOutcome, FleetSettings, SequencePolicy};
