//! OCA, the optimisation central algorithm (paper Appendix A.5): CA over obstacles inflated by the
//! robot radius plus the safety distance D_s, with edge weight w = α·d + β/δ, where d is the edge
//! length (metres) and δ its minimum clearance from the obstacles inflated by the radius alone.
//!
//! Start and goal only need to be free at the robot's radius (that is what validation checks). A
//! start or goal within D_s of an obstacle is kept: its edges are tested in the radius space, where
//! the β/δ term already makes hugging the obstacle expensive. The fallback tries the visibility
//! graph of the safety space first and then that of the radius space, so OCA reaches every goal
//! MRPP reaches; the reported `fallback` says when the safety margin could not be kept.

use super::central::{plan_central, CentralQuery, CentralSettings, EdgeCost, EdgeEvaluation};
use super::prepared::PreparedSpace;
use super::route::Route;
use crate::geometry::{distance, ConfigurationSpace, Point};

/// δ below this many metres counts as this much in β/δ: an edge touching the radius-inflated
/// obstacles (δ = 0) gets a large but finite weight (β·10⁶ per edge), so that Dijkstra's sums
/// stay finite and such an edge is still usable when it is the only way.
pub const MIN_CLEARANCE: f64 = 1e-6;

/// OCA's edge weight w = α·d + β/max(δ, [`MIN_CLEARANCE`]); δ is measured in `robot_space`.
#[derive(Debug, Clone, Copy)]
pub struct ClearanceCost<'a> {
    pub robot_space: &'a ConfigurationSpace,
    /// α, per metre of length.
    pub alpha: f64,
    /// β, metres (weight of inverse clearance).
    pub beta: f64,
}

impl ClearanceCost<'_> {
    /// β/δ for clearance `clearance` (metres); 0 without obstacles.
    pub fn safety_term(&self, clearance: Option<f64>) -> f64 {
        match clearance {
            None => 0.0,
            Some(clearance) => self.beta / clearance.max(MIN_CLEARANCE),
        }
    }
}

impl EdgeCost for ClearanceCost<'_> {
    /// Edges whose endpoints are free in `robot_space` and whose clearance is positive cannot
    /// meet its obstacles; only touching ones (δ = 0) need the exact segment test, which also
    /// guards against inflations that do not nest exactly.
    fn cost(&self, from: Point, to: Point) -> Option<f64> {
        let clearance = self.robot_space.clearance(from, to);
        if clearance.is_some_and(|clearance| clearance <= 0.0) && !self.robot_space.segment_is_free(from, to)
        {
            return None;
        }
        Some(self.alpha * distance(from, to) + self.safety_term(clearance))
    }

    fn per_metre_bound(&self) -> f64 {
        self.alpha
    }
}

/// OCA's settings: the central planner's and the weights of its edge cost w = α·d + β/δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OcaSettings {
    pub central: CentralSettings,
    /// α, the weight of edge length, per metre, ≥ 0.
    pub alpha: f64,
    /// β, the weight of inverse clearance, metres, ≥ 0.
    pub beta: f64,
}

/// OCA for one robot from `start` to `goal` (free points of `robot`, its radius space) with
/// `safety` the space inflated by radius + D_s.
pub fn plan_oca(
    start: Point,
    goal: Point,
    robot: &PreparedSpace,
    safety: &PreparedSpace,
    settings: &OcaSettings,
    edges: EdgeEvaluation,
) -> Route {
    let query = CentralQuery {
        detour_space: safety.cspace(),
        endpoint_space: robot.cspace(),
        start,
        goal,
        clearance: settings.central.clearance,
        max_refinement_rounds: settings.central.max_refinement_rounds,
        search: settings.central.search,
        edges,
    };
    let cost = ClearanceCost {
        robot_space: robot.cspace(),
        alpha: settings.alpha,
        beta: settings.beta,
    };
    plan_central(&query, &cost, &[safety, robot])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::Ring;
    use crate::planner::central::path_is_free;
    use crate::planner::report::path_length;
    use crate::scenario::Bounds;

    fn prepared(rings: Vec<Ring>, inflation: f64) -> PreparedSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(20.0, 20.0),
        };
        PreparedSpace::new(ConfigurationSpace::from_rings(bounds, inflation, rings))
    }

    /// A block whose slanted top lets the upper detour skip its entry waypoint (16.81 m against
    /// 17 m below), under a wall that leaves that detour only 0.2 m of clearance (0.46 m below).
    fn slanted_block_under_a_wall() -> PreparedSpace {
        let block = Ring::outer(vec![p(8.0, 8.0), p(12.0, 8.0), p(12.0, 12.0), p(8.0, 10.5)]);
        prepared(vec![block, Ring::rectangle(6.0, 12.7, 14.0, 14.0)], 0.0)
    }

    fn parameters(beta: f64) -> OcaSettings {
        let defaults = crate::scenario::Parameters::default();
        OcaSettings {
            central: CentralSettings {
                clearance: 0.5,
                ..CentralSettings::from(&defaults)
            },
            alpha: 1.0,
            beta,
        }
    }

    #[test]
    fn without_the_safety_weight_oca_takes_the_shorter_narrow_detour() {
        let space = slanted_block_under_a_wall();
        let route = plan_oca(
            p(2.0, 10.0),
            p(18.0, 10.0),
            &space,
            &space,
            &parameters(0.0),
            EdgeEvaluation::Lazy,
        );
        let waypoints = route.waypoints.unwrap();
        assert!(waypoints.iter().any(|point| point.y > 12.0), "{waypoints:?}");
        assert!((path_length(&waypoints) - (10.0_f64.hypot(2.5) + 6.0_f64.hypot(2.5))).abs() < 1e-12);
        assert!(!route.fallback);
    }

    #[test]
    fn a_large_safety_weight_makes_oca_take_the_wider_detour() {
        let space = slanted_block_under_a_wall();
        let route = plan_oca(
            p(2.0, 10.0),
            p(18.0, 10.0),
            &space,
            &space,
            &parameters(1.0),
            EdgeEvaluation::Lazy,
        );
        let waypoints = route.waypoints.unwrap();
        assert!(waypoints.iter().all(|point| point.y <= 10.0), "{waypoints:?}");
        assert!((path_length(&waypoints) - 17.0).abs() < 1e-12);
    }

    #[test]
    fn a_start_within_the_safety_distance_still_plans_without_fallback() {
        let robot = prepared(vec![Ring::rectangle(8.0, 8.0, 12.0, 12.0)], 0.0);
        let safety = prepared(vec![Ring::rectangle(7.5, 7.5, 12.5, 12.5)], 0.5);
        let start = p(7.8, 10.0);
        assert!(robot.cspace().point_is_free(start) && !safety.cspace().point_is_free(start));
        let route = plan_oca(
            start,
            p(18.0, 10.0),
            &robot,
            &safety,
            &parameters(0.1),
            EdgeEvaluation::Lazy,
        );
        assert!(!route.fallback);
        assert!(path_is_free(robot.cspace(), route.waypoints.as_ref().unwrap()));
    }

    #[test]
    fn a_corridor_closed_by_the_safety_distance_falls_back_to_the_radius_space() {
        // Two walls 1 m apart: open at the robot's radius, closed once grown by 0.6 m.
        let robot = prepared(
            vec![
                Ring::rectangle(5.0, -1.0, 15.0, 9.5),
                Ring::rectangle(5.0, 10.5, 15.0, 21.0),
            ],
            0.0,
        );
        let safety = prepared(vec![Ring::rectangle(4.4, -1.0, 15.6, 21.0)], 0.6);
        let route = plan_oca(
            p(2.0, 10.0),
            p(18.0, 10.0),
            &robot,
            &safety,
            &parameters(0.1),
            EdgeEvaluation::Lazy,
        );
        assert!(route.fallback);
        let waypoints = route.waypoints.unwrap();
        assert!(path_is_free(robot.cspace(), &waypoints));
        assert!((path_length(&waypoints) - 16.0).abs() < 1e-12);
    }

    #[test]
    fn touching_edges_cost_a_large_finite_weight() {
        let space = prepared(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)], 0.0);
        let cost = ClearanceCost {
            robot_space: space.cspace(),
            alpha: 1.0,
            beta: 0.1,
        };
        let touching = cost.cost(p(2.0, 4.0), p(8.0, 4.0)).unwrap();
        assert!(touching.is_finite() && touching > 1e4);
        let clear = cost.cost(p(2.0, 7.0), p(8.0, 7.0)).unwrap();
        assert!((clear - (6.0 + 0.1)).abs() < 1e-12);
        assert_eq!(cost.cost(p(2.0, 5.0), p(8.0, 5.0)), None, "through the square");
        assert_eq!(cost.per_metre_bound(), 1.0);
        let empty = prepared(Vec::new(), 0.0);
        let cost = ClearanceCost {
            robot_space: empty.cspace(),
            alpha: 2.0,
            beta: 0.1,
        };
        assert_eq!(cost.cost(p(0.0, 0.0), p(3.0, 4.0)), Some(10.0));
    }
}
