//! Side-by-side comparison of the three planners on one scenario, as in the paper's Tables 1–3 and
//! 5–7: path lengths, their percentage differences, arrival times, clearances, separation, graph
//! sizes, λ2 and computation time.
//!
//! [`compare`] plans the scenario three times with `algorithm` overridden (MRPP, then CA, then OCA)
//! and everything else as given. The runs share one [`RequestSpaces`]: the configuration spaces all
//! three plan in (each robot radius, and the uninflated obstacles for clearances) are built once,
//! before the runs, and timed separately as [`Comparison::shared_build_ms`]. Each run's own timings
//! then cover what is particular to its algorithm (OCA's safety-inflated spaces, visibility graphs,
//! reduced graphs, searches, coordination). A visibility graph is built once per space: MRPP, which
//! runs first, pays for those of the robot spaces, and a CA/OCA fallback onto one reuses it.
//!
//! The document (and later `POST /v1/compare`) uses these field names as a public contract.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::deadline::Deadline;
use crate::error::PlanError;
use crate::planner::{plan_with, PlanOptions, RequestSpaces, SpaceSource};
use crate::result::{GraphSize, PlanResult, RobotPlan, RobotStatus, Timings};
use crate::scenario::{Algorithm, Coordination, Scenario};
use crate::validate::validate_scenario;

/// One value for each of the three planners.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, Default, PartialEq, utoipa::ToSchema)]
pub struct PerAlgorithm<T> {
    pub mrpp: T,
    pub ca: T,
    pub oca: T,
}

impl<T> PerAlgorithm<T> {
    /// The value of each algorithm computed by `value`, called in the order MRPP, CA, OCA.
    pub fn from_fn(mut value: impl FnMut(Algorithm) -> T) -> Self {
        Self {
            mrpp: value(Algorithm::Mrpp),
            ca: value(Algorithm::Ca),
            oca: value(Algorithm::Oca),
        }
    }

    pub fn get(&self, algorithm: Algorithm) -> &T {
        match algorithm {
            Algorithm::Mrpp => &self.mrpp,
            Algorithm::Ca => &self.ca,
            Algorithm::Oca => &self.oca,
        }
    }

    /// Applies `convert` to every value, in the order MRPP, CA, OCA.
    pub fn map<'a, U>(&'a self, mut convert: impl FnMut(&'a T) -> U) -> PerAlgorithm<U> {
        PerAlgorithm::from_fn(|algorithm| convert(self.get(algorithm)))
    }

    /// The values in the order of [`Algorithm::ALL`].
    pub fn values(&self) -> [&T; 3] {
        [&self.mrpp, &self.ca, &self.oca]
    }
}

/// The OpenAPI schemas of [`PerAlgorithm`] of a named type: the three values refer to that
/// type's schema (utoipa would inline a copy of it into every generic instance, and generated
/// clients would get three incompatible classes).
mod per_algorithm_schemas {
    #![allow(dead_code)]
    use super::{ComputationTime, GraphSize, PlanResult, RobotStatus};

    macro_rules! per_algorithm_schema {
        ($name:ident, $schema_name:ident, $value:ty) => {
            /// One value for each of the three planners.
            #[derive(utoipa::ToSchema)]
            #[schema(as = $schema_name)]
            pub struct $name {
                pub mrpp: $value,
                pub ca: $value,
                pub oca: $value,
            }
        };
    }

    per_algorithm_schema!(PerAlgorithmPlanResult, PerAlgorithm_PlanResult, PlanResult);
    per_algorithm_schema!(PerAlgorithmRobotStatus, PerAlgorithm_RobotStatus, RobotStatus);
    per_algorithm_schema!(PerAlgorithmGraphSize, PerAlgorithm_GraphSize, GraphSize);
    per_algorithm_schema!(
        PerAlgorithmComputationTime,
        PerAlgorithm_ComputationTime,
        ComputationTime
    );
}
use per_algorithm_schemas::{
    PerAlgorithmComputationTime, PerAlgorithmGraphSize, PerAlgorithmPlanResult, PerAlgorithmRobotStatus,
};

/// Percentage differences (L_A − L_B) / L_A × 100 between two planners' path lengths: positive when
/// B's paths are shorter than A's, negative when they are longer. `null` when A's length is zero
/// or either length is missing.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, Default, PartialEq, utoipa::ToSchema)]
pub struct PercentDifferences {
    /// A = MRPP, B = CA, percent.
    pub mrpp_vs_ca: Option<f64>,
    /// A = MRPP, B = OCA, percent.
    pub mrpp_vs_oca: Option<f64>,
    /// A = CA, B = OCA, percent.
    pub ca_vs_oca: Option<f64>,
}

impl PercentDifferences {
    /// The three differences between the lengths (metres) in `lengths`.
    pub fn between(lengths: &PerAlgorithm<Option<f64>>) -> Self {
        let difference = |a: Option<f64>, b: Option<f64>| percent_difference(a?, b?);
        Self {
            mrpp_vs_ca: difference(lengths.mrpp, lengths.ca),
            mrpp_vs_oca: difference(lengths.mrpp, lengths.oca),
            ca_vs_oca: difference(lengths.ca, lengths.oca),
        }
    }

    /// Whether MRPP's paths come out shorter than CA's or OCA's (a negative MRPP difference).
    pub fn mrpp_is_shorter(&self) -> bool {
        [self.mrpp_vs_ca, self.mrpp_vs_oca]
            .into_iter()
            .flatten()
            .any(|percent| percent < 0.0)
    }
}

/// (a − b) / a × 100, the paper's percentage difference; `None` when `a` is zero or the result is
/// not finite.
pub fn percent_difference(a: f64, b: f64) -> Option<f64> {
    if a == 0.0 {
        return None;
    }
    Some((a - b) / a * 100.0).filter(|percent| percent.is_finite())
}

/// Wall-clock computation time of one planner's run, milliseconds.
#[derive(Serialize, Deserialize, Debug, Clone, Copy, Default, PartialEq, utoipa::ToSchema)]
pub struct ComputationTime {
    /// Spaces and roadmaps not already shared (see [`Comparison::shared_build_ms`]), ms.
    pub graph_build: f64,
    /// Path searches of all robots, including CA/OCA reduced graphs, ms.
    pub search: f64,
    /// Coordination, sequencing and the separation and λ2 measurements, ms.
    pub coordination: f64,
    /// Sum of the three, ms.
    pub total: f64,
}

impl ComputationTime {
    pub fn from_timings(timings: &Timings) -> Self {
        Self {
            graph_build: timings.graph_build,
            search: timings.search,
            coordination: timings.coordination,
            total: timings.graph_build + timings.search + timings.coordination,
        }
    }
}

/// One robot under the three planners.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, utoipa::ToSchema)]
pub struct RobotComparison {
    pub id: String,
    /// Outcome of the robot's planning.
    #[schema(value_type = PerAlgorithmRobotStatus)]
    pub status: PerAlgorithm<RobotStatus>,
    /// Path length, metres; `null` when the robot was not planned.
    pub length: PerAlgorithm<Option<f64>>,
    /// Percentage differences of this robot's path lengths.
    pub differences_percent: PercentDifferences,
    /// Arrival at the goal, seconds after t = 0 (departure, travel and waits); `null` when not
    /// planned.
    pub arrival_time: PerAlgorithm<Option<f64>>,
    /// Smallest distance from the path to an uninflated obstacle, metres; `null` when not planned
    /// or the map has no obstacles.
    pub min_clearance: PerAlgorithm<Option<f64>>,
    /// Roadmap the path was searched on, vertices and edges (start and goal included).
    #[schema(value_type = PerAlgorithmGraphSize)]
    pub graph: PerAlgorithm<GraphSize>,
}

/// The three planners on one scenario.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq, utoipa::ToSchema)]
pub struct Comparison {
    /// The coordination mode all three ran with (the scenario's).
    pub coordination: Coordination,
    /// The full result of each run.
    #[schema(value_type = PerAlgorithmPlanResult)]
    pub results: PerAlgorithm<PlanResult>,
    /// One entry per robot, in scenario order.
    pub robots: Vec<RobotComparison>,
    /// Sum of planned path lengths, metres.
    pub total_length: PerAlgorithm<f64>,
    /// Average path length (APL) over the planned robots, metres (0 when none was planned).
    pub average_length: PerAlgorithm<f64>,
    /// Percentage differences of the average path lengths.
    pub differences_percent: PercentDifferences,
    /// Latest arrival of a planned robot, seconds.
    pub makespan: PerAlgorithm<f64>,
    /// Smallest gap between two robots' discs at any instant, metres; `null` with fewer than two
    /// robots.
    pub min_separation: PerAlgorithm<Option<f64>>,
    /// Robot pairs closer than the separation margin, each counted once.
    pub conflicts: PerAlgorithm<usize>,
    /// Smallest algebraic connectivity λ2 of the communication graph; `null` with fewer than two
    /// robots.
    pub min_lambda2: PerAlgorithm<Option<f64>>,
    /// Robots with a collision-free path.
    pub planned: PerAlgorithm<usize>,
    /// Robots whose goal cannot be reached in the configuration space.
    pub unreachable: PerAlgorithm<usize>,
    /// Robots that coordination could not keep clear of the others.
    pub failed: PerAlgorithm<usize>,
    /// Computation time of each run, milliseconds.
    #[schema(value_type = PerAlgorithmComputationTime)]
    pub timings_ms: PerAlgorithm<ComputationTime>,
    /// Building the configuration spaces shared by the three runs, once, milliseconds.
    pub shared_build_ms: f64,
}

/// Plans `scenario` with MRPP, CA and OCA (its `algorithm` overridden, everything else as given)
/// and compares the results. Invalid input fails before anything is planned.
pub fn compare(scenario: &Scenario) -> Result<Comparison, PlanError> {
    validate_scenario(scenario)?;
    compare_validated(scenario, &RequestSpaces::new(), &Deadline::none())
}

/// [`compare`] for a validated scenario with spaces from `spaces` (a service's cache), giving up
/// at `deadline`.
pub fn compare_validated(
    scenario: &Scenario,
    spaces: &dyn SpaceSource,
    deadline: &Deadline,
) -> Result<Comparison, PlanError> {
    let shared_build = build_shared_spaces(scenario, spaces)?;
    let results = PerAlgorithm {
        mrpp: plan_algorithm(scenario, Algorithm::Mrpp, spaces, deadline)?,
        ca: plan_algorithm(scenario, Algorithm::Ca, spaces, deadline)?,
        oca: plan_algorithm(scenario, Algorithm::Oca, spaces, deadline)?,
    };
    Ok(comparison_of(scenario, results, shared_build.as_secs_f64() * 1e3))
}

/// Builds into `spaces` the configuration spaces every algorithm uses: one per robot radius and
/// the uninflated one. Returns the time spent.
fn build_shared_spaces(scenario: &Scenario, spaces: &dyn SpaceSource) -> Result<Duration, PlanError> {
    let started = Instant::now();
    let arc_segments = scenario.parameters.arc_segments;
    let radii = scenario.robots.iter().map(|robot| robot.radius);
    for inflation in radii.chain([0.0]) {
        spaces.prepared_space(&scenario.workspace, inflation, arc_segments)?;
    }
    Ok(started.elapsed())
}

fn plan_algorithm(
    scenario: &Scenario,
    algorithm: Algorithm,
    spaces: &dyn SpaceSource,
    deadline: &Deadline,
) -> Result<PlanResult, PlanError> {
    let scenario = Scenario {
        algorithm,
        ..scenario.clone()
    };
    plan_with(&scenario, PlanOptions::on(spaces).validated().until(deadline))
}

/// The comparison of three results planned for `scenario`; `shared_build_ms` is the time spent on
/// the spaces they share, milliseconds.
pub fn comparison_of(
    scenario: &Scenario,
    results: PerAlgorithm<PlanResult>,
    shared_build_ms: f64,
) -> Comparison {
    let robots = scenario
        .robots
        .iter()
        .enumerate()
        .map(|(index, robot)| robot_comparison(&robot.id, &results.map(|result| result.robots.get(index))))
        .collect();
    let summaries = results.map(|result| result.summary.clone());
    let average_length = summaries.map(|summary| summary.average_length);
    Comparison {
        coordination: scenario.parameters.coordination,
        robots,
        total_length: summaries.map(|summary| summary.total_length),
        differences_percent: PercentDifferences::between(&average_length.map(|length| Some(*length))),
        average_length,
        makespan: summaries.map(|summary| summary.makespan),
        min_separation: summaries.map(|summary| summary.min_separation),
        conflicts: summaries.map(|summary| summary.conflicts.len()),
        min_lambda2: results.map(|result| result.min_lambda2),
        planned: summaries.map(|summary| summary.planned),
        unreachable: summaries.map(|summary| summary.unreachable),
        failed: summaries.map(|summary| summary.failed),
        timings_ms: results.map(|result| ComputationTime::from_timings(&result.timings_ms)),
        shared_build_ms,
        results,
    }
}

/// Robot `id` from its plan under each algorithm (`None` when a result lacks it).
fn robot_comparison(id: &str, plans: &PerAlgorithm<Option<&RobotPlan>>) -> RobotComparison {
    let planned = |plan: &&RobotPlan| plan.status == RobotStatus::Planned;
    let length = plans.map(|plan| plan.filter(planned).map(|plan| plan.length));
    RobotComparison {
        id: id.to_owned(),
        status: plans.map(|plan| plan.map_or(RobotStatus::Unreachable, |plan| plan.status)),
        differences_percent: PercentDifferences::between(&length),
        length,
        arrival_time: plans.map(|plan| plan.and_then(|plan| plan.arrival_time)),
        min_clearance: plans.map(|plan| plan.filter(planned).and_then(|plan| plan.min_clearance)),
        graph: plans.map(|plan| plan.map(|plan| plan.graph).unwrap_or_default()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::InvalidInput;
    use crate::result::Summary;
    use crate::sample_maps::paper_scenario;

    fn robot_plan(id: &str, status: RobotStatus, length: f64) -> RobotPlan {
        let planned = status == RobotStatus::Planned;
        RobotPlan {
            id: id.to_owned(),
            status,
            waypoints: vec![],
            length,
            min_clearance: planned.then_some(0.3),
            departure: 0.0,
            arrival_time: planned.then_some(length),
            wait_time: planned.then_some(0.0),
            trajectory: vec![],
            graph: GraphSize {
                vertices: 4,
                edges: 5,
            },
            refinement_rounds: 0,
            fallback: false,
            candidate_waypoints: vec![],
            reason: None,
            solver: None,
        }
    }

    fn result(algorithm: Algorithm, lengths: [f64; 2]) -> PlanResult {
        let robots: Vec<RobotPlan> = ["R1", "R2"]
            .into_iter()
            .zip(lengths)
            .map(|(id, length)| {
                let status = if length > 0.0 {
                    RobotStatus::Planned
                } else {
                    RobotStatus::Unreachable
                };
                robot_plan(id, status, length)
            })
            .collect();
        let planned: Vec<f64> = lengths.into_iter().filter(|length| *length > 0.0).collect();
        let total: f64 = planned.iter().sum();
        PlanResult {
            algorithm,
            robots,
            summary: Summary {
                total_length: total,
                average_length: if planned.is_empty() {
                    0.0
                } else {
                    total / planned.len() as f64
                },
                planned: planned.len(),
                unreachable: 2 - planned.len(),
                ..Summary::default()
            },
            timings_ms: Timings {
                graph_build: 1.0,
                search: 2.0,
                coordination: 0.5,
            },
            ..PlanResult::default()
        }
    }

    fn assert_close(actual: Option<f64>, expected: f64) {
        let actual = actual.expect("a percentage");
        assert!((actual - expected).abs() < 1e-12, "{actual} != {expected}");
    }

    #[test]
    fn percentages_follow_the_papers_sign_convention() {
        assert_close(percent_difference(10.0, 9.0), 10.0);
        assert_close(percent_difference(8.0, 10.0), -25.0);
        assert_close(percent_difference(4.0, 4.0), 0.0);
        assert_eq!(percent_difference(0.0, 3.0), None);
        assert_eq!(percent_difference(0.0, 0.0), None);
        assert_eq!(percent_difference(f64::MIN_POSITIVE, f64::MAX), None);
    }

    #[test]
    fn differences_between_three_lengths() {
        let differences = PercentDifferences::between(&PerAlgorithm {
            mrpp: Some(10.0),
            ca: Some(12.0),
            oca: Some(12.5),
        });
        assert_close(differences.mrpp_vs_ca, -20.0);
        assert_close(differences.mrpp_vs_oca, -25.0);
        assert_close(differences.ca_vs_oca, -0.5 / 12.0 * 100.0);
        assert!(differences.mrpp_is_shorter());

        let missing = PercentDifferences::between(&PerAlgorithm {
            mrpp: Some(0.0),
            ca: None,
            oca: Some(8.0),
        });
        assert_eq!(missing, PercentDifferences::default());
        assert!(!missing.mrpp_is_shorter());
    }

    #[test]
    fn comparison_of_hand_made_results() {
        let mut scenario = paper_scenario();
        scenario.robots.truncate(2);
        let results = PerAlgorithm {
            mrpp: result(Algorithm::Mrpp, [10.0, 0.0]),
            ca: result(Algorithm::Ca, [9.0, 4.0]),
            oca: result(Algorithm::Oca, [9.5, 5.0]),
        };
        let comparison = comparison_of(&scenario, results, 3.0);
        assert_eq!(
            comparison.average_length,
            PerAlgorithm {
                mrpp: 10.0,
                ca: 6.5,
                oca: 7.25
            }
        );
        assert_close(comparison.differences_percent.mrpp_vs_ca, 35.0);
        assert_close(comparison.differences_percent.ca_vs_oca, -0.75 / 6.5 * 100.0);
        assert_eq!(
            comparison.planned,
            PerAlgorithm {
                mrpp: 1,
                ca: 2,
                oca: 2
            }
        );
        assert_eq!(comparison.timings_ms.oca.total, 3.5);
        assert_eq!(comparison.shared_build_ms, 3.0);

        let first = &comparison.robots[0];
        assert_eq!(first.id, "R1");
        assert_close(first.differences_percent.mrpp_vs_ca, 10.0);
        assert_close(first.differences_percent.mrpp_vs_oca, 5.0);
        let second = &comparison.robots[1];
        assert_eq!(second.status.mrpp, RobotStatus::Unreachable);
        assert_eq!(
            second.length,
            PerAlgorithm {
                mrpp: None,
                ca: Some(4.0),
                oca: Some(5.0)
            }
        );
        assert_eq!(second.min_clearance.mrpp, None);
        assert_eq!(second.differences_percent.mrpp_vs_ca, None);
        assert_close(second.differences_percent.ca_vs_oca, -25.0);
    }

    #[test]
    fn compares_the_paper_map_and_round_trips_as_json() {
        let comparison = compare(&paper_scenario()).unwrap();
        for algorithm in Algorithm::ALL {
            assert_eq!(comparison.results.get(algorithm).algorithm, algorithm);
            assert_eq!(*comparison.planned.get(algorithm), 5);
        }
        assert_eq!(comparison.robots.len(), 5);
        assert!(comparison.shared_build_ms > 0.0);
        let text = serde_json::to_string(&comparison).unwrap();
        let back: Comparison = serde_json::from_str(&text).unwrap();
        assert_eq!(back.robots.len(), 5);
        assert_eq!(back.results.ca.robots.len(), 5);
        let (average, again) = (comparison.average_length.oca, back.average_length.oca);
        assert!((average - again).abs() <= 1e-12 * average);
        let document: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert!(document["differences_percent"]["mrpp_vs_ca"].is_number());
        assert!(document["robots"][0]["length"]["oca"].is_number());
    }

    #[test]
    fn invalid_scenarios_name_the_field() {
        let mut scenario = paper_scenario();
        scenario.robots[2].speed = -1.0;
        let Err(PlanError::Invalid(InvalidInput { field, .. })) = compare(&scenario) else {
            panic!("expected invalid input");
        };
        assert_eq!(field.to_string(), "robots[2].speed");
    }
}
