//! The HTTP handlers, one file per resource. Handlers are thin: decode, check limits, hand the
//! work to the planning pool, translate the result.

pub mod docs;
pub mod events;
pub mod health;
pub mod maps;
pub mod plan;
pub mod reservations;
pub mod workbench;
