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
//! ```sh
//! cargo run --release --example reservation_load -- --active 100 --connections 4 --duration 20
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
    /// Reservations held on the map while the load runs.
    #[arg(long, default_value_t = 100)]
    active: usize,
    /// Concurrent clients during the measurement.
    #[arg(long, default_value_t = 4)]
    connections: usize,
    /// Seconds of measurement, at most 300.
    #[arg(long, default_value_t = 20.0)]
    duration: f64,
}

const ROUTE: &str = "/v1/maps/{map_id}/reservations";

fn percentile(sorted: &[u64], fraction: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((fraction * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1] as f64 / 1e3
}

/// Sum of the store's operation seconds and of the reservation route's request seconds.
fn server_seconds(state: &AppState) -> (f64, f64) {
    let text = state.metrics.render(&state.graphs);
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
/// replacement, so a replacement starts where the robot still stands: its start).
fn reservation_body(robot: &fleetplan::scenario::Robot, depart_at: &str) -> Value {
    json!({
        "fleet": "bench",
        "robot": {"id": robot.id, "start": robot.start, "goal": robot.goal, "radius": robot.radius, "speed": robot.speed},
        "depart_at": depart_at,
        "hold_at_goal": 3600.0,
        "deadline_ms": 30_000
    })
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if !(args.duration > 0.0 && args.duration <= 300.0) || args.connections == 0 || args.active == 0 {
        bail!("--duration must be in (0, 300], --connections and --active at least 1");
    }
    let folder = tempfile::tempdir()?;
    let mut config = ServeConfig::for_tests();
    config.db = folder.path().join("bench.db").display().to_string();
    config.planning_queue = 256;
    let state = AppState::new(config)?;
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
    let addr = listener.local_addr()?;
    tokio::spawn(fleetplan::api::run(
        listener,
        state.clone(),
        std::future::pending(),
    ));
    let client = reqwest::Client::builder().no_proxy().build()?;
    let scenario = warehouse_scenario(25, 20, args.active);
    let registered: Value = client
        .post(format!("http://{addr}/v1/maps"))
        .json(&scenario.workspace)
        .send()
        .await?
        .json()
        .await?;
    let map_id = registered["map_id"].as_str().context("no map_id")?.to_owned();
    let url = format!("http://{addr}/v1/maps/{map_id}/reservations");
    let depart_at = (time::OffsetDateTime::now_utc() + time::Duration::seconds(600))
        .format(&time::format_description::well_known::Rfc3339)?;
    let setup = Instant::now();
    let mut booked = Vec::new();
    for robot in &scenario.robots {
        let response = client
            .post(&url)
            .json(&reservation_body(robot, &depart_at))
            .send()
            .await?;
        if response.status().as_u16() == 201 {
            booked.push(reservation_body(robot, &depart_at));
        }
    }
    println!(
        "setup:       {} of {} robots reserved on the 500-rack warehouse in {:.2} s",
        booked.len(),
        args.active,
        setup.elapsed().as_secs_f64()
    );
    if booked.is_empty() {
        bail!("no robot could be reserved");
    }
    let booked = Arc::new(booked);
    let next = Arc::new(AtomicUsize::new(0));
    let (store_before, requests_before) = server_seconds(&state);
    let started = Instant::now();
    let stop_at = started + Duration::from_secs_f64(args.duration);
    let mut clients = Vec::new();
    for _ in 0..args.connections {
        let (client, url, booked, next) = (client.clone(), url.clone(), booked.clone(), next.clone());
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
    let (store_after, requests_after) = server_seconds(&state);
    latencies.sort_unstable();
    let active = state.store.count_active(fleetplan::api::schedule::now_micros())?;
    println!(
        "load:        {} clients for {:.1} s, {} reservations active afterwards",
        args.connections, args.duration, active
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
