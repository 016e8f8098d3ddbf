//! The schema of the SQLite store as an ordered list of migrations. Migration `n` (counting from
//! one) brings the schema from version `n - 1` to `n`; `PRAGMA user_version` holds the version
//! reached. Released migrations are never edited: a change of schema is a new migration appended
//! to [`MIGRATIONS`].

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

/// Every migration in order; the schema version is the number applied.
pub const MIGRATIONS: &[&str] = &[CREATE_SCHEDULE];
