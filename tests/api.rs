//! The HTTP service end to end: the real server on an ephemeral port of 127.0.0.1, a real HTTP
//! client. Every response is checked against the committed OpenAPI document
//! (`api_support::Server::send`).

mod api_support;

use std::time::{Duration, Instant};

use api_support::{committed_openapi, config, plan_body, Server};
use fleetplan::planner::RequestSpaces;
use fleetplan::sample_maps::{paper_scenario, warehouse_scenario};
use serde_json::{json, Value};

const PLAN: &str = "/v1/plan";
const COMPARE: &str = "/v1/compare";
const MAPS: &str = "/v1/maps";
const MAP: &str = "/v1/maps/{map_id}";
const GRAPH: &str = "/v1/maps/{map_id}/graph";

fn paper_workspace() -> Value {
    serde_json::to_value(paper_scenario().workspace).unwrap()
}

fn paper_robots() -> Value {
    serde_json::to_value(paper_scenario().robots).unwrap()
}

/// A request heavy enough to keep a planning worker busy for a while: the 500-rack warehouse
/// with `robots` robots.
fn heavy_request(robots: usize, deadline_ms: u64) -> Value {
    plan_body(
        &warehouse_scenario(25, 20, robots),
        json!({ "deadline_ms": deadline_ms }),
    )
}

/// Waits (bounded) until the server has built a graph: the planning request sent before is then
/// running on a worker.
async fn wait_until_planning(server: &Server) {
    let started = Instant::now();
    while server.state.graphs.misses() == 0 {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the slow request never started planning"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn maps_plans_comparisons_and_graphs() {
    let server = Server::start(config(|_| {})).await;

    let registered = server.post_json(MAPS, MAPS, &paper_workspace()).await;
    assert_eq!(registered.status, 201, "{}", registered.text);
    let map_id = registered.json["map_id"].as_str().unwrap().to_owned();
    assert_eq!(
        registered.header("location"),
        Some(format!("/v1/maps/{map_id}").as_str())
    );
    assert_eq!(registered.json["obstacles"], 13);
    let again = server.post_json(MAPS, MAPS, &paper_workspace()).await;
    assert_eq!(again.status, 200, "registering the same map again is not new");
    assert_eq!(again.json["map_id"], map_id.as_str());

    let map = server.get(MAP, &format!("/v1/maps/{map_id}")).await;
    assert_eq!(map.status, 200);
    assert_eq!(map.json["map_id"], map_id.as_str());
    assert_eq!(map.json["workspace"], paper_workspace());

    let inline = server
        .post_json(PLAN, PLAN, &plan_body(&paper_scenario(), json!({})))
        .await;
    assert_eq!(inline.status, 200, "{}", inline.text);
    assert_eq!(
        inline.json["map_hash"],
        map_id.as_str(),
        "the map hash is the map id"
    );
    assert_eq!(inline.json["cache"], "miss");
    assert_eq!(inline.json["robots"].as_array().unwrap().len(), 5);
    assert_eq!(inline.json["algorithm"], "oca", "the paper scenario's algorithm");

    let paper = paper_scenario();
    let by_id = json!({
        "map_id": map_id,
        "robots": paper_robots(),
        "algorithm": paper.algorithm,
        "parameters": paper.parameters,
    });
    let planned = server.post_json(PLAN, PLAN, &by_id).await;
    assert_eq!(planned.status, 200, "{}", planned.text);
    assert_eq!(
        planned.json["cache"], "hit",
        "the graphs of the inline request are reused"
    );
    assert_eq!(planned.json["map_hash"], map_id.as_str());
    assert_eq!(
        planned.json["robots"], inline.json["robots"],
        "same map, same robots, same plan"
    );

    let compared = server.post_json(COMPARE, COMPARE, &by_id).await;
    assert_eq!(compared.status, 200, "{}", compared.text);
    assert_eq!(compared.json["map_hash"], map_id.as_str());

    let graph_path = format!("/v1/maps/{map_id}/graph?radius=0.2&safety_distance=0.2");
    let graph = server.get(GRAPH, &graph_path).await;
    assert_eq!(graph.status, 200, "{}", graph.text);
    assert_eq!(
        graph.json["cache"], "hit",
        "OCA planned on this inflation (0.4 m) already"
    );
    assert_eq!(graph.json["arc_segments"], 32);
    assert!(graph.json["vertices"].as_array().unwrap().len() > 13 * 3);
    let edges = graph.json["edges"].as_array().unwrap();
    assert!(!edges.is_empty());
    let vertex_count = graph.json["vertices"].as_array().unwrap().len() as u64;
    assert!(edges
        .iter()
        .flat_map(|edge| edge.as_array().unwrap())
        .all(|index| index.as_u64().unwrap() < vertex_count));
    let wider = server
        .get(
            GRAPH,
            &format!("/v1/maps/{map_id}/graph?radius=0.3&safety_distance=0.1&arc_segments=16"),
        )
        .await;
    assert_eq!(wider.status, 200, "{}", wider.text);
    assert_eq!(wider.json["cache"], "miss");
    assert!((wider.json["inflation"].as_f64().unwrap() - 0.4).abs() < 1e-12);

    let bad_radius = server
        .get(GRAPH, &format!("/v1/maps/{map_id}/graph?radius=-1"))
        .await;
    let problem = bad_radius.assert_problem(422, "/problems/validation");
    assert_eq!(problem["parameter"], "radius");
    assert!(problem.get("pointer").is_none(), "{problem}");
    for (query, parameter) in [
        ("radius=wide", "radius"),
        ("radius=abc", "radius"),
        ("radius=0.1&radius=0.2", "radius"),
        ("arc_segments=1.5", "arc_segments"),
    ] {
        let bad_query = server
            .get(GRAPH, &format!("/v1/maps/{map_id}/graph?{query}"))
            .await;
        let problem = bad_query.assert_problem(400, "/problems/malformed-request");
        assert_eq!(problem["parameter"], parameter, "{query}: {problem}");
        assert!(
            problem.get("pointer").is_none() && problem.get("field").is_none(),
            "{query}: {problem}"
        );
        assert!(
            problem["detail"].as_str().unwrap().starts_with(parameter),
            "{query}: {problem}"
        );
        assert!(!problem["title"].as_str().unwrap().contains("body"), "{problem}");
    }
    let unknown_graph = server.get(GRAPH, "/v1/maps/0000/graph").await;
    unknown_graph.assert_problem(404, "/problems/unknown-map");
    let unknown = server.get(MAP, "/v1/maps/0000").await;
    unknown.assert_problem(404, "/problems/unknown-map");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_metrics_and_documentation() {
    let server = Server::start(config(|_| {})).await;
    let health = server.get("/healthz", "/healthz").await;
    assert_eq!((health.status, &health.json), (200, &json!({ "status": "ok" })));
    let ready = server.get("/readyz", "/readyz").await;
    assert_eq!((ready.status, &ready.json), (200, &json!({ "status": "ok" })));

    let planned = server
        .post_json(PLAN, PLAN, &plan_body(&paper_scenario(), json!({})))
        .await;
    assert_eq!(planned.status, 200);
    let metrics = server.get("/metrics", "/metrics").await;
    assert_eq!(metrics.status, 200);
    assert!(metrics.content_type().starts_with("text/plain"));
    for name in [
        "fleetplan_http_requests_total",
        "fleetplan_http_request_duration_seconds",
        "fleetplan_planning_duration_seconds",
        "fleetplan_graph_cache_hits_total",
        "fleetplan_graph_cache_misses_total",
        "fleetplan_graph_cache_entries",
        "fleetplan_graph_cache_weight_bytes",
    ] {
        assert!(
            metrics.text.contains(name),
            "/metrics lacks {name}:\n{}",
            metrics.text
        );
    }
    assert!(
        metrics
            .text
            .contains(r#"fleetplan_http_requests_total{route="/v1/plan",method="POST",status="200"} 1"#),
        "the plan request is counted:\n{}",
        metrics.text
    );
    let sample = |name: &str| -> f64 {
        let line = metrics
            .text
            .lines()
            .find(|line| line.starts_with(&format!("{name} ")));
        line.and_then(|line| line.split(' ').nth(1))
            .and_then(|value| value.parse().ok())
            .unwrap_or_else(|| panic!("no sample {name}"))
    };
    let misses = server.state.graphs.misses();
    assert!(misses > 0);
    assert_eq!(sample("fleetplan_graph_cache_misses_total"), misses as f64);
    assert_eq!(
        sample("fleetplan_graph_cache_hits_total"),
        server.state.graphs.hits() as f64
    );
    assert!(sample("fleetplan_graph_cache_entries") >= 1.0);
    assert!(sample("fleetplan_graph_cache_weight_bytes") > 0.0);

    let openapi = server
        .send(None, server.client.get(server.url("/openapi.json")))
        .await;
    assert_eq!(openapi.status, 200);
    assert_eq!(openapi.content_type(), "application/json");
    let committed: Value = serde_json::from_str(committed_openapi()).unwrap();
    assert_eq!(
        openapi.json, committed,
        "/openapi.json serves the committed document"
    );

    let docs = server.send(None, server.client.get(server.url("/docs"))).await;
    assert_eq!(docs.status, 200);
    assert!(docs.content_type().starts_with("text/html"));
    for asset in ["/docs/swagger-ui-bundle.js", "/docs/swagger-ui.css"] {
        assert!(docs.text.contains(asset), "/docs refers to {asset}");
        let served = server.send(None, server.client.get(server.url(asset))).await;
        assert_eq!(served.status, 200, "{asset}");
        assert!(served.text.len() > 10_000, "{asset} is the vendored asset");
        let expected = if asset.ends_with(".js") {
            "text/javascript"
        } else {
            "text/css"
        };
        assert_eq!(served.content_type(), expected);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_answered_with_problem_documents() {
    let server = Server::start(config(|_| {})).await;
    let post_text = |body: &'static str| {
        server
            .client
            .post(server.url(PLAN))
            .header("content-type", "application/json")
            .body(body)
    };

    let truncated = server
        .send(Some(PLAN), post_text(r#"{"robots": [{"id": "R1", "#))
        .await;
    let problem = truncated.assert_problem(400, "/problems/malformed-request");
    assert!(
        problem["pointer"].is_string(),
        "malformed JSON has a pointer: {problem}"
    );
    assert!(
        problem["pointer"].as_str().unwrap().starts_with("/robots/0"),
        "{problem}"
    );

    let mut wrong_type = plan_body(&paper_scenario(), json!({}));
    wrong_type["robots"][0]["speed"] = json!("fast");
    let problem = server.post_json(PLAN, PLAN, &wrong_type).await;
    let problem = problem.assert_problem(400, "/problems/malformed-request");
    assert_eq!(problem["pointer"], "/robots/0/speed");
    assert_eq!(problem["field"], "robots[0].speed");

    let unknown_field = plan_body(&paper_scenario(), json!({ "colour": "red" }));
    let problem = server.post_json(PLAN, PLAN, &unknown_field).await;
    let problem = problem.assert_problem(400, "/problems/malformed-request");
    assert!(
        problem["detail"].as_str().unwrap().contains("colour"),
        "{problem}"
    );

    let body = plan_body(&paper_scenario(), json!({})).to_string();
    let untyped = server
        .send(
            Some(PLAN),
            server.client.post(server.url(PLAN)).body(body.clone()),
        )
        .await;
    untyped.assert_problem(415, "/problems/unsupported-media-type");
    let text = server
        .send(
            Some(PLAN),
            server
                .client
                .post(server.url(PLAN))
                .header("content-type", "text/plain")
                .body(body),
        )
        .await;
    text.assert_problem(415, "/problems/unsupported-media-type");
    for path in [COMPARE, MAPS] {
        let untyped = server
            .send(Some(path), server.client.post(server.url(path)).body("{}"))
            .await;
        untyped.assert_problem(415, "/problems/unsupported-media-type");
    }

    let mut invalid = plan_body(&paper_scenario(), json!({}));
    invalid["robots"][0]["speed"] = json!(-1.0);
    let problem = server.post_json(PLAN, PLAN, &invalid).await;
    let problem = problem.assert_problem(422, "/problems/validation");
    assert_eq!(problem["pointer"], "/robots/0/speed");
    assert_eq!(problem["field"], "robots[0].speed");
    let problem = server.post_json(COMPARE, COMPARE, &invalid).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/robots/0/speed"
    );

    let mut bad_map = paper_workspace();
    bad_map["obstacles"][2]["vertices"] = json!([[0, 0], [1, 1], [1, 0], [0, 1]]);
    let problem = server.post_json(MAPS, MAPS, &bad_map).await;
    let problem = problem.assert_problem(422, "/problems/validation");
    assert!(
        problem["pointer"].as_str().unwrap().starts_with("/obstacles/2"),
        "{problem}"
    );

    let unknown_map = json!({ "map_id": "no-such-map", "robots": paper_robots() });
    let problem = server.post_json(PLAN, PLAN, &unknown_map).await;
    let problem = problem.assert_problem(404, "/problems/unknown-map");
    assert!(problem["detail"].as_str().unwrap().contains("no-such-map"));
    server
        .post_json(COMPARE, COMPARE, &unknown_map)
        .await
        .assert_problem(404, "/problems/unknown-map");

    let both = plan_body(&paper_scenario(), json!({ "map_id": "whatever" }));
    let problem = server.post_json(PLAN, PLAN, &both).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/map_id"
    );
    let neither = json!({ "robots": paper_robots() });
    let problem = server.post_json(PLAN, PLAN, &neither).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/workspace"
    );

    let nowhere = server
        .send(None, server.client.get(server.url("/v2/nowhere")))
        .await;
    nowhere.assert_problem(404, "/problems/not-found");
    let wrong_method = server
        .send(None, server.client.delete(server.url("/healthz")))
        .await;
    wrong_method.assert_problem(405, "/problems/method-not-allowed");
    let get_plan = server.send(None, server.client.get(server.url(PLAN))).await;
    get_plan.assert_problem(405, "/problems/method-not-allowed");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_limits_are_enforced() {
    let server = Server::start(config(|config| {
        config.body_limit_bytes = 2_000;
        config.max_robots = 2;
        config.max_vertices = 12;
    }))
    .await;
    let oversized = plan_body(&warehouse_scenario(8, 8, 3), json!({}));
    assert!(oversized["workspace"].to_string().len() > 2_000);
    let problem = server.post_json(PLAN, PLAN, &oversized).await;
    let problem = problem.assert_problem(413, "/problems/body-too-large");
    assert!(
        problem["detail"].as_str().unwrap().contains("2000 bytes"),
        "{problem}"
    );
    let problem = server.post_json(COMPARE, COMPARE, &oversized).await;
    problem.assert_problem(413, "/problems/body-too-large");
    let problem = server.post_json(MAPS, MAPS, &oversized["workspace"]).await;
    problem.assert_problem(413, "/problems/body-too-large");

    let mut small_map = paper_scenario();
    std::sync::Arc::make_mut(&mut small_map.workspace)
        .obstacles
        .truncate(2);
    let too_many_robots = plan_body(&small_map, json!({}));
    assert!(too_many_robots.to_string().len() < 2_000);
    let problem = server.post_json(PLAN, PLAN, &too_many_robots).await;
    let problem = problem.assert_problem(422, "/problems/limit-exceeded");
    assert_eq!(problem["pointer"], "/robots");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("FLEETPLAN_MAX_ROBOTS"),
        "{problem}"
    );

    let mut many_vertices = small_map.clone();
    many_vertices.robots.truncate(1);
    let ring: Vec<[f64; 2]> = (0..16)
        .map(|i| {
            let angle = f64::from(i) / 16.0 * std::f64::consts::TAU;
            [
                (50.0 + 10.0 * angle.cos()).round() / 10.0,
                (50.0 + 10.0 * angle.sin()).round() / 10.0,
            ]
        })
        .collect();
    std::sync::Arc::make_mut(&mut many_vertices.workspace).obstacles[1].vertices = ring
        .iter()
        .map(|&[x, y]| fleetplan::geometry::Point::new(x, y))
        .collect();
    let body = plan_body(&many_vertices, json!({}));
    assert!(body.to_string().len() < 2_000, "{}", body.to_string().len());
    let problem = server.post_json(PLAN, PLAN, &body).await;
    let problem = problem.assert_problem(422, "/problems/limit-exceeded");
    assert_eq!(problem["pointer"], "/workspace/obstacles");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("FLEETPLAN_MAX_VERTICES"),
        "{problem}"
    );
    let registered = server
        .post_json(
            MAPS,
            MAPS,
            &serde_json::to_value(&many_vertices.workspace).unwrap(),
        )
        .await;
    assert_eq!(
        registered.assert_problem(422, "/problems/limit-exceeded")["pointer"],
        "/obstacles"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_passed_deadline_is_answered_504_promptly() {
    let server = Server::start(config(|_| {})).await;
    let started = Instant::now();
    let reply = server.post_json(PLAN, PLAN, &heavy_request(40, 1)).await;
    let elapsed = started.elapsed();
    let problem = reply.assert_problem(504, "/problems/deadline-exceeded");
    assert!(problem["detail"].as_str().unwrap().contains("1 ms"), "{problem}");
    assert!(elapsed < Duration::from_secs(5), "the 504 took {elapsed:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_deadline_stops_a_cold_graph_build_and_the_given_up_build_is_not_cached() {
    let server = Server::start(config(|_| {})).await;
    let started = Instant::now();
    let reply = server.post_json(PLAN, PLAN, &heavy_request(5, 1)).await;
    let elapsed = started.elapsed();
    let problem = reply.assert_problem(504, "/problems/deadline-exceeded");
    assert!(problem["detail"].as_str().unwrap().contains("1 ms"), "{problem}");
    assert!(elapsed < Duration::from_secs(5), "the 504 took {elapsed:?}");
    let (entries, _) = server.state.graphs.usage();
    assert_eq!(entries, 0, "a given-up build is not cached");

    let started = Instant::now();
    let reply = server
        .post_json(PLAN, PLAN, &plan_body(&warehouse_scenario(25, 20, 5), json!({})))
        .await;
    assert_eq!(reply.status, 200, "{}", reply.text);
    assert_eq!(reply.json["cache"], "miss", "built again");
    eprintln!(
        "504 after {elapsed:?}; the full build and plan took {:?} (graph_build {} ms)",
        started.elapsed(),
        reply.json["timings_ms"]["graph_build"]
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_same_map_written_differently_hits_the_cache() {
    let server = Server::start(config(|_| {})).await;
    let first = server
        .post_json(PLAN, PLAN, &plan_body(&paper_scenario(), json!({})))
        .await;
    assert_eq!(first.status, 200, "{}", first.text);
    assert_eq!(first.json["cache"], "miss");

    // Obstacles reversed, each polygon's vertices rotated by one and reversed, keys reordered.
    let workspace = paper_scenario().workspace;
    let obstacles: Vec<Value> = workspace
        .obstacles
        .iter()
        .rev()
        .map(|obstacle| {
            let mut vertices: Vec<[f64; 2]> = obstacle.vertices.iter().map(|p| [p.x, p.y]).collect();
            vertices.rotate_left(1);
            vertices.reverse();
            json!({ "vertices": vertices, "id": obstacle.id })
        })
        .collect();
    let bounds = workspace.bounds;
    let text = format!(
        r#"{{"robots": {}, "workspace": {{"obstacles": {}, "bounds": {{"max": [{:?}, {:?}], "min": [{:?}, {:?}]}}}}}}"#,
        paper_robots(),
        Value::from(obstacles),
        bounds.max.x,
        bounds.max.y,
        bounds.min.x,
        bounds.min.y
    );
    assert_ne!(
        serde_json::from_str::<Value>(&text).unwrap()["workspace"],
        paper_workspace(),
        "the map really is written differently"
    );
    let request = server
        .client
        .post(server.url(PLAN))
        .header("content-type", "application/json")
        .body(text);
    let second = server.send(Some(PLAN), request).await;
    assert_eq!(second.status, 200, "{}", second.text);
    assert_eq!(second.json["map_hash"], first.json["map_hash"]);
    assert_eq!(second.json["cache"], "hit");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_saturated_planner_answers_503_with_retry_after() {
    let server = Server::start(config(|config| {
        config.planning_workers = 1;
        config.planning_queue = 0;
    }))
    .await;
    let slow = {
        let request = server
            .client
            .post(server.url(PLAN))
            .json(&heavy_request(40, 3_000));
        tokio::spawn(request.send())
    };
    wait_until_planning(&server).await;
    let refused = server
        .post_json(PLAN, PLAN, &plan_body(&paper_scenario(), json!({})))
        .await;
    refused.assert_problem(503, "/problems/saturated");
    let retry_after: u64 = refused
        .header("retry-after")
        .expect("Retry-After")
        .parse()
        .unwrap();
    assert!(retry_after >= 1);
    let compare = server
        .post_json(COMPARE, COMPARE, &plan_body(&paper_scenario(), json!({})))
        .await;
    compare.assert_problem(503, "/problems/saturated");
    assert!(compare.header("retry-after").is_some());

    let metrics = server.get("/metrics", "/metrics").await;
    assert!(
        metrics.text.contains("fleetplan_planning_rejected_total 2"),
        "both refusals are counted:\n{}",
        metrics.text
    );

    let slow = slow.await.unwrap().unwrap();
    assert!(
        [200, 504].contains(&slow.status().as_u16()),
        "the slow request ends normally: {}",
        slow.status()
    );
    let after = server
        .post_json(PLAN, PLAN, &plan_body(&paper_scenario(), json!({})))
        .await;
    assert_eq!(after.status, 200, "a free worker plans again: {}", after.text);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn graceful_shutdown_finishes_in_flight_requests() {
    let mut server = Server::start(config(|_| {})).await;
    let slow = {
        let request = server
            .client
            .post(server.url(PLAN))
            .json(&heavy_request(40, 60_000));
        tokio::spawn(request.send())
    };
    wait_until_planning(&server).await;
    assert!(!slow.is_finished());
    server.begin_shutdown();

    // Until the listener is closed a connection may still be accepted (or reset while it waits in
    // the backlog); then every new connection is refused.
    let started = Instant::now();
    loop {
        let attempt = tokio::net::TcpStream::connect(server.addr).await;
        if attempt
            .as_ref()
            .is_err_and(|error| error.kind() == std::io::ErrorKind::ConnectionRefused)
        {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "still accepting after shutdown: {attempt:?}"
        );
        drop(attempt);
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(server
        .state
        .shutting_down
        .load(std::sync::atomic::Ordering::Relaxed));

    let slow = slow
        .await
        .unwrap()
        .expect("the in-flight request gets its answer");
    assert_eq!(slow.status().as_u16(), 200);
    let body: Value = slow.json().await.unwrap();
    assert_eq!(body["robots"].as_array().unwrap().len(), 40);
    server.join(Duration::from_secs(20)).await.unwrap();
    assert!(tokio::net::TcpStream::connect(server.addr).await.is_err());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_drains_readiness_while_still_serving() {
    let drain = Duration::from_millis(2_000);
    let mut server = Server::start(config(|config| {
        config.shutdown_drain_ms = drain.as_millis() as u64;
    }))
    .await;
    assert_eq!(server.get("/readyz", "/readyz").await.status, 200);
    let began = Instant::now();
    server.begin_shutdown();

    loop {
        let ready = server.get("/readyz", "/readyz").await;
        if ready.status == 503 {
            assert_eq!(ready.json["status"], "shutting_down", "{}", ready.text);
            break;
        }
        assert!(
            began.elapsed() < drain,
            "/readyz still {} during the drain",
            ready.status
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let fresh = reqwest::Client::builder().no_proxy().build().unwrap();
    let health = fresh.get(server.url("/healthz")).send().await;
    assert_eq!(
        health.expect("new connections are accepted").status().as_u16(),
        200
    );
    let plan = server
        .post_json(PLAN, PLAN, &plan_body(&paper_scenario(), json!({})))
        .await;
    assert_eq!(plan.status, 200, "{}", plan.text);

    server.join(Duration::from_secs(20)).await.unwrap();
    assert!(began.elapsed() >= drain, "returned before the drain ended");
    assert!(tokio::net::TcpStream::connect(server.addr).await.is_err());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn request_ids_are_echoed_or_generated() {
    let server = Server::start(config(|_| {})).await;
    let supplied = server
        .send(
            Some("/healthz"),
            server
                .client
                .get(server.url("/healthz"))
                .header("x-request-id", "trace-42"),
        )
        .await;
    assert_eq!(supplied.header("x-request-id"), Some("trace-42"));
    let generated = server.get("/healthz", "/healthz").await;
    let first = generated
        .header("x-request-id")
        .expect("a generated request id")
        .to_owned();
    assert!(!first.is_empty());
    let other = server.get("/healthz", "/healthz").await;
    assert_ne!(
        other.header("x-request-id"),
        Some(first.as_str()),
        "ids are per request"
    );
    let problem = server
        .send(
            None,
            server
                .client
                .get(server.url("/nowhere"))
                .header("x-request-id", "p-1"),
        )
        .await;
    assert_eq!(
        problem.header("x-request-id"),
        Some("p-1"),
        "problem answers carry it too"
    );
}

#[test]
fn the_committed_openapi_document_is_current() {
    let generated = fleetplan::api::openapi_json();
    assert!(
        generated == committed_openapi(),
        "openapi/openapi.json differs from the document the code generates; regenerate it with \
         `cargo run -- openapi > openapi/openapi.json`"
    );
}

#[test]
fn every_operation_documents_the_internal_error_answer() {
    let document: Value = serde_json::from_str(committed_openapi()).unwrap();
    let mut operations = 0;
    for (path, item) in document["paths"].as_object().unwrap() {
        for (method, operation) in item.as_object().unwrap() {
            let internal = &operation["responses"]["500"]["content"]["application/problem+json"];
            assert_eq!(
                internal["schema"]["$ref"], "#/components/schemas/Problem",
                "{method} {path} does not document its 500 problem answer"
            );
            operations += 1;
        }
    }
    assert!(operations >= 13, "only {operations} operations documented");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn invented_methods_and_unknown_paths_do_not_grow_the_metrics() {
    let server = Server::start(config(|_| {})).await;
    for index in 0..20 {
        let method = reqwest::Method::from_bytes(format!("M{index:05}X").as_bytes()).unwrap();
        let reply = server
            .send(None, server.client.request(method, server.url(PLAN)))
            .await;
        assert!(reply.status >= 400, "{}", reply.status);
        server
            .send(None, server.client.get(server.url(&format!("/nowhere/{index}"))))
            .await;
    }
    let metrics = server.get("/metrics", "/metrics").await.text;
    let requests: Vec<&str> = metrics
        .lines()
        .filter(|line| line.starts_with("fleetplan_http_requests_total{"))
        .collect();
    assert!(
        requests.iter().all(|line| !line.contains("M0000")),
        "{requests:#?}"
    );
    assert!(
        requests.iter().any(|line| line.contains("method=\"other\"")),
        "{requests:#?}"
    );
    assert!(
        requests.iter().all(|line| !line.contains("/nowhere")),
        "{requests:#?}"
    );
    assert!(requests.len() <= 4, "{requests:#?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bodies_in_array_form_and_out_of_range_values_are_refused() {
    let server = Server::start(config(|_| {})).await;
    let post_text = |path: &str, body: &'static str| {
        server
            .client
            .post(server.url(path))
            .header("content-type", "application/json")
            .body(body)
    };
    let map = server
        .send(Some(MAPS), post_text(MAPS, "[[[0,0],[5,5]],[]]"))
        .await;
    let problem = map.assert_problem(400, "/problems/malformed-request");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("expected struct Workspace"),
        "{problem}"
    );
    let workspace = paper_workspace().to_string();
    let robots = paper_robots().to_string();
    let array_plan: &'static str = format!("[{workspace},null,{robots},\"mrpp\",{{}},2000]").leak();
    for path in [PLAN, COMPARE] {
        let plan = server.send(Some(path), post_text(path, array_plan)).await;
        plan.assert_problem(400, "/problems/malformed-request");
    }
    let mut nested = paper_workspace();
    nested["bounds"] = json!([[0, 0], [10, 9]]);
    let problem = server.post_json(MAPS, MAPS, &nested).await;
    assert_eq!(
        problem.assert_problem(400, "/problems/malformed-request")["pointer"],
        "/bounds"
    );

    let mut three = plan_body(&paper_scenario(), json!({}));
    three["robots"][1]["goal"] = json!([1.0, 2.0, 3.0]);
    let problem = server.post_json(PLAN, PLAN, &three).await;
    let problem = problem.assert_problem(400, "/problems/malformed-request");
    assert_eq!(problem["pointer"], "/robots/1/goal");
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("invalid length 3, expected [x, y]"),
        "{problem}"
    );

    let zero_deadline = plan_body(&paper_scenario(), json!({ "deadline_ms": 0 }));
    let problem = server.post_json(PLAN, PLAN, &zero_deadline).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/deadline_ms"
    );
    // One beyond the schema's int64: refused, not silently lowered.
    let huge_deadline = plan_body(
        &paper_scenario(),
        json!({ "deadline_ms": 9_223_372_036_854_775_808_u64 }),
    );
    let problem = server.post_json(PLAN, PLAN, &huge_deadline).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/deadline_ms"
    );
    let largest = plan_body(
        &paper_scenario(),
        json!({ "deadline_ms": 9_223_372_036_854_775_807_u64 }),
    );
    let reply = server.post_json(PLAN, PLAN, &largest).await;
    assert_eq!(reply.status, 200, "{}", reply.text);
    let one = plan_body(&paper_scenario(), json!({ "deadline_ms": 1 }));
    let reply = server.post_json(PLAN, PLAN, &one).await;
    assert!(reply.status == 200 || reply.status == 504, "{}", reply.text);

    let mut slow = plan_body(&paper_scenario(), json!({}));
    slow["robots"][0]["speed"] = json!(1e-300);
    let problem = server.post_json(PLAN, PLAN, &slow).await;
    let problem = problem.assert_problem(422, "/problems/validation");
    assert_eq!(problem["pointer"], "/robots/0/speed");
    assert!(
        problem["detail"].as_str().unwrap().ends_with("got 1e-300"),
        "{problem}"
    );

    let mut long_id = plan_body(&paper_scenario(), json!({}));
    long_id["robots"][0]["id"] = json!("r".repeat(201));
    let problem = server.post_json(PLAN, PLAN, &long_id).await;
    assert_eq!(
        problem.assert_problem(422, "/problems/validation")["pointer"],
        "/robots/0/id"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_short_safe_request_ids_are_kept() {
    let server = Server::start(config(|_| {})).await;
    let with_id = |id: &str| {
        server
            .client
            .get(server.url("/healthz"))
            .header("x-request-id", id)
    };
    let longest = "a".repeat(128);
    for kept in ["trace-42", "a.b_c:d-E9", longest.as_str()] {
        let reply = server.send(Some("/healthz"), with_id(kept)).await;
        assert_eq!(reply.header("x-request-id"), Some(kept));
    }
    let too_long = "a".repeat(129);
    for refused in [
        too_long.as_str(),
        "x} level=ERROR msg=forged",
        "a b",
        "id\"quoted",
    ] {
        let reply = server.send(Some("/healthz"), with_id(refused)).await;
        assert_eq!(reply.status, 200);
        let generated = reply.header("x-request-id").expect("a generated id");
        assert_ne!(generated, refused);
        assert!(
            uuid::Uuid::parse_str(generated).is_ok(),
            "{refused:?} replaced by {generated:?}"
        );
    }
}

/// `POST /v1/compare` with `coordination: "ccbs"` (issue 12 item 7): the issue's corridor, both
/// robots placed by CCBS in all three runs, objective the sum of arrival times.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compare_accepts_ccbs_coordination() {
    let server = Server::start(config(|_| {})).await;
    let rectangle = |id: &str, x0: f64, x1: f64| json!({"id": id, "vertices": [[x0, 0.0], [x1, 0.0], [x1, 2.0], [x0, 2.0]]});
    let body = json!({
        "workspace": {
            "bounds": {"min": [0.0, 0.0], "max": [10.0, 3.0]},
            "obstacles": [rectangle("left", 0.0, 4.5), rectangle("right", 5.5, 10.0)]
        },
        "robots": [
            {"id": "a", "start": [0.5, 2.5], "goal": [9.5, 2.5], "radius": 0.3, "speed": 1.0},
            {"id": "b", "start": [9.5, 2.5], "goal": [0.5, 2.5], "radius": 0.3, "speed": 1.0}
        ],
        "algorithm": "mrpp",
        "parameters": {"coordination": "ccbs", "separation_margin": 0.05}
    });
    let compared = server.post_json(COMPARE, COMPARE, &body).await;
    assert_eq!(compared.status, 200, "{}", compared.text);
    assert_eq!(compared.json["coordination"], "ccbs");
    for algorithm in ["mrpp", "ca", "oca"] {
        let result = &compared.json["results"][algorithm];
        assert_eq!(
            result["summary"]["objective"], "sum_of_arrival_times",
            "{algorithm}"
        );
        assert_eq!(compared.json["planned"][algorithm], 2, "{algorithm}");
        assert!(
            result["summary"]["ccbs"]["expansions"].as_u64().unwrap() >= 1,
            "{algorithm}"
        );
        for robot in result["robots"].as_array().unwrap() {
            assert_eq!(robot["solver"], "ccbs", "{algorithm}");
        }
    }
}

/// Sends `body` to `path` with the `Accept` header `accept` (checked against the document).
async fn post_accepting(
    server: &Server,
    path: &str,
    query: &str,
    accept: &str,
    body: &Value,
) -> api_support::Reply {
    let request = server
        .client
        .post(server.url(&format!("{path}{query}")))
        .header("accept", accept)
        .json(body);
    server.send(Some(path), request).await
}

/// Asserts an SVG answer that parses as XML with an `<svg>` root; returns its text.
#[track_caller]
fn assert_svg(reply: &api_support::Reply) -> &str {
    assert_eq!(reply.status, 200, "{}", reply.text);
    assert_eq!(reply.content_type(), "image/svg+xml");
    assert_eq!(reply.header("vary"), Some("accept"));
    assert!(
        reply.text.starts_with("<svg"),
        "{}",
        &reply.text[..reply.text.len().min(200)]
    );
    let document = roxmltree::Document::parse(&reply.text).expect("the drawing is well-formed XML");
    assert_eq!(document.root_element().tag_name().name(), "svg");
    &reply.text
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plans_and_comparisons_are_drawn_for_accept_svg() {
    use fleetplan::comparison::Comparison;
    use fleetplan::render::{self, DrawOptions};
    use fleetplan::result::PlanResult;

    let server = Server::start(config(|_| {})).await;
    let mut scenario = paper_scenario();
    scenario.algorithm = fleetplan::scenario::Algorithm::Oca;
    let body = plan_body(&scenario, json!({}));

    let json = server.post_json(PLAN, PLAN, &body).await;
    assert_eq!(json.status, 200, "{}", json.text);
    assert_eq!(json.content_type(), "application/json");
    let result: PlanResult = serde_json::from_value(json.json.clone()).unwrap();
    for accept in [
        "application/json",
        "*/*",
        "application/json, image/svg+xml",
        "image/*;q=0.5, */*",
    ] {
        let reply = post_accepting(&server, PLAN, "", accept, &body).await;
        assert_eq!(reply.status, 200, "{accept}: {}", reply.text);
        assert_eq!(reply.content_type(), "application/json", "{accept}");
        assert_eq!(reply.json["robots"], json.json["robots"], "{accept}");
    }

    let drawn = post_accepting(&server, PLAN, "", "text/html;q=0.9, image/svg+xml", &body).await;
    let spaces = RequestSpaces::new();
    let expected = render::plan_drawing(&scenario, &result, &DrawOptions::default(), &spaces).unwrap();
    assert_eq!(
        assert_svg(&drawn),
        expected,
        "the drawing of `fleetplan plan --svg`"
    );
    assert!(!drawn.text.contains("class=\"candidate\""));
    assert!(drawn.text.contains("R4 · arrival "));
    let with_candidates = post_accepting(&server, PLAN, "?candidates=true", "image/svg+xml", &body).await;
    let expected =
        render::plan_drawing(&scenario, &result, &DrawOptions { candidates: true }, &spaces).unwrap();
    assert_eq!(assert_svg(&with_candidates), expected);
    let outlines_asked = post_accepting(&server, PLAN, "?outlines=true", "image/svg+xml", &body).await;
    assert_eq!(
        assert_svg(&outlines_asked),
        render::plan_drawing(&scenario, &result, &DrawOptions::default(), &spaces).unwrap(),
        "the drawing always has its outlines"
    );

    let compared = server.post_json(COMPARE, COMPARE, &body).await;
    assert_eq!(compared.status, 200, "{}", compared.text);
    let comparison: Comparison = serde_json::from_value(compared.json.clone()).unwrap();
    let drawn = post_accepting(&server, COMPARE, "", "image/svg+xml", &body).await;
    let expected = render::comparison_drawing(&scenario, &comparison, &DrawOptions::default()).unwrap();
    assert_eq!(
        assert_svg(&drawn),
        expected,
        "the drawing of `fleetplan compare --svg`"
    );
    assert_eq!(drawn.text.matches("<svg class=\"panel\"").count(), 3);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn outlines_are_answered_only_when_asked_and_match_the_spaces_planned_in() {
    use fleetplan::result::PlanResult;

    let server = Server::start(config(|_| {})).await;
    let mut scenario = paper_scenario();
    scenario.algorithm = fleetplan::scenario::Algorithm::Mrpp;
    scenario.robots[1].radius = 0.3;
    let body = plan_body(&scenario, json!({}));
    let plain = server.post_json(PLAN, PLAN, &body).await;
    assert_eq!(plain.status, 200, "{}", plain.text);
    assert!(plain.json.get("configuration_spaces").is_none(), "not asked for");

    let reply = post_accepting(&server, PLAN, "?outlines=true", "application/json", &body).await;
    assert_eq!(reply.status, 200, "{}", reply.text);
    assert_eq!(reply.json["robots"], plain.json["robots"]);
    let result: PlanResult = serde_json::from_value(reply.json.clone()).unwrap();
    let expected =
        fleetplan::render::configuration_space_outlines(&scenario, &result, &RequestSpaces::new()).unwrap();
    let answered: Vec<fleetplan::result::ConfigurationSpaceOutline> =
        serde_json::from_value(reply.json["configuration_spaces"].clone()).unwrap();
    assert_eq!(answered, expected);
    let inflations: Vec<f64> = answered.iter().map(|outline| outline.inflation).collect();
    assert_eq!(inflations, vec![0.2, 0.3], "MRPP plans each robot at its radius");
    assert_eq!(answered[1].robots, vec![scenario.robots[1].id.clone()]);
    assert_eq!(answered[0].robots.len(), scenario.robots.len() - 1);
    let corners: usize = answered[0].rings.iter().map(Vec::len).sum();
    assert!(
        corners > scenario.workspace.obstacles.len() * 4,
        "{corners} corners"
    );

    let malformed = post_accepting(&server, PLAN, "?outlines=maybe", "application/json", &body).await;
    let problem = malformed.assert_problem(400, "/problems/malformed-request");
    assert_eq!(problem["parameter"], "outlines");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unacceptable_accept_headers_are_406_and_errors_stay_problems() {
    let server = Server::start(config(|_| {})).await;
    let body = plan_body(&paper_scenario(), json!({}));
    for path in [PLAN, COMPARE] {
        for accept in [
            "text/html",
            "image/png, application/problem+json",
            "image/svg+xml;q=0, application/json;q=0",
        ] {
            let reply = post_accepting(&server, path, "", accept, &body).await;
            let problem = reply.assert_problem(406, "/problems/not-acceptable");
            assert_eq!(problem["parameter"], "Accept", "{path} {accept}");
        }
        let mut invalid = body.clone();
        invalid["robots"][0]["speed"] = json!(-1.0);
        let reply = post_accepting(&server, path, "", "image/svg+xml", &invalid).await;
        reply.assert_problem(422, "/problems/validation");
        let reply = post_accepting(&server, path, "?candidates=maybe", "image/svg+xml", &body).await;
        let problem = reply.assert_problem(400, "/problems/malformed-request");
        assert_eq!(problem["parameter"], "candidates");
    }
}
