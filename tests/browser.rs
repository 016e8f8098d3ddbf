//! The workbench in a real browser: headless Chromium (Debian's `chromium`), driven over WebDriver
//! by `chromedriver` (Debian's `chromium-driver`) with `fantoccini`, against the real
//! `fleetplan serve` on an ephemeral loopback port. Expected positions, times and geometry are
//! computed here from the API's own answer, independently of the page's code.
//!
//! Without Chromium or chromedriver every test fails and names the packages to install;
//! `FLEETPLAN_SKIP_BROWSER_TESTS=1` skips them instead, saying so. Each test writes screenshots
//! of the states it checks to `target/browser-screenshots/<test>/`.

mod binary;
mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{pt, segment_polygon_distance, Region};
use fantoccini::actions::{
    InputSource, KeyAction, KeyActions, MouseActions, PointerAction, MOUSE_BUTTON_LEFT,
};
use fantoccini::wd::Capabilities;
use fantoccini::{Client, ClientBuilder, Locator};
use fleetplan::geometry::Point;
use serde_json::{json, Value};

/// The browser tests run one at a time: each starts a server, a driver and a browser, and two
/// cores run one Chromium well but several slowly.
static ONE_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

const SKIP_VARIABLE: &str = "FLEETPLAN_SKIP_BROWSER_TESTS";
const INSTALL: &str = "apt-get install -y chromium chromium-driver";
/// How long the page may take to show an answer (a debug build plans the paper example in well
/// under a second; compare runs three planners).
const PAGE_TIMEOUT: Duration = Duration::from_secs(60);

/// An executable named `name` on `PATH`.
fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|directory| directory.join(name))
        .find(|candidate| candidate.is_file())
}

/// Chromium and chromedriver, or why the test cannot run: a panic naming the packages, unless
/// the skip variable is set.
fn browser_binaries() -> Option<(PathBuf, PathBuf)> {
    let chromium = on_path("chromium");
    let driver = on_path("chromedriver");
    if let (Some(chromium), Some(driver)) = (&chromium, &driver) {
        return Some((chromium.clone(), driver.clone()));
    }
    let missing: Vec<&str> = [("chromium", &chromium), ("chromedriver", &driver)]
        .into_iter()
        .filter(|(_, found)| found.is_none())
        .map(|(name, _)| name)
        .collect();
    if std::env::var(SKIP_VARIABLE).is_ok_and(|value| value == "1") {
        // Straight to standard error: the test harness hides what `eprintln!` prints in a
        // passing test, and a skip must be seen.
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: browser test not run ({} not on PATH, {SKIP_VARIABLE}=1)",
            missing.join(" and ")
        );
        return None;
    }
    panic!(
        "the browser tests need {} on PATH: install them with `{INSTALL}` (as root), or run \
         scripts/test, which does; {SKIP_VARIABLE}=1 skips these tests",
        missing.join(" and ")
    );
}

/// A free port of 127.0.0.1 (free when this returns; chromedriver takes it right after).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A child process in its own process group, killed with its whole group when dropped (so a
/// failing test leaves neither a server nor a driver nor a browser behind).
struct Group(Child);

impl Drop for Group {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{}", self.0.id())])
            .stderr(Stdio::null())
            .status();
        let _ = self.0.wait();
    }
}

/// Starts `fleetplan serve` on an ephemeral port with an in-memory database and returns it with
/// its base URL, from its "listening" log line.
fn start_server() -> (Group, String) {
    let mut child = binary::as_test_server(&mut Command::new(env!("CARGO_BIN_EXE_fleetplan")))
        .args(["serve", "--addr", "127.0.0.1:0", "--db", ":memory:"])
        .env("LOG_FORMAT", "json")
        .process_group(0)
        .spawn()
        .expect("fleetplan starts");
    let stderr = child.stderr.take().unwrap();
    let group = Group(child);
    let (lines, received) = mpsc::channel::<String>();
    // Reads standard error to its end, so the server never blocks on a full pipe.
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            let _ = lines.send(line);
        }
    });
    let mut seen = Vec::new();
    loop {
        let line = received
            .recv_timeout(Duration::from_secs(30))
            .unwrap_or_else(|error| {
                panic!(
                    "no \"listening\" line within 30 s ({error}); standard error so far:\n{}",
                    seen.join("\n")
                )
            });
        if let Ok(entry) = serde_json::from_str::<Value>(&line) {
            if entry["fields"]["message"] == "listening" {
                let addr = entry["fields"]["addr"]
                    .as_str()
                    .expect("the listening line names addr");
                return (group, format!("http://{addr}"));
            }
        }
        seen.push(line);
    }
}

/// The workbench open in headless Chromium, with the server, the driver and the browser.
struct Page {
    client: Client,
    base: String,
    driver_url: String,
    session: String,
    http: reqwest::Client,
    screenshots: PathBuf,
    shots: usize,
    // Dropped after the client: the driver and its browser, their profile, then the server.
    _driver: Group,
    _profile: tempfile::TempDir,
    _server: Group,
    /// This test's turn ([`ONE_AT_A_TIME`]), given back after everything above has stopped.
    _turn: tokio::sync::MutexGuard<'static, ()>,
}

impl Page {
    /// Waits for this test's turn, starts everything and opens the workbench, waiting for its
    /// start-up load of the paper example; `None` only when the browser tests are skipped
    /// explicitly.
    async fn open(test: &str) -> Option<Self> {
        let (chromium, driver_binary) = browser_binaries()?;
        let turn = ONE_AT_A_TIME.lock().await;
        let (server, base) = start_server();
        let port = free_port();
        let driver = Group(
            Command::new(&driver_binary)
                .arg(format!("--port={port}"))
                .process_group(0)
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap_or_else(|error| panic!("{} does not start: {error}", driver_binary.display())),
        );
        let driver_url = format!("http://127.0.0.1:{port}");
        let http = reqwest::Client::builder()
            .no_proxy()
            .timeout(Duration::from_secs(60))
            .build()
            .unwrap();
        let started = Instant::now();
        while http.get(format!("{driver_url}/status")).send().await.is_err() {
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "chromedriver does not answer on port {port} within 20 s"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let profile = tempfile::tempdir().unwrap();
        let capabilities: Capabilities = serde_json::from_value(json!({
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium,
                "args": [
                    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    "--disable-dev-shm-usage", "--window-size=1400,1000",
                    format!("--user-data-dir={}", profile.path().display()),
                ],
            },
            "goog:loggingPrefs": { "browser": "ALL" },
        }))
        .unwrap();
        let connector = hyper_util::client::legacy::connect::HttpConnector::new();
        let client = ClientBuilder::new(connector)
            .capabilities(capabilities)
            .connect(&driver_url)
            .await
            .unwrap_or_else(|error| panic!("no Chromium session from chromedriver: {error}"));
        let session = client.session_id().await.unwrap().expect("a session id");
        let screenshots = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .parent()
            .expect("the target directory")
            .join("browser-screenshots")
            .join(test);
        let _ = std::fs::remove_dir_all(&screenshots);
        std::fs::create_dir_all(&screenshots).unwrap();
        let page = Self {
            client,
            base,
            driver_url,
            session,
            http,
            screenshots,
            shots: 0,
            _driver: driver,
            _profile: profile,
            _server: server,
            _turn: turn,
        };
        page.client
            .goto(&format!("{}/workbench", page.base))
            .await
            .unwrap();
        page.wait_until(
            "document.querySelector('#status').textContent.startsWith('Opened the paper example')",
            "the start-up load",
        )
        .await;
        Some(page)
    }

    /// Runs `script` (a function body; `arguments` are `args`) in the page.
    async fn run(&self, script: &str, args: Vec<Value>) -> Value {
        self.client
            .execute(script, args)
            .await
            .unwrap_or_else(|error| panic!("script failed: {error}\n{script}"))
    }

    /// The value of the expression `expression` in the page.
    async fn eval(&self, expression: &str) -> Value {
        self.run(&format!("return {expression};"), Vec::new()).await
    }

    /// Waits (bounded) until the expression `condition` is true in the page.
    async fn wait_until(&self, condition: &str, what: &str) {
        let started = Instant::now();
        loop {
            if self.eval(condition).await == Value::Bool(true) {
                return;
            }
            if started.elapsed() > PAGE_TIMEOUT {
                let status = self.eval("document.querySelector('#status').textContent").await;
                panic!("{what}: `{condition}` not true within {PAGE_TIMEOUT:?}; status: {status}");
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Clicks the element `selector` (a real click at its centre).
    async fn click(&self, selector: &str) {
        self.client
            .find(Locator::Css(selector))
            .await
            .unwrap_or_else(|error| panic!("no {selector}: {error}"))
            .click()
            .await
            .unwrap_or_else(|error| panic!("cannot click {selector}: {error}"));
    }

    /// A real mouse click at the viewport point `at` (CSS pixels).
    async fn click_at(&self, at: [f64; 2]) {
        let mouse = MouseActions::new("mouse".to_owned())
            .then(PointerAction::MoveTo {
                duration: None,
                x: at[0].round(),
                y: at[1].round(),
            })
            .then(PointerAction::Down {
                button: MOUSE_BUTTON_LEFT,
            })
            .then(PointerAction::Up {
                button: MOUSE_BUTTON_LEFT,
            });
        self.client.perform_actions(mouse).await.unwrap();
        self.client.release_actions().await.unwrap();
    }

    async fn press(&self, key: char) {
        let keys = KeyActions::new("keyboard".to_owned())
            .then(KeyAction::Down { value: key })
            .then(KeyAction::Up { value: key });
        self.client.perform_actions(keys).await.unwrap();
        self.client.release_actions().await.unwrap();
    }

    /// Writes a PNG of the page as `NN-state.png`.
    async fn screenshot(&mut self, state: &str) {
        self.shots += 1;
        let png = self.client.screenshot().await.unwrap();
        let path = self.screenshots.join(format!("{:02}-{state}.png", self.shots));
        std::fs::write(&path, png).unwrap();
    }

    /// Clicks "Paper example" and waits until it is open.
    async fn load_paper_example(&self) {
        self.click("[data-example='/workbench/examples/paper.json']")
            .await;
        self.wait_until(
            "document.querySelector('#status').textContent.startsWith('Opened Paper example')",
            "loading the paper example",
        )
        .await;
    }

    /// Loads the paper example, clicks Plan and waits for the plan to be shown; returns the
    /// scenario and the server's plan of it ([`Self::plan_of`]).
    async fn plan_paper_example(&self) -> (Value, Value) {
        self.load_paper_example().await;
        self.plan().await;
        let scenario = self.paper_scenario().await;
        let plan = self.plan_of(&scenario).await;
        (scenario, plan)
    }

    async fn plan(&self) {
        self.run("document.querySelector('#status').replaceChildren();", Vec::new())
            .await;
        self.click("#plan").await;
        self.wait_until(
            "document.querySelector('#status').textContent !== '' && !document.querySelector('#plan').disabled",
            "planning",
        )
        .await;
    }

    async fn status(&self) -> String {
        self.eval("document.querySelector('#status').textContent")
            .await
            .as_str()
            .unwrap()
            .to_owned()
    }

    /// The browser's console entries of level SEVERE (errors, failed requests, uncaught
    /// exceptions) since the last call.
    async fn console_errors(&self) -> Vec<String> {
        let reply: Value = self
            .http
            .post(format!("{}/session/{}/se/log", self.driver_url, self.session))
            .json(&json!({ "type": "browser" }))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let entries = reply["value"]
            .as_array()
            .unwrap_or_else(|| panic!("no browser log: {reply}"));
        entries
            .iter()
            .filter(|entry| entry["level"] == "SEVERE")
            .map(|entry| entry["message"].as_str().unwrap_or("").to_owned())
            .collect()
    }

    /// Checks that the console holds no error but those `expected` accepts, and closes the browser.
    async fn finish(self, expected: impl Fn(&str) -> bool) {
        let errors: Vec<String> = self
            .console_errors()
            .await
            .into_iter()
            .filter(|e| !expected(e))
            .collect();
        assert!(errors.is_empty(), "console errors:\n{}", errors.join("\n"));
        let Self { client, .. } = self;
        client.close().await.unwrap();
    }

    /// The scenario the page shows: the committed paper example, as the server serves it.
    async fn paper_scenario(&self) -> Value {
        let url = format!("{}/workbench/examples/paper.json", self.base);
        self.http.get(url).send().await.unwrap().json().await.unwrap()
    }

    /// The server's plan of `scenario`, with outlines (the page sends the scenario as it is and
    /// asks the same, so this is the answer the page received; `paths_match_the_plan` checks that).
    async fn plan_of(&self, scenario: &Value) -> Value {
        let response = self
            .http
            .post(format!("{}/v1/plan?outlines=true", self.base))
            .json(scenario)
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), 200, "the plan request");
        response.json().await.unwrap()
    }

    /// The world-to-viewport matrix [a, b, c, d, e, f] of the map's world layer.
    async fn world_matrix(&self) -> [f64; 6] {
        let m = self
            .eval("(() => { const m = document.querySelector('#map g.world').getScreenCTM(); return [m.a, m.b, m.c, m.d, m.e, m.f]; })()")
            .await;
        std::array::from_fn(|i| m[i].as_f64().unwrap())
    }

    /// Each drawn path's robot id and waypoints, from its SVG path data.
    async fn drawn_paths(&self) -> Vec<(String, Vec<[f64; 2]>)> {
        let drawn = self
            .eval("[...document.querySelectorAll('#map .layer-paths g.plan-path')].map((g) => [g.dataset.robot, g.querySelector('path').getAttribute('d')])")
            .await;
        drawn
            .as_array()
            .unwrap()
            .iter()
            .map(|pair| {
                (
                    pair[0].as_str().unwrap().to_owned(),
                    path_points(pair[1].as_str().unwrap()),
                )
            })
            .collect()
    }
}

/// The points of SVG path data made of `M`, `L` and `Z` with absolute coordinates.
fn path_points(d: &str) -> Vec<[f64; 2]> {
    let numbers: Vec<f64> = d
        .replace(['M', 'L', 'Z'], " ")
        .split_whitespace()
        .map(|n| n.parse().unwrap_or_else(|_| panic!("path data {d}")))
        .collect();
    numbers.chunks(2).map(|c| [c[0], c[1]]).collect()
}

fn to_screen(m: [f64; 6], p: [f64; 2]) -> [f64; 2] {
    [m[0] * p[0] + m[2] * p[1] + m[4], m[1] * p[0] + m[3] * p[1] + m[5]]
}

fn waypoints(plan: &Value) -> Vec<[f64; 2]> {
    plan["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect()
}

fn robot_plan<'a>(plan: &'a Value, id: &str) -> &'a Value {
    plan["robots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == id)
        .unwrap()
}

/// The position on `trajectory` (timed points `{t, x, y}`) at `t`: linear between points, the
/// first before it starts, the last after it ends.
fn position_at(trajectory: &[Value], t: f64) -> [f64; 2] {
    let point = |p: &Value| {
        (
            p["t"].as_f64().unwrap(),
            p["x"].as_f64().unwrap(),
            p["y"].as_f64().unwrap(),
        )
    };
    let (t0, x0, y0) = point(&trajectory[0]);
    if t <= t0 {
        return [x0, y0];
    }
    for pair in trajectory.windows(2) {
        let ((ta, xa, ya), (tb, xb, yb)) = (point(&pair[0]), point(&pair[1]));
        if t >= ta && t <= tb && tb > ta {
            let f = (t - ta) / (tb - ta);
            return [xa + f * (xb - xa), ya + f * (yb - ya)];
        }
    }
    let (_, x, y) = point(trajectory.last().unwrap());
    [x, y]
}

/// When playback ends: the makespan or the last trajectory point, whichever is later.
fn plan_end(plan: &Value) -> f64 {
    plan["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| r["trajectory"].as_array()?.last()?["t"].as_f64())
        .fold(plan["summary"]["makespan"].as_f64().unwrap(), f64::max)
}

#[track_caller]
fn assert_paths_match(drawn: &[(String, Vec<[f64; 2]>)], plan: &Value) {
    let planned: Vec<&Value> = plan["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["waypoints"].as_array().unwrap().len() >= 2)
        .collect();
    assert_eq!(drawn.len(), planned.len(), "one drawn path per planned robot");
    for (id, points) in drawn {
        let expected = waypoints(robot_plan(plan, id));
        assert_eq!(points.len(), expected.len(), "{id}: drawn vertices");
        for (a, b) in points.iter().zip(&expected) {
            assert!(
                (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9,
                "{id}: drawn {a:?}, planned {b:?}"
            );
        }
    }
}

/// Clicks the time slider at `fraction` of its width; returns the time it then shows.
async fn click_slider(page: &Page, fraction: f64) -> f64 {
    page.run(
        "document.querySelector('#time').scrollIntoView({ block: 'center' });",
        Vec::new(),
    )
    .await;
    let rect = page.eval("(() => { const r = document.querySelector('#time').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; })()").await;
    let [left, top, width, height]: [f64; 4] = std::array::from_fn(|i| rect[i].as_f64().unwrap());
    page.click_at([left + fraction * width, top + height / 2.0]).await;
    page.eval("Number(document.querySelector('#time').value)")
        .await
        .as_f64()
        .unwrap()
}

fn as_points(vertices: &[[f64; 2]]) -> Vec<Point> {
    vertices.iter().map(|v| pt(v[0], v[1])).collect()
}

/// Draws the polygon `vertices` (world coordinates) with the obstacle tool by mouse clicks and
/// closes it by clicking its first vertex (`close_by_click`) or pressing Enter. Returns the
/// vertices the page recorded (the clicked pixels mapped back to the world).
async fn draw_polygon(page: &Page, vertices: &[[f64; 2]], close_by_click: bool) -> Vec<[f64; 2]> {
    page.click("[data-tool='polygon']").await;
    page.run("window.scrollTo(0, 0);", Vec::new()).await;
    let matrix = page.world_matrix().await;
    let before = page
        .eval("document.querySelectorAll('#map .layer-scenario path.obstacle').length")
        .await;
    for vertex in vertices {
        page.click_at(to_screen(matrix, *vertex)).await;
    }
    if close_by_click {
        page.click_at(to_screen(matrix, vertices[0])).await;
    } else {
        page.press('\u{E007}').await;
    }
    let count = before.as_u64().unwrap() + 1;
    page.wait_until(
        &format!("document.querySelectorAll('#map .layer-scenario path.obstacle').length === {count}"),
        "the new obstacle",
    )
    .await;
    let d = page
        .eval("[...document.querySelectorAll('#map .layer-scenario path.obstacle')].at(-1).getAttribute('d')")
        .await;
    let recorded = path_points(d.as_str().unwrap());
    assert_eq!(recorded.len(), vertices.len(), "the drawn obstacle's vertices");
    for (got, wanted) in recorded.iter().zip(vertices) {
        let error = ((got[0] - wanted[0]).powi(2) + (got[1] - wanted[1]).powi(2)).sqrt();
        assert!(error < 0.05, "clicked {wanted:?}, the page recorded {got:?}");
    }
    recorded
}

#[tokio::test]
async fn the_paper_example_plans_five_paths_and_fills_the_table() {
    let Some(mut page) = Page::open("plan").await else {
        return;
    };
    page.screenshot("opened").await;
    let (_, plan) = page.plan_paper_example().await;
    page.screenshot("planned").await;
    assert_eq!(page.status().await, "Planned 5 of 5 robots.");

    let drawn = page.drawn_paths().await;
    assert_eq!(drawn.len(), 5, "five paths drawn");
    assert_paths_match(&drawn, &plan);

    let outlines = page
        .eval("[...document.querySelectorAll('#map .layer-outlines path.cspace-outline')].map((p) => [Number(p.dataset.inflation), p.getAttribute('d')])")
        .await;
    let outlines = outlines.as_array().unwrap();
    let spaces = plan["configuration_spaces"]
        .as_array()
        .expect("the plan's outlines");
    assert!(!spaces.is_empty());
    assert_eq!(
        outlines.len(),
        spaces.len(),
        "one outline per configuration space"
    );
    for (outline, space) in outlines.iter().zip(spaces) {
        assert_eq!(outline[0], space["inflation"]);
        let corners: Vec<[f64; 2]> = serde_json::from_value::<Vec<Vec<[f64; 2]>>>(space["rings"].clone())
            .unwrap()
            .concat();
        let shown = path_points(outline[1].as_str().unwrap());
        assert_eq!(shown.len(), corners.len(), "inflation {}", space["inflation"]);
        for (a, b) in shown.iter().zip(&corners) {
            assert!(
                (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9,
                "{a:?} vs {b:?}"
            );
        }
    }

    let rows = page
        .eval("[...document.querySelectorAll('#robots tbody tr')].map((tr) => [...tr.cells].map((td) => td.textContent))")
        .await;
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 5, "one table row per robot");
    for (row, robot) in rows.iter().zip(plan["robots"].as_array().unwrap()) {
        assert_eq!(row[0], robot["id"], "robot column");
        assert_eq!(row[1], "planned", "{row}");
        let length: f64 = row[2].as_str().unwrap().parse().unwrap();
        assert!(
            (length - robot["length"].as_f64().unwrap()).abs() < 0.01,
            "length column: {row}, planned {}",
            robot["length"]
        );
    }
    page.finish(|_| false).await;
}

#[tokio::test]
async fn each_robot_disc_is_at_its_trajectory_position_at_the_slider_time() {
    let Some(mut page) = Page::open("slider").await else {
        return;
    };
    let (_, plan) = page.plan_paper_example().await;
    assert_paths_match(&page.drawn_paths().await, &plan);
    for (fraction, state) in [(0.3, "t-30-percent"), (0.65, "t-65-percent")] {
        let t = click_slider(&page, fraction).await;
        assert!(
            t > 0.0 && t < plan_end(&plan),
            "the slider moved inside the plan: t = {t}"
        );
        page.run("window.scrollTo(0, 0);", Vec::new()).await;
        page.screenshot(state).await;
        let matrix = page.world_matrix().await;
        let discs = page
            .eval("[...document.querySelectorAll('#map .layer-playback circle.disc')].map((c) => { const r = c.getBoundingClientRect(); return [c.dataset.robot, r.left + r.width / 2, r.top + r.height / 2]; })")
            .await;
        let discs = discs.as_array().unwrap();
        assert_eq!(discs.len(), 5, "one disc per robot");
        for disc in discs {
            let id = disc[0].as_str().unwrap();
            let trajectory = robot_plan(&plan, id)["trajectory"].as_array().unwrap();
            let expected = to_screen(matrix, position_at(trajectory, t));
            let shown = [disc[1].as_f64().unwrap(), disc[2].as_f64().unwrap()];
            let error = ((shown[0] - expected[0]).powi(2) + (shown[1] - expected[1]).powi(2)).sqrt();
            assert!(
                error <= 1.0,
                "{id} at t = {t}: disc at {shown:?} px, trajectory at {expected:?} px"
            );
        }
        let label = page
            .eval("document.querySelector('#time-label').textContent")
            .await;
        assert!(
            label.as_str().unwrap().starts_with(&format!("t = {t:.2} s")),
            "time label {label}"
        );
    }
    page.finish(|_| false).await;
}

#[tokio::test]
async fn the_lambda2_cursor_follows_the_slider() {
    let Some(mut page) = Page::open("lambda2").await else {
        return;
    };
    let (_, plan) = page.plan_paper_example().await;
    let end = plan_end(&plan);
    // The chart's plot area in its viewBox (800 wide): from x = 44 to x = 800 - 12.
    let (left, right) = (44.0, 788.0);
    let mut previous = f64::NEG_INFINITY;
    for fraction in [0.1, 0.5, 0.9] {
        let t = click_slider(&page, fraction).await;
        let x = page
            .eval("Number(document.querySelector('#lambda2 line.cursor').getAttribute('x1'))")
            .await
            .as_f64()
            .unwrap();
        let expected = left + t / end * (right - left);
        assert!(
            (x - expected).abs() < 1e-6,
            "t = {t}: cursor at x = {x}, expected {expected}"
        );
        assert!(x > previous, "the cursor moves right with the slider");
        previous = x;
    }
    page.screenshot("cursor-at-90-percent").await;
    page.finish(|_| false).await;
}

#[tokio::test]
async fn an_obstacle_drawn_across_a_path_reroutes_it_clear_of_the_obstacle() {
    let Some(mut page) = Page::open("obstacle").await else {
        return;
    };
    let (scenario, plan) = page.plan_paper_example().await;
    assert_paths_match(&page.drawn_paths().await, &plan);

    // A 0.5 m square on the middle of the longest path segment that leaves room around it: away
    // from the other obstacles and from every start and goal.
    let obstacles: Vec<Vec<Point>> = scenario["workspace"]["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| as_points(&serde_json::from_value::<Vec<[f64; 2]>>(o["vertices"].clone()).unwrap()))
        .collect();
    let ends: Vec<[f64; 2]> = scenario["robots"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| {
            [
                serde_json::from_value(r["start"].clone()).unwrap(),
                serde_json::from_value(r["goal"].clone()).unwrap(),
            ]
        })
        .collect();
    let half = 0.25;
    let mut candidates: Vec<(f64, String, Vec<[f64; 2]>)> = Vec::new();
    for robot in plan["robots"].as_array().unwrap() {
        for segment in waypoints(robot).windows(2) {
            let (a, b) = (segment[0], segment[1]);
            let length = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let middle = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let u = [(b[0] - a[0]) / length * half, (b[1] - a[1]) / length * half];
            let v = [-u[1], u[0]];
            let square: Vec<[f64; 2]> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .iter()
                .map(|(s, r)| [middle[0] + s * u[0] + r * v[0], middle[1] + s * u[1] + r * v[1]])
                .collect();
            let room = obstacles.iter().all(|o| {
                square
                    .iter()
                    .zip(square.iter().cycle().skip(1))
                    .all(|(p, q)| segment_polygon_distance(pt(p[0], p[1]), pt(q[0], q[1]), o) > 0.3)
            }) && ends
                .iter()
                .all(|e| ((e[0] - middle[0]).powi(2) + (e[1] - middle[1]).powi(2)).sqrt() > 1.0);
            if room {
                candidates.push((length, robot["id"].as_str().unwrap().to_owned(), square));
            }
        }
    }
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (_, blocked, square) = candidates
        .first()
        .cloned()
        .expect("a path segment with room for an obstacle");

    let drawn = draw_polygon(&page, &square, true).await;
    page.screenshot("obstacle-drawn").await;
    page.plan().await;
    page.screenshot("replanned").await;
    assert_eq!(page.status().await, "Planned 5 of 5 robots.");

    let new_obstacle = as_points(&drawn);
    let old_path = waypoints(robot_plan(&plan, &blocked));
    assert!(
        Region::from_polygons(std::slice::from_ref(&new_obstacle))
            .path_is_free(&as_points(&old_path))
            .is_err(),
        "the old path of {blocked} crosses the drawn obstacle"
    );
    let paths = page.drawn_paths().await;
    assert_eq!(paths.len(), 5, "five paths drawn after replanning");
    let new_path = &paths
        .iter()
        .find(|(id, _)| *id == blocked)
        .expect("the blocked robot's path")
        .1;
    assert_ne!(new_path, &old_path, "{blocked}'s path changed");
    let radius = scenario["robots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"] == blocked.as_str())
        .unwrap()["radius"]
        .as_f64()
        .unwrap();
    let points = as_points(new_path);
    Region::from_polygons(std::slice::from_ref(&new_obstacle))
        .path_is_free(&points)
        .unwrap_or_else(|error| panic!("{blocked}'s new path crosses the drawn obstacle: {error}"));
    let clearance = points
        .windows(2)
        .map(|s| segment_polygon_distance(s[0], s[1], &new_obstacle))
        .fold(f64::INFINITY, f64::min);
    assert!(
        clearance >= radius - 1e-6,
        "{blocked}'s new path passes {clearance} m from the obstacle, under its radius {radius} m"
    );
    page.finish(|_| false).await;
}

#[tokio::test]
async fn an_invalid_polygon_is_highlighted_with_the_error() {
    let Some(mut page) = Page::open("invalid-polygon").await else {
        return;
    };
    page.plan_paper_example().await;
    // A bow tie (edges 0→1 and 2→3 cross) in free space between obstacles O6, O7 and O10.
    let bow_tie = [[5.2, 4.4], [5.6, 4.9], [5.6, 4.4], [5.2, 4.9]];
    draw_polygon(&page, &bow_tie, false).await;
    page.plan().await;
    page.screenshot("invalid-polygon-highlighted").await;
    let status = page.status().await;
    assert!(status.contains("self-intersects"), "status: {status}");
    assert!(
        status.contains("obstacle 14 is highlighted on the map"),
        "status: {status}"
    );
    let blamed = page
        .eval("[...document.querySelectorAll('#map .layer-scenario path.obstacle')].flatMap((p, i) => p.classList.contains('blamed') ? [i] : [])")
        .await;
    assert_eq!(blamed, json!([13]), "only the new (14th) obstacle is highlighted");
    let colour = page
        .eval("getComputedStyle(document.querySelector('#map path.obstacle.blamed')).stroke !== getComputedStyle(document.querySelector('#map path.obstacle:not(.blamed)')).stroke")
        .await;
    assert_eq!(
        colour,
        json!(true),
        "the highlighted obstacle is drawn differently"
    );
    assert_eq!(
        page.drawn_paths().await.len(),
        0,
        "no paths for the refused scenario"
    );
    // The refused request is the one console error expected: Chromium logs a failed fetch.
    page.finish(|error| error.contains("/v1/plan") && error.contains("422"))
        .await;
}

#[tokio::test]
async fn compare_shows_the_tables_and_the_three_drawings() {
    let Some(mut page) = Page::open("compare").await else {
        return;
    };
    page.load_paper_example().await;
    page.click("#compare").await;
    page.wait_until(
        "document.querySelector('#comparison table') !== null",
        "the comparison",
    )
    .await;
    page.run(
        "document.querySelector('#comparison').scrollIntoView();",
        Vec::new(),
    )
    .await;
    page.screenshot("compared").await;
    let tables = page
        .eval("[...document.querySelectorAll('#comparison table')].map((t) => [[...t.tHead.rows[0].cells].map((c) => c.textContent), t.tBodies[0].rows.length])")
        .await;
    let tables = tables.as_array().unwrap();
    assert_eq!(
        tables.len(),
        2,
        "the fleet table and the per-robot table: {tables:?}"
    );
    assert_eq!(
        tables[0][0],
        json!(["", "MRPP", "CA", "OCA"]),
        "fleet table header"
    );
    assert_eq!(tables[0][1], 10, "fleet table rows");
    assert_eq!(tables[1][1], 5, "per-robot table: one row per robot");
    let figures = page.eval("[...document.querySelectorAll('#comparison figure')].map((f) => f.querySelectorAll('path.path').length)").await;
    assert_eq!(figures, json!([5, 5, 5]), "three drawings of five paths each");
    let status = page.status().await;
    assert_eq!(status, "Showing the OCA plan of the comparison.");
    let response = page
        .http
        .post(format!("{}/v1/compare", page.base))
        .json(&page.paper_scenario().await)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), 200, "the compare request");
    let comparison: Value = response.json().await.unwrap();
    let first_row = page
        .eval("[...document.querySelector('#comparison table').tBodies[0].rows[0].cells].map((c) => c.textContent)")
        .await;
    let expected: Vec<String> = ["mrpp", "ca", "oca"]
        .iter()
        .map(|a| format!("{:.2}", comparison["total_length"][a].as_f64().unwrap()))
        .collect();
    assert_eq!(
        first_row,
        json!(["total length (m)", expected[0], expected[1], expected[2]]),
        "the fleet table's total lengths"
    );
    assert_paths_match(&page.drawn_paths().await, &comparison["results"]["oca"]);
    page.finish(|_| false).await;
}

#[tokio::test]
async fn labels_of_crowded_robots_do_not_cover_one_another() {
    let Some(mut page) = Page::open("crowded-labels").await else {
        return;
    };
    // Six robots with long ids in a 3 x 2 block, their discs 0.1 m apart: labels at one fixed
    // offset from each start would overlap their neighbours'.
    let robots: Vec<Value> = (0..6)
        .map(|i| {
            let start = [4.0 + 0.5 * (i % 3) as f64, 4.0 + 0.5 * (i / 3) as f64];
            json!({"id": format!("AMR-{:02}", i + 1), "start": start, "goal": [9.0, 1.0 + i as f64],
                   "radius": 0.2, "speed": 1.0})
        })
        .collect();
    let scenario = json!({
        "workspace": {"bounds": {"min": [0.0, 0.0], "max": [10.0, 9.0]}, "obstacles": []},
        "robots": robots,
        "algorithm": "mrpp",
    });
    page.run(
        "const file = new File([arguments[0]], 'crowded.json', { type: 'application/json' });
         const transfer = new DataTransfer();
         transfer.items.add(file);
         window.dispatchEvent(new DragEvent('drop', { dataTransfer: transfer, bubbles: true, cancelable: true }));",
        vec![Value::String(scenario.to_string())],
    )
    .await;
    page.wait_until(
        "document.querySelector('#status').textContent.startsWith('Opened crowded.json')",
        "opening the dropped file",
    )
    .await;
    page.screenshot("crowded").await;
    let boxes = page
        .eval("[...document.querySelectorAll('#map text.robot-label')].map((t) => { const r = t.getBoundingClientRect(); return [t.dataset.robot, r.left, r.top, r.right, r.bottom]; })")
        .await;
    let boxes: Vec<(String, [f64; 4])> = boxes
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            (
                b[0].as_str().unwrap().to_owned(),
                std::array::from_fn(|i| b[i + 1].as_f64().unwrap()),
            )
        })
        .collect();
    assert_eq!(boxes.len(), 6, "one label per robot");
    for (i, (a, p)) in boxes.iter().enumerate() {
        assert!(p[2] > p[0] && p[3] > p[1], "{a}'s label has a size: {p:?}");
        for (b, q) in &boxes[i + 1..] {
            let apart = p[2] <= q[0] || q[2] <= p[0] || p[3] <= q[1] || q[3] <= p[1];
            assert!(apart, "labels {a} {p:?} and {b} {q:?} overlap");
        }
    }
    page.finish(|_| false).await;
}
