//! Why the fleet manager refused or failed a request: the facts, for the edges to word.

use crate::error::PlanError;
use crate::geometry::Point;
use crate::planner::reservation::{ConflictCause, Unreachable};
use crate::store::{Micros, Reservation, ReservationStatus, StoreError};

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
    #[error("{cause}")]
    Unreachable { robot: String, cause: Unreachable },
    /// No conflict-free plan within the horizon; `blocking` are the active reservations whose
    /// space-time touches the robot's direct route.
    #[error("{cause}")]
    Conflict {
        cause: ConflictCause,
        blocking: Vec<Reservation>,
    },
    /// The caller's answer to record for the idempotency key could not be made.
    #[error("the answer to record could not be made: {0}")]
    Answer(Box<dyn std::error::Error + Send + Sync>),
    /// No reservation has this id (or it was pruned).
    #[error("no reservation has id {id}")]
    UnknownReservation { id: String },
    /// A progress report from more than the tolerated clock skew ahead of now (microseconds
    /// since the epoch).
    #[error("the report's time lies {} s ahead of the server's clock", (*at - *now) as f64 / 1e6)]
    ProgressInFuture { at: Micros, now: Micros },
    /// A progress report from before the reservation was made.
    #[error("the report's time lies before the reservation was made")]
    ProgressBeforeReservation { at: Micros, created_at: Micros },
    /// The reported position is farther than `tolerance` metres from the reserved route
    /// (`nearest` is its nearest point, `distance` away).
    #[error(
        "the position [{:.3}, {:.3}] is {distance:.3} m from the reserved route (nearest point \
         [{:.3}, {:.3}]), more than the {tolerance} m tolerated; book a new route from there",
        position.x,
        position.y,
        nearest.x,
        nearest.y
    )]
    OffRoute {
        position: Point,
        nearest: Point,
        distance: f64,
        tolerance: f64,
    },
    /// A robot reported `reached` farther than `tolerance` metres from its goal.
    #[error(
        "the position [{:.3}, {:.3}] is more than {tolerance} m from the goal [{:.3}, {:.3}]",
        position.x,
        position.y,
        goal.x,
        goal.y
    )]
    NotAtGoal {
        position: Point,
        goal: Point,
        tolerance: f64,
    },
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
