//! Durable storage of the fleet manager's schedule: registered maps, space-time reservations and
//! idempotency records. Handlers talk to the [`ReservationStore`] trait only; [`open`] picks the
//! backend from the database name: [`sqlite::SqliteStore`] (embedded, one process) or
//! [`postgres::PostgresStore`] (several replicas sharing one schedule). The store knows nothing
//! of HTTP: an idempotency record keeps the first answer as an opaque status and body.
//!
//! Times are integers of microseconds since the Unix epoch ([`Micros`]): exact, ordered, and
//! free of the precision loss of `f64` seconds at today's epoch values. Trajectory times are
//! seconds from the reservation's departure.

pub(crate) mod cached;
mod migrations;
pub(crate) mod postgres;
pub(crate) mod sqlite;

pub use cached::ActiveSetCache;
pub use postgres::{is_postgres_url, PostgresStore};
pub use sqlite::SqliteStore;

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::coordination::motion::TimedPoint;
use crate::geometry::Point;
use crate::scenario::{Algorithm, Workspace};

/// Microseconds since the Unix epoch (UTC).
pub type Micros = i64;

/// What became of a reservation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReservationStatus {
    /// Holds its space-time until `expires_at`.
    Active,
    /// The robot arrived; what remained was released at `released_at`.
    Completed,
    /// Cancelled at `released_at`.
    Cancelled,
    /// A newer reservation of the same robot took its place at `released_at`.
    Replaced,
}

/// The robot a reservation is for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReservedRobot {
    pub id: String,
    pub start: Point,
    pub goal: Point,
    /// Metres.
    pub radius: f64,
    /// Metres per second.
    pub speed: f64,
}

/// One reservation as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reservation {
    /// Unique id (a UUID).
    pub id: String,
    pub map_id: String,
    pub fleet: String,
    pub robot: ReservedRobot,
    pub algorithm: Algorithm,
    pub created_at: Micros,
    /// When the robot leaves its start; it stands there from `created_at` until then.
    pub depart_at: Micros,
    /// Positions with times in seconds from `depart_at`, start to goal (waits included).
    #[serde(with = "timed_points")]
    pub trajectory: Vec<TimedPoint>,
    /// Seconds from `depart_at` to arrival at the goal.
    pub arrival_time: f64,
    /// End of the hold at the goal: the reservation's space-time ends here unless released earlier.
    pub expires_at: Micros,
    pub status: ReservationStatus,
    /// When a cancel, complete or replacement ended it early.
    pub released_at: Option<Micros>,
    /// The reservation of the same robot this one replaced, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replaces: Option<String>,
    /// Extra separation beyond the sum of radii this reservation was granted with, metres;
    /// later reservations keep the larger of theirs and this one.
    #[serde(default = "default_separation_margin")]
    pub separation_margin: f64,
    /// The robot's last progress report that changed this reservation, and what it changed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub progress: Option<ProgressRecord>,
    /// Another robot's report put this reservation in conflict with that robot's new route.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_risk: Option<AtRisk>,
}

/// What a robot reports doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProgressState {
    /// Driving its route.
    Moving,
    /// Standing still for a moment (a planned wait, or held up), then driving on.
    Waiting,
    /// At its goal.
    Reached,
    /// Stopped where it stands until further notice (a fault, an obstacle, an operator).
    Stopped,
}

/// What a progress report did to the robot's reservation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProgressOutcome {
    /// Where the reservation says, within the tolerance: nothing changed.
    OnTime,
    /// Late (or early): the rest of the route was moved in time by the delay.
    Shifted,
    /// At the goal: the hold at the goal starts at the report, the rest of the route is freed.
    Reached,
    /// The robot's disc is reserved where it stands until the reservation is replaced or ended.
    Stopped,
}

/// A progress report as kept in the reservation it changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProgressRecord {
    /// When the robot was there.
    pub at: Micros,
    pub position: Point,
    pub state: ProgressState,
    pub outcome: ProgressOutcome,
    /// Seconds behind the reserved trajectory at `at` (negative: ahead).
    pub delay: f64,
    /// Other active reservations the changed route conflicts with (each marked at risk).
    pub conflicts: Vec<String>,
}

/// Why a reservation is at risk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AtRisk {
    /// The reservation whose progress report conflicts with this one.
    pub by: String,
    /// When that report was made.
    pub since: Micros,
}

/// What kind of change of a map's schedule an event tells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A new reservation.
    Granted,
    /// A reservation ended by its robot's new one.
    Replaced,
    /// A progress report changed the reservation.
    Progress,
    /// Another robot's progress put the reservation at risk.
    AtRisk,
    /// Completed or cancelled.
    Released,
    /// Its time ran out.
    Expired,
}

impl EventKind {
    /// The stored (and streamed) name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Granted => "granted",
            Self::Replaced => "replaced",
            Self::Progress => "progress",
            Self::AtRisk => "at_risk",
            Self::Released => "released",
            Self::Expired => "expired",
        }
    }

    fn from_name(name: &str) -> Option<Self> {
        [
            Self::Granted,
            Self::Replaced,
            Self::Progress,
            Self::AtRisk,
            Self::Released,
            Self::Expired,
        ]
        .into_iter()
        .find(|kind| kind.name() == name)
    }
}

/// One change of a map's schedule, as committed.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleEvent {
    /// Position in the map's change stream: 1, 2, 3, ... in commit order.
    pub sequence: i64,
    pub kind: EventKind,
    /// When the change was made (the expiry time for `Expired`).
    pub at: Micros,
    /// The reservation as the change left it.
    pub reservation: Reservation,
}

fn default_separation_margin() -> f64 {
    crate::scenario::Parameters::default().separation_margin
}

impl Reservation {
    /// When its space-time ends: `expires_at`, or `released_at` if that is earlier.
    pub fn ends_at(&self) -> Micros {
        self.released_at
            .map_or(self.expires_at, |released| released.min(self.expires_at))
    }

    /// Active (status and time) at `now`.
    pub fn is_active_at(&self, now: Micros) -> bool {
        self.status == ReservationStatus::Active && self.ends_at() > now
    }
}

/// Serde form of a trajectory, `[{"t": seconds, "point": [x, y]}, ...]`: [`TimedPoint`] belongs
/// to the planner core, which has no serde derives.
mod timed_points {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::coordination::motion::TimedPoint;
    use crate::geometry::Point;

    #[derive(Serialize, Deserialize)]
    struct StoredPoint {
        t: f64,
        point: Point,
    }

    pub fn serialize<S: Serializer>(points: &[TimedPoint], serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(points.iter().map(|timed| StoredPoint {
            t: timed.t,
            point: timed.point,
        }))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<TimedPoint>, D::Error> {
        let stored = Vec::<StoredPoint>::deserialize(deserializer)?;
        Ok(stored
            .into_iter()
            .map(|point| TimedPoint {
                t: point.t,
                point: point.point,
            })
            .collect())
    }
}

/// Filters of [`ReservationStore::list`]; `None` does not filter. Only reservations active at
/// `now` are listed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReservationFilter {
    pub map_id: String,
    pub fleet: Option<String>,
    pub robot: Option<String>,
    /// Only reservations whose span [created_at, ends_at) overlaps [from, until).
    pub from: Option<Micros>,
    pub until: Option<Micros>,
}

/// The first answer given to a request carrying an idempotency key.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IdempotencyRecord {
    /// Keys are scoped: the same key from two fleets are two records.
    pub scope: String,
    pub key: String,
    /// Hash of the request (method, path, body) the key was first used with, hex.
    pub request_hash: String,
    pub status: u16,
    pub body: String,
    pub created_at: Micros,
    /// Writing only: an earlier record of the same scope and key created before this time has
    /// expired and is replaced; a newer one makes the insert fail with
    /// [`StoreError::IdempotencyKeyTaken`]. Records read back carry 0.
    pub expired_before: Micros,
}

/// What [`ReservationStore::release`] found.
#[derive(Debug, Clone, PartialEq)]
pub enum Release {
    /// The reservation, now ended with the requested status.
    Released(Reservation),
    /// It had already ended (status or time); unchanged.
    AlreadyEnded(Reservation),
    NotFound,
}

/// Errors of a store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The backend failed (I/O, a query, a lock held past its timeout); its error is the source.
    #[error("database error: {0}")]
    Backend(#[source] Box<dyn std::error::Error + Send + Sync>),
    #[error("stored data could not be read: {0}")]
    Corrupt(String),
    #[error("the reservation to replace, {0}, is no longer active")]
    ReplacedNotActive(String),
    /// A live record of this idempotency key exists (a concurrent request with the same key).
    #[error("the idempotency key {0:?} is already recorded for another request")]
    IdempotencyKeyTaken(String),
    /// Another process holds the database (one server per database file).
    #[error("the database {0} is in use by another fleetplan process")]
    InUse(String),
    /// The reservation to revise is no longer active.
    #[error("the reservation {0} is no longer active")]
    NotActive(String),
    /// The map's schedule stayed leased to another replica past the wait allowed.
    #[error("the schedule of map {0} is in use by another replica")]
    MapBusy(String),
}

/// Exclusive use of one map's schedule among every process sharing the store, until dropped
/// (see [`ReservationStore::lease_map`]).
#[must_use = "the map is leased only while this is held"]
pub struct MapLease(Option<Box<dyn Send>>);

impl MapLease {
    /// A lease that holds nothing: the store has one process, which serialises maps itself.
    pub fn in_process() -> Self {
        Self(None)
    }

    /// A lease that lasts as long as `guard`.
    pub fn held(guard: impl Send + 'static) -> Self {
        Self(Some(Box::new(guard)))
    }
}

impl std::fmt::Debug for MapLease {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(if self.0.is_some() {
            "MapLease(held)"
        } else {
            "MapLease(in process)"
        })
    }
}

/// The stored name of a status, as in the JSON document.
pub(super) fn status_name(status: ReservationStatus) -> &'static str {
    match status {
        ReservationStatus::Active => "active",
        ReservationStatus::Completed => "completed",
        ReservationStatus::Cancelled => "cancelled",
        ReservationStatus::Replaced => "replaced",
    }
}

/// The event kind stored as `name`.
pub(super) fn event_kind(name: &str) -> Result<EventKind, StoreError> {
    EventKind::from_name(name).ok_or_else(|| StoreError::Corrupt(format!("unknown event kind {name:?}")))
}

/// The events an insert writes: the replaced reservation's, then the new one's.
pub(super) fn insert_events(
    reservation: &Reservation,
    replaced: Option<&Reservation>,
) -> Vec<(EventKind, Micros, Reservation)> {
    let mut events = Vec::with_capacity(2);
    if let Some(replaced) = replaced {
        events.push((EventKind::Replaced, reservation.created_at, replaced.clone()));
    }
    events.push((EventKind::Granted, reservation.created_at, reservation.clone()));
    events
}

/// A row count for SQL `LIMIT`.
pub(super) fn to_sql_limit(batch: usize) -> i64 {
    i64::try_from(batch).unwrap_or(i64::MAX)
}

/// A reservation as stored: the whole document, JSON.
pub(super) fn document_of(reservation: &Reservation) -> Result<String, StoreError> {
    serde_json::to_string(reservation).map_err(|error| {
        StoreError::Corrupt(format!(
            "reservation {} cannot be serialised: {error}",
            reservation.id
        ))
    })
}

/// Opens the store `db` names: a `postgres://USER@HOST:PORT/DB` URL (or `postgresql://`) opens
/// [`postgres::PostgresStore`]; anything else is a SQLite file path (or `:memory:`). Either way
/// each map's active set is kept in memory ([`cached::ActiveSetCache`]: SQLite has one writer,
/// PostgreSQL numbers each map's writes).
pub fn open(db: &str) -> Result<Arc<dyn ReservationStore>, StoreError> {
    if postgres::is_postgres_url(db) {
        Ok(Arc::new(cached::ActiveSetCache::new(
            postgres::PostgresStore::open(db)?,
        )))
    } else {
        Ok(Arc::new(cached::ActiveSetCache::new(sqlite::SqliteStore::open(
            db,
        )?)))
    }
}

/// Durable schedule storage. Every write is durable when it returns (committed and synced);
/// a write either happens whole or not at all. Implementations are shared between threads;
/// callers run them off the async workers (they block).
pub trait ReservationStore: Send + Sync + std::fmt::Debug {
    /// Registers (or re-registers, unchanged) a map under its content hash; `registered_at` is
    /// kept from the first registration.
    fn save_map(&self, map_id: &str, workspace: &Workspace, registered_at: Micros) -> Result<(), StoreError>;
    fn load_map(&self, map_id: &str) -> Result<Option<Workspace>, StoreError>;

    /// Every reservation on `map_id` active at `now` (all fleets), oldest first. Shared, so that
    /// a store keeping the active set in memory hands it out without copying every trajectory,
    /// and a reader can tell an unchanged reservation by its allocation ([`Arc::ptr_eq`]).
    fn active_on_map(&self, map_id: &str, now: Micros) -> Result<Vec<Arc<Reservation>>, StoreError>;
    /// Reservations active at `now` matching `filter`, ordered by `created_at` then id.
    fn list(&self, filter: &ReservationFilter, now: Micros) -> Result<Vec<Reservation>, StoreError>;
    fn get(&self, id: &str) -> Result<Option<Reservation>, StoreError>;

    /// In one transaction: ends `replaces` (status [`ReservationStatus::Replaced`],
    /// `released_at = reservation.created_at`; it must still be active, else
    /// [`StoreError::ReplacedNotActive`] and nothing is written), inserts `reservation`, and
    /// records `idempotency` if given.
    fn insert(
        &self,
        reservation: &Reservation,
        replaces: Option<&str>,
        idempotency: Option<&IdempotencyRecord>,
    ) -> Result<(), StoreError>;

    /// Ends an active reservation at `at` with `status` (Completed or Cancelled).
    fn release(&self, id: &str, status: ReservationStatus, at: Micros) -> Result<Release, StoreError>;

    /// The record stored for (`scope`, `key`), if any and created at or after `not_before`.
    fn idempotency(
        &self,
        scope: &str,
        key: &str,
        not_before: Micros,
    ) -> Result<Option<IdempotencyRecord>, StoreError>;

    /// Deletes at most `batch` reservations that ended before `ended_before` and at most `batch`
    /// idempotency records created before `idempotency_before`, in short transactions; returns
    /// how many rows went.
    fn prune(
        &self,
        ended_before: Micros,
        idempotency_before: Micros,
        batch: usize,
    ) -> Result<usize, StoreError>;

    /// Number of reservations active at `now`, all maps.
    fn count_active(&self, now: Micros) -> Result<u64, StoreError>;

    /// Exclusive use of `map_id`'s schedule among the processes sharing this store, held from
    /// reading a map's active reservations to committing a booking or release, waiting at most
    /// until `until` ([`StoreError::MapBusy`] then). Within one process the caller serialises
    /// a map first (the fleet manager's `MapLocks`), so a store only one process opens needs no
    /// lease: the default holds nothing.
    fn lease_map(&self, map_id: &str, until: Option<Instant>) -> Result<MapLease, StoreError> {
        let _ = (map_id, until);
        Ok(MapLease::in_process())
    }

    /// In one transaction: overwrites each of `revised` (found by id; every one must be active at
    /// `at`, else [`StoreError::NotActive`] and nothing is written) and records its event, kind
    /// as given, in the map's change stream. All must be of one map.
    fn revise(&self, revised: &[(Reservation, EventKind)], at: Micros) -> Result<(), StoreError>;

    /// The events of `map_id`'s change stream after `after` (a sequence number; 0: from the
    /// first kept), oldest first, at most `limit`. Every insert, release and revision records
    /// its events in its own transaction; expiries are recorded by [`Self::record_expiries`].
    fn events_after(&self, map_id: &str, after: i64, limit: usize) -> Result<Vec<ScheduleEvent>, StoreError>;

    /// Records an `Expired` event for at most `batch` reservations whose time ran out by `now`
    /// (still active by status) and have none yet; returns how many.
    fn record_expiries(&self, now: Micros, batch: usize) -> Result<usize, StoreError>;

    /// The sequence number of the last event of `map_id`'s change stream (0: none yet), for
    /// caches in other processes to see that theirs is stale and catch up with
    /// [`Self::events_after`]. `None`: only this process writes the store, so nothing is needed.
    fn schedule_version(&self, map_id: &str) -> Result<Option<i64>, StoreError> {
        let _ = map_id;
        Ok(None)
    }
}
