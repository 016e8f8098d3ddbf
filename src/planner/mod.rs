//! The paper's planners: MRPP (visibility graph), CA and OCA (central-baseline reduced graphs).
//!
//! [`plan`] validates a scenario, checks every start and goal against the robot's configuration
//! space, and plans each robot alone (time = distance / speed). Configuration spaces and visibility
//! graphs come from a [`SpaceSource`], once per distinct inflation: [`plan`] uses a per-call
//! [`RequestSpaces`]; a service passes a cache keyed by (map hash, [`SpaceKey`]) to [`plan_with`].
//! Lower layers ([`plan_robot`], [`central::reduced_graph_search`]) are public for coordination.

pub mod baseline;
pub mod central;
pub mod mrpp;
pub mod oca;
pub mod placement;
pub mod prepared;
pub mod report;

use std::sync::Arc;
use std::time::{Duration, Instant};

pub use prepared::{PreparedSpace, RequestSpaces, SpaceKey, SpaceSource};
pub use report::Route;

use crate::error::PlanError;
use crate::result::{PlanResult, Timings};
use crate::scenario::{Algorithm, Parameters, Robot, Scenario};
use crate::validate::validate_scenario;

/// The spaces one robot is planned in.
#[derive(Debug, Clone)]
pub struct RobotSpaces {
    /// Obstacles inflated by the robot's radius: validity, MRPP, CA, OCA clearances.
    pub robot: Arc<PreparedSpace>,
    /// OCA only: obstacles inflated by radius + safety distance.
    pub safety: Option<Arc<PreparedSpace>>,
}

/// Plans every robot of `scenario` alone, building each configuration space once.
pub fn plan(scenario: &Scenario) -> Result<PlanResult, PlanError> {
    plan_with(scenario, &RequestSpaces::new())
}

/// [`plan`] with configuration spaces and visibility graphs from `spaces`. `graph_build` counts the
/// time spent obtaining them (near zero on a cache hit) and building a visibility graph on demand;
/// `search` counts the per-robot work, including CA/OCA reduced graphs, which belong to the query.
pub fn plan_with(scenario: &Scenario, spaces: &dyn SpaceSource) -> Result<PlanResult, PlanError> {
    validate_scenario(scenario)?;
    let workspace = &scenario.workspace;
    let parameters = &scenario.parameters;
    let arc_segments = parameters.arc_segments;
    let mut graph_build = Duration::ZERO;

    let mut robot_spaces = Vec::with_capacity(scenario.robots.len());
    for (index, robot) in scenario.robots.iter().enumerate() {
        let started = Instant::now();
        let space = spaces.prepared_space(workspace, robot.radius, arc_segments)?;
        graph_build += started.elapsed();
        placement::check_placement(scenario, index, space.cspace())?;
        robot_spaces.push(space);
    }

    let started = Instant::now();
    let original = spaces.prepared_space(workspace, 0.0, arc_segments)?;
    let mut planned_in = Vec::with_capacity(robot_spaces.len());
    for (robot, space) in scenario.robots.iter().zip(robot_spaces) {
        let safety = match scenario.algorithm {
            Algorithm::Oca => {
                let inflation = robot.radius + parameters.safety_distance;
                Some(spaces.prepared_space(workspace, inflation, arc_segments)?)
            }
            Algorithm::Mrpp | Algorithm::Ca => None,
        };
        if scenario.algorithm == Algorithm::Mrpp {
            space.visibility_graph();
        }
        planned_in.push(RobotSpaces { robot: space, safety });
    }
    graph_build += started.elapsed();

    let mut search = Duration::ZERO;
    let mut robots = Vec::with_capacity(scenario.robots.len());
    for (robot, spaces) in scenario.robots.iter().zip(&planned_in) {
        let started = Instant::now();
        let route = plan_robot(robot, scenario.algorithm, parameters, spaces);
        search += started.elapsed().saturating_sub(route.graph_build);
        graph_build += route.graph_build;
        robots.push(report::robot_plan(robot, route, original.cspace()));
    }

    Ok(PlanResult {
        algorithm: scenario.algorithm,
        summary: report::summary(&robots),
        robots,
        timings_ms: Timings {
            graph_build: milliseconds(graph_build),
            search: milliseconds(search),
        },
    })
}

/// Plans `robot` alone with `algorithm`. Its start and goal must be free in `spaces.robot`
/// (see [`placement::check_placement`]); for OCA without a safety space the robot space is used.
pub fn plan_robot(
    robot: &Robot,
    algorithm: Algorithm,
    parameters: &Parameters,
    spaces: &RobotSpaces,
) -> Route {
    let (start, goal) = (robot.start, robot.goal);
    match algorithm {
        Algorithm::Mrpp => mrpp::plan_mrpp(start, goal, &spaces.robot, parameters.search),
        Algorithm::Ca => central::plan_ca(start, goal, &spaces.robot, parameters),
        Algorithm::Oca => {
            let safety = spaces.safety.as_deref().unwrap_or(&spaces.robot);
            oca::plan_oca(start, goal, &spaces.robot, safety, parameters)
        }
    }
}

fn milliseconds(duration: Duration) -> f64 {
    duration.as_secs_f64() * 1e3
}
