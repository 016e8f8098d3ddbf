//! A small k6-style load generator for the fleetplan service: `--connections` virtual users, each
//! with its own keep-alive connection, send requests back to back for `--duration` seconds (or
//! until `--max-requests` in total), then the run reports requests per second, latency
//! percentiles and status counts. It only targets loopback addresses (127.0.0.0/8, localhost,
//! [::1]). See loadtests/README.md.
//!
//! ```sh
//! cargo run --release --example loadtest -- --url http://127.0.0.1:8080/healthz
//! cargo run --release --example loadtest -- --url http://127.0.0.1:8080/v1/plan \
//!     --body loadtests/plan-paper.json --map-id "$MAP_ID"
//! ```

use std::collections::BTreeMap;
use std::net::IpAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Parser;

/// Load generator for a fleetplan server on this machine.
#[derive(Debug, Parser)]
struct Args {
    /// Target URL (http only, loopback host only).
    #[arg(long)]
    url: String,
    /// JSON body file; with it the requests are POSTs with content type application/json,
    /// without it GETs.
    #[arg(long)]
    body: Option<PathBuf>,
    /// Replaces every `{{map_id}}` in the body.
    #[arg(long)]
    map_id: Option<String>,
    /// Concurrent connections (virtual users), 1–1024.
    #[arg(long, default_value_t = 64)]
    connections: usize,
    /// Seconds to run, at most 300.
    #[arg(long, default_value_t = 10.0)]
    duration: f64,
    /// Stop after this many requests in total, at most 10,000,000.
    #[arg(long, default_value_t = 5_000_000)]
    max_requests: u64,
    /// Timeout of one request, seconds.
    #[arg(long, default_value_t = 30.0)]
    timeout: f64,
}

/// What one virtual user saw.
#[derive(Debug, Default)]
struct Tally {
    latencies_us: Vec<u64>,
    /// Latencies of the 2xx answers only.
    success_us: Vec<u64>,
    statuses: BTreeMap<u16, u64>,
    errors: BTreeMap<String, u64>,
}

fn check_target(url: &str) -> anyhow::Result<()> {
    let parsed = reqwest::Url::parse(url).with_context(|| format!("invalid URL {url}"))?;
    if parsed.scheme() != "http" {
        bail!("only http:// URLs are supported, got {url}");
    }
    let host = parsed.host_str().unwrap_or("");
    let loopback = host == "localhost"
        || host
            .trim_start_matches('[')
            .trim_end_matches(']')
            .parse::<IpAddr>()
            .is_ok_and(|ip| ip.is_loopback());
    if !loopback {
        bail!("refusing to load {host}: only loopback targets (127.0.0.0/8, localhost, [::1]) are allowed");
    }
    Ok(())
}

fn percentile(sorted: &[u64], fraction: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((fraction * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1] as f64 / 1e3
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    check_target(&args.url)?;
    if !(1..=1024).contains(&args.connections) {
        bail!("--connections must be between 1 and 1024");
    }
    if !(args.duration > 0.0 && args.duration <= 300.0) {
        bail!("--duration must be between 0 and 300 seconds");
    }
    if args.max_requests == 0 || args.max_requests > 10_000_000 {
        bail!("--max-requests must be between 1 and 10,000,000");
    }
    let body = match &args.body {
        Some(path) => {
            let mut text =
                std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
            if let Some(id) = &args.map_id {
                text = text.replace("{{map_id}}", id);
            }
            if text.contains("{{map_id}}") {
                bail!("{} contains {{{{map_id}}}}: pass --map-id", path.display());
            }
            Some(Arc::new(text))
        }
        None => None,
    };

    let duration = Duration::from_secs_f64(args.duration);
    let timeout = Duration::from_secs_f64(args.timeout);
    let budget = Arc::new(AtomicU64::new(args.max_requests));
    let started = Instant::now();
    let stop_at = started + duration;
    let mut users = Vec::with_capacity(args.connections);
    for _ in 0..args.connections {
        let client = reqwest::Client::builder()
            .no_proxy()
            .pool_max_idle_per_host(1)
            .timeout(timeout)
            .build()?;
        let url = args.url.clone();
        let body = body.clone();
        let budget = budget.clone();
        users.push(tokio::spawn(async move {
            let mut tally = Tally::default();
            while Instant::now() < stop_at
                && budget
                    .fetch_update(Ordering::AcqRel, Ordering::Acquire, |left| left.checked_sub(1))
                    .is_ok()
            {
                let request = match &body {
                    Some(body) => client
                        .post(&url)
                        .header("content-type", "application/json")
                        .body(body.as_str().to_owned()),
                    None => client.get(&url),
                };
                let sent = Instant::now();
                let outcome = match request.send().await {
                    Ok(response) => {
                        let status = response.status().as_u16();
                        response.bytes().await.map(|_| status)
                    }
                    Err(error) => Err(error),
                };
                let micros = sent.elapsed().as_micros() as u64;
                match outcome {
                    Ok(status) => {
                        tally.latencies_us.push(micros);
                        if (200..300).contains(&status) {
                            tally.success_us.push(micros);
                        }
                        *tally.statuses.entry(status).or_default() += 1;
                    }
                    Err(error) => {
                        let kind = if error.is_timeout() {
                            "timeout".to_owned()
                        } else if error.is_connect() {
                            "connect".to_owned()
                        } else {
                            "other".to_owned()
                        };
                        *tally.errors.entry(kind).or_default() += 1;
                        tokio::time::sleep(Duration::from_millis(10)).await;
                    }
                }
            }
            tally
        }));
    }
    let mut total = Tally::default();
    for user in users {
        let tally = user.await?;
        total.latencies_us.extend(tally.latencies_us);
        total.success_us.extend(tally.success_us);
        for (status, count) in tally.statuses {
            *total.statuses.entry(status).or_default() += count;
        }
        for (kind, count) in tally.errors {
            *total.errors.entry(kind).or_default() += count;
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    total.latencies_us.sort_unstable();
    total.success_us.sort_unstable();
    let answered = total.latencies_us.len() as u64;
    let failed: u64 = total.errors.values().sum();
    let method = if body.is_some() { "POST" } else { "GET" };
    println!("target:      {method} {}", args.url);
    println!(
        "load:        {} connections for {:.1} s (max {} requests)",
        args.connections, args.duration, args.max_requests
    );
    println!(
        "requests:    {answered} answered, {failed} failed in {elapsed:.2} s = {:.0} requests/s",
        answered as f64 / elapsed
    );
    for (label, latencies) in [
        ("latency ms:", &total.latencies_us),
        ("2xx only:", &total.success_us),
    ] {
        println!(
            "{label:<12} p50 {:.3}  p90 {:.3}  p99 {:.3}  max {:.3}  ({} answers, {:.0}/s)",
            percentile(latencies, 0.50),
            percentile(latencies, 0.90),
            percentile(latencies, 0.99),
            latencies.last().map_or(f64::NAN, |&max| max as f64 / 1e3),
            latencies.len(),
            latencies.len() as f64 / elapsed
        );
    }
    let statuses: Vec<String> = total
        .statuses
        .iter()
        .map(|(status, count)| format!("{status}: {count}"))
        .collect();
    println!("statuses:    {}", statuses.join(", "));
    if !total.errors.is_empty() {
        let errors: Vec<String> = total
            .errors
            .iter()
            .map(|(kind, count)| format!("{kind}: {count}"))
            .collect();
        println!("errors:      {}", errors.join(", "));
    }
    Ok(())
}
