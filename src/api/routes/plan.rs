//! `POST /v1/plan` and `POST /v1/compare`: plan a scenario given inline or by registered map.

use std::sync::Arc;
use std::time::Instant;

use axum::extract::{RawQuery, State};
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use crate::api::arrival::Arrival;
use crate::api::extract::{parse_query, JsonBody};
use crate::api::negotiate::{Accepted, Representation, SVG};
use crate::api::problem::{ApiError, Problem};
use crate::api::state::AppState;
use crate::comparison::{compare_validated, Comparison};
use crate::deadline::Deadline;
use crate::error::{FieldPath, InvalidInput, PlanError};
use crate::map_hash::map_hash;
use crate::planner::{plan_with, PlanOptions, SpaceSource};
use crate::render::{self, DrawOptions};
use crate::result::{ConfigurationSpaceOutline, PlanResult};
use crate::scenario::{Algorithm, Parameters, Robot, Scenario, Workspace};
use crate::validate::{validate_fleet, validate_scenario};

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
    /// With `?outlines=true` only: the inflated obstacles each group of robots was planned in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub configuration_spaces: Option<Vec<ConfigurationSpaceOutline>>,
}

/// The MRPP / CA / OCA comparison with the map it was planned on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CompareResponse {
    #[serde(flatten)]
    pub comparison: Comparison,
    pub map_hash: String,
    pub cache: CacheOutcome,
}

/// Options of the drawing answered for `Accept: image/svg+xml` (ignored for JSON).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct DrawingQuery {
    /// CA/OCA: also mark the candidate detour waypoints (default false, like the command line
    /// without `--candidates`).
    #[serde(default)]
    pub candidates: bool,
}

/// Options of a plan's answer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlanQuery {
    /// CA/OCA: in the SVG drawing, also mark the candidate detour waypoints (default false, like
    /// the command line without `--candidates`; ignored for JSON).
    #[serde(default)]
    pub candidates: bool,
    /// JSON: also answer `configuration_spaces`, the outlines of the inflated obstacles each
    /// robot was planned in (default false: on large maps they are most of the answer). The SVG
    /// drawing always shows them.
    #[serde(default)]
    pub outlines: bool,
}

/// How to answer: the document, or its drawing with these options.
#[derive(Debug, Clone, Copy)]
struct Answer {
    drawing: Option<DrawOptions>,
    /// JSON of a plan: with the configuration-space outlines.
    outlines: bool,
}

impl Answer {
    fn new(Accepted(representation): Accepted, query: Option<&str>) -> Result<Self, ApiError> {
        let DrawingQuery { candidates } = parse_query(query)?;
        Ok(Self {
            drawing: (representation == Representation::Svg).then_some(DrawOptions { candidates }),
            outlines: false,
        })
    }

    fn for_plan(Accepted(representation): Accepted, query: Option<&str>) -> Result<Self, ApiError> {
        let PlanQuery { candidates, outlines } = parse_query(query)?;
        let drawing = (representation == Representation::Svg).then_some(DrawOptions { candidates });
        Ok(Self {
            outlines: outlines && drawing.is_none(),
            drawing,
        })
    }

    /// `document` as JSON, or `drawing` (made when [`Answer::drawing`] asked for one) as SVG;
    /// either varies with `Accept`.
    fn respond<T: Serialize>(document: T, drawing: Option<String>) -> Response {
        let mut response = match drawing {
            Some(svg) => ([(header::CONTENT_TYPE, HeaderValue::from_static(SVG))], svg).into_response(),
            None => Json(document).into_response(),
        };
        response
            .headers_mut()
            .insert(header::VARY, HeaderValue::from_static("accept"));
        response
    }
}

/// A request checked against the server limits; validated (and its map hashed) later, on the
/// planning pool, by [`validated`].
struct Resolved {
    scenario: Scenario,
    /// The id of the registered map it names (validated when registered); `None` when inline.
    map_id: Option<String>,
    deadline_ms: Option<u64>,
}

/// Finds the workspace and applies the server limits (cheap checks, on the async workers).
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
        (Some(workspace), None) => (Arc::new(workspace), None),
        (None, Some(id)) => (state.workspace(&id).await?, Some(id)),
    };
    let (workspace, map_id) = workspace;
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
    Ok(Resolved {
        scenario,
        map_id,
        deadline_ms,
    })
}

/// Largest `deadline_ms` accepted: the schema's `int64` range (the server's
/// `--max-deadline-ms` then lowers any larger one).
pub const MAX_DEADLINE_MS: u64 = i64::MAX as u64;

/// 422 for a `deadline_ms` of 0 (a request that may not take any time cannot be planned) or
/// beyond [`MAX_DEADLINE_MS`].
pub fn check_deadline_ms(deadline_ms: Option<u64>, root: &FieldPath) -> Result<(), ApiError> {
    match deadline_ms {
        Some(0) => Err(ApiError::Invalid(InvalidInput::new(
            root.key("deadline_ms"),
            "must be at least 1 ms, got 0",
        ))),
        Some(ms) if ms > MAX_DEADLINE_MS => Err(ApiError::Invalid(InvalidInput::new(
            root.key("deadline_ms"),
            format!("must be at most {MAX_DEADLINE_MS} ms, got {ms}"),
        ))),
        _ => Ok(()),
    }
}

/// Validates what was not validated before (a registered map's workspace was, at registration)
/// and names the map: its id, or the hash of the inline workspace. CPU work that grows with the
/// map, so it runs on the planning pool.
fn validated(scenario: Scenario, map_id: Option<String>) -> Result<(Scenario, String), ApiError> {
    match map_id {
        Some(id) => {
            validate_fleet(&scenario).map_err(ApiError::Invalid)?;
            Ok((scenario, id))
        }
        None => {
            validate_scenario(&scenario).map_err(ApiError::Invalid)?;
            let hash = map_hash(&scenario.workspace);
            Ok((scenario, hash))
        }
    }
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
/// With `Accept: image/svg+xml` the answer is the drawing `fleetplan plan --svg` makes; with
/// `?outlines=true` the JSON also carries the inflated obstacles each robot was planned in.
#[utoipa::path(
    post,
    path = "/v1/plan",
    tag = "planning",
    request_body = PlanRequest,
    params(PlanQuery),
    responses(
        (status = 200, description = "The plan, or with `Accept: image/svg+xml` its SVG drawing", content(
            (PlanResponse = "application/json"),
            (String = "image/svg+xml"),
        )),
        (status = 400, description = "Malformed JSON, wrong types or a malformed query parameter", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map_id", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "The Accept header allows neither application/json nor image/svg+xml", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scenario or over a server limit", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Saturated (see Retry-After)", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Deadline exceeded", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn plan(
    State(state): State<AppState>,
    Arrival(arrived): Arrival,
    accepted: Accepted,
    RawQuery(query): RawQuery,
    JsonBody(request): JsonBody<PlanRequest>,
) -> Result<Response, ApiError> {
    let answer = Answer::for_plan(accepted, query.as_deref())?;
    let Resolved {
        scenario,
        map_id,
        deadline_ms,
    } = resolve(&state, request).await?;
    let planned = on_cached_spaces(
        &state,
        deadline_ms,
        arrived,
        move || validated(scenario, map_id),
        move |scenario, spaces, deadline| {
            let result = plan_with(&scenario, PlanOptions::on(spaces).validated().until(deadline))?;
            let drawing = answer
                .drawing
                .map(|options| render::plan_drawing(&scenario, &result, &options, spaces))
                .transpose()?;
            let outlines = answer
                .outlines
                .then(|| render::configuration_space_outlines(&scenario, &result, spaces))
                .transpose()?;
            Ok((result, scenario.robots.len(), drawing, outlines))
        },
    )
    .await?;
    let Planned {
        value: (result, robots, drawing, configuration_spaces),
        map_hash,
        cache,
        seconds,
    } = planned;
    state.metrics.observe_planning(result.algorithm.name(), seconds);
    tracing::info_span!(
        "plan",
        map_hash = %map_hash,
        algorithm = result.algorithm.name(),
        robots,
        planning_ms = seconds * 1e3,
        cache = cache.name(),
    )
    .in_scope(|| tracing::info!("planned"));
    let document = PlanResponse {
        result,
        map_hash,
        cache,
        configuration_spaces,
    };
    Ok(Answer::respond(document, drawing))
}

/// Compare MRPP, CA and OCA.
///
/// Plans the scenario with all three algorithms (everything else as given) and returns the
/// paper-style comparison: lengths and their percentage differences, arrival times, clearances,
/// separation, graph sizes, λ2 and computation times. With `Accept: image/svg+xml` the answer is
/// the drawing `fleetplan compare --svg` makes.
#[utoipa::path(
    post,
    path = "/v1/compare",
    tag = "planning",
    request_body = PlanRequest,
    params(DrawingQuery),
    responses(
        (status = 200, description = "The comparison, or with `Accept: image/svg+xml` its SVG drawing (the three plans side by side)", content(
            (CompareResponse = "application/json"),
            (String = "image/svg+xml"),
        )),
        (status = 400, description = "Malformed JSON, wrong types or a malformed query parameter", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map_id", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "The Accept header allows neither application/json nor image/svg+xml", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scenario or over a server limit", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Saturated (see Retry-After)", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Deadline exceeded", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn compare(
    State(state): State<AppState>,
    Arrival(arrived): Arrival,
    accepted: Accepted,
    RawQuery(query): RawQuery,
    JsonBody(request): JsonBody<PlanRequest>,
) -> Result<Response, ApiError> {
    let answer = Answer::new(accepted, query.as_deref())?;
    let Resolved {
        scenario,
        map_id,
        deadline_ms,
    } = resolve(&state, request).await?;
    let planned = on_cached_spaces(
        &state,
        deadline_ms,
        arrived,
        move || validated(scenario, map_id),
        move |scenario, spaces, deadline| {
            let comparison = compare_validated(&scenario, spaces, deadline)?;
            let drawing = answer
                .drawing
                .map(|options| render::compare::comparison_drawing(&scenario, &comparison, &options))
                .transpose()?;
            Ok((comparison, drawing))
        },
    )
    .await?;
    let (comparison, drawing) = planned.value;
    let document = CompareResponse {
        comparison,
        map_hash: planned.map_hash,
        cache: planned.cache,
    };
    Ok(Answer::respond(document, drawing))
}

/// What [`on_cached_spaces`] computed, on which map, whether the cache missed, and the seconds
/// the job took.
pub(crate) struct Planned<T> {
    pub value: T,
    pub map_hash: String,
    pub cache: CacheOutcome,
    pub seconds: f64,
}

/// Runs `prepare` (validation, hashing: what grows with the input) and then `job` on the planning
/// pool, under the request's deadline (counted from `arrived`) and memory budget, with the cached
/// spaces of the map `prepare` names.
pub(crate) async fn on_cached_spaces<P: Send + 'static, T: Send + 'static>(
    state: &AppState,
    deadline_ms: Option<u64>,
    arrived: Instant,
    prepare: impl FnOnce() -> Result<(P, String), ApiError> + Send + 'static,
    job: impl FnOnce(P, &dyn SpaceSource, &Deadline) -> Result<T, PlanError> + Send + 'static,
) -> Result<Planned<T>, ApiError> {
    let (deadline, granted) = state.deadline(deadline_ms, arrived);
    let job_state = state.clone();
    let budget = state.memory_budget();
    state
        .run_planning_answering_by_deadline(deadline, granted, move |deadline| {
            let (input, map_hash) = prepare()?;
            if deadline.is_expired() {
                return Err(ApiError::DeadlineExceeded(granted));
            }
            let started = Instant::now();
            let spaces = job_state.graphs.source_within(&map_hash, deadline, budget);
            let value = job(input, &spaces, deadline).map_err(|error| ApiError::from_plan(error, granted))?;
            let cache = cache_outcome(spaces.missed());
            Ok(Planned {
                value,
                cache,
                seconds: started.elapsed().as_secs_f64(),
                map_hash,
            })
        })
        .await
}
