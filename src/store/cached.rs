//! The active reservations of each map kept in memory in front of a store. Every reservation
//! request reads its map's whole active set; decoding it from the database on each request was a
//! quarter of a reservation's CPU time with 100 active (SQLite), and most of a booking's store
//! time on PostgreSQL.
//!
//! Reads of the active set are answered from memory after the first; writes go to the store
//! first and, once durable, are applied to the kept set (a failed write drops the map's set, to
//! be read again). A set read from the store is kept only when no write was applied while it was
//! read (a generation count), and applying a write twice changes nothing, so a write racing a
//! first read is never lost. Everything else is passed through.
//!
//! A store that other processes write too (PostgreSQL with several replicas) numbers each map's
//! writes ([`ReservationStore::schedule_version`]): a kept set remembers the version it was read
//! at (or brought to by this process's own write, when the version moved by exactly that one),
//! and a read first asks the store for the map's version, reading the whole set again when
//! another process wrote since. A store with one writer answers `None` and is never asked again.

use std::collections::HashMap;
use std::sync::{Mutex, MutexGuard, PoisonError};

use super::{
    EventKind, IdempotencyRecord, MapLease, Micros, Release, Reservation, ReservationFilter,
    ReservationStatus, ReservationStore, ScheduleEvent, StoreError,
};
use crate::scenario::Workspace;

/// Maps whose active sets are kept at most; beyond, the kept sets are dropped and read again.
const MAX_MAPS: usize = 4096;
/// How long an expired reservation stays in a kept set, microseconds: reads at a `now` that a
/// clock stepped back by up to this still see it active, as the store would.
const KEEP_EXPIRED: Micros = 60_000_000;

/// A [`ReservationStore`] with each map's active reservations kept in memory.
#[derive(Debug)]
pub struct ActiveSetCache<S> {
    inner: S,
    kept: Mutex<Kept>,
}

#[derive(Debug, Default)]
struct Kept {
    /// Writes applied so far (any map).
    generation: u64,
    /// Per map, its reservations that were active when last looked at, ordered by `created_at`
    /// then id (the store's order), and the map's schedule version they reflect.
    maps: HashMap<String, KeptSet>,
}

#[derive(Debug)]
struct KeptSet {
    /// [`ReservationStore::schedule_version`] when read (or after this process's last write).
    version: Option<i64>,
    set: Vec<Reservation>,
}

impl<S: ReservationStore> ActiveSetCache<S> {
    /// `inner` must be the only writer of its database, or number its maps' writes
    /// ([`ReservationStore::schedule_version`]).
    pub fn new(inner: S) -> Self {
        Self {
            inner,
            kept: Mutex::new(Kept::default()),
        }
    }

    fn kept(&self) -> MutexGuard<'_, Kept> {
        self.kept.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl Kept {
    /// Puts `reservation` in its map's kept set (replacing one of the same id) and ends
    /// `replaces` there.
    fn apply_insert(&mut self, reservation: &Reservation, replaces: Option<&str>) {
        self.generation += 1;
        let Some(KeptSet { set, .. }) = self.maps.get_mut(&reservation.map_id) else {
            return;
        };
        set.retain(|kept| kept.id != reservation.id && Some(kept.id.as_str()) != replaces);
        if reservation.status != ReservationStatus::Active {
            return;
        }
        let at = set
            .partition_point(|kept| (kept.created_at, &kept.id) < (reservation.created_at, &reservation.id));
        set.insert(at, reservation.clone());
    }

    /// Takes `reservation`, as a release found or left it, out of its map's kept set when its
    /// status ended it (one that only expired stays until it is [`KEEP_EXPIRED`] old).
    fn apply_release(&mut self, reservation: &Reservation) {
        self.generation += 1;
        if reservation.status == ReservationStatus::Active {
            return;
        }
        if let Some(KeptSet { set, .. }) = self.maps.get_mut(&reservation.map_id) {
            set.retain(|kept| kept.id != reservation.id);
        }
    }

    /// After this process wrote `map_id` once: its kept set reflects `after` if it reflected the
    /// version just before (`after - 1`); else another process wrote too, and the set goes.
    fn advance(&mut self, map_id: &str, after: Option<i64>) {
        let Some(kept) = self.maps.get_mut(map_id) else {
            return;
        };
        match (kept.version, after) {
            (None, None) => {}
            (Some(before), Some(after)) if before.checked_add(1) == Some(after) => {
                kept.version = Some(after);
            }
            _ => {
                self.maps.remove(map_id);
            }
        }
    }
}

impl<S: ReservationStore> ActiveSetCache<S> {
    /// Applies a successful write of `map_id` to the kept set (by `apply`) and brings its version
    /// along; with a versioned store, the version is asked for after the write.
    fn wrote(&self, map_id: &str, apply: impl FnOnce(&mut Kept)) {
        let after = self.inner.schedule_version(map_id);
        let mut kept = self.kept();
        apply(&mut kept);
        match after {
            Ok(after) => kept.advance(map_id, after),
            Err(_) => {
                kept.maps.remove(map_id);
            }
        }
    }
}

impl<S: ReservationStore> ReservationStore for ActiveSetCache<S> {
    fn save_map(&self, map_id: &str, workspace: &Workspace, registered_at: Micros) -> Result<(), StoreError> {
        self.inner.save_map(map_id, workspace, registered_at)
    }

    fn load_map(&self, map_id: &str) -> Result<Option<Workspace>, StoreError> {
        self.inner.load_map(map_id)
    }

    fn active_on_map(&self, map_id: &str, now: Micros) -> Result<Vec<Reservation>, StoreError> {
        // The version before the set: a write between the two reads makes the kept set look
        // older than it is (read again next time), never newer.
        let version = self.inner.schedule_version(map_id)?;
        let generation = {
            let mut kept = self.kept();
            if let Some(KeptSet {
                version: kept_version,
                set,
            }) = kept.maps.get_mut(map_id)
            {
                if *kept_version == version {
                    set.retain(|reservation| reservation.expires_at > now.saturating_sub(KEEP_EXPIRED));
                    return Ok(set
                        .iter()
                        .filter(|reservation| reservation.is_active_at(now))
                        .cloned()
                        .collect());
                }
                kept.maps.remove(map_id);
            }
            kept.generation
        };
        let read = self.inner.active_on_map(map_id, now)?;
        let mut kept = self.kept();
        if kept.generation == generation {
            if kept.maps.len() >= MAX_MAPS {
                kept.maps.clear();
            }
            kept.maps.insert(
                map_id.to_owned(),
                KeptSet {
                    version,
                    set: read.clone(),
                },
            );
        }
        Ok(read)
    }

    fn list(&self, filter: &ReservationFilter, now: Micros) -> Result<Vec<Reservation>, StoreError> {
        self.inner.list(filter, now)
    }

    fn get(&self, id: &str) -> Result<Option<Reservation>, StoreError> {
        self.inner.get(id)
    }

    fn insert(
        &self,
        reservation: &Reservation,
        replaces: Option<&str>,
        idempotency: Option<&IdempotencyRecord>,
    ) -> Result<(), StoreError> {
        let written = self.inner.insert(reservation, replaces, idempotency);
        match &written {
            Ok(()) => self.wrote(&reservation.map_id, |kept| {
                kept.apply_insert(reservation, replaces)
            }),
            Err(_) => {
                let mut kept = self.kept();
                kept.generation += 1;
                kept.maps.remove(&reservation.map_id);
            }
        }
        written
    }

    fn release(&self, id: &str, status: ReservationStatus, at: Micros) -> Result<Release, StoreError> {
        let released = self.inner.release(id, status, at);
        match &released {
            Ok(Release::Released(reservation)) => {
                self.wrote(&reservation.map_id, |kept| kept.apply_release(reservation));
            }
            // Nothing written: the version did not move.
            Ok(Release::AlreadyEnded(reservation)) => self.kept().apply_release(reservation),
            Ok(Release::NotFound) => {}
            Err(_) => {
                let mut kept = self.kept();
                kept.generation += 1;
                kept.maps.clear();
            }
        }
        released
    }

    fn revise(&self, revised: &[(Reservation, EventKind)], at: Micros) -> Result<(), StoreError> {
        let Some((first, _)) = revised.first() else {
            return Ok(());
        };
        let written = self.inner.revise(revised, at);
        match &written {
            Ok(()) => self.wrote(&first.map_id, |kept| {
                for (reservation, _) in revised {
                    kept.apply_insert(reservation, None);
                }
            }),
            Err(_) => {
                let mut kept = self.kept();
                kept.generation += 1;
                kept.maps.remove(&first.map_id);
            }
        }
        written
    }

    fn events_after(&self, map_id: &str, after: i64, limit: usize) -> Result<Vec<ScheduleEvent>, StoreError> {
        self.inner.events_after(map_id, after, limit)
    }

    /// Expiries change no reservation's document or status: the kept sets stay as they are.
    fn record_expiries(&self, now: Micros, batch: usize) -> Result<usize, StoreError> {
        self.inner.record_expiries(now, batch)
    }

    fn idempotency(
        &self,
        scope: &str,
        key: &str,
        not_before: Micros,
    ) -> Result<Option<IdempotencyRecord>, StoreError> {
        self.inner.idempotency(scope, key, not_before)
    }

    /// Deletes only reservations that ended, which no kept set holds once it is read again.
    fn prune(
        &self,
        ended_before: Micros,
        idempotency_before: Micros,
        batch: usize,
    ) -> Result<usize, StoreError> {
        self.inner.prune(ended_before, idempotency_before, batch)
    }

    fn count_active(&self, now: Micros) -> Result<u64, StoreError> {
        self.inner.count_active(now)
    }

    fn lease_map(&self, map_id: &str, until: Option<std::time::Instant>) -> Result<MapLease, StoreError> {
        self.inner.lease_map(map_id, until)
    }

    fn schedule_version(&self, map_id: &str) -> Result<Option<i64>, StoreError> {
        self.inner.schedule_version(map_id)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::store::sqlite::tests::{reservation, SECOND};
    use crate::store::sqlite::SqliteStore;

    /// One step of a random schedule history.
    #[derive(Debug, Clone)]
    enum Step {
        /// A reservation of robot `robot` on map `map` (0 or 1), created at `at` seconds and
        /// expiring `life` seconds later, replacing the robot's active one when `replace`.
        Insert {
            map: u8,
            robot: u8,
            at: u8,
            life: u8,
            replace: bool,
        },
        /// Cancels (or completes) the `nth` reservation inserted so far, at `at` seconds.
        Release { nth: u8, at: u8, complete: bool },
        /// Reads map `map`'s active set at `at` seconds.
        Read { map: u8, at: u8 },
    }

    fn step() -> impl Strategy<Value = Step> {
        prop_oneof![
            (0..2u8, 0..4u8, 0..60u8, 1..40u8, any::<bool>()).prop_map(|(map, robot, at, life, replace)| {
                Step::Insert {
                    map,
                    robot,
                    at,
                    life,
                    replace,
                }
            }),
            (0..30u8, 0..60u8, any::<bool>()).prop_map(|(nth, at, complete)| Step::Release {
                nth,
                at,
                complete
            }),
            (0..2u8, 0..60u8).prop_map(|(map, at)| Step::Read { map, at }),
        ]
    }

    fn map_name(map: u8) -> String {
        format!("map-{map}")
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Every answer of the cached store equals the plain store's after the same history
        /// (two separate in-memory databases), whatever the order of reads and writes, with a
        /// clock that never goes back (step times are raised to the latest so far).
        #[test]
        fn the_cached_store_answers_as_the_store(steps in prop::collection::vec(step(), 1..60)) {
            let mut clock = 0u8;
            let mut tick = |at: u8| {
                clock = clock.max(at);
                i64::from(clock) * SECOND
            };
            let plain = SqliteStore::open(":memory:").expect("in-memory database");
            let cached = ActiveSetCache::new(SqliteStore::open(":memory:").expect("in-memory database"));
            let mut inserted: Vec<String> = Vec::new();
            for (index, step) in steps.into_iter().enumerate() {
                match step {
                    Step::Insert { map, robot, at, life, replace } => {
                        let created = tick(at);
                        let mut new = reservation(
                            &format!("r{index}"),
                            "fleet",
                            &format!("robot-{robot}"),
                            created,
                            created + i64::from(life) * SECOND,
                        );
                        new.map_id = map_name(map);
                        let replaces = if replace {
                            plain
                                .active_on_map(&new.map_id, created)
                                .expect("read")
                                .into_iter()
                                .find(|active| active.robot.id == new.robot.id)
                                .map(|active| active.id)
                        } else {
                            None
                        };
                        let a = plain.insert(&new, replaces.as_deref(), None).map_err(|e| e.to_string());
                        let b = cached.insert(&new, replaces.as_deref(), None).map_err(|e| e.to_string());
                        prop_assert_eq!(&a, &b);
                        if a.is_ok() {
                            inserted.push(new.id);
                        }
                    }
                    Step::Release { nth, at, complete } => {
                        let Some(id) = inserted.get(usize::from(nth)) else { continue };
                        let status = if complete { ReservationStatus::Completed } else { ReservationStatus::Cancelled };
                        let at = tick(at);
                        let a = plain.release(id, status, at).expect("release");
                        let b = cached.release(id, status, at).expect("release");
                        prop_assert_eq!(a, b);
                    }
                    Step::Read { map, at } => {
                        let at = tick(at);
                        let a = plain.active_on_map(&map_name(map), at).expect("read");
                        let b = cached.active_on_map(&map_name(map), at).expect("read");
                        prop_assert_eq!(a, b);
                    }
                }
            }
        }
    }
}
