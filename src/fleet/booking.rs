//! Booking one robot into its map's schedule: planned in space and time against every other
//! active reservation of the map, replacing the robot's own previous one.

use std::sync::Arc;

use super::clock::{micros_of, seconds_between};
use super::error::FleetError;
use super::idempotency::{IdempotencyKey, RecordedAnswer};
use super::Fleet;
use crate::coordination::motion::{Motion, TimedPoint};
use crate::coordination::safe_intervals::MovingDisc;
use crate::deadline::Deadline;
use crate::error::PlanError;
use crate::planner::reservation::{schedule_robot, Granted, ScheduleError};
use crate::planner::SpaceSource;
use crate::scenario::{Algorithm, Parameters, Robot, Scenario, Workspace};
use crate::store::{IdempotencyRecord, Micros, Reservation, ReservationStatus, ReservedRobot, StoreError};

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
    /// Recorded answers older than this are not replayed.
    pub idempotency_not_before: Micros,
    /// Most active reservations on the map (the robot's own replaced one not counted).
    pub max_active: usize,
}

/// What a booking produced.
#[derive(Debug, Clone, PartialEq)]
pub enum Booked {
    /// A new reservation and the answer recorded for it.
    Created {
        reservation_id: String,
        answer: RecordedAnswer,
    },
    /// The first answer to the same idempotency key.
    Replayed(RecordedAnswer),
}

/// The answer a new reservation is given (recorded for replays of its idempotency key).
pub type AnswerResult = Result<RecordedAnswer, Box<dyn std::error::Error + Send + Sync>>;

/// How far ahead of the request a departure is set at the earliest, microseconds: time to plan,
/// commit and answer before the robot is due to leave.
pub const DEPARTURE_LEAD: Micros = 1_000_000;
/// Time kept for the commit and the answer after planning, microseconds.
const COMMIT_ALLOWANCE: Micros = 200_000;
/// Plans tried when planning outlasts the departure lead (the departure is then moved on).
const PLANNING_ATTEMPTS: usize = 3;

impl Fleet<'_> {
    /// Plans and stores `booking` (call under the map's lock, off the async workers): replays an
    /// earlier answer to its idempotency key, or plans the robot against every other active
    /// reservation of the map (its own previous one excluded: the new one replaces it) and
    /// commits it with `answer`'s answer. `budget_ms` is `deadline`'s budget, milliseconds.
    pub fn book(
        &self,
        spaces: &dyn SpaceSource,
        workspace: &Arc<Workspace>,
        booking: Booking,
        deadline: &Deadline,
        budget_ms: u64,
        answer: impl FnOnce(&Reservation) -> AnswerResult,
    ) -> Result<Booked, FleetError> {
        if let Some(key) = &booking.idempotency {
            if let Some(earlier) = self.replay(key, booking.idempotency_not_before)? {
                return Ok(Booked::Replayed(earlier));
            }
        }
        let _lease = self
            .lease(&booking.map_id, deadline.instant())
            .map_err(|error| match error {
                FleetError::Store(StoreError::MapBusy(_)) => FleetError::DeadlineExceeded { budget_ms },
                other => other,
            })?;
        if let Some(key) = &booking.idempotency {
            // Another replica may have answered the same key while this one waited for the lease.
            if let Some(earlier) = self.replay(key, booking.idempotency_not_before)? {
                return Ok(Booked::Replayed(earlier));
            }
        }
        let mut attempts = 0;
        let (reservation, now) = loop {
            let now = self.now();
            let planned = self.plan_booking(spaces, workspace, &booking, now, deadline, budget_ms)?;
            if let Some(reservation) = planned {
                break (reservation, now);
            }
            attempts += 1;
            if attempts == PLANNING_ATTEMPTS {
                return Err(FleetError::DeadlineExceeded { budget_ms });
            }
        };
        let answer = answer(&reservation).map_err(FleetError::Answer)?;
        let record = booking.idempotency.map(|key| IdempotencyRecord {
            scope: key.scope,
            key: key.key,
            request_hash: key.request_hash,
            status: answer.status,
            body: answer.body.clone(),
            created_at: now,
            expired_before: booking.idempotency_not_before,
        });
        self.timed("insert", |store| {
            store.insert(&reservation, reservation.replaces.as_deref(), record.as_ref())
        })?;
        Ok(Booked::Created {
            reservation_id: reservation.id,
            answer,
        })
    }

    /// Plans `booking` at `now` against the map's other active reservations. `None` when planning
    /// took so long that the robot could no longer leave at the planned departure (the caller
    /// plans again from a later now).
    fn plan_booking(
        &self,
        spaces: &dyn SpaceSource,
        workspace: &Arc<Workspace>,
        booking: &Booking,
        now: Micros,
        deadline: &Deadline,
        budget_ms: u64,
    ) -> Result<Option<Reservation>, FleetError> {
        let depart_at = booking.depart_at.unwrap_or(now).max(now + DEPARTURE_LEAD);
        let active = self.timed("active_on_map", |store| store.active_on_map(&booking.map_id, now))?;
        let (own, others): (Vec<&Arc<Reservation>>, Vec<&Arc<Reservation>>) =
            active.iter().partition(|reservation| {
                reservation.fleet == booking.fleet && reservation.robot.id == booking.robot.id
            });
        if others.len() >= booking.max_active {
            return Err(FleetError::MapFull { active: others.len() });
        }
        if let Some(previous) = own.first() {
            check_replacement_start(previous, &booking.robot, now)?;
        }
        let margin = booking.parameters.separation_margin;
        let largest_booked = others
            .iter()
            .map(|reservation| booked_radius(reservation, margin))
            .fold(0.0, f64::max);
        let largest = largest_booked.max(booking.robot.radius);
        let kept = self
            .indexes
            .index_of(&booking.map_id, &others, now, margin, 2.0 * largest + margin)?;
        // Made only to name the reservations in the way of a refused robot (the index holds
        // every one of them, so each is a valid motion).
        let motions = || -> Vec<(usize, MovingDisc)> {
            others
                .iter()
                .enumerate()
                .filter_map(|(place, reservation)| Some((place, booked_disc(reservation, now, margin).ok()?)))
                .collect()
        };
        let departure = seconds_between(now, depart_at);
        let robot = &booking.robot;
        let scenario = Scenario {
            workspace: Arc::clone(workspace),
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
        let scheduled = schedule_robot(
            &scenario,
            spaces,
            Granted {
                index: &kept,
                largest_radius: largest_booked,
                motions: &motions,
            },
            departure + booking.horizon,
            booking.hold_at_goal,
            deadline,
        )
        .map_err(|error| schedule_error(error, &others, budget_ms))?;
        if self.now() + COMMIT_ALLOWANCE > depart_at {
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
            progress: None,
            at_risk: None,
        }))
    }
}

/// A replacement must start where the robot is: its previous reservation's position now (its
/// start before it left, its goal once arrived), within the robot's radius. Otherwise the rest of
/// the old route would be released while the robot may still be driving it.
fn check_replacement_start(
    previous: &Reservation,
    robot: &ReservedRobot,
    now: Micros,
) -> Result<(), FleetError> {
    let position = booked_disc(previous, now, previous.separation_margin)?
        .motion
        .position(0.0);
    let tolerance = robot.radius.max(1e-3);
    if crate::geometry::distance(position, robot.start) <= tolerance {
        return Ok(());
    }
    Err(FleetError::ReplacementElsewhere {
        robot: robot.id.clone(),
        position,
        tolerance,
        previous: previous.id.clone(),
    })
}

/// A granted reservation as the planner sees it: seconds from `now`, gone when it ends. Its disc
/// grows by what its own separation margin exceeds `margin` (the new robot's), so every pair keeps
/// the larger of their two margins.
pub(super) fn booked_disc(
    reservation: &Reservation,
    now: Micros,
    margin: f64,
) -> Result<MovingDisc, FleetError> {
    let motion = motion_from(reservation, now).ok_or_else(|| FleetError::CorruptTrajectory {
        reservation: reservation.id.clone(),
    })?;
    Ok(MovingDisc {
        motion,
        radius: booked_radius(reservation, margin),
        until: seconds_between(now, reservation.ends_at()),
    })
}

/// The radius of `reservation`'s disc for a new robot of separation margin `margin`, metres
/// ([`booked_disc`]).
fn booked_radius(reservation: &Reservation, margin: f64) -> f64 {
    reservation.robot.radius + (reservation.separation_margin - margin).max(0.0)
}

/// `reservation`'s trajectory as a motion in seconds from `from`; `None` when it is not a
/// valid motion.
pub(super) fn motion_from(reservation: &Reservation, from: Micros) -> Option<Motion> {
    let offset = seconds_between(from, reservation.depart_at);
    Motion::new(
        reservation
            .trajectory
            .iter()
            .map(|point| TimedPoint {
                t: point.t + offset,
                point: point.point,
            })
            .collect(),
    )
}

/// `error` of planning against `others` (the booked motions, in order) within `budget_ms`.
fn schedule_error(error: ScheduleError, others: &[&Arc<Reservation>], budget_ms: u64) -> FleetError {
    match error {
        ScheduleError::Plan(PlanError::DeadlineExceeded) => FleetError::DeadlineExceeded { budget_ms },
        ScheduleError::Plan(error) => FleetError::Plan(error),
        ScheduleError::Unreachable { robot, cause } => FleetError::Unreachable { robot, cause },
        ScheduleError::Conflict { cause, blocking } => FleetError::Conflict {
            cause,
            blocking: blocking
                .into_iter()
                .filter_map(|index| {
                    others
                        .get(index)
                        .map(|reservation| Reservation::clone(reservation))
                })
                .collect(),
        },
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::fleet::test_floor::{booking, Floor};
    use crate::fleet::Clock;
    use crate::geometry::Point;
    use crate::store::{ReservationFilter, ReservationStore};

    #[test]
    fn a_booking_departs_after_the_lead_and_expires_after_its_hold() {
        let floor = Floor::new();
        let now = floor.clock.now();
        let reservation = floor.created(booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 5.0));
        assert_eq!(reservation.created_at, now);
        assert_eq!(reservation.depart_at, now + DEPARTURE_LEAD);
        assert!(
            (reservation.arrival_time - 16.0).abs() < 1e-6,
            "{}",
            reservation.arrival_time
        );
        assert_eq!(
            reservation.expires_at,
            reservation.depart_at + micros_of(reservation.arrival_time + 5.0)
        );
        let fleet = floor.fleet();
        let everything = ReservationFilter {
            map_id: "room".to_owned(),
            ..ReservationFilter::default()
        };
        assert_eq!(fleet.list(&everything).unwrap(), vec![reservation.clone()]);
        floor.clock.set(reservation.expires_at - 1);
        assert_eq!(
            fleet.count_active().unwrap(),
            1,
            "still active a microsecond before"
        );
        floor.clock.set(reservation.expires_at);
        assert_eq!(fleet.count_active().unwrap(), 0, "expired at expires_at");
        assert!(fleet.list(&everything).unwrap().is_empty());
    }

    #[test]
    fn a_parked_robot_blocks_its_goal_until_its_reservation_expires() {
        let floor = Floor::new();
        let parked = floor.created(booking("alpha", "R1", [2.0, 10.0], [10.0, 10.0], 120.0));
        let crossing = booking("beta", "R2", [10.0, 2.0], [10.0, 10.0], 0.0);
        match floor.book(crossing.clone()) {
            Err(FleetError::Conflict { blocking, .. }) => assert_eq!(blocking, vec![parked.clone()]),
            other => panic!("expected a conflict naming the parked robot, got {other:?}"),
        }
        floor.clock.set(parked.expires_at);
        let granted = floor.created(crossing);
        assert_eq!(granted.robot.id, "R2");
        assert_eq!(granted.replaces, None);
    }

    #[test]
    fn a_replacement_starts_where_the_robot_is_now() {
        let floor = Floor::new();
        let first = floor.created(booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 600.0));
        let from_start = booking("alpha", "R1", [2.0, 2.0], [2.0, 18.0], 0.0);
        floor.clock.advance(Duration::from_secs(30));
        match floor.book(from_start) {
            Err(FleetError::ReplacementElsewhere {
                robot,
                position,
                previous,
                ..
            }) => {
                assert_eq!((robot.as_str(), previous.as_str()), ("R1", first.id.as_str()));
                assert!(crate::geometry::distance(position, Point::new(18.0, 2.0)) < 1e-9);
            }
            other => panic!("expected a refused replacement, got {other:?}"),
        }
        let from_goal = floor.created(booking("alpha", "R1", [18.0, 2.0], [2.0, 18.0], 0.0));
        assert_eq!(from_goal.replaces.as_deref(), Some(first.id.as_str()));
        let old = floor.store.get(&first.id).unwrap().unwrap();
        assert_eq!(old.status, ReservationStatus::Replaced);
        assert_eq!(old.released_at, Some(floor.clock.now()));
    }

    #[test]
    fn a_full_map_refuses_other_robots() {
        let floor = Floor::new();
        let mut first = booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 0.0);
        first.max_active = 1;
        floor.created(first);
        let mut second = booking("alpha", "R2", [2.0, 18.0], [18.0, 18.0], 0.0);
        second.max_active = 1;
        assert!(matches!(
            floor.book(second),
            Err(FleetError::MapFull { active: 1 })
        ));
    }

    #[test]
    fn an_idempotent_retry_replays_the_first_answer_while_it_is_kept() {
        let floor = Floor::new();
        let key = IdempotencyKey::new("alpha".to_owned(), "k".to_owned(), b"request one");
        let mut first = booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 0.0);
        first.idempotency = Some(key.clone());
        first.idempotency_not_before = floor.clock.now() - 1_000_000;
        let Ok(Booked::Created { answer, .. }) = floor.book(first.clone()) else {
            panic!("the first request is booked");
        };
        floor.clock.advance(Duration::from_secs(5));
        let mut retry = first.clone();
        retry.robot.goal = Point::new(2.0, 18.0);
        assert_eq!(floor.book(retry).unwrap(), Booked::Replayed(answer.clone()));
        assert_eq!(floor.fleet().count_active().unwrap(), 1, "a replay books nothing");

        let mut other = first.clone();
        other.idempotency = Some(IdempotencyKey::new(
            "alpha".to_owned(),
            "k".to_owned(),
            b"request two",
        ));
        assert!(matches!(
            floor.book(other),
            Err(FleetError::IdempotencyKeyReused { key }) if key == "k"
        ));
        let elsewhere = IdempotencyKey::new("beta".to_owned(), "k".to_owned(), b"request one");
        assert_eq!(
            floor.fleet().replay(&elsewhere, 0).unwrap(),
            None,
            "keys are scoped"
        );
        let fleet = floor.fleet();
        assert_eq!(
            fleet.replay(&key, floor.clock.now() - 10_000_000).unwrap(),
            Some(answer)
        );
        assert_eq!(
            fleet.replay(&key, floor.clock.now()).unwrap(),
            None,
            "too old to replay"
        );
    }

    #[test]
    fn a_release_ends_a_reservation_once() {
        let floor = Floor::new();
        let fleet = floor.fleet();
        let reservation = floor.created(booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 0.0));
        floor.clock.advance(Duration::from_secs(3));
        let released = fleet
            .release(&reservation.map_id, &reservation.id, ReservationStatus::Completed)
            .unwrap();
        assert_eq!(released.released_at, Some(floor.clock.now()));
        assert!(matches!(
            fleet.release(&reservation.map_id, &reservation.id, ReservationStatus::Cancelled),
            Err(FleetError::AlreadyEnded {
                status: ReservationStatus::Completed,
                ..
            })
        ));
        let expiring = floor.created(booking("alpha", "R2", [2.0, 18.0], [18.0, 18.0], 0.0));
        floor.clock.set(expiring.expires_at);
        let expired = fleet
            .release(&expiring.map_id, &expiring.id, ReservationStatus::Cancelled)
            .unwrap_err();
        assert_eq!(
            expired.to_string(),
            format!("reservation {} already expired", expiring.id)
        );
        assert!(matches!(
            fleet.release("room", "nobody", ReservationStatus::Cancelled),
            Err(FleetError::UnknownReservation { id }) if id == "nobody"
        ));
    }
}
