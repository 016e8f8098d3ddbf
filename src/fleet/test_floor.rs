//! A room to book robots in, for the fleet manager's unit tests: an in-memory store and a
//! manual clock.

use std::time::Duration;

use super::{
    AnswerResult, Booked, Booking, Fleet, FleetError, KeptIndexes, ManualClock, RecordedAnswer, StoreLatency,
};
use crate::deadline::Deadline;
use crate::geometry::Point;
use crate::planner::RequestSpaces;
use crate::scenario::{Algorithm, Bounds, Parameters, Workspace};
use crate::store::sqlite::SqliteStore;
use crate::store::{Reservation, ReservationStore, ReservedRobot};

struct Unobserved;

impl StoreLatency for Unobserved {
    fn observe(&self, _operation: &'static str, _elapsed: Duration) {}
}

/// An empty 20 m room, a fresh store and a clock stopped at 1000 s after the epoch.
pub struct Floor {
    pub store: SqliteStore,
    pub clock: ManualClock,
    pub workspace: std::sync::Arc<Workspace>,
    pub indexes: KeptIndexes,
}

impl Floor {
    pub fn new() -> Self {
        Self {
            store: SqliteStore::open(":memory:").unwrap(),
            clock: ManualClock::at(1_000_000_000),
            indexes: KeptIndexes::new(16),
            workspace: Workspace {
                bounds: Bounds {
                    min: Point::new(0.0, 0.0),
                    max: Point::new(20.0, 20.0),
                },
                obstacles: Vec::new(),
            }
            .into(),
        }
    }

    pub fn fleet(&self) -> Fleet<'_> {
        Fleet {
            store: &self.store,
            clock: &self.clock,
            latency: &Unobserved,
            indexes: &self.indexes,
        }
    }

    pub fn book(&self, booking: Booking) -> Result<Booked, FleetError> {
        let answer = |reservation: &Reservation| -> AnswerResult {
            Ok(RecordedAnswer {
                status: 201,
                body: reservation.id.clone(),
            })
        };
        self.fleet().book(
            &RequestSpaces::new(),
            &self.workspace,
            booking,
            &Deadline::none(),
            1_000,
            answer,
        )
    }

    pub fn created(&self, booking: Booking) -> Reservation {
        match self.book(booking) {
            Ok(Booked::Created { reservation_id, .. }) => self.store.get(&reservation_id).unwrap().unwrap(),
            other => panic!("not created: {other:?}"),
        }
    }
}

pub fn booking(fleet: &str, robot: &str, start: [f64; 2], goal: [f64; 2], hold_at_goal: f64) -> Booking {
    Booking {
        map_id: "room".to_owned(),
        fleet: fleet.to_owned(),
        robot: ReservedRobot {
            id: robot.to_owned(),
            start: Point::new(start[0], start[1]),
            goal: Point::new(goal[0], goal[1]),
            radius: 0.2,
            speed: 1.0,
        },
        depart_at: None,
        algorithm: Algorithm::default(),
        parameters: Parameters::default(),
        hold_at_goal,
        horizon: 60.0,
        idempotency: None,
        idempotency_not_before: 0,
        max_active: 10,
    }
}
