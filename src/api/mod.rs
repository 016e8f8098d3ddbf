//! The HTTP service (`fleetplan serve`): axum on tokio. The planning core stays free of HTTP: this
//! layer decodes requests, applies limits, runs planning on the blocking pool with bounded
//! concurrency and a deadline, caches graphs per map hash, and maps every error once to
//! problem+json ([`problem`]).

pub(crate) mod arrival;
pub(crate) mod auth;
pub(crate) mod cache;
pub(crate) mod config;
pub(crate) mod extract;
pub(crate) mod metrics;
pub(crate) mod negotiate;
pub(crate) mod openapi;
pub(crate) mod problem;
pub(crate) mod request_id;
pub(crate) mod reservation_types;
pub(crate) mod routes;
pub(crate) mod server;
pub(crate) mod state;

use std::any::Any;
use std::future::Future;
use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::extract::DefaultBodyLimit;
use axum::http::{header, Request, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{middleware, Router};
use tokio::net::TcpListener;
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::classify::ServerErrorsFailureClass;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, RequestId, SetRequestIdLayer};
use tower_http::sensitive_headers::SetSensitiveRequestHeadersLayer;
use tower_http::trace::TraceLayer;

pub use config::ServeConfig;
pub use openapi::openapi_json;
pub use routes::workbench::{Asset, ASSETS as WORKBENCH_ASSETS, INDEX as WORKBENCH_INDEX};
pub use state::AppState;

use problem::{problem_response, ApiError, Problem};

/// The whole application: API routes, documentation, the browser workbench, and the layers (request ids, tracing,
/// panic catching, body limit, metrics).
pub fn app(state: AppState) -> Router {
    let (api, _) = openapi::api_router().split_for_parts();
    let body_limit = state.config.body_limit_bytes;
    api.route("/openapi.json", get(routes::docs::openapi))
        .route("/docs", get(routes::docs::index))
        .route("/docs/swagger-ui-bundle.js", get(routes::docs::bundle))
        .route("/docs/swagger-ui.css", get(routes::docs::stylesheet))
        .merge(routes::workbench::router())
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(middleware::from_fn_with_state(state.clone(), metrics::track_requests))
        .layer(DefaultBodyLimit::max(body_limit))
        .layer(
            ServiceBuilder::new()
                .layer(SetSensitiveRequestHeadersLayer::new([header::AUTHORIZATION]))
                .layer(middleware::from_fn(request_id::screen))
                .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
                .layer(PropagateRequestIdLayer::x_request_id())
                .layer(TraceLayer::new_for_http().make_span_with(|request: &Request<_>| {
                    let id = request
                        .extensions()
                        .get::<RequestId>()
                        .and_then(|id| id.header_value().to_str().ok())
                        .unwrap_or("-");
                    let span = tracing::info_span!("request", method = %request.method(), uri = %request.uri(), request_id = %id);
                    if let Some(refused) = request.extensions().get::<request_id::RefusedRequestId>() {
                        span.in_scope(|| {
                            tracing::warn!(
                                refused_length = refused.length,
                                "the client's x-request-id is not 1 to 128 characters of [A-Za-z0-9._:-]; using a generated one"
                            )
                        });
                    }
                    span
                }).on_failure(log_failure))
                .layer(CatchPanicLayer::custom(panic_response)),
        )
        .layer(middleware::from_fn(arrival::stamp))
        .with_state(state)
}

/// A failed response in the logs: refusals (503: saturated, shutting down, not ready) are the
/// service protecting itself and go to WARN; other server errors to ERROR.
fn log_failure(class: ServerErrorsFailureClass, latency: Duration, _span: &tracing::Span) {
    let latency_ms = latency.as_secs_f64() * 1e3;
    match class {
        ServerErrorsFailureClass::StatusCode(status) if status == StatusCode::SERVICE_UNAVAILABLE => {
            tracing::warn!(status = status.as_u16(), latency_ms, "request refused");
        }
        other => tracing::error!(classification = %other, latency_ms, "response failed"),
    }
}

async fn not_found() -> Response {
    problem_response(&Problem {
        kind: "/problems/not-found".to_owned(),
        title: "No such resource".to_owned(),
        status: StatusCode::NOT_FOUND.as_u16(),
        detail: "no route matches this path; see /openapi.json".to_owned(),
        pointer: None,
        field: None,
        parameter: None,
        blocking: None,
    })
}

async fn method_not_allowed() -> Response {
    problem_response(&Problem {
        kind: "/problems/method-not-allowed".to_owned(),
        title: "Method not allowed".to_owned(),
        status: StatusCode::METHOD_NOT_ALLOWED.as_u16(),
        detail: "this path does not accept that method; see /openapi.json".to_owned(),
        pointer: None,
        field: None,
        parameter: None,
        blocking: None,
    })
}

/// A handler panicked: logged, answered 500 without internals.
fn panic_response(panic: Box<dyn Any + Send + 'static>) -> Response {
    let message = panic
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| panic.downcast_ref::<&str>().copied())
        .unwrap_or("(no message)");
    ApiError::Internal(format!("handler panicked: {message}")).into_response()
}

/// Serves `state` on `listener` until `shutdown` completes. From then on `/readyz` answers 503
/// while everything else is served normally for `shutdown_drain_ms` of the configuration (time
/// for load balancers to notice); then the server stops accepting, closes idle connections, lets
/// in-flight requests finish (for at most the largest deadline and one second more) and returns.
/// Ended reservations are pruned in the background meanwhile. Connections get the configured
/// header-read, body-read and idle timeouts and the connection limit ([`server`]).
pub async fn run(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let flag = state.shutting_down.clone();
    let config = &state.config;
    let drain = Duration::from_millis(config.shutdown_drain_ms);
    let limits = server::ConnectionLimits {
        header_read_timeout: Duration::from_millis(config.header_read_timeout_ms),
        body_read_timeout: Duration::from_millis(config.body_read_timeout_ms),
        idle_timeout: Duration::from_millis(config.idle_timeout_ms),
        max_connections: config.max_connections,
        shutdown_grace: Duration::from_millis(config.max_deadline_ms) + Duration::from_secs(1),
    };
    let pruning = tokio::spawn(prune_periodically(state.clone()));
    let expiries = tokio::spawn(record_expiries_periodically(state.clone()));
    let served = server::serve_connections(listener, app(state), limits, async move {
        shutdown.await;
        flag.store(true, Ordering::Relaxed);
        if !drain.is_zero() {
            tracing::info!(
                drain_ms = drain.as_millis() as u64,
                "shutting down: not ready, still serving"
            );
            tokio::time::sleep(drain).await;
        }
        tracing::info!("shutting down: finishing in-flight requests");
    })
    .await;
    pruning.abort();
    expiries.abort();
    served
}

/// Every `prune_interval_seconds`, deletes reservations ended more than `retention_seconds` ago
/// and idempotency answers older than `idempotency_seconds`, in short batches on the blocking
/// pool (requests never wait for it).
async fn prune_periodically(state: AppState) {
    let config = state.config.clone();
    let mut ticks = tokio::time::interval(Duration::from_secs(config.prune_interval_seconds.max(1)));
    ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let retention = Duration::from_secs(config.retention_seconds);
    let idempotency = Duration::from_secs(config.idempotency_seconds);
    loop {
        ticks.tick().await;
        match state
            .with_fleet(move |fleet| fleet.prune(retention, idempotency))
            .await
        {
            Ok(0) => {}
            Ok(rows) => tracing::info!(rows, "pruned ended reservations and old idempotency answers"),
            Err(error) => tracing::warn!(%error, "pruning failed; retrying at the next interval"),
        }
    }
}

/// How often the expiries of reservations are recorded in their maps' change streams.
const EXPIRY_INTERVAL: Duration = Duration::from_secs(1);

/// Every [`EXPIRY_INTERVAL`], records an `expired` event for each reservation whose time ran out,
/// on the blocking pool (with several replicas, each records the rows the others are not).
async fn record_expiries_periodically(state: AppState) {
    let mut ticks = tokio::time::interval(EXPIRY_INTERVAL);
    ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        ticks.tick().await;
        if let Err(error) = state.with_fleet(|fleet| fleet.record_expiries()).await {
            tracing::warn!(%error, "recording expiries failed; retrying at the next interval");
        }
    }
}

/// `fleetplan serve`: logs, binds `config.addr` and serves until SIGTERM or ctrl-c.
pub async fn serve(config: ServeConfig) -> anyhow::Result<()> {
    init_tracing(config.log_format);
    let addr = config.addr;
    let state = AppState::new(config)?;
    log_configuration(&state);
    let listener = TcpListener::bind(addr)
        .await
        .map_err(|error| anyhow::anyhow!("cannot listen on {addr}: {error}"))?;
    tracing::info!(addr = %listener.local_addr()?, "listening");
    run(listener, state, shutdown_signal()).await?;
    Ok(())
}

/// One start-up line with the effective configuration (never a key), and a warning when the
/// reservation endpoints are open to anyone.
pub fn log_configuration(state: &AppState) {
    let config = &state.config;
    let keys = state.keys.enabled();
    tracing::info!(
        db = %crate::store::postgres::redacted(&config.db),
        planning_workers = config.planning_workers,
        planning_queue = config.planning_queue,
        default_deadline_ms = config.default_deadline_ms,
        max_deadline_ms = config.max_deadline_ms,
        body_limit_bytes = config.body_limit_bytes,
        max_robots = config.max_robots,
        max_vertices = config.max_vertices,
        request_memory_mib = config.request_memory_mib,
        cache_mib = config.cache_mib,
        max_maps = config.max_maps,
        max_connections = config.max_connections,
        header_read_timeout_ms = config.header_read_timeout_ms,
        body_read_timeout_ms = config.body_read_timeout_ms,
        idle_timeout_ms = config.idle_timeout_ms,
        shutdown_drain_ms = config.shutdown_drain_ms,
        api_keys = if keys { "on" } else { "off" },
        "configuration"
    );
    if !keys {
        tracing::warn!(
            "no API keys configured (FLEETPLAN_API_KEYS, FLEETPLAN_API_KEYS_FILE): map registration \
             and every reservation endpoint are open to anyone who can reach the server"
        );
    }
}

/// Structured logs on standard error: text, or JSON lines with `LOG_FORMAT=json`; the level from
/// `RUST_LOG` (default `info`). Text has ANSI colours only when standard error is a terminal.
pub fn init_tracing(format: config::LogFormat) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    let _ = match format {
        config::LogFormat::Json => builder.json().try_init(),
        config::LogFormat::Text => builder
            .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
            .try_init(),
    };
}

/// Resolves on ctrl-c or SIGTERM. The SIGTERM handler is installed when this is called, before
/// the first request is served: a signal that arrives before the future is first polled is not
/// lost (it would otherwise kill the process without draining).
fn shutdown_signal() -> impl Future<Output = ()> {
    #[cfg(unix)]
    let terminate = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate());
    async move {
        let ctrl_c = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        #[cfg(unix)]
        let terminate = async {
            match terminate {
                Ok(mut signal) => {
                    signal.recv().await;
                }
                Err(_) => std::future::pending::<()>().await,
            }
        };
        #[cfg(not(unix))]
        let terminate = std::future::pending::<()>();
        tokio::select! {
            () = ctrl_c => {},
            () = terminate => {},
        }
    }
}
