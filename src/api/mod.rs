//! The HTTP service (`fleetplan serve`): axum on tokio. The planning core stays free of HTTP: this
//! layer decodes requests, applies limits, runs planning on the blocking pool with bounded
//! concurrency and a deadline, caches graphs per map hash, and maps every error once to
//! problem+json ([`problem`]).

pub mod auth;
pub mod cache;
pub mod config;
pub mod extract;
pub mod metrics;
pub mod openapi;
pub mod problem;
pub mod request_id;
pub mod reservation_types;
pub mod routes;
pub mod schedule;
pub mod state;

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
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, RequestId, SetRequestIdLayer};
use tower_http::sensitive_headers::SetSensitiveRequestHeadersLayer;
use tower_http::trace::TraceLayer;

pub use config::ServeConfig;
pub use state::AppState;

use problem::{problem_response, ApiError, Problem};

/// The whole application: API routes, documentation, and the layers (request ids, tracing,
/// panic catching, body limit, metrics).
pub fn app(state: AppState) -> Router {
    let (api, _) = openapi::api_router().split_for_parts();
    let body_limit = state.config.body_limit_bytes;
    api.route("/openapi.json", get(routes::docs::openapi))
        .route("/docs", get(routes::docs::index))
        .route("/docs/swagger-ui-bundle.js", get(routes::docs::bundle))
        .route("/docs/swagger-ui.css", get(routes::docs::stylesheet))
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
                }))
                .layer(CatchPanicLayer::custom(panic_response)),
        )
        .with_state(state)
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
/// for load balancers to notice); then the server stops accepting, lets in-flight requests finish
/// and returns. Ended reservations are pruned in the background meanwhile.
pub async fn run(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let flag = state.shutting_down.clone();
    let drain = Duration::from_millis(state.config.shutdown_drain_ms);
    let pruning = tokio::spawn(schedule::prune_periodically(state.clone()));
    let served = axum::serve(listener, app(state))
        .with_graceful_shutdown(async move {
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
    served
}

/// `fleetplan serve`: logs, binds `config.addr` and serves until SIGTERM or ctrl-c.
pub async fn serve(config: ServeConfig) -> anyhow::Result<()> {
    init_tracing(config.log_format);
    let addr = config.addr;
    let state = AppState::new(config)?;
    let listener = TcpListener::bind(addr)
        .await
        .map_err(|error| anyhow::anyhow!("cannot listen on {addr}: {error}"))?;
    tracing::info!(addr = %listener.local_addr()?, "listening");
    run(listener, state, shutdown_signal()).await?;
    Ok(())
}

/// Structured logs on standard error: text, or JSON lines with `LOG_FORMAT=json`; the level from
/// `RUST_LOG` (default `info`).
pub fn init_tracing(format: config::LogFormat) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    let _ = match format {
        config::LogFormat::Json => builder.json().try_init(),
        config::LogFormat::Text => builder.try_init(),
    };
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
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
