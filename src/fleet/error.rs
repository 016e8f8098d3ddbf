//! Why the fleet manager refused or failed a request: the facts, for the edges to word.

use crate::error::PlanError;
use crate::geometry::Point;
use crate::store::{Reservation, ReservationStatus, StoreError};

/// Errors of the fleet manager.
#[derive(Debug, thiserror::Error)]
pub enum FleetError {
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The idempotency key was first used with another request.
    #[error("the idempotency key {key:?} was first used with another request")]
    IdempotencyKeyReused { key: String },
    /// Planning outlasted its budget (milliseconds), or kept outlasting the departure lead.
    #[error("planning did not finish within the deadline of {budget_ms} ms")]
    DeadlineExceeded { budget_ms: u64 },
    /// The map already holds `active` reservations of other robots, its most.
    #[error("the map already holds {active} active reservations, its most")]
    MapFull { active: usize },
    /// A replacement must start where the robot is now (within `tolerance` metres of `position`,
    /// according to its active reservation `previous`).
    #[error(
        "robot {robot} is at [{:.3}, {:.3}] now according to its active reservation {previous}; a \
         replacement must start within {tolerance} m of there (or cancel that one first)",
        position.x,
        position.y
    )]
    ReplacementElsewhere {
        robot: String,
        position: Point,
        tolerance: f64,
        previous: String,
    },
    /// A stored reservation's trajectory is not a valid motion.
    #[error("stored reservation {reservation} has no valid trajectory")]
    CorruptTrajectory { reservation: String },
    /// The one-robot scenario built from the booking is refused; its fields are the scenario's
    /// (`robots[0].radius`, `robots[0].departure`, `parameters...`).
    #[error(transparent)]
    Plan(PlanError),
    /// No route joins the robot's start and goal on this map.
    #[error("{reason}")]
    Unreachable { reason: String },
    /// No conflict-free plan within the horizon; `blocking` are the active reservations whose
    /// space-time touches the robot's direct route.
    #[error("{reason}")]
    Conflict {
        reason: String,
        blocking: Vec<Reservation>,
    },
    /// The caller's answer to record for the idempotency key could not be made.
    #[error("the answer to record could not be made: {0}")]
    Answer(Box<dyn std::error::Error + Send + Sync>),
    /// No reservation has this id (or it was pruned).
    #[error("no reservation has id {id}")]
    UnknownReservation { id: String },
    /// The reservation already ended; `status` is how (`Active`: it expired).
    #[error("reservation {id} already {}", how_it_ended(*status))]
    AlreadyEnded { id: String, status: ReservationStatus },
}

fn how_it_ended(status: ReservationStatus) -> &'static str {
    match status {
        ReservationStatus::Active => "expired",
        ReservationStatus::Completed => "was completed",
        ReservationStatus::Cancelled => "was cancelled",
        ReservationStatus::Replaced => "was replaced",
    }
}
