//! Drawings of scenarios and plans. Pure: functions build strings, the caller writes them.

pub mod compare;
pub mod svg;

pub use svg::plan_svg;

use crate::error::PlanError;
use crate::geometry::ConfigurationSpace;
use crate::result::PlanResult;
use crate::scenario::{Algorithm, Scenario};

/// What a drawing shows beyond the map, the paths and the legend.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DrawOptions {
    /// CA/OCA: mark the candidate detour waypoints the planner considered (off by default: on
    /// busy maps they hide the paths).
    pub candidates: bool,
}

/// The drawing of `result`, planned for `scenario`, with its inflated obstacles: what
/// `fleetplan plan --svg` writes and `POST /v1/plan` answers for `Accept: image/svg+xml`.
pub fn plan_drawing(
    scenario: &Scenario,
    result: &PlanResult,
    options: &DrawOptions,
) -> Result<String, PlanError> {
    let inflated = inflated_obstacles(scenario, result.algorithm)?;
    Ok(plan_svg(scenario, result, &inflated, options))
}

/// The distances, metres, by which the planner inflates the obstacles for `algorithm`: each
/// robot's radius, plus the safety distance for OCA. Sorted, without duplicates.
pub fn inflation_distances(scenario: &Scenario, algorithm: Algorithm) -> Vec<f64> {
    let safety = match algorithm {
        Algorithm::Oca => scenario.parameters.safety_distance,
        Algorithm::Mrpp | Algorithm::Ca => 0.0,
    };
    let mut distances: Vec<f64> = scenario
        .robots
        .iter()
        .map(|robot| robot.radius + safety)
        .collect();
    distances.sort_by(f64::total_cmp);
    distances.dedup();
    distances
}

/// The configuration spaces to draw as inflated obstacles: one per distance of
/// [`inflation_distances`], with the scenario's arc resolution.
pub fn inflated_obstacles(
    scenario: &Scenario,
    algorithm: Algorithm,
) -> Result<Vec<ConfigurationSpace>, PlanError> {
    inflation_distances(scenario, algorithm)
        .into_iter()
        .map(|inflation| {
            ConfigurationSpace::build(&scenario.workspace, inflation, scenario.parameters.arc_segments)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_maps::paper_scenario;

    #[test]
    fn oca_adds_the_safety_distance_and_equal_radii_share_one_layer() {
        let mut scenario = paper_scenario();
        scenario.robots[1].radius = 0.3;
        assert_eq!(inflation_distances(&scenario, Algorithm::Mrpp), vec![0.2, 0.3]);
        let oca = inflation_distances(&scenario, Algorithm::Oca);
        assert_eq!(oca.len(), 2);
        assert!((oca[0] - 0.4).abs() < 1e-12 && (oca[1] - 0.5).abs() < 1e-12);
    }
}
