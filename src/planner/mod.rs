//! The paper's planners: MRPP (visibility graph), CA and OCA (central-baseline reduced graphs).
//!
//! [`plan`] validates a scenario, checks every start and goal against the robot's configuration
//! space, plans each robot's route alone, and then coordinates the fleet (`parameters.coordination`):
//! sequential space-time reservations ([`fleet`]; one robot into a schedule of granted ones:
//! [`reservation`]), the paper's edge penalties ([`penalty`]) or none; every result is measured
//! for separation and λ2 ([`team`]). Configuration spaces and visibility
//! graphs come from a [`SpaceSource`], once per distinct inflation: [`plan`] uses a per-call
//! [`RequestSpaces`]; a service passes a cache keyed by (map hash, [`SpaceKey`]) to [`plan_with`]
//! in its [`PlanOptions`].
//! The submodules are the crate's own; what the edges and the tests need is re-exported here.

pub(crate) mod baseline;
pub(crate) mod ccbs_lane;
pub(crate) mod central;
pub(crate) mod central_query;
pub(crate) mod fleet;
pub(crate) mod mrpp;
pub(crate) mod oca;
pub(crate) mod penalty;
pub(crate) mod placement;
pub(crate) mod prepared;
pub(crate) mod reduced_graph;
pub(crate) mod report;
pub(crate) mod reservation;
pub(crate) mod route;
pub(crate) mod side_steps;
pub(crate) mod team;

use std::sync::Arc;
use std::time::{Duration, Instant};

pub use central::EdgeEvaluation;
pub use prepared::{PreparedSpace, RequestSpaces, SpaceKey, SpaceSource};
pub use route::Route;

use crate::coordination::ccbs::Splitting;
use crate::deadline::{Deadline, NO_DEADLINE};
use crate::error::PlanError;
use crate::result::{
    CcbsSplitting, CcbsSummary, Objective, PlanResult, RobotPlan, RobotStatus, Solver, Timings,
};
use crate::scenario::{Algorithm, Coordination, Parameters, Robot, Scenario};
use crate::validate::validate_scenario;

/// The spaces one robot is planned in.
#[derive(Debug, Clone)]
pub struct RobotSpaces {
    /// Obstacles inflated by the robot's radius: validity, MRPP, CA, OCA clearances.
    pub robot: Arc<PreparedSpace>,
    /// OCA only: obstacles inflated by radius + safety distance.
    pub safety: Option<Arc<PreparedSpace>>,
}

impl RobotSpaces {
    /// The space a coordinated robot's side steps and wait points are placed in: for OCA the
    /// safety space (radius + safety distance), so that waiting aside keeps the distance OCA's
    /// route keeps, unless the route fell back to the radius space and is not free in the safety
    /// space (its `fallback` says so); the robot's space otherwise.
    pub fn coordination_space(&self, route: &Route) -> &crate::geometry::ConfigurationSpace {
        self.coordination_prepared(route).cspace()
    }

    /// The prepared space of [`Self::coordination_space`] (with its side-step cache).
    pub fn coordination_prepared(&self, route: &Route) -> &PreparedSpace {
        match (&self.safety, route.waypoints.as_deref()) {
            (Some(safety), Some(path)) if !route.fallback || central::path_is_free(safety.cspace(), path) => {
                safety
            }
            _ => &self.robot,
        }
    }
}

/// Plans every robot of `scenario` alone, building each configuration space once.
pub fn plan(scenario: &Scenario) -> Result<PlanResult, PlanError> {
    plan_with(scenario, PlanOptions::on(&RequestSpaces::new()))
}

/// How [`plan_with`] runs, beyond its scenario.
#[derive(Clone, Copy)]
pub struct PlanOptions<'a> {
    /// Where configuration spaces and visibility graphs come from: a per-call
    /// [`RequestSpaces`], or a service's cache keyed by (map hash, [`SpaceKey`]).
    pub spaces: &'a dyn SpaceSource,
    /// The scenario already passed [`validate_scenario`] (a service may validate before it
    /// queues the work). Unvalidated input then gives errors or meaningless numbers, never a
    /// panic. Start and goal placement is checked either way: it needs the configuration space.
    pub validated: bool,
    /// Planning gives up with [`PlanError::DeadlineExceeded`] once this expires (checked while
    /// visibility graphs are built, between robots and during the space-time searches).
    pub deadline: &'a Deadline,
}

impl<'a> PlanOptions<'a> {
    /// Spaces from `spaces`, the scenario validated by [`plan_with`], no deadline.
    pub fn on(spaces: &'a dyn SpaceSource) -> Self {
        Self {
            spaces,
            validated: false,
            deadline: &NO_DEADLINE,
        }
    }

    /// The scenario already passed [`validate_scenario`].
    pub fn validated(self) -> Self {
        Self {
            validated: true,
            ..self
        }
    }

    /// Gives up once `deadline` expires.
    pub fn until(self, deadline: &'a Deadline) -> Self {
        Self { deadline, ..self }
    }
}

/// Plans every robot of `scenario` as `options` say, then coordinates the fleet. `graph_build`
/// counts the time spent obtaining the spaces (near zero on a cache hit) and building a
/// visibility graph on demand; `search` counts the per-robot work, including CA/OCA reduced
/// graphs, which belong to the query.
pub fn plan_with(scenario: &Scenario, options: PlanOptions<'_>) -> Result<PlanResult, PlanError> {
    if !options.validated {
        validate_scenario(scenario)?;
    }
    let PlanOptions { spaces, deadline, .. } = options;
    let prepared = prepare_until(scenario, spaces, deadline)?;
    let touching = scenario;
    let planned = prepared.escapes.planned_scenario(touching);
    let scenario: &Scenario = &planned;
    let coordination = scenario.parameters.coordination;
    let edges = match coordination {
        Coordination::Reservations | Coordination::Penalty | Coordination::Ccbs => EdgeEvaluation::All,
        Coordination::None => EdgeEvaluation::Lazy,
    };
    let mut graph_build = prepared.graph_build;
    let mut search = Duration::ZERO;
    let mut routes = Vec::with_capacity(scenario.robots.len());
    for (robot, spaces) in scenario.robots.iter().zip(&prepared.robots) {
        if deadline.is_expired() {
            return Err(PlanError::DeadlineExceeded);
        }
        let started = Instant::now();
        let route = plan_robot_with(robot, scenario.algorithm, &scenario.parameters, spaces, edges);
        search += started.elapsed().saturating_sub(route.graph_build);
        graph_build += route.graph_build;
        routes.push(route);
    }
    let started = Instant::now();
    let run = match coordination {
        Coordination::None => fleet::FleetRun::independent(routes.len()),
        Coordination::Reservations | Coordination::Penalty | Coordination::Ccbs => {
            let roadmaps: Vec<Option<fleet::RobotRoadmap>> = routes
                .iter()
                .enumerate()
                .map(|(index, route)| fleet::robot_roadmap(scenario, &prepared, index, route))
                .collect();
            match coordination {
                Coordination::Reservations => {
                    fleet::reserve(scenario, &prepared, &routes, &roadmaps, deadline)?
                }
                Coordination::Ccbs => fleet::ccbs(scenario, &prepared, &routes, &roadmaps, deadline)?,
                _ => penalty::penalise(scenario, &roadmaps, deadline)?,
            }
        }
    };
    let original = prepared.original.cspace();
    let robots: Vec<RobotPlan> = scenario
        .robots
        .iter()
        .zip(routes)
        .zip(run.robots.iter().cloned())
        .enumerate()
        .map(|(index, ((robot, route), coordinated))| {
            let plan = report::coordinated_plan(
                robot,
                report::robot_plan(robot, route, original),
                coordinated,
                original,
            );
            prepared.escapes.restore(touching, index, plan, original)
        })
        .collect();
    let mut robots = robots;
    for &index in &run.safety_given_up {
        if let Some(plan) = robots
            .get_mut(index)
            .filter(|plan| plan.status == RobotStatus::Planned)
        {
            plan.fallback = true;
        }
    }
    if matches!(coordination, Coordination::Reservations | Coordination::Ccbs) {
        for (index, plan) in robots.iter_mut().enumerate() {
            if plan.status == RobotStatus::Planned {
                plan.solver = Some(if run.placed_by_ccbs.contains(&index) {
                    Solver::Ccbs
                } else {
                    Solver::Prioritized
                });
            }
        }
    }
    let team = team::team_report(&touching.robots, &robots, &touching.parameters);
    let mut summary = report::summary(&robots, &run, &team);
    summary.objective = match coordination {
        Coordination::Reservations => Objective::SequentialEarliestArrival,
        Coordination::Ccbs => Objective::SumOfArrivalTimes,
        Coordination::Penalty | Coordination::None => Objective::IndividualShortestPaths,
    };
    summary.ccbs = run.ccbs.map(|stats| CcbsSummary {
        expansions: stats.expansions,
        generated: stats.generated,
        low_level_searches: stats.low_level_searches,
        time_ms: milliseconds(stats.elapsed),
        group_size: run.ccbs_group_size,
        splitting: match stats.splitting {
            Splitting::AgainstActions => CcbsSplitting::AgainstActions,
            Splitting::AgainstPlans => CcbsSplitting::AgainstPlans,
        },
    });
    let coordination_time = started.elapsed();
    Ok(PlanResult {
        algorithm: scenario.algorithm,
        coordination,
        robots,
        summary,
        lambda2_history: team.lambda2_history,
        min_lambda2: team.min_lambda2,
        lambda2_below_minimum: team.lambda2_below_minimum,
        relay_suggestions: team.relay_suggestions,
        timings_ms: Timings {
            graph_build: milliseconds(graph_build),
            search: milliseconds(search),
            coordination: milliseconds(coordination_time),
        },
    })
}

/// The spaces a validated scenario is planned in, with every start and goal checked.
#[derive(Debug, Clone)]
pub struct PreparedScenario {
    /// Per robot, in scenario order.
    pub robots: Vec<RobotSpaces>,
    /// The uninflated obstacles (inflation 0), for clearances.
    pub original: Arc<PreparedSpace>,
    /// Wall-clock time spent obtaining the spaces (and, for MRPP, their visibility graphs).
    pub graph_build: Duration,
    /// Escape points of starts and goals that touch an obstacle but are not free in the
    /// conservative configuration space: robots are planned in
    /// [`placement::Escapes::planned_scenario`], never in the scenario itself, and their plans
    /// turned back by [`placement::Escapes::restore`].
    pub escapes: placement::Escapes,
}

/// Obtains from `spaces` the configuration space of every robot (and for OCA its safety space,
/// inflated by radius + safety distance), checks every start and goal against the original
/// obstacles and finds their escape points into the robot's space
/// ([`placement::check_placement`]), and for MRPP builds the visibility graphs up front.
pub fn prepare(scenario: &Scenario, spaces: &dyn SpaceSource) -> Result<PreparedScenario, PlanError> {
    prepare_until(scenario, spaces, &NO_DEADLINE)
}

/// [`prepare`] that gives up with [`PlanError::DeadlineExceeded`] when `deadline` expires while
/// a visibility graph is built.
pub fn prepare_until(
    scenario: &Scenario,
    spaces: &dyn SpaceSource,
    deadline: &Deadline,
) -> Result<PreparedScenario, PlanError> {
    let started = Instant::now();
    let workspace = &scenario.workspace;
    let parameters = &scenario.parameters;
    let arc_segments = parameters.arc_segments;
    let mut robot_spaces = Vec::with_capacity(scenario.robots.len());
    let mut escapes = placement::Escapes::default();
    for (index, robot) in scenario.robots.iter().enumerate() {
        let space = spaces.prepared_space(workspace, robot.radius, arc_segments)?;
        escapes
            .robots
            .push(placement::check_placement(scenario, index, space.cspace())?);
        robot_spaces.push(space);
    }
    let original = spaces.prepared_space(workspace, 0.0, arc_segments)?;
    let mut robots = Vec::with_capacity(robot_spaces.len());
    for (robot, space) in scenario.robots.iter().zip(robot_spaces) {
        let safety = match scenario.algorithm {
            Algorithm::Oca => {
                let inflation = robot.radius + parameters.safety_distance;
                Some(spaces.prepared_space(workspace, inflation, arc_segments)?)
            }
            Algorithm::Mrpp | Algorithm::Ca => None,
        };
        if scenario.algorithm == Algorithm::Mrpp {
            space.visibility_graph_until(deadline)?;
        }
        robots.push(RobotSpaces { robot: space, safety });
    }
    Ok(PreparedScenario {
        robots,
        original,
        graph_build: started.elapsed(),
        escapes,
    })
}

/// Plans `robot` alone with `algorithm`. Its start and goal must be free in `spaces.robot` (a
/// robot of [`placement::Escapes::planned_scenario`]); for OCA without a safety space the robot
/// space is used.
pub fn plan_robot(
    robot: &Robot,
    algorithm: Algorithm,
    parameters: &Parameters,
    spaces: &RobotSpaces,
) -> Route {
    plan_robot_with(robot, algorithm, parameters, spaces, EdgeEvaluation::Lazy)
}

/// [`plan_robot`], choosing how much of a CA/OCA reduced graph is evaluated: with
/// [`EdgeEvaluation::All`] the route's `reduced_graph` holds every visible edge, ready for
/// space-time planning on it.
pub fn plan_robot_with(
    robot: &Robot,
    algorithm: Algorithm,
    parameters: &Parameters,
    spaces: &RobotSpaces,
    edges: EdgeEvaluation,
) -> Route {
    let (start, goal) = (robot.start, robot.goal);
    match algorithm {
        Algorithm::Mrpp => mrpp::plan_mrpp(start, goal, &spaces.robot, parameters.search.into()),
        Algorithm::Ca => central::plan_ca(start, goal, &spaces.robot, &parameters.into(), edges),
        Algorithm::Oca => {
            let safety = spaces.safety.as_deref().unwrap_or(&spaces.robot);
            oca::plan_oca(start, goal, &spaces.robot, safety, &parameters.into(), edges)
        }
    }
}

fn milliseconds(duration: Duration) -> f64 {
    duration.as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{p, Point};
    use crate::planner::central::path_is_free;
    use crate::result::RobotStatus;
    use crate::sample_maps::paper_scenario;
    use crate::scenario::{Bounds, Obstacle, Search, Workspace};

    fn run(scenario: &Scenario) -> Result<PlanResult, PlanError> {
        plan(scenario)
    }

    fn paper(algorithm: Algorithm) -> Scenario {
        Scenario {
            algorithm,
            ..paper_scenario()
        }
    }

    fn independent(algorithm: Algorithm) -> Scenario {
        let mut scenario = paper(algorithm);
        scenario.parameters.coordination = Coordination::None;
        scenario
    }

    fn robot(id: &str, start: Point, goal: Point) -> Robot {
        Robot {
            id: id.to_owned(),
            start,
            goal,
            radius: 0.2,
            speed: 0.5,
            departure: 0.0,
        }
    }

    fn rectangle(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
        Obstacle {
            id: id.to_owned(),
            vertices: vec![p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1)],
        }
    }

    fn map(obstacles: Vec<Obstacle>, robots: Vec<Robot>, algorithm: Algorithm) -> Scenario {
        Scenario {
            workspace: Workspace {
                bounds: Bounds {
                    min: p(0.0, 0.0),
                    max: p(10.0, 10.0),
                },
                obstacles,
            }
            .into(),
            robots,
            algorithm,
            parameters: Parameters::default(),
        }
    }

    #[test]
    fn every_algorithm_plans_the_paper_map_on_free_segments() {
        let modes = [
            Coordination::Reservations,
            Coordination::Penalty,
            Coordination::None,
        ];
        for (algorithm, coordination) in Algorithm::ALL.into_iter().flat_map(|a| modes.map(|c| (a, c))) {
            let mut scenario = paper(algorithm);
            scenario.parameters.coordination = coordination;
            let result = run(&scenario).unwrap();
            assert_eq!((result.algorithm, result.coordination), (algorithm, coordination));
            assert_eq!(result.summary.planned, 5, "{algorithm:?}");
            for (robot, plan) in scenario.robots.iter().zip(&result.robots) {
                let space = PreparedSpace::build(&scenario.workspace, robot.radius, 32).unwrap();
                assert_eq!(plan.status, RobotStatus::Planned);
                assert_eq!(plan.waypoints.first(), Some(&robot.start));
                assert_eq!(plan.waypoints.last(), Some(&robot.goal));
                assert!(
                    path_is_free(space.cspace(), &plan.waypoints),
                    "{algorithm:?} {}",
                    robot.id
                );
                let arrival = plan.arrival_time.unwrap();
                let wait = plan.wait_time.unwrap();
                assert!((arrival - (plan.length / robot.speed + wait)).abs() < 1e-9);
                if coordination == Coordination::Reservations {
                    assert!(plan.trajectory.len() >= plan.waypoints.len());
                } else {
                    assert_eq!(plan.trajectory.len(), plan.waypoints.len());
                    assert_eq!(wait, 0.0);
                }
                assert!(plan.min_clearance.unwrap() >= robot.radius - 1e-9);
            }
            if coordination == Coordination::Reservations {
                assert!(result.summary.conflicts.is_empty(), "{algorithm:?}");
                assert!(result.summary.min_separation.unwrap() >= 0.1 - 1e-6);
            }
            assert!(!result.lambda2_history.is_empty());
            assert_eq!(result.summary.sequence.len(), 5);
            let total: f64 = result.robots.iter().map(|plan| plan.length).sum();
            assert!((result.summary.total_length - total).abs() < 1e-9);
            assert!(result.timings_ms.graph_build > 0.0);
        }
    }

    #[test]
    fn ca_and_oca_paths_are_never_shorter_than_mrpp() {
        let shortest = run(&independent(Algorithm::Mrpp)).unwrap();
        for algorithm in [Algorithm::Ca, Algorithm::Oca] {
            let result = run(&independent(algorithm)).unwrap();
            for (central, exact) in result.robots.iter().zip(&shortest.robots) {
                assert!(
                    central.length >= exact.length - 1e-9,
                    "{algorithm:?} {}",
                    central.id
                );
            }
        }
    }

    #[test]
    fn astar_and_dijkstra_give_the_same_lengths() {
        for algorithm in Algorithm::ALL {
            let dijkstra = run(&paper(algorithm)).unwrap();
            let mut scenario = paper(algorithm);
            scenario.parameters.search = Search::Astar;
            let astar = run(&scenario).unwrap();
            for (a, b) in dijkstra.robots.iter().zip(&astar.robots) {
                assert!(
                    (a.length - b.length).abs() <= 1e-9 * a.length.max(1.0),
                    "{algorithm:?} {}",
                    a.id
                );
            }
        }
    }

    #[test]
    fn a_start_inside_an_inflated_obstacle_is_rejected_with_its_field_obstacle_and_radius() {
        let mut scenario = paper(Algorithm::Ca);
        scenario.robots[0].start = p(2.1, 1.5);
        match run(&scenario) {
            Err(PlanError::Invalid(error)) => {
                assert_eq!(error.field.to_string(), "robots[0].start");
                assert!(error.message.contains("obstacle O1"), "{}", error.message);
                assert!(error.message.contains("radius 0.2 m"), "{}", error.message);
            }
            other => panic!("expected an invalid start, got {other:?}"),
        }
        let mut scenario = paper(Algorithm::Mrpp);
        scenario.robots[3].goal = p(4.4, 3.6);
        let error = run(&scenario).unwrap_err();
        assert!(error.to_string().contains("robots[3].goal"), "{error}");
        assert!(error.to_string().contains("inside obstacle O6"), "{error}");
    }

    #[test]
    fn a_goal_enclosed_with_the_walls_is_unreachable_while_the_others_plan() {
        // An L-shaped wall closes the top-right corner of the map into a pocket.
        let wall = Obstacle {
            id: "L".to_owned(),
            vertices: vec![
                p(6.5, 6.5),
                p(10.0, 6.5),
                p(10.0, 7.0),
                p(7.0, 7.0),
                p(7.0, 10.0),
                p(6.5, 10.0),
            ],
        };
        for algorithm in Algorithm::ALL {
            let robots = vec![
                robot("trapped", p(1.0, 1.0), p(8.5, 8.5)),
                robot("free", p(1.0, 2.0), p(5.0, 1.5)),
            ];
            let result = run(&map(vec![wall.clone()], robots, algorithm)).unwrap();
            let trapped = &result.robots[0];
            assert_eq!(trapped.status, RobotStatus::Unreachable, "{algorithm:?}");
            assert!(trapped.reason.as_deref().unwrap_or("").contains("radius 0.2 m"));
            assert!(trapped.waypoints.is_empty() && trapped.arrival_time.is_none());
            assert_eq!(result.robots[1].status, RobotStatus::Planned);
            assert_eq!((result.summary.planned, result.summary.unreachable), (1, 1));
        }
    }

    #[test]
    fn oca_passes_a_gap_closed_by_the_safety_distance_by_falling_back() {
        // 0.8 m between the walls: open for a 0.2 m robot, closed with a 0.3 m safety distance.
        let obstacles = vec![
            rectangle("low", 4.0, 0.0, 6.0, 4.6),
            rectangle("high", 4.0, 5.4, 6.0, 10.0),
        ];
        let mut scenario = map(
            obstacles,
            vec![robot("R1", p(1.0, 5.0), p(9.0, 5.0))],
            Algorithm::Oca,
        );
        scenario.parameters.safety_distance = 0.3;
        let plan = &run(&scenario).unwrap().robots[0];
        assert_eq!(plan.status, RobotStatus::Planned);
        assert!(plan.fallback);
        assert!((plan.length - 8.0).abs() < 1e-9);
    }

    #[test]
    fn an_expired_deadline_stops_planning_in_every_mode() {
        for coordination in [
            Coordination::Reservations,
            Coordination::Penalty,
            Coordination::None,
        ] {
            let mut scenario = paper(Algorithm::Mrpp);
            scenario.parameters.coordination = coordination;
            let expired = Deadline::within(Duration::ZERO);
            let outcome = plan_with(&scenario, PlanOptions::on(&RequestSpaces::new()).until(&expired));
            assert_eq!(outcome, Err(PlanError::DeadlineExceeded), "{coordination:?}");
        }
    }

    #[test]
    fn spaces_are_built_once_per_distinct_inflation() {
        let spaces = RequestSpaces::new();
        plan_with(&paper(Algorithm::Mrpp), PlanOptions::on(&spaces)).unwrap();
        assert_eq!(spaces.len(), 2, "radius 0.2 m and the original obstacles");
        plan_with(&paper(Algorithm::Oca), PlanOptions::on(&spaces)).unwrap();
        assert_eq!(spaces.len(), 3, "and radius + safety distance 0.4 m");
    }

    #[test]
    fn a_robot_at_its_goal_and_a_map_without_obstacles() {
        let robots = vec![
            robot("still", p(3.0, 2.0), p(3.0, 2.0)),
            robot("straight", p(1.0, 1.0), p(4.0, 5.0)),
        ];
        for algorithm in Algorithm::ALL {
            let result = run(&map(Vec::new(), robots.clone(), algorithm)).unwrap();
            assert_eq!(result.robots[0].waypoints, vec![p(3.0, 2.0)]);
            assert_eq!(result.robots[0].arrival_time, Some(0.0));
            assert_eq!(result.robots[1].waypoints, vec![p(1.0, 1.0), p(4.0, 5.0)]);
            assert_eq!(result.robots[1].arrival_time, Some(10.0));
            assert_eq!(result.robots[1].min_clearance, None);
        }
    }
}
