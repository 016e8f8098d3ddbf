//! Request and response documents of the reservation endpoints, and their translation from the
//! store's records (integer microseconds) to RFC 3339 times.

use serde::{Deserialize, Serialize};
use time::format_description::well_known::Rfc3339;
use time::OffsetDateTime;
use utoipa::{IntoParams, ToSchema};

use crate::error::{FieldPath, InvalidInput};
use crate::fleet::{micros_of, seconds_between};
use crate::geometry::{distance, Point};
use crate::scenario::{Algorithm, Parameters, PointSchema};
use crate::store::{
    EventKind, Micros, ProgressOutcome, ProgressState, Reservation, ReservationStatus, ScheduleEvent,
};

/// The robot a reservation is for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReservationRobot {
    /// Unique within its fleet; a robot has at most one active reservation per map. Not blank, at
    /// most 200 characters.
    #[schema(
        min_length = 1,
        max_length = 200,
        pattern = "^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\u0000-\\u0020\\u007f-\\u00a0\\u1680\\u2000-\\u200a\\u2028\\u2029\\u202f\\u205f\\u3000][^\\u0000-\\u001f\\u007f-\\u009f]*$"
    )]
    pub id: String,
    /// Inside the map's bounds and free of its inflated obstacles.
    #[schema(value_type = PointSchema)]
    #[serde(deserialize_with = "crate::scenario::point_form::deserialize")]
    pub start: Point,
    /// Inside the map's bounds and free of its inflated obstacles.
    #[schema(value_type = PointSchema)]
    #[serde(deserialize_with = "crate::scenario::point_form::deserialize")]
    pub goal: Point,
    /// Disc radius, metres, 0–1000000 (default 0).
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 1e6, default = 0.0)]
    pub radius: f64,
    /// Cruise speed, metres per second, > 0 (default 1).
    #[serde(default = "default_speed")]
    #[schema(minimum = 0.001, maximum = 1000.0, default = 1.0)]
    pub speed: f64,
}

fn default_speed() -> f64 {
    1.0
}

/// A request to plan one robot into the map's schedule and reserve its route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "fleet": "alpha",
    "robot": {"id": "R1", "start": [0.4, 0.4], "goal": [9.5, 8.5], "radius": 0.2, "speed": 1.0},
    "depart_at": "2026-12-12T20:00:00Z",
    "algorithm": "mrpp",
    "hold_at_goal": 30.0
}))]
pub struct ReservationRequest {
    /// The fleet the robot belongs to (with API keys: the key's fleet). Not blank, at most 200
    /// characters.
    #[schema(
        min_length = 1,
        max_length = 200,
        pattern = "^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\u0000-\\u0020\\u007f-\\u00a0\\u1680\\u2000-\\u200a\\u2028\\u2029\\u202f\\u205f\\u3000][^\\u0000-\\u001f\\u007f-\\u009f]*$"
    )]
    pub fleet: String,
    pub robot: ReservationRobot,
    /// Earliest departure from the start, RFC 3339; default as soon as possible. At most one
    /// second in the past and one day ahead. The departure granted is at least one second after
    /// the request reaches the planner (time to plan, commit and answer); if planning takes
    /// longer than that, it is planned again from a later departure.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(format = DateTime)]
    pub depart_at: Option<String>,
    #[serde(default)]
    pub algorithm: Algorithm,
    /// The scenario parameters (separation margin, inflation, edge costs, search limits).
    #[serde(default)]
    pub parameters: Parameters,
    /// Seconds the robot stays parked at its goal after arriving, an obstacle for everyone else
    /// (and only this long must its goal be clear of the other reservations);
    /// 0–86400; default: the server's `--hold-at-goal-seconds` (30).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 0.0, maximum = 86400.0)]
    pub hold_at_goal: Option<f64>,
    /// Latest arrival, seconds after departure; no conflict-free plan arriving by then is a 409.
    /// Greater than 0 and at most 86400. Default: the server's `--horizon-seconds` (600).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0, maximum = 86400.0)]
    pub horizon: Option<f64>,
    /// Planning deadline, milliseconds, ≥ 1; default and maximum (a larger one is lowered to it)
    /// are server settings.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::scenario::integer::optional"
    )]
    #[schema(minimum = 1)]
    pub deadline_ms: Option<u64>,
}

/// One point of a reserved trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReservedPoint {
    /// Seconds from departure.
    pub t: f64,
    /// The same instant, RFC 3339.
    #[schema(format = DateTime)]
    pub at: String,
    /// Metres.
    pub x: f64,
    pub y: f64,
}

/// Lifecycle of a reservation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReservationState {
    Active,
    Completed,
    Cancelled,
    Replaced,
}

/// A reservation: the robot's space-time on the map. The robot stands at its start from
/// `created_at` to `depart_at`, follows `trajectory`, then stays parked at its goal until
/// `expires_at` (or `released_at`, if that is earlier).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReservationDocument {
    pub id: String,
    pub map_id: String,
    pub fleet: String,
    pub robot: ReservationRobot,
    pub algorithm: Algorithm,
    /// `active` until it expires or is completed, cancelled or replaced.
    pub status: ReservationState,
    #[schema(format = DateTime)]
    pub created_at: String,
    #[schema(format = DateTime)]
    pub depart_at: String,
    #[schema(format = DateTime)]
    pub arrival_at: String,
    #[schema(format = DateTime)]
    pub expires_at: String,
    /// When it was completed, cancelled or replaced; `null` otherwise.
    #[schema(format = DateTime)]
    pub released_at: Option<String>,
    /// Seconds from departure to arrival at the goal.
    pub arrival_time: f64,
    /// Seconds parked at the goal after arrival.
    pub hold_at_goal: f64,
    /// Distance travelled, metres.
    pub length: f64,
    /// Start to goal, waits included.
    pub trajectory: Vec<ReservedPoint>,
    /// The reservation of the same robot that this one replaced, if any.
    pub replaced: Option<String>,
    /// The robot's last progress report that changed this reservation; `null` if none did.
    pub progress: Option<ProgressView>,
    /// Set when another robot's progress report made its route conflict with this one; `null`
    /// otherwise.
    pub at_risk: Option<AtRiskView>,
}

/// What a robot reports doing: `moving` or `waiting` (its route continues), `reached` (at its
/// goal), `stopped` (stays where it is until further notice).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReportedState {
    Moving,
    Waiting,
    Reached,
    Stopped,
}

impl From<ReportedState> for ProgressState {
    fn from(state: ReportedState) -> Self {
        match state {
            ReportedState::Moving => ProgressState::Moving,
            ReportedState::Waiting => ProgressState::Waiting,
            ReportedState::Reached => ProgressState::Reached,
            ReportedState::Stopped => ProgressState::Stopped,
        }
    }
}

impl From<ProgressState> for ReportedState {
    fn from(state: ProgressState) -> Self {
        match state {
            ProgressState::Moving => ReportedState::Moving,
            ProgressState::Waiting => ReportedState::Waiting,
            ProgressState::Reached => ReportedState::Reached,
            ProgressState::Stopped => ReportedState::Stopped,
        }
    }
}

/// What a progress report did to the reservation: `on_time` (within 0.5 s of the reserved
/// trajectory: nothing changed), `shifted` (late or early: the rest of the route moved in time by
/// `delay`), `reached` (the hold at the goal starts at the report; the rest of the route is
/// freed), `stopped` (the robot's disc is reserved where it stands until the reservation is
/// replaced, cancelled or completed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProgressOutcomeName {
    OnTime,
    Shifted,
    Reached,
    Stopped,
}

impl From<ProgressOutcome> for ProgressOutcomeName {
    fn from(outcome: ProgressOutcome) -> Self {
        match outcome {
            ProgressOutcome::OnTime => ProgressOutcomeName::OnTime,
            ProgressOutcome::Shifted => ProgressOutcomeName::Shifted,
            ProgressOutcome::Reached => ProgressOutcomeName::Reached,
            ProgressOutcome::Stopped => ProgressOutcomeName::Stopped,
        }
    }
}

/// A robot's report of where it is, from its fleet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"at": "2026-12-12T20:00:05Z", "position": [3.0, 0.4], "state": "moving"}))]
pub struct ProgressRequest {
    /// When the robot was there, RFC 3339; at most one second ahead of the server's clock and not
    /// before the reservation was made.
    #[schema(format = DateTime)]
    pub at: String,
    /// The robot's centre, metres. `moving`, `waiting`: within the robot's radius (at least
    /// 0.1 m) of the reserved route; `reached`: as near its goal; `stopped`: anywhere.
    #[schema(value_type = PointSchema)]
    #[serde(deserialize_with = "crate::scenario::point_form::deserialize")]
    pub position: Point,
    pub state: ReportedState,
}

/// A progress report as kept in the reservation it changed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ProgressView {
    #[schema(format = DateTime)]
    pub at: String,
    #[schema(value_type = PointSchema)]
    pub position: Point,
    pub state: ReportedState,
    pub outcome: ProgressOutcomeName,
    /// Seconds behind the reserved trajectory at the report (negative: ahead).
    pub delay: f64,
    /// Ids of the other reservations the changed route conflicts with (each marked `at_risk`).
    pub conflicts: Vec<String>,
}

/// Why a reservation is at risk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct AtRiskView {
    /// The reservation whose progress report conflicts with this one.
    pub by: String,
    #[schema(format = DateTime)]
    pub since: String,
}

/// Another reservation a progress report conflicts with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ConflictingReservation {
    pub id: String,
    pub fleet: String,
    /// Its robot's id.
    pub robot: String,
}

/// What a progress report did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ProgressAnswer {
    pub outcome: ProgressOutcomeName,
    /// Seconds behind the reserved trajectory (negative: ahead).
    pub delay: f64,
    /// Active reservations the robot's new space-time comes too close to; each is now marked
    /// `at_risk` (its fleet should re-plan it). Empty when none.
    pub conflicts: Vec<ConflictingReservation>,
    /// The reservation after the report (unchanged when `on_time`).
    pub reservation: ReservationDocument,
}

/// What kind of change an event tells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum EventKindName {
    Granted,
    Replaced,
    Progress,
    AtRisk,
    Released,
    Expired,
}

impl From<EventKind> for EventKindName {
    fn from(kind: EventKind) -> Self {
        match kind {
            EventKind::Granted => EventKindName::Granted,
            EventKind::Replaced => EventKindName::Replaced,
            EventKind::Progress => EventKindName::Progress,
            EventKind::AtRisk => EventKindName::AtRisk,
            EventKind::Released => EventKindName::Released,
            EventKind::Expired => EventKindName::Expired,
        }
    }
}

/// The data of one Server-Sent Event of a map's change stream (its `id:` is `sequence`, its
/// `event:` is `kind`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ScheduleEventDocument {
    /// Position in the map's stream: 1, 2, 3, ... in commit order.
    pub sequence: i64,
    pub kind: EventKindName,
    /// When the change was made (for `expired`, when the time ran out).
    #[schema(format = DateTime)]
    pub at: String,
    /// The reservation as the change left it.
    pub reservation: ReservationDocument,
}

/// The document of a stored event.
pub fn event_document(event: &ScheduleEvent) -> ScheduleEventDocument {
    ScheduleEventDocument {
        sequence: event.sequence,
        kind: event.kind.into(),
        at: rfc3339(event.at),
        reservation: document(&event.reservation),
    }
}

/// Active reservations of a map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReservationList {
    pub reservations: Vec<ReservationDocument>,
}

/// Filters of the reservation list.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// Only this fleet's reservations.
    pub fleet: Option<String>,
    /// Only this robot's (robot id).
    pub robot: Option<String>,
    /// Only reservations still holding space-time at or after this time, RFC 3339.
    #[param(format = DateTime)]
    pub from: Option<String>,
    /// Only reservations made before this time, RFC 3339.
    #[param(format = DateTime)]
    pub until: Option<String>,
}

/// The time `micros` (since the Unix epoch) as RFC 3339 in UTC, to the microsecond.
pub fn rfc3339(micros: Micros) -> String {
    OffsetDateTime::from_unix_timestamp_nanos(i128::from(micros) * 1000)
        .ok()
        .and_then(|time| time.format(&Rfc3339).ok())
        .unwrap_or_default()
}

/// Parses an RFC 3339 time at `field` into microseconds since the epoch.
pub fn parse_rfc3339(text: &str, field: FieldPath) -> Result<Micros, InvalidInput> {
    let time = OffsetDateTime::parse(text, &Rfc3339).map_err(|error| {
        InvalidInput::new(
            field.clone(),
            format!("must be an RFC 3339 time such as 2026-12-12T20:00:00Z: {error}"),
        )
    })?;
    Micros::try_from(time.unix_timestamp_nanos() / 1000)
        .map_err(|_| InvalidInput::new(field, "is out of range"))
}

/// The document of a stored reservation.
pub fn document(reservation: &Reservation) -> ReservationDocument {
    let arrival_at = reservation.depart_at + micros_of(reservation.arrival_time);
    let trajectory: Vec<ReservedPoint> = reservation
        .trajectory
        .iter()
        .map(|point| ReservedPoint {
            t: point.t,
            at: rfc3339(reservation.depart_at + micros_of(point.t)),
            x: point.point.x,
            y: point.point.y,
        })
        .collect();
    let length = reservation
        .trajectory
        .windows(2)
        .map(|pair| distance(pair[0].point, pair[1].point))
        .sum();
    let robot = &reservation.robot;
    ReservationDocument {
        id: reservation.id.clone(),
        map_id: reservation.map_id.clone(),
        fleet: reservation.fleet.clone(),
        robot: ReservationRobot {
            id: robot.id.clone(),
            start: robot.start,
            goal: robot.goal,
            radius: robot.radius,
            speed: robot.speed,
        },
        algorithm: reservation.algorithm,
        status: match reservation.status {
            ReservationStatus::Active => ReservationState::Active,
            ReservationStatus::Completed => ReservationState::Completed,
            ReservationStatus::Cancelled => ReservationState::Cancelled,
            ReservationStatus::Replaced => ReservationState::Replaced,
        },
        created_at: rfc3339(reservation.created_at),
        depart_at: rfc3339(reservation.depart_at),
        arrival_at: rfc3339(arrival_at),
        expires_at: rfc3339(reservation.expires_at),
        released_at: reservation.released_at.map(rfc3339),
        arrival_time: reservation.arrival_time,
        hold_at_goal: seconds_between(arrival_at, reservation.expires_at),
        length,
        trajectory,
        replaced: reservation.replaces.clone(),
        progress: reservation.progress.as_ref().map(|record| ProgressView {
            at: rfc3339(record.at),
            position: record.position,
            state: record.state.into(),
            outcome: record.outcome.into(),
            delay: record.delay,
            conflicts: record.conflicts.clone(),
        }),
        at_risk: reservation.at_risk.as_ref().map(|at_risk| AtRiskView {
            by: at_risk.by.clone(),
            since: rfc3339(at_risk.since),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_round_trip_through_rfc3339_to_the_microsecond() {
        let micros = 1_797_105_600_123_456;
        let text = rfc3339(micros);
        assert_eq!(text, "2026-12-12T20:00:00.123456Z");
        assert_eq!(parse_rfc3339(&text, FieldPath::root()).unwrap(), micros);
        assert_eq!(
            parse_rfc3339("2026-12-12T21:00:00+01:00", FieldPath::root()).unwrap(),
            1_797_105_600_000_000
        );
    }

    #[test]
    fn a_malformed_time_names_its_field() {
        let error = parse_rfc3339("tomorrow", FieldPath::root().key("depart_at")).unwrap_err();
        assert_eq!(error.field.json_pointer(), "/depart_at");
    }
}
