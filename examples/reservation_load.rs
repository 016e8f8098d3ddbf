//! Reservation throughput on one map: the service runs in this process on an ephemeral loopback
//! port with a file database (WAL, synchronous commits: the durability a real deployment has),
//! the 500-rack warehouse is registered, `--active` robots reserve routes that all leave ten
//! minutes from now and hold their goals for an hour, and then `--connections` clients
//! re-reserve those robots with the same departure (each request replaces the robot's
//! reservation, starting where it stands, so the schedule keeps its size) for `--duration`
//! seconds. Prints
//! requests per second, latency percentiles of the 201 answers, and the store's share of the
//! server-side latency (from the service's own `fleetplan_store_seconds` and request-duration
//! metrics).
//!
//! With `--steady`, a fleet manager's steady state instead: the 2,000-rack warehouse, `--active`
//! (default 1,000) reservations whose departures are spread over the next ten minutes (one every
//! 0.6 s, the first a minute from now) with the default hold at the goal (30 s), each request
//! replacing one robot's reservation with the same departure. The robots standing deepest in
//! the floor leave first (the aisle starts, then the inner wall ring, the outer ring last), and
//! the set-up books the last departure first: a reservation holds its start only once granted,
//! so each robot is planned knowing every robot that still stands while it drives (booked in
//! departure order, a robot's route runs through the places of robots not yet booked, which are
//! then refused).
//!
//! `--db postgres://USER@HOST:PORT/DB` runs on an empty PostgreSQL database instead, and
//! `--replicas 2` starts two servers (each its own store, locks and caches) on it, the clients
//! taking turns between them.
//!
//! ```sh
//! cargo run --release --example reservation_load -- --active 100 --connections 4 --duration 20
//! cargo run --release --example reservation_load -- --steady --connections 1 --duration 20
//! cargo run --release --example reservation_load -- --db postgres://postgres@127.0.0.1:5433/b1 --replicas 2
//! ```

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Parser;
use fleetplan::api::{AppState, ServeConfig};
use fleetplan::sample_maps::warehouse_scenario;
use serde_json::{json, Value};

#[derive(Debug, Parser)]
struct Args {
    /// Reservations held on the map while the load runs (default 100, with `--steady` 1,000).
    #[arg(long)]
    active: Option<usize>,
    /// A fleet manager's steady state: 2,000 racks, departures spread, default hold.
    #[arg(long)]
    steady: bool,
    /// Concurrent clients during the measurement.
    #[arg(long, default_value_t = 4)]
    connections: usize,
    /// Seconds of measurement, at most 300.
    #[arg(long, default_value_t = 20.0)]
    duration: f64,
    /// Database: a PostgreSQL URL of an empty database (`postgres://USER@HOST:PORT/DB`), or a
    /// SQLite file; default a fresh SQLite file in a temporary folder.
    #[arg(long)]
    db: Option<String>,
    /// Servers (replicas) on the database, clients spread over them in turn; more than one
    /// needs PostgreSQL.
    #[arg(long, default_value_t = 1)]
    replicas: usize,
}

const ROUTE: &str = "/v1/maps/{map_id}/reservations";

fn percentile(sorted: &[u64], fraction: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((fraction * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1] as f64 / 1e3
}

/// Sum of the store's operation seconds and of the reservation route's request seconds, over
/// every replica.
fn server_seconds(states: &[AppState]) -> (f64, f64) {
    let text: String = states
        .iter()
        .map(|state| state.metrics.render(&state.graphs))
        .collect();
    let mut store = 0.0;
    let mut requests = 0.0;
    for line in text.lines() {
        let Some((name, value)) = line.rsplit_once(' ') else {
            continue;
        };
        let value: f64 = value.parse().unwrap_or(0.0);
        if name.starts_with("fleetplan_store_seconds_sum") && !name.contains("\"prune\"") {
            store += value;
        } else if name.starts_with("fleetplan_http_request_duration_seconds_sum") && name.contains(ROUTE) {
            requests += value;
        }
    }
    (store, requests)
}

/// A reservation of `robot` leaving at `depart_at` (the same for the setup and every
/// replacement, so a replacement starts where the robot still stands: its start), holding its
/// goal for `hold_at_goal` seconds (`None`: the server's default).
fn reservation_body(robot: &fleetplan::scenario::Robot, depart_at: &str, hold_at_goal: Option<f64>) -> Value {
    let mut body = json!({
        "fleet": "bench",
        "robot": {"id": robot.id, "start": robot.start, "goal": robot.goal, "radius": robot.radius, "speed": robot.speed},
        "depart_at": depart_at,
        "deadline_ms": 30_000
    });
    if let Some(hold) = hold_at_goal {
        body["hold_at_goal"] = json!(hold);
    }
    body
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let active = args.active.unwrap_or(if args.steady { 1000 } else { 100 });
    if !(args.duration > 0.0 && args.duration <= 300.0) || args.connections == 0 || active == 0 {
        bail!("--duration must be in (0, 300], --connections and --active at least 1");
    }
    let postgres = args.db.as_deref().is_some_and(fleetplan::store::is_postgres_url);
    if args.replicas == 0 || (args.replicas > 1 && !postgres) {
        bail!("--replicas must be at least 1, and more than 1 needs a PostgreSQL --db");
    }
    let folder = tempfile::tempdir()?;
    let mut config = ServeConfig::for_tests();
    config.db = match &args.db {
        Some(db) => db.clone(),
        None => folder.path().join("bench.db").display().to_string(),
    };
    config.planning_queue = 256;
    let mut states = Vec::new();
    let mut addrs = Vec::new();
    for _ in 0..args.replicas {
        let state = AppState::new(config.clone())?;
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
        addrs.push(listener.local_addr()?);
        tokio::spawn(fleetplan::api::run(
            listener,
            state.clone(),
            std::future::pending(),
        ));
        states.push(state);
    }
    let addr = addrs[0];
    let client = reqwest::Client::builder().no_proxy().build()?;
    let (columns, rows, map_name) = if args.steady {
        (50, 40, "2,000-rack")
    } else {
        (25, 20, "500-rack")
    };
    let scenario = warehouse_scenario(columns, rows, active);
    let registered: Value = client
        .post(format!("http://{addr}/v1/maps"))
        .json(&scenario.workspace)
        .send()
        .await?
        .json()
        .await?;
    let map_id = registered["map_id"].as_str().context("no map_id")?.to_owned();
    let urls: Vec<String> = addrs
        .iter()
        .map(|addr| format!("http://{addr}/v1/maps/{map_id}/reservations"))
        .collect();
    let url = urls[0].clone();
    let now = time::OffsetDateTime::now_utc();
    let departure = |index: usize| -> anyhow::Result<String> {
        let at = if args.steady {
            now + time::Duration::seconds(60)
                + time::Duration::milliseconds(600 * (active - 1 - index) as i64)
        } else {
            now + time::Duration::seconds(600)
        };
        Ok(at.format(&time::format_description::well_known::Rfc3339)?)
    };
    let hold_at_goal = (!args.steady).then_some(3600.0);
    let setup = Instant::now();
    let mut booked = Vec::new();
    let mut setup_statuses = std::collections::BTreeMap::<u16, u64>::new();
    let mut setup_latencies = Vec::new();
    for (index, robot) in scenario.robots.iter().enumerate() {
        let body = reservation_body(robot, &departure(index)?, hold_at_goal);
        let sent = Instant::now();
        let response = client.post(&url).json(&body).send().await?;
        setup_latencies.push(sent.elapsed().as_micros() as u64);
        let status = response.status().as_u16();
        *setup_statuses.entry(status).or_default() += 1;
        if status == 201 {
            booked.push(body);
        }
    }
    setup_latencies.sort_unstable();
    println!(
        "setup:       {} of {} robots reserved on the {map_name} warehouse in {:.2} s (statuses {:?}; p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms)",
        booked.len(),
        active,
        setup.elapsed().as_secs_f64(),
        setup_statuses,
        percentile(&setup_latencies, 0.5),
        percentile(&setup_latencies, 0.99),
        setup_latencies.last().map_or(f64::NAN, |&max| max as f64 / 1e3)
    );
    if booked.is_empty() {
        bail!("no robot could be reserved");
    }
    let booked = Arc::new(booked);
    let next = Arc::new(AtomicUsize::new(0));
    let (store_before, requests_before) = server_seconds(&states);
    let started = Instant::now();
    let stop_at = started + Duration::from_secs_f64(args.duration);
    let mut clients = Vec::new();
    for index in 0..args.connections {
        let url = urls[index % urls.len()].clone();
        let (client, booked, next) = (client.clone(), booked.clone(), next.clone());
        clients.push(tokio::spawn(async move {
            let mut latencies = Vec::new();
            let mut statuses = std::collections::BTreeMap::<u16, u64>::new();
            while Instant::now() < stop_at {
                let body = &booked[next.fetch_add(1, Ordering::Relaxed) % booked.len()];
                let sent = Instant::now();
                let Ok(response) = client.post(&url).json(body).send().await else {
                    *statuses.entry(0).or_default() += 1;
                    continue;
                };
                let status = response.status().as_u16();
                let _ = response.bytes().await;
                if status == 201 {
                    latencies.push(sent.elapsed().as_micros() as u64);
                }
                *statuses.entry(status).or_default() += 1;
            }
            (latencies, statuses)
        }));
    }
    let mut latencies = Vec::new();
    let mut statuses = std::collections::BTreeMap::<u16, u64>::new();
    for handle in clients {
        let (own, counts) = handle.await?;
        latencies.extend(own);
        for (status, count) in counts {
            *statuses.entry(status).or_default() += count;
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    let (store_after, requests_after) = server_seconds(&states);
    latencies.sort_unstable();
    let (store, clock) = (states[0].store.clone(), states[0].clock.clone());
    let active = tokio::task::spawn_blocking(move || store.count_active(clock.now())).await??;
    println!(
        "load:        {} clients on {} replica(s) for {:.1} s, {} reservations active afterwards",
        args.connections, args.replicas, args.duration, active
    );
    println!(
        "throughput:  {} reservations (201) in {elapsed:.2} s = {:.1} per second",
        latencies.len(),
        latencies.len() as f64 / elapsed
    );
    println!(
        "latency ms:  p50 {:.2}  p90 {:.2}  p99 {:.2}  max {:.2}",
        percentile(&latencies, 0.5),
        percentile(&latencies, 0.9),
        percentile(&latencies, 0.99),
        latencies.last().map_or(f64::NAN, |&max| max as f64 / 1e3)
    );
    let store = store_after - store_before;
    let requests = requests_after - requests_before;
    println!(
        "store share: {:.1} % of server-side request time ({store:.3} s of {requests:.3} s)",
        100.0 * store / requests.max(f64::MIN_POSITIVE)
    );
    let served = statuses.values().sum::<u64>().max(1) as f64;
    println!(
        "per request: {:.2} ms of store work, {:.2} ms wall clock between answers (one map: serialised)",
        1e3 * store / served,
        1e3 * elapsed / served
    );
    let statuses: Vec<String> = statuses
        .iter()
        .map(|(status, count)| format!("{status}: {count}"))
        .collect();
    println!("statuses:    {}", statuses.join(", "));
    Ok(())
}
