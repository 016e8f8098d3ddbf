//! Denial-of-service hardening (issue 11): deadlines that count from arrival and hold in every
//! stage, a memory budget per request, timeouts and a limit for slow clients, and the start-up
//! and refusal logs. Real sockets against the real server, in this process or as the binary.

#[allow(dead_code)]
mod api_support;
mod binary;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use api_support::{config, plan_body, Server};
use fleetplan::deadline::Deadline;
use fleetplan::sample_maps::paper_scenario;
use serde_json::{json, Value};

/// The star-shaped obstacle of the issue: `vertices` corners alternating between radii 40 m and
/// 30 m around (50, 50) in 100 m × 100 m bounds.
fn star_workspace(vertices: usize) -> Value {
    let corners: Vec<[f64; 2]> = (0..vertices)
        .map(|i| {
            let angle = std::f64::consts::TAU * i as f64 / vertices as f64;
            let radius = if i % 2 == 0 { 40.0 } else { 30.0 };
            [50.0 + radius * angle.cos(), 50.0 + radius * angle.sin()]
        })
        .collect();
    json!({
        "bounds": {"min": [0.0, 0.0], "max": [100.0, 100.0]},
        "obstacles": [{"id": "star", "vertices": corners}]
    })
}

fn star_plan(vertices: usize, deadline_ms: u64) -> Value {
    json!({
        "workspace": star_workspace(vertices),
        "robots": [{"id": "R1", "start": [2.0, 2.0], "goal": [98.0, 98.0], "radius": 0.2, "speed": 1.0}],
        "algorithm": "mrpp",
        "deadline_ms": deadline_ms
    })
}

/// The real binary serving on an ephemeral port; standard error is collected; killed when
/// dropped (a failing test leaks no process).
struct Binary {
    child: Child,
    addr: String,
    log: Arc<Mutex<Vec<String>>>,
    client: reqwest::Client,
}

impl Binary {
    /// Starts `fleetplan serve` with `arguments` through `sh -c` with `prefix` before it (such as
    /// `ulimit -n 64;`), text logs, an in-memory database, no shutdown drain unless `arguments`
    /// set one, and waits (bounded) for its "listening" line.
    fn start(prefix: &str, arguments: &[&str]) -> Self {
        let drain = if arguments.contains(&"--shutdown-drain-ms") {
            ""
        } else {
            "--shutdown-drain-ms 0"
        };
        let script = format!("{prefix} exec \"$0\" serve --addr 127.0.0.1:0 --db :memory: {drain} \"$@\"");
        let mut child = binary::as_test_server(&mut Command::new("sh"))
            .arg("-c")
            .arg(script)
            .arg(env!("CARGO_BIN_EXE_fleetplan"))
            .args(arguments)
            .env("LOG_FORMAT", "text")
            .spawn()
            .expect("fleetplan starts");
        let stderr = child.stderr.take().unwrap();
        let log = Arc::new(Mutex::new(Vec::new()));
        let (address, received) = std::sync::mpsc::channel::<String>();
        {
            let log = log.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(stderr).lines() {
                    let Ok(line) = line else { break };
                    if line.contains("listening") {
                        if let Some(addr) = line.split("addr=").nth(1) {
                            let _ = address.send(addr.split_whitespace().next().unwrap_or("").to_owned());
                        }
                    }
                    log.lock().unwrap().push(line);
                }
            });
        }
        let addr = received
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| {
                panic!(
                    "no \"listening\" line within 60 s; standard error:\n{}",
                    log.lock().unwrap().join("\n")
                )
            });
        Self {
            child,
            addr,
            log,
            client: reqwest::Client::builder()
                .no_proxy()
                .timeout(Duration::from_secs(60))
                .build()
                .unwrap(),
        }
    }

    fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }

    /// Peak resident memory of the server process so far, bytes (`VmHWM` of /proc/PID/status).
    fn peak_rss(&self) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id()))
            .expect("/proc/PID/status is readable (Linux)");
        let line = status
            .lines()
            .find(|line| line.starts_with("VmHWM:"))
            .expect("a VmHWM line");
        let kib: u64 = line
            .split_whitespace()
            .nth(1)
            .and_then(|value| value.parse().ok())
            .expect("VmHWM in kB");
        kib * 1024
    }

    fn log_text(&self) -> String {
        self.log.lock().unwrap().join("\n")
    }

    fn terminate(&self) {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(status.success());
    }

    /// Waits at most `limit` for the process to exit; its success.
    fn wait_exit(&mut self, limit: Duration) -> bool {
        let started = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.success();
            }
            assert!(
                started.elapsed() < limit,
                "the server did not exit within {limit:?}; standard error:\n{}",
                self.log_text()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Binary {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

async fn status_and_body(request: reqwest::RequestBuilder) -> (u16, Value) {
    let response = request.send().await.expect("the server answers");
    let status = response.status().as_u16();
    let text = response.text().await.unwrap();
    (status, serde_json::from_str(&text).unwrap_or(Value::String(text)))
}

/// A refusal or a cut-short answer of the hostile star: 422 `limit-exceeded` or 504.
#[track_caller]
fn assert_refused_or_cut_short(status: u16, body: &Value, what: &str) {
    match status {
        422 => assert_eq!(body["type"], "/problems/limit-exceeded", "{what}: {body}"),
        504 => assert_eq!(body["type"], "/problems/deadline-exceeded", "{what}: {body}"),
        other => panic!("{what}: expected 422 or 504, got {other}: {body}"),
    }
}

const ONE_GIB: u64 = 1 << 30;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_hostile_star_is_refused_or_cut_short_in_bounded_memory() {
    let server = Binary::start("", &["--planning-workers", "2", "--default-deadline-ms", "5000"]);
    let started = Instant::now();
    let (status, body) = status_and_body(
        server
            .client
            .post(server.url("/v1/plan"))
            .json(&star_plan(100_000, 2_000)),
    )
    .await;
    eprintln!("100k star plan: {status} after {:?}", started.elapsed());
    assert_refused_or_cut_short(status, &body, "POST /v1/plan");

    // Registering the 100k star: accepted, or cut short at the deadline while validating.
    let started = Instant::now();
    let (status, body) = status_and_body(
        server
            .client
            .post(server.url("/v1/maps"))
            .json(&star_workspace(100_000)),
    )
    .await;
    eprintln!("100k star registration: {status} after {:?}", started.elapsed());
    assert!(
        status == 201 || status == 504,
        "registered or cut short: {status} {body}"
    );

    // Its roadmap, on a star small enough to register at once but too big to build in time.
    let (status, registered) = status_and_body(
        server
            .client
            .post(server.url("/v1/maps"))
            .json(&star_workspace(20_000)),
    )
    .await;
    assert_eq!(status, 201, "a valid map is registered: {registered}");
    let map_id = registered["map_id"].as_str().unwrap();
    let started = Instant::now();
    let (status, body) = status_and_body(
        server
            .client
            .get(server.url(&format!("/v1/maps/{map_id}/graph?radius=0.2"))),
    )
    .await;
    eprintln!("20k star graph: {status} after {:?}", started.elapsed());
    assert_refused_or_cut_short(status, &body, "GET /v1/maps/{map_id}/graph");

    let peak = server.peak_rss();
    eprintln!("peak RSS {} MiB", peak >> 20);
    assert!(peak < ONE_GIB, "peak RSS {} MiB", peak >> 20);
    let (status, _) = status_and_body(server.client.get(server.url("/healthz"))).await;
    assert_eq!(status, 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tight_memory_budget_refuses_before_the_work() {
    let server = Server::start(config(|config| config.request_memory_mib = 1)).await;
    let reply = server
        .post_json("/v1/plan", "/v1/plan", &star_plan(20_000, 10_000))
        .await;
    let problem = reply.assert_problem(422, "/problems/limit-exceeded");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("memory budget of 1 MiB"),
        "{problem}"
    );
    assert_eq!(server.state.graphs.usage().0, 0, "nothing was cached");
    let fits = server
        .post_json("/v1/plan", "/v1/plan", &plan_body(&paper_scenario(), json!({})))
        .await;
    assert_eq!(fits.status, 200, "{}", fits.text);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_finishes_with_hostile_work_in_flight() {
    let mut server = Binary::start("", &["--planning-workers", "1", "--max-deadline-ms", "3000"]);
    let request = server
        .client
        .post(server.url("/v1/plan"))
        .json(&star_plan(100_000, 3_000));
    let in_flight = tokio::spawn(request.send());
    // The request is being read or planned; either way the server must not hang on it.
    tokio::time::sleep(Duration::from_millis(500)).await;
    server.terminate();
    assert!(
        server.wait_exit(Duration::from_secs(30)),
        "exits cleanly; standard error:\n{}",
        server.log_text()
    );
    drop(in_flight);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn time_in_the_planning_queue_counts_against_the_deadline() {
    let server = Server::start(config(|config| {
        config.planning_workers = 1;
        config.planning_queue = 4;
    }))
    .await;
    let (release, wait) = std::sync::mpsc::channel::<()>();
    let (started, running) = tokio::sync::oneshot::channel::<()>();
    let state = server.state.clone();
    let busy = tokio::spawn(async move {
        state
            .run_planning(Deadline::none(), 60_000, move |_| {
                started.send(()).ok();
                wait.recv().ok();
                Ok(())
            })
            .await
    });
    running.await.unwrap();
    let queued = server
        .post_json(
            "/v1/plan",
            "/v1/plan",
            &plan_body(&paper_scenario(), json!({ "deadline_ms": 300 })),
        )
        .await;
    queued.assert_problem(504, "/problems/deadline-exceeded");
    assert!(
        !busy.is_finished(),
        "answered while the only worker was still busy"
    );
    release.send(()).unwrap();
    busy.await.unwrap().unwrap();
    let after = server
        .post_json(
            "/v1/plan",
            "/v1/plan",
            &plan_body(&paper_scenario(), json!({ "deadline_ms": 300 })),
        )
        .await;
    assert_eq!(after.status, 200, "{}", after.text);
}

/// Reads from `stream` until the server closes it (end of file or reset); what was read. Panics
/// if it stays open for `limit`.
fn read_until_closed(stream: &mut TcpStream, limit: Duration) -> String {
    stream.set_read_timeout(Some(limit)).unwrap();
    let mut received = Vec::new();
    let mut buffer = [0u8; 4096];
    loop {
        match stream.read(&mut buffer) {
            Ok(0) => break,
            Ok(read) => received.extend_from_slice(&buffer[..read]),
            Err(error)
                if matches!(
                    error.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                panic!("the connection is still open after {limit:?}")
            }
            Err(_) => break,
        }
    }
    String::from_utf8_lossy(&received).into_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_and_idle_clients_are_disconnected_and_healthz_still_answers() {
    let server = Server::start(config(|config| {
        config.header_read_timeout_ms = 300;
        config.body_read_timeout_ms = 300;
        config.idle_timeout_ms = 300;
        config.max_connections = 4;
    }))
    .await;
    let addr = server.addr;
    let liveness = Duration::from_secs(20);
    let clients = tokio::task::spawn_blocking(move || {
        let mut stalled_header = TcpStream::connect(addr).unwrap();
        stalled_header
            .write_all(b"POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: appl")
            .unwrap();

        let mut stalled_body = TcpStream::connect(addr).unwrap();
        stalled_body
            .write_all(
                b"POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{\"robots\": [",
            )
            .unwrap();

        let mut idle = TcpStream::connect(addr).unwrap();
        idle.write_all(b"GET /healthz HTTP/1.1\r\nHost: test\r\n\r\n")
            .unwrap();

        let silent = TcpStream::connect(addr).unwrap();

        let header = read_until_closed(&mut stalled_header, liveness);
        assert!(header.is_empty(), "no answer to half a head: {header}");
        let body = read_until_closed(&mut stalled_body, liveness);
        assert!(body.starts_with("HTTP/1.1 400"), "a stalled body fails: {body}");
        let kept_alive = read_until_closed(&mut idle, liveness);
        assert!(
            kept_alive.starts_with("HTTP/1.1 200"),
            "answered, then closed when idle: {kept_alive}"
        );
        let mut silent = silent;
        assert_eq!(read_until_closed(&mut silent, liveness), "");
    });
    // More idle connections than the limit: the listener waits for them to time out, then serves.
    let idle: Vec<TcpStream> = (0..8).map(|_| TcpStream::connect(addr).unwrap()).collect();
    let health = server.get("/healthz", "/healthz").await;
    assert_eq!(health.status, 200);
    clients.await.unwrap();
    drop(idle);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn running_out_of_file_descriptors_does_not_stall_the_listener() {
    let server = Binary::start("ulimit -n 64;", &["--idle-timeout-ms", "500"]);
    let addr: std::net::SocketAddr = server.addr.parse().unwrap();
    let idle: Vec<TcpStream> = (0..100).filter_map(|_| TcpStream::connect(addr).ok()).collect();
    let (status, body) = status_and_body(server.client.get(server.url("/healthz"))).await;
    assert_eq!(status, 200, "{body}");
    drop(idle);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_start_up_line_says_the_configuration_and_refusals_are_warnings() {
    let open = Binary::start("", &["--planning-workers", "3", "--shutdown-drain-ms", "5000"]);
    let (status, _) = status_and_body(open.client.get(open.url("/healthz"))).await;
    assert_eq!(status, 200);
    open.terminate();
    // The signal arrives asynchronously: ready until it is handled, then 503 while draining.
    let asked = Instant::now();
    loop {
        let (status, _) = status_and_body(open.client.get(open.url("/readyz"))).await;
        if status == 503 {
            break;
        }
        assert_eq!(status, 200);
        assert!(
            asked.elapsed() < Duration::from_secs(20),
            "never became not ready"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    let log = open.log_text();
    assert!(!log.contains('\u{1b}'), "no ANSI colours into a pipe:\n{log}");
    let configuration = log
        .lines()
        .find(|line| line.contains("configuration"))
        .unwrap_or_else(|| panic!("a configuration line:\n{log}"));
    for field in [
        "db=:memory:",
        "planning_workers=3",
        "planning_queue=32",
        "max_vertices=200000",
        "api_keys=\"off\"",
    ] {
        assert!(configuration.contains(field), "{field} in {configuration}");
    }
    assert!(
        log.lines()
            .any(|line| line.contains("WARN") && line.contains("no API keys configured")),
        "warns that reservations are open:\n{log}"
    );
    let refusal = log
        .lines()
        .find(|line| line.contains("status=503"))
        .unwrap_or_else(|| panic!("the 503 is logged:\n{log}"));
    assert!(refusal.contains("WARN"), "{refusal}");
    assert!(!log.contains("ERROR"), "{log}");

    let keyed = Binary::start("", &["--api-keys", "north:s3cret-key-value"]);
    let (status, _) = status_and_body(keyed.client.get(keyed.url("/healthz"))).await;
    assert_eq!(status, 200);
    let log = keyed.log_text();
    assert!(log.contains("api_keys=\"on\""), "{log}");
    assert!(!log.contains("s3cret-key-value"), "never a key:\n{log}");
    assert!(!log.contains("no API keys configured"), "{log}");
}
