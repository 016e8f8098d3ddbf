//! The fleet manager's schedule: reserving one robot at a time against every active reservation
//! of its map. Requests on one map are serialised by a per-map lock held from reading the active
//! reservations until the new one is committed, so no two acknowledged reservations conflict;
//! different maps proceed in parallel, and reads (which go to the store directly) never wait for
//! a plan in progress.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use sha2::{Digest, Sha256};
use tokio::sync::OwnedMutexGuard;

use super::metrics::Metrics;
use super::problem::{ApiError, BlockingReservation};
use super::reservation_types::{document, micros_of, seconds_between, ReservationRequest};
use crate::coordination::motion::{Motion, TimedPoint};
use crate::coordination::safe_intervals::MovingDisc;
use crate::deadline::Deadline;
use crate::error::{FieldPath, FieldSegment, InvalidInput, PlanError};
use crate::planner::schedule::{schedule_robot, ScheduleError};
use crate::planner::SpaceSource;
use crate::scenario::{Algorithm, Parameters, Robot, Scenario, Workspace};
use crate::store::{
    IdempotencyRecord, Micros, Reservation, ReservationStatus, ReservationStore, ReservedRobot, StoreError,
};

/// The current time in microseconds since the Unix epoch.
pub fn now_micros() -> Micros {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |elapsed| {
        Micros::try_from(elapsed.as_micros()).unwrap_or(Micros::MAX)
    })
}

/// One lock per map id. Entries stay for the process's life: one small lock per map ever
/// reserved on, and maps are bounded by the registry.
#[derive(Debug, Default)]
pub struct MapLocks {
    locks: Mutex<HashMap<String, Arc<tokio::sync::Mutex<()>>>>,
}

impl MapLocks {
    /// Waits for exclusive use of `map_id`'s schedule.
    pub async fn lock(&self, map_id: &str) -> OwnedMutexGuard<()> {
        let lock = {
            let mut locks = self.locks.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            locks.entry(map_id.to_owned()).or_default().clone()
        };
        lock.lock_owned().await
    }
}

/// An `Idempotency-Key` with the request it came with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IdempotencyKey {
    pub scope: String,
    pub key: String,
    /// Hex SHA-256 of the request (path and canonical body).
    pub request_hash: String,
}

impl IdempotencyKey {
    /// The key of `request` to `path`, scoped by its fleet. The body is hashed as its typed
    /// re-serialisation, so whitespace and key order do not matter.
    pub fn new(key: String, path: &str, request: &ReservationRequest) -> Self {
        let mut hasher = Sha256::new();
        hasher.update(path.as_bytes());
        hasher.update(b"\n");
        hasher.update(serde_json::to_vec(request).unwrap_or_default());
        let request_hash = hasher
            .finalize()
            .iter()
            .map(|byte| format!("{byte:02x}"))
            .collect();
        Self {
            scope: request.fleet.clone(),
            key,
            request_hash,
        }
    }
}

/// A validated reservation request.
#[derive(Debug, Clone)]
pub struct Booking {
    pub map_id: String,
    pub fleet: String,
    pub robot: ReservedRobot,
    /// Earliest departure; `None`: as soon as possible. The departure granted is at least
    /// [`DEPARTURE_LEAD`] after planning starts.
    pub depart_at: Option<Micros>,
    pub algorithm: Algorithm,
    pub parameters: Parameters,
    /// Seconds parked at the goal after arrival.
    pub hold_at_goal: f64,
    /// Latest arrival after departure, seconds.
    pub horizon: f64,
    pub idempotency: Option<IdempotencyKey>,
    /// Replayed idempotency answers older than this are ignored.
    pub idempotency_not_before: Micros,
    /// Most active reservations on the map (the robot's own replaced one not counted).
    pub max_active: usize,
}

/// What a reservation request produced.
#[derive(Debug, Clone, PartialEq)]
pub enum Booked {
    /// A new reservation; `body` is its JSON document (also kept for idempotent replays).
    Created { id: String, body: String },
    /// The first answer to the same idempotency key.
    Replayed { status: u16, body: String },
}

/// Runs `operation` on the store and records its latency under `name`.
pub fn timed<T>(
    metrics: &Metrics,
    name: &str,
    operation: impl FnOnce() -> Result<T, StoreError>,
) -> Result<T, ApiError> {
    let started = Instant::now();
    let outcome = operation();
    metrics.observe_store(name, started.elapsed().as_secs_f64());
    outcome.map_err(ApiError::from)
}

/// Plans and stores `booking` (call under the map's lock, off the async workers): replays an
/// earlier answer to its idempotency key, or plans the robot against every other active
/// reservation of the map (its own previous one excluded: the new one replaces it) and commits.
pub fn book(
    store: &dyn ReservationStore,
    metrics: &Metrics,
    spaces: &dyn SpaceSource,
    workspace: &Workspace,
    booking: Booking,
    deadline: &Deadline,
    granted_ms: u64,
) -> Result<Booked, ApiError> {
    if let Some(key) = &booking.idempotency {
        let earlier = timed(metrics, "idempotency", || {
            store.idempotency(&key.scope, &key.key, booking.idempotency_not_before)
        })?;
        if let Some(record) = earlier {
            if record.request_hash != key.request_hash {
                return Err(ApiError::IdempotencyKeyReused(key.key.clone()));
            }
            return Ok(Booked::Replayed {
                status: record.status,
                body: record.body,
            });
        }
    }
    let mut attempts = 0;
    let (reservation, now) = loop {
        let now = now_micros();
        if let Some(reservation) = plan_booking(
            store, metrics, spaces, workspace, &booking, now, deadline, granted_ms,
        )? {
            break (reservation, now);
        }
        attempts += 1;
        if attempts == PLANNING_ATTEMPTS {
            return Err(ApiError::DeadlineExceeded(granted_ms));
        }
    };
    let body = serde_json::to_string(&document(&reservation))
        .map_err(|error| ApiError::Internal(error.to_string()))?;
    let record = booking.idempotency.map(|key| IdempotencyRecord {
        scope: key.scope,
        key: key.key,
        request_hash: key.request_hash,
        status: 201,
        body: body.clone(),
        created_at: now,
        expired_before: booking.idempotency_not_before,
    });
    timed(metrics, "insert", || {
        store.insert(&reservation, reservation.replaces.as_deref(), record.as_ref())
    })?;
    Ok(Booked::Created {
        id: reservation.id,
        body,
    })
}

/// How far ahead of the request a departure is set at the earliest, microseconds: time to plan,
/// commit and answer before the robot is due to leave.
const DEPARTURE_LEAD: Micros = 1_000_000;
/// Time kept for the commit and the answer after planning, microseconds.
const COMMIT_ALLOWANCE: Micros = 200_000;
/// Plans tried when planning outlasts the departure lead (the departure is then moved on).
const PLANNING_ATTEMPTS: usize = 3;

/// Plans `booking` at `now` against the map's other active reservations. `None` when planning
/// took so long that the robot could no longer leave at the planned departure (the caller plans
/// again from a later now); errors for conflicts and bad requests.
#[allow(clippy::too_many_arguments)]
fn plan_booking(
    store: &dyn ReservationStore,
    metrics: &Metrics,
    spaces: &dyn SpaceSource,
    workspace: &Workspace,
    booking: &Booking,
    now: Micros,
    deadline: &Deadline,
    granted_ms: u64,
) -> Result<Option<Reservation>, ApiError> {
    let depart_at = booking.depart_at.unwrap_or(now).max(now + DEPARTURE_LEAD);
    let active = timed(metrics, "active_on_map", || {
        store.active_on_map(&booking.map_id, now)
    })?;
    let (own, others): (Vec<&Reservation>, Vec<&Reservation>) = active.iter().partition(|reservation| {
        reservation.fleet == booking.fleet && reservation.robot.id == booking.robot.id
    });
    if others.len() >= booking.max_active {
        return Err(ApiError::OverLimit(InvalidInput::new(
            FieldPath::root().key("robot"),
            format!(
                "the map already holds {} active reservations, the server limit \
                 (FLEETPLAN_MAX_RESERVATIONS_PER_MAP); cancel or complete some first",
                others.len()
            ),
        )));
    }
    if let Some(previous) = own.first() {
        check_replacement_start(previous, &booking.robot, now)?;
    }
    let margin = booking.parameters.separation_margin;
    let booked: Vec<MovingDisc> = others
        .iter()
        .map(|reservation| booked_disc(reservation, now, margin))
        .collect::<Result<_, _>>()?;
    let departure = seconds_between(now, depart_at);
    let robot = &booking.robot;
    let scenario = Scenario {
        workspace: workspace.clone(),
        robots: vec![Robot {
            id: robot.id.clone(),
            start: robot.start,
            goal: robot.goal,
            radius: robot.radius,
            speed: robot.speed,
            departure,
        }],
        algorithm: booking.algorithm,
        parameters: booking.parameters.clone(),
    };
    let scheduled = schedule_robot(&scenario, spaces, &booked, departure + booking.horizon, deadline)
        .map_err(|error| schedule_error(error, &others, granted_ms))?;
    if now_micros() + COMMIT_ALLOWANCE > depart_at {
        return Ok(None);
    }
    let trajectory: Vec<TimedPoint> = scheduled
        .plan
        .trajectory
        .iter()
        .map(|point| TimedPoint {
            t: (point.t - departure).max(0.0),
            point: crate::geometry::Point::new(point.x, point.y),
        })
        .collect();
    let arrival_time = trajectory.last().map_or(0.0, |point| point.t);
    Ok(Some(Reservation {
        id: uuid::Uuid::new_v4().to_string(),
        map_id: booking.map_id.clone(),
        fleet: booking.fleet.clone(),
        robot: booking.robot.clone(),
        algorithm: scenario.algorithm,
        created_at: now,
        depart_at,
        trajectory,
        arrival_time,
        expires_at: depart_at + micros_of(arrival_time + booking.hold_at_goal),
        status: ReservationStatus::Active,
        released_at: None,
        replaces: own.first().map(|previous| previous.id.clone()),
        separation_margin: margin,
    }))
}

/// A replacement must start where the robot is: its previous reservation's position now (its
/// start before it left, its goal once arrived), within the robot's radius. Otherwise the rest of
/// the old route would be released while the robot may still be driving it.
fn check_replacement_start(
    previous: &Reservation,
    robot: &ReservedRobot,
    now: Micros,
) -> Result<(), ApiError> {
    let position = booked_disc(previous, now, previous.separation_margin)?
        .motion
        .position(0.0);
    let tolerance = robot.radius.max(1e-3);
    if crate::geometry::distance(position, robot.start) <= tolerance {
        return Ok(());
    }
    Err(ApiError::Invalid(InvalidInput::new(
        FieldPath::root().key("robot").key("start"),
        format!(
            "robot {} is at [{:.3}, {:.3}] now according to its active reservation {}; a \
             replacement must start within {tolerance} m of there (or cancel that one first)",
            robot.id, position.x, position.y, previous.id
        ),
    )))
}

/// A granted reservation as the planner sees it: seconds from `now`, gone when it ends. Its disc
/// grows by what its own separation margin exceeds `margin` (the new robot's), so every pair keeps
/// the larger of their two margins.
fn booked_disc(reservation: &Reservation, now: Micros, margin: f64) -> Result<MovingDisc, ApiError> {
    let offset = seconds_between(now, reservation.depart_at);
    let points: Vec<TimedPoint> = reservation
        .trajectory
        .iter()
        .map(|point| TimedPoint {
            t: point.t + offset,
            point: point.point,
        })
        .collect();
    let motion = Motion::new(points).ok_or_else(|| {
        ApiError::Internal(format!(
            "stored reservation {} has no valid trajectory",
            reservation.id
        ))
    })?;
    Ok(MovingDisc {
        motion,
        radius: reservation.robot.radius + (reservation.separation_margin - margin).max(0.0),
        until: seconds_between(now, reservation.ends_at()),
    })
}

fn schedule_error(error: ScheduleError, others: &[&Reservation], granted_ms: u64) -> ApiError {
    match error {
        ScheduleError::Plan(PlanError::DeadlineExceeded) => ApiError::DeadlineExceeded(granted_ms),
        ScheduleError::Plan(PlanError::Invalid(input)) => ApiError::Invalid(InvalidInput {
            field: request_field(&input.field),
            ..input
        }),
        ScheduleError::Plan(other) => ApiError::from(other),
        ScheduleError::Unreachable(reason) => ApiError::Invalid(InvalidInput::new(
            FieldPath::root().key("robot").key("goal"),
            reason,
        )),
        ScheduleError::Conflict { reason, blocking } => ApiError::ReservationConflict {
            detail: reason,
            blocking: blocking
                .into_iter()
                .filter_map(|index| others.get(index))
                .map(|reservation| BlockingReservation {
                    id: reservation.id.clone(),
                    fleet: reservation.fleet.clone(),
                    robot: reservation.robot.id.clone(),
                })
                .collect(),
        },
    }
}

/// The request field of a field of the one-robot scenario: `robots[0].x` is `robot.x`, its
/// `departure` is `depart_at`; `workspace` fields belong to the registered map.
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

/// Rows deleted per pruning transaction.
const PRUNE_BATCH: usize = 500;

/// Every `prune_interval_seconds`, deletes reservations ended more than `retention_seconds` ago
/// and idempotency answers older than `idempotency_seconds`, in short batches on the blocking
/// pool (requests never wait for it).
pub async fn prune_periodically(state: super::state::AppState) {
    let period = std::time::Duration::from_secs(state.config.prune_interval_seconds.max(1));
    let mut ticks = tokio::time::interval(period);
    ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let seconds = |value: u64| i64::try_from(value.saturating_mul(1_000_000)).unwrap_or(i64::MAX);
    let retention = seconds(state.config.retention_seconds);
    let idempotency = seconds(state.config.idempotency_seconds);
    loop {
        ticks.tick().await;
        let now = now_micros();
        let pruned = state
            .with_store("prune", move |store| {
                let mut total = 0;
                loop {
                    let deleted = store.prune(now - retention, now - idempotency, PRUNE_BATCH)?;
                    total += deleted;
                    if deleted < PRUNE_BATCH {
                        return Ok(total);
                    }
                }
            })
            .await;
        match pruned {
            Ok(0) => {}
            Ok(rows) => tracing::info!(rows, "pruned ended reservations and old idempotency answers"),
            Err(error) => tracing::warn!(%error, "pruning failed; retrying at the next interval"),
        }
    }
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
    fn idempotency_hashes_ignore_formatting_but_not_content() {
        let request: ReservationRequest = serde_json::from_str(
            r#"{"fleet": "alpha", "robot": {"id": "R1", "start": [1, 1], "goal": [2, 2]}}"#,
        )
        .unwrap();
        let same: ReservationRequest =
            serde_json::from_str(r#"{"robot":{"goal":[2,2],"start":[1,1],"id":"R1"},"fleet":"alpha"}"#)
                .unwrap();
        let key = |request: &ReservationRequest| {
            IdempotencyKey::new("k".to_owned(), "/v1/maps/m/reservations", request)
        };
        assert_eq!(key(&request), key(&same));
        let mut other = request.clone();
        other.robot.goal.x = 3.0;
        assert_ne!(key(&request).request_hash, key(&other).request_hash);
        assert_ne!(
            key(&request).request_hash,
            IdempotencyKey::new("k".to_owned(), "/v1/maps/n/reservations", &request).request_hash
        );
    }
}
