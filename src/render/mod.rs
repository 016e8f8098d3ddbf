//! Drawings of scenarios and plans. Pure: functions build strings, the caller writes them.

pub(crate) mod compare;
pub(crate) mod svg;

pub use compare::comparison_drawing;
pub use svg::plan_svg;

use std::sync::Arc;

use crate::error::PlanError;
use crate::geometry::ConfigurationSpace;
use crate::planner::central::path_is_free;
use crate::planner::prepared::{PreparedSpace, SpaceSource};
use crate::result::{ConfigurationSpaceOutline, PlanResult};
use crate::scenario::{Algorithm, Scenario};

/// What a drawing shows beyond the map, the paths and the legend.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DrawOptions {
    /// CA/OCA: mark the candidate detour waypoints the planner considered (off by default: on
    /// busy maps they hide the paths).
    pub candidates: bool,
}

/// The drawing of `result`, planned for `scenario`, with the inflated obstacles its robots were
/// planned in ([`inflations_used`], spaces from `spaces`): what `fleetplan plan --svg` writes and
/// `POST /v1/plan` answers for `Accept: image/svg+xml`.
pub fn plan_drawing(
    scenario: &Scenario,
    result: &PlanResult,
    options: &DrawOptions,
    spaces: &dyn SpaceSource,
) -> Result<String, PlanError> {
    let inflated = inflations_used(scenario, result, spaces)?
        .into_iter()
        .map(|(inflation, _)| Ok(space(scenario, spaces, inflation)?.cspace().clone()))
        .collect::<Result<Vec<_>, PlanError>>()?;
    Ok(plan_svg(scenario, result, &inflated, options))
}

/// The inflations, metres, at which the robots of `result` were planned, smallest first, each
/// with the ids of its robots in the scenario's order: a robot's radius, plus OCA's safety
/// distance unless its route fell back to the radius space and is not free in the safety space
/// (the space the planner then coordinates it in). Robots without a plan count at the inflation
/// their algorithm plans in.
pub fn inflations_used(
    scenario: &Scenario,
    result: &PlanResult,
    spaces: &dyn SpaceSource,
) -> Result<Vec<(f64, Vec<String>)>, PlanError> {
    let mut used: Vec<(f64, Vec<String>)> = Vec::new();
    for robot in &scenario.robots {
        let plan = result.robots.iter().find(|plan| plan.id == robot.id);
        let inflation = match result.algorithm {
            Algorithm::Mrpp | Algorithm::Ca => robot.radius,
            Algorithm::Oca => {
                let with_safety = robot.radius + scenario.parameters.safety_distance;
                match plan.filter(|plan| plan.fallback && !plan.waypoints.is_empty()) {
                    Some(plan)
                        if !path_is_free(space(scenario, spaces, with_safety)?.cspace(), &plan.waypoints) =>
                    {
                        robot.radius
                    }
                    _ => with_safety,
                }
            }
        };
        match used.iter_mut().find(|(known, _)| *known == inflation) {
            Some((_, robots)) => robots.push(robot.id.clone()),
            None => used.push((inflation, vec![robot.id.clone()])),
        }
    }
    used.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(used)
}

/// The outlines of the inflated obstacles the robots of `result` were planned in
/// ([`inflations_used`]), spaces from `spaces`: what `POST /v1/plan?outlines=true` adds.
pub fn configuration_space_outlines(
    scenario: &Scenario,
    result: &PlanResult,
    spaces: &dyn SpaceSource,
) -> Result<Vec<ConfigurationSpaceOutline>, PlanError> {
    inflations_used(scenario, result, spaces)?
        .into_iter()
        .map(|(inflation, robots)| {
            let space = space(scenario, spaces, inflation)?;
            Ok(ConfigurationSpaceOutline {
                inflation,
                robots,
                rings: space
                    .cspace()
                    .rings()
                    .iter()
                    .filter(|ring| !ring.is_empty())
                    .map(|ring| ring.points().to_vec())
                    .collect(),
            })
        })
        .collect()
}

fn space(
    scenario: &Scenario,
    spaces: &dyn SpaceSource,
    inflation: f64,
) -> Result<Arc<PreparedSpace>, PlanError> {
    spaces.prepared_space(&scenario.workspace, inflation, scenario.parameters.arc_segments)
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
    use crate::planner::prepared::RequestSpaces;
    use crate::sample_maps::paper_scenario;

    /// A wall across the room with a 0.8 m gap: robots of radius 0.3 pass it, with OCA's 0.2 m
    /// safety distance they cannot, so `through` falls back to its radius space; `aside` stays
    /// left of the wall.
    fn gap_scenario() -> Scenario {
        serde_json::from_value(serde_json::json!({
            "workspace": {
                "bounds": {"min": [0.0, 0.0], "max": [10.0, 4.0]},
                "obstacles": [
                    {"id": "low", "vertices": [[4.5, 0.0], [5.5, 0.0], [5.5, 1.6], [4.5, 1.6]]},
                    {"id": "high", "vertices": [[4.5, 2.4], [5.5, 2.4], [5.5, 4.0], [4.5, 4.0]]}
                ]
            },
            "robots": [
                {"id": "through", "start": [1.0, 2.0], "goal": [9.0, 2.0], "radius": 0.3, "speed": 1.0},
                {"id": "aside", "start": [1.0, 0.8], "goal": [3.0, 3.2], "radius": 0.3, "speed": 1.0}
            ],
            "algorithm": "oca",
            "parameters": {"safety_distance": 0.2}
        }))
        .unwrap()
    }

    #[test]
    fn a_robot_that_fell_back_is_outlined_at_its_radius_and_the_others_with_safety() {
        let scenario = gap_scenario();
        let spaces = RequestSpaces::new();
        let result = crate::planner::plan_with(&scenario, crate::planner::PlanOptions::on(&spaces)).unwrap();
        let through = result.robots.iter().find(|plan| plan.id == "through").unwrap();
        assert!(through.fallback, "the gap is closed in the safety space");
        let used = inflations_used(&scenario, &result, &spaces).unwrap();
        assert_eq!(used.len(), 2, "{used:?}");
        assert!(
            (used[0].0 - 0.3).abs() < 1e-12 && used[0].1 == ["through"],
            "{used:?}"
        );
        assert!(
            (used[1].0 - 0.5).abs() < 1e-12 && used[1].1 == ["aside"],
            "{used:?}"
        );

        let mut mrpp = scenario.clone();
        mrpp.algorithm = Algorithm::Mrpp;
        let result = crate::planner::plan_with(&mrpp, crate::planner::PlanOptions::on(&spaces)).unwrap();
        let used = inflations_used(&mrpp, &result, &spaces).unwrap();
        assert_eq!(used, vec![(0.3, vec!["through".to_owned(), "aside".to_owned()])]);
    }

    #[test]
    fn outlines_keep_the_inflation_from_the_obstacles() {
        let scenario = gap_scenario();
        let spaces = RequestSpaces::new();
        let result = crate::planner::plan_with(&scenario, crate::planner::PlanOptions::on(&spaces)).unwrap();
        let outlines = configuration_space_outlines(&scenario, &result, &spaces).unwrap();
        assert_eq!(outlines.len(), 2);
        let arc_segments = f64::from(scenario.parameters.arc_segments);
        for outline in &outlines {
            assert!(!outline.rings.is_empty());
            for &corner in outline.rings.iter().flatten() {
                let nearest = scenario
                    .workspace
                    .obstacles
                    .iter()
                    .flat_map(|obstacle| {
                        let v = &obstacle.vertices;
                        (0..v.len()).map(move |i| (v[i], v[(i + 1) % v.len()]))
                    })
                    .map(|(a, b)| crate::geometry::cspace::point_segment_distance(corner, a, b))
                    .fold(f64::INFINITY, f64::min);
                // Corners of the polygonised arcs lie between the inflation and its circumscribed
                // polygon's reach (within the union's rounding of corners to its integer grid,
                // about 10⁻⁸ m here); corners on the bounds are not checked.
                let outer = outline.inflation / (std::f64::consts::PI / arc_segments).cos();
                assert!(
                    nearest >= outline.inflation - 1e-6 && nearest <= outer + 1e-6
                        || !scenario_bounds_strictly_contain(&scenario, corner),
                    "corner {corner:?} is {nearest} m from the obstacles, inflation {}",
                    outline.inflation
                );
            }
        }
    }

    fn scenario_bounds_strictly_contain(scenario: &Scenario, point: crate::geometry::Point) -> bool {
        let bounds = scenario.workspace.bounds;
        point.x > bounds.min.x && point.x < bounds.max.x && point.y > bounds.min.y && point.y < bounds.max.y
    }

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
