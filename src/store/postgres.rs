//! [`ReservationStore`] on PostgreSQL, for several replicas sharing one schedule.
//!
//! Every replica opens the same database. What one process did alone with SQLite moves into the
//! database:
//! - **Per-map serialisation**: [`lease_map`](ReservationStore::lease_map) takes a session-level
//!   advisory lock on the map (`pg_advisory_lock`, key from the map id's SHA-256) on a
//!   connection held for the lease's life, so bookings and releases on one map are serialised
//!   across replicas from reading the active set to committing. A replica that dies mid-booking
//!   closes its connections, and the server frees its locks; nothing it did not commit is visible.
//! - **Idempotency** records are rows of the shared database: a retry sent to another replica
//!   finds the first answer, and two concurrent first uses collide on the primary key.
//! - **Migrations** run at start-up under an advisory lock of their own, so replicas starting at
//!   once apply each migration exactly once (`fleetplan_schema` holds the versions applied).
//!
//! Each reservation is stored whole as JSON text in `document` (text, not `jsonb`, so it reads
//! back byte for byte), with the columns queries filter on copied beside it, as in SQLite.
//! Commits are durable when they return (the server's default `synchronous_commit = on`).
//!
//! - **Schedule versions**: every write of a map's reservations appends its events to the map's
//!   change stream in the same transaction; the sequence number of the last one is the map's
//!   version, so each replica's in-memory active sets
//!   ([`ActiveSetCache`](super::cached::ActiveSetCache)) notice another replica's writes and
//!   catch up by applying the events since. (Migration 2's `schedule_versions` counted writes
//!   for this before the stream existed; it is no longer written.)

use std::str::FromStr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use postgres::{GenericClient, NoTls, Row, Transaction};
use r2d2_postgres::PostgresConnectionManager;
use sha2::{Digest, Sha256};

use super::migrations::POSTGRES_MIGRATIONS;
use super::{
    document_of, event_kind, insert_events, status_name, to_sql_limit, EventKind, IdempotencyRecord,
    MapLease, Micros, Release, Reservation, ReservationFilter, ReservationStatus, ReservationStore,
    ScheduleEvent, StoreError,
};
use crate::scenario::Workspace;

type Pool = r2d2::Pool<Connections>;
type PooledClient = r2d2::PooledConnection<Connections>;

/// Connections kept open at most: every lease in progress holds one, reads and writes take one
/// each for their statement.
const MAX_CONNECTIONS: u32 = 16;
/// How long a request waits for a free connection before failing.
const CONNECTION_WAIT: Duration = Duration::from_secs(10);
/// Connect timeout when the URL names none.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);
/// Advisory lock key held while migrating (map leases use keys from hashes of map ids; a
/// collision with this one only makes that map wait for a migration).
const MIGRATION_LOCK: i64 = 0x666c_6565_7470_6c6e; // "fleetpln"

/// SQL for "when the reservation's space-time ends": `expires_at`, or `released_at` if earlier.
const ENDS_AT: &str = "LEAST(expires_at, COALESCE(released_at, expires_at))";

impl From<postgres::Error> for StoreError {
    fn from(error: postgres::Error) -> Self {
        StoreError::Backend(Box::new(error))
    }
}

impl From<r2d2::Error> for StoreError {
    fn from(error: r2d2::Error) -> Self {
        StoreError::Backend(Box::new(error))
    }
}

/// rust-postgres's r2d2 manager, except that the check at every checkout also frees any session
/// lock left on the connection: a lease whose unlock failed on a connection still open can never
/// hold its map for the next user of that connection.
#[derive(Debug)]
struct Connections(PostgresConnectionManager<NoTls>);

impl r2d2::ManageConnection for Connections {
    type Connection = postgres::Client;
    type Error = postgres::Error;

    fn connect(&self) -> Result<postgres::Client, postgres::Error> {
        self.0.connect()
    }

    fn is_valid(&self, client: &mut postgres::Client) -> Result<(), postgres::Error> {
        client.simple_query("SELECT pg_advisory_unlock_all()").map(|_| ())
    }

    fn has_broken(&self, client: &mut postgres::Client) -> bool {
        self.0.has_broken(client)
    }
}

/// The PostgreSQL store. See the module documentation.
pub struct PostgresStore {
    /// The URL without its password, for logs.
    shown: String,
    /// Always `Some` but while dropping.
    pool: Option<Pool>,
}

impl Drop for PostgresStore {
    /// Closes the connections on a thread of their own: the blocking client closes a connection
    /// by running its own runtime, which may not start on an async worker (where the last handle
    /// of a server's state is often dropped).
    fn drop(&mut self) {
        if let Some(pool) = self.pool.take() {
            let _ = std::thread::spawn(move || drop(pool)).join();
        }
    }
}

impl std::fmt::Debug for PostgresStore {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter
            .debug_struct("PostgresStore")
            .field("url", &self.shown)
            .finish_non_exhaustive()
    }
}

/// `url` with any password (in the user info or a `password=` option) replaced by `***`, for
/// logs and messages.
pub fn redacted(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_owned();
    };
    let authority_end = rest.find(['/', '?']).unwrap_or(rest.len());
    let (authority, tail) = rest.split_at(authority_end);
    let authority = match authority.rsplit_once('@') {
        Some((user_info, host)) => match user_info.split_once(':') {
            Some((user, _password)) => format!("{user}:***@{host}"),
            None => authority.to_owned(),
        },
        None => authority.to_owned(),
    };
    let tail = match tail.split_once('?') {
        Some((path, query)) => {
            let options: Vec<String> = query
                .split('&')
                .map(|option| match option.split_once('=') {
                    Some((name, _)) if name.eq_ignore_ascii_case("password") => format!("{name}=***"),
                    _ => option.to_owned(),
                })
                .collect();
            format!("{path}?{}", options.join("&"))
        }
        None => tail.to_owned(),
    };
    format!("{scheme}://{authority}{tail}")
}

/// Whether `db` names a PostgreSQL database (`postgres://` or `postgresql://`).
pub fn is_postgres_url(db: &str) -> bool {
    db.starts_with("postgres://") || db.starts_with("postgresql://")
}

impl PostgresStore {
    /// Connects to `url` (`postgres://USER[:PASSWORD]@HOST[:PORT]/DB[?options]`) and brings the
    /// schema up to date. Safe to call from async code: the blocking client runs on a thread of
    /// its own here.
    pub fn open(url: &str) -> Result<Self, StoreError> {
        let shown = redacted(url);
        let mut config = postgres::Config::from_str(url).map_err(|error| {
            StoreError::Backend(format!("invalid PostgreSQL URL {shown}: {error}").into())
        })?;
        if config.get_connect_timeout().is_none() {
            config.connect_timeout(CONNECT_TIMEOUT);
        }
        if config.get_application_name().is_none() {
            config.application_name("fleetplan");
        }
        std::thread::scope(|scope| {
            scope
                .spawn(|| {
                    let manager = Connections(PostgresConnectionManager::new(config, NoTls));
                    let pool = r2d2::Pool::builder()
                        .max_size(MAX_CONNECTIONS)
                        .min_idle(Some(1))
                        .test_on_check_out(true)
                        .connection_timeout(CONNECTION_WAIT)
                        .build(manager)
                        .map_err(|error| {
                            StoreError::Backend(format!("cannot connect to {shown}: {error}").into())
                        })?;
                    migrate(&mut pool.get()?)?;
                    Ok(Self {
                        shown: shown.clone(),
                        pool: Some(pool),
                    })
                })
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    }

    fn client(&self) -> Result<PooledClient, StoreError> {
        let pool = self.pool.as_ref().expect("the pool lives as long as the store");
        Ok(pool.get()?)
    }

    /// Runs `operation` in a transaction and commits it; an error rolls everything back.
    fn write<T>(
        &self,
        operation: impl FnOnce(&mut Transaction<'_>) -> Result<T, StoreError>,
    ) -> Result<T, StoreError> {
        let mut client = self.client()?;
        let mut transaction = client.transaction()?;
        let result = operation(&mut transaction)?;
        transaction.commit()?;
        Ok(result)
    }
}

/// Applies the migrations not yet applied, each in its own transaction with its version, under
/// [`MIGRATION_LOCK`] (a replica starting at the same time waits, then finds them applied).
fn migrate(client: &mut PooledClient) -> Result<(), StoreError> {
    client.execute("SELECT pg_advisory_lock($1)", &[&MIGRATION_LOCK])?;
    let migrated = apply_migrations(client);
    let unlocked = client.execute("SELECT pg_advisory_unlock($1)", &[&MIGRATION_LOCK]);
    migrated?;
    unlocked?;
    Ok(())
}

fn apply_migrations(client: &mut PooledClient) -> Result<(), StoreError> {
    client.batch_execute(
        "CREATE TABLE IF NOT EXISTS fleetplan_schema (
             version INTEGER PRIMARY KEY,
             applied_at TIMESTAMPTZ NOT NULL DEFAULT now()
         )",
    )?;
    let applied: i32 = client
        .query_one("SELECT COALESCE(MAX(version), 0) FROM fleetplan_schema", &[])?
        .get(0);
    let applied = usize::try_from(applied)
        .map_err(|_| StoreError::Corrupt(format!("negative schema version {applied}")))?;
    if applied > POSTGRES_MIGRATIONS.len() {
        return Err(StoreError::Corrupt(format!(
            "schema version {applied} is newer than this build's {}",
            POSTGRES_MIGRATIONS.len()
        )));
    }
    for (index, migration) in POSTGRES_MIGRATIONS.iter().enumerate().skip(applied) {
        let version = i32::try_from(index + 1).unwrap_or(i32::MAX);
        let mut transaction = client.transaction()?;
        transaction.batch_execute(migration)?;
        transaction.execute("INSERT INTO fleetplan_schema (version) VALUES ($1)", &[&version])?;
        transaction.commit()?;
    }
    Ok(())
}

/// The advisory lock key of a map: the first 8 bytes of its id's SHA-256.
fn lease_key(map_id: &str) -> i64 {
    let digest = Sha256::digest(map_id.as_bytes());
    let mut bytes = [0; 8];
    bytes.copy_from_slice(&digest[..8]);
    i64::from_be_bytes(bytes)
}

/// A held advisory lock; dropping it unlocks. When that fails the connection is broken (and the
/// server drops the session's locks with it) or the next checkout's check frees them.
struct HeldLease {
    client: PooledClient,
}

impl Drop for HeldLease {
    fn drop(&mut self) {
        // Every session lock of the connection, so none can outlive the lease in the pool.
        if let Err(error) = self.client.execute("SELECT pg_advisory_unlock_all()", &[]) {
            tracing::warn!(%error, "unlocking a map lease failed; freed at the connection's next checkout");
        }
    }
}

/// Parses a row of `(id, document)`.
fn reservation_from_row(row: &Row) -> Result<Reservation, StoreError> {
    let id: String = row.try_get(0)?;
    let document: String = row.try_get(1)?;
    serde_json::from_str(&document).map_err(|error| StoreError::Corrupt(format!("reservation {id}: {error}")))
}

/// The reservation `id`; inside a transaction its row stays locked until the commit.
fn load_reservation(
    client: &mut impl GenericClient,
    id: &str,
    for_update: bool,
) -> Result<Option<Reservation>, StoreError> {
    let sql = if for_update {
        "SELECT id, document FROM reservations WHERE id = $1 FOR UPDATE"
    } else {
        "SELECT id, document FROM reservations WHERE id = $1"
    };
    client
        .query_opt(sql, &[&id])?
        .map(|row| reservation_from_row(&row))
        .transpose()
}

/// Appends `events` (kind, time, reservation as left) to `map_id`'s change stream. The map's
/// `event_sequences` row stays locked until the commit, so sequence numbers follow commit order.
fn append_events(
    transaction: &mut Transaction<'_>,
    map_id: &str,
    events: &[(EventKind, Micros, Reservation)],
) -> Result<(), StoreError> {
    let count = i64::try_from(events.len()).unwrap_or(i64::MAX);
    let last: i64 = transaction
        .query_one(
            "INSERT INTO event_sequences (map_id, last) VALUES ($1, $2)
             ON CONFLICT (map_id) DO UPDATE SET last = event_sequences.last + $2
             RETURNING last",
            &[&map_id, &count],
        )?
        .try_get(0)?;
    for (offset, (kind, at, reservation)) in (1..).zip(events) {
        transaction.execute(
            "INSERT INTO events (map_id, sequence, kind, at, document) VALUES ($1, $2, $3, $4, $5)",
            &[
                &map_id,
                &(last - count + offset),
                &kind.name(),
                at,
                &document_of(reservation)?,
            ],
        )?;
    }
    Ok(())
}

/// Parses a row of `(sequence, kind, at, document)`.
fn event_from_row(row: &Row) -> Result<ScheduleEvent, StoreError> {
    let sequence: i64 = row.try_get(0)?;
    let kind: String = row.try_get(1)?;
    let document: String = row.try_get(3)?;
    Ok(ScheduleEvent {
        sequence,
        kind: event_kind(&kind)?,
        at: row.try_get(2)?,
        reservation: serde_json::from_str(&document)
            .map_err(|error| StoreError::Corrupt(format!("event {sequence}: {error}")))?,
    })
}

/// Writes a revised reservation's times, status and document.
fn update_whole(transaction: &mut Transaction<'_>, reservation: &Reservation) -> Result<(), StoreError> {
    transaction.execute(
        "UPDATE reservations SET depart_at = $1, expires_at = $2, released_at = $3, status = $4,
             document = $5 WHERE id = $6",
        &[
            &reservation.depart_at,
            &reservation.expires_at,
            &reservation.released_at,
            &status_name(reservation.status),
            &document_of(reservation)?,
            &reservation.id,
        ],
    )?;
    Ok(())
}

/// Writes a reservation's new status and release time to its columns and document.
fn update_ending(transaction: &mut Transaction<'_>, reservation: &Reservation) -> Result<(), StoreError> {
    transaction.execute(
        "UPDATE reservations SET status = $1, released_at = $2, document = $3 WHERE id = $4",
        &[
            &status_name(reservation.status),
            &reservation.released_at,
            &document_of(reservation)?,
            &reservation.id,
        ],
    )?;
    Ok(())
}

impl ReservationStore for PostgresStore {
    fn save_map(&self, map_id: &str, workspace: &Workspace, registered_at: Micros) -> Result<(), StoreError> {
        let document = serde_json::to_string(workspace)
            .map_err(|error| StoreError::Corrupt(format!("map {map_id} cannot be serialised: {error}")))?;
        self.client()?.execute(
            "INSERT INTO maps (map_id, workspace, created_at) VALUES ($1, $2, $3)
             ON CONFLICT (map_id) DO NOTHING",
            &[&map_id, &document, &registered_at],
        )?;
        Ok(())
    }

    fn load_map(&self, map_id: &str) -> Result<Option<Workspace>, StoreError> {
        let row = self
            .client()?
            .query_opt("SELECT workspace FROM maps WHERE map_id = $1", &[&map_id])?;
        row.map(|row| {
            let document: String = row.try_get(0)?;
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
             WHERE map_id = $1 AND status = 'active' AND expires_at > $2 AND {ENDS_AT} > $2
               AND ($3::TEXT IS NULL OR fleet = $3)
               AND ($4::TEXT IS NULL OR robot_id = $4)
               AND ($5::BIGINT IS NULL OR {ENDS_AT} > $5)
               AND ($6::BIGINT IS NULL OR created_at < $6)
             ORDER BY created_at, id"
        );
        let rows = self.client()?.query(
            &sql,
            &[
                &filter.map_id,
                &now,
                &filter.fleet,
                &filter.robot,
                &filter.from,
                &filter.until,
            ],
        )?;
        rows.iter().map(reservation_from_row).collect()
    }

    fn get(&self, id: &str) -> Result<Option<Reservation>, StoreError> {
        load_reservation(&mut *self.client()?, id, false)
    }

    /// A record whose (scope, key) is already stored and live fails the whole insert (nothing is
    /// written): the caller looks the key up first, so this only happens to a concurrent retry,
    /// on this replica or another.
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
                let mut replaced = load_reservation(transaction, replaced_id, true)?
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
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10)",
                &[
                    &reservation.id,
                    &reservation.map_id,
                    &reservation.fleet,
                    &reservation.robot.id,
                    &reservation.created_at,
                    &reservation.depart_at,
                    &reservation.expires_at,
                    &reservation.released_at,
                    &status_name(reservation.status),
                    &document,
                ],
            )?;
            if let Some(record) = idempotency {
                let written = transaction.execute(
                    "INSERT INTO idempotency (scope, key, request_hash, status, body, created_at)
                     VALUES ($1, $2, $3, $4, $5, $6)
                     ON CONFLICT (scope, key) DO UPDATE SET request_hash = excluded.request_hash,
                         status = excluded.status, body = excluded.body, created_at = excluded.created_at
                     WHERE idempotency.created_at < $7",
                    &[
                        &record.scope,
                        &record.key,
                        &record.request_hash,
                        &i32::from(record.status),
                        &record.body,
                        &record.created_at,
                        &record.expired_before,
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
            let Some(mut reservation) = load_reservation(transaction, id, true)? else {
                return Ok(Release::NotFound);
            };
            if !reservation.is_active_at(at) {
                return Ok(Release::AlreadyEnded(reservation));
            }
            reservation.status = status;
            reservation.released_at = Some(at);
            update_ending(transaction, &reservation)?;
            let map_id = reservation.map_id.clone();
            append_events(
                transaction,
                &map_id,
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
                let stored = load_reservation(transaction, &reservation.id, true)?;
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
        self.client()?
            .query(
                "SELECT sequence, kind, at, document FROM events
                 WHERE map_id = $1 AND sequence > $2 ORDER BY sequence LIMIT $3",
                &[&map_id, &after, &to_sql_limit(limit)],
            )?
            .iter()
            .map(event_from_row)
            .collect()
    }

    /// Rows another replica is recording are skipped (`SKIP LOCKED`); maps are appended to in
    /// the order of their ids, so two replicas recording at once cannot deadlock.
    fn record_expiries(&self, now: Micros, batch: usize) -> Result<usize, StoreError> {
        self.write(|transaction| {
            let mut expired = transaction
                .query(
                    "SELECT id, document FROM reservations
                     WHERE status = 'active' AND NOT expiry_recorded AND expires_at <= $1
                     ORDER BY expires_at, id LIMIT $2 FOR UPDATE SKIP LOCKED",
                    &[&now, &to_sql_limit(batch)],
                )?
                .iter()
                .map(reservation_from_row)
                .collect::<Result<Vec<_>, _>>()?;
            expired.sort_by(|a, b| (&a.map_id, a.expires_at, &a.id).cmp(&(&b.map_id, b.expires_at, &b.id)));
            for reservation in &expired {
                transaction.execute(
                    "UPDATE reservations SET expiry_recorded = TRUE WHERE id = $1",
                    &[&reservation.id],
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
        let row = self.client()?.query_opt(
            "SELECT request_hash, status, body, created_at FROM idempotency
             WHERE scope = $1 AND key = $2 AND created_at >= $3",
            &[&scope, &key, &not_before],
        )?;
        row.map(|row| {
            let status: i32 = row.try_get(1)?;
            Ok(IdempotencyRecord {
                scope: scope.to_owned(),
                key: key.to_owned(),
                request_hash: row.try_get(0)?,
                status: u16::try_from(status)
                    .map_err(|_| StoreError::Corrupt(format!("idempotency status {status}")))?,
                body: row.try_get(2)?,
                created_at: row.try_get(3)?,
                expired_before: 0,
            })
        })
        .transpose()
    }

    fn prune(
        &self,
        ended_before: Micros,
        idempotency_before: Micros,
        batch: usize,
    ) -> Result<usize, StoreError> {
        let limit = to_sql_limit(batch);
        let sql = format!(
            "DELETE FROM reservations WHERE id IN (
                 SELECT id FROM reservations
                 WHERE CASE WHEN status = 'active' THEN {ENDS_AT}
                            ELSE COALESCE(released_at, expires_at) END < $1
                 LIMIT $2)"
        );
        let mut client = self.client()?;
        let reservations = client.execute(&sql, &[&ended_before, &limit])?;
        let events = client.execute(
            "DELETE FROM events WHERE (map_id, sequence) IN (
                 SELECT map_id, sequence FROM events WHERE at < $1 LIMIT $2)",
            &[&ended_before, &limit],
        )?;
        let records = client.execute(
            "DELETE FROM idempotency WHERE (scope, key) IN (
                 SELECT scope, key FROM idempotency WHERE created_at < $1 LIMIT $2)",
            &[&idempotency_before, &limit],
        )?;
        usize::try_from(reservations + events + records)
            .map_err(|_| StoreError::Corrupt(format!("{reservations} + {events} + {records} rows deleted")))
    }

    fn count_active(&self, now: Micros) -> Result<u64, StoreError> {
        let sql =
            format!("SELECT COUNT(*) FROM reservations WHERE status = 'active' AND expires_at > $1 AND {ENDS_AT} > $1");
        let count: i64 = self.client()?.query_one(&sql, &[&now])?.try_get(0)?;
        u64::try_from(count).map_err(|_| StoreError::Corrupt(format!("negative count {count}")))
    }

    fn schedule_version(&self, map_id: &str) -> Result<Option<i64>, StoreError> {
        let row = self
            .client()?
            .query_opt("SELECT last FROM event_sequences WHERE map_id = $1", &[&map_id])?;
        Ok(Some(row.map_or(Ok(0), |row| row.try_get(0))?))
    }

    /// Waits for the map's advisory lock in the server's queue (first come, first served) with
    /// `lock_timeout` set to what is left until `until` ([`StoreError::MapBusy`] when it runs
    /// out); `None` waits as long as it takes.
    fn lease_map(&self, map_id: &str, until: Option<Instant>) -> Result<MapLease, StoreError> {
        let key = lease_key(map_id);
        let mut client = self.client()?;
        let wait_ms = until.map(|until| {
            let left = until.saturating_duration_since(Instant::now()).as_millis();
            u64::try_from(left).unwrap_or(u64::MAX).max(1)
        });
        // `lock_timeout` 0 is "no limit".
        client.batch_execute(&format!("SET lock_timeout = {}", wait_ms.unwrap_or(0)))?;
        let locked = client.execute("SELECT pg_advisory_lock($1)", &[&key]);
        let reset = client.batch_execute("RESET lock_timeout");
        match locked {
            Ok(_) => {
                reset?;
                Ok(MapLease::held(HeldLease { client }))
            }
            Err(error) if error.code() == Some(&postgres::error::SqlState::LOCK_NOT_AVAILABLE) => {
                Err(StoreError::MapBusy(map_id.to_owned()))
            }
            Err(error) => Err(error.into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passwords_never_reach_the_logs() {
        assert_eq!(
            redacted("postgres://fleet:s3cret@db.example:5432/fleetplan?sslmode=disable"),
            "postgres://fleet:***@db.example:5432/fleetplan?sslmode=disable"
        );
        assert_eq!(
            redacted("postgres://fleet@db:5432/fp"),
            "postgres://fleet@db:5432/fp"
        );
        assert_eq!(redacted("postgresql://db/fp"), "postgresql://db/fp");
        assert_eq!(redacted("data/fleetplan.db"), "data/fleetplan.db");
        assert_eq!(
            redacted("postgres://fleet@db/fp?sslmode=disable&password=s3cret&connect_timeout=5"),
            "postgres://fleet@db/fp?sslmode=disable&password=***&connect_timeout=5"
        );
    }

    #[test]
    fn urls_select_the_backend() {
        assert!(is_postgres_url("postgres://u@h:5432/d"));
        assert!(is_postgres_url("postgresql://u@h/d"));
        assert!(!is_postgres_url("data/fleetplan.db"));
        assert!(!is_postgres_url(":memory:"));
    }

    #[test]
    fn lease_keys_differ_per_map_and_stay_fixed() {
        assert_eq!(lease_key("a"), lease_key("a"));
        assert_ne!(lease_key("a"), lease_key("b"));
        assert_ne!(lease_key("a"), MIGRATION_LOCK);
    }

    #[test]
    fn a_bad_url_is_refused_naming_it_without_its_password() {
        let error =
            PostgresStore::open("postgres://u:pw@localhost/db?sslmode=sometimes").expect_err("invalid");
        let message = error.to_string();
        assert!(message.contains("invalid PostgreSQL URL"), "{message}");
        assert!(!message.contains("pw"), "{message}");
    }
}
