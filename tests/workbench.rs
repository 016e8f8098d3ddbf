//! The browser workbench served by `fleetplan serve`: the page at `/` and `/workbench`, every file
//! it references (and every module those import) served with its content type, the embedded
//! example scenarios valid and plannable, and the pages outside the API document and the API key.
//! JavaScript syntax is checked with `node --check` when Node happens to be installed; nothing
//! here runs the page in a browser (`tests/browser.rs` does).

#[allow(dead_code)] // shared with tests/api.rs, which uses all of it
mod api_support;

use std::collections::{BTreeSet, VecDeque};
use std::process::Command;

use api_support::{committed_openapi, config, plan_body, Reply, Server};
use fleetplan::api::{WORKBENCH_ASSETS as ASSETS, WORKBENCH_INDEX as INDEX};
use fleetplan::Scenario;
use serde_json::{json, Value};

/// Where the page must answer.
const PAGES: [&str; 3] = ["/", "/workbench", "/workbench/"];

async fn fetch(server: &Server, path: &str) -> Reply {
    server.send(None, server.client.get(server.url(path))).await
}

/// The content type a file at `path` must be served with, by its extension.
fn expected_content_type(path: &str) -> &'static str {
    match path.rsplit_once('.').map(|(_, extension)| extension) {
        Some("js") => "text/javascript",
        Some("css") => "text/css",
        Some("json") => "application/json",
        Some("svg") => "image/svg+xml",
        _ => "text/html",
    }
}

#[track_caller]
fn assert_served(reply: &Reply, path: &str) {
    assert_eq!(reply.status, 200, "{path}: status; body: {}", reply.text);
    let essence = reply.content_type().split(';').next().unwrap_or("").trim();
    assert_eq!(essence, expected_content_type(path), "{path}: content type");
    assert!(!reply.text.is_empty(), "{path}: empty body");
}

/// The values of the attributes `names` (`src="…"`) in `html`, in order.
fn attribute_values(html: &str, names: &[&str]) -> Vec<String> {
    let mut values = Vec::new();
    for name in names {
        let needle = format!("{name}=\"");
        let mut rest = html;
        while let Some(at) = rest.find(&needle) {
            let after = &rest[at + needle.len()..];
            let end = after.find('"').expect("a closed attribute value");
            values.push(after[..end].to_owned());
            rest = &after[end..];
        }
    }
    values
}

/// The relative module specifiers (`'./x.js'`) that `source` imports, statically or dynamically.
fn relative_imports(source: &str) -> Vec<String> {
    let mut specifiers = Vec::new();
    for marker in [
        "from '",
        "from \"",
        "import('",
        "import(\"",
        "import '",
        "import \"",
    ] {
        let mut rest = source;
        while let Some(at) = rest.find(marker) {
            let after = &rest[at + marker.len()..];
            let quote = marker.chars().last().unwrap();
            let end = after.find(quote).expect("a closed specifier");
            let specifier = &after[..end];
            if specifier.starts_with("./") || specifier.starts_with("../") {
                specifiers.push(specifier.to_owned());
            }
            rest = &after[end..];
        }
    }
    specifiers
}

/// `specifier` resolved against the module at `base` (both absolute paths of the server).
fn resolve(base: &str, specifier: &str) -> String {
    let mut segments: Vec<&str> = base.split('/').collect();
    segments.pop();
    for part in specifier.split('/') {
        match part {
            "." => {}
            ".." => {
                segments.pop();
            }
            other => segments.push(other),
        }
    }
    segments.join("/")
}

#[tokio::test]
async fn the_page_is_served_at_the_root_and_at_workbench() {
    let server = Server::start(config(|_| {})).await;
    for page in PAGES {
        let reply = fetch(&server, page).await;
        assert_eq!(reply.status, 200, "{page}");
        assert_eq!(reply.content_type(), "text/html; charset=utf-8", "{page}");
        assert!(
            reply
                .text
                .contains(r#"<script type="module" src="/workbench/app.js"></script>"#),
            "{page}: no app script tag"
        );
    }
}

#[tokio::test]
async fn every_file_the_page_references_and_every_module_import_is_served() {
    let server = Server::start(config(|_| {})).await;
    let html = fetch(&server, "/workbench").await.text;
    let referenced = attribute_values(&html, &["src", "href", "data-example"]);
    for expected in [
        "/workbench/app.js",
        "/workbench/style.css",
        "/workbench/examples/paper.json",
    ] {
        assert!(
            referenced.iter().any(|path| path == expected),
            "{expected} is not referenced"
        );
    }
    let mut seen = BTreeSet::new();
    let mut queue: VecDeque<String> = referenced.into_iter().collect();
    while let Some(path) = queue.pop_front() {
        assert!(
            path.starts_with('/'),
            "{path}: only the service's own files may be referenced"
        );
        if !seen.insert(path.clone()) {
            continue;
        }
        let reply = fetch(&server, &path).await;
        assert_served(&reply, &path);
        if path.ends_with(".js") {
            for specifier in relative_imports(&reply.text) {
                queue.push_back(resolve(&path, &specifier));
            }
        }
    }
    let modules = seen.iter().filter(|path| path.ends_with(".js")).count();
    let embedded = ASSETS.iter().filter(|asset| asset.path.ends_with(".js")).count();
    assert_eq!(modules, embedded, "modules reached from the page: {seen:?}");
}

#[tokio::test]
async fn every_embedded_asset_is_served_with_its_content_type() {
    let server = Server::start(config(|_| {})).await;
    for asset in ASSETS {
        let reply = fetch(&server, asset.path).await;
        assert_served(&reply, asset.path);
        assert_eq!(reply.text.as_bytes(), asset.body, "{}", asset.path);
    }
}

#[tokio::test]
async fn the_embedded_examples_are_scenarios_that_plan() {
    let server = Server::start(config(|_| {})).await;
    let examples: Vec<_> = ASSETS
        .iter()
        .filter(|asset| asset.path.starts_with("/workbench/examples/"))
        .collect();
    assert_eq!(examples.len(), 2);
    for example in examples {
        let scenario: Scenario = serde_json::from_slice(example.body)
            .unwrap_or_else(|error| panic!("{}: not a scenario: {error}", example.path));
        let reply = server
            .post_json("/v1/plan", "/v1/plan", &plan_body(&scenario, json!({})))
            .await;
        assert_eq!(reply.status, 200, "{}: {}", example.path, reply.text);
        let planned = reply.json["summary"]["planned"].as_u64().unwrap() as usize;
        assert_eq!(planned, scenario.robots.len(), "{}", example.path);
    }
}

#[tokio::test]
async fn the_workbench_needs_no_api_key_and_is_not_an_api_operation() {
    let server = Server::start(config(|config| {
        config.api_keys = Some("alpha:key-alpha".to_owned());
    }))
    .await;
    for page in PAGES {
        assert_eq!(
            fetch(&server, page).await.status,
            200,
            "{page} with API keys configured"
        );
    }
    // Like the Swagger UI at /docs, the pages and their files are not in the OpenAPI document.
    let document: Value = serde_json::from_str(committed_openapi()).unwrap();
    let paths = document["paths"].as_object().unwrap();
    for path in PAGES.iter().copied().chain(ASSETS.iter().map(|asset| asset.path)) {
        assert!(!paths.contains_key(path), "{path} is in openapi/openapi.json");
    }
    assert!(
        !paths.contains_key("/docs"),
        "the precedent changed: /docs is documented"
    );
}

/// The page loads nothing from elsewhere: no absolute URL in any file but the SVG namespace.
#[test]
fn nothing_is_fetched_from_another_origin() {
    for asset in ASSETS.iter().chain([&INDEX]) {
        let text = std::str::from_utf8(asset.body).unwrap();
        let external: Vec<&str> = text
            .match_indices("http")
            .map(|(at, _)| &text[at..text.len().min(at + 40)])
            .filter(|url| url.starts_with("http://") || url.starts_with("https://"))
            .filter(|url| !url.starts_with("http://www.w3.org/2000/svg"))
            .collect();
        assert!(external.is_empty(), "{}: {external:?}", asset.path);
    }
}

/// Every element the modules look up by id (`$('plan')`, `getElementById`) is in the page.
#[test]
fn every_element_the_modules_look_up_is_in_the_page() {
    let page = std::str::from_utf8(INDEX.body).unwrap();
    let mut looked_up = 0;
    for asset in ASSETS.iter().filter(|asset| asset.path.ends_with(".js")) {
        let source = std::str::from_utf8(asset.body).unwrap();
        for marker in ["$('", "getElementById('"] {
            let mut rest = source;
            while let Some(at) = rest.find(marker) {
                let after = &rest[at + marker.len()..];
                let end = after.find('\'').unwrap();
                let id = &after[..end];
                assert!(
                    page.contains(&format!("id=\"{id}\"")),
                    "{}: no element with id {id} in index.html",
                    asset.path
                );
                looked_up += 1;
                rest = &after[end..];
            }
        }
    }
    assert!(looked_up > 10, "the id scan found only {looked_up} look-ups");
}

/// Whether `node` can be run; tests that need it say so and pass without it.
fn node_installed() -> bool {
    let installed = Command::new("node").arg("--version").output().is_ok();
    if !installed {
        eprintln!("node is not installed: this JavaScript check is skipped");
    }
    installed
}

/// The folder of the workbench's files.
const ASSET_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/workbench");

/// Runs `node --input-type=module` with `args` (and `stdin`) in [`ASSET_DIR`]; its standard output.
#[track_caller]
fn node(args: &[&str], stdin: Option<std::fs::File>, what: &str) -> Vec<u8> {
    let mut command = Command::new("node");
    command
        .current_dir(ASSET_DIR)
        .arg("--input-type=module")
        .args(args);
    if let Some(file) = stdin {
        command.stdin(file);
    }
    let output = command.output().unwrap();
    assert!(
        output.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output.stdout
}

/// Runs `script` as an ES module (so `./playback.js` imports resolve) and returns what it
/// prints, parsed as JSON.
fn run_module(script: &str) -> Value {
    serde_json::from_slice(&node(&["-e", script], None, "node")).expect("the script prints JSON")
}

/// The position at `t` by the result format's definition, computed here independently.
fn position_at(trajectory: &[Value], t: f64) -> [f64; 2] {
    let point = |p: &Value| [p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()];
    let time = |p: &Value| p["t"].as_f64().unwrap();
    if t <= time(&trajectory[0]) {
        return point(&trajectory[0]);
    }
    for pair in trajectory.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        if t >= time(a) && t < time(b) {
            let f = (t - time(a)) / (time(b) - time(a));
            let (pa, pb) = (point(a), point(b));
            return [pa[0] + f * (pb[0] - pa[0]), pa[1] + f * (pb[1] - pa[1])];
        }
    }
    point(trajectory.last().unwrap())
}

/// The playback module places each robot where the server's trajectory has it at t (before
/// departure at its start, between timed points linearly, after arrival at its goal), and the
/// problem pointers the server sends name the obstacle or robot that the page highlights.
#[tokio::test]
async fn the_page_logic_follows_the_server_documents_when_node_is_installed() {
    if !node_installed() {
        return;
    }
    let server = Server::start(config(|_| {})).await;
    let paper: Value = serde_json::from_slice(
        ASSETS
            .iter()
            .find(|a| a.path.ends_with("paper.json"))
            .unwrap()
            .body,
    )
    .unwrap();
    let result = server.post_json("/v1/plan", "/v1/plan", &paper).await;
    assert_eq!(result.status, 200, "{}", result.text);
    let makespan = result.json["summary"]["makespan"].as_f64().unwrap();
    let times: Vec<f64> = (0..=60)
        .map(|i| -1.0 + (makespan + 2.0) * f64::from(i) / 60.0)
        .collect();
    let robots = result.json["robots"].as_array().unwrap();
    let file = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(
        file.path(),
        json!({ "robots": robots, "times": times }).to_string(),
    )
    .unwrap();
    let script = format!(
        "import {{ readFileSync }} from 'node:fs';
         import {{ positionAt }} from './playback.js';
         const {{ robots, times }} = JSON.parse(readFileSync({path:?}, 'utf8'));
         console.log(JSON.stringify(robots.map((r) => times.map((t) => positionAt(r.trajectory, t)))));",
        path = file.path().to_str().unwrap()
    );
    let positions = run_module(&script);
    for (robot, computed) in robots.iter().zip(positions.as_array().unwrap()) {
        let trajectory = robot["trajectory"].as_array().unwrap();
        for (&t, at) in times.iter().zip(computed.as_array().unwrap()) {
            let expected = position_at(trajectory, t);
            let got = [at[0].as_f64().unwrap(), at[1].as_f64().unwrap()];
            let error = (expected[0] - got[0]).hypot(expected[1] - got[1]);
            assert!(
                error < 1e-9,
                "{} at t = {t}: page {got:?}, trajectory {expected:?}",
                robot["id"]
            );
        }
    }

    let mut invalid = paper.clone();
    invalid["workspace"]["obstacles"][2]["vertices"] =
        json!([[6.0, 0.6], [7.0, 1.0], [6.0, 1.0], [7.0, 0.6]]);
    let mut slow = paper.clone();
    slow["robots"][3]["speed"] = json!(-1.0);
    let mut pointers = Vec::new();
    for body in [invalid, slow] {
        let reply = server.post_json("/v1/plan", "/v1/plan", &body).await;
        reply.assert_problem(422, "/problems/validation");
        pointers.push(reply.json["pointer"].clone());
    }
    pointers.push(json!("/workspace/bounds/min"));
    let script = format!(
        "import {{ pointerTarget }} from './api.js';
         console.log(JSON.stringify({pointers}.map(pointerTarget)));",
        pointers = Value::Array(pointers)
    );
    assert_eq!(
        run_module(&script),
        json!([{ "kind": "obstacle", "index": 2 }, { "kind": "robot", "index": 3 }, null])
    );
}

/// `node --check` on every module, only where Node is installed (it is not a dependency).
#[test]
fn the_modules_parse_when_node_is_installed() {
    if !node_installed() {
        return;
    }
    for asset in ASSETS.iter().filter(|asset| asset.path.ends_with(".js")) {
        let file = format!("{ASSET_DIR}/{}", asset.path.trim_start_matches("/workbench/"));
        node(&["--check"], Some(std::fs::File::open(&file).unwrap()), &file);
    }
}
