//! A* with landmark bounds (the default build) finds paths exactly as long as Dijkstra's, and as
//! a graph built without landmarks, on random queries across a warehouse and clutter maps.

use fleetplan::deadline::NO_DEADLINE;
use fleetplan::geometry::{distance, ConfigurationSpace, Point, Ring};
use fleetplan::graph::VisibilityGraph;
use fleetplan::sample_maps::{clutter_workspace, warehouse_workspace};
use fleetplan::scenario::Search;

/// xorshift64*, uniform in [0, 1).
struct Random(u64);

impl Random {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn free_point(&mut self, cspace: &ConfigurationSpace) -> Point {
        let max = cspace.bounds().max;
        loop {
            let point = Point::new(self.uniform() * max.x, self.uniform() * max.y);
            if cspace.point_is_free(point) {
                return point;
            }
        }
    }
}

fn bare(workspace: &fleetplan::scenario::Workspace) -> ConfigurationSpace {
    let rings = workspace
        .obstacles
        .iter()
        .map(|obstacle| Ring::outer(obstacle.vertices.clone()))
        .collect();
    ConfigurationSpace::from_rings(workspace.bounds, 0.0, rings)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

fn check_against_dijkstra(name: &str, cspace: &ConfigurationSpace, queries: usize, seed: u64) {
    let graph = VisibilityGraph::build(cspace);
    assert!(!graph.landmarks().is_empty(), "{name}: landmarks prepared");
    let plain = VisibilityGraph::build_with_landmarks(cspace, &NO_DEADLINE, 0).unwrap();
    let mut random = Random(seed);
    for _ in 0..queries {
        let (start, goal) = (random.free_point(cspace), random.free_point(cspace));
        let (dijkstra, _) = graph.shortest_path(cspace, start, goal, Search::Dijkstra);
        let (alt, _) = graph.shortest_path(cspace, start, goal, Search::Astar);
        let (astar, _) = plain.shortest_path(cspace, start, goal, Search::Astar);
        let (dijkstra, alt, astar) = match (dijkstra, alt, astar) {
            (Some(d), Some(l), Some(a)) => (d, l, a),
            (None, None, None) => continue,
            other => panic!("{name}: {start:?} → {goal:?}: reachability differs: {other:?}"),
        };
        assert!(
            close(alt.length, dijkstra.length) && close(astar.length, dijkstra.length),
            "{name}: {start:?} → {goal:?}: ALT {} A* {} Dijkstra {}",
            alt.length,
            astar.length,
            dijkstra.length
        );
        assert_eq!(alt.waypoints.first(), Some(&start));
        assert_eq!(alt.waypoints.last(), Some(&goal));
        let walked: f64 = alt.waypoints.windows(2).map(|w| distance(w[0], w[1])).sum();
        assert!(
            close(walked, alt.length),
            "{name}: walked {walked} ≠ {}",
            alt.length
        );
        for w in alt.waypoints.windows(2) {
            assert!(
                cspace.segment_is_free(w[0], w[1]),
                "{name}: {:?} → {:?} collides",
                w[0],
                w[1]
            );
        }
    }
}

#[test]
fn landmark_astar_matches_dijkstra_on_an_inflated_warehouse() {
    let cspace = ConfigurationSpace::build(&warehouse_workspace(20, 12), 0.3, 32).unwrap();
    check_against_dijkstra("warehouse 20×12, 0.3 m", &cspace, 60, 0x9e37_79b9_7f4a_7c15);
}

#[test]
fn landmark_astar_matches_dijkstra_on_bare_racks() {
    check_against_dijkstra(
        "racks 20×12",
        &bare(&warehouse_workspace(20, 12)),
        60,
        0x2545_f491_4f6c_dd1d,
    );
}

#[test]
fn landmark_astar_matches_dijkstra_on_clutter_maps() {
    let workspace = clutter_workspace(300, 11);
    check_against_dijkstra("clutter 300, bare", &bare(&workspace), 60, 0x5851_f42d_4c95_7f2d);
    let inflated = ConfigurationSpace::build(&workspace, 0.3, 16).unwrap();
    check_against_dijkstra("clutter 300, 0.3 m", &inflated, 60, 0x1405_7b7e_f767_814f);
}
