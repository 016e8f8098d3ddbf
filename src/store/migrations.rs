//! The schemas of the stores as ordered lists of migrations, one list per backend. Migration `n`
//! (counting from one) brings the schema from version `n - 1` to `n`; SQLite keeps the version
//! reached in `PRAGMA user_version`, PostgreSQL in the table `fleetplan_schema`. Released
//! migrations are never edited: a change of schema is a new migration appended to its list.

/// Version 1: maps, reservations (the whole [`super::Reservation`] as JSON in `document`, with
/// the columns queries filter on copied beside it) and idempotency records. Times are
/// microseconds since the Unix epoch.
const CREATE_SCHEDULE: &str = "
CREATE TABLE maps (
    map_id TEXT PRIMARY KEY,
    workspace TEXT NOT NULL,
    created_at INTEGER
);

CREATE TABLE reservations (
    id TEXT PRIMARY KEY,
    map_id TEXT NOT NULL,
    fleet TEXT NOT NULL,
    robot_id TEXT NOT NULL,
    created_at INTEGER NOT NULL,
    depart_at INTEGER NOT NULL,
    expires_at INTEGER NOT NULL,
    released_at INTEGER NULL,
    status TEXT NOT NULL,
    document TEXT NOT NULL
);

CREATE INDEX reservations_by_map ON reservations (map_id, status, expires_at);
CREATE INDEX reservations_by_robot ON reservations (fleet, robot_id);

CREATE TABLE idempotency (
    scope TEXT NOT NULL,
    key TEXT NOT NULL,
    request_hash TEXT NOT NULL,
    status INTEGER NOT NULL,
    body TEXT NOT NULL,
    created_at INTEGER NOT NULL,
    PRIMARY KEY (scope, key)
);

CREATE INDEX idempotency_by_age ON idempotency (created_at);
";

/// Version 2: each map's change stream. `events` holds every change in commit order, numbered
/// per map by `event_sequences` (the row is written in the change's own transaction);
/// `expiry_recorded` marks reservations whose expiry is in the stream (those that expired before
/// the stream existed count as recorded, so an upgrade sends no burst of stale expiries).
const CREATE_EVENTS: &str = "
CREATE TABLE event_sequences (
    map_id TEXT PRIMARY KEY,
    last INTEGER NOT NULL
);

CREATE TABLE events (
    map_id TEXT NOT NULL,
    sequence INTEGER NOT NULL,
    kind TEXT NOT NULL,
    at INTEGER NOT NULL,
    document TEXT NOT NULL,
    PRIMARY KEY (map_id, sequence)
);

CREATE INDEX events_by_age ON events (at);

ALTER TABLE reservations ADD COLUMN expiry_recorded INTEGER NOT NULL DEFAULT 0;
UPDATE reservations SET expiry_recorded = 1 WHERE expires_at <= CAST(strftime('%s', 'now') AS INTEGER) * 1000000;
CREATE INDEX reservations_to_expire ON reservations (status, expiry_recorded, expires_at);
";

/// Every SQLite migration in order; the schema version is the number applied.
pub const SQLITE_MIGRATIONS: &[&str] = &[CREATE_SCHEDULE, CREATE_EVENTS];

/// PostgreSQL version 1: the same tables as [`CREATE_SCHEDULE`] (times `BIGINT` microseconds,
/// documents `TEXT` so they read back byte for byte).
const CREATE_SCHEDULE_POSTGRES: &str = "
CREATE TABLE maps (
    map_id TEXT PRIMARY KEY,
    workspace TEXT NOT NULL,
    created_at BIGINT
);

CREATE TABLE reservations (
    id TEXT PRIMARY KEY,
    map_id TEXT NOT NULL,
    fleet TEXT NOT NULL,
    robot_id TEXT NOT NULL,
    created_at BIGINT NOT NULL,
    depart_at BIGINT NOT NULL,
    expires_at BIGINT NOT NULL,
    released_at BIGINT NULL,
    status TEXT NOT NULL,
    document TEXT NOT NULL
);

CREATE INDEX reservations_by_map ON reservations (map_id, status, expires_at);
CREATE INDEX reservations_by_robot ON reservations (fleet, robot_id);

CREATE TABLE idempotency (
    scope TEXT NOT NULL,
    key TEXT NOT NULL,
    request_hash TEXT NOT NULL,
    status INTEGER NOT NULL,
    body TEXT NOT NULL,
    created_at BIGINT NOT NULL,
    PRIMARY KEY (scope, key)
);

CREATE INDEX idempotency_by_age ON idempotency (created_at);
";

/// PostgreSQL version 2: each map's schedule version (writes counted, see
/// `ReservationStore::schedule_version`), which the replicas' in-memory copies check.
const SCHEDULE_VERSIONS_POSTGRES: &str = "
CREATE TABLE schedule_versions (
    map_id TEXT PRIMARY KEY,
    version BIGINT NOT NULL
);
";

/// PostgreSQL version 3: the change stream, as [`CREATE_EVENTS`]. A change locks its map's
/// `event_sequences` row until it commits, so one map's sequence numbers follow commit order
/// whichever replica writes.
const CREATE_EVENTS_POSTGRES: &str = "
CREATE TABLE event_sequences (
    map_id TEXT PRIMARY KEY,
    last BIGINT NOT NULL
);

CREATE TABLE events (
    map_id TEXT NOT NULL,
    sequence BIGINT NOT NULL,
    kind TEXT NOT NULL,
    at BIGINT NOT NULL,
    document TEXT NOT NULL,
    PRIMARY KEY (map_id, sequence)
);

CREATE INDEX events_by_age ON events (at);

ALTER TABLE reservations ADD COLUMN expiry_recorded BOOLEAN NOT NULL DEFAULT FALSE;
UPDATE reservations SET expiry_recorded = TRUE
    WHERE expires_at <= (EXTRACT(EPOCH FROM now()) * 1000000)::BIGINT;
CREATE INDEX reservations_to_expire ON reservations (status, expiry_recorded, expires_at);
";

/// Every PostgreSQL migration in order.
pub const POSTGRES_MIGRATIONS: &[&str] = &[
    CREATE_SCHEDULE_POSTGRES,
    SCHEDULE_VERSIONS_POSTGRES,
    CREATE_EVENTS_POSTGRES,
];
