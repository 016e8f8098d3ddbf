//! Independent checks of the sequential space-time planner (src/coordination): on random fleets
//! on grid roadmaps, every pair of robots (planned, or given up and parked at its start) keeps at
//! least r_i + r_j + margin apart at every instant, every planned robot ends at its goal, and no
//! robot is faster than its speed. Separation is checked twice, by dense sampling and by an exact
//! per-interval closest approach written here, not taken from the crate.

mod common;

use common::Region;
use fleetplan::coordination::TimedPoint;
use fleetplan::coordination::{plan_fleet, FleetMember, FleetSettings, SequencePolicy};
use fleetplan::geometry::{ConfigurationSpace, Point};
use fleetplan::graph::{shortest_path, QueryRoadmap, Roadmap, VisibilityGraph};
use fleetplan::sample_maps::paper_scenario;
use fleetplan::scenario::Search;
use proptest::prelude::*;

/// A `size` × `size` grid of vertices `spacing` metres apart with 4-neighbour edges, plus
/// diagonals in every other cell so that robots have room to give way.
fn grid(size: usize, spacing: f64) -> Roadmap {
    let mut roadmap = Roadmap::new(Vec::new());
    for y in 0..size {
        for x in 0..size {
            roadmap.add_vertex(Point::new(x as f64 * spacing, y as f64 * spacing));
        }
    }
    for y in 0..size {
        for x in 0..size {
            let here = y * size + x;
            if x + 1 < size {
                roadmap.add_edge(here, here + 1, spacing);
            }
            if y + 1 < size {
                roadmap.add_edge(here, here + size, spacing);
            }
            if x + 1 < size && y + 1 < size && (x + y) % 2 == 0 {
                roadmap.add_edge(here, here + size + 1, spacing * 2f64.sqrt());
            }
        }
    }
    roadmap
}

fn position(points: &[TimedPoint], t: f64) -> Point {
    if t <= points[0].t {
        return points[0].point;
    }
    for pair in points.windows(2) {
        if t <= pair[1].t {
            let span = pair[1].t - pair[0].t;
            if span <= 0.0 {
                return pair[1].point;
            }
            let s = (t - pair[0].t) / span;
            return Point::new(
                pair[0].point.x + (pair[1].point.x - pair[0].point.x) * s,
                pair[0].point.y + (pair[1].point.y - pair[0].point.y) * s,
            );
        }
    }
    points[points.len() - 1].point
}

/// Exact smallest distance between two timed polylines (parked before and after), by minimising
/// the squared distance — a quadratic — on every interval between consecutive time stamps.
fn exact_min_distance(a: &[TimedPoint], b: &[TimedPoint]) -> f64 {
    let mut times: Vec<f64> = a.iter().chain(b).map(|p| p.t).collect();
    times.sort_by(f64::total_cmp);
    let mut best = f64::INFINITY;
    let gap = |t: f64| {
        let (pa, pb) = (position(a, t), position(b, t));
        ((pa.x - pb.x), (pa.y - pb.y))
    };
    for window in times.windows(2) {
        let (t0, t1) = (window[0], window[1]);
        let (dx0, dy0) = gap(t0);
        let (dx1, dy1) = gap(t1);
        best = best.min(dx0.hypot(dy0)).min(dx1.hypot(dy1));
        let (ux, uy) = (dx1 - dx0, dy1 - dy0);
        let denominator = ux * ux + uy * uy;
        if denominator > 0.0 {
            let s = -(dx0 * ux + dy0 * uy) / denominator;
            if s > 0.0 && s < 1.0 {
                best = best.min((dx0 + ux * s).hypot(dy0 + uy * s));
            }
        }
    }
    if let Some(&t) = times.first() {
        let (dx, dy) = gap(t);
        best = best.min(dx.hypot(dy));
    }
    best
}

fn sampled_min_distance(a: &[TimedPoint], b: &[TimedPoint], step: f64) -> f64 {
    let end = a.last().unwrap().t.max(b.last().unwrap().t);
    let mut best = f64::INFINITY;
    let mut t = 0.0;
    while t <= end + step {
        let (pa, pb) = (position(a, t), position(b, t));
        best = best.min((pa.x - pb.x).hypot(pa.y - pb.y));
        t += step;
    }
    best
}

#[derive(Debug, Clone)]
struct Fleet {
    size: usize,
    robots: Vec<(usize, usize, f64, f64)>,
    policy: u8,
}

fn fleet() -> impl Strategy<Value = Fleet> {
    (4usize..7)
        .prop_flat_map(|size| {
            let cells = size * size;
            let count = 3usize..=(cells / 3).min(12);
            (Just(size), count, any::<u8>()).prop_flat_map(move |(size, count, policy)| {
                (
                    Just(size),
                    proptest::sample::subsequence((0..cells).collect::<Vec<_>>(), count * 2),
                    proptest::collection::vec((0.15f64..0.35, 0.5f64..2.0), count),
                    Just(policy),
                )
            })
        })
        .prop_map(|(size, mut vertices, shapes, policy)| {
            // Shuffle deterministically so that goals are not just the next vertex.
            vertices.rotate_left(shapes.len() / 2 + 1);
            let robots = shapes
                .iter()
                .enumerate()
                .map(|(i, &(radius, speed))| (vertices[2 * i], vertices[2 * i + 1], radius, speed))
                .collect();
            Fleet { size, robots, policy }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, ..ProptestConfig::default() })]

    #[test]
    fn reservations_keep_every_pair_apart(fleet in fleet()) {
        let roadmap = grid(fleet.size, 1.0);
        let ids: Vec<String> = (0..fleet.robots.len()).map(|i| format!("R{i}")).collect();
        let members: Vec<FleetMember<'_>> = fleet
            .robots
            .iter()
            .zip(&ids)
            .map(|(&(start, goal, radius, speed), id)| FleetMember {
                id,
                roadmap: &roadmap,
                start,
                goal,
                radius,
                speed,
                departure: 0.0,
            })
            .collect();
        let margin = 0.05;
        let settings = FleetSettings {
            separation_margin: margin,
            max_restarts: 3,
            sequence: [SequencePolicy::Given, SequencePolicy::LongestFirst, SequencePolicy::Lambda2]
                [fleet.policy as usize % 3],
            communication_range: 3.0,
            lambda2_step: 0.5,
            max_expansions: 20_000,
            goal_hold: f64::INFINITY,
        };
        let outcome = plan_fleet(&members, &settings);
        prop_assert_eq!(outcome.plans.iter().filter(|p| p.is_some()).count() + outcome.failures.len(), members.len());

        let tracks: Vec<Vec<TimedPoint>> = members
            .iter()
            .zip(&outcome.plans)
            .map(|(member, plan)| match plan {
                Some(plan) => plan.motion.points().to_vec(),
                None => vec![TimedPoint { t: 0.0, point: roadmap.point(member.start) }],
            })
            .collect();
        for (member, plan) in members.iter().zip(&outcome.plans) {
            let Some(plan) = plan else { continue };
            let points = plan.motion.points();
            prop_assert_eq!(points.last().unwrap().point, roadmap.point(member.goal));
            prop_assert_eq!(points[0].point, roadmap.point(member.start));
            for pair in points.windows(2) {
                let length = (pair[1].point - pair[0].point).norm();
                let duration = pair[1].t - pair[0].t;
                prop_assert!(duration >= 0.0);
                prop_assert!(length <= member.speed * duration * (1.0 + 1e-9) + 1e-12, "too fast: {:?}", pair);
            }
        }
        for i in 0..members.len() {
            for j in (i + 1)..members.len() {
                let required = members[i].radius + members[j].radius + margin;
                let exact = exact_min_distance(&tracks[i], &tracks[j]);
                let sampled = sampled_min_distance(&tracks[i], &tracks[j], 0.01);
                prop_assert!(exact >= required - 1e-9, "{} and {}: exact {} < {}", ids[i], ids[j], exact, required);
                prop_assert!(sampled >= required - 1e-9, "{} and {}: sampled {} < {}", ids[i], ids[j], sampled, required);
                prop_assert!(exact <= sampled + 1e-9);
            }
        }
    }
}

/// The five robots of the paper map planned in space-time on their visibility graphs (start and
/// goal attached): the roadmaps give the visibility graph's shortest lengths, every motion stays
/// in the configuration space (independent checker), and every pair keeps its separation.
#[test]
fn paper_fleet_on_visibility_roadmaps_keeps_clear_of_walls_and_of_each_other() {
    let scenario = paper_scenario();
    let radius = scenario.robots[0].radius;
    assert!(scenario.robots.iter().all(|robot| robot.radius == radius));
    let cspace = ConfigurationSpace::build(&scenario.workspace, radius, 32).unwrap();
    let graph = VisibilityGraph::build(&cspace);
    let region = Region::from_rings(cspace.rings());
    let roadmaps: Vec<QueryRoadmap> = scenario
        .robots
        .iter()
        .map(|robot| {
            graph
                .query_roadmap(&cspace, robot.start, robot.goal)
                .expect("start and goal are free")
        })
        .collect();
    for (robot, query) in scenario.robots.iter().zip(&roadmaps) {
        let (path, _) = graph.shortest_path(&cspace, robot.start, robot.goal, Search::Dijkstra);
        let on_roadmap =
            shortest_path(&query.roadmap, query.start, query.goal, Search::Dijkstra, 1.0).unwrap();
        let expected = path.unwrap().length;
        assert!(
            (on_roadmap.cost - expected).abs() <= 1e-9 * expected,
            "{}: {} vs {}",
            robot.id,
            on_roadmap.cost,
            expected
        );
    }
    let members: Vec<FleetMember<'_>> = scenario
        .robots
        .iter()
        .zip(&roadmaps)
        .map(|(robot, query)| FleetMember::departing_now(robot, query))
        .collect();
    let margin = 0.1;
    let settings = FleetSettings {
        separation_margin: margin,
        max_restarts: 5,
        sequence: SequencePolicy::Lambda2,
        communication_range: 4.0,
        lambda2_step: 0.5,
        max_expansions: 200_000,
        goal_hold: f64::INFINITY,
    };
    let outcome = plan_fleet(&members, &settings);
    assert!(outcome.failures.is_empty(), "{:?}", outcome.failures);
    let tracks: Vec<Vec<TimedPoint>> = outcome
        .plans
        .iter()
        .map(|plan| plan.as_ref().unwrap().motion.points().to_vec())
        .collect();
    for (robot, track) in scenario.robots.iter().zip(&tracks) {
        assert_eq!(track.last().unwrap().point, robot.goal);
        for pair in track.windows(2) {
            assert!(
                region.segment_is_free(pair[0].point, pair[1].point),
                "{}: {:?}",
                robot.id,
                pair
            );
        }
    }
    for i in 0..tracks.len() {
        for j in (i + 1)..tracks.len() {
            let required = 2.0 * radius + margin;
            let exact = exact_min_distance(&tracks[i], &tracks[j]);
            assert!(
                exact >= required - 1e-9,
                "robots {i} and {j}: {exact} < {required}"
            );
            assert!(sampled_min_distance(&tracks[i], &tracks[j], 0.005) >= required - 1e-9);
        }
    }
}
