//! The service's configuration: one typed structure read at start-up from command-line flags,
//! each with an environment-variable fallback.

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Args, FromArgMatches, ValueEnum};

/// How log lines are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines.
    Text,
    /// One JSON object per line.
    Json,
}

/// Settings of `fleetplan serve`.
#[derive(Debug, Clone, PartialEq, Args)]
pub struct ServeConfig {
    /// Address to listen on.
    #[arg(long, env = "FLEETPLAN_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Plans computed at the same time (threads of the blocking pool); default: the number of cores.
    #[arg(long, env = "FLEETPLAN_PLANNING_WORKERS", default_value_t = default_workers())]
    pub planning_workers: usize,
    /// Planning requests allowed to wait for a worker; beyond that the answer is 503 with Retry-After.
    #[arg(long, env = "FLEETPLAN_PLANNING_QUEUE", default_value_t = 32)]
    pub planning_queue: usize,
    /// Planning deadline of a request that names none, milliseconds.
    #[arg(long, env = "FLEETPLAN_DEFAULT_DEADLINE_MS", default_value_t = 10_000)]
    pub default_deadline_ms: u64,
    /// Largest planning deadline a request may ask for, milliseconds.
    #[arg(long, env = "FLEETPLAN_MAX_DEADLINE_MS", default_value_t = 60_000)]
    pub max_deadline_ms: u64,
    /// Largest accepted request body, bytes.
    #[arg(long, env = "FLEETPLAN_BODY_LIMIT_BYTES", default_value_t = 10 * 1024 * 1024)]
    pub body_limit_bytes: usize,
    /// Most robots in one planning request.
    #[arg(long, env = "FLEETPLAN_MAX_ROBOTS", default_value_t = 500)]
    pub max_robots: usize,
    /// Most obstacle vertices in one map.
    #[arg(long, env = "FLEETPLAN_MAX_VERTICES", default_value_t = 200_000)]
    pub max_vertices: usize,
    /// Memory budget of one planning request's geometry (inflated obstacles, their union, the
    /// visibility graph), MiB, estimated from point and edge counts; a request that would need
    /// more is refused with 422 `limit-exceeded` instead of being computed.
    #[arg(long, env = "FLEETPLAN_REQUEST_MEMORY_MIB", default_value_t = 256)]
    pub request_memory_mib: u64,
    /// Memory budget of the graph cache (configuration spaces and visibility graphs), MiB.
    #[arg(long, env = "FLEETPLAN_CACHE_MIB", default_value_t = 512)]
    pub cache_mib: u64,
    /// Drop a cached graph after this many seconds without use; unset: only the budget evicts.
    #[arg(long, env = "FLEETPLAN_CACHE_IDLE_SECONDS")]
    pub cache_idle_seconds: Option<u64>,
    /// Most registered maps kept in memory, and most maps whose reservation index is kept between
    /// bookings (least recently used ones go first; a dropped one is read or made again when next
    /// needed).
    #[arg(long, env = "FLEETPLAN_MAX_MAPS", default_value_t = 1000)]
    pub max_maps: u64,
    /// On SIGTERM or ctrl-c, how long `/readyz` answers 503 while requests are still served
    /// normally, so that load balancers stop sending traffic before the listener closes,
    /// milliseconds.
    #[arg(long, env = "FLEETPLAN_SHUTDOWN_DRAIN_MS", default_value_t = 5_000)]
    pub shutdown_drain_ms: u64,
    /// A connection that began a request head and has not finished it after this long is closed
    /// (slow or stalled clients), milliseconds.
    #[arg(long, env = "FLEETPLAN_HEADER_READ_TIMEOUT_MS", default_value_t = 10_000)]
    pub header_read_timeout_ms: u64,
    /// A request body must arrive whole within this long after its head, else the request fails
    /// (400) and its connection is closed, milliseconds.
    #[arg(long, env = "FLEETPLAN_BODY_READ_TIMEOUT_MS", default_value_t = 30_000)]
    pub body_read_timeout_ms: u64,
    /// A connection with no request in flight and no byte read or written for this long is
    /// closed (idle keep-alive), milliseconds.
    #[arg(long, env = "FLEETPLAN_IDLE_TIMEOUT_MS", default_value_t = 60_000)]
    pub idle_timeout_ms: u64,
    /// Most connections open at once; further clients wait in the listen backlog until one closes.
    #[arg(long, env = "FLEETPLAN_MAX_CONNECTIONS", default_value_t = 512)]
    pub max_connections: usize,
    /// Log format.
    #[arg(long, env = "LOG_FORMAT", value_enum, default_value_t = LogFormat::Text)]
    pub log_format: LogFormat,
    /// Database of maps and reservations: a SQLite file (created with its folder if missing;
    /// `:memory:` keeps everything in memory and loses it at exit), or a PostgreSQL URL
    /// `postgres://USER[:PASSWORD]@HOST:PORT/DB` shared by several replicas (migrated at start-up).
    #[arg(long, env = "FLEETPLAN_DB", default_value = "data/fleetplan.db")]
    pub db: String,
    /// API keys as comma-separated `fleet:key` pairs; with keys (here or in the file) every
    /// reservation endpoint needs `Authorization: Bearer <key>`.
    #[arg(long, env = "FLEETPLAN_API_KEYS", hide_env_values = true)]
    pub api_keys: Option<String>,
    /// File of API keys, one `fleet:key` per line (`#` starts a comment).
    #[arg(long, env = "FLEETPLAN_API_KEYS_FILE")]
    pub api_keys_file: Option<PathBuf>,
    /// How long a robot stays parked at its goal after arriving when the request names no
    /// `hold_at_goal`, seconds.
    #[arg(long, env = "FLEETPLAN_HOLD_AT_GOAL_SECONDS", default_value_t = 30.0)]
    pub hold_at_goal_seconds: f64,
    /// Latest arrival after departure a reservation may plan for when the request names no
    /// `horizon`, seconds.
    #[arg(long, env = "FLEETPLAN_HORIZON_SECONDS", default_value_t = 600.0)]
    pub horizon_seconds: f64,
    /// How long an `Idempotency-Key` answer is kept and replayed, seconds.
    #[arg(long, env = "FLEETPLAN_IDEMPOTENCY_SECONDS", default_value_t = 86_400)]
    pub idempotency_seconds: u64,
    /// Ended reservations stay readable by id this long before they are pruned, seconds.
    #[arg(long, env = "FLEETPLAN_RETENTION_SECONDS", default_value_t = 3_600)]
    pub retention_seconds: u64,
    /// Seconds between two prunings of ended reservations and old idempotency answers.
    #[arg(long, env = "FLEETPLAN_PRUNE_INTERVAL_SECONDS", default_value_t = 60)]
    pub prune_interval_seconds: u64,
    /// Most reservations active at once on one map; a new robot beyond that is refused (422).
    #[arg(long, env = "FLEETPLAN_MAX_RESERVATIONS_PER_MAP", default_value_t = 5_000)]
    pub max_reservations_per_map: usize,
    /// Most change streams (`GET /v1/maps/{map_id}/events`) open at once; beyond, 503.
    #[arg(long, env = "FLEETPLAN_MAX_EVENT_STREAMS", default_value_t = 64)]
    pub max_event_streams: usize,
    /// A change stream closes after this many seconds (clients reconnect with `Last-Event-ID`).
    #[arg(long, env = "FLEETPLAN_EVENT_STREAM_SECONDS", default_value_t = 300)]
    pub event_stream_seconds: u64,
}

fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(2, |cores| cores.get())
}

impl ServeConfig {
    /// The defaults, as `fleetplan serve` with no flags and no environment would have them, but on
    /// an ephemeral port of 127.0.0.1 with an in-memory database and no shutdown drain (for tests
    /// and embedding).
    pub fn for_tests() -> Self {
        Self {
            addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            planning_workers: 2,
            shutdown_drain_ms: 0,
            db: ":memory:".to_owned(),
            ..Self::defaults()
        }
    }

    /// Every setting at the parser's default, as `fleetplan serve` with no flags would have it,
    /// with the environment ignored (derived from the flags' declarations, so it cannot drift).
    pub fn defaults() -> Self {
        let command = Self::augment_args(clap::Command::new("serve")).mut_args(|arg| arg.env(None));
        let matches = command
            .try_get_matches_from(["serve"])
            .expect("every serve flag has a default or is optional");
        Self::from_arg_matches(&matches).expect("the defaults are valid settings")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settings the tests ran with when `for_tests` listed every value by hand.
    #[test]
    fn test_settings_are_the_parser_defaults_on_a_loopback_port_in_memory() {
        let expected = ServeConfig {
            addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            planning_workers: 2,
            planning_queue: 32,
            default_deadline_ms: 10_000,
            max_deadline_ms: 60_000,
            body_limit_bytes: 10 * 1024 * 1024,
            max_robots: 500,
            max_vertices: 200_000,
            request_memory_mib: 256,
            cache_mib: 512,
            cache_idle_seconds: None,
            max_maps: 1000,
            shutdown_drain_ms: 0,
            header_read_timeout_ms: 10_000,
            body_read_timeout_ms: 30_000,
            idle_timeout_ms: 60_000,
            max_connections: 512,
            log_format: LogFormat::Text,
            db: ":memory:".to_owned(),
            api_keys: None,
            api_keys_file: None,
            hold_at_goal_seconds: 30.0,
            horizon_seconds: 600.0,
            idempotency_seconds: 86_400,
            retention_seconds: 3_600,
            prune_interval_seconds: 60,
            max_reservations_per_map: 5_000,
            max_event_streams: 64,
            event_stream_seconds: 300,
        };
        assert_eq!(ServeConfig::for_tests(), expected);
        let defaults = ServeConfig::defaults();
        assert_eq!(defaults.addr, SocketAddr::from(([127, 0, 0, 1], 8080)));
        assert_eq!(defaults.db, "data/fleetplan.db");
        assert_eq!(defaults.shutdown_drain_ms, 5_000);
        assert_eq!(defaults.planning_workers, default_workers());
    }
}
