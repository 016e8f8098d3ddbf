//! Prometheus metrics (prometheus-client): requests by route and status, latency histograms,
//! planning time by algorithm, the graph cache's hits, misses, entries and weight, and the
//! reservations: active ones, conflicts and store latency by operation.

use std::sync::Mutex;
use std::time::Instant;

use axum::extract::{MatchedPath, Request, State};
use axum::http::Method;
use axum::middleware::Next;
use axum::response::Response;
use prometheus_client::encoding::text::encode;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{exponential_buckets, Histogram};
use prometheus_client::registry::Registry;

use super::cache::GraphCache;
use super::state::AppState;
use crate::fleet::StoreLatency;

#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RequestLabels {
    route: String,
    method: String,
    status: u16,
}

#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RouteLabels {
    route: String,
}

#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct OperationLabels {
    operation: String,
}

#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct AlgorithmLabels {
    algorithm: String,
}

fn latency_histogram() -> Histogram {
    Histogram::new(exponential_buckets(0.000_25, 2.0, 18))
}

/// Store operations take microseconds to milliseconds.
fn store_histogram() -> Histogram {
    Histogram::new(exponential_buckets(0.000_01, 2.0, 20))
}

/// The service's metrics and their registry.
#[derive(Debug)]
pub struct Metrics {
    registry: Mutex<Registry>,
    requests: Family<RequestLabels, Counter>,
    latency: Family<RouteLabels, Histogram, fn() -> Histogram>,
    planning: Family<AlgorithmLabels, Histogram, fn() -> Histogram>,
    cache_hits: Counter,
    cache_misses: Counter,
    cache_entries: Gauge,
    cache_bytes: Gauge,
    rejected: Counter,
    store: Family<OperationLabels, Histogram, fn() -> Histogram>,
    reservations_active: Gauge,
    reservation_conflicts: Counter,
}

impl StoreLatency for Metrics {
    /// Records one store operation `operation` that took `elapsed`.
    fn observe(&self, operation: &'static str, elapsed: std::time::Duration) {
        self.store
            .get_or_create(&OperationLabels {
                operation: operation.to_owned(),
            })
            .observe(elapsed.as_secs_f64());
    }
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

impl Metrics {
    pub fn new() -> Self {
        let metrics = Self {
            registry: Mutex::new(Registry::with_prefix("fleetplan")),
            requests: Family::default(),
            latency: Family::new_with_constructor(latency_histogram),
            planning: Family::new_with_constructor(latency_histogram),
            cache_hits: Counter::default(),
            cache_misses: Counter::default(),
            cache_entries: Gauge::default(),
            cache_bytes: Gauge::default(),
            rejected: Counter::default(),
            store: Family::new_with_constructor(store_histogram),
            reservations_active: Gauge::default(),
            reservation_conflicts: Counter::default(),
        };
        {
            let mut registry = metrics.registry.lock().unwrap_or_else(|p| p.into_inner());
            registry.register(
                "http_requests",
                "HTTP requests by route, method and status",
                metrics.requests.clone(),
            );
            registry.register(
                "http_request_duration_seconds",
                "HTTP request latency by route, seconds",
                metrics.latency.clone(),
            );
            registry.register(
                "planning_duration_seconds",
                "Planning time by algorithm (graphs, search, coordination), seconds",
                metrics.planning.clone(),
            );
            registry.register(
                "graph_cache_hits",
                "Graph cache lookups that found the space",
                metrics.cache_hits.clone(),
            );
            registry.register(
                "graph_cache_misses",
                "Graph cache lookups that built the space",
                metrics.cache_misses.clone(),
            );
            registry.register(
                "graph_cache_entries",
                "Spaces held in the graph cache",
                metrics.cache_entries.clone(),
            );
            registry.register(
                "graph_cache_weight_bytes",
                "Estimated bytes held in the graph cache",
                metrics.cache_bytes.clone(),
            );
            registry.register(
                "planning_rejected",
                "Planning requests answered 503 because every worker and queue place was taken",
                metrics.rejected.clone(),
            );
            registry.register(
                "store_seconds",
                "Reservation store operations by operation, seconds",
                metrics.store.clone(),
            );
            registry.register(
                "reservations_active",
                "Reservations holding space-time now, all maps",
                metrics.reservations_active.clone(),
            );
            registry.register(
                "reservation_conflicts",
                "Reservation requests answered 409: no conflict-free plan within the horizon",
                metrics.reservation_conflicts.clone(),
            );
        }
        metrics
    }

    /// Records one planning run of `algorithm` that took `seconds`.
    pub fn observe_planning(&self, algorithm: &str, seconds: f64) {
        self.planning
            .get_or_create(&AlgorithmLabels {
                algorithm: algorithm.to_owned(),
            })
            .observe(seconds);
    }

    pub fn count_rejection(&self) {
        self.rejected.inc();
    }

    pub fn set_active_reservations(&self, count: u64) {
        self.reservations_active
            .set(i64::try_from(count).unwrap_or(i64::MAX));
    }

    pub fn count_reservation_conflict(&self) {
        self.reservation_conflicts.inc();
    }

    /// The Prometheus text exposition, with the cache figures read now.
    pub fn render(&self, cache: &GraphCache) -> String {
        let (entries, bytes) = cache.usage();
        self.cache_entries.set(i64::try_from(entries).unwrap_or(i64::MAX));
        self.cache_bytes.set(i64::try_from(bytes).unwrap_or(i64::MAX));
        self.cache_hits
            .inc_by(cache.hits().saturating_sub(self.cache_hits.get()));
        self.cache_misses
            .inc_by(cache.misses().saturating_sub(self.cache_misses.get()));
        let mut text = String::new();
        let registry = self.registry.lock().unwrap_or_else(|p| p.into_inner());
        if encode(&mut text, &registry).is_err() {
            text.clear();
        }
        text
    }
}

/// The `method` label: the standard methods by name, anything a client invents as `other`, so
/// the number of series stays bounded.
fn method_label(method: &Method) -> &'static str {
    const KNOWN: [Method; 9] = [
        Method::GET,
        Method::HEAD,
        Method::POST,
        Method::PUT,
        Method::DELETE,
        Method::CONNECT,
        Method::OPTIONS,
        Method::TRACE,
        Method::PATCH,
    ];
    KNOWN
        .iter()
        .find(|known| *known == method)
        .map_or("other", Method::as_str)
}

/// Middleware: counts every request by matched route (its template; `other` when no route
/// matched), method ([`method_label`]) and status, and times it.
pub async fn track_requests(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "other".to_owned(), |path| path.as_str().to_owned());
    let method = method_label(request.method()).to_owned();
    let started = Instant::now();
    let response = next.run(request).await;
    let metrics = &state.metrics;
    metrics
        .requests
        .get_or_create(&RequestLabels {
            route: route.clone(),
            method,
            status: response.status().as_u16(),
        })
        .inc();
    metrics
        .latency
        .get_or_create(&RouteLabels { route })
        .observe(started.elapsed().as_secs_f64());
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invented_methods_share_one_label() {
        assert_eq!(method_label(&Method::POST), "POST");
        assert_eq!(method_label(&Method::PATCH), "PATCH");
        let invented = Method::from_bytes(b"M00001X").unwrap();
        assert_eq!(method_label(&invented), "other");
    }
}
