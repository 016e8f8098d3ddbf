//! `POST /v1/plan` and `POST /v1/compare`: plan a scenario given inline or by registered map.

use std::sync::Arc;
use std::time::Instant;

use axum::extract::State;
use axum::Json;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::extract::JsonBody;
use crate::api::problem::{ApiError, Problem};
use crate::api::state::AppState;
use crate::comparison::{compare_validated, Comparison};
use crate::deadline::Deadline;
use crate::error::{FieldPath, InvalidInput, PlanError};
use crate::map_hash::map_hash;
use crate::planner::{plan_validated_until, SpaceSource};
use crate::result::PlanResult;
use crate::scenario::{Algorithm, Parameters, Robot, Scenario, Workspace};
use crate::validate::validate_scenario;

/// A planning request: the scenario document with its workspace inline (`workspace`) or
/// registered (`map_id`), and an optional deadline.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// The map, inline. Give either this or `map_id`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<Workspace>,
    /// A map registered with `POST /v1/maps`. Give either this or `workspace`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_id: Option<String>,
    /// At least one robot; at most the server's `FLEETPLAN_MAX_ROBOTS` (500 by default, more is
    /// a 422 `limit-exceeded`).
    #[schema(min_items = 1)]
    pub robots: Vec<Robot>,
    #[serde(default)]
    pub algorithm: Algorithm,
    #[serde(default)]
    pub parameters: Parameters,
    /// Planning deadline, milliseconds, ≥ 1; default and maximum (a larger one is lowered to it)
    /// are server settings. When it passes, the answer is 504 with problem type
    /// `/problems/deadline-exceeded`.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::scenario::integer::optional"
    )]
    #[schema(minimum = 1)]
    pub deadline_ms: Option<u64>,
}

/// Whether the request's graphs came from the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum CacheOutcome {
    /// Every configuration space and visibility graph was cached: no graph was built.
    Hit,
    /// At least one was built for this request (and is cached now).
    Miss,
}

impl CacheOutcome {
    /// `hit` or `miss`, as serialised.
    pub fn name(self) -> &'static str {
        match self {
            CacheOutcome::Hit => "hit",
            CacheOutcome::Miss => "miss",
        }
    }
}

/// The result document with the map it was planned on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlanResponse {
    #[serde(flatten)]
    pub result: PlanResult,
    /// Content hash of the workspace (its `map_id` when registered).
    pub map_hash: String,
    pub cache: CacheOutcome,
}

/// The MRPP / CA / OCA comparison with the map it was planned on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CompareResponse {
    #[serde(flatten)]
    pub comparison: Comparison,
    pub map_hash: String,
    pub cache: CacheOutcome,
}

/// A request resolved into a validated scenario.
struct Resolved {
    scenario: Scenario,
    map_hash: String,
    deadline_ms: Option<u64>,
}

/// Finds the workspace, applies the server limits and validates.
async fn resolve(state: &AppState, request: PlanRequest) -> Result<Resolved, ApiError> {
    let PlanRequest {
        workspace,
        map_id,
        robots,
        algorithm,
        parameters,
        deadline_ms,
    } = request;
    let root = FieldPath::root();
    check_deadline_ms(deadline_ms, &root)?;
    let workspace = match (workspace, map_id) {
        (Some(_), Some(_)) => {
            return Err(ApiError::Invalid(InvalidInput::new(
                root.key("map_id"),
                "give either workspace or map_id, not both",
            )))
        }
        (None, None) => {
            return Err(ApiError::Invalid(InvalidInput::new(
                root.key("workspace"),
                "a workspace or the map_id of a registered map is required",
            )))
        }
        (Some(workspace), None) => workspace,
        (None, Some(id)) => Arc::unwrap_or_clone(state.workspace(&id).await?),
    };
    let config = &state.config;
    if robots.len() > config.max_robots {
        return Err(ApiError::OverLimit(InvalidInput::new(
            root.key("robots"),
            format!(
                "{} robots exceed the server limit of {} per request (FLEETPLAN_MAX_ROBOTS)",
                robots.len(),
                config.max_robots
            ),
        )));
    }
    check_vertex_limit(state, &workspace, &root.key("workspace"))?;
    let scenario = Scenario {
        workspace,
        robots,
        algorithm,
        parameters,
    };
    validate_scenario(&scenario).map_err(ApiError::Invalid)?;
    Ok(Resolved {
        map_hash: map_hash(&scenario.workspace),
        scenario,
        deadline_ms,
    })
}

/// 422 for a `deadline_ms` of 0: a request that may not take any time cannot be planned.
pub fn check_deadline_ms(deadline_ms: Option<u64>, root: &FieldPath) -> Result<(), ApiError> {
    if deadline_ms == Some(0) {
        return Err(ApiError::Invalid(InvalidInput::new(
            root.key("deadline_ms"),
            "must be at least 1 ms, got 0",
        )));
    }
    Ok(())
}

/// 422 when the workspace has more obstacle vertices than the server accepts.
pub fn check_vertex_limit(
    state: &AppState,
    workspace: &Workspace,
    field: &FieldPath,
) -> Result<(), ApiError> {
    let vertices: usize = workspace.obstacles.iter().map(|o| o.vertices.len()).sum();
    let limit = state.config.max_vertices;
    if vertices > limit {
        return Err(ApiError::OverLimit(InvalidInput::new(
            field.key("obstacles"),
            format!(
                "{vertices} obstacle vertices exceed the server limit of {limit} (FLEETPLAN_MAX_VERTICES)"
            ),
        )));
    }
    Ok(())
}

/// A planning failure as the service reports it; `granted_ms` is the request's deadline.
fn planning_error(error: PlanError, granted_ms: u64) -> ApiError {
    match error {
        PlanError::DeadlineExceeded => ApiError::DeadlineExceeded(granted_ms),
        other => ApiError::from(other),
    }
}

fn cache_outcome(missed: bool) -> CacheOutcome {
    if missed {
        CacheOutcome::Miss
    } else {
        CacheOutcome::Hit
    }
}

/// Plan a fleet.
///
/// Plans every robot (MRPP, CA or OCA) and coordinates the fleet as `parameters.coordination`
/// says. Graphs are cached per (map hash, inflation): a repeated map skips graph construction.
#[utoipa::path(
    post,
    path = "/v1/plan",
    tag = "planning",
    request_body = PlanRequest,
    responses(
        (status = 200, description = "The plan", body = PlanResponse),
        (status = 400, description = "Malformed JSON or wrong types", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map_id", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scenario or over a server limit", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Saturated (see Retry-After)", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Deadline exceeded", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn plan(
    State(state): State<AppState>,
    JsonBody(request): JsonBody<PlanRequest>,
) -> Result<Json<PlanResponse>, ApiError> {
    let Resolved {
        scenario,
        map_hash,
        deadline_ms,
    } = resolve(&state, request).await?;
    let span = tracing::info_span!(
        "plan",
        map_hash = %map_hash,
        algorithm = scenario.algorithm.name(),
        robots = scenario.robots.len(),
        planning_ms = tracing::field::Empty,
        cache = tracing::field::Empty,
    );
    let (result, cache, seconds) =
        on_cached_spaces(&state, &map_hash, deadline_ms, move |spaces, deadline| {
            plan_validated_until(&scenario, spaces, deadline)
        })
        .await?;
    state.metrics.observe_planning(result.algorithm.name(), seconds);
    span.record("planning_ms", seconds * 1e3);
    span.record("cache", cache.name());
    span.in_scope(|| tracing::info!("planned"));
    Ok(Json(PlanResponse {
        result,
        map_hash,
        cache,
    }))
}

/// Compare MRPP, CA and OCA.
///
/// Plans the scenario with all three algorithms (everything else as given) and returns the
/// paper-style comparison: lengths and their percentage differences, arrival times, clearances,
/// separation, graph sizes, λ2 and computation times.
#[utoipa::path(
    post,
    path = "/v1/compare",
    tag = "planning",
    request_body = PlanRequest,
    responses(
        (status = 200, description = "The comparison", body = CompareResponse),
        (status = 400, description = "Malformed JSON or wrong types", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map_id", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scenario or over a server limit", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Saturated (see Retry-After)", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Deadline exceeded", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn compare(
    State(state): State<AppState>,
    JsonBody(request): JsonBody<PlanRequest>,
) -> Result<Json<CompareResponse>, ApiError> {
    let Resolved {
        scenario,
        map_hash,
        deadline_ms,
    } = resolve(&state, request).await?;
    let (comparison, cache, _) = on_cached_spaces(&state, &map_hash, deadline_ms, move |spaces, deadline| {
        compare_validated(&scenario, spaces, deadline)
    })
    .await?;
    Ok(Json(CompareResponse {
        comparison,
        map_hash,
        cache,
    }))
}

/// Runs `job` on the planning pool with the map's cached spaces under the request's deadline;
/// returns what it computed, whether the cache missed, and the seconds it took.
pub(crate) async fn on_cached_spaces<T: Send + 'static>(
    state: &AppState,
    map_hash: &str,
    deadline_ms: Option<u64>,
    job: impl FnOnce(&dyn SpaceSource, &Deadline) -> Result<T, PlanError> + Send + 'static,
) -> Result<(T, CacheOutcome, f64), ApiError> {
    let (deadline, granted) = state.deadline(deadline_ms);
    let job_state = state.clone();
    let hash = map_hash.to_owned();
    state
        .run_planning(deadline, granted, move |deadline| {
            let started = Instant::now();
            let spaces = job_state.graphs.source_until(&hash, deadline);
            let value = job(&spaces, deadline).map_err(|error| planning_error(error, granted))?;
            Ok((
                value,
                cache_outcome(spaces.missed()),
                started.elapsed().as_secs_f64(),
            ))
        })
        .await
}
