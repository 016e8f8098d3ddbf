//! Planning one robot into a shared schedule: the fleet manager's sequential reservations (like
//! the traffic schedule of Open-RMF). The robot is planned alone with its algorithm, then in space
//! and time with SIPP on that roadmap plus side steps beside its route ([`super::fleet`]), against
//! every reservation already granted; each of those ends at its own time (`MovingDisc::until`).
//!
//! Times are seconds from the schedule's origin (the request's "now"): the robot stands at its
//! start from t = 0 and leaves at its `departure`.

use std::ops::ControlFlow;

use super::fleet::{fleet_settings, robot_roadmap, CoordinationRoadmaps, SIDE_STEP_SLACK};
pub use super::route::Unreachable;
use super::{plan_robot_with, prepare_until, report, EdgeEvaluation, SpaceSource};
use crate::coordination::motion::{Motion, TimedPoint};
use crate::coordination::prioritized::{plan_fleet_among, FleetSettings};
use crate::coordination::safe_intervals::{
    unsafe_departures, unsafe_times_at, MovingDisc, ShiftedIndex, PLANNING_SLACK,
};
use crate::coordination::separation::motion_box;
use crate::coordination::sipp::SippFailure;
use crate::deadline::Deadline;
use crate::error::{GeometryError, InvalidInput, PlanError};
use crate::geometry::polygon::Aabb;
use crate::geometry::segment_grid::SegmentGrid;
use crate::geometry::{distance, Point};
use crate::planner::fleet::Coordinated;
use crate::result::RobotPlan;
use crate::scenario::Scenario;
use crate::validate::validate_fleet;

/// A robot fitted into the schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Scheduled {
    /// The robot's plan: path, timed trajectory (seconds from the origin), arrival, waits.
    pub plan: RobotPlan,
    /// The trajectory as a motion, seconds from the origin.
    pub motion: Motion,
}

/// The reservations already granted that a robot is fitted among, as planning needs them: an
/// index of their motions (seconds from the origin, each ending at its own time), kept between
/// requests, and their largest radius (metres). `motions` makes the motions themselves, each
/// with its place among the granted, only when a refusal must name those in the way. (A motion
/// that stays for ever is kept clear of by the space-time search, but the search for detours
/// does not know it as a fixed obstacle; a granted reservation always ends.)
#[derive(Clone, Copy)]
pub struct Granted<'a> {
    pub index: &'a ShiftedIndex,
    pub largest_radius: f64,
    pub motions: &'a dyn Fn() -> Vec<(usize, MovingDisc)>,
}

impl Granted<'_> {
    /// The places among the granted of the motions whose space-time touches the robot's direct
    /// route ([`in_the_way`]).
    fn in_the_way(&self, scenario: &Scenario, path: &[Point]) -> Vec<usize> {
        let (places, motions): (Vec<usize>, Vec<MovingDisc>) = (self.motions)().into_iter().unzip();
        in_the_way(scenario, path, &motions)
            .into_iter()
            .map(|index| places[index])
            .collect()
    }
}

/// Why a robot could not be fitted into the schedule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// No route joins start and goal in the map for this robot (independent of the schedule).
    #[error("{cause}")]
    Unreachable { robot: String, cause: Unreachable },
    /// No conflict-free plan arrives within the horizon. `blocking` are the indices (into the
    /// booked motions) of the reservations whose space-time touches the robot's direct route:
    /// its start before departure, the path, or its goal.
    #[error("{cause}")]
    Conflict {
        cause: ConflictCause,
        blocking: Vec<usize>,
    },
}

/// Why no conflict-free plan among the booked motions was found.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ConflictCause {
    /// The space-time search failed.
    #[error("no conflict-free plan among the active reservations: {0}")]
    Search(SippFailure),
    /// The search ended without a plan and without a failure.
    #[error("no conflict-free plan among the active reservations: no plan found")]
    NoPlan,
    /// The earliest conflict-free arrival, seconds after the origin, is later than `horizon`.
    #[error(
        "the earliest conflict-free arrival, {arrival:.3} s after now, is beyond the horizon of {horizon} s"
    )]
    BeyondHorizon { arrival: f64, horizon: f64 },
}

/// Plans the one robot of `scenario` (its `departure` in seconds from the origin) among
/// `booked`, the reservations already granted, so that it keeps r_i + r_j +
/// `separation_margin` from each while they last, arrives at most `horizon` seconds after the
/// origin and can then stay at its goal for `hold_at_goal` seconds (its own reservation ends
/// then, so only that long need the goal be clear of the others).
///
/// The workspace is a registered map's, validated when it was registered
/// ([`crate::validate::validate_workspace`]); only the robot and the parameters are checked here.
pub fn schedule_robot(
    scenario: &Scenario,
    spaces: &dyn SpaceSource,
    booked: Granted<'_>,
    horizon: f64,
    hold_at_goal: f64,
    deadline: &Deadline,
) -> Result<Scheduled, ScheduleError> {
    validate_fleet(scenario).map_err(PlanError::from)?;
    if scenario.robots.len() != 1 {
        return Err(PlanError::Invalid(InvalidInput::new(
            crate::error::FieldPath::root().key("robots"),
            "a reservation plans exactly one robot",
        ))
        .into());
    }
    let prepared = prepare_until(scenario, spaces, deadline)?;
    let touching = scenario;
    let planned = prepared.escapes.planned_scenario(touching);
    let scenario: &Scenario = &planned;
    let robot = &scenario.robots[0];
    let route = plan_robot_with(
        robot,
        scenario.algorithm,
        &scenario.parameters,
        &prepared.robots[0],
        EdgeEvaluation::All,
    );
    let original = prepared.original.cspace();
    let alone = report::robot_plan(robot, route.clone(), original);
    let (Some(path), Some(roadmap)) = (
        route.waypoints.as_deref(),
        robot_roadmap(scenario, &prepared, 0, &route),
    ) else {
        let cause = if route.waypoints.is_none() {
            Unreachable::SeparateRegions { radius: robot.radius }
        } else {
            Unreachable::OffRoadmap
        };
        return Err(ScheduleError::Unreachable {
            robot: robot.id.clone(),
            cause,
        });
    };
    if deadline.is_expired() {
        return Err(PlanError::DeadlineExceeded.into());
    }
    let margin = scenario.parameters.separation_margin;
    let largest_radius = booked.largest_radius.max(robot.radius);
    let spacing = SIDE_STEP_SLACK * (robot.radius + largest_radius + margin);
    let graphs = CoordinationRoadmaps::new(&roadmap, path, &prepared.robots[0].robot, spacing);
    let (member, wider) = graphs.member(robot);
    let settings = FleetSettings {
        goal_hold: hold_at_goal,
        ..fleet_settings(scenario)
    };
    // The granted are searched in their index only, not listed as parked (see [`Granted`]).
    let outcome = plan_fleet_among(&[member], &[wider], &[], Some(booked.index), &settings, deadline);
    let blocking = || booked.in_the_way(scenario, path);
    let plan = match (
        outcome.plans.into_iter().next().flatten(),
        outcome.failures.first(),
    ) {
        (_, Some(&(_, SippFailure::DeadlineExceeded))) => return Err(PlanError::DeadlineExceeded.into()),
        (Some(plan), None) => plan,
        (_, failure) => {
            return Err(ScheduleError::Conflict {
                cause: failure.map_or(ConflictCause::NoPlan, |&(_, failure)| {
                    ConflictCause::Search(failure)
                }),
                blocking: blocking(),
            });
        }
    };
    if plan.arrival_time > horizon {
        return Err(ScheduleError::Conflict {
            cause: ConflictCause::BeyondHorizon {
                arrival: plan.arrival_time,
                horizon,
            },
            blocking: blocking(),
        });
    }
    let plan = report::coordinated_plan(robot, alone, Coordinated::Timed(plan), original);
    let plan = prepared.escapes.restore(touching, 0, plan, original);
    let motion = Motion::new(
        plan.trajectory
            .iter()
            .map(|point| TimedPoint {
                t: point.t,
                point: Point::new(point.x, point.y),
            })
            .collect(),
    )
    .ok_or(PlanError::Geometry(GeometryError::TrajectoryOutOfOrder))?;
    Ok(Scheduled { plan, motion })
}

/// Indices of the `booked` motions whose space-time touches the robot's direct route: its start
/// between t = 0 and its departure, any segment of `path` at any time, or its goal at any time.
/// Only the segments near one of a motion's pieces are tested against it (a [`SegmentGrid`] over
/// the route): a route and a motion across a warehouse have a hundred and more segments each.
fn in_the_way(scenario: &Scenario, path: &[crate::geometry::Point], booked: &[MovingDisc]) -> Vec<usize> {
    let robot = &scenario.robots[0];
    let margin = scenario.parameters.separation_margin;
    let route_box = Aabb::of_points(path.iter().chain([&robot.start, &robot.goal]));
    let largest = booked.iter().map(|disc| disc.radius).fold(0.0, f64::max);
    let grown = robot.radius + largest + margin + PLANNING_SLACK + 1e-9;
    let segments = SegmentGrid::over(|| {
        path.windows(2)
            .enumerate()
            .map(|(index, segment)| (index, segment[0], segment[1]))
    });
    let every_segment: Vec<usize> = (0..path.len().saturating_sub(1)).collect();
    let mut near = Vec::new();
    let mut touches = |disc: &MovingDisc| {
        let reach = robot.radius + disc.radius + margin + PLANNING_SLACK;
        if route_box.distance_to(&motion_box(&disc.motion)) > reach + 1e-9 {
            return false;
        }
        let one = std::slice::from_ref(disc);
        let at_start = unsafe_times_at(robot.start, robot.radius, one, margin)
            .iter()
            .any(|interval| interval.start <= robot.departure);
        if at_start || !unsafe_times_at(robot.goal, robot.radius, one, margin).is_empty() {
            return true;
        }
        near.clear();
        let points = disc.motion.points();
        let pieces = points
            .windows(2)
            .map(|piece| (piece[0].point, piece[1].point))
            .chain(
                points
                    .first()
                    .filter(|_| points.len() == 1)
                    .map(|only| (only.point, only.point)),
            );
        for (from, to) in pieces {
            match segments.as_ref().filter(|grid| grid.serves(from, to)) {
                Some(grid) => {
                    let _ = grid.visit_near_segment(from, to, grown, |segment| {
                        near.push(segment);
                        ControlFlow::Continue(())
                    });
                }
                None => near.extend_from_slice(&every_segment),
            }
        }
        near.sort_unstable();
        near.dedup();
        near.iter().any(|&segment| {
            let (from, to) = (path[segment], path[segment + 1]);
            let duration = distance(from, to) / robot.speed;
            !unsafe_departures(from, to, duration, robot.radius, one, margin).is_empty()
        })
    };
    booked
        .iter()
        .enumerate()
        .filter(|(_, disc)| touches(disc))
        .map(|(index, _)| index)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    use crate::coordination::motion::{closest_approach, TimedPoint};
    use crate::coordination::safe_intervals::ReservationIndex;
    use crate::geometry::Point;
    use crate::planner::RequestSpaces;
    use crate::scenario::{Algorithm, Bounds, Parameters, Robot, Workspace};

    fn room() -> Workspace {
        Workspace {
            bounds: Bounds {
                min: Point::new(0.0, 0.0),
                max: Point::new(10.0, 10.0),
            },
            obstacles: Vec::new(),
        }
    }

    fn one_robot(start: Point, goal: Point, departure: f64, algorithm: Algorithm) -> Scenario {
        Scenario {
            workspace: room().into(),
            robots: vec![Robot {
                id: "new".to_owned(),
                start,
                goal,
                radius: 0.2,
                speed: 1.0,
                departure,
            }],
            algorithm,
            parameters: Parameters::default(),
        }
    }

    /// [`schedule_robot`] holding the goal for good.
    fn schedule(
        scenario: &Scenario,
        booked: &[MovingDisc],
        horizon: f64,
    ) -> Result<Scheduled, ScheduleError> {
        schedule_holding(scenario, booked, horizon, f64::INFINITY)
    }

    fn schedule_holding(
        scenario: &Scenario,
        booked: &[MovingDisc],
        horizon: f64,
        hold_at_goal: f64,
    ) -> Result<Scheduled, ScheduleError> {
        let mut index = ReservationIndex::with_reach(1.0);
        for disc in booked {
            index.push(disc);
        }
        schedule_robot(
            scenario,
            &RequestSpaces::new(),
            Granted {
                index: &ShiftedIndex {
                    index: Arc::new(index),
                    shift: 0.0,
                },
                largest_radius: booked.iter().map(|disc| disc.radius).fold(0.0, f64::max),
                motions: &|| booked.iter().cloned().enumerate().collect(),
            },
            horizon,
            hold_at_goal,
            &Deadline::none(),
        )
    }

    /// A robot of radius 0.2 driving from (1, 5) to (9, 5) from t = 0 at 1 m/s, then parked until `until`.
    fn crossing(until: f64) -> MovingDisc {
        let motion = Motion::new(vec![
            TimedPoint {
                t: 0.0,
                point: Point::new(1.0, 5.0),
            },
            TimedPoint {
                t: 8.0,
                point: Point::new(9.0, 5.0),
            },
        ])
        .unwrap();
        MovingDisc {
            motion,
            radius: 0.2,
            until,
        }
    }

    #[test]
    fn a_robot_crossing_a_booked_route_keeps_its_separation_for_every_algorithm() {
        for algorithm in Algorithm::ALL {
            let scenario = one_robot(Point::new(5.0, 1.0), Point::new(5.0, 9.0), 0.0, algorithm);
            let booked = [crossing(f64::INFINITY)];
            let scheduled = schedule(&scenario, &booked, 1000.0).unwrap();
            let approach = closest_approach(&scheduled.motion, &booked[0].motion);
            assert!(approach.distance >= 0.5 - 1e-6, "{algorithm:?}: {approach:?}");
            assert_eq!(scheduled.plan.arrival_time, Some(scheduled.motion.end_time()));
        }
    }

    #[test]
    fn a_goal_held_until_an_end_is_reachable_after_it() {
        let scenario = one_robot(Point::new(9.0, 1.0), Point::new(9.0, 5.0), 0.0, Algorithm::Mrpp);
        let held_for_ever = schedule(&scenario, &[crossing(f64::INFINITY)], 1000.0);
        assert!(
            matches!(&held_for_ever, Err(ScheduleError::Conflict { blocking, .. }) if blocking == &[0]),
            "{held_for_ever:?}"
        );
        let scheduled = schedule(&scenario, &[crossing(20.0)], 1000.0).unwrap();
        assert!(
            scheduled.motion.end_time() >= 20.0 - 1e-6,
            "{:?}",
            scheduled.motion
        );
    }

    /// A robot of radius 0.2 standing at (9, 3) until `leaves`, then driving to (9, 7) at 1 m/s
    /// and parked there until 100 s.
    fn passing_the_goal_at(leaves: f64) -> MovingDisc {
        let motion = Motion::new(vec![
            TimedPoint {
                t: leaves,
                point: Point::new(9.0, 3.0),
            },
            TimedPoint {
                t: leaves + 4.0,
                point: Point::new(9.0, 7.0),
            },
        ])
        .unwrap();
        MovingDisc {
            motion,
            radius: 0.2,
            until: 100.0,
        }
    }

    /// The independent check of a fitted robot: from its arrival until `hold` seconds later it
    /// stands at its goal at least r + r' + margin from `other` (sampled every millisecond and at
    /// the other's way points).
    fn goal_stays_clear(scheduled: &Scheduled, goal: Point, other: &MovingDisc, hold: f64) -> bool {
        let arrival = scheduled.motion.end_time();
        let clearance = 0.2 + other.radius + Parameters::default().separation_margin;
        let mut times: Vec<f64> = (0..=(hold * 1000.0) as usize)
            .map(|step| arrival + step as f64 / 1000.0)
            .collect();
        times.extend(other.motion.points().iter().map(|point| point.t));
        times
            .into_iter()
            .filter(|&t| t >= arrival && t <= (arrival + hold).min(other.until))
            .all(|t| distance(goal, other.motion.position(t)) >= clearance - 1e-9)
    }

    #[test]
    fn a_goal_need_be_clear_only_for_the_hold() {
        // The robot from (3, 5) reaches (9, 5) after 6 s at the earliest; the other robot drives
        // through (9, 5) (from (9, 3) to (9, 7)) leaving at `leaves`.
        let goal = Point::new(9.0, 5.0);
        let scenario = one_robot(Point::new(3.0, 5.0), goal, 0.0, Algorithm::Mrpp);
        // Passing 30 s after the earliest arrival: a 10 s hold does not wait for it, holding for
        // good does.
        let late = passing_the_goal_at(36.0);
        let held = schedule_holding(&scenario, std::slice::from_ref(&late), 1000.0, 10.0).unwrap();
        assert!((held.motion.end_time() - 6.0).abs() < 1e-6, "{:?}", held.motion);
        assert!(goal_stays_clear(&held, goal, &late, 10.0));
        let for_good = schedule(&scenario, std::slice::from_ref(&late), 1000.0).unwrap();
        assert!(for_good.motion.end_time() > 36.0, "{:?}", for_good.motion);
        // Passing 5 s after the earliest arrival: a 10 s hold must wait until it has gone by.
        let soon = passing_the_goal_at(11.0);
        let held = schedule_holding(&scenario, std::slice::from_ref(&soon), 1000.0, 10.0).unwrap();
        assert!(held.motion.end_time() > 11.0, "{:?}", held.motion);
        assert!(goal_stays_clear(&held, goal, &soon, 10.0));
    }

    #[test]
    fn a_plan_beyond_the_horizon_is_a_conflict_naming_the_reservation() {
        let scenario = one_robot(Point::new(9.0, 1.0), Point::new(9.0, 5.0), 0.0, Algorithm::Mrpp);
        let outcome = schedule(&scenario, &[crossing(20.0)], 10.0);
        match outcome {
            Err(ScheduleError::Conflict {
                blocking,
                cause: ConflictCause::BeyondHorizon { arrival, horizon },
            }) => {
                assert_eq!(blocking, vec![0]);
                assert!(arrival > horizon && horizon == 10.0, "{arrival} {horizon}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_reservation_far_away_is_not_named_and_does_not_delay() {
        let scenario = one_robot(Point::new(1.0, 1.0), Point::new(3.0, 1.0), 0.0, Algorithm::Ca);
        let scheduled = schedule(&scenario, &[crossing(f64::INFINITY)], 1000.0).unwrap();
        assert!((scheduled.motion.end_time() - 2.0).abs() < 1e-9);
        assert!(in_the_way(&scenario, &scheduled.plan.waypoints, &[crossing(f64::INFINITY)]).is_empty());
    }

    #[test]
    fn a_start_crossed_before_departure_is_a_conflict() {
        let scenario = one_robot(Point::new(5.0, 5.0), Point::new(5.0, 9.0), 10.0, Algorithm::Mrpp);
        let outcome = schedule(&scenario, &[crossing(f64::INFINITY)], 1000.0);
        assert!(
            matches!(&outcome, Err(ScheduleError::Conflict { blocking, .. }) if blocking == &[0]),
            "{outcome:?}"
        );
    }

    #[test]
    fn a_robot_walled_in_is_unreachable_and_two_robots_are_invalid() {
        let mut scenario = one_robot(Point::new(1.0, 1.0), Point::new(9.0, 9.0), 0.0, Algorithm::Mrpp);
        Arc::make_mut(&mut scenario.workspace).obstacles = vec![crate::scenario::Obstacle {
            id: "wall".to_owned(),
            vertices: vec![
                Point::new(5.0, 0.0),
                Point::new(5.5, 0.0),
                Point::new(5.5, 10.0),
                Point::new(5.0, 10.0),
            ],
        }];
        assert!(matches!(
            schedule(&scenario, &[], 1000.0),
            Err(ScheduleError::Unreachable {
                cause: Unreachable::SeparateRegions { radius },
                ..
            }) if radius == scenario.robots[0].radius
        ));
        let mut two = one_robot(Point::new(1.0, 1.0), Point::new(3.0, 1.0), 0.0, Algorithm::Mrpp);
        let mut second = two.robots[0].clone();
        second.id = "other".to_owned();
        second.start = Point::new(1.0, 3.0);
        second.goal = Point::new(3.0, 3.0);
        two.robots.push(second);
        assert!(matches!(
            schedule(&two, &[], 1000.0),
            Err(ScheduleError::Plan(PlanError::Invalid(_)))
        ));
    }

    /// [`in_the_way`] tested segment by segment against every motion, as it was before the grid.
    fn in_the_way_by_full_scan(scenario: &Scenario, path: &[Point], booked: &[MovingDisc]) -> Vec<usize> {
        let robot = &scenario.robots[0];
        let margin = scenario.parameters.separation_margin;
        let touches = |disc: &MovingDisc| {
            let one = std::slice::from_ref(disc);
            unsafe_times_at(robot.start, robot.radius, one, margin)
                .iter()
                .any(|interval| interval.start <= robot.departure)
                || path.windows(2).any(|segment| {
                    let duration = distance(segment[0], segment[1]) / robot.speed;
                    !unsafe_departures(segment[0], segment[1], duration, robot.radius, one, margin).is_empty()
                })
                || !unsafe_times_at(robot.goal, robot.radius, one, margin).is_empty()
        };
        (0..booked.len())
            .filter(|&index| touches(&booked[index]))
            .collect()
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, ..Default::default() })]

        #[test]
        fn the_reservations_in_the_way_are_those_the_full_scan_finds(
            path in proptest::collection::vec((0.0..40.0f64, 0.0..40.0f64), 2..40),
            motions in proptest::collection::vec(
                (
                    proptest::collection::vec((0.0..4.0f64, -20.0..60.0f64, -20.0..60.0f64), 1..8),
                    0.1..1.5f64,
                    0.0..60.0f64,
                ),
                0..16,
            ),
            departure in 0.0..10.0f64,
            margin in 0.0..0.5f64,
        ) {
            let path: Vec<Point> = path.into_iter().map(|(x, y)| Point::new(x, y)).collect();
            let booked: Vec<MovingDisc> = motions
                .into_iter()
                .map(|(steps, radius, until)| {
                    let mut t = 0.0;
                    let points = steps
                        .into_iter()
                        .map(|(dt, x, y)| {
                            t += dt;
                            TimedPoint { t, point: Point::new(x, y) }
                        })
                        .collect();
                    MovingDisc { motion: Motion::new(points).unwrap(), radius, until }
                })
                .collect();
            let mut scenario = one_robot(path[0], *path.last().unwrap(), departure, Algorithm::Mrpp);
            scenario.parameters.separation_margin = margin;
            proptest::prop_assert_eq!(
                in_the_way(&scenario, &path, &booked),
                in_the_way_by_full_scan(&scenario, &path, &booked)
            );
        }
    }
}
