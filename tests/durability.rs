//! Crash durability of the reservation store with the real binary: `fleetplan serve --db PATH`
//! is killed (SIGKILL on unix) while requests are in flight and restarted on the same database;
//! every reservation it acknowledged must come back unchanged. On PostgreSQL the same with two
//! replicas: one is killed, and everything it acknowledged reads back through the other.

mod binary;
mod postgres_support;

use std::collections::{BTreeMap, BTreeSet};
use std::ffi::OsStr;
use std::io::{BufRead, BufReader};
use std::process::{Child, Command};
use std::sync::mpsc;
use std::time::Duration;

use fleetplan::sample_maps::paper_scenario;
use serde_json::{json, Value};

/// A running `fleetplan serve`, killed when dropped (a failing test leaks no process).
struct Service {
    child: Child,
    addr: String,
    client: reqwest::Client,
}

impl Service {
    /// Starts the binary on an ephemeral port with the database `db` and waits (bounded) for its
    /// "listening" log line, which names the bound address.
    fn start(db: &OsStr) -> Self {
        let mut child = binary::as_test_server(&mut Command::new(env!("CARGO_BIN_EXE_fleetplan")))
            .args(["serve", "--addr", "127.0.0.1:0", "--db"])
            .arg(db)
            .env("LOG_FORMAT", "json")
            .spawn()
            .expect("fleetplan starts");
        let stderr = child.stderr.take().unwrap();
        let (lines, received) = mpsc::channel::<String>();
        // Reads standard error to its end, so the server never blocks on a full pipe.
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if lines.send(line).is_err() {
                    // Nobody listens any more: keep draining.
                    continue;
                }
            }
        });
        let mut service = Self {
            child,
            addr: String::new(),
            client: reqwest::Client::builder()
                .no_proxy()
                .timeout(Duration::from_secs(30))
                .build()
                .unwrap(),
        };
        let mut seen = Vec::new();
        loop {
            let line = match received.recv_timeout(Duration::from_secs(30)) {
                Ok(line) => line,
                Err(error) => panic!(
                    "no \"listening\" line within 30 s ({error}); standard error so far:\n{}",
                    seen.join("\n")
                ),
            };
            if let Ok(entry) = serde_json::from_str::<Value>(&line) {
                if entry["fields"]["message"] == "listening" {
                    service.addr = entry["fields"]["addr"]
                        .as_str()
                        .unwrap_or_else(|| panic!("the listening line has no addr: {line}"))
                        .to_owned();
                    break;
                }
            }
            seen.push(line);
        }
        // Keep draining in the reader thread (it ignores the closed channel).
        drop(received);
        service
    }

    fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }

    /// Kills the process at once (SIGKILL on unix) and reaps it.
    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        self.kill();
    }
}

/// An answer's body: its bytes, and its JSON for reading fields (`body["id"]`). Two bodies are
/// equal when their bytes are: an acknowledged reservation must read back byte for byte.
#[derive(Debug, Clone)]
struct Body {
    json: Value,
    text: String,
}

impl std::ops::Deref for Body {
    type Target = Value;

    fn deref(&self) -> &Value {
        &self.json
    }
}

impl std::fmt::Display for Body {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(&self.text)
    }
}

impl PartialEq for Body {
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text
    }
}

/// Status and body of a request (`None` when the connection failed).
async fn send(request: reqwest::RequestBuilder) -> Option<(u16, Body)> {
    let response = request.send().await.ok()?;
    let status = response.status().as_u16();
    let text = response.text().await.ok()?;
    let json = serde_json::from_str(&text).unwrap_or(Value::String(text.clone()));
    Some((status, Body { json, text }))
}

async fn reserve(service: &Service, map_id: &str, fleet: &str, robot: Value) -> Option<(u16, Body)> {
    let body = json!({ "fleet": fleet, "robot": robot, "hold_at_goal": 3600.0 });
    send(
        service
            .client
            .post(service.url(&format!("/v1/maps/{map_id}/reservations")))
            .json(&body),
    )
    .await
}

/// Records `body` as the last acknowledged state of its reservation.
fn remember(body: &Body, acknowledged: &mut BTreeMap<String, Body>) {
    acknowledged.insert(body["id"].as_str().unwrap().to_owned(), body.clone());
}

#[track_caller]
fn granted(outcome: Option<(u16, Body)>) -> Body {
    let (status, body) = outcome.expect("the server answers");
    assert_eq!(status, 201, "reservation not granted: {body}");
    body
}

fn robot(id: &str, start: [f64; 2], goal: [f64; 2]) -> Value {
    json!({ "id": id, "start": start, "goal": goal, "radius": 0.2, "speed": 1.0 })
}

async fn get(service: &Service, path: &str) -> (u16, Body) {
    send(service.client.get(service.url(path)))
        .await
        .expect("the server answers")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn acknowledged_reservations_survive_a_kill() {
    let directory = tempfile::tempdir().unwrap();
    let db = directory.path().join("fleet.db");
    acknowledged_reservations_survive(db.as_os_str(), Replicas::RestartOnTheSameDatabase).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replica_killed_mid_request_loses_nothing_it_acknowledged() {
    let Some(url) = postgres_support::database() else {
        return;
    };
    acknowledged_reservations_survive(OsStr::new(&url), Replicas::TwoOnOneDatabase).await;
}

/// Who reads back after the kill.
#[derive(Clone, Copy, PartialEq)]
enum Replicas {
    /// The killed server, started again on its database.
    RestartOnTheSameDatabase,
    /// A second replica, running on the same database from the start.
    TwoOnOneDatabase,
}

async fn acknowledged_reservations_survive(db: &OsStr, replicas: Replicas) {
    let mut service = Service::start(db);
    let other = (replicas == Replicas::TwoOnOneDatabase).then(|| Service::start(db));

    let workspace = serde_json::to_value(paper_scenario().workspace).unwrap();
    let (status, registered) = send(service.client.post(service.url("/v1/maps")).json(&workspace))
        .await
        .expect("the server answers");
    assert_eq!(status, 201, "{registered}");
    let map_id = registered["map_id"].as_str().unwrap().to_owned();

    // What the server acknowledged, by id: the last state it answered for each reservation.
    let mut acknowledged: BTreeMap<String, Body> = BTreeMap::new();
    let r1 = granted(reserve(&service, &map_id, "alpha", robot("R1", [0.4, 0.4], [9.5, 8.5])).await);
    let r2 = granted(reserve(&service, &map_id, "alpha", robot("R2", [0.4, 8.5], [9.4, 0.6])).await);
    let r3 = granted(reserve(&service, &map_id, "beta", robot("R3", [9.6, 4.5], [0.4, 4.5])).await);
    let r4 = granted(reserve(&service, &map_id, "beta", robot("R4", [5.0, 0.3], [6.5, 8.7])).await);
    for body in [&r1, &r2, &r3, &r4] {
        remember(body, &mut acknowledged);
    }
    // R2 replaced by a plan to another goal, R3 cancelled, R4 completed.
    let r2_new = granted(reserve(&service, &map_id, "alpha", robot("R2", [0.4, 8.5], [9.6, 0.4])).await);
    assert_eq!(r2_new["replaced"], r2["id"]);
    remember(&r2_new, &mut acknowledged);
    let (status, replaced) = get(
        &service,
        &format!("/v1/reservations/{}", r2["id"].as_str().unwrap()),
    )
    .await;
    assert_eq!(status, 200);
    assert_eq!(replaced["status"], "replaced");
    remember(&replaced, &mut acknowledged);
    let (status, cancelled) = send(
        service
            .client
            .delete(service.url(&format!("/v1/reservations/{}", r3["id"].as_str().unwrap()))),
    )
    .await
    .unwrap();
    assert_eq!(
        (status, &cancelled["status"]),
        (200, &json!("cancelled")),
        "{cancelled}"
    );
    remember(&cancelled, &mut acknowledged);
    let (status, completed) = send(service.client.post(service.url(&format!(
        "/v1/reservations/{}/complete",
        r4["id"].as_str().unwrap()
    ))))
    .await
    .unwrap();
    assert_eq!(
        (status, &completed["status"]),
        (200, &json!("completed")),
        "{completed}"
    );
    remember(&completed, &mut acknowledged);

    // More requests in flight when the process dies: whatever got a 201 must survive.
    let in_flight_robots = [
        ("R5", [9.5, 7.8], [2.5, 2.6]),
        ("X1", [9.6, 3.8], [0.4, 2.8]),
        ("X2", [0.4, 6.0], [7.0, 2.4]),
        ("X3", [4.0, 8.7], [9.6, 5.6]),
        ("X4", [6.0, 4.8], [2.4, 6.4]),
        ("X5", [8.8, 4.2], [4.4, 4.8]),
        ("X6", [2.4, 0.4], [8.0, 8.6]),
        ("X7", [7.0, 8.7], [0.4, 3.0]),
        ("X8", [3.0, 5.0], [9.6, 6.4]),
        ("X9", [5.4, 2.6], [1.0, 8.0]),
    ];
    let mut tasks = tokio::task::JoinSet::new();
    for (id, start, goal) in in_flight_robots {
        let client = service.client.clone();
        let url = service.url(&format!("/v1/maps/{map_id}/reservations"));
        tasks.spawn(async move {
            let body = json!({ "fleet": "gamma", "robot": robot(id, start, goal), "hold_at_goal": 3600.0 });
            let request = client
                .post(url)
                .json(&body)
                .header("Idempotency-Key", format!("key-{id}"));
            (id, send(request).await)
        });
    }
    // Kill without warning as soon as the first of them is answered; the others are queued
    // behind the map's lock or being planned.
    let first = tasks.join_next().await;
    service.kill();
    let mut unanswered = BTreeSet::new();
    let mut late = 0;
    let mut outcomes = Vec::from_iter(first);
    while let Some(outcome) = tasks.join_next().await {
        outcomes.push(outcome);
    }
    for outcome in outcomes {
        let (id, reply) = outcome.unwrap();
        match reply {
            Some((201, body)) => {
                late += 1;
                remember(&body, &mut acknowledged);
            }
            Some(_) => {}
            None => {
                unanswered.insert(id);
            }
        }
    }
    eprintln!(
        "{late} in-flight reservations acknowledged before the kill, {} unanswered",
        unanswered.len()
    );

    let service = match other {
        Some(other) => other,
        None => Service::start(db),
    };
    let (status, map) = get(&service, &format!("/v1/maps/{map_id}")).await;
    assert_eq!(status, 200, "the map is stored: {map}");
    assert_eq!(map["workspace"], workspace);
    for (id, body) in &acknowledged {
        let (status, stored) = get(&service, &format!("/v1/reservations/{id}")).await;
        assert_eq!(status, 200, "acknowledged reservation {id} is lost: {stored}");
        assert_eq!(
            &stored, body,
            "acknowledged reservation {id} changed (bytes compared)"
        );
    }
    let (status, listing) = get(&service, &format!("/v1/maps/{map_id}/reservations")).await;
    assert_eq!(status, 200, "{listing}");
    let listed: BTreeMap<String, &Value> = listing["reservations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|reservation| (reservation["id"].as_str().unwrap().to_owned(), reservation))
        .collect();
    let active: BTreeSet<String> = acknowledged
        .iter()
        .filter(|(_, body)| body["status"] == "active")
        .map(|(id, _)| id.clone())
        .collect();
    for id in &active {
        assert!(listed.contains_key(id), "acknowledged active {id} is not listed");
        assert_eq!(listed[id], &acknowledged[id].json);
    }
    // A request that was committed while the answer died with the process may be listed too;
    // nothing else may.
    for (id, reservation) in &listed {
        if !active.contains(id) {
            let robot = reservation["robot"]["id"].as_str().unwrap();
            assert!(
                reservation["fleet"] == "gamma" && unanswered.contains(robot),
                "listed {id} ({} {robot}) was never acknowledged, nor in flight unanswered",
                reservation["fleet"]
            );
        }
    }
    let ended: Vec<&String> = acknowledged
        .iter()
        .filter(|(_, body)| body["status"] != "active")
        .map(|(id, _)| id)
        .collect();
    assert_eq!(
        ended.len(),
        3,
        "the replaced, cancelled and completed reservations"
    );
    assert!(ended.iter().all(|id| !listed.contains_key(*id)));

    // A retry of an unanswered request, with its idempotency key, answers what was committed:
    // the stored reservation if the request got that far, else a new plan.
    for (id, reservation) in &listed {
        let robot_id = reservation["robot"]["id"].as_str().unwrap();
        if !unanswered.contains(robot_id) {
            continue;
        }
        let (start, goal) = in_flight_robots
            .iter()
            .find(|(name, _, _)| *name == robot_id)
            .map(|(_, start, goal)| (*start, *goal))
            .unwrap();
        let body = json!({ "fleet": "gamma", "robot": robot(robot_id, start, goal), "hold_at_goal": 3600.0 });
        let retry = send(
            service
                .client
                .post(service.url(&format!("/v1/maps/{map_id}/reservations")))
                .json(&body)
                .header("Idempotency-Key", format!("key-{robot_id}")),
        )
        .await
        .expect("the server answers");
        assert_eq!(
            (retry.0, &retry.1.json),
            (201, *reservation),
            "the retry of {robot_id} answers {id}"
        );
    }

    // The restarted schedule is the live one: R1 replaced again names its stored reservation.
    let again = granted(reserve(&service, &map_id, "alpha", robot("R1", [0.4, 0.4], [2.4, 0.4])).await);
    assert_eq!(again["replaced"], r1["id"]);
}
