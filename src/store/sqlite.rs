//! [`ReservationStore`] on SQLite, for a single replica: one file (or a private in-memory
//! database for tests and throwaway runs).
//!
//! A file database runs in WAL mode with ONE writer connection behind a mutex and a small pool of
//! read-only connections. In WAL mode readers see the last committed snapshot and never wait for
//! the writer, so listing the schedule stays fast while a reservation is being committed; writes
//! are serialised by the mutex instead of by SQLite's lock, so they queue in order rather than
//! failing with `SQLITE_BUSY`. `synchronous=FULL` makes a commit durable (synced) when it returns.
//!
//! Each reservation is stored whole as JSON in `document`; the columns queries filter on (map,
//! fleet, robot, times, status) are copies kept in sync with it by every write.
//!
//! A poisoned mutex is recovered with [`PoisonError::into_inner`]: a panic while a connection was
//! held dropped its [`Transaction`], which rolls back, so the connection holds no half-done write.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use rusqlite::{params, Connection, OpenFlags, OptionalExtension, Row, Transaction, TransactionBehavior};

use super::migrations::SQLITE_MIGRATIONS as MIGRATIONS;
use super::{
    document_of, event_kind, insert_events, status_name, to_sql_limit, EventKind, IdempotencyRecord, Micros,
    Release, Reservation, ReservationFilter, ReservationStatus, ReservationStore, ScheduleEvent, StoreError,
};
use crate::scenario::Workspace;

/// How long a connection waits for another process's lock before failing: a second process on
/// the same file is not expected, so this only bridges short checkpoints.
const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

/// Idle reader connections kept for reuse; more are opened under load and closed after use.
const MAX_IDLE_READERS: usize = 4;

/// SQL for "when the reservation's space-time ends": `expires_at`, or `released_at` if earlier.
const ENDS_AT: &str = "MIN(expires_at, COALESCE(released_at, expires_at))";

/// Takes the exclusive lock of `<database>.lock` beside the database file.
fn lock_for_this_process(database: &Path) -> Result<std::fs::File, StoreError> {
    let mut name = database.as_os_str().to_owned();
    name.push(".lock");
    let lock_path = PathBuf::from(name);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(|_| rusqlite::Error::InvalidPath(lock_path.clone()))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(StoreError::InUse(database.display().to_string())),
        Err(std::fs::TryLockError::Error(_)) => Err(rusqlite::Error::InvalidPath(lock_path).into()),
    }
}

impl From<rusqlite::Error> for StoreError {
    fn from(error: rusqlite::Error) -> Self {
        StoreError::Backend(Box::new(error))
    }
}

/// The SQLite store. See the module documentation for its connections.
pub struct SqliteStore {
    /// The database file, or `:memory:`.
    path: String,
    /// The only connection that writes; for `:memory:` also the one that reads.
    writer: Mutex<Connection>,
    /// Read-only connections of a file database; `None` for `:memory:`.
    readers: Option<ReaderPool>,
    /// Held (exclusively locked) for the store's life: the schedule's consistency rests on one
    /// process serialising each map, so a second server on the same file is refused. The
    /// operating system releases the lock when the process dies, `kill -9` included.
    _process_lock: Option<std::fs::File>,
}

/// Idle read-only connections to one database file.
struct ReaderPool {
    path: PathBuf,
    idle: Mutex<Vec<Connection>>,
}

impl std::fmt::Debug for SqliteStore {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter
            .debug_struct("SqliteStore")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl SqliteStore {
    /// Opens (creating it and its parent folders if needed) the database at `path` and brings its
    /// schema up to date; `":memory:"` opens a private in-memory database. A folder that cannot be
    /// created is a [`StoreError::Backend`] of [`rusqlite::Error::InvalidPath`].
    pub fn open(path: &str) -> Result<Self, StoreError> {
        if path == ":memory:" {
            let mut connection = Connection::open_in_memory()?;
            connection.pragma_update(None, "foreign_keys", "ON")?;
            migrate(&mut connection)?;
            return Ok(Self {
                path: path.to_owned(),
                writer: Mutex::new(connection),
                readers: None,
                _process_lock: None,
            });
        }
        let file = Path::new(path);
        if let Some(parent) = file.parent().filter(|parent| !parent.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|_| rusqlite::Error::InvalidPath(parent.to_path_buf()))?;
        }
        let process_lock = lock_for_this_process(file)?;
        let mut connection = Connection::open(file)?;
        connection.busy_timeout(BUSY_TIMEOUT)?;
        let mode: String = connection.query_row("PRAGMA journal_mode=WAL", [], |row| row.get(0))?;
        if !mode.eq_ignore_ascii_case("wal") {
            tracing::warn!(
                path,
                mode,
                "the database could not switch to WAL: reads may wait for writes"
            );
        }
        connection.pragma_update(None, "synchronous", "FULL")?;
        connection.pragma_update(None, "foreign_keys", "ON")?;
        migrate(&mut connection)?;
        Ok(Self {
            path: path.to_owned(),
            writer: Mutex::new(connection),
            readers: Some(ReaderPool {
                path: file.to_path_buf(),
                idle: Mutex::new(Vec::new()),
            }),
            _process_lock: Some(process_lock),
        })
    }

    /// Runs `operation` on a reader (the writer for `:memory:`); reads do not wait for writes.
    fn read<T>(&self, operation: impl FnOnce(&Connection) -> Result<T, StoreError>) -> Result<T, StoreError> {
        let Some(pool) = &self.readers else {
            return operation(&lock(&self.writer));
        };
        let idle = lock(&pool.idle).pop();
        let connection = match idle {
            Some(connection) => connection,
            None => open_reader(&pool.path)?,
        };
        let result = operation(&connection);
        let mut idle = lock(&pool.idle);
        if idle.len() < MAX_IDLE_READERS {
            idle.push(connection);
        }
        result
    }

    /// Runs `operation` in an immediate transaction on the writer and commits it; an error rolls
    /// everything back.
    fn write<T>(
        &self,
        operation: impl FnOnce(&Transaction) -> Result<T, StoreError>,
    ) -> Result<T, StoreError> {
        let mut connection = lock(&self.writer);
        let transaction = connection.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let result = operation(&transaction)?;
        transaction.commit()?;
        Ok(result)
    }
}

#[cfg(test)]
impl SqliteStore {
    /// The sequence number of `map_id`'s last event (0: none yet), as PostgreSQL's store answers
    /// for its version (tests of caches shared by several writers).
    pub(in crate::store) fn last_event(&self, map_id: &str) -> Result<i64, StoreError> {
        self.read(|connection| {
            Ok(connection
                .query_row(
                    "SELECT last FROM event_sequences WHERE map_id = ?1",
                    [map_id],
                    |row| row.get(0),
                )
                .optional()?
                .unwrap_or(0))
        })
    }
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(PoisonError::into_inner)
}

fn open_reader(path: &Path) -> Result<Connection, StoreError> {
    let flags =
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX | OpenFlags::SQLITE_OPEN_URI;
    let connection = Connection::open_with_flags(path, flags)?;
    connection.busy_timeout(BUSY_TIMEOUT)?;
    Ok(connection)
}

/// Applies the migrations not yet applied, each in its own transaction with its new version.
fn migrate(connection: &mut Connection) -> Result<(), StoreError> {
    loop {
        let transaction = connection.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let version: i64 = transaction.query_row("PRAGMA user_version", [], |row| row.get(0))?;
        let applied = usize::try_from(version)
            .map_err(|_| StoreError::Corrupt(format!("negative schema version {version}")))?;
        let Some(migration) = MIGRATIONS.get(applied) else {
            if applied > MIGRATIONS.len() {
                return Err(StoreError::Corrupt(format!(
                    "schema version {applied} is newer than this build's {}",
                    MIGRATIONS.len()
                )));
            }
            return Ok(());
        };
        transaction.execute_batch(migration)?;
        transaction.pragma_update(None, "user_version", version + 1)?;
        transaction.commit()?;
    }
}

/// Parses a row of `(id, document)`.
fn reservation_from_row(row: &Row<'_>) -> rusqlite::Result<Result<Reservation, StoreError>> {
    let id: String = row.get(0)?;
    let document: String = row.get(1)?;
    Ok(serde_json::from_str(&document)
        .map_err(|error| StoreError::Corrupt(format!("reservation {id}: {error}"))))
}

fn load_reservation(connection: &Connection, id: &str) -> Result<Option<Reservation>, StoreError> {
    connection
        .query_row(
            "SELECT id, document FROM reservations WHERE id = ?1",
            [id],
            reservation_from_row,
        )
        .optional()?
        .transpose()
}

/// Appends `events` (kind, time, reservation as left) to `map_id`'s change stream.
fn append_events(
    transaction: &Transaction,
    map_id: &str,
    events: &[(EventKind, Micros, Reservation)],
) -> Result<(), StoreError> {
    let count = i64::try_from(events.len()).unwrap_or(i64::MAX);
    let last: i64 = transaction.query_row(
        "INSERT INTO event_sequences (map_id, last) VALUES (?1, ?2)
         ON CONFLICT (map_id) DO UPDATE SET last = event_sequences.last + ?2
         RETURNING last",
        params![map_id, count],
        |row| row.get(0),
    )?;
    for (offset, (kind, at, reservation)) in (1..).zip(events) {
        transaction.execute(
            "INSERT INTO events (map_id, sequence, kind, at, document) VALUES (?1, ?2, ?3, ?4, ?5)",
            params![
                map_id,
                last - count + offset,
                kind.name(),
                at,
                document_of(reservation)?
            ],
        )?;
    }
    Ok(())
}

/// Parses a row of `(sequence, kind, at, document)`.
fn event_from_row(row: &Row<'_>) -> rusqlite::Result<Result<ScheduleEvent, StoreError>> {
    let sequence: i64 = row.get(0)?;
    let kind: String = row.get(1)?;
    let at: Micros = row.get(2)?;
    let document: String = row.get(3)?;
    Ok(event_kind(&kind).and_then(|kind| {
        let reservation = serde_json::from_str(&document)
            .map_err(|error| StoreError::Corrupt(format!("event {sequence}: {error}")))?;
        Ok(ScheduleEvent {
            sequence,
            kind,
            at,
            reservation,
        })
    }))
}

/// Writes a revised reservation's times, status and document.
fn update_whole(transaction: &Transaction, reservation: &Reservation) -> Result<(), StoreError> {
    transaction.execute(
        "UPDATE reservations SET depart_at = ?1, expires_at = ?2, released_at = ?3, status = ?4,
             document = ?5 WHERE id = ?6",
        params![
            reservation.depart_at,
            reservation.expires_at,
            reservation.released_at,
            status_name(reservation.status),
            document_of(reservation)?,
            reservation.id
        ],
    )?;
    Ok(())
}

/// Writes a reservation's new status and release time to its columns and document.
fn update_ending(transaction: &Transaction, reservation: &Reservation) -> Result<(), StoreError> {
    transaction.execute(
        "UPDATE reservations SET status = ?1, released_at = ?2, document = ?3 WHERE id = ?4",
        params![
            status_name(reservation.status),
            reservation.released_at,
            document_of(reservation)?,
            reservation.id
        ],
    )?;
    Ok(())
}

impl ReservationStore for SqliteStore {
    fn save_map(&self, map_id: &str, workspace: &Workspace, registered_at: Micros) -> Result<(), StoreError> {
        let document = serde_json::to_string(workspace)
            .map_err(|error| StoreError::Corrupt(format!("map {map_id} cannot be serialised: {error}")))?;
        self.write(|transaction| {
            transaction.execute(
                "INSERT INTO maps (map_id, workspace, created_at) VALUES (?1, ?2, ?3)
                 ON CONFLICT (map_id) DO NOTHING",
                params![map_id, document, registered_at],
            )?;
            Ok(())
        })
    }

    fn load_map(&self, map_id: &str) -> Result<Option<Workspace>, StoreError> {
        let document: Option<String> = self.read(|connection| {
            Ok(connection
                .query_row("SELECT workspace FROM maps WHERE map_id = ?1", [map_id], |row| {
                    row.get(0)
                })
                .optional()?)
        })?;
        document
            .map(|document| {
                serde_json::from_str(&document)
                    .map_err(|error| StoreError::Corrupt(format!("map {map_id}: {error}")))
            })
            .transpose()
    }

    fn active_on_map(&self, map_id: &str, now: Micros) -> Result<Vec<Arc<Reservation>>, StoreError> {
        let filter = ReservationFilter {
            map_id: map_id.to_owned(),
            ..ReservationFilter::default()
        };
        Ok(self.list(&filter, now)?.into_iter().map(Arc::new).collect())
    }

    fn list(&self, filter: &ReservationFilter, now: Micros) -> Result<Vec<Reservation>, StoreError> {
        let sql = format!(
            "SELECT id, document FROM reservations
             WHERE map_id = ?1 AND status = 'active' AND expires_at > ?2 AND {ENDS_AT} > ?2
               AND (?3 IS NULL OR fleet = ?3)
               AND (?4 IS NULL OR robot_id = ?4)
               AND (?5 IS NULL OR {ENDS_AT} > ?5)
               AND (?6 IS NULL OR created_at < ?6)
             ORDER BY created_at, id"
        );
        self.read(|connection| {
            let mut statement = connection.prepare_cached(&sql)?;
            let rows = statement.query_map(
                params![
                    filter.map_id,
                    now,
                    filter.fleet,
                    filter.robot,
                    filter.from,
                    filter.until
                ],
                reservation_from_row,
            )?;
            let mut reservations = Vec::new();
            for row in rows {
                reservations.push(row??);
            }
            Ok(reservations)
        })
    }

    fn get(&self, id: &str) -> Result<Option<Reservation>, StoreError> {
        self.read(|connection| load_reservation(connection, id))
    }

    /// A record whose (scope, key) is already stored fails the whole insert (nothing is
    /// written): the caller looks the key up first, so this only happens to a concurrent retry.
    fn insert(
        &self,
        reservation: &Reservation,
        replaces: Option<&str>,
        idempotency: Option<&IdempotencyRecord>,
    ) -> Result<(), StoreError> {
        let document = document_of(reservation)?;
        self.write(|transaction| {
            let mut ended = None;
            if let Some(replaced_id) = replaces {
                let mut replaced = load_reservation(transaction, replaced_id)?
                    .filter(|replaced| replaced.is_active_at(reservation.created_at))
                    .ok_or_else(|| StoreError::ReplacedNotActive(replaced_id.to_owned()))?;
                replaced.status = ReservationStatus::Replaced;
                replaced.released_at = Some(reservation.created_at);
                update_ending(transaction, &replaced)?;
                ended = Some(replaced);
            }
            append_events(
                transaction,
                &reservation.map_id,
                &insert_events(reservation, ended.as_ref()),
            )?;
            transaction.execute(
                "INSERT INTO reservations (id, map_id, fleet, robot_id, created_at, depart_at, expires_at,
                     released_at, status, document)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
                params![
                    reservation.id,
                    reservation.map_id,
                    reservation.fleet,
                    reservation.robot.id,
                    reservation.created_at,
                    reservation.depart_at,
                    reservation.expires_at,
                    reservation.released_at,
                    status_name(reservation.status),
                    document
                ],
            )?;
            if let Some(record) = idempotency {
                let written = transaction.execute(
                    "INSERT INTO idempotency (scope, key, request_hash, status, body, created_at)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6)
                     ON CONFLICT (scope, key) DO UPDATE SET request_hash = excluded.request_hash,
                         status = excluded.status, body = excluded.body, created_at = excluded.created_at
                     WHERE idempotency.created_at < ?7",
                    params![
                        record.scope,
                        record.key,
                        record.request_hash,
                        record.status,
                        record.body,
                        record.created_at,
                        record.expired_before
                    ],
                )?;
                if written == 0 {
                    return Err(StoreError::IdempotencyKeyTaken(record.key.clone()));
                }
            }
            Ok(())
        })
    }

    fn release(&self, id: &str, status: ReservationStatus, at: Micros) -> Result<Release, StoreError> {
        self.write(|transaction| {
            let Some(mut reservation) = load_reservation(transaction, id)? else {
                return Ok(Release::NotFound);
            };
            if !reservation.is_active_at(at) {
                return Ok(Release::AlreadyEnded(reservation));
            }
            reservation.status = status;
            reservation.released_at = Some(at);
            update_ending(transaction, &reservation)?;
            append_events(
                transaction,
                &reservation.map_id.clone(),
                &[(EventKind::Released, at, reservation.clone())],
            )?;
            Ok(Release::Released(reservation))
        })
    }

    fn revise(&self, revised: &[(Reservation, EventKind)], at: Micros) -> Result<(), StoreError> {
        let Some((first, _)) = revised.first() else {
            return Ok(());
        };
        self.write(|transaction| {
            for (reservation, _) in revised {
                let stored = load_reservation(transaction, &reservation.id)?;
                if !stored.is_some_and(|stored| stored.is_active_at(at) && stored.map_id == first.map_id) {
                    return Err(StoreError::NotActive(reservation.id.clone()));
                }
                update_whole(transaction, reservation)?;
            }
            let events: Vec<_> = revised
                .iter()
                .map(|(reservation, kind)| (*kind, at, reservation.clone()))
                .collect();
            append_events(transaction, &first.map_id, &events)
        })
    }

    fn events_after(&self, map_id: &str, after: i64, limit: usize) -> Result<Vec<ScheduleEvent>, StoreError> {
        self.read(|connection| {
            let mut statement = connection.prepare_cached(
                "SELECT sequence, kind, at, document FROM events
                 WHERE map_id = ?1 AND sequence > ?2 ORDER BY sequence LIMIT ?3",
            )?;
            let rows = statement.query_map(params![map_id, after, to_sql_limit(limit)], event_from_row)?;
            let mut events = Vec::new();
            for row in rows {
                events.push(row??);
            }
            Ok(events)
        })
    }

    /// Looks on a reader first: the writer is taken only when something expired.
    fn record_expiries(&self, now: Micros, batch: usize) -> Result<usize, StoreError> {
        let due: bool = self.read(|connection| {
            Ok(connection.query_row(
                "SELECT EXISTS (SELECT 1 FROM reservations
                     WHERE status = 'active' AND expiry_recorded = 0 AND expires_at <= ?1)",
                [now],
                |row| row.get(0),
            )?)
        })?;
        if !due {
            return Ok(0);
        }
        self.write(|transaction| {
            let mut expired = Vec::new();
            {
                let mut statement = transaction.prepare_cached(
                    "SELECT id, document FROM reservations
                     WHERE status = 'active' AND expiry_recorded = 0 AND expires_at <= ?1
                     ORDER BY expires_at, id LIMIT ?2",
                )?;
                for row in statement.query_map(params![now, to_sql_limit(batch)], reservation_from_row)? {
                    expired.push(row??);
                }
            }
            for reservation in &expired {
                transaction.execute(
                    "UPDATE reservations SET expiry_recorded = 1 WHERE id = ?1",
                    [&reservation.id],
                )?;
                append_events(
                    transaction,
                    &reservation.map_id,
                    &[(EventKind::Expired, reservation.expires_at, reservation.clone())],
                )?;
            }
            Ok(expired.len())
        })
    }

    fn idempotency(
        &self,
        scope: &str,
        key: &str,
        not_before: Micros,
    ) -> Result<Option<IdempotencyRecord>, StoreError> {
        self.read(|connection| {
            Ok(connection
                .query_row(
                    "SELECT request_hash, status, body, created_at FROM idempotency
                     WHERE scope = ?1 AND key = ?2 AND created_at >= ?3",
                    params![scope, key, not_before],
                    |row| {
                        Ok(IdempotencyRecord {
                            scope: scope.to_owned(),
                            key: key.to_owned(),
                            request_hash: row.get(0)?,
                            status: row.get(1)?,
                            body: row.get(2)?,
                            created_at: row.get(3)?,
                            expired_before: 0,
                        })
                    },
                )
                .optional()?)
        })
    }

    fn prune(
        &self,
        ended_before: Micros,
        idempotency_before: Micros,
        batch: usize,
    ) -> Result<usize, StoreError> {
        let limit = to_sql_limit(batch);
        let reservations = self.write(|transaction| {
            let sql = format!(
                "DELETE FROM reservations WHERE rowid IN (
                     SELECT rowid FROM reservations
                     WHERE CASE WHEN status = 'active' THEN {ENDS_AT}
                                ELSE COALESCE(released_at, expires_at) END < ?1
                     LIMIT ?2)"
            );
            Ok(transaction.execute(&sql, params![ended_before, limit])?)
        })?;
        let events = self.write(|transaction| {
            Ok(transaction.execute(
                "DELETE FROM events WHERE rowid IN (SELECT rowid FROM events WHERE at < ?1 LIMIT ?2)",
                params![ended_before, limit],
            )?)
        })?;
        let records = self.write(|transaction| {
            Ok(transaction.execute(
                "DELETE FROM idempotency WHERE rowid IN (
                     SELECT rowid FROM idempotency WHERE created_at < ?1 LIMIT ?2)",
                params![idempotency_before, limit],
            )?)
        })?;
        Ok(reservations + events + records)
    }

    fn count_active(&self, now: Micros) -> Result<u64, StoreError> {
        let sql = format!(
            "SELECT COUNT(*) FROM reservations WHERE status = 'active' AND expires_at > ?1 AND {ENDS_AT} > ?1"
        );
        let count: i64 = self.read(|connection| Ok(connection.query_row(&sql, [now], |row| row.get(0))?))?;
        u64::try_from(count).map_err(|_| StoreError::Corrupt(format!("negative count {count}")))
    }
}

#[cfg(test)]
pub(super) mod tests {
    use std::sync::mpsc;

    use super::*;
    use crate::coordination::motion::TimedPoint;
    use crate::geometry::Point;
    use crate::scenario::Algorithm;
    use crate::store::ReservedRobot;

    pub(in crate::store) const SECOND: Micros = 1_000_000;

    pub(in crate::store) fn reservation(
        id: &str,
        fleet: &str,
        robot: &str,
        created_at: Micros,
        expires_at: Micros,
    ) -> Reservation {
        Reservation {
            id: id.to_owned(),
            map_id: "map-a".to_owned(),
            fleet: fleet.to_owned(),
            robot: ReservedRobot {
                id: robot.to_owned(),
                start: Point::new(0.5, 0.25),
                goal: Point::new(3.0, 4.125),
                radius: 0.3,
                speed: 1.5,
            },
            algorithm: Algorithm::Oca,
            created_at,
            depart_at: created_at + SECOND,
            trajectory: vec![
                TimedPoint {
                    t: 0.0,
                    point: Point::new(0.5, 0.25),
                },
                TimedPoint {
                    t: 0.1 + 0.2,
                    point: Point::new(3.0, 4.125),
                },
            ],
            arrival_time: 0.1 + 0.2,
            expires_at,
            status: ReservationStatus::Active,
            released_at: None,
            replaces: None,
            separation_margin: 0.1,
            progress: None,
            at_risk: None,
        }
    }

    fn record(key: &str, created_at: Micros) -> IdempotencyRecord {
        IdempotencyRecord {
            scope: "fleet-1".to_owned(),
            key: key.to_owned(),
            request_hash: "ab12".to_owned(),
            status: 201,
            body: "{\"id\":\"r1\"}".to_owned(),
            created_at,
            expired_before: 0,
        }
    }

    #[test]
    fn an_expired_idempotency_record_is_replaced_and_a_live_one_is_not() {
        let store = memory();
        let first = reservation("r1", "fleet-1", "robot-1", 0, 20 * SECOND);
        store.insert(&first, None, Some(&record("k1", 0))).expect("first");
        let second = reservation("r2", "fleet-1", "robot-2", 100 * SECOND, 200 * SECOND);
        let live = store.insert(&second, None, Some(&record("k1", 100 * SECOND)));
        assert!(
            matches!(live, Err(StoreError::IdempotencyKeyTaken(_))),
            "{live:?}"
        );
        assert_eq!(store.get("r2").expect("get"), None, "nothing written");
        let expired = IdempotencyRecord {
            expired_before: 50 * SECOND,
            ..record("k1", 100 * SECOND)
        };
        store
            .insert(&second, None, Some(&expired))
            .expect("replaces the expired record");
        let now_recorded = store
            .idempotency("fleet-1", "k1", 0)
            .expect("read")
            .expect("a record");
        assert_eq!(now_recorded.created_at, 100 * SECOND);
    }

    fn memory() -> SqliteStore {
        SqliteStore::open(":memory:").expect("in-memory database")
    }

    fn ids<R: std::borrow::Borrow<Reservation>>(reservations: &[R]) -> Vec<&str> {
        reservations
            .iter()
            .map(|reservation| reservation.borrow().id.as_str())
            .collect()
    }

    fn count_rows(store: &SqliteStore, table: &str) -> i64 {
        let connection = lock(&store.writer);
        connection
            .query_row(&format!("SELECT COUNT(*) FROM {table}"), [], |row| row.get(0))
            .expect("count")
    }

    #[test]
    fn insert_then_get_returns_the_same_document() {
        let store = memory();
        let stored = reservation("r1", "fleet-1", "robot-1", 10 * SECOND, 20 * SECOND);
        store.insert(&stored, None, None).expect("insert");
        assert_eq!(store.get("r1").expect("get"), Some(stored));
        assert_eq!(store.get("missing").expect("get"), None);
    }

    #[test]
    fn maps_are_saved_once_and_loaded() {
        let store = memory();
        let workspace = crate::sample_maps::warehouse_workspace(2, 1);
        store.save_map("map-a", &workspace, 1).expect("save");
        store.save_map("map-a", &workspace, 2).expect("save again");
        assert_eq!(store.load_map("map-a").expect("load"), Some(workspace));
        assert_eq!(store.load_map("map-b").expect("load"), None);
    }

    #[test]
    fn list_applies_every_filter_and_only_active_reservations() {
        let store = memory();
        let mut other_map = reservation("other-map", "fleet-1", "robot-1", 0, 100 * SECOND);
        other_map.map_id = "map-b".to_owned();
        let mut cancelled = reservation("cancelled", "fleet-1", "robot-1", 0, 100 * SECOND);
        cancelled.status = ReservationStatus::Cancelled;
        cancelled.released_at = Some(100 * SECOND);
        let mut released_early = reservation("released-early", "fleet-1", "robot-1", 0, 100 * SECOND);
        released_early.released_at = Some(5 * SECOND);
        for stored in [
            reservation("b-late", "fleet-1", "robot-2", 30 * SECOND, 100 * SECOND),
            reservation("a-early", "fleet-1", "robot-1", 0, 40 * SECOND),
            reservation("c-other-fleet", "fleet-2", "robot-1", 0, 100 * SECOND),
            reservation("expired", "fleet-1", "robot-1", 0, 10 * SECOND),
            other_map,
            cancelled,
            released_early,
        ] {
            store.insert(&stored, None, None).expect("insert");
        }
        let now = 10 * SECOND;
        let all = ReservationFilter {
            map_id: "map-a".to_owned(),
            ..ReservationFilter::default()
        };
        assert_eq!(
            ids(&store.list(&all, now).expect("list")),
            ["a-early", "c-other-fleet", "b-late"]
        );
        assert_eq!(
            ids(&store.active_on_map("map-a", now).expect("active")),
            ["a-early", "c-other-fleet", "b-late"]
        );
        let fleet = ReservationFilter {
            fleet: Some("fleet-1".to_owned()),
            ..all.clone()
        };
        assert_eq!(
            ids(&store.list(&fleet, now).expect("list")),
            ["a-early", "b-late"]
        );
        let robot = ReservationFilter {
            robot: Some("robot-1".to_owned()),
            ..fleet.clone()
        };
        assert_eq!(ids(&store.list(&robot, now).expect("list")), ["a-early"]);
        let window = ReservationFilter {
            from: Some(40 * SECOND),
            until: Some(50 * SECOND),
            ..fleet.clone()
        };
        assert_eq!(ids(&store.list(&window, now).expect("list")), ["b-late"]);
        let before_late = ReservationFilter {
            until: Some(30 * SECOND),
            ..fleet
        };
        assert_eq!(ids(&store.list(&before_late, now).expect("list")), ["a-early"]);
    }

    #[test]
    fn replace_ends_the_old_reservation_in_the_same_transaction() {
        let store = memory();
        store
            .insert(
                &reservation("old", "fleet-1", "robot-1", 0, 100 * SECOND),
                None,
                None,
            )
            .expect("insert");
        let new = reservation("new", "fleet-1", "robot-1", 10 * SECOND, 200 * SECOND);
        store
            .insert(&new, Some("old"), Some(&record("k1", 10 * SECOND)))
            .expect("replace");
        let old = store.get("old").expect("get").expect("old is kept");
        assert_eq!(old.status, ReservationStatus::Replaced);
        assert_eq!(old.released_at, Some(10 * SECOND));
        assert_eq!(store.get("new").expect("get"), Some(new));
        assert_eq!(
            ids(&store.active_on_map("map-a", 20 * SECOND).expect("active")),
            ["new"]
        );
        let status: String = lock(&store.writer)
            .query_row("SELECT status FROM reservations WHERE id = 'old'", [], |row| {
                row.get(0)
            })
            .expect("status column");
        assert_eq!(status, "replaced");
    }

    #[test]
    fn every_change_is_an_event_numbered_per_map_in_commit_order() {
        let store = memory();
        let old = reservation("old", "fleet-1", "robot-1", 0, 100 * SECOND);
        store.insert(&old, None, None).expect("insert");
        let mut elsewhere = reservation("elsewhere", "fleet-1", "robot-2", SECOND, 100 * SECOND);
        elsewhere.map_id = "map-b".to_owned();
        store
            .insert(&elsewhere, None, None)
            .expect("insert on another map");
        let new = reservation("new", "fleet-1", "robot-1", 10 * SECOND, 200 * SECOND);
        store.insert(&new, Some("old"), None).expect("replace");
        let mut revised = new.clone();
        revised.expires_at = 150 * SECOND;
        store
            .revise(&[(revised.clone(), EventKind::Progress)], 20 * SECOND)
            .expect("revise");
        store
            .release("new", ReservationStatus::Completed, 30 * SECOND)
            .expect("release");
        let events = store.events_after("map-a", 0, 100).expect("events");
        let told: Vec<(i64, EventKind, &str, Micros)> = events
            .iter()
            .map(|event| {
                (
                    event.sequence,
                    event.kind,
                    event.reservation.id.as_str(),
                    event.at,
                )
            })
            .collect();
        assert_eq!(
            told,
            vec![
                (1, EventKind::Granted, "old", 0),
                (2, EventKind::Replaced, "old", 10 * SECOND),
                (3, EventKind::Granted, "new", 10 * SECOND),
                (4, EventKind::Progress, "new", 20 * SECOND),
                (5, EventKind::Released, "new", 30 * SECOND),
            ]
        );
        assert_eq!(events[1].reservation.status, ReservationStatus::Replaced);
        assert_eq!(events[3].reservation, revised);
        assert_eq!(
            store.get("new").expect("get").map(|kept| kept.status),
            Some(ReservationStatus::Completed)
        );
        assert_eq!(
            store.events_after("map-a", 3, 1).expect("a page"),
            events[3..4].to_vec()
        );
        let other: Vec<i64> = store
            .events_after("map-b", 0, 100)
            .expect("events")
            .iter()
            .map(|event| event.sequence)
            .collect();
        assert_eq!(other, vec![1], "each map counts its own");
    }

    #[test]
    fn a_revision_of_an_ended_reservation_writes_nothing() {
        let store = memory();
        let running = reservation("running", "fleet-1", "robot-1", 0, 100 * SECOND);
        let ended = reservation("ended", "fleet-1", "robot-2", 0, 10 * SECOND);
        store.insert(&running, None, None).expect("insert");
        store.insert(&ended, None, None).expect("insert");
        let mut changed = running.clone();
        changed.expires_at = 300 * SECOND;
        let revised = store.revise(
            &[(changed, EventKind::Progress), (ended.clone(), EventKind::AtRisk)],
            20 * SECOND,
        );
        assert!(matches!(revised, Err(StoreError::NotActive(id)) if id == "ended"));
        assert_eq!(store.get("running").expect("get"), Some(running));
        assert_eq!(store.events_after("map-a", 2, 10).expect("events"), Vec::new());
    }

    #[test]
    fn expiries_are_recorded_once_at_their_time() {
        let store = memory();
        store
            .insert(
                &reservation("soon", "fleet-1", "robot-1", 0, 10 * SECOND),
                None,
                None,
            )
            .expect("insert");
        store
            .insert(
                &reservation("later", "fleet-1", "robot-2", 0, 50 * SECOND),
                None,
                None,
            )
            .expect("insert");
        let mut cancelled = reservation("cancelled", "fleet-1", "robot-3", 0, 10 * SECOND);
        cancelled.status = ReservationStatus::Cancelled;
        cancelled.released_at = Some(5 * SECOND);
        store.insert(&cancelled, None, None).expect("insert");
        assert_eq!(store.record_expiries(9 * SECOND, 10).expect("record"), 0);
        assert_eq!(store.record_expiries(20 * SECOND, 10).expect("record"), 1);
        assert_eq!(store.record_expiries(20 * SECOND, 10).expect("record"), 0);
        let expired: Vec<(EventKind, String, Micros)> = store
            .events_after("map-a", 3, 10)
            .expect("events")
            .into_iter()
            .map(|event| (event.kind, event.reservation.id, event.at))
            .collect();
        assert_eq!(
            expired,
            vec![(EventKind::Expired, "soon".to_owned(), 10 * SECOND)]
        );
    }

    #[test]
    fn replacing_an_ended_reservation_writes_nothing() {
        let store = memory();
        store
            .insert(
                &reservation("old", "fleet-1", "robot-1", 0, 10 * SECOND),
                None,
                None,
            )
            .expect("insert");
        let new = reservation("new", "fleet-1", "robot-1", 10 * SECOND, 200 * SECOND);
        let error = store.insert(&new, Some("old"), Some(&record("k1", 10 * SECOND)));
        assert!(matches!(error, Err(StoreError::ReplacedNotActive(id)) if id == "old"));
        assert_eq!(store.get("new").expect("get"), None);
        assert_eq!(store.idempotency("fleet-1", "k1", 0).expect("idempotency"), None);
        let missing = store.insert(&new, Some("missing"), None);
        assert!(matches!(missing, Err(StoreError::ReplacedNotActive(_))));
        let old = store.get("old").expect("get").expect("old is kept");
        assert_eq!(old.status, ReservationStatus::Active);
    }

    #[test]
    fn a_failing_idempotency_record_rolls_back_the_replacement() {
        let store = memory();
        store
            .insert(
                &reservation("old", "fleet-1", "robot-1", 0, 100 * SECOND),
                None,
                Some(&record("k1", 0)),
            )
            .expect("insert");
        let new = reservation("new", "fleet-1", "robot-1", 10 * SECOND, 200 * SECOND);
        let duplicate_key = store.insert(&new, Some("old"), Some(&record("k1", 10 * SECOND)));
        assert!(matches!(duplicate_key, Err(StoreError::IdempotencyKeyTaken(_))));
        assert_eq!(store.get("new").expect("get"), None);
        let old = store.get("old").expect("get").expect("old is kept");
        assert_eq!((old.status, old.released_at), (ReservationStatus::Active, None));
    }

    #[test]
    fn release_ends_only_an_active_reservation() {
        let store = memory();
        for id in ["done", "cancel", "expired"] {
            store
                .insert(
                    &reservation(id, "fleet-1", "robot-1", 0, 100 * SECOND),
                    None,
                    None,
                )
                .expect("insert");
        }
        let Release::Released(done) = store
            .release("done", ReservationStatus::Completed, 50 * SECOND)
            .expect("release")
        else {
            panic!("an active reservation is released");
        };
        assert_eq!(
            (done.status, done.released_at),
            (ReservationStatus::Completed, Some(50 * SECOND))
        );
        assert_eq!(store.get("done").expect("get"), Some(done.clone()));
        let again = store
            .release("done", ReservationStatus::Cancelled, 60 * SECOND)
            .expect("release");
        assert_eq!(again, Release::AlreadyEnded(done));
        let Release::Released(cancelled) = store
            .release("cancel", ReservationStatus::Cancelled, 20 * SECOND)
            .expect("release")
        else {
            panic!("an active reservation is cancelled");
        };
        assert_eq!(cancelled.status, ReservationStatus::Cancelled);
        let late = store
            .release("expired", ReservationStatus::Cancelled, 100 * SECOND)
            .expect("release");
        assert!(matches!(late, Release::AlreadyEnded(reservation) if reservation.released_at.is_none()));
        assert_eq!(
            store
                .release("missing", ReservationStatus::Cancelled, 0)
                .expect("release"),
            Release::NotFound
        );
        assert_eq!(store.count_active(30 * SECOND).expect("count"), 1);
    }

    #[test]
    fn idempotency_records_roundtrip_and_respect_not_before() {
        let store = memory();
        let stored = record("k1", 10 * SECOND);
        store
            .insert(
                &reservation("r1", "fleet-1", "robot-1", 0, SECOND),
                None,
                Some(&stored),
            )
            .expect("insert");
        assert_eq!(
            store.idempotency("fleet-1", "k1", 10 * SECOND).expect("read"),
            Some(stored)
        );
        assert_eq!(
            store.idempotency("fleet-1", "k1", 10 * SECOND + 1).expect("read"),
            None
        );
        assert_eq!(store.idempotency("fleet-2", "k1", 0).expect("read"), None);
    }

    #[test]
    fn prune_deletes_only_what_ended_in_batches() {
        let store = memory();
        let mut released = reservation("released", "fleet-1", "robot-1", 0, 100 * SECOND);
        released.status = ReservationStatus::Cancelled;
        released.released_at = Some(5 * SECOND);
        let mut released_later = reservation("released-later", "fleet-1", "robot-1", 0, 10 * SECOND);
        released_later.status = ReservationStatus::Completed;
        released_later.released_at = Some(60 * SECOND);
        let stored = [
            reservation("expired-1", "fleet-1", "robot-1", 0, 10 * SECOND),
            reservation("expired-2", "fleet-1", "robot-1", 0, 20 * SECOND),
            reservation("running", "fleet-1", "robot-1", 0, 100 * SECOND),
            released,
            released_later,
        ];
        for (index, reservation) in stored.iter().enumerate() {
            let key = format!("k{index}");
            let created_at = Micros::try_from(index).expect("small") * 10 * SECOND;
            store
                .insert(reservation, None, Some(&record(&key, created_at)))
                .expect("insert");
        }
        // Three ended reservations, their five `granted` events (at 0) and three old records,
        // at most two of each kind per call.
        let pruned: Vec<usize> = (0..4)
            .map(|_| store.prune(50 * SECOND, 25 * SECOND, 2).expect("prune"))
            .collect();
        assert_eq!(pruned, vec![2 + 2 + 2, 1 + 2 + 1, 1, 0]);
        assert_eq!(count_rows(&store, "events"), 0);
        assert_eq!(
            store.get("running").expect("get").map(|kept| kept.id),
            Some("running".to_owned())
        );
        assert!(store.get("released-later").expect("get").is_some());
        assert_eq!(count_rows(&store, "reservations"), 2);
        assert_eq!(count_rows(&store, "idempotency"), 2);
        assert!(store.idempotency("fleet-1", "k3", 0).expect("read").is_some());
    }

    #[test]
    fn count_active_counts_all_maps_at_now() {
        let store = memory();
        let mut other_map = reservation("other-map", "fleet-2", "robot-1", 0, 100 * SECOND);
        other_map.map_id = "map-b".to_owned();
        store.insert(&other_map, None, None).expect("insert");
        store
            .insert(
                &reservation("short", "fleet-1", "robot-1", 0, 10 * SECOND),
                None,
                None,
            )
            .expect("insert");
        assert_eq!(store.count_active(5 * SECOND).expect("count"), 2);
        assert_eq!(store.count_active(10 * SECOND).expect("count"), 1);
        assert_eq!(store.count_active(100 * SECOND).expect("count"), 0);
    }

    #[test]
    fn a_second_store_on_the_same_file_is_refused_until_the_first_is_gone() {
        let folder = tempfile::tempdir().expect("temporary folder");
        let path = folder.path().join("schedule.db");
        let path = path.to_str().expect("utf-8 path");
        let first = SqliteStore::open(path).expect("first open");
        assert!(matches!(SqliteStore::open(path), Err(StoreError::InUse(_))));
        drop(first);
        SqliteStore::open(path).expect("open after the first closed");
    }

    #[test]
    fn an_upgraded_database_streams_no_expiries_from_before_the_stream() {
        let folder = tempfile::tempdir().expect("temporary folder");
        let path = folder.path().join("schedule.sqlite");
        let path = path.to_str().expect("utf-8 path");
        let far = 4_000_000_000 * SECOND;
        {
            let connection = Connection::open(path).expect("a version 1 database");
            connection.execute_batch(MIGRATIONS[0]).expect("version 1");
            connection
                .pragma_update(None, "user_version", 1)
                .expect("version");
            for stored in [
                reservation("long-expired", "fleet-1", "robot-1", 0, 100 * SECOND),
                reservation("still-running", "fleet-1", "robot-2", 0, far),
            ] {
                connection
                    .execute(
                        "INSERT INTO reservations (id, map_id, fleet, robot_id, created_at, depart_at,
                             expires_at, released_at, status, document)
                         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, NULL, 'active', ?8)",
                        params![
                            stored.id,
                            stored.map_id,
                            stored.fleet,
                            stored.robot.id,
                            stored.created_at,
                            stored.depart_at,
                            stored.expires_at,
                            document_of(&stored).expect("document")
                        ],
                    )
                    .expect("a version 1 row");
            }
        }
        let store = SqliteStore::open(path).expect("migrates to the latest version");
        assert_eq!(store.record_expiries(200 * SECOND, 10).expect("record"), 0);
        assert_eq!(
            store.record_expiries(far, 10).expect("record"),
            1,
            "expires later, streamed"
        );
        let kinds: Vec<(EventKind, String)> = store
            .events_after("map-a", 0, 10)
            .expect("events")
            .into_iter()
            .map(|event| (event.kind, event.reservation.id))
            .collect();
        assert_eq!(kinds, vec![(EventKind::Expired, "still-running".to_owned())]);
    }

    #[test]
    fn a_reopened_file_database_keeps_its_data_and_schema_version() {
        let folder = tempfile::tempdir().expect("temporary folder");
        let path = folder.path().join("nested/schedule.sqlite");
        let path = path.to_str().expect("utf-8 path");
        let stored = reservation("r1", "fleet-1", "robot-1", 0, 100 * SECOND);
        {
            let store = SqliteStore::open(path).expect("open");
            store
                .insert(&stored, None, Some(&record("k1", 0)))
                .expect("insert");
            store
                .release("r1", ReservationStatus::Cancelled, 5 * SECOND)
                .expect("release");
        }
        let store = SqliteStore::open(path).expect("reopen");
        let version: i64 = lock(&store.writer)
            .query_row("PRAGMA user_version", [], |row| row.get(0))
            .expect("version");
        assert_eq!(version, i64::try_from(MIGRATIONS.len()).expect("small"));
        let mode: String = lock(&store.writer)
            .query_row("PRAGMA journal_mode", [], |row| row.get(0))
            .expect("journal mode");
        assert_eq!(mode, "wal");
        let synchronous: i64 = lock(&store.writer)
            .query_row("PRAGMA synchronous", [], |row| row.get(0))
            .expect("synchronous");
        assert_eq!(synchronous, 2, "FULL: a commit is synced before it returns");
        let reopened = store.get("r1").expect("get").expect("committed reservation");
        assert_eq!(
            (reopened.status, reopened.released_at),
            (ReservationStatus::Cancelled, Some(5 * SECOND))
        );
        assert!(store.idempotency("fleet-1", "k1", 0).expect("read").is_some());
    }

    #[test]
    fn corrupt_documents_name_the_reservation() {
        let store = memory();
        store
            .insert(
                &reservation("r1", "fleet-1", "robot-1", 0, 100 * SECOND),
                None,
                None,
            )
            .expect("insert");
        lock(&store.writer)
            .execute("UPDATE reservations SET document = '{' WHERE id = 'r1'", [])
            .expect("damage");
        assert!(matches!(store.get("r1"), Err(StoreError::Corrupt(message)) if message.contains("r1")));
    }

    #[test]
    fn sqlite_failures_are_backend_errors_with_the_sqlite_error_as_source() {
        let folder = tempfile::tempdir().expect("temporary folder");
        let blocker = folder.path().join("a-file");
        std::fs::write(&blocker, "").expect("file");
        let path = blocker.join("schedule.sqlite");
        let error =
            SqliteStore::open(path.to_str().expect("utf-8 path")).expect_err("no folder under a file");
        let StoreError::Backend(source) = &error else {
            panic!("expected a backend error, got {error:?}");
        };
        assert!(matches!(
            source.downcast_ref::<rusqlite::Error>(),
            Some(rusqlite::Error::InvalidPath(_))
        ));
        assert!(error.to_string().starts_with("database error: "), "{error}");
    }

    #[test]
    fn reads_do_not_wait_for_an_open_write_transaction() {
        let folder = tempfile::tempdir().expect("temporary folder");
        let path = folder.path().join("schedule.sqlite");
        let store = SqliteStore::open(path.to_str().expect("utf-8 path")).expect("open");
        store
            .insert(
                &reservation("committed", "fleet-1", "robot-1", 0, 100 * SECOND),
                None,
                None,
            )
            .expect("insert");
        let (sender, receiver) = mpsc::channel();
        std::thread::scope(|scope| {
            let mut writer = lock(&store.writer);
            let transaction = writer
                .transaction_with_behavior(TransactionBehavior::Immediate)
                .expect("write transaction");
            transaction
                .execute("UPDATE reservations SET status = 'cancelled'", [])
                .expect("uncommitted write");
            scope.spawn(|| {
                let seen = store.active_on_map("map-a", SECOND).map(|active| active.len());
                let _ = sender.send(seen);
            });
            let seen = receiver.recv_timeout(Duration::from_secs(1));
            drop(transaction);
            drop(writer);
            assert!(matches!(seen, Ok(Ok(1))), "the read waited or failed: {seen:?}");
        });
    }
}
