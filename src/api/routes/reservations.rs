//! The fleet manager's reservations: reserve one robot at a time on a map's shared schedule,
//! list, read, cancel and complete them.

use std::time::Duration;

use axum::extract::{Path, RawQuery, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;

use crate::api::arrival::Arrival;
use crate::api::auth::Caller;
use crate::api::extract::{parse_query, JsonBody};
use crate::api::problem::{ApiError, Problem};
use crate::api::reservation_types::{
    document, parse_rfc3339, ConflictingReservation, ListQuery, ProgressAnswer, ProgressRequest,
    ReservationDocument, ReservationList, ReservationRequest,
};
use crate::api::routes::plan::check_deadline_ms;
use crate::api::state::AppState;
use crate::error::{FieldPath, InvalidInput};
use crate::fleet::{
    micros_in, AnswerResult, Booked, Booking, IdempotencyKey, ProgressReport, RecordedAnswer,
};
use crate::store::{ReservationFilter, ReservationStatus, ReservedRobot};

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

/// The `Idempotency-Key` header, if any, with `request` to `path`, scoped by its fleet. The body
/// is hashed as its typed re-serialisation, so whitespace and key order do not matter.
fn idempotency_key(
    headers: &HeaderMap,
    path: &str,
    request: &ReservationRequest,
) -> Result<Option<IdempotencyKey>, ApiError> {
    let Some(value) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let key = value
        .to_str()
        .ok()
        .filter(|key| is_idempotency_key(key))
        .ok_or_else(|| ApiError::MalformedParameter {
            parameter: "Idempotency-Key".to_owned(),
            message: format!(
                "the header must be 1 to {MAX_NAME} printable ASCII characters (no tabs), \
                 neither starting nor ending with a space"
            ),
        })?;
    let mut canonical = format!("{path}\n").into_bytes();
    canonical.extend(serde_json::to_vec(request).unwrap_or_default());
    Ok(Some(IdempotencyKey::new(
        request.fleet.clone(),
        key.to_owned(),
        &canonical,
    )))
}

/// Whether `key` is what the OpenAPI document allows: 1 to [`MAX_NAME`] characters of printable
/// ASCII (space included) that neither start nor end with a space (`^[!-~]([ -~]*[!-~])?$`).
/// A header value may also hold tabs, which the pattern excludes.
fn is_idempotency_key(key: &str) -> bool {
    let printable = |byte: &u8| (b' '..=b'~').contains(byte);
    !key.is_empty()
        && key.len() <= MAX_NAME
        && key.bytes().all(|byte| printable(&byte))
        && !key.starts_with(' ')
        && !key.ends_with(' ')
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
    let now = state.clock.now();
    let config = &state.config;
    let idempotency_not_before = now - micros_in(Duration::from_secs(config.idempotency_seconds));
    let path = format!("/v1/maps/{map_id}/reservations");
    let idempotency = idempotency_key(&headers, &path, &request)?;
    if let Some(key) = idempotency.clone() {
        let earlier = state
            .with_fleet(move |fleet| fleet.replay(&key, idempotency_not_before))
            .await?;
        if let Some(earlier) = earlier {
            return Ok(answer(Booked::Replayed(earlier)));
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
            let created = |reservation: &_| -> AnswerResult {
                Ok(RecordedAnswer {
                    status: StatusCode::CREATED.as_u16(),
                    body: serde_json::to_string(&document(reservation))?,
                })
            };
            job_state
                .fleet()
                .book(&spaces, &workspace, booking, deadline, granted, created)
                .map_err(ApiError::from)
        })
        .await;
    if matches!(outcome, Err(ApiError::ReservationConflict { .. })) {
        state.metrics.count_reservation_conflict();
    }
    Ok(answer(outcome?))
}

/// The HTTP answer of a reservation request: 201 with its `Location`, or the replayed first answer.
fn answer(booked: Booked) -> Response {
    let (answer, id) = match booked {
        Booked::Created {
            reservation_id,
            answer,
        } => (answer, Some(reservation_id)),
        Booked::Replayed(answer) => {
            let id = serde_json::from_str::<ReservationDocument>(&answer.body)
                .ok()
                .map(|document| document.id);
            (answer, id)
        }
    };
    let status = StatusCode::from_u16(answer.status).unwrap_or(StatusCode::CREATED);
    let (body, location) = (answer.body, id.map(|id| format!("/v1/reservations/{id}")));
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
    let reservations = state.with_fleet(move |fleet| fleet.list(&filter)).await?;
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

/// Report a robot's progress.
///
/// The robot's fleet says where the robot is and what it is doing; the service compares that
/// with the reservation. On time (within 0.5 s): nothing changes. Late or early: the rest of the
/// route moves in time by the delay. `reached`: the hold at the goal starts now, freeing the rest
/// of the route (or holding the goal longer when late). `stopped`: the robot's disc is reserved
/// where it stands until the reservation is replaced, cancelled or completed. The robot's report
/// is what the schedule follows, so its reservation changes either way; every other active
/// reservation its new space-time comes too close to is listed in `conflicts` and marked
/// `at_risk`. Each change is kept in the stored reservation and sent on the map's event stream.
#[utoipa::path(
    post,
    path = "/v1/reservations/{reservation_id}/progress",
    tag = "reservations",
    params(("reservation_id" = String, Path, description = "Id returned when it was made")),
    request_body = ProgressRequest,
    security((), ("api_key" = [])),
    responses(
        (status = 200, description = "What the report changed (`outcome`), and the reservations now at risk", body = ProgressAnswer),
        (status = 400, description = "Malformed JSON or wrong types", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and none valid was given", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "The reservation belongs to another fleet", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "Unknown reservation", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Already ended", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A time not in RFC 3339, ahead of the server's clock or before the reservation (`at`); a position off the route or, for `reached`, away from the goal (`position`)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Another replica holds the map's schedule (see Retry-After)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn report_progress(
    State(state): State<AppState>,
    Path(reservation_id): Path<String>,
    caller: Caller,
    JsonBody(request): JsonBody<ProgressRequest>,
) -> Result<Json<ProgressAnswer>, ApiError> {
    let report = ProgressReport {
        at: parse_rfc3339(&request.at, FieldPath::root().key("at")).map_err(ApiError::Invalid)?,
        position: request.position,
        state: request.state.into(),
    };
    let reservation = callers_reservation(&state, &reservation_id, &caller).await?;
    let _serialised = state.map_locks.lock(&reservation.map_id).await;
    let map_id = reservation.map_id;
    let progressed = state
        .with_fleet(move |fleet| fleet.report_progress(&map_id, &reservation_id, report))
        .await?;
    Ok(Json(ProgressAnswer {
        outcome: progressed.outcome.into(),
        delay: progressed.delay,
        conflicts: progressed
            .conflicts
            .iter()
            .map(|conflict| ConflictingReservation {
                id: conflict.id.clone(),
                fleet: conflict.fleet.clone(),
                robot: conflict.robot.id.clone(),
            })
            .collect(),
        reservation: document(&progressed.reservation),
    }))
}

/// The reservation `reservation_id`, if it belongs to the caller's fleet.
async fn callers_reservation(
    state: &AppState,
    reservation_id: &str,
    caller: &Caller,
) -> Result<crate::store::Reservation, ApiError> {
    let id = reservation_id.to_owned();
    let reservation = state
        .with_store("get", move |store| store.get(&id))
        .await?
        .ok_or_else(|| ApiError::UnknownReservation(reservation_id.to_owned()))?;
    caller.may_act_for(&reservation.fleet)?;
    Ok(reservation)
}

/// Ends a reservation of the caller's fleet, under its map's lock (a replacement in progress on
/// that map finishes first).
async fn release(
    state: AppState,
    reservation_id: String,
    caller: Caller,
    status: ReservationStatus,
) -> Result<Json<ReservationDocument>, ApiError> {
    let reservation = callers_reservation(&state, &reservation_id, &caller).await?;
    let _serialised = state.map_locks.lock(&reservation.map_id).await;
    let map_id = reservation.map_id;
    let released = state
        .with_fleet(move |fleet| fleet.release(&map_id, &reservation_id, status))
        .await?;
    Ok(Json(document(&released)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn idempotency_hashes_ignore_formatting_but_not_content() {
        let request: ReservationRequest = serde_json::from_str(
            r#"{"fleet": "alpha", "robot": {"id": "R1", "start": [1, 1], "goal": [2, 2]}}"#,
        )
        .unwrap();
        let same: ReservationRequest =
            serde_json::from_str(r#"{"robot":{"goal":[2,2],"start":[1,1],"id":"R1"},"fleet":"alpha"}"#)
                .unwrap();
        let mut headers = HeaderMap::new();
        headers.insert("idempotency-key", HeaderValue::from_static("k"));
        let key = |path: &str, request: &ReservationRequest| {
            idempotency_key(&headers, path, request).unwrap().unwrap()
        };
        let path = "/v1/maps/m/reservations";
        assert_eq!(key(path, &request), key(path, &same));
        assert_eq!(
            (key(path, &request).scope, key(path, &request).key),
            ("alpha".into(), "k".into())
        );
        let mut other = request.clone();
        other.robot.goal.x = 3.0;
        assert_ne!(key(path, &request).request_hash, key(path, &other).request_hash);
        assert_ne!(
            key(path, &request).request_hash,
            key("/v1/maps/n/reservations", &request).request_hash
        );
        assert_eq!(idempotency_key(&HeaderMap::new(), path, &request).unwrap(), None);
    }
}
