//! The reservation suite (`tests/reservation_suite/`) on the embedded SQLite store: every server
//! a private in-memory database.

#[allow(dead_code)] // shared with tests/api.rs, which uses all of it
mod api_support;
mod common;
#[allow(dead_code)] // helpers the PostgreSQL binary's replica tests use too
mod reservation_suite;

use fleetplan::api::ServeConfig;

/// The configuration of the suite's servers: [`api_support::config`] (SQLite in memory).
fn backend_config(change: impl FnOnce(&mut ServeConfig)) -> ServeConfig {
    api_support::config(change)
}
