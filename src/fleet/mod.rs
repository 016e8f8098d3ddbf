//! The fleet manager: one robot at a time booked into its map's shared schedule, replacing its
//! own previous reservation; releases, expiry and pruning; replays of idempotent requests. It
//! works on the [`ReservationStore`] it is given, reads the time from an injected [`Clock`] and
//! knows nothing of HTTP: the edges translate requests into [`Booking`]s and [`FleetError`]s into
//! their answers.
//!
//! Bookings and releases on one map are serialised, from reading the active reservations until
//! the new one is committed, so no two granted reservations conflict: within a process by
//! [`MapLocks`], among the processes sharing a store by the store's lease on the map
//! ([`ReservationStore::lease_map`]). Different maps proceed in parallel, and reads never wait
//! for a plan in progress.

mod booking;
mod clock;
mod error;
mod idempotency;
mod kept_index;
mod locks;
mod progress;
#[cfg(test)]
mod test_floor;

use std::time::{Duration, Instant};

pub use booking::{AnswerResult, Booked, Booking, DEPARTURE_LEAD};
pub use clock::{micros_in, micros_of, seconds_between, Clock, ManualClock, SystemClock};
pub use error::FleetError;
pub use idempotency::{IdempotencyKey, RecordedAnswer};
pub use kept_index::KeptIndexes;
pub use locks::MapLocks;
pub use progress::{
    come_too_close, ProgressReport, Progressed, FUTURE_TOLERANCE, MIN_POSITION_TOLERANCE, ON_TIME_SECONDS,
    UNTIL_FURTHER_NOTICE,
};

use crate::store::{
    MapLease, Micros, Release, Reservation, ReservationFilter, ReservationStatus, ReservationStore,
    ScheduleEvent, StoreError,
};

/// Where the fleet manager reports how long each store operation took.
pub trait StoreLatency: Send + Sync {
    fn observe(&self, operation: &'static str, elapsed: Duration);
}

/// Rows deleted per pruning transaction.
const PRUNE_BATCH: usize = 500;
/// How long a release waits for another replica's lease on its map.
const RELEASE_LEASE_WAIT: Duration = Duration::from_secs(10);

/// The fleet manager at work on `store` at `clock`'s time.
#[derive(Clone, Copy)]
pub struct Fleet<'a> {
    pub store: &'a dyn ReservationStore,
    pub clock: &'a dyn Clock,
    pub latency: &'a dyn StoreLatency,
    /// The reservation index of each map, kept between bookings.
    pub indexes: &'a KeptIndexes,
}

impl Fleet<'_> {
    /// Now, microseconds since the Unix epoch.
    pub fn now(&self) -> Micros {
        self.clock.now()
    }

    /// Runs `operation` on the store and reports its latency under `name`.
    pub fn timed<T>(
        &self,
        name: &'static str,
        operation: impl FnOnce(&dyn ReservationStore) -> Result<T, StoreError>,
    ) -> Result<T, FleetError> {
        let started = Instant::now();
        let outcome = operation(self.store);
        self.latency.observe(name, started.elapsed());
        Ok(outcome?)
    }

    /// Reservations active now matching `filter`, ordered by `created_at` then id.
    pub fn list(&self, filter: &ReservationFilter) -> Result<Vec<Reservation>, FleetError> {
        self.timed("list", |store| store.list(filter, self.now()))
    }

    /// Reservations active now, all maps.
    pub fn count_active(&self) -> Result<u64, FleetError> {
        self.timed("count_active", |store| store.count_active(self.now()))
    }

    /// Leases `map_id`'s schedule from the store (other replicas), waiting at most until `until`.
    pub fn lease(&self, map_id: &str, until: Option<Instant>) -> Result<MapLease, FleetError> {
        self.timed("lease_map", |store| store.lease_map(map_id, until))
    }

    /// Ends the active reservation `id` of map `map_id` now with `status` (Completed or
    /// Cancelled); call under the map's lock.
    pub fn release(
        &self,
        map_id: &str,
        id: &str,
        status: ReservationStatus,
    ) -> Result<Reservation, FleetError> {
        let _lease = self.lease(map_id, Some(Instant::now() + RELEASE_LEASE_WAIT))?;
        match self.timed("release", |store| store.release(id, status, self.now()))? {
            Release::Released(reservation) => Ok(reservation),
            Release::AlreadyEnded(reservation) => Err(FleetError::AlreadyEnded {
                id: reservation.id,
                status: reservation.status,
            }),
            Release::NotFound => Err(FleetError::UnknownReservation { id: id.to_owned() }),
        }
    }

    /// Records in their maps' change streams the expiries of every reservation whose time ran
    /// out by now; returns how many.
    pub fn record_expiries(&self) -> Result<usize, FleetError> {
        let now = self.now();
        self.timed("record_expiries", |store| {
            let mut total = 0;
            loop {
                let recorded = store.record_expiries(now, PRUNE_BATCH)?;
                total += recorded;
                if recorded < PRUNE_BATCH {
                    return Ok(total);
                }
            }
        })
    }

    /// The events of `map_id`'s change stream after sequence number `after`, at most `limit`.
    pub fn events_after(
        &self,
        map_id: &str,
        after: i64,
        limit: usize,
    ) -> Result<Vec<ScheduleEvent>, FleetError> {
        self.timed("events_after", |store| store.events_after(map_id, after, limit))
    }

    /// Deletes reservations ended more than `retention` ago and idempotency answers older than
    /// `idempotency`, in short batches; returns how many rows went.
    pub fn prune(&self, retention: Duration, idempotency: Duration) -> Result<usize, FleetError> {
        let now = self.now();
        let (ended_before, idempotency_before) = (
            now.saturating_sub(micros_in(retention)),
            now.saturating_sub(micros_in(idempotency)),
        );
        self.timed("prune", |store| {
            let mut total = 0;
            loop {
                let deleted = store.prune(ended_before, idempotency_before, PRUNE_BATCH)?;
                total += deleted;
                if deleted < PRUNE_BATCH {
                    return Ok(total);
                }
            }
        })
    }
}
