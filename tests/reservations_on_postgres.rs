//! The reservation suite (`tests/reservation_suite/`) on PostgreSQL, and several replicas on one
//! shared schedule: servers in this process, each with its own store (connection pool), locks and
//! caches, on one database of a throwaway PostgreSQL server (`tests/postgres_support/`). The
//! replicas share nothing but the database, as separate processes would.

#[allow(dead_code)] // shared with tests/api.rs, which uses all of it
mod api_support;
mod common;
mod postgres_support;
#[allow(dead_code)] // the suite's helpers, partly used by the replica tests below
mod reservation_suite;

use std::collections::BTreeSet;
use std::sync::Arc;

use api_support::Server;
use fleetplan::api::ServeConfig;
use fleetplan::store::PostgresStore;
use reservation_suite::{
    assert_separated, cancel, created, empty_room, events, field, ids, list, paper_workspace, register,
    reservation_body, reserve, robot,
};
use serde_json::{json, Value};

/// The configuration of the suite's servers: [`api_support::config`] on a new PostgreSQL
/// database each (SQLite in memory when the PostgreSQL tests are skipped).
fn backend_config(change: impl FnOnce(&mut ServeConfig)) -> ServeConfig {
    let mut config = api_support::config(change);
    if let Some(url) = postgres_support::database() {
        config.db = url;
    }
    config
}

/// Two servers (replicas) on one new database, or `None` when the PostgreSQL tests are skipped.
async fn two_replicas(change: impl Fn(&mut ServeConfig)) -> Option<(Arc<Server>, Arc<Server>, String)> {
    let url = postgres_support::database()?;
    let on_url = |config: &mut ServeConfig| {
        change(config);
        config.db = url.clone();
    };
    let first = Server::start(api_support::config(on_url)).await;
    let second = Server::start(api_support::config(on_url)).await;
    Some((Arc::new(first), Arc::new(second), url))
}

/// Runs `query` (one number) on the database `url`, off the async workers.
async fn count(url: &str, query: &'static str) -> i64 {
    let url = url.to_owned();
    tokio::task::spawn_blocking(move || {
        let mut client = postgres::Client::connect(&url, postgres::NoTls).expect("connects");
        client.query_one(query, &[]).expect("the query runs").get(0)
    })
    .await
    .expect("the query task")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_replicas_and_thirty_two_clients_grant_only_separated_reservations() {
    let Some((first, second, url)) = two_replicas(|config| {
        config.planning_queue = 256;
        config.default_deadline_ms = 60_000;
    })
    .await
    else {
        return;
    };
    let map_id = register(&first, &empty_room(32.0), None).await;
    // Starts on a circle of 11 m around the room's centre, goals across it on one of 14 m: every
    // route passes near the centre at about the same time, so replicas that did not serialise
    // the map would grant crossing pairs (requests alternate between the two).
    let on_circle = |angle: f64, radius: f64| [16.0 + radius * angle.cos(), 16.0 + radius * angle.sin()];
    let step = std::f64::consts::TAU / 32.0;
    let mut tasks = tokio::task::JoinSet::new();
    for index in 0..32 {
        let server = if index % 2 == 0 {
            first.clone()
        } else {
            second.clone()
        };
        let map_id = map_id.clone();
        let angle = step * index as f64;
        let body = reservation_body(
            "alpha",
            robot(
                &format!("bot-{index}"),
                on_circle(angle, 11.0),
                on_circle(angle + std::f64::consts::PI + step / 2.0, 14.0),
                0.2,
            ),
            json!({}),
        );
        tasks.spawn(async move { reserve(&server, &map_id, &body, None, None).await });
    }
    let mut granted = Vec::new();
    let mut refused = 0;
    while let Some(reply) = tasks.join_next().await {
        let reply = reply.expect("a request task does not panic");
        match reply.status {
            201 => granted.push(created(&reply)),
            409 => refused += 1,
            other => panic!("unexpected {other}: {}", reply.text),
        }
    }
    assert!(granted.len() >= 24, "{} of 32 refused", refused);
    let granted_ids: BTreeSet<String> = granted.iter().map(|body| field(body, "id").to_owned()).collect();
    assert_eq!(
        count(&url, "SELECT COUNT(*) FROM reservations").await,
        granted.len() as i64,
        "one stored row per 201"
    );
    for server in [&first, &second] {
        let listed = list(server, &map_id, &[], None).await;
        assert_eq!(
            ids(&listed),
            granted_ids,
            "every replica lists every granted reservation"
        );
        for reservation in &listed {
            let answered = granted
                .iter()
                .find(|body| body["id"] == reservation["id"])
                .expect("granted");
            assert_eq!(reservation, answered, "listed as granted");
        }
    }
    assert_separated(&granted.iter().collect::<Vec<_>>());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_idempotent_retry_sent_to_the_other_replica_gets_the_first_answer() {
    let Some((first, second, url)) = two_replicas(|_| {}).await else {
        return;
    };
    // Registered on one replica, known on the other.
    let map_id = register(&first, &paper_workspace(), None).await;
    let body = reservation_body("alpha", robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2), json!({}));
    let answer = reserve(&first, &map_id, &body, None, Some("key-1")).await;
    let answered = created(&answer);
    let retry = reserve(&second, &map_id, &body, None, Some("key-1")).await;
    assert_eq!(retry.status, 201, "{}", retry.text);
    assert_eq!(retry.text, answer.text, "byte for byte the first answer");
    assert_eq!(retry.header("location"), answer.header("location"));
    assert_eq!(count(&url, "SELECT COUNT(*) FROM reservations").await, 1);

    let mut other: Value = body.clone();
    other["robot"]["goal"] = json!([9.4, 0.6]);
    reserve(&second, &map_id, &other, None, Some("key-1"))
        .await
        .assert_problem(422, "/problems/idempotency-key-reused");

    // Without a key the other replica replaces the reservation the first granted.
    let replacing = created(&reserve(&second, &map_id, &body, None, None).await);
    assert_eq!(replacing["replaced"], answered["id"]);
    let listed = list(&first, &map_id, &[], None).await;
    assert_eq!(listed, vec![replacing], "the first replica sees the replacement");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_replicas_changes_reach_every_stream_in_commit_order() {
    let Some((first, second, _url)) = two_replicas(|_| {}).await else {
        return;
    };
    let map_id = register(&first, &empty_room(20.0), None).await;
    let mut granted = Vec::new();
    // Alternating replicas; each change is numbered in the order it committed.
    for (index, server) in [&first, &second, &first, &second].into_iter().enumerate() {
        let y = 2.0 + 4.0 * index as f64;
        let body = reservation_body(
            "alpha",
            robot(&format!("R{index}"), [2.0, y], [18.0, y], 0.2),
            json!({}),
        );
        granted.push(created(&reserve(server, &map_id, &body, None, None).await));
    }
    let cancelled = cancel(&first, field(&granted[1], "id"), None).await;
    assert_eq!(cancelled.status, 200, "{}", cancelled.text);
    let expected: Vec<(i64, String, String)> = granted
        .iter()
        .enumerate()
        .map(|(index, reservation)| {
            (
                index as i64 + 1,
                "granted".to_owned(),
                field(reservation, "id").to_owned(),
            )
        })
        .chain([(5, "released".to_owned(), field(&granted[1], "id").to_owned())])
        .collect();
    for server in [&first, &second] {
        let told: Vec<(i64, String, String)> = events(server, &map_id, "?follow=false", None)
            .await
            .into_iter()
            .map(|(id, kind, data)| (id, kind, data["reservation"]["id"].as_str().unwrap().to_owned()))
            .collect();
        assert_eq!(told, expected);
    }
    let resumed = events(&second, &map_id, "?follow=false", Some(3)).await;
    assert_eq!(resumed.iter().map(|(id, ..)| *id).collect::<Vec<_>>(), vec![4, 5]);
    assert_eq!(resumed[1].2["reservation"], cancelled.json);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancel_on_one_replica_frees_the_space_for_the_other() {
    let Some((first, second, _url)) = two_replicas(|_| {}).await else {
        return;
    };
    let map_id = register(&second, &paper_workspace(), None).await;
    // R1 parks for an hour on the goal R2 wants.
    let parked = reservation_body(
        "alpha",
        robot("R1", [0.4, 0.4], [9.5, 8.5], 0.2),
        json!({ "hold_at_goal": 3600.0 }),
    );
    let r1 = created(&reserve(&first, &map_id, &parked, None, None).await);
    let wanting = reservation_body(
        "beta",
        robot("R2", [0.4, 8.5], [9.5, 8.5], 0.2),
        json!({ "horizon": 60.0 }),
    );
    reserve(&second, &map_id, &wanting, None, None)
        .await
        .assert_problem(409, "/problems/reservation-conflict");
    let cancelled = first
        .send(
            Some("/v1/reservations/{reservation_id}"),
            first
                .client
                .delete(first.url(&format!("/v1/reservations/{}", field(&r1, "id")))),
        )
        .await;
    assert_eq!(cancelled.status, 200, "{}", cancelled.text);
    created(&reserve(&second, &map_id, &wanting, None, None).await);
}

#[test]
fn replicas_starting_at_once_migrate_the_schema_once() {
    let Some(url) = postgres_support::database() else {
        return;
    };
    let barrier = std::sync::Barrier::new(4);
    std::thread::scope(|scope| {
        let opened: Vec<_> = (0..4)
            .map(|_| {
                scope.spawn(|| {
                    barrier.wait();
                    PostgresStore::open(&url)
                })
            })
            .collect();
        for store in opened {
            store
                .join()
                .expect("no panic")
                .expect("every replica opens the store");
        }
    });
    let mut client = postgres::Client::connect(&url, postgres::NoTls).expect("connects");
    let versions: Vec<i32> = client
        .query("SELECT version FROM fleetplan_schema ORDER BY version", &[])
        .expect("the versions")
        .iter()
        .map(|row| row.get(0))
        .collect();
    assert_eq!(versions, vec![1, 2, 3], "each migration applied once");
    let tables: i64 = client
        .query_one(
            "SELECT COUNT(*) FROM information_schema.tables
             WHERE table_schema = 'public'
               AND table_name IN ('maps', 'reservations', 'idempotency', 'schedule_versions',
                                  'event_sequences', 'events')",
            &[],
        )
        .expect("the tables")
        .get(0);
    assert_eq!(tables, 6);
}

#[test]
fn an_unreachable_database_is_refused_at_start_up_naming_it() {
    // A port nobody listens on (bound, then released).
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("postgres://fleet:hunter2@127.0.0.1:{port}/fleetplan?connect_timeout=2");
    let error = PostgresStore::open(&url).expect_err("nothing listens there");
    let message = error.to_string();
    assert!(message.contains(&format!("127.0.0.1:{port}")), "{message}");
    assert!(!message.contains("hunter2"), "no password in messages: {message}");
}

#[test]
fn a_map_leased_by_one_replica_waits_for_it_and_others_do_not() {
    use fleetplan::store::{ReservationStore, StoreError};
    use std::time::{Duration, Instant};
    let Some(url) = postgres_support::database() else {
        return;
    };
    let (first, second) = (
        PostgresStore::open(&url).expect("opens"),
        PostgresStore::open(&url).expect("opens"),
    );
    let soon = || Some(Instant::now() + Duration::from_millis(200));
    let held = first.lease_map("map-a", None).expect("a free map is leased");
    let waited = Instant::now();
    let busy = second.lease_map("map-a", soon());
    assert!(
        matches!(busy, Err(StoreError::MapBusy(ref map)) if map == "map-a"),
        "{busy:?}"
    );
    assert!(
        waited.elapsed() >= Duration::from_millis(150),
        "it waited for its limit"
    );
    let other = second.lease_map("map-b", soon()).expect("another map is free");
    drop(held);
    let again = second
        .lease_map("map-a", soon())
        .expect("free once the first lease ends");
    drop((other, again));
}
