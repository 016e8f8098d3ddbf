//! The fleet manager's reservations: reserve one robot at a time on a map's shared schedule,
//! list, read, cancel and complete them.

use axum::extract::{Path, RawQuery, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;

use crate::api::arrival::Arrival;
use crate::api::auth::Caller;
use crate::api::extract::{parse_query, JsonBody};
use crate::api::problem::{ApiError, Problem};
use crate::api::reservation_types::{
    document, parse_rfc3339, ListQuery, ReservationDocument, ReservationList, ReservationRequest,
};
use crate::api::routes::plan::check_deadline_ms;
use crate::api::schedule::{book, now_micros, Booked, Booking, IdempotencyKey};
use crate::api::state::AppState;
use crate::error::{FieldPath, InvalidInput};
use crate::store::{Release, ReservationFilter, ReservationStatus, ReservedRobot};

/// Most characters of a fleet name, robot id or idempotency key.
const MAX_NAME: usize = 200;
/// Farthest departure ahead of now, microseconds (one day).
const MAX_DEPARTURE_AHEAD: i64 = 86_400_000_000;
/// How far in the past a departure may lie and still mean "now", microseconds.
const DEPARTURE_TOLERANCE: i64 = 1_000_000;
/// Longest hold at the goal or horizon, seconds (one day).
const MAX_SECONDS: f64 = 86_400.0;

fn invalid(field: FieldPath, message: impl Into<String>) -> ApiError {
    ApiError::Invalid(InvalidInput::new(field, message))
}

fn check_name(value: &str, field: FieldPath) -> Result<(), ApiError> {
    if !crate::scenario::is_valid_name(value) || value.chars().count() > MAX_NAME {
        return Err(invalid(
            field,
            format!(
                "must be a name of 1 to {MAX_NAME} characters, not all white space, without control characters"
            ),
        ));
    }
    Ok(())
}

fn check_seconds(value: Option<f64>, default: f64, field: &str, positive: bool) -> Result<f64, ApiError> {
    let value = value.unwrap_or(default);
    let in_range =
        value.is_finite() && value <= MAX_SECONDS && if positive { value > 0.0 } else { value >= 0.0 };
    if !in_range {
        let bound = if positive { "greater than 0" } else { "at least 0" };
        return Err(invalid(
            FieldPath::root().key(field),
            format!("must be a number of seconds {bound} and at most {MAX_SECONDS}, got {value}"),
        ));
    }
    Ok(value)
}

/// The `Idempotency-Key` header, if any.
fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(value) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let key = value
        .to_str()
        .ok()
        .filter(|key| !key.is_empty() && key.len() <= MAX_NAME)
        .ok_or_else(|| ApiError::MalformedParameter {
            parameter: "Idempotency-Key".to_owned(),
            message: format!("the header must be 1 to {MAX_NAME} visible ASCII characters"),
        })?;
    Ok(Some(key.to_owned()))
}

/// Reserve a robot's route.
///
/// Plans the robot in space and time against every active reservation on the map (all fleets
/// share the floor) and stores the reservation; the answer is sent after the commit is durable.
/// The robot's previous active reservation on this map, if any, is replaced atomically. With an
/// `Idempotency-Key` header a retried request returns the first answer.
#[utoipa::path(
    post,
    path = "/v1/maps/{map_id}/reservations",
    tag = "reservations",
    params(
        ("map_id" = String, Path, description = "Id returned by POST /v1/maps"),
        ("Idempotency-Key" = Option<String>, Header, nullable = false, min_length = 1, max_length = 200, pattern = "^[!-~]([ -~]*[!-~])?$", description = "Makes a retry return the first answer (kept for the server's --idempotency-seconds, default one day); 1 to 200 visible ASCII characters"),
    ),
    request_body = ReservationRequest,
    security((), ("api_key" = [])),
    responses(
        (status = 201, description = "Reserved", body = ReservationDocument, headers(("Location" = String, description = "The reservation's URL"))),
        (status = 400, description = "Malformed JSON or wrong types, or a malformed Idempotency-Key header (`parameter` names it)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and none valid was given", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "The key belongs to another fleet", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "No conflict-free plan within the horizon; `blocking` names the reservations in the way", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid request, or an idempotency key reused with another request", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Saturated (see Retry-After)", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "Deadline exceeded", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn create_reservation(
    State(state): State<AppState>,
    Arrival(arrived): Arrival,
    Path(map_id): Path<String>,
    caller: Caller,
    headers: HeaderMap,
    JsonBody(request): JsonBody<ReservationRequest>,
) -> Result<Response, ApiError> {
    let root = FieldPath::root();
    check_deadline_ms(request.deadline_ms, &root)?;
    check_name(&request.fleet, root.key("fleet"))?;
    caller.may_act_for(&request.fleet)?;
    check_name(&request.robot.id, root.key("robot").key("id"))?;
    let now = now_micros();
    let config = &state.config;
    let idempotency_not_before =
        now - i64::try_from(config.idempotency_seconds.saturating_mul(1_000_000)).unwrap_or(i64::MAX);
    let path = format!("/v1/maps/{map_id}/reservations");
    let idempotency = idempotency_key(&headers)?.map(|key| IdempotencyKey::new(key, &path, &request));
    if let Some(key) = idempotency.clone() {
        let earlier = state
            .with_store("idempotency", move |store| {
                store.idempotency(&key.scope, &key.key, idempotency_not_before)
            })
            .await?;
        if let (Some(record), Some(key)) = (earlier, &idempotency) {
            if record.request_hash != key.request_hash {
                return Err(ApiError::IdempotencyKeyReused(key.key.clone()));
            }
            return Ok(answer(Booked::Replayed {
                status: record.status,
                body: record.body,
            }));
        }
    }
    let depart_at = match &request.depart_at {
        None => None,
        Some(text) => Some(parse_rfc3339(text, root.key("depart_at")).map_err(ApiError::Invalid)?),
    };
    if depart_at.is_some_and(|depart_at| {
        depart_at < now - DEPARTURE_TOLERANCE || depart_at > now + MAX_DEPARTURE_AHEAD
    }) {
        return Err(invalid(
            root.key("depart_at"),
            "must lie between now (one second of tolerance) and one day ahead",
        ));
    }
    let hold_at_goal = check_seconds(
        request.hold_at_goal,
        config.hold_at_goal_seconds,
        "hold_at_goal",
        false,
    )?;
    let horizon = check_seconds(request.horizon, config.horizon_seconds, "horizon", true)?;
    let workspace = state.workspace(&map_id).await?;
    let robot = &request.robot;
    let booking = Booking {
        map_id: map_id.clone(),
        fleet: request.fleet.clone(),
        robot: ReservedRobot {
            id: robot.id.clone(),
            start: robot.start,
            goal: robot.goal,
            radius: robot.radius,
            speed: robot.speed,
        },
        depart_at,
        algorithm: request.algorithm,
        parameters: request.parameters.clone(),
        hold_at_goal,
        horizon,
        idempotency,
        max_active: config.max_reservations_per_map,
        idempotency_not_before,
    };
    let (deadline, granted) = state.deadline(request.deadline_ms, arrived);
    let locked = state.map_locks.lock(&map_id);
    let guard = match deadline.instant() {
        Some(at) => tokio::time::timeout_at(at.into(), locked)
            .await
            .map_err(|_| ApiError::DeadlineExceeded(granted))?,
        None => locked.await,
    };
    let job_state = state.clone();
    let budget = state.memory_budget();
    let outcome = state
        .run_planning(deadline, granted, move |deadline| {
            let _serialised = guard;
            let spaces = job_state.graphs.source_within(&map_id, deadline, budget);
            let store = job_state.store.as_ref();
            book(
                store,
                &job_state.metrics,
                &spaces,
                &workspace,
                booking,
                deadline,
                granted,
            )
        })
        .await;
    if matches!(outcome, Err(ApiError::ReservationConflict { .. })) {
        state.metrics.count_reservation_conflict();
    }
    Ok(answer(outcome?))
}

/// The HTTP answer of a reservation request: 201 with its `Location`, or the replayed first answer.
fn answer(booked: Booked) -> Response {
    let (status, body, location) = match booked {
        Booked::Created { id, body } => (StatusCode::CREATED, body, Some(format!("/v1/reservations/{id}"))),
        Booked::Replayed { status, body } => {
            let id = serde_json::from_str::<ReservationDocument>(&body)
                .ok()
                .map(|document| document.id);
            let status = StatusCode::from_u16(status).unwrap_or(StatusCode::CREATED);
            (status, body, id.map(|id| format!("/v1/reservations/{id}")))
        }
    };
    let mut response = (
        status,
        [(header::CONTENT_TYPE, HeaderValue::from_static("application/json"))],
        body,
    )
        .into_response();
    if let Some(location) = location.and_then(|location| HeaderValue::from_str(&location).ok()) {
        response.headers_mut().insert(header::LOCATION, location);
    }
    response
}

/// List a map's active reservations.
#[utoipa::path(
    get,
    path = "/v1/maps/{map_id}/reservations",
    tag = "reservations",
    params(("map_id" = String, Path, description = "Id returned by POST /v1/maps"), ListQuery),
    security((), ("api_key" = [])),
    responses(
        (status = 200, description = "Active reservations, oldest first", body = ReservationList),
        (status = 400, description = "Malformed query (a parameter given twice, a time filter that is not RFC 3339); `parameter` names it", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and none valid was given", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown map", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn list_reservations(
    State(state): State<AppState>,
    Path(map_id): Path<String>,
    _caller: Caller,
    RawQuery(query): RawQuery,
) -> Result<Json<ReservationList>, ApiError> {
    let query: ListQuery = parse_query(query.as_deref())?;
    let time = |value: &Option<String>, key: &str| {
        value
            .as_deref()
            .map(|text| parse_rfc3339(text, FieldPath::root().key(key)))
            .transpose()
            .map_err(|error| ApiError::MalformedParameter {
                parameter: key.to_owned(),
                message: error.message,
            })
    };
    let filter = ReservationFilter {
        from: time(&query.from, "from")?,
        until: time(&query.until, "until")?,
        map_id: map_id.clone(),
        fleet: query.fleet,
        robot: query.robot,
    };
    state.workspace(&map_id).await?;
    let reservations = state
        .with_store("list", move |store| store.list(&filter, now_micros()))
        .await?;
    Ok(Json(ReservationList {
        reservations: reservations.iter().map(document).collect(),
    }))
}

/// Get a reservation (active or ended, until pruned).
#[utoipa::path(
    get,
    path = "/v1/reservations/{reservation_id}",
    tag = "reservations",
    params(("reservation_id" = String, Path, description = "Id returned when it was made")),
    security((), ("api_key" = [])),
    responses(
        (status = 200, description = "The reservation", body = ReservationDocument),
        (status = 401, description = "API keys are configured and none valid was given", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown reservation", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_reservation(
    State(state): State<AppState>,
    Path(reservation_id): Path<String>,
    _caller: Caller,
) -> Result<Json<ReservationDocument>, ApiError> {
    let id = reservation_id.clone();
    let reservation = state
        .with_store("get", move |store| store.get(&id))
        .await?
        .ok_or(ApiError::UnknownReservation(reservation_id))?;
    Ok(Json(document(&reservation)))
}

/// Cancel a reservation: its space-time is released now.
#[utoipa::path(
    delete,
    path = "/v1/reservations/{reservation_id}",
    tag = "reservations",
    params(("reservation_id" = String, Path, description = "Id returned when it was made")),
    security((), ("api_key" = [])),
    responses(
        (status = 200, description = "Cancelled", body = ReservationDocument),
        (status = 401, description = "API keys are configured and none valid was given", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "The reservation belongs to another fleet", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown reservation", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Already ended", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn cancel_reservation(
    State(state): State<AppState>,
    Path(reservation_id): Path<String>,
    caller: Caller,
) -> Result<Json<ReservationDocument>, ApiError> {
    release(state, reservation_id, caller, ReservationStatus::Cancelled).await
}

/// Complete a reservation: the robot arrived (early), what remains is released now.
#[utoipa::path(
    post,
    path = "/v1/reservations/{reservation_id}/complete",
    tag = "reservations",
    params(("reservation_id" = String, Path, description = "Id returned when it was made")),
    security((), ("api_key" = [])),
    responses(
        (status = 200, description = "Completed", body = ReservationDocument),
        (status = 401, description = "API keys are configured and none valid was given", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "The reservation belongs to another fleet", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown reservation", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Already ended", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn complete_reservation(
    State(state): State<AppState>,
    Path(reservation_id): Path<String>,
    caller: Caller,
) -> Result<Json<ReservationDocument>, ApiError> {
    release(state, reservation_id, caller, ReservationStatus::Completed).await
}

/// Ends a reservation of the caller's fleet, under its map's lock (a replacement in progress on
/// that map finishes first).
async fn release(
    state: AppState,
    reservation_id: String,
    caller: Caller,
    status: ReservationStatus,
) -> Result<Json<ReservationDocument>, ApiError> {
    let id = reservation_id.clone();
    let reservation = state
        .with_store("get", move |store| store.get(&id))
        .await?
        .ok_or_else(|| ApiError::UnknownReservation(reservation_id.clone()))?;
    caller.may_act_for(&reservation.fleet)?;
    let _serialised = state.map_locks.lock(&reservation.map_id).await;
    let id = reservation_id.clone();
    let released = state
        .with_store("release", move |store| store.release(&id, status, now_micros()))
        .await?;
    match released {
        Release::Released(reservation) => Ok(Json(document(&reservation))),
        Release::AlreadyEnded(reservation) => {
            let how = match reservation.status {
                ReservationStatus::Active => "expired",
                ReservationStatus::Completed => "was completed",
                ReservationStatus::Cancelled => "was cancelled",
                ReservationStatus::Replaced => "was replaced",
            };
            Err(ApiError::ReservationEnded(format!(
                "reservation {} already {how}",
                reservation.id
            )))
        }
        Release::NotFound => Err(ApiError::UnknownReservation(reservation_id)),
    }
}
