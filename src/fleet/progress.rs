//! Live progress from robots: a report of where a robot is, compared with its reservation. On
//! time, nothing changes; late (or early), the rest of its route moves in time by the delay;
//! at its goal, the hold at the goal starts at the report and the rest of the route is freed;
//! stopped, its disc is reserved where it stands until the reservation is replaced or ended.
//! Whatever the new space-time comes too close to (another robot's active reservation) is
//! reported and marked at risk; the robot's report is the truth the schedule must follow, so
//! its reservation changes either way.

use std::time::{Duration, Instant};

use super::booking::motion_from;
use super::clock::{micros_of, seconds_between};
use super::error::FleetError;
use super::Fleet;
use crate::coordination::motion::{closest_approach, Motion, TimedPoint};
use crate::geometry::{distance, Point};
use crate::store::{
    AtRisk, EventKind, Micros, ProgressOutcome, ProgressRecord, ProgressState, Reservation, ReservationStatus,
};

/// A report is on time when the robot is within this many seconds of where its reservation
/// has it.
pub const ON_TIME_SECONDS: f64 = 0.5;
/// Least distance tolerated between a reported position and the reserved route (or goal),
/// metres; a robot's own radius is tolerated when larger.
pub const MIN_POSITION_TOLERANCE: f64 = 0.1;
/// How far ahead of the server's clock a report's time may be, microseconds (clock skew).
pub const FUTURE_TOLERANCE: Micros = 1_000_000;
/// The end of a stopped robot's reservation: 9999-12-31T23:59:59Z, "until further notice"
/// (the latest time RFC 3339 writes), microseconds since the epoch.
pub const UNTIL_FURTHER_NOTICE: Micros = 253_402_300_799_000_000;
/// How long a report waits for another replica's lease on its map.
const PROGRESS_LEASE_WAIT: Duration = Duration::from_secs(10);

/// A robot's report of where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgressReport {
    /// When it was there, microseconds since the epoch.
    pub at: Micros,
    pub position: Point,
    pub state: ProgressState,
}

/// What a report did.
#[derive(Debug, Clone, PartialEq)]
pub struct Progressed {
    /// The robot's reservation after the report (unchanged when on time).
    pub reservation: Reservation,
    pub outcome: ProgressOutcome,
    /// Seconds behind the reserved trajectory (negative: ahead).
    pub delay: f64,
    /// The other active reservations the new space-time conflicts with, as marked at risk.
    pub conflicts: Vec<Reservation>,
}

impl Fleet<'_> {
    /// Applies `report` to the active reservation `id` of map `map_id` (call under the map's
    /// lock): compares it
    /// with the reserved trajectory and, unless it is on time, stores the changed reservation
    /// and marks every active reservation it now conflicts with at risk, in one transaction.
    pub fn report_progress(
        &self,
        map_id: &str,
        id: &str,
        report: ProgressReport,
    ) -> Result<Progressed, FleetError> {
        let now = self.now();
        if report.at > now + FUTURE_TOLERANCE {
            return Err(FleetError::ProgressInFuture { at: report.at, now });
        }
        let unknown = || FleetError::UnknownReservation { id: id.to_owned() };
        let _lease = self.lease(map_id, Some(Instant::now() + PROGRESS_LEASE_WAIT))?;
        let active = self.timed("active_on_map", |store| store.active_on_map(map_id, now))?;
        let Some(reservation) = active.iter().find(|reservation| reservation.id == id) else {
            let reservation = self.timed("get", |store| store.get(id))?.ok_or_else(unknown)?;
            return Err(FleetError::AlreadyEnded {
                id: reservation.id,
                status: reservation.status,
            });
        };
        if report.at < reservation.created_at {
            return Err(FleetError::ProgressBeforeReservation {
                at: report.at,
                created_at: reservation.created_at,
            });
        }
        let (revised, outcome, delay) = match revise(reservation, &report)? {
            Revision::OnTime { delay } => {
                return Ok(Progressed {
                    reservation: (**reservation).clone(),
                    outcome: ProgressOutcome::OnTime,
                    delay,
                    conflicts: Vec::new(),
                })
            }
            Revision::Changed(revised, outcome, delay) => (*revised, outcome, delay),
        };
        // What happened before now cannot be helped; from now on the others are warned.
        let from = now;
        let mut conflicts: Vec<Reservation> = active
            .iter()
            .filter(|other| other.id != revised.id && come_too_close(&revised, other, from))
            .map(|other| (**other).clone())
            .collect();
        for conflict in &mut conflicts {
            conflict.at_risk = Some(AtRisk {
                by: revised.id.clone(),
                since: now,
            });
        }
        let mut revised = revised;
        revised.progress = Some(ProgressRecord {
            at: report.at,
            position: report.position,
            state: report.state,
            outcome,
            delay,
            conflicts: conflicts.iter().map(|conflict| conflict.id.clone()).collect(),
        });
        let mut changes = vec![(revised.clone(), EventKind::Progress)];
        changes.extend(
            conflicts
                .iter()
                .map(|conflict| (conflict.clone(), EventKind::AtRisk)),
        );
        self.timed("revise", |store| store.revise(&changes, now))?;
        Ok(Progressed {
            reservation: revised,
            outcome,
            delay,
            conflicts,
        })
    }
}

/// What a report makes of a reservation; delays in seconds.
enum Revision {
    OnTime { delay: f64 },
    Changed(Box<Reservation>, ProgressOutcome, f64),
}

/// The reservation as `report` changes it.
fn revise(reservation: &Reservation, report: &ProgressReport) -> Result<Revision, FleetError> {
    let reported = seconds_between(reservation.depart_at, report.at);
    let hold = seconds_between(
        reservation.depart_at + micros_of(reservation.arrival_time),
        reservation.expires_at,
    );
    let mut revised = reservation.clone();
    match report.state {
        ProgressState::Moving | ProgressState::Waiting => {
            let (expected, on_route) = nearest_time(reservation, report)?;
            let delay = reported - expected;
            if delay.abs() <= ON_TIME_SECONDS {
                return Ok(Revision::OnTime { delay });
            }
            revised.trajectory = shifted(&reservation.trajectory, expected, on_route, delay);
            revised.arrival_time = revised.trajectory.last().map_or(0.0, |point| point.t);
            revised.expires_at = reservation.expires_at.saturating_add(micros_of(delay));
            Ok(Revision::Changed(
                Box::new(revised),
                ProgressOutcome::Shifted,
                delay,
            ))
        }
        ProgressState::Reached => {
            let goal = reservation.robot.goal;
            let tolerance = position_tolerance(reservation);
            if distance(report.position, goal) > tolerance {
                return Err(FleetError::NotAtGoal {
                    position: report.position,
                    goal,
                    tolerance,
                });
            }
            let at = reported.max(0.0);
            revised.trajectory = history_until(&reservation.trajectory, at, goal);
            revised.arrival_time = at;
            revised.expires_at = (reservation.depart_at + micros_of(at + hold)).max(report.at);
            Ok(Revision::Changed(
                Box::new(revised),
                ProgressOutcome::Reached,
                reported - reservation.arrival_time,
            ))
        }
        ProgressState::Stopped => {
            let at = reported.max(0.0);
            let delay = nearest_time(reservation, report).map_or(0.0, |(expected, _)| reported - expected);
            revised.trajectory = history_until(&reservation.trajectory, at, report.position);
            revised.arrival_time = at;
            revised.expires_at = UNTIL_FURTHER_NOTICE;
            Ok(Revision::Changed(
                Box::new(revised),
                ProgressOutcome::Stopped,
                delay,
            ))
        }
    }
}

/// The distance a reported position may lie off the reserved route or goal, metres.
fn position_tolerance(reservation: &Reservation) -> f64 {
    reservation.robot.radius.max(MIN_POSITION_TOLERANCE)
}

/// Where on its reserved trajectory the reported robot is: the time (seconds from departure) of
/// the point of the route nearest its position, among the route's pieces within the tolerance
/// the one whose time is nearest the report's, and that point. A robot off its route is an error.
fn nearest_time(reservation: &Reservation, report: &ProgressReport) -> Result<(f64, Point), FleetError> {
    let reported = seconds_between(reservation.depart_at, report.at);
    let tolerance = position_tolerance(reservation);
    let points = &reservation.trajectory;
    let (first, last) = match (points.first(), points.last()) {
        (Some(first), Some(last)) => (*first, *last),
        _ => {
            return Err(FleetError::CorruptTrajectory {
                reservation: reservation.id.clone(),
            })
        }
    };
    // Standing at the start before departure and at the goal after arrival are pieces too.
    let before = TimedPoint {
        t: f64::NEG_INFINITY,
        point: first.point,
    };
    let after = TimedPoint {
        t: f64::INFINITY,
        point: last.point,
    };
    let pieces = std::iter::once([before, first])
        .chain(points.windows(2).map(|pair| [pair[0], pair[1]]))
        .chain(std::iter::once([last, after]));
    let mut best: Option<(f64, f64, Point)> = None;
    let mut nearest_off = f64::INFINITY;
    let mut nearest_point = first.point;
    for [a, b] in pieces {
        let (time, point) = if a.point == b.point {
            (reported.clamp(a.t, b.t), a.point)
        } else {
            let along = b.point - a.point;
            let fraction = ((report.position - a.point).dot(&along) / along.norm_squared()).clamp(0.0, 1.0);
            (a.t + (b.t - a.t) * fraction, a.point + along * fraction)
        };
        let off = distance(report.position, point);
        if off < nearest_off {
            (nearest_off, nearest_point) = (off, point);
        }
        if off <= tolerance && best.is_none_or(|(gap, _, _)| (time - reported).abs() < gap) {
            best = Some(((time - reported).abs(), time, point));
        }
    }
    best.map(|(_, time, point)| (time, point))
        .ok_or(FleetError::OffRoute {
            position: report.position,
            nearest: nearest_point,
            distance: nearest_off,
            tolerance,
        })
}

/// `trajectory` with the robot at `on_route` (its time there `expected`) `delay` seconds later
/// than planned, and everything after moved by `delay`. The points before the report stay as
/// granted (those after the report's time, when the robot is early, are dropped).
fn shifted(trajectory: &[TimedPoint], expected: f64, on_route: Point, delay: f64) -> Vec<TimedPoint> {
    let reported = (expected + delay).max(0.0);
    let mut points: Vec<TimedPoint> = trajectory
        .iter()
        .filter(|point| point.t < expected.min(reported))
        .copied()
        .collect();
    points.push(TimedPoint {
        t: reported,
        point: on_route,
    });
    points.extend(
        trajectory
            .iter()
            .filter(|point| point.t > expected)
            .map(|point| TimedPoint {
                t: (point.t + delay).max(reported),
                point: point.point,
            }),
    );
    points
}

/// `trajectory` as granted before `at` (seconds from departure), then the robot at `position`.
fn history_until(trajectory: &[TimedPoint], at: f64, position: Point) -> Vec<TimedPoint> {
    let mut points: Vec<TimedPoint> = trajectory.iter().filter(|point| point.t < at).copied().collect();
    points.push(TimedPoint {
        t: at,
        point: position,
    });
    points
}

/// Whether the space-times of `first` and `second` come closer than their radii plus the larger
/// of their separation margins at or after `from` (exact closest approach of their motions over
/// the time both hold).
pub fn come_too_close(first: &Reservation, second: &Reservation, from: Micros) -> bool {
    let until = first.ends_at().min(second.ends_at());
    if until <= from
        || first.status != ReservationStatus::Active
        || second.status != ReservationStatus::Active
    {
        return false;
    }
    let span = seconds_between(from, until);
    let (Some(a), Some(b)) = (window(first, from, span), window(second, from, span)) else {
        return false;
    };
    let reach =
        first.robot.radius + second.robot.radius + first.separation_margin.max(second.separation_margin);
    closest_approach(&a, &b).distance < reach - 1e-9
}

/// `reservation`'s motion over `[0, span]` seconds from `from`.
fn window(reservation: &Reservation, from: Micros, span: f64) -> Option<Motion> {
    let motion = motion_from(reservation, from)?;
    let mut points = vec![TimedPoint {
        t: 0.0,
        point: motion.position(0.0),
    }];
    points.extend(
        motion
            .points()
            .iter()
            .filter(|point| point.t > 0.0 && point.t < span),
    );
    points.push(TimedPoint {
        t: span,
        point: motion.position(span),
    });
    Motion::new(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet::test_floor::{booking, Floor};
    use crate::fleet::{Booked, Clock, DEPARTURE_LEAD};
    use crate::store::ReservationStore;

    const SECOND: Micros = 1_000_000;

    fn report(at: Micros, x: f64, y: f64, state: ProgressState) -> ProgressReport {
        ProgressReport {
            at,
            position: Point::new(x, y),
            state,
        }
    }

    /// Position of `reservation`'s robot at `at` (independent of [`Motion`]): at its start
    /// before departure, interpolated along the trajectory, at its last point afterwards.
    fn position_at(reservation: &Reservation, at: Micros) -> Point {
        let t = seconds_between(reservation.depart_at, at);
        let points = &reservation.trajectory;
        if t <= points[0].t {
            return points[0].point;
        }
        for pair in points.windows(2) {
            if t <= pair[1].t {
                let span = pair[1].t - pair[0].t;
                let fraction = if span > 0.0 { (t - pair[0].t) / span } else { 1.0 };
                return pair[0].point + (pair[1].point - pair[0].point) * fraction;
            }
        }
        points[points.len() - 1].point
    }

    /// Smallest centre distance of two reservations from `from` on, sampled every 10 ms while
    /// both hold.
    fn sampled_closest(first: &Reservation, second: &Reservation, from: Micros) -> f64 {
        let until = first.ends_at().min(second.ends_at()).min(from + 600 * SECOND);
        (0..)
            .map(|step| from + step * 10_000)
            .take_while(|at| *at < until)
            .map(|at| distance(position_at(first, at), position_at(second, at)))
            .fold(f64::INFINITY, f64::min)
    }

    fn stored(floor: &Floor, id: &str) -> Reservation {
        floor.store.get(id).unwrap().unwrap()
    }

    #[test]
    fn a_robot_on_time_changes_nothing() {
        let floor = Floor::new();
        let granted = floor.created(booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 5.0));
        floor.clock.set(granted.depart_at + 4 * SECOND);
        let at = floor.clock.now();
        let progressed = floor
            .fleet()
            .report_progress("room", &granted.id, report(at, 6.2, 2.05, ProgressState::Moving))
            .unwrap();
        assert_eq!(progressed.outcome, ProgressOutcome::OnTime);
        assert!((progressed.delay + 0.2).abs() < 1e-6, "{}", progressed.delay);
        assert_eq!(stored(&floor, &granted.id), granted);
        assert!(floor.store.events_after("room", 1, 10).unwrap().is_empty());
    }

    #[test]
    fn a_late_robot_is_shifted_and_keeps_clear_of_the_others() {
        let floor = Floor::new();
        let late = floor.created(booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 5.0));
        let other = floor.created(booking("alpha", "R2", [2.0, 18.0], [18.0, 18.0], 5.0));
        floor.clock.set(late.depart_at + 6 * SECOND);
        let at = floor.clock.now();
        let progressed = floor
            .fleet()
            .report_progress("room", &late.id, report(at, 4.0, 2.0, ProgressState::Moving))
            .unwrap();
        assert_eq!(progressed.outcome, ProgressOutcome::Shifted);
        assert!((progressed.delay - 4.0).abs() < 1e-6, "{}", progressed.delay);
        assert!(progressed.conflicts.is_empty());
        let shifted = stored(&floor, &late.id);
        assert_eq!(shifted, progressed.reservation);
        assert!((shifted.arrival_time - (late.arrival_time + 4.0)).abs() < 1e-6);
        assert_eq!(shifted.expires_at, late.expires_at + 4 * SECOND);
        assert!(distance(position_at(&shifted, at), Point::new(4.0, 2.0)) < 1e-9);
        assert!(distance(position_at(&shifted, at + 10 * SECOND), Point::new(14.0, 2.0)) < 1e-9);
        let record = shifted.progress.as_ref().expect("the report is kept");
        assert_eq!(
            (record.state, record.outcome, record.at),
            (ProgressState::Moving, ProgressOutcome::Shifted, at)
        );
        assert_eq!(stored(&floor, &other.id).at_risk, None);
        assert!(sampled_closest(&shifted, &other, at) >= 0.4);
        let events = floor.store.events_after("room", 0, 10).unwrap();
        let kinds: Vec<_> = events.iter().map(|event| (event.sequence, event.kind)).collect();
        assert_eq!(
            kinds,
            vec![
                (1, EventKind::Granted),
                (2, EventKind::Granted),
                (3, EventKind::Progress)
            ]
        );
        assert_eq!(events[2].reservation, shifted);
    }

    #[test]
    fn a_late_robot_that_now_conflicts_puts_the_later_reservation_at_risk() {
        let floor = Floor::new();
        let late = floor.created(booking("alpha", "R1", [2.0, 10.0], [18.0, 10.0], 0.0));
        // Parks on R1's route for ten minutes once R1 has passed.
        let parked = floor.created(booking("beta", "R2", [10.0, 2.0], [10.0, 10.0], 600.0));
        assert!(sampled_closest(&late, &parked, floor.clock.now()) >= 0.4 + 0.05 - 1e-6);
        floor.clock.set(late.depart_at + 10 * SECOND);
        let at = floor.clock.now();
        let progressed = floor
            .fleet()
            .report_progress("room", &late.id, report(at, 2.0, 10.0, ProgressState::Waiting))
            .unwrap();
        assert_eq!(progressed.outcome, ProgressOutcome::Shifted);
        assert!((progressed.delay - 10.0).abs() < 1e-6);
        let conflicts: Vec<_> = progressed
            .conflicts
            .iter()
            .map(|conflict| conflict.id.clone())
            .collect();
        assert_eq!(conflicts, vec![parked.id.clone()]);
        let at_risk = stored(&floor, &parked.id);
        assert_eq!(
            at_risk.at_risk,
            Some(AtRisk {
                by: late.id.clone(),
                since: at
            })
        );
        let shifted = stored(&floor, &late.id);
        assert_eq!(
            shifted.progress.as_ref().map(|record| record.conflicts.clone()),
            Some(conflicts)
        );
        assert!(
            sampled_closest(&shifted, &at_risk, at) < 0.4,
            "the conflict is real"
        );
        let kinds: Vec<_> = floor
            .store
            .events_after("room", 2, 10)
            .unwrap()
            .iter()
            .map(|event| (event.kind, event.reservation.id.clone()))
            .collect();
        assert_eq!(
            kinds,
            vec![
                (EventKind::Progress, late.id.clone()),
                (EventKind::AtRisk, parked.id)
            ]
        );
    }

    #[test]
    fn an_early_arrival_frees_the_goal_sooner() {
        let floor = Floor::new();
        let early = floor.created(booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 30.0));
        floor.clock.set(early.depart_at + 10 * SECOND);
        let mut follower = booking("beta", "R2", [18.0, 8.0], [18.0, 2.0], 0.0);
        follower.horizon = 32.0;
        assert!(
            matches!(floor.book(follower.clone()), Err(FleetError::Conflict { .. })),
            "R1 holds the goal until 46 s after its departure"
        );
        let at = floor.clock.now();
        let progressed = floor
            .fleet()
            .report_progress("room", &early.id, report(at, 18.0, 2.05, ProgressState::Reached))
            .unwrap();
        assert_eq!(progressed.outcome, ProgressOutcome::Reached);
        assert!((progressed.delay + 6.0).abs() < 1e-6);
        let arrived = stored(&floor, &early.id);
        assert_eq!(arrived.expires_at, at + 30 * SECOND);
        assert_eq!(arrived.arrival_time, 10.0);
        let Ok(Booked::Created { reservation_id, .. }) = floor.book(follower) else {
            panic!("the goal is free sooner now");
        };
        let granted = stored(&floor, &reservation_id);
        assert!(granted.depart_at + micros_of(granted.arrival_time) >= arrived.expires_at);
    }

    #[test]
    fn a_stopped_robot_blocks_its_spot_and_names_the_routes_through_it() {
        let floor = Floor::new();
        let stopped = floor.created(booking("alpha", "R1", [2.0, 10.0], [18.0, 10.0], 0.0));
        let crossing = floor.created(booking("beta", "R2", [6.0, 2.0], [6.0, 18.0], 0.0));
        floor.clock.set(stopped.depart_at + 4 * SECOND);
        let at = floor.clock.now();
        let progressed = floor
            .fleet()
            .report_progress("room", &stopped.id, report(at, 6.0, 10.0, ProgressState::Stopped))
            .unwrap();
        assert_eq!(progressed.outcome, ProgressOutcome::Stopped);
        let conflicts: Vec<_> = progressed
            .conflicts
            .iter()
            .map(|conflict| conflict.id.clone())
            .collect();
        assert_eq!(
            conflicts,
            vec![crossing.id.clone()],
            "R2 passes (6, 10) after R1 did"
        );
        let stopped = stored(&floor, &stopped.id);
        assert_eq!(stopped.expires_at, UNTIL_FURTHER_NOTICE);
        assert!(distance(position_at(&stopped, at + 3_600 * SECOND), Point::new(6.0, 10.0)) < 1e-9);
        floor.clock.advance(Duration::from_secs(60));
        let around = floor.created(booking("gamma", "R3", [6.0, 4.0], [6.0, 16.0], 0.0));
        assert!(
            sampled_closest(&stopped, &around, floor.clock.now()) >= 0.4 + 0.05 - 1e-6,
            "a new route keeps clear of the stopped robot"
        );
    }

    #[test]
    fn reports_off_the_route_away_from_the_goal_or_from_the_future_are_refused() {
        let floor = Floor::new();
        let granted = floor.created(booking("alpha", "R1", [2.0, 2.0], [18.0, 2.0], 5.0));
        let fleet = floor.fleet();
        let now = floor.clock.now();
        assert!(matches!(
            fleet.report_progress("room", &granted.id, report(now, 6.0, 3.0, ProgressState::Moving)),
            Err(FleetError::OffRoute { tolerance, .. }) if tolerance == 0.2
        ));
        assert!(matches!(
            fleet.report_progress(
                "room",
                &granted.id,
                report(now, 17.0, 2.0, ProgressState::Reached)
            ),
            Err(FleetError::NotAtGoal { .. })
        ));
        assert!(matches!(
            fleet.report_progress(
                "room",
                &granted.id,
                report(now + 2 * SECOND, 2.0, 2.0, ProgressState::Moving)
            ),
            Err(FleetError::ProgressInFuture { .. })
        ));
        assert!(matches!(
            fleet.report_progress("room", "nobody", report(now, 2.0, 2.0, ProgressState::Moving)),
            Err(FleetError::UnknownReservation { .. })
        ));
        assert_eq!(now, granted.depart_at - DEPARTURE_LEAD);
        floor.clock.set(granted.expires_at);
        assert!(matches!(
            fleet.report_progress(
                "room",
                &granted.id,
                report(granted.expires_at, 18.0, 2.0, ProgressState::Reached)
            ),
            Err(FleetError::AlreadyEnded { .. })
        ));
        assert_eq!(fleet.record_expiries().unwrap(), 1);
        assert_eq!(fleet.record_expiries().unwrap(), 0, "recorded once");
        let last = floor.store.events_after("room", 1, 10).unwrap();
        assert_eq!(last.len(), 1);
        assert_eq!(
            (last[0].kind, last[0].at),
            (EventKind::Expired, granted.expires_at)
        );
    }

    fn timed(t: f64, x: f64, y: f64) -> TimedPoint {
        TimedPoint {
            t,
            point: Point::new(x, y),
        }
    }

    #[test]
    fn a_late_robot_keeps_its_route_and_moves_the_rest_by_the_delay() {
        let route = [timed(0.0, 0.0, 0.0), timed(4.0, 4.0, 0.0), timed(6.0, 4.0, 2.0)];
        let points = shifted(&route, 2.0, Point::new(2.0, 0.0), 1.5);
        assert_eq!(
            points,
            vec![
                timed(0.0, 0.0, 0.0),
                timed(3.5, 2.0, 0.0),
                timed(5.5, 4.0, 0.0),
                timed(7.5, 4.0, 2.0)
            ]
        );
    }

    #[test]
    fn an_early_robot_drops_what_it_already_passed() {
        let route = [timed(0.0, 0.0, 0.0), timed(2.0, 2.0, 0.0), timed(4.0, 4.0, 0.0)];
        let points = shifted(&route, 3.0, Point::new(3.0, 0.0), -2.0);
        assert_eq!(
            points,
            vec![timed(0.0, 0.0, 0.0), timed(1.0, 3.0, 0.0), timed(2.0, 4.0, 0.0)]
        );
    }

    #[test]
    fn history_ends_where_the_robot_reports() {
        let route = [timed(0.0, 0.0, 0.0), timed(2.0, 2.0, 0.0), timed(4.0, 4.0, 0.0)];
        assert_eq!(
            history_until(&route, 3.0, Point::new(4.0, 0.0)),
            vec![timed(0.0, 0.0, 0.0), timed(2.0, 2.0, 0.0), timed(3.0, 4.0, 0.0)]
        );
    }
}
