//! CA, the central algorithm (paper Appendix A.4), made complete.
//!
//! The reduced graph holds the start, the goal and the detour waypoints of the obstacles the central
//! baseline crosses; its edges join mutually visible pairs, visibility tested against every
//! obstacle ([`reduced_graph`](super::reduced_graph) builds and searches it, with completion when
//! it has no path). Only when completion finds nothing is the visibility graph searched instead
//! (the fallback), which makes CA complete. OCA runs the same machinery with its own spaces and
//! edge costs.

use std::time::Duration;

pub use super::central_query::{CentralQuery, EdgeCost, EdgeEvaluation, GOAL, START};
pub use super::reduced_graph::reduced_graph_search_with;
#[cfg(test)]
use super::reduced_graph::{reduced_graph_search, MAX_VERTICES};

use super::prepared::PreparedSpace;
use super::route::Route;
use crate::geometry::{distance, ConfigurationSpace, Point};
use crate::graph::search::Search;
use crate::graph::GraphSize;

/// The central planners' settings (CA and OCA), as the request's parameters of the same names
/// set them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentralSettings {
    /// δ, the waypoints' offset beyond the obstacle's extent, metres.
    pub clearance: f64,
    /// Most rounds of adding waypoints for obstacles that block candidate edges before falling
    /// back to the visibility graph.
    pub max_refinement_rounds: u32,
    /// The search on the reduced graph.
    pub search: Search,
}

/// CA's edge cost: Euclidean length, metres.
#[derive(Debug, Clone, Copy, Default)]
pub struct LengthCost;

impl EdgeCost for LengthCost {
    fn cost(&self, from: Point, to: Point) -> Option<f64> {
        Some(distance(from, to))
    }

    fn per_metre_bound(&self) -> f64 {
        1.0
    }
}

/// CA for one robot from `start` to `goal` (free points of `space`, the robot's radius space).
pub fn plan_ca(
    start: Point,
    goal: Point,
    space: &PreparedSpace,
    settings: &CentralSettings,
    edges: EdgeEvaluation,
) -> Route {
    let query = CentralQuery {
        detour_space: space.cspace(),
        endpoint_space: space.cspace(),
        start,
        goal,
        clearance: settings.clearance,
        max_refinement_rounds: settings.max_refinement_rounds,
        search: settings.search,
        edges,
    };
    plan_central(&query, &LengthCost, &[space])
}

/// The complete central planner: the reduced graph of `query` (see [`reduced_graph_search`]),
/// else the path of the first visibility graph among `fallbacks`, tried in order, whose path is
/// free in `query.endpoint_space` (the robot's space). `fallbacks[0]` is the prepared detour space.
///
/// Completion is skipped when start and goal are free in the detour space but its visibility
/// graph does not connect them: every vertex and edge of the reduced graph then lies in that
/// space, so no amount of waypoints could join them.
pub fn plan_central(query: &CentralQuery<'_>, cost: &dyn EdgeCost, fallbacks: &[&PreparedSpace]) -> Route {
    if query.start == query.goal {
        return Route::stationary(query.start);
    }
    let mut paths = FallbackPaths::new(query, fallbacks);
    let detour_is_first = fallbacks
        .first()
        .is_some_and(|space| std::ptr::eq(space.cspace(), query.detour_space));
    let endpoints_free =
        query.detour_space.point_is_free(query.start) && query.detour_space.point_is_free(query.goal);
    let reduced = reduced_graph_search_with(query, cost, &mut || {
        !(detour_is_first && endpoints_free) || paths.search(0).0.is_some()
    });
    let mut route = Route {
        waypoints: reduced.waypoints(),
        graph: reduced.size(),
        refinement_rounds: reduced.refinement_rounds,
        fallback: false,
        candidate_waypoints: reduced.candidate_waypoints(),
        graph_build: Duration::ZERO,
        reduced_graph: None,
        attachment: None,
    };
    if route.waypoints.is_none() {
        route.fallback = true;
        for index in 0..fallbacks.len() {
            let (path, size) = paths.search(index);
            if let Some(size) = size {
                route.graph = size;
            }
            if path.is_some() {
                route.waypoints = path;
                break;
            }
        }
    }
    route.graph_build = paths.graph_build;
    route.reduced_graph = Some(reduced);
    route
}

/// A fallback search's outcome: the path, if any, and the size of the graph searched, if one was.
type FallbackSearch = (Option<Vec<Point>>, Option<GraphSize>);

/// Visibility-graph paths of the fallback spaces, each searched at most once.
struct FallbackPaths<'a> {
    query: &'a CentralQuery<'a>,
    spaces: &'a [&'a PreparedSpace],
    found: Vec<Option<FallbackSearch>>,
    /// Time spent building visibility graphs.
    graph_build: Duration,
}

impl<'a> FallbackPaths<'a> {
    fn new(query: &'a CentralQuery<'a>, spaces: &'a [&'a PreparedSpace]) -> Self {
        Self {
            query,
            spaces,
            found: vec![None; spaces.len()],
            graph_build: Duration::ZERO,
        }
    }

    /// The path from start to goal in the visibility graph of space `index`, if that space has
    /// both free, connects them, and its path is also free in the robot's space; with the size
    /// of the graph searched (`None` when none was).
    fn search(&mut self, index: usize) -> FallbackSearch {
        if let Some(found) = &self.found[index] {
            return found.clone();
        }
        let query = self.query;
        let space = self.spaces[index];
        let cspace = space.cspace();
        let repeated = self.spaces[..index]
            .iter()
            .any(|earlier| std::ptr::eq(*earlier, space));
        let found = if repeated || !cspace.point_is_free(query.start) || !cspace.point_is_free(query.goal) {
            (None, None)
        } else {
            let (graph, build_time) = space.visibility_graph_timed();
            self.graph_build += build_time;
            let (path, size) = graph.shortest_path(cspace, query.start, query.goal, query.search);
            let robot_space = query.endpoint_space;
            let path = path.map(|path| path.waypoints).filter(|waypoints| {
                std::ptr::eq(cspace, robot_space) || path_is_free(robot_space, waypoints)
            });
            (path, Some(size))
        };
        self.found[index] = Some(found.clone());
        found
    }
}

/// Are all corners and segments of the polyline free in `space`?
pub fn path_is_free(space: &ConfigurationSpace, waypoints: &[Point]) -> bool {
    waypoints.first().is_none_or(|&first| space.point_is_free(first))
        && waypoints
            .windows(2)
            .all(|pair| space.step_is_free(pair[0], pair[1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::Ring;
    use crate::scenario::Bounds;

    fn prepared(rings: Vec<Ring>) -> PreparedSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(20.0, 20.0),
        };
        PreparedSpace::new(ConfigurationSpace::from_rings(bounds, 0.0, rings))
    }

    fn parameters(clearance: f64) -> CentralSettings {
        CentralSettings {
            clearance,
            ..CentralSettings::from(&crate::scenario::Parameters::default())
        }
    }

    fn assert_free(space: &PreparedSpace, route: &Route) {
        let waypoints = route.waypoints.as_ref().expect("a path");
        assert!(path_is_free(space.cspace(), waypoints), "{waypoints:?}");
    }

    #[test]
    fn a_single_square_gives_its_four_waypoints_and_a_detour_over_two_of_them() {
        let space = prepared(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let route = plan_ca(
            p(1.0, 5.0),
            p(9.0, 5.0),
            &space,
            &parameters(0.1),
            EdgeEvaluation::All,
        );
        let mut candidates = route.candidate_waypoints.clone();
        candidates.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        let expected = [p(4.0, 3.9), p(4.0, 6.1), p(6.0, 3.9), p(6.0, 6.1)];
        for (actual, expected) in candidates.iter().zip(expected) {
            assert!((actual - expected).norm() < 1e-12, "{actual:?} vs {expected:?}");
        }
        assert_eq!(candidates.len(), 4);
        // Start, goal, four waypoints; edges: start and goal to the two waypoints on their side,
        // the two sides' waypoint pairs, and the vertical pairs sliding along the square's edges.
        assert_eq!(
            route.graph,
            GraphSize {
                vertices: 6,
                edges: 8
            }
        );
        let waypoints = route.waypoints.clone().unwrap();
        assert_eq!(waypoints.len(), 4);
        let length = super::super::report::path_length(&waypoints);
        assert!((length - (2.0 * 3.0_f64.hypot(1.1) + 2.0)).abs() < 1e-12);
        assert_eq!((route.refinement_rounds, route.fallback), (0, false));
        assert_free(&space, &route);
        let lazy = plan_ca(
            p(1.0, 5.0),
            p(9.0, 5.0),
            &space,
            &parameters(0.1),
            EdgeEvaluation::Lazy,
        );
        let lazy_length = super::super::report::path_length(lazy.waypoints.as_ref().unwrap());
        assert!((lazy_length - length).abs() < 1e-12);
        assert!(lazy.graph.edges <= 8 && lazy.graph.vertices == 6);
    }

    #[test]
    fn a_detour_blocked_by_an_obstacle_off_the_baseline_is_completed_by_refinement() {
        // The baseline y = 10 crosses only the square; its lower waypoints lie in the wall below,
        // and every edge from the start to the upper ones is blocked by the small box above the
        // baseline, which the baseline itself does not cross.
        let space = prepared(vec![
            Ring::rectangle(8.0, 8.0, 12.0, 12.0),
            Ring::rectangle(4.5, 10.75, 5.5, 11.75),
            Ring::rectangle(6.0, 6.0, 14.0, 7.8),
        ]);
        let route = plan_ca(
            p(2.0, 10.0),
            p(18.0, 10.0),
            &space,
            &parameters(0.5),
            EdgeEvaluation::Lazy,
        );
        assert_eq!((route.refinement_rounds, route.fallback), (1, false));
        assert_free(&space, &route);
        let without_refinement = CentralSettings {
            max_refinement_rounds: 0,
            ..parameters(0.5)
        };
        let route = plan_ca(
            p(2.0, 10.0),
            p(18.0, 10.0),
            &space,
            &without_refinement,
            EdgeEvaluation::Lazy,
        );
        assert_eq!((route.refinement_rounds, route.fallback), (0, true));
        assert_free(&space, &route);
    }

    #[test]
    fn waypoints_buried_in_other_obstacles_make_ca_fall_back_to_the_visibility_graph() {
        // Both detours' waypoints lie inside the walls above and below; only the 0.2 m corridors
        // between the square and the walls lead through.
        let space = prepared(vec![
            Ring::rectangle(8.0, 8.0, 12.0, 12.0),
            Ring::rectangle(6.0, 12.2, 14.0, 14.0),
            Ring::rectangle(6.0, 6.0, 14.0, 7.8),
        ]);
        let route = plan_ca(
            p(2.0, 10.0),
            p(18.0, 10.0),
            &space,
            &parameters(0.5),
            EdgeEvaluation::Lazy,
        );
        assert!(route.fallback);
        assert_eq!(route.refinement_rounds, 0);
        assert!(route.candidate_waypoints.is_empty());
        assert_free(&space, &route);
    }

    #[test]
    fn a_goal_in_an_enclosed_pocket_is_unreachable() {
        let outer = Ring::rectangle(5.0, 5.0, 15.0, 15.0);
        let hole = Ring::hole(vec![p(8.0, 8.0), p(12.0, 8.0), p(12.0, 12.0), p(8.0, 12.0)]);
        let space = prepared(vec![outer, hole]);
        let route = plan_ca(
            p(2.0, 2.0),
            p(10.0, 10.0),
            &space,
            &parameters(0.1),
            EdgeEvaluation::Lazy,
        );
        assert!(route.waypoints.is_none());
        assert!(route.fallback);
        assert_eq!(
            route.refinement_rounds, 0,
            "completion is skipped: the space does not connect them"
        );
    }

    #[test]
    fn completion_stays_bounded_on_a_maze_of_obstacles() {
        // A dense grid of small boxes with a closed ring around the goal: every round adds
        // waypoints until the caps stop it, then the fallback reports the goal unreachable.
        let mut rings = Vec::new();
        for i in 0..12 {
            for j in 0..12 {
                let (x, y) = (1.0 + 1.5 * i as f64, 1.0 + 1.5 * j as f64);
                if (x - 10.0).abs() > 2.0 || (y - 10.0).abs() > 2.0 {
                    rings.push(Ring::rectangle(x, y, x + 0.8, y + 0.8));
                }
            }
        }
        rings.push(Ring::outer(vec![
            p(8.0, 8.0),
            p(12.0, 8.0),
            p(12.0, 12.0),
            p(8.0, 12.0),
        ]));
        rings.push(Ring::hole(vec![
            p(9.0, 9.0),
            p(11.0, 9.0),
            p(11.0, 11.0),
            p(9.0, 11.0),
        ]));
        let space = prepared(rings);
        let query = CentralQuery {
            detour_space: space.cspace(),
            endpoint_space: space.cspace(),
            start: p(0.5, 0.5),
            goal: p(10.0, 10.0),
            clearance: 0.05,
            max_refinement_rounds: 64,
            search: Search::Dijkstra,
            edges: EdgeEvaluation::Lazy,
        };
        let reduced = reduced_graph_search(&query, &LengthCost);
        assert!(reduced.path.is_none());
        assert!(reduced.roadmap.vertex_count() <= MAX_VERTICES);
        assert!(reduced.refinement_rounds >= 1);
    }

    #[test]
    fn astar_and_dijkstra_agree_on_the_reduced_graph() {
        let space = prepared(vec![
            Ring::rectangle(8.0, 8.0, 12.0, 12.0),
            Ring::rectangle(4.5, 10.75, 5.5, 11.75),
            Ring::rectangle(13.0, 7.0, 14.0, 10.5),
        ]);
        let dijkstra = plan_ca(
            p(2.0, 10.0),
            p(18.0, 10.2),
            &space,
            &parameters(0.3),
            EdgeEvaluation::Lazy,
        );
        let astar = CentralSettings {
            search: Search::Astar,
            ..parameters(0.3)
        };
        let astar = plan_ca(p(2.0, 10.0), p(18.0, 10.2), &space, &astar, EdgeEvaluation::Lazy);
        let length = |route: &Route| super::super::report::path_length(route.waypoints.as_ref().unwrap());
        assert!((length(&dijkstra) - length(&astar)).abs() < 1e-9);
    }
}
