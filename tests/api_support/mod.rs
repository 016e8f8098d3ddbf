//! Helpers of `tests/api.rs`: the real service on an ephemeral port of 127.0.0.1, a real HTTP
//! client, and a check of every response against the committed OpenAPI document.

use std::net::SocketAddr;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use fleetplan::api::{AppState, ServeConfig};
use fleetplan::fleet::{Clock, SystemClock};
use reqwest::header::{HeaderMap, CONTENT_TYPE};
use reqwest::{Method, RequestBuilder};
use serde_json::{json, Value};
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// The committed OpenAPI document (`openapi/openapi.json`), as text.
pub fn committed_openapi() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json");
        std::fs::read_to_string(path).expect("openapi/openapi.json is committed")
    })
}

fn openapi_document() -> &'static Value {
    static DOCUMENT: OnceLock<Value> = OnceLock::new();
    DOCUMENT.get_or_init(|| serde_json::from_str(committed_openapi()).expect("openapi/openapi.json is JSON"))
}

/// The documented response of `method` `template` with `status`: its content type and schema (of
/// the content type `essence` when several are documented, else the only one).
fn documented_response(
    template: &str,
    method: &Method,
    status: u16,
    essence: &str,
) -> Option<(String, Value)> {
    let document = openapi_document();
    let operation = document
        .pointer(&format!(
            "/paths/{}/{}",
            escape_pointer(template),
            method.as_str().to_ascii_lowercase()
        ))
        .unwrap_or_else(|| panic!("{method} {template} is not in openapi/openapi.json"));
    let response = operation.pointer(&format!("/responses/{status}"))?;
    let content = response["content"]
        .as_object()
        .unwrap_or_else(|| panic!("{method} {template} {status}: no documented content"));
    let (content_type, media) = content
        .get_key_value(essence)
        .or_else(|| content.iter().next())
        .unwrap_or_else(|| panic!("{method} {template} {status}: no documented content"));
    Some((content_type.clone(), media["schema"].clone()))
}

fn escape_pointer(segment: &str) -> String {
    segment.replace('~', "~0").replace('/', "~1")
}

/// A validator for `schema` (a `$ref` into the document's components, or an inline schema),
/// resolved against the document's `components`.
pub fn validator(schema: &Value) -> jsonschema::Validator {
    let mut root = schema.clone();
    root["components"] = openapi_document()["components"].clone();
    jsonschema::draft202012::new(&root)
        .unwrap_or_else(|error| panic!("schema {schema} does not compile: {error}"))
}

/// A validator for the component schema `name`.
pub fn component_validator(name: &str) -> jsonschema::Validator {
    assert!(
        openapi_document()["components"]["schemas"].get(name).is_some(),
        "no component schema {name}"
    );
    validator(&json!({ "$ref": format!("#/components/schemas/{name}") }))
}

fn assert_valid(validator: &jsonschema::Validator, instance: &Value, what: &str) {
    let errors: Vec<String> = validator
        .iter_errors(instance)
        .map(|error| format!("{} at {}", error, error.instance_path()))
        .collect();
    assert!(
        errors.is_empty(),
        "{what}: the body does not match its schema in openapi/openapi.json:\n{}\nbody: {}",
        errors.join("\n"),
        truncate(&instance.to_string())
    );
}

fn truncate(text: &str) -> &str {
    let mut end = text.len().min(2000);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    &text[..end]
}

/// A received response: status, headers and body (parsed when it is JSON).
#[derive(Debug)]
pub struct Reply {
    pub status: u16,
    pub headers: HeaderMap,
    pub text: String,
    pub json: Value,
}

impl Reply {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers.get(name).and_then(|value| value.to_str().ok())
    }

    pub fn content_type(&self) -> &str {
        self.header("content-type").unwrap_or("")
    }

    /// Asserts a problem+json answer with `status` and problem `type` `kind`; returns the document.
    #[track_caller]
    pub fn assert_problem(&self, status: u16, kind: &str) -> &Value {
        assert_eq!(self.status, status, "status; body: {}", truncate(&self.text));
        assert_eq!(self.content_type(), "application/problem+json", "content type");
        assert_eq!(self.json["type"], kind, "problem type; body: {}", self.text);
        assert_eq!(self.json["status"], status, "problem status field");
        for field in ["title", "detail"] {
            assert!(
                self.json[field].as_str().is_some_and(|text| !text.is_empty()),
                "problem {field} missing: {}",
                self.text
            );
        }
        &self.json
    }
}

/// The service running in this process on 127.0.0.1, port chosen by the system.
pub struct Server {
    pub addr: SocketAddr,
    /// The server's own state (shared with it: its caches and counters are the live ones).
    pub state: AppState,
    pub client: reqwest::Client,
    shutdown: Option<oneshot::Sender<()>>,
    task: Option<JoinHandle<std::io::Result<()>>>,
}

impl Server {
    pub async fn start(config: ServeConfig) -> Self {
        Self::start_with_clock(config, Arc::new(SystemClock)).await
    }

    /// [`start`](Self::start) with the schedule on `clock`.
    pub async fn start_with_clock(config: ServeConfig, clock: Arc<dyn Clock>) -> Self {
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let state = AppState::with_clock(config, clock).unwrap();
        let (shutdown, signal) = oneshot::channel::<()>();
        let task = tokio::spawn(fleetplan::api::run(listener, state.clone(), async move {
            let _ = signal.await;
        }));
        let client = reqwest::Client::builder()
            .no_proxy()
            .timeout(Duration::from_secs(60))
            .build()
            .unwrap();
        Self {
            addr,
            state,
            client,
            shutdown: Some(shutdown),
            task: Some(task),
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.addr)
    }

    /// Starts graceful shutdown (the server stops accepting and finishes in-flight requests).
    pub fn begin_shutdown(&mut self) {
        if let Some(shutdown) = self.shutdown.take() {
            let _ = shutdown.send(());
        }
    }

    /// Waits (at most `limit`) for the server task to return after shutdown.
    pub async fn join(&mut self, limit: Duration) -> std::io::Result<()> {
        let task = self.task.take().expect("joined once");
        tokio::time::timeout(limit, task)
            .await
            .expect("the server stops within the limit")
            .expect("the server task does not panic")
    }

    pub async fn get(&self, template: &str, path: &str) -> Reply {
        self.send(Some(template), self.client.get(self.url(path))).await
    }

    pub async fn post_json(&self, template: &str, path: &str, body: &Value) -> Reply {
        self.send(Some(template), self.client.post(self.url(path)).json(body))
            .await
    }

    /// Sends `request` and checks the response against the OpenAPI document: for a documented
    /// path (`template`, e.g. `/v1/maps/{map_id}`) its status must be documented there, with the
    /// documented content type and a body matching the documented schema; for an undocumented
    /// path (`None`) a problem+json body must match the `Problem` schema.
    pub async fn send(&self, template: Option<&str>, request: RequestBuilder) -> Reply {
        let request = request.build().unwrap();
        let method = request.method().clone();
        let response = self.client.execute(request).await.expect("the server answers");
        let status = response.status().as_u16();
        let headers = response.headers().clone();
        let text = response.text().await.expect("a readable body");
        let content_type = headers
            .get(CONTENT_TYPE)
            .and_then(|value| value.to_str().ok())
            .unwrap_or("")
            .to_owned();
        let essence = content_type.split(';').next().unwrap_or("").trim().to_owned();
        let json = if essence.ends_with("json") {
            serde_json::from_str(&text)
                .unwrap_or_else(|error| panic!("{method} {template:?} {status}: body is not JSON: {error}"))
        } else {
            Value::Null
        };
        let what = format!("{method} {} {status}", template.unwrap_or("(undocumented path)"));
        match template {
            Some(template) => {
                let (documented_type, schema) = documented_response(template, &method, status, &essence)
                    .unwrap_or_else(|| {
                        panic!("{what}: status not documented in openapi/openapi.json; body: {text}")
                    });
                assert_eq!(essence, documented_type, "{what}: content type");
                let instance = if essence.ends_with("json") {
                    json.clone()
                } else {
                    Value::String(text.clone())
                };
                assert_valid(&validator(&schema), &instance, &what);
            }
            None => {
                if essence == "application/problem+json" {
                    assert_valid(&component_validator("Problem"), &json, &what);
                }
            }
        }
        Reply {
            status,
            headers,
            text,
            json,
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.begin_shutdown();
        if let Some(task) = self.task.take() {
            task.abort();
        }
    }
}

/// A configuration for tests: the defaults on 127.0.0.1:0, changed by `change`.
pub fn config(change: impl FnOnce(&mut ServeConfig)) -> ServeConfig {
    let mut config = ServeConfig::for_tests();
    change(&mut config);
    config
}

/// A scenario as a planning request body (inline workspace) with extra top-level fields.
pub fn plan_body(scenario: &fleetplan::Scenario, extra: Value) -> Value {
    let mut body = serde_json::to_value(scenario).unwrap();
    if let (Some(body), Some(extra)) = (body.as_object_mut(), extra.as_object()) {
        for (key, value) in extra {
            body.insert(key.clone(), value.clone());
        }
    }
    body
}
