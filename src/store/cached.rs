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
//! A store that other processes write too (PostgreSQL with several replicas) gives each map's
//! version, the sequence number of the last event of its change stream
//! ([`ReservationStore::schedule_version`]): a kept set remembers the version it reflects (read
//! at, or brought to by this process's own write when the version moved by exactly that write's
//! events), and a read first asks the store for the map's version. When another process wrote
//! since, the set catches up by applying the events after its version in order (each carries
//! the reservation as the change left it, so applying one again changes nothing); a set too far
//! behind, or whose events are no longer all kept, is read again whole. A store with one writer
//! answers `None` and is never asked again.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use super::{
    EventKind, IdempotencyRecord, MapLease, Micros, Release, Reservation, ReservationFilter,
    ReservationStatus, ReservationStore, ScheduleEvent, StoreError,
};
use crate::scenario::Workspace;

/// Maps whose active sets are kept at most; beyond, the kept sets are dropped and read again.
const MAX_MAPS: usize = 4096;
/// Most events a kept set catches up by; one further behind is read again whole.
const MAX_CATCH_UP: usize = 256;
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
    set: Vec<Arc<Reservation>>,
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
        if let Some(replaced) = replaces {
            set.retain(|kept| kept.id != replaced);
        }
        put(set, reservation);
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

    /// After this process wrote `map_id` once, adding `written` events: its kept set reflects
    /// `after` if it reflected the version just before (`after - written`). Otherwise another
    /// process wrote too: the set keeps its version and catches up at the next read (this
    /// write's events among the others').
    fn advance(&mut self, map_id: &str, after: Option<i64>, written: i64) {
        let Some(kept) = self.maps.get_mut(map_id) else {
            return;
        };
        match (kept.version, after) {
            (None, None) => {}
            (Some(before), Some(after)) if before.checked_add(written) == Some(after) => {
                kept.version = Some(after);
            }
            (Some(_), Some(_)) => {}
            _ => {
                self.maps.remove(map_id);
            }
        }
    }
}

/// Puts `reservation` in `set` in the store's order (replacing one of the same id), or takes
/// it out when its status ended it.
fn put(set: &mut Vec<Arc<Reservation>>, reservation: &Reservation) {
    set.retain(|kept| kept.id != reservation.id);
    if reservation.status != ReservationStatus::Active {
        return;
    }
    let at =
        set.partition_point(|kept| (kept.created_at, &kept.id) < (reservation.created_at, &reservation.id));
    set.insert(at, Arc::new(reservation.clone()));
}

/// Applies `events`, the change stream after `version`, to `set`; the version reached, or `None`
/// when they do not follow on from `version` one by one up to at least `wanted`.
fn catch_up(
    set: &mut Vec<Arc<Reservation>>,
    version: i64,
    wanted: i64,
    events: &[ScheduleEvent],
) -> Option<i64> {
    let follows = (version + 1..)
        .zip(events)
        .all(|(next, event)| event.sequence == next);
    let reached = events.last().map_or(version, |event| event.sequence);
    if !follows || reached < wanted {
        return None;
    }
    for event in events {
        // An expiry changes no document; the set filters by time.
        if event.kind != EventKind::Expired {
            put(set, &event.reservation);
        }
    }
    Some(reached)
}

impl<S: ReservationStore> ActiveSetCache<S> {
    /// Applies a successful write of `map_id` that added `written` events to the kept set (by
    /// `apply`) and brings its version along; with a versioned store, the version is asked for
    /// after the write.
    fn wrote(&self, map_id: &str, written: usize, apply: impl FnOnce(&mut Kept)) {
        let after = self.inner.schedule_version(map_id);
        let mut kept = self.kept();
        apply(&mut kept);
        match after {
            Ok(after) => kept.advance(map_id, after, i64::try_from(written).unwrap_or(i64::MAX)),
            Err(_) => {
                kept.maps.remove(map_id);
            }
        }
    }
}

/// The reservations of a kept set active at `now`; those expired longer than [`KEEP_EXPIRED`]
/// ago leave the set.
fn active_in(set: &mut Vec<Arc<Reservation>>, now: Micros) -> Vec<Arc<Reservation>> {
    set.retain(|reservation| reservation.expires_at > now.saturating_sub(KEEP_EXPIRED));
    set.iter()
        .filter(|reservation| reservation.is_active_at(now))
        .cloned()
        .collect()
}

impl<S: ReservationStore> ReservationStore for ActiveSetCache<S> {
    fn save_map(&self, map_id: &str, workspace: &Workspace, registered_at: Micros) -> Result<(), StoreError> {
        self.inner.save_map(map_id, workspace, registered_at)
    }

    fn load_map(&self, map_id: &str) -> Result<Option<Workspace>, StoreError> {
        self.inner.load_map(map_id)
    }

    fn active_on_map(&self, map_id: &str, now: Micros) -> Result<Vec<Arc<Reservation>>, StoreError> {
        // The version before the set: a write between the two reads makes the kept set look
        // older than it is (read again next time), never newer.
        let version = self.inner.schedule_version(map_id)?;
        let (generation, behind) = {
            let mut kept = self.kept();
            let mut behind = None;
            if let Some(KeptSet {
                version: kept_version,
                set,
            }) = kept.maps.get_mut(map_id)
            {
                if *kept_version == version {
                    return Ok(active_in(set, now));
                }
                match (*kept_version, version) {
                    (Some(have), Some(wanted))
                        if have < wanted
                            && wanted - have <= i64::try_from(MAX_CATCH_UP).unwrap_or(i64::MAX) =>
                    {
                        behind = Some((have, wanted));
                    }
                    _ => {
                        kept.maps.remove(map_id);
                    }
                }
            }
            (kept.generation, behind)
        };
        if let Some((have, wanted)) = behind {
            let events = self.inner.events_after(map_id, have, MAX_CATCH_UP)?;
            let mut kept = self.kept();
            if kept.generation == generation {
                if let Some(KeptSet { version, set }) = kept.maps.get_mut(map_id) {
                    if *version == Some(have) {
                        if let Some(reached) = catch_up(set, have, wanted, &events) {
                            *version = Some(reached);
                            return Ok(active_in(set, now));
                        }
                    }
                }
            }
            kept.maps.remove(map_id);
        }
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
            Ok(()) => self.wrote(&reservation.map_id, 1 + usize::from(replaces.is_some()), |kept| {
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
                self.wrote(&reservation.map_id, 1, |kept| kept.apply_release(reservation));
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
            Ok(()) => self.wrote(&first.map_id, revised.len(), |kept| {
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
    use crate::store::ReservationFilter;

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

    /// The reservation step `index`, a `Step::Insert` of `robot` on `map` at `created` lasting
    /// `life` seconds, adds.
    fn step_reservation(index: usize, map: u8, robot: u8, created: Micros, life: u8) -> Reservation {
        let mut new = reservation(
            &format!("r{index}"),
            "fleet",
            &format!("robot-{robot}"),
            created,
            created + i64::from(life) * SECOND,
        );
        new.map_id = map_name(map);
        new
    }

    /// The id of the reservation of `new`'s robot active on its map in `store` when `new` is
    /// created: the one a replacement ends.
    fn own_active(store: &impl ReservationStore, new: &Reservation) -> Option<String> {
        store
            .active_on_map(&new.map_id, new.created_at)
            .expect("read")
            .into_iter()
            .find(|active| active.robot.id == new.robot.id)
            .map(|active| active.id.clone())
    }

    fn release_status(complete: bool) -> ReservationStatus {
        if complete {
            ReservationStatus::Completed
        } else {
            ReservationStatus::Cancelled
        }
    }

    /// One database written by several processes, as PostgreSQL is: every replica's store
    /// shares it and answers the map's version (its last event's sequence number).
    #[derive(Debug, Clone)]
    struct Shared(std::sync::Arc<SqliteStore>);

    impl ReservationStore for Shared {
        fn save_map(&self, map_id: &str, workspace: &Workspace, at: Micros) -> Result<(), StoreError> {
            self.0.save_map(map_id, workspace, at)
        }
        fn load_map(&self, map_id: &str) -> Result<Option<Workspace>, StoreError> {
            self.0.load_map(map_id)
        }
        fn active_on_map(&self, map_id: &str, now: Micros) -> Result<Vec<Arc<Reservation>>, StoreError> {
            self.0.active_on_map(map_id, now)
        }
        fn list(&self, filter: &ReservationFilter, now: Micros) -> Result<Vec<Reservation>, StoreError> {
            self.0.list(filter, now)
        }
        fn get(&self, id: &str) -> Result<Option<Reservation>, StoreError> {
            self.0.get(id)
        }
        fn insert(
            &self,
            reservation: &Reservation,
            replaces: Option<&str>,
            idempotency: Option<&IdempotencyRecord>,
        ) -> Result<(), StoreError> {
            self.0.insert(reservation, replaces, idempotency)
        }
        fn release(&self, id: &str, status: ReservationStatus, at: Micros) -> Result<Release, StoreError> {
            self.0.release(id, status, at)
        }
        fn revise(&self, revised: &[(Reservation, EventKind)], at: Micros) -> Result<(), StoreError> {
            self.0.revise(revised, at)
        }
        fn events_after(
            &self,
            map_id: &str,
            after: i64,
            limit: usize,
        ) -> Result<Vec<ScheduleEvent>, StoreError> {
            self.0.events_after(map_id, after, limit)
        }
        fn record_expiries(&self, now: Micros, batch: usize) -> Result<usize, StoreError> {
            self.0.record_expiries(now, batch)
        }
        fn idempotency(
            &self,
            scope: &str,
            key: &str,
            not_before: Micros,
        ) -> Result<Option<IdempotencyRecord>, StoreError> {
            self.0.idempotency(scope, key, not_before)
        }
        fn prune(
            &self,
            ended_before: Micros,
            idempotency_before: Micros,
            batch: usize,
        ) -> Result<usize, StoreError> {
            self.0.prune(ended_before, idempotency_before, batch)
        }
        fn count_active(&self, now: Micros) -> Result<u64, StoreError> {
            self.0.count_active(now)
        }
        fn schedule_version(&self, map_id: &str) -> Result<Option<i64>, StoreError> {
            self.0.last_event(map_id).map(Some)
        }
    }

    /// One step of two replicas' history on one shared database.
    #[derive(Debug, Clone)]
    enum ReplicaStep {
        /// As [`Step`], through replica `via` (0 or 1).
        Step { via: u8, step: Step },
        /// A progress report through replica `via`: the `nth` reservation inserted, active at
        /// `at` seconds, its hold ended `shift` seconds later.
        Revise { via: u8, nth: u8, at: u8, shift: u8 },
        /// Expiries recorded up to `at` seconds (a replica's sweep).
        Expiries { at: u8 },
        /// Reservations ended and events made before `before` seconds (then now) pruned.
        Prune { before: u8 },
    }

    fn replica_step() -> impl Strategy<Value = ReplicaStep> {
        prop_oneof![
            6 => (0..2u8, step()).prop_map(|(via, step)| ReplicaStep::Step { via, step }),
            1 => (0..2u8, 0..30u8, 0..60u8, 1..20u8).prop_map(|(via, nth, at, shift)| ReplicaStep::Revise { via, nth, at, shift }),
            1 => (0..60u8).prop_map(|at| ReplicaStep::Expiries { at }),
            1 => (0..60u8).prop_map(|before| ReplicaStep::Prune { before }),
        ]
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
                        let new = step_reservation(index, map, robot, tick(at), life);
                        let replaces = if replace { own_active(&plain, &new) } else { None };
                        let a = plain.insert(&new, replaces.as_deref(), None).map_err(|e| e.to_string());
                        let b = cached.insert(&new, replaces.as_deref(), None).map_err(|e| e.to_string());
                        prop_assert_eq!(&a, &b);
                        if a.is_ok() {
                            inserted.push(new.id);
                        }
                    }
                    Step::Release { nth, at, complete } => {
                        let Some(id) = inserted.get(usize::from(nth)) else { continue };
                        let status = release_status(complete);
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

        /// Two replicas, each with its own kept sets, on one database that both write (and sweep
        /// and prune): every active set either reads equals the database's own answer, whichever
        /// replica wrote last, however far behind its kept set was.
        #[test]
        fn replicas_sharing_a_database_answer_as_the_database(steps in prop::collection::vec(replica_step(), 1..80)) {
            let mut clock = 0u8;
            let mut tick = |at: u8| {
                clock = clock.max(at);
                i64::from(clock) * SECOND
            };
            let database = std::sync::Arc::new(SqliteStore::open(":memory:").expect("in-memory database"));
            let replicas = [
                ActiveSetCache::new(Shared(database.clone())),
                ActiveSetCache::new(Shared(database.clone())),
            ];
            let mut inserted: Vec<String> = Vec::new();
            for (index, step) in steps.into_iter().enumerate() {
                match step {
                    ReplicaStep::Step { via, step } => {
                        let replica = &replicas[usize::from(via)];
                        match step {
                            Step::Insert { map, robot, at, life, replace } => {
                                let new = step_reservation(index, map, robot, tick(at), life);
                                let replaces = if replace { own_active(replica, &new) } else { None };
                                if replica.insert(&new, replaces.as_deref(), None).is_ok() {
                                    inserted.push(new.id);
                                }
                            }
                            Step::Release { nth, at, complete } => {
                                let Some(id) = inserted.get(usize::from(nth)) else { continue };
                                let status = release_status(complete);
                                replica.release(id, status, tick(at)).expect("release");
                            }
                            Step::Read { map, at } => {
                                let at = tick(at);
                                let expected = database.active_on_map(&map_name(map), at).expect("read");
                                prop_assert_eq!(replica.active_on_map(&map_name(map), at).expect("read"), expected);
                            }
                        }
                    }
                    ReplicaStep::Revise { via, nth, at, shift } => {
                        let Some(id) = inserted.get(usize::from(nth)) else { continue };
                        let at = tick(at);
                        let Some(mut revised) = database.get(id).expect("get") else { continue };
                        if !revised.is_active_at(at) {
                            continue;
                        }
                        revised.expires_at += i64::from(shift) * SECOND;
                        replicas[usize::from(via)]
                            .revise(&[(revised, EventKind::Progress)], at)
                            .expect("revise");
                    }
                    ReplicaStep::Expiries { at } => {
                        replicas[0].record_expiries(tick(at), 100).expect("expiries");
                    }
                    ReplicaStep::Prune { before } => {
                        // As a server prunes: what ended before now (reads come later).
                        replicas[1].prune(tick(before), 0, 1000).expect("prune");
                    }
                }
            }
            let end = tick(0);
            for replica in &replicas {
                for map in 0..2 {
                    let expected = database.active_on_map(&map_name(map), end).expect("read");
                    prop_assert_eq!(replica.active_on_map(&map_name(map), end).expect("read"), expected);
                }
            }
        }
    }
}
