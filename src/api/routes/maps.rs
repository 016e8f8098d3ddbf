//! The map registry: `POST /v1/maps`, `GET /v1/maps/{map_id}` and its roadmap for drawing,
//! `GET /v1/maps/{map_id}/graph`.

use std::sync::Arc;

use axum::extract::{Path, RawQuery, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::plan::{check_vertex_limit, on_cached_spaces, CacheOutcome};
use crate::api::arrival::Arrival;
use crate::api::auth::Caller;
use crate::api::extract::{parse_query, JsonBody};
use crate::api::problem::{ApiError, Problem};
use crate::api::state::AppState;
use crate::error::{FieldPath, Number};
use crate::geometry::cspace::ARC_SEGMENTS;
use crate::map_hash::map_hash;
use crate::scenario::{Bounds, Workspace};
use crate::validate::{validate_workspace, MAX_LENGTH};

/// A registered map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MapSummary {
    /// Content hash of the canonical workspace; the same map written differently (vertex start,
    /// orientation, key or obstacle order) has the same id.
    pub map_id: String,
    pub bounds: Bounds,
    /// Number of obstacles.
    pub obstacles: usize,
    /// Number of obstacle vertices.
    pub vertices: usize,
}

/// A registered map with its workspace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MapDocument {
    pub map_id: String,
    pub workspace: Workspace,
}

/// Which configuration space's roadmap to return.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct GraphQuery {
    /// Robot radius, metres, 0–1000000 (default 0).
    #[serde(default)]
    #[param(minimum = 0.0, maximum = 1e6)]
    pub radius: f64,
    /// Extra inflation (OCA's safety distance), metres, 0–1000000 (default 0).
    #[serde(default)]
    #[param(minimum = 0.0, maximum = 1e6)]
    pub safety_distance: f64,
    /// Segments per full circle of the round joins, 4–1024 (default 32).
    #[serde(default = "default_arc_segments")]
    #[param(minimum = 4, maximum = 1024)]
    pub arc_segments: u32,
}

fn default_arc_segments() -> u32 {
    32
}

/// The visibility graph of one configuration space of a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MapGraph {
    pub map_id: String,
    /// Obstacles inflated by this much, metres (radius + safety distance).
    pub inflation: f64,
    pub arc_segments: u32,
    /// Corner positions, metres; edges index into this list.
    #[schema(value_type = Vec<[f64; 2]>)]
    pub vertices: Vec<crate::geometry::Point>,
    /// Undirected edges as vertex index pairs.
    pub edges: Vec<[usize; 2]>,
    pub cache: CacheOutcome,
}

fn summary(map_id: String, workspace: &Workspace) -> MapSummary {
    MapSummary {
        map_id,
        bounds: workspace.bounds,
        obstacles: workspace.obstacles.len(),
        vertices: workspace.obstacles.iter().map(|o| o.vertices.len()).sum(),
    }
}

/// Register a map.
///
/// Validates the workspace and keeps it under its content hash. Registering the same map again
/// returns the same id (200); a new one answers 201 with a `Location` header. Validation and
/// hashing run on the planning pool under the default deadline, so they can be refused (503)
/// or cut short (504) like planning.
#[utoipa::path(
    post,
    path = "/v1/maps",
    tag = "maps",
    request_body = Workspace,
    security((), ("api_key" = [])),
    responses(
        (status = 201, description = "Registered", body = MapSummary),
        (status = 200, description = "Already registered", body = MapSummary),
        (status = 401, description = "API keys are configured and none valid was given (maps are stored in the database)", body = Problem, content_type = "application/problem+json"),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid workspace or over a server limit", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Saturated (see Retry-After)", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Deadline exceeded while the map was validated", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn register_map(
    State(state): State<AppState>,
    Arrival(arrived): Arrival,
    _caller: Caller,
    JsonBody(workspace): JsonBody<Workspace>,
) -> Result<Response, ApiError> {
    check_vertex_limit(&state, &workspace, &FieldPath::root())?;
    let (deadline, granted) = state.deadline(None, arrived);
    let (workspace, map_id) = state
        .run_planning_answering_by_deadline(deadline, granted, move |deadline| {
            validate_workspace(&workspace, &FieldPath::root()).map_err(ApiError::Invalid)?;
            if deadline.is_expired() {
                return Err(ApiError::DeadlineExceeded(granted));
            }
            let map_id = map_hash(&workspace);
            Ok((workspace, map_id))
        })
        .await?;
    let body = summary(map_id.clone(), &workspace);
    let workspace = Arc::new(workspace);
    let (id, stored, now) = (map_id.clone(), workspace.clone(), state.clock.now());
    let existed = state
        .with_store("save_map", move |store| {
            let existed = store.load_map(&id)?.is_some();
            if !existed {
                store.save_map(&id, &stored, now)?;
            }
            Ok(existed)
        })
        .await?;
    state.maps.insert(map_id.clone(), workspace);
    let status = if existed {
        StatusCode::OK
    } else {
        StatusCode::CREATED
    };
    Ok((
        status,
        [(header::LOCATION, format!("/v1/maps/{map_id}"))],
        Json(body),
    )
        .into_response())
}

/// Get a registered map.
#[utoipa::path(
    get,
    path = "/v1/maps/{map_id}",
    tag = "maps",
    params(("map_id" = String, Path, description = "Id returned by POST /v1/maps")),
    responses(
        (status = 200, description = "The map", body = MapDocument),
        (status = 404, description = "Unknown map", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_map(
    State(state): State<AppState>,
    Path(map_id): Path<String>,
) -> Result<Json<MapDocument>, ApiError> {
    let workspace = state.workspace(&map_id).await?;
    Ok(Json(MapDocument {
        map_id,
        workspace: Arc::unwrap_or_clone(workspace),
    }))
}

/// Get a map's roadmap.
///
/// The visibility graph of the map's configuration space for a robot of `radius` (plus
/// `safety_distance`), for inspection and drawing; built once and cached like the planners' graphs.
#[utoipa::path(
    get,
    path = "/v1/maps/{map_id}/graph",
    tag = "maps",
    params(("map_id" = String, Path, description = "Id returned by POST /v1/maps"), GraphQuery),
    responses(
        (status = 200, description = "The roadmap", body = MapGraph),
        (status = 400, description = "Malformed query (a value of the wrong type, a parameter given twice); `parameter` names it", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A parameter out of range; `parameter` names it", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Saturated (see Retry-After)", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Deadline exceeded while the graph was built", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_graph(
    State(state): State<AppState>,
    Arrival(arrived): Arrival,
    Path(map_id): Path<String>,
    RawQuery(query): RawQuery,
) -> Result<Json<MapGraph>, ApiError> {
    let query: GraphQuery = parse_query(query.as_deref())?;
    let workspace = state.workspace(&map_id).await?;
    let inflation = query.radius + query.safety_distance;
    for (key, value) in [
        ("radius", query.radius),
        ("safety_distance", query.safety_distance),
    ] {
        if !(value.is_finite() && (0.0..=MAX_LENGTH).contains(&value)) {
            return Err(ApiError::InvalidParameter {
                parameter: key.to_owned(),
                message: format!(
                    "must be a finite distance between 0 and {MAX_LENGTH} m, got {}",
                    Number(value)
                ),
            });
        }
    }
    if !ARC_SEGMENTS.contains(&query.arc_segments) {
        return Err(ApiError::InvalidParameter {
            parameter: "arc_segments".to_owned(),
            message: format!(
                "must be between {} and {}, got {}",
                ARC_SEGMENTS.start(),
                ARC_SEGMENTS.end(),
                query.arc_segments
            ),
        });
    }
    let arc_segments = query.arc_segments;
    let planned = on_cached_spaces(
        &state,
        None,
        arrived,
        move || Ok((workspace, map_id)),
        move |workspace, spaces, deadline| {
            let space = spaces.prepared_space(workspace.as_ref(), inflation, arc_segments)?;
            let (graph, _) = space.visibility_graph_until(deadline)?;
            let edges: Vec<[usize; 2]> = graph.edges().map(|(a, b)| [a, b]).collect();
            Ok((graph.corners().to_vec(), edges))
        },
    )
    .await?;
    let (vertices, edges) = planned.value;
    Ok(Json(MapGraph {
        map_id: planned.map_hash,
        inflation,
        arc_segments,
        vertices,
        edges,
        cache: planned.cache,
    }))
}
