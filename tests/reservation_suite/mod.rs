//! Fleet-manager reservations end to end: the real server on an ephemeral port of 127.0.0.1, a
//! real HTTP client, every response checked against the committed OpenAPI document
//! (`api_support::Server::send`). The separation of granted reservations is verified by an
//! independent checker written here (exact closed-form minimum distance between piecewise-linear
//! motions), not by the crate's coordination code.
//!
//! One suite, two backends: `tests/reservations.rs` runs it on SQLite and
//! `tests/reservations_on_postgres.rs` on PostgreSQL; each defines `backend_config`, the
//! configuration of every server started here.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;
use std::time::Duration;

use super::api_support::{Reply, Server};
use super::backend_config as config;
use super::common;
use fleetplan::fleet::{Clock, ManualClock};
use fleetplan::sample_maps::paper_scenario;
use serde_json::{json, Value};
use time::format_description::well_known::Rfc3339;
use time::OffsetDateTime;

const MAPS: &str = "/v1/maps";
const RESERVATIONS: &str = "/v1/maps/{map_id}/reservations";
const RESERVATION: &str = "/v1/reservations/{reservation_id}";
const COMPLETE: &str = "/v1/reservations/{reservation_id}/complete";
const PROGRESS: &str = "/v1/reservations/{reservation_id}/progress";
const EVENTS: &str = "/v1/maps/{map_id}/events";

/// Required gap between two discs beyond the sum of their radii (the default separation margin).
const MARGIN: f64 = 0.1;
/// Float slack of the separation check, metres.
const SLACK: f64 = 1e-6;

// ---------------------------------------------------------------------------------------------
// Requests
// ---------------------------------------------------------------------------------------------

pub(crate) fn paper_workspace() -> Value {
    serde_json::to_value(paper_scenario().workspace).unwrap()
}

/// An empty square room of `side` metres.
pub(crate) fn empty_room(side: f64) -> Value {
    json!({ "bounds": { "min": [0.0, 0.0], "max": [side, side] }, "obstacles": [] })
}

/// Registers `workspace` and returns its map id.
pub(crate) async fn register(server: &Server, workspace: &Value, key: Option<&str>) -> String {
    let mut request = server.client.post(server.url(MAPS)).json(workspace);
    if let Some(key) = key {
        request = request.bearer_auth(key);
    }
    let registered = server.send(Some(MAPS), request).await;
    assert!(
        registered.status == 201 || registered.status == 200,
        "map registration: {} {}",
        registered.status,
        registered.text
    );
    registered.json["map_id"].as_str().unwrap().to_owned()
}

pub(crate) fn robot(id: &str, start: [f64; 2], goal: [f64; 2], radius: f64) -> Value {
    json!({ "id": id, "start": start, "goal": goal, "radius": radius, "speed": 1.0 })
}

/// A reservation request body for `fleet` with `robot`, extended by the fields of `extra`.
pub(crate) fn reservation_body(fleet: &str, robot: Value, extra: Value) -> Value {
    let mut body = json!({ "fleet": fleet, "robot": robot });
    for (key, value) in extra.as_object().unwrap() {
        body[key] = value.clone();
    }
    body
}

pub(crate) fn reservations_path(map_id: &str) -> String {
    format!("/v1/maps/{map_id}/reservations")
}

pub(crate) fn reservation_path(id: &str) -> String {
    format!("/v1/reservations/{id}")
}

/// `POST /v1/maps/{map_id}/reservations` with an optional bearer key and idempotency key.
pub(crate) async fn reserve(
    server: &Server,
    map_id: &str,
    body: &Value,
    auth: Option<&str>,
    idempotency: Option<&str>,
) -> Reply {
    let mut request = server
        .client
        .post(server.url(&reservations_path(map_id)))
        .json(body);
    if let Some(key) = auth {
        request = request.bearer_auth(key);
    }
    if let Some(key) = idempotency {
        request = request.header("Idempotency-Key", key);
    }
    server.send(Some(RESERVATIONS), request).await
}

/// Reserves and asserts a 201 with a `Location` naming the new reservation; returns its body.
#[track_caller]
pub(crate) fn created(reply: &Reply) -> Value {
    assert_eq!(reply.status, 201, "reservation not granted: {}", reply.text);
    let id = reply.json["id"].as_str().expect("an id");
    assert_eq!(
        reply.header("location"),
        Some(reservation_path(id).as_str()),
        "Location of the new reservation"
    );
    reply.json.clone()
}

/// Percent-encodes a query value (everything but RFC 3986 unreserved characters).
pub(crate) fn encode(value: &str) -> String {
    value
        .bytes()
        .map(|byte| match byte {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' => (byte as char).to_string(),
            other => format!("%{other:02X}"),
        })
        .collect()
}

/// `GET /v1/maps/{map_id}/reservations` with the query `filters`; asserts 200, returns the list.
pub(crate) async fn list(
    server: &Server,
    map_id: &str,
    filters: &[(&str, &str)],
    auth: Option<&str>,
) -> Vec<Value> {
    let query: Vec<String> = filters
        .iter()
        .map(|(key, value)| format!("{key}={}", encode(value)))
        .collect();
    let mut url = server.url(&reservations_path(map_id));
    if !query.is_empty() {
        url = format!("{url}?{}", query.join("&"));
    }
    let mut request = server.client.get(url);
    if let Some(key) = auth {
        request = request.bearer_auth(key);
    }
    let reply = server.send(Some(RESERVATIONS), request).await;
    assert_eq!(reply.status, 200, "list {filters:?}: {}", reply.text);
    reply.json["reservations"]
        .as_array()
        .expect("a reservations array")
        .clone()
}

pub(crate) fn ids(reservations: &[Value]) -> BTreeSet<String> {
    reservations
        .iter()
        .map(|reservation| reservation["id"].as_str().unwrap().to_owned())
        .collect()
}

pub(crate) fn id_set(list: &[&Value]) -> BTreeSet<String> {
    list.iter()
        .map(|reservation| reservation["id"].as_str().unwrap().to_owned())
        .collect()
}

pub(crate) async fn get_reservation(server: &Server, id: &str, auth: Option<&str>) -> Reply {
    let mut request = server.client.get(server.url(&reservation_path(id)));
    if let Some(key) = auth {
        request = request.bearer_auth(key);
    }
    server.send(Some(RESERVATION), request).await
}

pub(crate) async fn cancel(server: &Server, id: &str, auth: Option<&str>) -> Reply {
    let mut request = server.client.delete(server.url(&reservation_path(id)));
    if let Some(key) = auth {
        request = request.bearer_auth(key);
    }
    server.send(Some(RESERVATION), request).await
}

pub(crate) async fn complete(server: &Server, id: &str, auth: Option<&str>) -> Reply {
    let mut request = server
        .client
        .post(server.url(&format!("/v1/reservations/{id}/complete")));
    if let Some(key) = auth {
        request = request.bearer_auth(key);
    }
    server.send(Some(COMPLETE), request).await
}

// ---------------------------------------------------------------------------------------------
// Times
// ---------------------------------------------------------------------------------------------

/// An RFC 3339 time as nanoseconds since the Unix epoch.
#[track_caller]
pub(crate) fn nanos(text: &Value) -> i128 {
    let text = text
        .as_str()
        .unwrap_or_else(|| panic!("not an RFC 3339 string: {text}"));
    OffsetDateTime::parse(text, &Rfc3339)
        .unwrap_or_else(|error| panic!("{text} is not RFC 3339: {error}"))
        .unix_timestamp_nanos()
}

/// Seconds from `base` (nanoseconds since the epoch) to the RFC 3339 time `text`.
#[track_caller]
pub(crate) fn seconds_since(base: i128, text: &Value) -> f64 {
    (nanos(text) - base) as f64 * 1e-9
}

pub(crate) fn rfc3339(nanos: i128) -> String {
    OffsetDateTime::from_unix_timestamp_nanos(nanos)
        .unwrap()
        .format(&Rfc3339)
        .unwrap()
}

// ---------------------------------------------------------------------------------------------
// The independent separation checker
// ---------------------------------------------------------------------------------------------

/// The space-time a disc occupies: piecewise-linear positions over absolute time (seconds from
/// some common base), from the first point's time until `end` (exclusive), standing at the last
/// point after its time.
#[derive(Debug, Clone)]
pub(crate) struct Track {
    name: String,
    radius: f64,
    /// (t, x, y), non-decreasing t.
    points: Vec<(f64, f64, f64)>,
    end: f64,
}

impl Track {
    fn start(&self) -> f64 {
        self.points[0].0
    }

    /// Position at `t` (clamped to the first and last points).
    fn position(&self, t: f64) -> (f64, f64) {
        let points = &self.points;
        let next = points.partition_point(|point| point.0 <= t);
        if next == 0 {
            return (points[0].1, points[0].2);
        }
        if next == points.len() {
            let last = points[points.len() - 1];
            return (last.1, last.2);
        }
        let (t0, x0, y0) = points[next - 1];
        let (t1, x1, y1) = points[next];
        if t1 <= t0 {
            return (x1, y1);
        }
        let s = (t - t0) / (t1 - t0);
        (x0 + s * (x1 - x0), y0 + s * (y1 - y0))
    }
}

/// The smallest centre distance of `a` and `b` while both exist, with its time; `None` when they
/// never coexist. Between consecutive breakpoints of the two tracks both move linearly, so their
/// difference does too and its smallest norm has a closed form.
pub(crate) fn closest_approach(a: &Track, b: &Track) -> Option<(f64, f64)> {
    let from = a.start().max(b.start());
    let until = a.end.min(b.end);
    if from >= until {
        return None;
    }
    let mut times: Vec<f64> = a
        .points
        .iter()
        .chain(&b.points)
        .map(|point| point.0)
        .filter(|&t| t > from && t < until)
        .collect();
    times.push(from);
    times.push(until);
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut best = (f64::INFINITY, from);
    let mut consider = |distance: f64, t: f64| {
        if distance < best.0 {
            best = (distance, t);
        }
    };
    if times.len() == 1 {
        let (pa, pb) = (a.position(from), b.position(from));
        consider((pa.0 - pb.0).hypot(pa.1 - pb.1), from);
    }
    for window in times.windows(2) {
        let (t0, t1) = (window[0], window[1]);
        // Positions at both ends of the interval, taken from inside it (a track's point at t1
        // belongs to this interval's linear piece by continuity).
        let (a0, b0) = (a.position(t0), b.position(t0));
        let (a1, b1) = (a.position(t1), b.position(t1));
        let d0 = (a0.0 - b0.0, a0.1 - b0.1);
        let d1 = (a1.0 - b1.0, a1.1 - b1.1);
        let v = (d1.0 - d0.0, d1.1 - d0.1);
        let vv = v.0 * v.0 + v.1 * v.1;
        let s = if vv > 0.0 {
            (-(d0.0 * v.0 + d0.1 * v.1) / vv).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = (d0.0 + s * v.0, d0.1 + s * v.1);
        consider(d.0.hypot(d.1), t0 + s * (t1 - t0));
    }
    Some(best)
}

/// Every pair of tracks that comes closer than r_i + r_j + margin − slack, with the distance and
/// the time.
pub(crate) fn separation_violations(tracks: &[Track], margin: f64) -> Vec<String> {
    let mut violations = Vec::new();
    for (i, a) in tracks.iter().enumerate() {
        for b in &tracks[i + 1..] {
            if let Some((distance, t)) = closest_approach(a, b) {
                let required = a.radius + b.radius + margin;
                if distance < required - SLACK {
                    violations.push(format!(
                        "{} and {}: {distance:.6} m apart at t = {t:.6} s, need {required:.6} m",
                        a.name, b.name
                    ));
                }
            }
        }
    }
    violations
}

pub(crate) fn point(value: &Value) -> (f64, f64) {
    (value[0].as_f64().unwrap(), value[1].as_f64().unwrap())
}

pub(crate) fn close(a: (f64, f64), b: (f64, f64), tolerance: f64) -> bool {
    (a.0 - b.0).hypot(a.1 - b.1) <= tolerance
}

/// The space-time of a reservation (times in seconds from `base`): its start from `created_at`
/// to `depart_at`, its trajectory, its goal until `expires_at` (or `released_at` if earlier).
/// Checks on the way that the document is self-consistent: the trajectory runs from the start
/// at t = 0 to the goal at `arrival_time`, its times do not decrease, it never moves faster than
/// the robot's speed, its `at` stamps are `depart_at` + `t`, and the stated times agree.
#[track_caller]
pub(crate) fn track(reservation: &Value, base: i128) -> Track {
    let name = format!(
        "{}/{} ({})",
        reservation["fleet"].as_str().unwrap(),
        reservation["robot"]["id"].as_str().unwrap(),
        reservation["id"].as_str().unwrap()
    );
    let robot = &reservation["robot"];
    let start = point(&robot["start"]);
    let goal = point(&robot["goal"]);
    let radius = robot["radius"].as_f64().unwrap();
    let speed = robot["speed"].as_f64().unwrap();
    let created = seconds_since(base, &reservation["created_at"]);
    let depart = seconds_since(base, &reservation["depart_at"]);
    let arrival = seconds_since(base, &reservation["arrival_at"]);
    let expires = seconds_since(base, &reservation["expires_at"]);
    let arrival_time = reservation["arrival_time"].as_f64().unwrap();
    let hold = reservation["hold_at_goal"].as_f64().unwrap();
    assert!(depart >= created - 1e-6, "{name}: departs before it was created");
    assert!(
        (arrival - (depart + arrival_time)).abs() < 1e-3,
        "{name}: arrival_at is not depart_at + arrival_time"
    );
    assert!(
        (expires - (arrival + hold)).abs() < 1e-3,
        "{name}: expires_at is not arrival_at + hold_at_goal"
    );
    let end = match reservation["released_at"] {
        Value::Null => expires,
        ref released => seconds_since(base, released).min(expires),
    };

    let trajectory = reservation["trajectory"].as_array().unwrap();
    assert!(!trajectory.is_empty(), "{name}: empty trajectory");
    let mut points = vec![(created, start.0, start.1)];
    let mut length = 0.0;
    let mut previous: Option<(f64, f64, f64)> = None;
    for entry in trajectory {
        let t = entry["t"].as_f64().unwrap();
        let (x, y) = (entry["x"].as_f64().unwrap(), entry["y"].as_f64().unwrap());
        assert!(
            (seconds_since(base, &entry["at"]) - (depart + t)).abs() < 1e-3,
            "{name}: trajectory point at t = {t} has at = {}",
            entry["at"]
        );
        if let Some((t0, x0, y0)) = previous {
            assert!(t >= t0, "{name}: trajectory times decrease at t = {t}");
            let step = (x - x0).hypot(y - y0);
            assert!(
                step <= speed * (t - t0) * (1.0 + 1e-6) + 1e-9,
                "{name}: moves {step} m in {} s at speed {speed}",
                t - t0
            );
            length += step;
        }
        previous = Some((t, x, y));
        points.push((depart + t, x, y));
    }
    let first = &trajectory[0];
    assert!(
        first["t"].as_f64().unwrap().abs() < 1e-9,
        "{name}: trajectory starts at t ≠ 0"
    );
    assert!(
        close(
            (first["x"].as_f64().unwrap(), first["y"].as_f64().unwrap()),
            start,
            1e-9
        ),
        "{name}: trajectory does not start at the start"
    );
    let (last_t, last_x, last_y) = previous.unwrap();
    assert!(
        close((last_x, last_y), goal, 1e-9),
        "{name}: trajectory does not end at the goal"
    );
    assert!(
        (last_t - arrival_time).abs() < 1e-6,
        "{name}: trajectory ends at {last_t} s, arrival_time {arrival_time} s"
    );
    let stated = reservation["length"].as_f64().unwrap();
    assert!(
        (stated - length).abs() < 1e-6 * length.max(1.0),
        "{name}: length {stated} m, the trajectory is {length} m long"
    );
    Track {
        name,
        radius,
        points,
        end,
    }
}

/// Tracks of `reservations` against a common time base.
pub(crate) fn tracks(reservations: &[&Value]) -> Vec<Track> {
    let base = reservations
        .iter()
        .map(|reservation| nanos(&reservation["created_at"]))
        .min()
        .unwrap_or(0);
    reservations
        .iter()
        .map(|reservation| track(reservation, base))
        .collect()
}

#[track_caller]
pub(crate) fn assert_separated(reservations: &[&Value]) {
    let violations = separation_violations(&tracks(reservations), MARGIN);
    assert!(
        violations.is_empty(),
        "{} pairs too close:\n{}",
        violations.len(),
        violations.join("\n")
    );
}

pub(crate) fn straight(
    name: &str,
    radius: f64,
    from: (f64, f64, f64),
    to: (f64, f64, f64),
    end: f64,
) -> Track {
    Track {
        name: name.to_owned(),
        radius,
        points: vec![from, to],
        end,
    }
}

#[test]
pub(crate) fn checker_finds_a_collision_between_breakpoints() {
    // Head-on on parallel lanes 0.45 m apart: they pass at t = 5, far from any breakpoint
    // (10 m apart at both ends of the only interval); 0.45 < 0.2 + 0.2 + 0.1.
    let a = straight("a", 0.2, (0.0, 0.0, 0.0), (10.0, 10.0, 0.0), 20.0);
    let b = straight("b", 0.2, (0.0, 10.0, 0.45), (10.0, 0.0, 0.45), 20.0);
    let (distance, t) = closest_approach(&a, &b).unwrap();
    assert!((distance - 0.45).abs() < 1e-12, "{distance}");
    assert!((t - 5.0).abs() < 1e-9, "{t}");
    let violations = separation_violations(&[a.clone(), b.clone()], MARGIN);
    assert_eq!(violations.len(), 1, "{violations:?}");

    // The same lanes 0.5 m apart are just far enough.
    let far = straight("far", 0.2, (0.0, 10.0, 0.5), (10.0, 0.0, 0.5), 20.0);
    assert!(separation_violations(&[a, far], MARGIN).is_empty());
}

#[test]
pub(crate) fn checker_respects_lifetimes_and_parking() {
    // a drives through (5, 0) at t = 5; b is parked there from t = 6 until it ends.
    let a = straight("a", 0.2, (0.0, 0.0, 0.0), (10.0, 10.0, 0.0), 11.0);
    let parked_late = straight("late", 0.2, (6.0, 5.0, 0.0), (6.0, 5.0, 0.0), 100.0);
    assert!(separation_violations(&[a.clone(), parked_late], MARGIN).is_empty());

    // b parked there since t = 0 and released at 4.0: gone before a arrives (a is 1 m away).
    let released = straight("released", 0.2, (0.0, 5.0, 0.0), (0.0, 5.0, 0.0), 4.0);
    assert!(separation_violations(&[a.clone(), released], MARGIN).is_empty());

    // b parked there until 5.2: a runs into it.
    let parked = straight("parked", 0.2, (0.0, 5.0, 0.0), (0.0, 5.0, 0.0), 5.2);
    let (distance, _) = closest_approach(&a, &parked).unwrap();
    assert!((distance - 0.0).abs() < 0.2 + 1e-9, "{distance}");
    assert_eq!(separation_violations(&[a.clone(), parked], MARGIN).len(), 1);

    // A track that stands at its last point after arriving: b reaches (10, 0) at t = 2 and
    // stays; a arrives there at t = 10.
    let b = straight("b", 0.2, (0.0, 10.0, 3.0), (2.0, 10.0, 0.0), 50.0);
    let (distance, t) = closest_approach(&a, &b).unwrap();
    assert!(distance < 1e-9 && (t - 10.0).abs() < 1e-9, "{distance} at {t}");

    // Never coexisting: none.
    let later = straight("later", 0.2, (11.0, 0.0, 0.0), (12.0, 0.0, 0.0), 13.0);
    assert!(closest_approach(&a, &later).is_none());
}

#[test]
pub(crate) fn checker_handles_waits_and_several_pieces() {
    // a waits at (0, 0) until 2, then goes right; b goes down through a's wait position at
    // t = 1 (x = 0), 0.3 m away: a collision during a's wait.
    let a = Track {
        name: "a".to_owned(),
        radius: 0.1,
        points: vec![(0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (4.0, 2.0, 0.0)],
        end: 10.0,
    };
    let b = straight("b", 0.1, (0.0, -1.0, 0.3), (2.0, 1.0, 0.3), 10.0);
    let (distance, t) = closest_approach(&a, &b).unwrap();
    assert!(
        (distance - 0.3).abs() < 1e-12 && (t - 1.0).abs() < 1e-9,
        "{distance} at {t}"
    );
    assert!(separation_violations(&[a.clone(), b], 0.2).len() == 1);
    let b_far = straight("b", 0.1, (0.0, -1.0, 0.4), (2.0, 1.0, 0.4), 10.0);
    assert!(separation_violations(&[a, b_far], 0.2).is_empty());
}

// ---------------------------------------------------------------------------------------------
// Metrics
// ---------------------------------------------------------------------------------------------

/// The value of the unlabelled sample `name` in `/metrics`.
pub(crate) async fn metric(server: &Server, name: &str) -> f64 {
    let metrics = server.get("/metrics", "/metrics").await;
    assert_eq!(metrics.status, 200);
    metrics
        .text
        .lines()
        .find(|line| line.starts_with(&format!("{name} ")))
        .and_then(|line| line.split(' ').nth(1))
        .and_then(|value| value.parse().ok())
        .unwrap_or_else(|| panic!("no sample {name} in /metrics:\n{}", metrics.text))
}

// ---------------------------------------------------------------------------------------------
// Tests against the service
// ---------------------------------------------------------------------------------------------

pub(crate) fn field<'a>(reservation: &'a Value, name: &str) -> &'a str {
    reservation[name]
        .as_str()
        .unwrap_or_else(|| panic!("{name} is not a string in {reservation}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn a_fleet_managers_session_on_the_paper_map() {
    let clock = Arc::new(ManualClock::at_system_time());
    let server =
        Server::start_with_clock(config(|config| config.prune_interval_seconds = 1), clock.clone()).await;
    let now_nanos = || i128::from(clock.now()) * 1000;
    let a_moment_later = || clock.advance(Duration::from_millis(10));
    let map_id = register(&server, &paper_workspace(), None).await;
    let paper = paper_scenario();
    let paper_robot = |index: usize| {
        let robot = &paper.robots[index];
        json!({
            "id": robot.id, "start": [robot.start.x, robot.start.y],
            "goal": [robot.goal.x, robot.goal.y], "radius": robot.radius, "speed": robot.speed,
        })
    };

    // Three robots, one after another: R1 and R2 of fleet alpha (R2 leaves in 2 s), R3 of beta.
    let before = now_nanos();
    let r1 = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body("alpha", paper_robot(0), json!({})),
            None,
            None,
        )
        .await,
    );
    a_moment_later();
    let depart_r2 = now_nanos() + 2_000_000_000;
    let r2_body = reservation_body(
        "alpha",
        paper_robot(1),
        json!({ "depart_at": rfc3339(depart_r2), "algorithm": "oca", "parameters": {"safety_distance": 0.1} }),
    );
    let r2 = created(&reserve(&server, &map_id, &r2_body, None, None).await);
    a_moment_later();
    let r3 = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body(
                "beta",
                paper_robot(2),
                json!({ "algorithm": "ca", "hold_at_goal": 60.0 }),
            ),
            None,
            None,
        )
        .await,
    );
    let after = now_nanos();

    for (reservation, fleet, robot, algorithm) in [
        (&r1, "alpha", 0, "mrpp"),
        (&r2, "alpha", 1, "oca"),
        (&r3, "beta", 2, "ca"),
    ] {
        assert_eq!(reservation["map_id"], map_id.as_str());
        assert_eq!(reservation["fleet"], fleet);
        assert_eq!(reservation["robot"], paper_robot(robot));
        assert_eq!(reservation["algorithm"], algorithm);
        assert_eq!(reservation["status"], "active");
        assert_eq!(reservation["released_at"], Value::Null);
        assert_eq!(reservation["replaced"], Value::Null);
        let created_at = nanos(&reservation["created_at"]);
        assert!(
            before - 1_000_000 <= created_at && created_at <= after + 1_000_000,
            "created_at {} is not the time of the request",
            reservation["created_at"]
        );
        assert!(reservation["length"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(r1["hold_at_goal"], 30.0, "the configured default hold");
    assert_eq!(r3["hold_at_goal"], 60.0);
    assert!(
        (nanos(&r2["depart_at"]) - depart_r2).abs() <= 1_000,
        "depart_at {} is not the requested {}",
        r2["depart_at"],
        rfc3339(depart_r2)
    );
    let default_depart = nanos(&r1["depart_at"]) - nanos(&r1["created_at"]);
    assert!(
        (0..10_000_000_000).contains(&default_depart),
        "without depart_at the robot leaves at once"
    );
    let mut all_ids: Vec<String> = [&r1, &r2, &r3]
        .iter()
        .map(|r| field(r, "id").to_owned())
        .collect();
    assert_eq!(all_ids.iter().collect::<BTreeSet<_>>().len(), 3, "distinct ids");
    assert_separated(&[&r1, &r2, &r3]);

    // Listing with each filter.
    let everything = list(&server, &map_id, &[], None).await;
    assert_eq!(
        everything,
        vec![r1.clone(), r2.clone(), r3.clone()],
        "oldest first, as granted"
    );
    assert_eq!(
        ids(&list(&server, &map_id, &[("fleet", "alpha")], None).await),
        id_set(&[&r1, &r2])
    );
    assert_eq!(
        ids(&list(&server, &map_id, &[("fleet", "beta")], None).await),
        id_set(&[&r3])
    );
    assert_eq!(
        ids(&list(&server, &map_id, &[("fleet", "gamma")], None).await),
        BTreeSet::new()
    );
    assert_eq!(
        ids(&list(&server, &map_id, &[("robot", "R2")], None).await),
        id_set(&[&r2])
    );
    assert_eq!(
        ids(&list(&server, &map_id, &[("fleet", "beta"), ("robot", "R1")], None).await),
        BTreeSet::new()
    );
    // Spans [created_at, expires_at) overlapping [from, until).
    let r2_created = r2["created_at"].as_str().unwrap();
    assert_eq!(
        ids(&list(&server, &map_id, &[("until", r2_created)], None).await),
        id_set(&[&r1]),
        "only R1 was created before R2"
    );
    let r1_expires = r1["expires_at"].as_str().unwrap();
    let outlasting: Vec<&Value> = [&r1, &r2, &r3]
        .into_iter()
        .filter(|r| nanos(&r["expires_at"]) > nanos(&r1["expires_at"]))
        .collect();
    assert_eq!(
        ids(&list(&server, &map_id, &[("from", r1_expires)], None).await),
        id_set(&outlasting)
    );
    let late = rfc3339(nanos(&r3["expires_at"]) + 1_000_000_000);
    assert_eq!(
        ids(&list(&server, &map_id, &[("from", &late)], None).await),
        BTreeSet::new()
    );
    let window_start = rfc3339(before);
    let window_end = rfc3339(after + 1_000_000_000);
    assert_eq!(
        ids(&list(
            &server,
            &map_id,
            &[
                ("from", &window_start),
                ("until", &window_end),
                ("fleet", "alpha")
            ],
            None
        )
        .await),
        id_set(&[&r1, &r2])
    );

    // Get.
    for reservation in [&r1, &r2, &r3] {
        let got = get_reservation(&server, field(reservation, "id"), None).await;
        assert_eq!(got.status, 200, "{}", got.text);
        assert_eq!(&got.json, reservation, "GET answers the granted reservation");
    }

    // Complete R1: ends now; a second end is refused.
    a_moment_later();
    let completed = complete(&server, field(&r1, "id"), None).await;
    assert_eq!(completed.status, 200, "{}", completed.text);
    assert_eq!(completed.json["status"], "completed");
    assert!(completed.json["released_at"].is_string());
    let mut expected = r1.clone();
    expected["status"] = json!("completed");
    expected["released_at"] = completed.json["released_at"].clone();
    assert_eq!(completed.json, expected, "only status and released_at change");
    let r1_done = completed.json.clone();
    complete(&server, field(&r1, "id"), None)
        .await
        .assert_problem(409, "/problems/reservation-ended");
    cancel(&server, field(&r1, "id"), None)
        .await
        .assert_problem(409, "/problems/reservation-ended");

    // Cancel R2.
    let cancelled = cancel(&server, field(&r2, "id"), None).await;
    assert_eq!(cancelled.status, 200, "{}", cancelled.text);
    assert_eq!(cancelled.json["status"], "cancelled");
    let released = nanos(&cancelled.json["released_at"]);
    assert!(released >= nanos(&r2["created_at"]) && released <= now_nanos() + 1_000_000);
    let r2_done = cancelled.json.clone();
    cancel(&server, field(&r2, "id"), None)
        .await
        .assert_problem(409, "/problems/reservation-ended");
    complete(&server, field(&r2, "id"), None)
        .await
        .assert_problem(409, "/problems/reservation-ended");
    assert_eq!(
        get_reservation(&server, field(&r2, "id"), None).await.json,
        r2_done
    );
    assert_eq!(
        ids(&list(&server, &map_id, &[], None).await),
        id_set(&[&r3]),
        "released ones leave the list"
    );

    // Replace R3 with a new plan to another goal.
    a_moment_later();
    let mut moved = paper_robot(2);
    moved["goal"] = json!([9.6, 0.4]);
    let r3_new = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body("beta", moved.clone(), json!({})),
            None,
            None,
        )
        .await,
    );
    assert_eq!(
        r3_new["replaced"], r3["id"],
        "the answer names the reservation it replaced"
    );
    assert_ne!(r3_new["id"], r3["id"]);
    assert_eq!(r3_new["robot"], moved);
    assert_eq!(r3_new["status"], "active");
    let old = get_reservation(&server, field(&r3, "id"), None).await;
    assert_eq!(old.status, 200);
    assert_eq!(old.json["status"], "replaced");
    assert!(
        (nanos(&old.json["released_at"]) - nanos(&r3_new["created_at"])).abs() <= 1_000,
        "the old reservation ends when the new one begins: {} vs {}",
        old.json["released_at"],
        r3_new["created_at"]
    );
    let r3_done = old.json.clone();
    cancel(&server, field(&r3, "id"), None)
        .await
        .assert_problem(409, "/problems/reservation-ended");
    let listed = list(&server, &map_id, &[], None).await;
    assert_eq!(listed, vec![r3_new.clone()]);
    let read_back = get_reservation(&server, field(&r3_new, "id"), None).await;
    assert_eq!(read_back.json, r3_new);
    assert_eq!(
        ids(&list(&server, &map_id, &[("robot", "R3")], None).await),
        id_set(&[&r3_new])
    );
    all_ids.push(field(&r3_new, "id").to_owned());

    // A short trip held 0.2 s at its goal disappears from the list once it expired.
    a_moment_later();
    let short_robot = robot("R4", [5.0, 0.3], [5.6, 0.3], 0.2);
    let short = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body("alpha", short_robot, json!({ "hold_at_goal": 0.2 })),
            None,
            None,
        )
        .await,
    );
    assert_eq!(short["hold_at_goal"], 0.2);
    let expires = i64::try_from(nanos(&short["expires_at"]) / 1000).unwrap();
    for (now, listed) in [
        (clock.now(), id_set(&[&short])),
        (expires - 1, id_set(&[&short])),
        (expires, BTreeSet::new()),
    ] {
        clock.set(now);
        assert_eq!(
            ids(&list(&server, &map_id, &[("robot", "R4")], None).await),
            listed,
            "R4 (expiring {}) listed at {}",
            short["expires_at"],
            rfc3339(i128::from(now) * 1000)
        );
    }
    let expired = get_reservation(&server, field(&short, "id"), None).await;
    assert_eq!(expired.status, 200, "an expired reservation can still be read");
    assert_eq!(expired.json["id"], short["id"]);
    assert_eq!(ids(&list(&server, &map_id, &[], None).await), id_set(&[&r3_new]));

    // Everything ever granted here kept its distance while it existed.
    assert_separated(&[&r1_done, &r2_done, &r3_done, &r3_new, &expired.json]);
    // The gauge counts the one reservation left once R4 expired.
    assert_eq!(metric(&server, "fleetplan_reservations_active").await, 1.0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn a_replacement_reads_back_naming_what_it_replaced() {
    let server = Server::start(config(|_| {})).await;
    let map_id = register(&server, &paper_workspace(), None).await;
    let first = reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));
    let old = created(&reserve(&server, &map_id, &first, None, None).await);
    let second = reservation_body("alpha", robot("R1", [0.4, 0.4], [2.4, 0.4], 0.2), json!({}));
    let new = created(&reserve(&server, &map_id, &second, None, None).await);
    assert_eq!(new["replaced"], old["id"]);
    let read_back = get_reservation(&server, field(&new, "id"), None).await;
    assert_eq!(read_back.json, new, "GET answers the reservation as granted");
    assert_eq!(list(&server, &map_id, &[], None).await, vec![new.clone()]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn concurrent_retries_and_replacements_keep_one_reservation_per_robot() {
    let server = Arc::new(Server::start(config(|config| config.planning_queue = 64)).await);
    let map_id = register(&server, &paper_workspace(), None).await;

    // Eight copies of one request with one idempotency key, all at once: one reservation, and
    // every answer is the first one.
    let body = reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));
    let mut tasks = tokio::task::JoinSet::new();
    for _ in 0..8 {
        let (server, map_id, body) = (Arc::clone(&server), map_id.clone(), body.clone());
        tasks.spawn(async move { reserve(&server, &map_id, &body, None, Some("retry-1")).await });
    }
    let answers: Vec<Reply> = tasks.join_all().await;
    let first = created(&answers[0]);
    for answer in &answers {
        assert_eq!(answer.status, 201, "{}", answer.text);
        assert_eq!(answer.json, first, "every retry answers the one reservation");
    }
    assert_eq!(list(&server, &map_id, &[], None).await, vec![first.clone()]);

    // Eight different plans for one robot at once, without keys: each replaces the one before
    // it, and one stays active.
    let goals = [
        [9.4, 0.6],
        [0.4, 4.5],
        [6.5, 8.7],
        [2.5, 2.6],
        [9.6, 4.5],
        [5.0, 0.3],
        [0.4, 8.5],
        [9.5, 7.8],
    ];
    let mut tasks = tokio::task::JoinSet::new();
    for goal in goals {
        let server = Arc::clone(&server);
        let map_id = map_id.clone();
        let body = reservation_body("beta", robot("B1", [4.0, 8.7], goal, 0.2), json!({}));
        tasks.spawn(async move { reserve(&server, &map_id, &body, None, None).await });
    }
    let granted: Vec<Value> = tasks.join_all().await.iter().map(created).collect();
    let listed = list(&server, &map_id, &[("robot", "B1")], None).await;
    assert_eq!(listed.len(), 1, "one active reservation for B1: {listed:?}");
    // The replacements form one chain: each reservation but the first replaced exactly one other.
    let replaced: Vec<&Value> = granted.iter().map(|answer| &answer["replaced"]).collect();
    assert_eq!(
        replaced.iter().filter(|id| id.is_null()).count(),
        1,
        "{replaced:?}"
    );
    let named: BTreeSet<&str> = replaced.iter().filter_map(|id| id.as_str()).collect();
    assert_eq!(
        named.len(),
        granted.len() - 1,
        "no reservation is replaced twice: {replaced:?}"
    );
    let granted_ids: BTreeSet<&str> = granted.iter().map(|answer| field(answer, "id")).collect();
    assert!(named.is_subset(&granted_ids));
    let survivor = field(&listed[0], "id");
    assert!(!named.contains(survivor), "the active one was replaced by none");
    for id in named {
        let old = get_reservation(&server, id, None).await;
        assert_eq!(old.json["status"], "replaced", "{id}");
    }
    let everything = list(&server, &map_id, &[], None).await;
    assert_separated(&everything.iter().collect::<Vec<_>>());
}

/// A deterministic permutation of 0..n (xorshift Fisher–Yates).
pub(crate) fn shuffled(n: usize, mut seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        order.swap(i, (seed % (i as u64 + 1)) as usize);
    }
    order
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn sixty_four_concurrent_reservations_keep_their_distance() {
    let server = Arc::new(
        Server::start(config(|config| {
            config.planning_queue = 256;
            config.default_deadline_ms = 60_000;
        }))
        .await,
    );
    let side = 40.0;
    let map_id = register(&server, &empty_room(side), None).await;
    // Starts on an 8 × 8 grid 4 m apart, goals on the same grid shifted by (2, 2), shuffled.
    let grid = |index: usize, offset: f64| {
        [
            4.0 + 4.0 * (index % 8) as f64 + offset,
            4.0 + 4.0 * (index / 8) as f64 + offset,
        ]
    };
    let goals = shuffled(64, 0x9e37_79b9_7f4a_7c15);
    let mut tasks = tokio::task::JoinSet::new();
    for (index, &goal) in goals.iter().enumerate() {
        let server = Arc::clone(&server);
        let map_id = map_id.clone();
        let fleet = if index % 2 == 0 { "alpha" } else { "beta" };
        let body = reservation_body(
            fleet,
            robot(&format!("bot-{index}"), grid(index, 0.0), grid(goal, 2.0), 0.2),
            json!({}),
        );
        tasks.spawn(async move {
            let reply = reserve(&server, &map_id, &body, None, None).await;
            (index, body, reply)
        });
    }
    let mut granted: BTreeMap<String, Value> = BTreeMap::new();
    let mut refused = Vec::new();
    while let Some(outcome) = tasks.join_next().await {
        let (index, body, reply) = outcome.expect("a request task does not panic");
        match reply.status {
            201 => {
                let reservation = created(&reply);
                assert_eq!(reservation["robot"], body["robot"], "bot-{index}");
                assert_eq!(reservation["fleet"], body["fleet"]);
                assert_eq!(
                    reservation["replaced"],
                    Value::Null,
                    "bot-{index} had no reservation"
                );
                let id = field(&reservation, "id").to_owned();
                assert!(granted.insert(id, reservation).is_none(), "ids are unique");
            }
            409 => {
                let problem = reply.assert_problem(409, "/problems/reservation-conflict");
                let blocking = problem["blocking"].as_array().expect("blocking is listed");
                assert!(
                    !blocking.is_empty(),
                    "a conflict names what is in the way: {problem}"
                );
                refused.push((index, blocking.clone()));
            }
            other => panic!("bot-{index}: unexpected {other}: {}", reply.text),
        }
    }
    assert!(
        granted.len() >= 48,
        "most robots of an empty 40 m room are served; {} of 64 refused",
        refused.len()
    );
    for (index, blocking) in &refused {
        for entry in blocking {
            let id = entry["id"].as_str().expect("a blocking id");
            let holder = granted
                .get(id)
                .unwrap_or_else(|| panic!("bot-{index} is blocked by {id}, which was never granted"));
            assert_eq!(entry["fleet"], holder["fleet"]);
            assert_eq!(entry["robot"], holder["robot"]["id"]);
        }
    }

    let listed = list(&server, &map_id, &[], None).await;
    assert_eq!(
        listed.len(),
        granted.len(),
        "as many active reservations as 201 answers"
    );
    assert_eq!(
        ids(&listed),
        granted.keys().cloned().collect::<BTreeSet<_>>(),
        "every granted id is listed"
    );
    for reservation in &listed {
        assert_eq!(
            reservation,
            &granted[field(reservation, "id")],
            "listed as granted"
        );
        for entry in reservation["trajectory"].as_array().unwrap() {
            let (x, y) = (entry["x"].as_f64().unwrap(), entry["y"].as_f64().unwrap());
            assert!(
                (0.2..=side - 0.2).contains(&x) && (0.2..=side - 0.2).contains(&y),
                "{}: leaves the room at ({x}, {y})",
                field(reservation, "id")
            );
        }
    }
    assert_separated(&listed.iter().collect::<Vec<_>>());
    assert_eq!(
        metric(&server, "fleetplan_reservations_active").await,
        granted.len() as f64
    );
    assert_eq!(
        metric(&server, "fleetplan_reservation_conflicts_total").await,
        refused.len() as f64
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn idempotent_retries_answer_the_first_answer() {
    let server = Server::start(config(|_| {})).await;
    let map_id = register(&server, &paper_workspace(), None).await;
    let body = reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));

    let first = reserve(&server, &map_id, &body, None, Some("key-1")).await;
    let first_body = created(&first);
    let retry = reserve(&server, &map_id, &body, None, Some("key-1")).await;
    assert_eq!(
        retry.status, 201,
        "the retry answers the first status: {}",
        retry.text
    );
    assert_eq!(retry.json, first.json, "the retry answers the first body");
    assert_eq!(retry.header("location"), first.header("location"));
    let listed = list(&server, &map_id, &[], None).await;
    assert_eq!(
        listed,
        vec![first_body.clone()],
        "one reservation stored, not replaced"
    );
    assert_eq!(
        get_reservation(&server, field(&first_body, "id"), None)
            .await
            .json["status"],
        "active"
    );

    let mut other = body.clone();
    other["robot"]["goal"] = json!([9.4, 0.6]);
    let reused = reserve(&server, &map_id, &other, None, Some("key-1")).await;
    reused.assert_problem(422, "/problems/idempotency-key-reused");
    assert_eq!(
        list(&server, &map_id, &[], None).await,
        vec![first_body.clone()],
        "nothing changed"
    );

    // Keys are scoped by fleet: beta may use the same key for its own request.
    let beta = reservation_body("beta", robot("B1", [0.4, 8.5], [9.4, 0.6], 0.2), json!({}));
    let beta_reply = reserve(&server, &map_id, &beta, None, Some("key-1")).await;
    let beta_body = created(&beta_reply);
    assert_ne!(beta_body["id"], first_body["id"]);
    assert_eq!(
        ids(&list(&server, &map_id, &[], None).await),
        id_set(&[&first_body, &beta_body])
    );

    // Without a key, the same body is a new request: it replaces.
    let replacing = created(&reserve(&server, &map_id, &body, None, None).await);
    assert_eq!(replacing["replaced"], first_body["id"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn api_keys_authenticate_and_scope_fleets() {
    let server = Server::start(config(|config| {
        config.api_keys = Some("alpha:key-alpha,beta:key-beta".to_owned());
    }))
    .await;
    let map_id = register(&server, &paper_workspace(), Some("key-alpha")).await;
    let alpha_body = reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));

    for (auth, what) in [
        (None, "no key"),
        (Some("key-gamma"), "a wrong key"),
        (Some("alpha:key-alpha"), "fleet:key as key"),
    ] {
        let reply = reserve(&server, &map_id, &alpha_body, auth, None).await;
        reply.assert_problem(401, "/problems/unauthorized");
        assert!(
            reply.header("www-authenticate").is_some(),
            "401 for {what} says how to authenticate"
        );
    }
    let basic = server.send(
        Some(RESERVATIONS),
        server
            .client
            .post(server.url(&reservations_path(&map_id)))
            .header("authorization", "Basic a2V5LWFscGhh")
            .json(&alpha_body),
    );
    basic.await.assert_problem(401, "/problems/unauthorized");
    let unlisted = server.send(
        Some(RESERVATIONS),
        server.client.get(server.url(&reservations_path(&map_id))),
    );
    let unlisted = unlisted.await;
    unlisted.assert_problem(401, "/problems/unauthorized");
    assert!(unlisted.header("www-authenticate").is_some());

    let beta_as_alpha = reservation_body("beta", robot("B1", [0.4, 8.5], [9.4, 0.6], 0.2), json!({}));
    reserve(&server, &map_id, &beta_as_alpha, Some("key-alpha"), None)
        .await
        .assert_problem(403, "/problems/forbidden");

    let alpha = created(&reserve(&server, &map_id, &alpha_body, Some("key-alpha"), None).await);
    let id = field(&alpha, "id");
    get_reservation(&server, id, None)
        .await
        .assert_problem(401, "/problems/unauthorized");
    cancel(&server, id, None)
        .await
        .assert_problem(401, "/problems/unauthorized");
    complete(&server, id, Some("nope"))
        .await
        .assert_problem(401, "/problems/unauthorized");
    let read_by_beta = get_reservation(&server, id, Some("key-beta")).await;
    assert_eq!(
        read_by_beta.status, 200,
        "GETs work with any valid key: {}",
        read_by_beta.text
    );
    assert_eq!(read_by_beta.json, alpha);
    assert_eq!(
        list(&server, &map_id, &[], Some("key-beta")).await,
        vec![alpha.clone()]
    );
    cancel(&server, id, Some("key-beta"))
        .await
        .assert_problem(403, "/problems/forbidden");
    complete(&server, id, Some("key-beta"))
        .await
        .assert_problem(403, "/problems/forbidden");
    assert_eq!(
        get_reservation(&server, id, Some("key-alpha")).await.json["status"],
        "active"
    );

    let own = cancel(&server, id, Some("key-alpha")).await;
    assert_eq!(own.status, 200, "{}", own.text);
    assert_eq!(own.json["status"], "cancelled");
    assert!(own.json["released_at"].is_string());
    let beta = created(&reserve(&server, &map_id, &beta_as_alpha, Some("key-beta"), None).await);
    assert_eq!(beta["fleet"], "beta");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn api_keys_from_a_file() {
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("keys");
    std::fs::write(
        &path,
        "# fleet:key, one a line\nalpha:file-key-alpha\n# beta:commented-out\n\nbeta:file-key-beta\n",
    )
    .unwrap();
    let server = Server::start(config(|config| config.api_keys_file = Some(path.clone()))).await;
    let map_id = register(&server, &paper_workspace(), Some("file-key-alpha")).await;
    let beta_body = reservation_body("beta", robot("B1", [0.4, 8.5], [9.4, 0.6], 0.2), json!({}));
    reserve(&server, &map_id, &beta_body, Some("commented-out"), None)
        .await
        .assert_problem(401, "/problems/unauthorized");
    reserve(&server, &map_id, &beta_body, Some("file-key-alpha"), None)
        .await
        .assert_problem(403, "/problems/forbidden");
    created(&reserve(&server, &map_id, &beta_body, Some("file-key-beta"), None).await);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn a_robot_parked_on_the_goal_blocks_with_409() {
    let server = Server::start(config(|_| {})).await;
    let map_id = register(&server, &paper_workspace(), None).await;
    let parked = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body(
                "alpha",
                robot("A", [0.4, 0.4], [9.5, 8.5], 0.2),
                json!({ "hold_at_goal": 3600.0 }),
            ),
            None,
            None,
        )
        .await,
    );
    let blocked = reserve(
        &server,
        &map_id,
        &reservation_body("beta", robot("B", [0.4, 8.5], [9.5, 8.5], 0.2), json!({})),
        None,
        None,
    )
    .await;
    let problem = blocked.assert_problem(409, "/problems/reservation-conflict");
    let blocking = problem["blocking"].as_array().expect("blocking");
    assert!(
        blocking.contains(&json!({ "id": parked["id"], "fleet": "alpha", "robot": "A" })),
        "the parked robot is named: {problem}"
    );
    assert_eq!(
        ids(&list(&server, &map_id, &[], None).await),
        id_set(&[&parked]),
        "nothing granted"
    );
    assert_eq!(
        metric(&server, "fleetplan_reservation_conflicts_total").await,
        1.0
    );
    assert_eq!(metric(&server, "fleetplan_reservations_active").await, 1.0);
    let metrics = server.get("/metrics", "/metrics").await;
    assert!(
        metrics.text.contains("fleetplan_store_seconds"),
        "/metrics lacks fleetplan_store_seconds:\n{}",
        metrics.text
    );

    // Once A is released, B gets there.
    let cancelled = cancel(&server, field(&parked, "id"), None).await;
    assert_eq!(cancelled.status, 200);
    let granted = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body("beta", robot("B", [0.4, 8.5], [9.5, 8.5], 0.2), json!({})),
            None,
            None,
        )
        .await,
    );
    assert_separated(&[&cancelled.json, &granted]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn bad_reservation_input_is_answered_with_problems() {
    let server = Server::start(config(|_| {})).await;
    let map_id = register(&server, &paper_workspace(), None).await;
    let good = reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));

    let unknown = reserve(&server, "no-such-map", &good, None, None).await;
    let problem = unknown.assert_problem(404, "/problems/unknown-map");
    assert!(
        problem["detail"].as_str().unwrap().contains("no-such-map"),
        "{problem}"
    );
    let unknown_list = server
        .send(
            Some(RESERVATIONS),
            server.client.get(server.url(&reservations_path("no-such-map"))),
        )
        .await;
    unknown_list.assert_problem(404, "/problems/unknown-map");

    let mut negative = good.clone();
    negative["robot"]["radius"] = json!(-0.3);
    let problem = reserve(&server, &map_id, &negative, None, None).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/robot/radius"
    );
    let mut slow = good.clone();
    slow["robot"]["speed"] = json!(0.0);
    let problem = reserve(&server, &map_id, &slow, None, None).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/robot/speed"
    );
    let mut inside_obstacle = good.clone();
    inside_obstacle["robot"]["goal"] = json!([1.5, 1.5]);
    let problem = reserve(&server, &map_id, &inside_obstacle, None, None).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/robot/goal"
    );
    let mut bad_hold = good.clone();
    bad_hold["hold_at_goal"] = json!(-1.0);
    let problem = reserve(&server, &map_id, &bad_hold, None, None).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/hold_at_goal"
    );
    assert!(
        list(&server, &map_id, &[], None).await.is_empty(),
        "nothing was granted"
    );

    let nobody = "00000000-0000-4000-8000-000000000000";
    get_reservation(&server, nobody, None)
        .await
        .assert_problem(404, "/problems/unknown-reservation");
    cancel(&server, nobody, None)
        .await
        .assert_problem(404, "/problems/unknown-reservation");
    complete(&server, nobody, None)
        .await
        .assert_problem(404, "/problems/unknown-reservation");
    get_reservation(&server, "not-a-uuid", None)
        .await
        .assert_problem(404, "/problems/unknown-reservation");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn a_full_map_refuses_new_robots_but_lets_them_replace_their_own() {
    let server = Server::start(config(|config| config.max_reservations_per_map = 2)).await;
    let map_id = register(&server, &paper_workspace(), None).await;
    let body = |id: &str, start: [f64; 2], goal: [f64; 2]| {
        reservation_body("alpha", robot(id, start, goal, 0.2), json!({}))
    };
    created(&reserve(&server, &map_id, &body("R1", [0.4, 0.4], [9.5, 8.5]), None, None).await);
    created(&reserve(&server, &map_id, &body("R2", [0.4, 8.5], [9.4, 0.6]), None, None).await);
    let third = reserve(&server, &map_id, &body("R3", [9.6, 4.5], [0.4, 4.5]), None, None).await;
    let problem = third.assert_problem(422, "/problems/limit-exceeded");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("FLEETPLAN_MAX_RESERVATIONS_PER_MAP"),
        "{problem}"
    );
    let replaced = created(&reserve(&server, &map_id, &body("R2", [0.4, 8.5], [2.4, 8.5]), None, None).await);
    assert!(replaced["replaced"].is_string(), "{replaced}");
    assert_eq!(list(&server, &map_id, &[], None).await.len(), 2);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn a_map_in_use_serialises_reservations_but_not_reads_or_other_maps() {
    let server = Server::start(config(|_| {})).await;
    let paper = register(&server, &paper_workspace(), None).await;
    let room = register(&server, &empty_room(20.0), None).await;
    let first = created(
        &reserve(
            &server,
            &paper,
            &reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({})),
            None,
            None,
        )
        .await,
    );
    // Hold the paper map's schedule as a plan in progress would.
    let in_progress = server.state.map_locks.lock(&paper).await;
    let waiting = {
        let request = server
            .client
            .post(server.url(&reservations_path(&paper)))
            .json(&reservation_body(
                "alpha",
                robot("R2", [0.4, 8.5], [9.4, 0.6], 0.2),
                json!({}),
            ));
        tokio::spawn(async move { request.send().await.map(|response| response.status().as_u16()) })
    };
    let listed = tokio::time::timeout(Duration::from_secs(10), list(&server, &paper, &[], None))
        .await
        .expect("a read answers while the map's schedule is in use");
    assert_eq!(ids(&listed), id_set(&[&first]));
    let other_map = tokio::time::timeout(
        Duration::from_secs(10),
        reserve(
            &server,
            &room,
            &reservation_body("alpha", robot("R9", [1.0, 1.0], [5.0, 5.0], 0.2), json!({})),
            None,
            None,
        ),
    )
    .await
    .expect("another map is served while this one is in use");
    created(&other_map);
    assert!(
        !waiting.is_finished(),
        "a reservation on the map in use waits for it"
    );
    drop(in_progress);
    let status = tokio::time::timeout(Duration::from_secs(20), waiting)
        .await
        .expect("the waiting reservation is served once the map is free")
        .unwrap()
        .unwrap();
    assert_eq!(status, 201);
    assert_eq!(list(&server, &paper, &[], None).await.len(), 2);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn every_pair_keeps_the_larger_of_its_two_separation_margins() {
    let server = Server::start(config(|_| {})).await;
    let room = register(&server, &empty_room(20.0), None).await;
    let wide = created(
        &reserve(
            &server,
            &room,
            &reservation_body(
                "alpha",
                robot("R1", [2.0, 10.0], [18.0, 10.0], 0.2),
                json!({ "parameters": {"separation_margin": 0.5}, "hold_at_goal": 60.0 }),
            ),
            None,
            None,
        )
        .await,
    );
    let narrow = created(
        &reserve(
            &server,
            &room,
            &reservation_body(
                "beta",
                robot("R2", [10.0, 2.0], [10.0, 18.0], 0.2),
                json!({ "parameters": {"separation_margin": 0.0} }),
            ),
            None,
            None,
        )
        .await,
    );
    let violations = separation_violations(&tracks(&[&wide, &narrow]), 0.5);
    assert!(violations.is_empty(), "{violations:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn a_replacement_starts_where_the_robot_is() {
    let server = Server::start(config(|_| {})).await;
    let room = register(&server, &empty_room(20.0), None).await;
    let body =
        |start: [f64; 2], goal: [f64; 2]| reservation_body("alpha", robot("R1", start, goal, 0.2), json!({}));
    created(&reserve(&server, &room, &body([2.0, 2.0], [18.0, 2.0]), None, None).await);
    let elsewhere = reserve(&server, &room, &body([2.0, 10.0], [18.0, 10.0]), None, None).await;
    assert_eq!(
        elsewhere.assert_problem(422, "/problems/validation")["pointer"],
        "/robot/start"
    );
    let from_here = created(&reserve(&server, &room, &body([2.0, 2.0], [2.0, 18.0]), None, None).await);
    assert!(from_here["replaced"].is_string(), "{from_here}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn query_and_header_errors_name_the_parameter() {
    let server = Server::start(config(|_| {})).await;
    let map_id = register(&server, &paper_workspace(), None).await;
    let path = reservations_path(&map_id);
    for (query, parameter) in [
        ("from=yesterday", "from"),
        ("until=2026-13-01T00:00:00Z", "until"),
        ("fleet=a&fleet=b", "fleet"),
    ] {
        let reply = server
            .send(
                Some(RESERVATIONS),
                server.client.get(server.url(&format!("{path}?{query}"))),
            )
            .await;
        let problem = reply.assert_problem(400, "/problems/malformed-request");
        assert_eq!(problem["parameter"], parameter, "{query}: {problem}");
        assert!(problem.get("pointer").is_none(), "{query}: {problem}");
        assert!(problem.get("field").is_none(), "{query}: {problem}");
    }
    let body = reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));
    for bad_key in ["k".repeat(201), String::new(), " ".to_owned(), "a\tb".to_owned()] {
        let reply = reserve(&server, &map_id, &body, None, Some(&bad_key)).await;
        let problem = reply.assert_problem(400, "/problems/malformed-request");
        assert_eq!(problem["parameter"], "Idempotency-Key", "{bad_key:?}: {problem}");
        assert!(problem.get("pointer").is_none(), "{problem}");
    }

    let zero = reservation_body(
        "alpha",
        robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2),
        json!({ "deadline_ms": 0 }),
    );
    let reply = reserve(&server, &map_id, &zero, None, None).await;
    assert_eq!(
        reply.assert_problem(422, "/problems/validation")["pointer"],
        "/deadline_ms"
    );
    let control = reservation_body("al\u{7}pha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));
    let reply = reserve(&server, &map_id, &control, None, None).await;
    assert_eq!(
        reply.assert_problem(422, "/problems/validation")["pointer"],
        "/fleet"
    );
    let as_array = server
        .send(
            Some(RESERVATIONS),
            server
                .client
                .post(server.url(&path))
                .header("content-type", "application/json")
                .body(r#"["alpha", {"id": "R1", "start": [0.4, 0.4], "goal": [9.5, 8.5]}]"#),
        )
        .await;
    as_array.assert_problem(400, "/problems/malformed-request");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn the_bearer_scheme_is_case_insensitive() {
    let server = Server::start(config(|config| {
        config.api_keys = Some("alpha:key-alpha".to_owned());
    }))
    .await;
    let map_id = register(&server, &paper_workspace(), Some("key-alpha")).await;
    for scheme in ["bearer", "BEARER", "Bearer"] {
        let reply = server
            .send(
                Some(RESERVATIONS),
                server
                    .client
                    .get(server.url(&reservations_path(&map_id)))
                    .header("authorization", format!("{scheme} key-alpha")),
            )
            .await;
        assert_eq!(reply.status, 200, "{scheme}: {}", reply.text);
    }
}

/// A reservation whose start and goal touch an obstacle at exactly the robot's radius (inside
/// the conservative configuration space) is granted, runs from the true start to the true goal
/// clear of the original obstacle, keeps its distance from another such reservation; 1e-9 m
/// closer is refused naming the field.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn reservations_touching_an_obstacle_at_the_radius_are_granted_and_kept_apart() {
    let server = Server::start(config(|_| {})).await;
    let square = vec![[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]];
    let workspace = json!({
        "bounds": { "min": [0.0, 0.0], "max": [12.0, 10.0] },
        "obstacles": [{ "id": "A", "vertices": square }],
    });
    let map_id = register(&server, &workspace, None).await;
    let r = 0.625;
    let mut granted = Vec::new();
    for (id, start, goal) in [
        ("left", [4.0 - r, 5.0], [11.0, 5.0]),
        ("top", [5.0, 6.0 + r], [5.0, 4.0 - r]),
    ] {
        let body = reservation_body("alpha", robot(id, start, goal, r), json!({}));
        granted.push(created(&reserve(&server, &map_id, &body, None, None).await));
    }
    let polygon: Vec<_> = square.iter().map(|&[x, y]| common::pt(x, y)).collect();
    for reservation in &granted {
        let path: Vec<_> = reservation["trajectory"]
            .as_array()
            .unwrap()
            .iter()
            .map(|entry| common::pt(entry["x"].as_f64().unwrap(), entry["y"].as_f64().unwrap()))
            .collect();
        let clearance = common::path_clearance(&path, std::slice::from_ref(&polygon)).unwrap();
        assert!(
            clearance >= r - 1e-9,
            "{}: clearance {clearance}",
            reservation["robot"]["id"]
        );
    }
    assert_separated(&granted.iter().collect::<Vec<_>>());
    let closer = reservation_body(
        "beta",
        robot("near", [4.0 - r + 1e-9, 5.0], [11.0, 9.0], r),
        json!({}),
    );
    let refused = reserve(&server, &map_id, &closer, None, None).await;
    assert_eq!(refused.status, 422, "{}", refused.text);
    assert!(refused.text.contains("robot.start"), "{}", refused.text);
    assert!(
        refused.text.contains("0.6249999990 m from obstacle A"),
        "{}",
        refused.text
    );
}

/// The events of a Server-Sent Events body: (id, event, data as JSON) per event.
pub(crate) fn sse_events(text: &str) -> Vec<(i64, String, Value)> {
    text.split("\n\n")
        .filter(|block| block.lines().any(|line| line.starts_with("data:")))
        .map(|block| {
            let value = |name: &str| {
                block
                    .lines()
                    .filter_map(|line| line.strip_prefix(name))
                    .map(|rest| rest.strip_prefix(' ').unwrap_or(rest))
                    .collect::<Vec<_>>()
                    .join("\n")
            };
            let id = value("id:").parse().expect("a numeric event id");
            let data = serde_json::from_str(&value("data:")).expect("JSON data");
            (id, value("event:"), data)
        })
        .collect()
}

/// `GET /v1/maps/{map_id}/events` with `query` and an optional `Last-Event-ID`; asserts 200.
pub(crate) async fn events(
    server: &Server,
    map_id: &str,
    query: &str,
    last: Option<i64>,
) -> Vec<(i64, String, Value)> {
    let mut request = server
        .client
        .get(server.url(&format!("/v1/maps/{map_id}/events{query}")));
    if let Some(last) = last {
        request = request.header("Last-Event-ID", last.to_string());
    }
    let reply = server.send(Some(EVENTS), request).await;
    assert_eq!(reply.status, 200, "{}", reply.text);
    assert_eq!(reply.content_type(), "text/event-stream");
    sse_events(&reply.text)
}

/// `POST /v1/reservations/{id}/progress`.
pub(crate) async fn progress(server: &Server, id: &str, body: &Value) -> Reply {
    let request = server
        .client
        .post(server.url(&format!("/v1/reservations/{id}/progress")))
        .json(body);
    server.send(Some(PROGRESS), request).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
pub(crate) async fn a_late_robot_puts_the_later_reservation_at_risk_and_the_stream_tells_it_in_order() {
    let clock = Arc::new(ManualClock::at_system_time());
    let server =
        Server::start_with_clock(config(|config| config.event_stream_seconds = 3), clock.clone()).await;
    let map_id = register(&server, &empty_room(20.0), None).await;
    let late = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body(
                "alpha",
                robot("R1", [2.0, 10.0], [18.0, 10.0], 0.2),
                json!({"hold_at_goal": 0.0}),
            ),
            None,
            None,
        )
        .await,
    );
    // Parks on R1's route for ten minutes, after R1 has passed.
    let parked = created(
        &reserve(
            &server,
            &map_id,
            &reservation_body(
                "beta",
                robot("R2", [10.0, 2.0], [10.0, 10.0], 0.2),
                json!({"hold_at_goal": 600.0}),
            ),
            None,
            None,
        )
        .await,
    );
    assert_separated(&[&late, &parked]);

    // On time: nothing changes.
    let depart = nanos(&late["depart_at"]);
    clock.set(i64::try_from((depart + 4_000_000_000) / 1000).expect("micros"));
    let on_time = progress(
        &server,
        field(&late, "id"),
        &json!({"at": rfc3339(depart + 4_000_000_000), "position": [6.1, 10.0], "state": "moving"}),
    )
    .await;
    assert_eq!(on_time.status, 200, "{}", on_time.text);
    assert_eq!(on_time.json["outcome"], "on_time");
    assert_eq!(on_time.json["reservation"], late);

    // Ten seconds late, still at its start: shifted, and now through R2's parking place.
    clock.set(i64::try_from((depart + 10_000_000_000) / 1000).expect("micros"));
    let report = json!({"at": rfc3339(depart + 10_000_000_000), "position": [2.0, 10.0], "state": "waiting"});
    let shifted = progress(&server, field(&late, "id"), &report).await;
    assert_eq!(shifted.status, 200, "{}", shifted.text);
    assert_eq!(shifted.json["outcome"], "shifted");
    assert!((shifted.json["delay"].as_f64().unwrap() - 10.0).abs() < 1e-6);
    assert_eq!(
        shifted.json["conflicts"],
        json!([{"id": parked["id"], "fleet": "beta", "robot": "R2"}])
    );
    let now_late = &shifted.json["reservation"];
    assert_eq!(now_late["progress"]["state"], "waiting");
    assert_eq!(now_late["progress"]["conflicts"], json!([parked["id"]]));
    let read_back = get_reservation(&server, field(&late, "id"), None).await;
    assert_eq!(
        &read_back.json, now_late,
        "the report is kept in the stored reservation"
    );
    let at_risk = get_reservation(&server, field(&parked, "id"), None).await.json;
    assert_eq!(at_risk["at_risk"]["by"], late["id"]);
    // Off its route: refused, naming the field.
    let off = progress(
        &server,
        field(&late, "id"),
        &json!({"at": rfc3339(depart + 10_000_000_000), "position": [2.0, 12.0], "state": "moving"}),
    )
    .await;
    assert_eq!(
        off.assert_problem(422, "/problems/validation")["pointer"],
        "/position"
    );

    let everything = events(&server, &map_id, "?follow=false", None).await;
    let told: Vec<(i64, &str, &str)> = everything
        .iter()
        .map(|(id, kind, data)| (*id, kind.as_str(), data["reservation"]["id"].as_str().unwrap()))
        .collect();
    let (late_id, parked_id) = (field(&late, "id"), field(&parked, "id"));
    assert_eq!(
        told,
        vec![
            (1, "granted", late_id),
            (2, "granted", parked_id),
            (3, "progress", late_id),
            (4, "at_risk", parked_id),
        ]
    );
    assert_eq!(everything[0].2["reservation"], late);
    assert_eq!(&everything[2].2["reservation"], now_late);
    assert_eq!(everything[3].2["reservation"], at_risk);
    for (id, kind, data) in &everything {
        assert_eq!(
            (data["sequence"].as_i64(), data["kind"].as_str()),
            (Some(*id), Some(kind.as_str()))
        );
    }

    // A reconnect resumes after the last event received, with the same events.
    assert_eq!(
        events(&server, &map_id, "?follow=false", Some(2)).await,
        everything[2..].to_vec()
    );
    assert_eq!(
        events(&server, &map_id, "?follow=false&after=3", None).await,
        everything[3..].to_vec()
    );
    // A following stream sends the next change as it is committed.
    let following = {
        let server = &server;
        let map_id = map_id.clone();
        async move { events(server, &map_id, "", Some(4)).await }
    };
    let cancelling = async {
        tokio::time::sleep(Duration::from_millis(300)).await;
        assert_eq!(cancel(&server, parked_id, None).await.status, 200);
    };
    let (followed, ()) = tokio::join!(following, cancelling);
    let followed: Vec<(i64, &str)> = followed
        .iter()
        .map(|(id, kind, _)| (*id, kind.as_str()))
        .collect();
    assert_eq!(followed, vec![(5, "released")]);
}
