//! Every error the service answers, mapped once to an RFC 9457 `application/problem+json` body.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::error::{FieldPath, FieldSegment, InvalidInput, PlanError};
use crate::fleet::FleetError;
use crate::store::StoreError;

/// An RFC 9457 problem document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "type": "/problems/validation",
    "title": "The request is not a valid scenario",
    "status": 422,
    "detail": "robots[0].speed: must be a finite speed between 0.001 and 1000 m/s, got -1",
    "pointer": "/robots/0/speed",
    "field": "robots[0].speed"
}))]
pub struct Problem {
    /// A URI reference naming the kind of problem (relative to the service), e.g. `/problems/validation`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Short summary of the kind of problem.
    pub title: String,
    /// HTTP status code.
    pub status: u16,
    /// What went wrong in this request.
    pub detail: String,
    /// JSON pointer (RFC 6901) of the offending field in the request body, when one is to blame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pointer: Option<String>,
    /// The same field in dotted form (`robots[0].speed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// The query parameter (`radius`) or header (`Idempotency-Key`) to blame, when the problem is
    /// not in the body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameter: Option<String>,
    /// `/problems/reservation-conflict`: the active reservations whose space-time touches the
    /// robot's direct route (its start before departure, its path, or its goal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocking: Option<Vec<BlockingReservation>>,
}

/// A reservation in the way of a new one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BlockingReservation {
    pub id: String,
    pub fleet: String,
    /// The robot's id.
    pub robot: String,
}

/// The service's errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// The body is not JSON, or not of the expected shape.
    #[error("{0}")]
    Malformed(InvalidInput),
    /// A query parameter or header is malformed, missing its meaning or given twice.
    #[error("{parameter}: {message}")]
    MalformedParameter { parameter: String, message: String },
    /// A query parameter is well formed but out of its range.
    #[error("{parameter}: {message}")]
    InvalidParameter { parameter: String, message: String },
    /// The body is not `application/json`.
    #[error("expected a JSON body with content type application/json")]
    UnsupportedMediaType,
    /// The `Accept` header allows none of the answer's representations.
    #[error("the Accept header allows neither application/json nor image/svg+xml")]
    NotAcceptable,
    /// The body is larger than the configured limit (bytes).
    #[error("the request body exceeds the limit of {0} bytes")]
    BodyTooLarge(usize),
    /// The document is well formed but breaks a rule of the scenario format.
    #[error("{0}")]
    Invalid(InvalidInput),
    /// The request exceeds a server limit (robots or vertices per request); the input names the
    /// field and the limit.
    #[error("{0}")]
    OverLimit(InvalidInput),
    /// No map is registered under this id.
    #[error("no map is registered with id {0}")]
    UnknownMap(String),
    /// Every planning slot and queue place is taken.
    #[error("all planning workers are busy and the queue is full; retry after {0} s")]
    Saturated(u64),
    /// Planning took longer than the request's deadline (milliseconds).
    #[error("planning did not finish within the deadline of {0} ms")]
    DeadlineExceeded(u64),
    /// The server is shutting down.
    #[error("the server is shutting down")]
    ShuttingDown,
    /// Something failed that is not the client's fault; the detail is logged, not returned.
    #[error("internal error: {0}")]
    Internal(String),
    /// API keys are configured and the request carries no valid one.
    #[error("{0}")]
    Unauthorized(String),
    /// The caller's key belongs to another fleet.
    #[error("{0}")]
    Forbidden(String),
    /// No reservation has this id (or it was pruned).
    #[error("no reservation has id {0}")]
    UnknownReservation(String),
    /// The reservation already ended (completed, cancelled, replaced or expired).
    #[error("{0}")]
    ReservationEnded(String),
    /// No conflict-free plan within the horizon.
    #[error("{detail}")]
    ReservationConflict {
        detail: String,
        blocking: Vec<BlockingReservation>,
    },
    /// The idempotency key was first used with another request.
    #[error("the Idempotency-Key {0:?} was already used with a different request")]
    IdempotencyKeyReused(String),
}

impl ApiError {
    /// A planning failure as the service reports it; `granted_ms` is the request's deadline,
    /// named by a deadline error.
    pub fn from_plan(error: PlanError, granted_ms: u64) -> Self {
        match error {
            PlanError::Invalid(invalid) => ApiError::Invalid(invalid),
            PlanError::Geometry(error) => ApiError::Internal(error.to_string()),
            PlanError::DeadlineExceeded => ApiError::DeadlineExceeded(granted_ms),
            PlanError::LimitExceeded(error) => ApiError::OverLimit(InvalidInput::new(
                FieldPath::root().key("workspace"),
                error.to_string(),
            )),
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(error: StoreError) -> Self {
        match error {
            StoreError::IdempotencyKeyTaken(key) => ApiError::IdempotencyKeyReused(key),
            // Another replica held the map past the wait: busy, try again shortly.
            StoreError::MapBusy(_) => ApiError::Saturated(1),
            other => ApiError::Internal(format!("store: {other}")),
        }
    }
}

impl From<FleetError> for ApiError {
    fn from(error: FleetError) -> Self {
        let robot = FieldPath::root().key("robot");
        match error {
            FleetError::Store(error) => ApiError::from(error),
            FleetError::IdempotencyKeyReused { key } => ApiError::IdempotencyKeyReused(key),
            FleetError::DeadlineExceeded { budget_ms } => ApiError::DeadlineExceeded(budget_ms),
            FleetError::MapFull { active } => ApiError::OverLimit(InvalidInput::new(
                robot,
                format!(
                    "the map already holds {active} active reservations, the server limit \
                     (FLEETPLAN_MAX_RESERVATIONS_PER_MAP); cancel or complete some first"
                ),
            )),
            error @ FleetError::ReplacementElsewhere { .. } => {
                ApiError::Invalid(InvalidInput::new(robot.key("start"), error.to_string()))
            }
            FleetError::Plan(PlanError::Invalid(input)) => ApiError::Invalid(InvalidInput {
                field: request_field(&input.field),
                ..input
            }),
            // The fleet manager reports its deadline errors as `FleetError::DeadlineExceeded`,
            // with the budget; a `Plan` error never holds one.
            FleetError::Plan(PlanError::DeadlineExceeded) => {
                ApiError::Internal("a planning deadline error without its budget".to_owned())
            }
            FleetError::Plan(other) => ApiError::from_plan(other, 0),
            FleetError::Unreachable { cause, .. } => {
                ApiError::Invalid(InvalidInput::new(robot.key("goal"), cause.to_string()))
            }
            FleetError::Conflict { cause, blocking } => ApiError::ReservationConflict {
                detail: cause.to_string(),
                blocking: blocking
                    .into_iter()
                    .map(|reservation| BlockingReservation {
                        id: reservation.id,
                        fleet: reservation.fleet,
                        robot: reservation.robot.id,
                    })
                    .collect(),
            },
            error @ (FleetError::CorruptTrajectory { .. } | FleetError::Answer(_)) => {
                ApiError::Internal(error.to_string())
            }
            error @ (FleetError::ProgressInFuture { .. } | FleetError::ProgressBeforeReservation { .. }) => {
                ApiError::Invalid(InvalidInput::new(FieldPath::root().key("at"), error.to_string()))
            }
            error @ (FleetError::OffRoute { .. } | FleetError::NotAtGoal { .. }) => ApiError::Invalid(
                InvalidInput::new(FieldPath::root().key("position"), error.to_string()),
            ),
            FleetError::UnknownReservation { id } => ApiError::UnknownReservation(id),
            error @ FleetError::AlreadyEnded { .. } => ApiError::ReservationEnded(error.to_string()),
        }
    }
}

/// The request field of a field of a booking's one-robot scenario: `robots[0].x` is `robot.x`,
/// its `departure` is `depart_at`; `workspace` fields belong to the registered map.
fn request_field(field: &FieldPath) -> FieldPath {
    match field.0.as_slice() {
        [FieldSegment::Key(robots), FieldSegment::Index(0), FieldSegment::Key(key), ..]
            if robots == "robots" && key == "departure" =>
        {
            FieldPath::root().key("depart_at")
        }
        [FieldSegment::Key(robots), FieldSegment::Index(0), rest @ ..] if robots == "robots" => {
            let mut segments = vec![FieldSegment::Key("robot".to_owned())];
            segments.extend(rest.iter().cloned());
            FieldPath(segments)
        }
        _ => field.clone(),
    }
}

impl ApiError {
    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::Malformed(_) | ApiError::MalformedParameter { .. } => StatusCode::BAD_REQUEST,
            ApiError::UnsupportedMediaType => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            ApiError::NotAcceptable => StatusCode::NOT_ACCEPTABLE,
            ApiError::BodyTooLarge(_) => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::Invalid(_) | ApiError::InvalidParameter { .. } | ApiError::OverLimit(_) => {
                StatusCode::UNPROCESSABLE_ENTITY
            }
            ApiError::UnknownMap(_) => StatusCode::NOT_FOUND,
            ApiError::Saturated(_) | ApiError::ShuttingDown => StatusCode::SERVICE_UNAVAILABLE,
            ApiError::DeadlineExceeded(_) => StatusCode::GATEWAY_TIMEOUT,
            ApiError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
            ApiError::Unauthorized(_) => StatusCode::UNAUTHORIZED,
            ApiError::Forbidden(_) => StatusCode::FORBIDDEN,
            ApiError::UnknownReservation(_) => StatusCode::NOT_FOUND,
            ApiError::ReservationEnded(_) | ApiError::ReservationConflict { .. } => StatusCode::CONFLICT,
            ApiError::IdempotencyKeyReused(_) => StatusCode::UNPROCESSABLE_ENTITY,
        }
    }

    fn kind_and_title(&self) -> (&'static str, &'static str) {
        match self {
            ApiError::Malformed(_) => (
                "/problems/malformed-request",
                "The request body is not valid JSON of the expected shape",
            ),
            ApiError::MalformedParameter { .. } => (
                "/problems/malformed-request",
                "A query parameter or header of the request is malformed",
            ),
            ApiError::UnsupportedMediaType => (
                "/problems/unsupported-media-type",
                "The request body must be JSON",
            ),
            ApiError::NotAcceptable => (
                "/problems/not-acceptable",
                "No acceptable representation of the answer",
            ),
            ApiError::BodyTooLarge(_) => ("/problems/body-too-large", "The request body is too large"),
            ApiError::Invalid(_) => ("/problems/validation", "The request is not a valid scenario"),
            ApiError::InvalidParameter { .. } => (
                "/problems/validation",
                "A query parameter of the request is out of range",
            ),
            ApiError::OverLimit(_) => ("/problems/limit-exceeded", "The request exceeds a server limit"),
            ApiError::UnknownMap(_) => ("/problems/unknown-map", "No such map"),
            ApiError::Saturated(_) => ("/problems/saturated", "The planner is saturated"),
            ApiError::DeadlineExceeded(_) => {
                ("/problems/deadline-exceeded", "Planning exceeded its deadline")
            }
            ApiError::ShuttingDown => ("/problems/shutting-down", "The server is shutting down"),
            ApiError::Internal(_) => ("/problems/internal", "Internal server error"),
            ApiError::Unauthorized(_) => ("/problems/unauthorized", "A valid API key is required"),
            ApiError::Forbidden(_) => ("/problems/forbidden", "The API key may not act for this fleet"),
            ApiError::UnknownReservation(_) => ("/problems/unknown-reservation", "No such reservation"),
            ApiError::ReservationEnded(_) => {
                ("/problems/reservation-ended", "The reservation has already ended")
            }
            ApiError::ReservationConflict { .. } => (
                "/problems/reservation-conflict",
                "No conflict-free plan among the active reservations",
            ),
            ApiError::IdempotencyKeyReused(_) => (
                "/problems/idempotency-key-reused",
                "The idempotency key belongs to another request",
            ),
        }
    }

    /// The problem document (internal details are not disclosed).
    pub fn problem(&self) -> Problem {
        let (kind, title) = self.kind_and_title();
        let field = match self {
            ApiError::Malformed(input) | ApiError::Invalid(input) | ApiError::OverLimit(input) => {
                Some(&input.field)
            }
            _ => None,
        };
        let detail = match self {
            ApiError::Internal(_) => "the request could not be completed; the error was logged".to_owned(),
            other => other.to_string(),
        };
        Problem {
            kind: kind.to_owned(),
            title: title.to_owned(),
            status: self.status().as_u16(),
            detail,
            pointer: field.map(|field| field.json_pointer()),
            field: field
                .map(|field| field.to_string())
                .filter(|field| !field.is_empty()),
            parameter: match self {
                ApiError::MalformedParameter { parameter, .. }
                | ApiError::InvalidParameter { parameter, .. } => Some(parameter.clone()),
                ApiError::NotAcceptable => Some("Accept".to_owned()),
                _ => None,
            },
            blocking: match self {
                ApiError::ReservationConflict { blocking, .. } => Some(blocking.clone()),
                _ => None,
            },
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if let ApiError::Internal(message) = &self {
            tracing::error!(error = %message, "request failed");
        }
        let retry_after = match self {
            ApiError::Saturated(seconds) => Some(seconds),
            ApiError::ShuttingDown => Some(5),
            _ => None,
        };
        let mut response = problem_response(&self.problem());
        if matches!(self, ApiError::Unauthorized(_)) {
            response.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"fleetplan\""),
            );
        }
        if let Some(seconds) = retry_after {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(seconds));
        }
        response
    }
}

/// `problem` as an `application/problem+json` response with its status.
pub fn problem_response(problem: &Problem) -> Response {
    let status = StatusCode::from_u16(problem.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let body = serde_json::to_vec(problem).unwrap_or_default();
    (
        status,
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        )],
        body,
    )
        .into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_fields_are_named_as_the_request_names_them() {
        let radius = FieldPath::root().key("robots").index(0).key("radius");
        assert_eq!(request_field(&radius).json_pointer(), "/robot/radius");
        let departure = FieldPath::root().key("robots").index(0).key("departure");
        assert_eq!(request_field(&departure).json_pointer(), "/depart_at");
        let margin = FieldPath::root().key("parameters").key("separation_margin");
        assert_eq!(request_field(&margin), margin);
    }

    #[test]
    fn validation_problems_carry_the_pointer_and_field() {
        let field = FieldPath::root().key("robots").index(0).key("speed");
        let problem = ApiError::Invalid(InvalidInput::new(field, "must be > 0")).problem();
        assert_eq!(problem.status, 422);
        assert_eq!(problem.kind, "/problems/validation");
        assert_eq!(problem.pointer.as_deref(), Some("/robots/0/speed"));
        assert_eq!(problem.field.as_deref(), Some("robots[0].speed"));
        assert_eq!(problem.detail, "robots[0].speed: must be > 0");
    }

    #[test]
    fn parameter_problems_name_the_parameter_not_a_pointer() {
        let problem = ApiError::MalformedParameter {
            parameter: "radius".to_owned(),
            message: "invalid float literal".to_owned(),
        }
        .problem();
        assert_eq!(problem.status, 400);
        assert_eq!(problem.kind, "/problems/malformed-request");
        assert_eq!(problem.parameter.as_deref(), Some("radius"));
        assert_eq!((problem.pointer, problem.field), (None, None));
        assert_eq!(problem.detail, "radius: invalid float literal");
        let json = serde_json::to_value(ApiError::UnknownMap("m".into()).problem()).unwrap();
        assert!(json.get("parameter").is_none(), "{json}");
    }

    #[test]
    fn internal_errors_do_not_leak_their_message() {
        let problem = ApiError::Internal("polygon library said X".to_owned()).problem();
        assert_eq!(problem.status, 500);
        assert!(!problem.detail.contains("polygon"));
        assert_eq!(problem.pointer, None);
    }
}
