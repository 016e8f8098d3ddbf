//! MRPP's single-robot planner (paper Appendix A.3): the shortest path on the visibility graph of
//! the robot's configuration space, searched with Dijkstra or A*. On an exact visibility graph this
//! is the shortest collision-free path, the yardstick for CA and OCA.

use super::prepared::PreparedSpace;
use super::route::Route;
use crate::geometry::Point;
use crate::graph::search::Search;

/// The shortest route from `start` to `goal` (free points of `space`, the robot's radius space).
pub fn plan_mrpp(start: Point, goal: Point, space: &PreparedSpace, search: Search) -> Route {
    if start == goal {
        return Route::stationary(start);
    }
    let (graph, graph_build) = space.visibility_graph_timed();
    let (path, graph, attachment) = graph.shortest_path_attached(space.cspace(), start, goal, search);
    Route {
        waypoints: path.map(|path| path.waypoints),
        graph,
        graph_build,
        attachment: attachment.map(std::sync::Arc::new),
        ..Route::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::{ConfigurationSpace, Ring};
    use crate::planner::central::{path_is_free, plan_ca, EdgeEvaluation};
    use crate::planner::report::path_length;
    use crate::scenario::{Bounds, Parameters};

    fn square_space() -> PreparedSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(10.0, 10.0),
        };
        let square = Ring::outer(vec![p(4.0, 4.0), p(6.0, 4.0), p(6.0, 6.0), p(4.0, 6.0)]);
        PreparedSpace::new(ConfigurationSpace::from_rings(bounds, 0.0, vec![square]))
    }

    #[test]
    fn mrpp_wraps_the_square_tightly_and_ca_is_no_shorter() {
        let space = square_space();
        for search in [Search::Dijkstra, Search::Astar] {
            let route = plan_mrpp(p(1.0, 5.0), p(9.0, 5.0), &space, search);
            let waypoints = route.waypoints.unwrap();
            assert!((path_length(&waypoints) - (2.0 * 10.0_f64.sqrt() + 2.0)).abs() < 1e-12);
            assert!(path_is_free(space.cspace(), &waypoints));
            assert!(route.graph.vertices >= 6);
        }
        let ca = plan_ca(
            p(1.0, 5.0),
            p(9.0, 5.0),
            &space,
            &(&Parameters::default()).into(),
            EdgeEvaluation::Lazy,
        );
        assert!(path_length(&ca.waypoints.unwrap()) > 2.0 * 10.0_f64.sqrt() + 2.0);
    }

    #[test]
    fn the_first_query_builds_the_graph_and_later_ones_reuse_it() {
        let space = square_space();
        let first = plan_mrpp(p(1.0, 5.0), p(9.0, 5.0), &space, Search::Dijkstra);
        let second = plan_mrpp(p(1.0, 1.0), p(9.0, 9.0), &space, Search::Dijkstra);
        assert!(first.graph_build > std::time::Duration::ZERO);
        assert_eq!(second.graph_build, std::time::Duration::ZERO);
        assert!(second.waypoints.is_some());
    }

    #[test]
    fn a_robot_already_at_its_goal_stays() {
        let route = plan_mrpp(p(1.0, 5.0), p(1.0, 5.0), &square_space(), Search::Dijkstra);
        assert_eq!(route.waypoints, Some(vec![p(1.0, 5.0)]));
    }
}
