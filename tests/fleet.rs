//! Independent checks of fleet coordination through `planner::plan` on real polygonal maps
//! (issue 3): an exact separation checker (in `fleet_check/`, shared with `tests/ccbs.rs`; dense sampling and a closed-form closest
//! approach per common linear piece, not taken from `fleetplan::coordination`), per-robot
//! trajectory checks (endpoints, speed, waits, walls, departure, reported numbers), random fleets
//! in open rooms, crossing circles and narrow corridors for all three algorithms, the head-on swap
//! in a corridor with a pocket, the conflict reports of `penalty` and `none`, λ2 recomputed by
//! hand, and departures.

mod common;
mod fleet_check;

use std::f64::consts::PI;

use common::{distance, pt, Region};
use fleet_check::*;
use fleetplan::geometry::Point;
use fleetplan::planner::plan;
use fleetplan::result::{PlanResult, RobotPlan, RobotStatus, TrajectoryPoint};
use fleetplan::scenario::{
    Algorithm, Bounds, Coordination, Obstacle, Parameters, Robot, Scenario, Workspace,
};
use fleetplan::PlanError;
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------------
// Scenario construction
// ---------------------------------------------------------------------------------------------

fn rectangle(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
    Obstacle {
        id: id.to_owned(),
        vertices: vec![pt(x0, y0), pt(x1, y0), pt(x1, y1), pt(x0, y1)],
    }
}

fn robot(id: &str, start: (f64, f64), goal: (f64, f64), radius: f64, speed: f64) -> Robot {
    Robot {
        id: id.to_owned(),
        start: pt(start.0, start.1),
        goal: pt(goal.0, goal.1),
        radius,
        speed,
        departure: 0.0,
    }
}

fn scenario(bounds: (f64, f64, f64, f64), obstacles: Vec<Obstacle>, robots: Vec<Robot>) -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(bounds.0, bounds.1),
                max: pt(bounds.2, bounds.3),
            },
            obstacles,
        }
        .into(),
        robots,
        algorithm: Algorithm::Mrpp,
        parameters: Parameters::default(),
    }
}

/// splitmix64: the random scenarios are a pure function of a seed.
#[derive(Debug, Clone)]
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn int(&mut self, lo: usize, hi_inclusive: usize) -> usize {
        lo + (self.next() % (hi_inclusive - lo + 1) as u64) as usize
    }

    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MapKind {
    Room,
    Crossing,
    Corridor,
}

/// Is `p` free for a disc of `radius` with some slack (the planner inflates with circumscribed
/// polygons, up to 1/cos(π/32) ≈ 1.005 of the radius)?
fn placeable(workspace: &Workspace, p: Point, radius: f64) -> bool {
    let need = radius * 1.01 + 0.01;
    let (lo, hi) = (workspace.bounds.min, workspace.bounds.max);
    if p.x < lo.x + need || p.x > hi.x - need || p.y < lo.y + need || p.y > hi.y - need {
        return false;
    }
    workspace
        .obstacles
        .iter()
        .all(|o| common::segment_polygon_distance(p, p, &o.vertices) >= need)
}

/// Far enough from every other robot's start (resp. goal) for reservations, with slack.
fn spaced(others: &[(Point, f64)], p: Point, radius: f64, margin: f64) -> bool {
    others
        .iter()
        .all(|&(q, r)| distance(p, q) >= radius + r + margin + 0.05)
}

/// Random start and goal in `[x0, x1] × [y0, y1]`, free and spaced; `None` after many tries.
fn place(
    rng: &mut Rng,
    workspace: &Workspace,
    taken: &[(Point, f64)],
    radius: f64,
    margin: f64,
    area: (f64, f64, f64, f64),
) -> Option<Point> {
    for _ in 0..400 {
        let p = pt(rng.range(area.0, area.1), rng.range(area.2, area.3));
        if placeable(workspace, p, radius) && spaced(taken, p, radius, margin) {
            return Some(p);
        }
    }
    None
}

/// The random fleets. Radii 0.1–0.3 m, speeds 0.5–2 m/s, departures 0–4 s some of the time; a
/// crossing has an obstacle at its centre 30 % of the time.
fn random_scenario(seed: u64, kind: MapKind, coordination: Coordination) -> Scenario {
    random_scenario_with_hub(seed, kind, coordination, 0.3)
}

fn random_scenario_with_hub(seed: u64, kind: MapKind, coordination: Coordination, hub: f64) -> Scenario {
    let mut rng = Rng(seed);
    let algorithm = Algorithm::ALL[rng.int(0, 2)];
    let mut parameters = Parameters {
        coordination,
        max_restarts: 3,
        max_expansions: 50_000,
        ..Parameters::default()
    };
    let margin = parameters.separation_margin;
    let count = match kind {
        MapKind::Corridor => rng.int(3, 8),
        MapKind::Room | MapKind::Crossing => rng.int(3, 20),
    };
    let radii: Vec<f64> = (0..count).map(|_| rng.range(0.1, 0.3)).collect();
    let speeds: Vec<f64> = (0..count).map(|_| rng.range(0.5, 2.0)).collect();
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    let mut obstacles = Vec::new();
    let mut robots = Vec::new();
    let mut ends: Vec<(Point, Point)> = Vec::new();
    let workspace;
    match kind {
        MapKind::Room => {
            let size = 12.0;
            for k in 0..rng.int(0, 4) {
                let (w, h) = (rng.range(0.5, 3.0), rng.range(0.5, 3.0));
                let (x, y) = (rng.range(1.0, size - 1.0 - w), rng.range(1.0, size - 1.0 - h));
                obstacles.push(rectangle(&format!("B{k}"), x, y, x + w, y + h));
            }
            workspace = Workspace {
                bounds: Bounds {
                    min: pt(0.0, 0.0),
                    max: pt(size, size),
                },
                obstacles,
            };
            let mut starts = Vec::new();
            let mut goals = Vec::new();
            for &radius in &radii {
                let area = (0.0, size, 0.0, size);
                let (Some(s), Some(g)) = (
                    place(&mut rng, &workspace, &starts, radius, margin, area),
                    place(&mut rng, &workspace, &goals, radius, margin, area),
                ) else {
                    break;
                };
                starts.push((s, radius));
                goals.push((g, radius));
                ends.push((s, g));
            }
        }
        MapKind::Crossing => {
            // Neighbours on the circle are 2R·sin(π/n) apart: at least 2·0.3 + margin + slack.
            let n = count as f64;
            let circle = (0.8 / (2.0 * (PI / n).sin())).max(3.0) + rng.range(0.0, 1.0);
            let size = 2.0 * circle + 2.0;
            let centre = size / 2.0;
            if rng.chance(hub) {
                let half = rng.range(0.3, 1.0);
                obstacles.push(rectangle(
                    "hub",
                    centre - half,
                    centre - half,
                    centre + half,
                    centre + half,
                ));
            }
            workspace = Workspace {
                bounds: Bounds {
                    min: pt(0.0, 0.0),
                    max: pt(size, size),
                },
                obstacles,
            };
            let phase = rng.range(0.0, 2.0 * PI);
            for k in 0..count {
                let angle = phase + 2.0 * PI * k as f64 / n;
                let (c, s) = (angle.cos(), angle.sin());
                ends.push((
                    pt(centre + circle * c, centre + circle * s),
                    pt(centre - circle * c, centre - circle * s),
                ));
            }
        }
        MapKind::Corridor => {
            // Two long walls leave a corridor 3–4 largest radii wide along y = 4, with pockets.
            let (length, height) = (16.0, 8.0);
            let (a, b) = (3.0, 13.0);
            let width = rng.range(3.0, 4.0) * r_max.max(0.2);
            let (floor, ceiling) = (4.0 - width / 2.0, 4.0 + width / 2.0);
            let closed = rng.chance(0.5);
            let (bottom, top): (f64, f64) = if closed {
                (0.0, height)
            } else {
                (1.0, height - 1.0)
            };
            let depth = 3.0 * r_max + 0.4;
            let pocket_width = 4.0 * r_max + 0.6;
            let mut pockets: Vec<(f64, bool)> = (0..rng.int(1, 2))
                .map(|_| (rng.range(a + 1.0, b - 1.0 - pocket_width), rng.chance(0.5)))
                .collect();
            pockets.sort_by(|p, q| p.0.total_cmp(&q.0));
            for (side, lower) in [("low", true), ("high", false)] {
                let (outer, inner) = if lower { (bottom, floor) } else { (top, ceiling) };
                let base = if lower { inner - depth } else { inner + depth };
                let (y0, y1) = (outer.min(base), outer.max(base));
                obstacles.push(rectangle(&format!("{side}-base"), a, y0, b, y1));
                let mut x = a;
                let mut piece = 0;
                for &(px, on_lower) in &pockets {
                    if on_lower != lower || px < x {
                        continue;
                    }
                    if px > x {
                        let (z0, z1) = (base.min(inner), base.max(inner));
                        obstacles.push(rectangle(&format!("{side}-{piece}"), x, z0, px, z1));
                        piece += 1;
                    }
                    x = px + pocket_width;
                }
                let (z0, z1) = (base.min(inner), base.max(inner));
                obstacles.push(rectangle(&format!("{side}-{piece}"), x, z0, b, z1));
            }
            workspace = Workspace {
                bounds: Bounds {
                    min: pt(0.0, 0.0),
                    max: pt(length, height),
                },
                obstacles,
            };
            let mut starts = Vec::new();
            let mut goals = Vec::new();
            for &radius in &radii {
                let left = (0.0, a, 0.0, height);
                let right = (b, length, 0.0, height);
                let (from, to) = if rng.chance(0.5) {
                    (left, right)
                } else {
                    (right, left)
                };
                let (Some(s), Some(g)) = (
                    place(&mut rng, &workspace, &starts, radius, margin, from),
                    place(&mut rng, &workspace, &goals, radius, margin, to),
                ) else {
                    break;
                };
                starts.push((s, radius));
                goals.push((g, radius));
                ends.push((s, g));
            }
        }
    }
    let departures = rng.chance(0.3);
    for (k, &(start, goal)) in ends.iter().enumerate() {
        robots.push(Robot {
            id: format!("R{k}"),
            start,
            goal,
            radius: radii[k],
            speed: speeds[k],
            departure: if departures && rng.chance(0.5) {
                (rng.range(0.0, 4.0) * 4.0).round() / 4.0
            } else {
                0.0
            },
        });
    }
    if rng.chance(0.2) {
        parameters.separation_margin = rng.range(0.0, 0.2);
    }
    Scenario {
        workspace: workspace.into(),
        robots,
        algorithm,
        parameters,
    }
}

/// Plans `scenario`; `None` when it is rejected for a placement the generator did not foresee.
fn plan_or_discard(scenario: &Scenario) -> Option<PlanResult> {
    match plan(scenario) {
        Ok(result) => Some(result),
        Err(PlanError::Invalid(error)) if error.field.to_string().starts_with("robots[") => None,
        Err(error) => panic!(
            "plan failed: {error}\n{}",
            serde_json::to_string(scenario).unwrap()
        ),
    }
}

// ---------------------------------------------------------------------------------------------
// The checker checked
// ---------------------------------------------------------------------------------------------

fn tp(t: f64, x: f64, y: f64) -> TrajectoryPoint {
    TrajectoryPoint { t, x, y }
}

#[test]
fn checker_finds_closest_approaches_in_closed_form() {
    common::self_test();
    // Head-on on a line: they meet at t = 2 in the middle.
    let a = Track::new(pt(0.0, 0.0), &[tp(0.0, 0.0, 0.0), tp(4.0, 4.0, 0.0)]);
    let b = Track::new(pt(4.0, 0.0), &[tp(0.0, 4.0, 0.0), tp(4.0, 0.0, 0.0)]);
    let approach = exact_approach(&a, &b);
    assert!(
        approach.distance.abs() < 1e-12 && (approach.t - 2.0).abs() < 1e-12,
        "{approach:?}"
    );
    // Perpendicular, offset in time: A at (t − 1, 0), B at (0, t − 2) for t ∈ [0, 4] (clamped);
    // |·|² = (t − 1)² + (t − 2)² is smallest at t = 1.5: √0.5.
    let a = Track::new(pt(-1.0, 0.0), &[tp(0.0, -1.0, 0.0), tp(4.0, 3.0, 0.0)]);
    let b = Track::new(pt(0.0, -2.0), &[tp(0.0, 0.0, -2.0), tp(4.0, 0.0, 2.0)]);
    let approach = exact_approach(&a, &b);
    assert!((approach.distance - 0.5f64.sqrt()).abs() < 1e-12, "{approach:?}");
    assert!((approach.t - 1.5).abs() < 1e-12, "{approach:?}");
    assert!(sampled_distance(&a, &b, 0.01) >= approach.distance);
    // A late departure: B sits at its start (2, 0) until t = 5 while A drives through it at t = 2.
    let a = Track::new(pt(0.0, 0.0), &[tp(0.0, 0.0, 0.0), tp(4.0, 4.0, 0.0)]);
    let b = Track::new(pt(2.0, 0.0), &[tp(5.0, 2.0, 0.0), tp(7.0, 2.0, 2.0)]);
    let approach = exact_approach(&a, &b);
    assert!(
        approach.distance < 1e-12 && (approach.t - 2.0).abs() < 1e-12,
        "{approach:?}"
    );
    // Parked forever after the last point: A ends at (4, 0) at t = 4, B passes it at t = 10.
    let b = Track::new(pt(4.0, -5.0), &[tp(5.0, 4.0, -5.0), tp(15.0, 4.0, 5.0)]);
    let approach = exact_approach(&a, &b);
    assert!(
        approach.distance < 1e-12 && (approach.t - 10.0).abs() < 1e-12,
        "{approach:?}"
    );
}

/// A hand-made colliding result must be rejected: the checker can fail.
#[test]
fn checker_rejects_colliding_fast_and_walled_trajectories() {
    let mut s = scenario(
        (0.0, 0.0, 10.0, 4.0),
        vec![rectangle("block", 4.0, 3.0, 6.0, 4.0)],
        vec![
            robot("A", (1.0, 2.0), (9.0, 2.0), 0.2, 1.0),
            robot("B", (9.0, 2.0), (1.0, 2.0), 0.2, 1.0),
        ],
    );
    s.parameters.coordination = Coordination::None;
    let good = plan(&s).unwrap();
    let gaps = check_result(&s, &good).expect("the planner's own report is consistent");
    assert!(gaps[0].gap < 0.0, "they meet head-on: {gaps:?}");
    // The same trajectories claimed under reservations: a conflict.
    let mut claimed = s.clone();
    claimed.parameters.coordination = Coordination::Reservations;
    let mut silent = good.clone();
    silent.summary.conflicts.clear();
    let error = check_result(&claimed, &silent).unwrap_err();
    assert!(error.contains("come within a gap"), "{error}");
    // Conflicts hidden in `none` mode are caught as well.
    let error = check_result(&s, &silent).unwrap_err();
    assert!(error.contains("no conflict is reported"), "{error}");
    // A misreported minimum separation.
    let mut wrong = good.clone();
    wrong.summary.min_separation = Some(gaps[0].gap + 1e-4);
    assert!(check_result(&s, &wrong).unwrap_err().contains("min_separation"));
    // Too fast.
    let mut fast = good.clone();
    fast.robots[0].trajectory[1].t *= 0.5;
    assert!(check_result(&s, &fast).is_err());
    // Through the wall (and still at cruise speed).
    let mut walled = good.clone();
    let via = (pt(1.0, 2.0), pt(5.0, 3.5), pt(9.0, 2.0));
    let leg = distance(via.0, via.1);
    walled.robots[0].trajectory = vec![
        tp(0.0, via.0.x, via.0.y),
        tp(leg, via.1.x, via.1.y),
        tp(2.0 * leg, via.2.x, via.2.y),
    ];
    walled.robots[0].waypoints = vec![via.0, via.1, via.2];
    walled.robots[0].length = 2.0 * leg;
    walled.robots[0].arrival_time = Some(2.0 * leg);
    let error = check_result(&s, &walled).unwrap_err();
    assert!(error.contains("enters an obstacle"), "{error}");
    // A wait that is not reported.
    let mut unreported = good.clone();
    unreported.robots[0].trajectory[0].t = 1.0;
    unreported.robots[0].trajectory.insert(0, tp(0.0, 1.0, 2.0));
    unreported.robots[0].trajectory[2].t += 1.0;
    unreported.robots[0].arrival_time = Some(unreported.robots[0].trajectory[2].t);
    let error = check_result(&s, &unreported).unwrap_err();
    assert!(error.contains("wait_time"), "{error}");
}

// ---------------------------------------------------------------------------------------------
// Random fleets
// ---------------------------------------------------------------------------------------------

const KINDS: [MapKind; 3] = [MapKind::Room, MapKind::Crossing, MapKind::Corridor];

fn describe(scenario: &Scenario) -> String {
    serde_json::to_string(scenario).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// Reservations on random fleets: every pair keeps r_i + r_j + margin at every instant (exact
    /// and sampled), nothing is reported as a conflict, the reported minimum separation is the
    /// measured one, and every planned robot's trajectory is sound; failed robots (prioritized
    /// planning is incomplete) have a reason and stay at their starts.
    #[test]
    fn reservations_keep_every_pair_apart_on_random_maps(seed in any::<u64>(), kind in 0usize..3) {
        let scenario = random_scenario(seed, KINDS[kind], Coordination::Reservations);
        prop_assume!(scenario.robots.len() >= 2);
        let result = plan_or_discard(&scenario);
        prop_assume!(result.is_some());
        let result = result.unwrap();
        if let Err(error) = check_result(&scenario, &result) {
            return Err(TestCaseError::fail(format!("{error}\n{}", describe(&scenario))));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 80, ..ProptestConfig::default() })]

    /// `penalty` and `none` on random crossing fleets (and rooms): the conflicts are exactly the
    /// pairs the checker finds closer than r_i + r_j + margin (pairs within 1e-6 of the threshold
    /// may go either way), each at a time where the gap is the reported one, and the reported
    /// minimum separation is the measured one.
    #[test]
    fn penalty_and_none_report_exactly_the_close_pairs(
        seed in any::<u64>(),
        penalty in any::<bool>(),
        room in proptest::bool::weighted(0.25),
    ) {
        let coordination = if penalty { Coordination::Penalty } else { Coordination::None };
        let kind = if room { MapKind::Room } else { MapKind::Crossing };
        let scenario = random_scenario(seed, kind, coordination);
        prop_assume!(scenario.robots.len() >= 2);
        let result = plan_or_discard(&scenario);
        prop_assume!(result.is_some());
        let result = result.unwrap();
        prop_assert_eq!(result.coordination, coordination);
        prop_assert_eq!(result.summary.failed, 0, "only reservations give up on robots");
        if let Err(error) = check_result(&scenario, &result) {
            return Err(TestCaseError::fail(format!("{error}\n{}", describe(&scenario))));
        }
        if kind == MapKind::Crossing && coordination == Coordination::None && scenario.robots.len().is_multiple_of(2) {
            // Antipodal swaps through the centre of an empty circle all meet there.
            let hub = !scenario.workspace.obstacles.is_empty();
            prop_assert!(hub || !result.summary.conflicts.is_empty(), "{}", describe(&scenario));
        }
    }
}

/// Runs `count` fixed-seed crossing fleets with reservations, checks each, and returns
/// (robots, failed).
fn crossing_failures(count: usize, hub: f64) -> (usize, usize) {
    let (mut robots, mut failed) = (0, 0);
    let mut rng = Rng(0x5EED_F1EE_7000);
    for _ in 0..count {
        let scenario =
            random_scenario_with_hub(rng.next(), MapKind::Crossing, Coordination::Reservations, hub);
        let Some(result) = plan_or_discard(&scenario) else {
            continue;
        };
        if let Err(error) = check_result(&scenario, &result) {
            panic!("{error}\n{}", describe(&scenario));
        }
        robots += scenario.robots.len();
        failed += result.summary.failed;
    }
    println!(
        "crossing fleets (hub {:.0} % of the time): {robots} robots, {failed} failed ({:.1} %)",
        100.0 * hub,
        100.0 * failed as f64 / robots as f64
    );
    (robots, failed)
}

/// A fixed-seed run of crossing fleets around an obstacle at the centre (whose corners are
/// roadmap vertices to give way at): robots that give up (each checked to have a reason and to
/// stay parked) must be rare.
#[test]
fn few_robots_fail_on_crossing_fleets_around_a_hub() {
    assert_few_fail_on_crossing_fleets(1.0);
}

/// The same run on the crossing mix (an empty circle 70 % of the time).
#[test]
fn few_robots_fail_on_crossing_fleets() {
    assert_few_fail_on_crossing_fleets(0.3);
}

/// 24 crossing fleets with a hub `hub` of the time: over 100 robots, under 5 % of them fail.
fn assert_few_fail_on_crossing_fleets(hub: f64) {
    let (robots, failed) = crossing_failures(24, hub);
    assert!(robots > 100, "{robots} robots only");
    assert!(
        (failed as f64) < 0.05 * robots as f64,
        "{failed} of {robots} robots failed"
    );
}

/// Two robots swap places in an empty 10 m × 10 m room: one pulls over at a side step.
#[test]
fn two_robots_swap_places_in_an_empty_room() {
    let swap = scenario(
        (0.0, 0.0, 10.0, 10.0),
        Vec::new(),
        vec![
            robot("A", (1.0, 5.0), (9.0, 5.0), 0.2, 1.0),
            robot("B", (9.0, 5.0), (1.0, 5.0), 0.2, 1.0),
        ],
    );
    let result = plan(&swap).unwrap();
    check_result(&swap, &result).unwrap_or_else(|e| panic!("{e}"));
    let statuses: Vec<_> = result
        .robots
        .iter()
        .map(|p| (p.status, p.reason.clone()))
        .collect();
    assert_eq!(result.summary.planned, 2, "{statuses:?}");
}

// ---------------------------------------------------------------------------------------------
// Head-on swap in a one-lane corridor with a side pocket
// ---------------------------------------------------------------------------------------------

/// Corridor y ∈ [1.2, 2.0] (0.8 m: 3.2 radii of 0.25 m; two robots side by side need
/// 4·0.25 + 0.1 = 1.1 m) along the whole 10 m map; A and B swap ends along the centre line
/// y = 1.6. Below the corridor an L-shaped pocket: down at x ∈ [4, 5], then east under the wall
/// to x = 6.5 (y ∈ [0.2, 0.9]); the wall's corner (5, 0.9) inside it is a roadmap vertex.
fn corridor_swap() -> Scenario {
    scenario(
        (0.0, 0.0, 10.0, 3.0),
        vec![
            rectangle("low-left", 0.0, 0.0, 4.0, 1.2),
            rectangle("low-right", 5.0, 0.9, 10.0, 1.2),
            rectangle("low-right-foot", 6.5, 0.0, 10.0, 0.9),
            rectangle("pocket-floor", 4.0, 0.0, 6.5, 0.2),
            rectangle("ceiling", 0.0, 2.0, 10.0, 3.0),
        ],
        vec![
            robot("A", (0.5, 1.6), (9.5, 1.6), 0.25, 1.0),
            robot("B", (9.5, 1.6), (0.5, 1.6), 0.25, 1.0),
        ],
    )
}

/// The same corridor with a plain rectangular 2 m × 1 m pocket at x ∈ [4, 6]: no obstacle corner
/// inside it, so its interior has no roadmap vertex.
fn corridor_swap_plain_pocket() -> Scenario {
    let mut swap = corridor_swap();
    std::sync::Arc::make_mut(&mut swap.workspace).obstacles = vec![
        rectangle("low-left", 0.0, 0.0, 4.0, 1.2),
        rectangle("low-right", 6.0, 0.0, 10.0, 1.2),
        rectangle("pocket-floor", 4.0, 0.0, 6.0, 0.2),
        rectangle("ceiling", 0.0, 2.0, 10.0, 3.0),
    ];
    swap
}

fn check_swap(scenario: &Scenario) {
    let result = plan(scenario).unwrap();
    let summary: Vec<_> = result
        .robots
        .iter()
        .map(|p| {
            (
                &p.id,
                p.status,
                p.arrival_time,
                p.wait_time,
                &p.waypoints,
                &p.reason,
            )
        })
        .collect();
    println!("{:?}: {summary:?}", scenario.algorithm);
    let gaps = check_result(scenario, &result).unwrap_or_else(|e| panic!("{e}"));
    for plan in &result.robots {
        assert_eq!(
            plan.status,
            RobotStatus::Planned,
            "{:?}: {summary:?}",
            scenario.algorithm
        );
    }
    assert!(gaps[0].gap >= 0.1 - GAP_TOLERANCE, "{gaps:?}");
    // Passing needs one centre below 1.45 (the lowest a centre can be in the corridor itself).
    let gives_way = |plan: &RobotPlan| plan.trajectory.iter().any(|p| p.y < 1.45 - 1e-9);
    assert!(
        result.robots.iter().any(gives_way),
        "nobody enters the pocket: {summary:?}"
    );
    let leaves_centre_line = |plan: &RobotPlan| plan.waypoints.iter().any(|p| (p.y - 1.6).abs() > 1e-6);
    assert!(result
        .robots
        .iter()
        .any(|plan| leaves_centre_line(plan) || plan.wait_time.unwrap() > 0.0));

    let mut uncoordinated = scenario.clone();
    uncoordinated.parameters.coordination = Coordination::None;
    let result = plan(&uncoordinated).unwrap();
    let gaps = check_result(&uncoordinated, &result).unwrap_or_else(|e| panic!("{e}"));
    assert!(gaps[0].gap < 0.0, "head-on on the centre line: {gaps:?}");
    assert_eq!(result.summary.conflicts.len(), 1, "{:?}", result.summary);
    assert!(result.summary.min_separation.unwrap() < 0.0);
}

#[test]
fn head_on_swap_in_a_corridor_gives_way_in_the_pocket() {
    check_swap(&corridor_swap());
}

#[test]
fn head_on_swap_with_ca_and_oca_gives_way_in_the_pocket() {
    for algorithm in [Algorithm::Ca, Algorithm::Oca] {
        check_swap(&Scenario {
            algorithm,
            ..corridor_swap()
        });
    }
}

#[test]
fn head_on_swap_gives_way_in_a_plain_rectangular_pocket() {
    check_swap(&corridor_swap_plain_pocket());
}

// ---------------------------------------------------------------------------------------------
// λ2
// ---------------------------------------------------------------------------------------------

/// λ2 and components of a team of two or three robots, in closed form from the links: K2 has
/// λ2 = 2; on three vertices, 3 links (K3) give 3, 2 links (a path) 1, fewer a split team (0).
fn small_team_lambda2(positions: &[Point], range: f64) -> (f64, usize) {
    let n = positions.len();
    let mut links = 0;
    for i in 0..n {
        for j in (i + 1)..n {
            if distance(positions[i], positions[j]) <= range {
                links += 1;
            }
        }
    }
    match (n, links) {
        (2, 1) => (2.0, 1),
        (2, _) => (0.0, 2),
        (3, 3) => (3.0, 1),
        (3, 2) => (1.0, 1),
        (3, links) => (0.0, 3 - links),
        _ => unreachable!("teams of two or three"),
    }
}

fn near_range(positions: &[Point], range: f64) -> bool {
    (0..positions.len()).any(|i| {
        ((i + 1)..positions.len()).any(|j| (distance(positions[i], positions[j]) - range).abs() < 1e-6)
    })
}

/// Compares the λ2 history with the closed form at every sample; returns the first split sample.
fn check_lambda2(scenario: &Scenario, result: &PlanResult) -> f64 {
    let range = scenario.parameters.communication_range;
    let tracks: Vec<Track> = scenario
        .robots
        .iter()
        .zip(&result.robots)
        .map(|(robot, plan)| Track::of(robot, plan))
        .collect();
    let mut first_split = None;
    let mut compared = 0;
    for sample in &result.lambda2_history {
        let positions: Vec<Point> = tracks.iter().map(|track| track.position(sample.t)).collect();
        if near_range(&positions, range) {
            continue;
        }
        let (lambda2, components) = small_team_lambda2(&positions, range);
        assert!(
            (sample.lambda2 - lambda2).abs() < 1e-9,
            "t = {}: λ2 {} != {lambda2}",
            sample.t,
            sample.lambda2
        );
        assert_eq!(sample.components, components, "t = {}", sample.t);
        if components > 1 && first_split.is_none() {
            first_split = Some(sample.t);
        }
        compared += 1;
    }
    assert!(compared >= 10, "{compared} samples compared");
    let end = result.summary.makespan;
    let step = scenario.parameters.lambda2_step;
    for k in 0..=((end / step).floor() as usize) {
        let t = k as f64 * step;
        assert!(
            result.lambda2_history.iter().any(|s| (s.t - t).abs() < 1e-9),
            "no sample at t = {t}"
        );
    }
    let min = result
        .lambda2_history
        .iter()
        .map(|s| s.lambda2)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(result.min_lambda2, Some(min));
    first_split.expect("the team splits")
}

#[test]
fn two_robots_driving_apart_split_the_team_and_a_relay_is_suggested() {
    let mut scenario = scenario(
        (0.0, 0.0, 20.0, 6.0),
        Vec::new(),
        vec![
            robot("A", (9.0, 3.0), (2.0, 3.0), 0.2, 1.0),
            robot("B", (11.0, 3.0), (18.0, 3.0), 0.2, 1.0),
        ],
    );
    scenario.parameters.communication_range = 3.2;
    let result = plan(&scenario).unwrap();
    check_result(&scenario, &result).unwrap_or_else(|e| panic!("{e}"));
    let history = &result.lambda2_history;
    assert_eq!(
        (history[0].lambda2, history[0].components),
        (2.0, 1),
        "K2 at t = 0: {history:?}"
    );
    assert!(history.iter().any(|s| s.components == 2), "{history:?}");
    let split = check_lambda2(&scenario, &result);
    // d(t) = 2 + 2t exceeds 3.2 after t = 0.6: the first sample then is t = 1 (step 0.5).
    assert!((split - 1.0).abs() < 1e-9, "split at {split}");
    assert_eq!(
        result.relay_suggestions.len(),
        1,
        "{:?}",
        result.relay_suggestions
    );
    let relay = &result.relay_suggestions[0];
    let mut named = relay.robots.clone();
    named.sort();
    assert_eq!(named, ["A".to_owned(), "B".to_owned()]);
    assert!((relay.t - split).abs() < 1e-9);
    assert!((relay.gap - 4.0).abs() < 1e-9, "{relay:?}");
    assert!((relay.lambda2_with_link - 2.0).abs() < 1e-9, "{relay:?}");
    assert_eq!(result.min_lambda2, Some(0.0));
    assert_eq!(
        result.lambda2_below_minimum.len(),
        1,
        "{:?}",
        result.lambda2_below_minimum
    );
    assert!((result.lambda2_below_minimum[0].start - split).abs() < 1e-9);
}

#[test]
fn three_robots_go_from_a_triangle_through_a_path_to_a_split_team() {
    // A stays; B drives east at 1 m/s, C west at 0.5 m/s. Links: B–C until t = 0.8, A–B until
    // 2.2, A–C until 4.4 (range 3.2): λ2 goes 3 (K3), 1 (path), 0.
    let mut scenario = scenario(
        (0.0, 0.0, 20.0, 6.0),
        Vec::new(),
        vec![
            robot("A", (10.0, 3.0), (10.0, 3.0), 0.2, 1.0),
            robot("B", (11.0, 3.0), (18.0, 3.0), 0.2, 1.0),
            robot("C", (9.0, 3.0), (4.0, 3.0), 0.2, 0.5),
        ],
    );
    scenario.parameters.communication_range = 3.2;
    scenario.parameters.lambda2_step = 0.25;
    let result = plan(&scenario).unwrap();
    check_result(&scenario, &result).unwrap_or_else(|e| panic!("{e}"));
    let history = &result.lambda2_history;
    assert!(
        (history[0].lambda2 - 3.0).abs() < 1e-9,
        "K3 at t = 0: {history:?}"
    );
    let values: Vec<f64> = history.iter().map(|s| (s.lambda2 * 1e6).round() / 1e6).collect();
    for expected in [3.0, 1.0, 0.0] {
        assert!(values.contains(&expected), "{expected} missing from {values:?}");
    }
    assert!(history.iter().any(|s| s.components == 3), "{history:?}");
    let split = check_lambda2(&scenario, &result);
    assert!((split - 2.25).abs() < 1e-9, "split at {split}");
    let relay = &result.relay_suggestions[0];
    assert!((relay.t - split).abs() < 1e-9, "{relay:?}");
    assert!(
        relay.robots.contains(&"B".to_owned()),
        "B is the one cut off: {relay:?}"
    );
    assert!(
        (relay.lambda2_with_link - 1.0).abs() < 1e-9,
        "a path of three: {relay:?}"
    );
    let index = |id: &str| scenario.robots.iter().position(|r| r.id == id).unwrap();
    let (i, j) = (index(&relay.robots[0]), index(&relay.robots[1]));
    let tracks: Vec<Track> = scenario
        .robots
        .iter()
        .zip(&result.robots)
        .map(|(robot, plan)| Track::of(robot, plan))
        .collect();
    let gap = distance(tracks[i].position(relay.t), tracks[j].position(relay.t));
    assert!((relay.gap - gap).abs() < 1e-9, "{relay:?} vs {gap}");
}

// ---------------------------------------------------------------------------------------------
// Departures
// ---------------------------------------------------------------------------------------------

/// A waits at its start (2, 5) until t = 5; B drives north along x = 2 and reaches A's start at
/// t = 3 if it does not wait.
fn late_departure() -> Scenario {
    let mut late = robot("A", (2.0, 5.0), (8.0, 5.0), 0.2, 1.0);
    late.departure = 5.0;
    scenario(
        (0.0, 0.0, 10.0, 10.0),
        Vec::new(),
        vec![late, robot("B", (2.0, 2.0), (2.0, 8.0), 0.2, 1.0)],
    )
}

#[test]
fn a_late_robot_stays_at_its_start_until_its_departure() {
    let scenario = late_departure();
    let result = plan(&scenario).unwrap();
    check_result(&scenario, &result).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (&result.robots[0], &result.robots[1]);
    assert_eq!(
        (a.status, b.status),
        (RobotStatus::Planned, RobotStatus::Planned),
        "{result:?}"
    );
    assert_eq!(a.departure, 5.0);
    assert!(a.trajectory[0].t >= 5.0, "{:?}", a.trajectory);
    assert_eq!(pt(a.trajectory[0].x, a.trajectory[0].y), pt(2.0, 5.0));
    assert!(a.arrival_time.unwrap() >= 5.0 + a.length / 1.0 - 1e-9);
    // B cannot pass A's start before A has left it: it waits or steps aside.
    assert!(b.wait_time.unwrap() > 0.0 || b.length > 6.0 + 1e-9, "{b:?}");

    let mut uncoordinated = scenario.clone();
    uncoordinated.parameters.coordination = Coordination::None;
    let result = plan(&uncoordinated).unwrap();
    let gaps = check_result(&uncoordinated, &result).unwrap_or_else(|e| panic!("{e}"));
    let a = &result.robots[0];
    assert_eq!(a.trajectory[0].t, 5.0);
    assert_eq!(a.arrival_time, Some(11.0));
    assert_eq!(a.wait_time, Some(0.0));
    // B drives through A standing at its start at t = 3.
    assert!(gaps[0].gap < 0.0 && (gaps[0].t - 3.0).abs() < 1e-9, "{gaps:?}");
    assert_eq!(result.summary.conflicts.len(), 1);
}

// ---------------------------------------------------------------------------------------------
// Robots that are not planned
// ---------------------------------------------------------------------------------------------

/// U's goal is inside a closed box: it is unreachable, stays at its start (5, 2), and P, whose
/// straight route runs through that start, keeps clear of it (as does the checker's parked U).
#[test]
fn an_unreachable_robot_stays_at_its_start_and_is_avoided() {
    let walls = vec![
        rectangle("box-s", 6.0, 6.0, 9.0, 6.3),
        rectangle("box-n", 6.0, 8.7, 9.0, 9.0),
        rectangle("box-w", 6.0, 6.0, 6.3, 9.0),
        rectangle("box-e", 8.7, 6.0, 9.0, 9.0),
    ];
    for coordination in [
        Coordination::Reservations,
        Coordination::Penalty,
        Coordination::None,
    ] {
        let mut s = scenario(
            (0.0, 0.0, 10.0, 10.0),
            walls.clone(),
            vec![
                robot("U", (5.0, 2.0), (7.5, 7.5), 0.2, 1.0),
                robot("P", (2.0, 2.0), (8.0, 2.0), 0.2, 1.0),
            ],
        );
        s.parameters.coordination = coordination;
        let result = plan(&s).unwrap();
        let gaps = check_result(&s, &result).unwrap_or_else(|e| panic!("{coordination:?}: {e}"));
        let (u, p) = (&result.robots[0], &result.robots[1]);
        assert_eq!(u.status, RobotStatus::Unreachable, "{coordination:?}");
        assert!(u.reason.is_some());
        assert_eq!(result.summary.unreachable, 1);
        if coordination == Coordination::Reservations {
            assert_eq!(p.status, RobotStatus::Planned, "{coordination:?}: {:?}", p.reason);
            assert!(gaps[0].gap >= 0.1 - GAP_TOLERANCE, "{gaps:?}");
        } else {
            // Straight through U's start.
            assert!(gaps[0].gap < 0.0, "{coordination:?}: {gaps:?}");
            assert_eq!(result.summary.conflicts.len(), 1, "{coordination:?}");
        }
    }
}

#[test]
fn a_single_robot_has_no_separation_and_no_lambda2() {
    let s = scenario(
        (0.0, 0.0, 10.0, 10.0),
        Vec::new(),
        vec![robot("A", (1.0, 1.0), (9.0, 9.0), 0.3, 2.0)],
    );
    let result = plan(&s).unwrap();
    check_result(&s, &result).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.summary.min_separation, None);
    assert!(result.summary.conflicts.is_empty());
    assert!(result.lambda2_history.is_empty());
    assert_eq!(result.min_lambda2, None);
    assert!(result.relay_suggestions.is_empty());
}

// ---------------------------------------------------------------------------------------------
// Warehouse fleets at scale
// ---------------------------------------------------------------------------------------------

/// Every pair of a large fleet kept apart by `margin`: the exact closest approach of every pair
/// whose tracks' boxes come within reach (the others cannot conflict), densely sampled for the
/// closest pairs as a cross-check. Returns the pairs in conflict.
fn large_fleet_conflicts(scenario: &Scenario, result: &PlanResult) -> Result<Vec<(usize, usize)>, String> {
    let robots = &scenario.robots;
    let region = Region::from_polygons(&polygons(&scenario.workspace));
    for (robot, plan) in robots.iter().zip(&result.robots) {
        check_robot(&scenario.workspace, &region, robot, plan)?;
    }
    let tracks: Vec<Track> = robots
        .iter()
        .zip(&result.robots)
        .map(|(robot, plan)| Track::of(robot, plan))
        .collect();
    let boxes: Vec<(Point, Point)> = tracks
        .iter()
        .map(|track| {
            track
                .points
                .iter()
                .map(|p| p.1)
                .chain([track.start])
                .fold((pt(f64::MAX, f64::MAX), pt(f64::MIN, f64::MIN)), |(lo, hi), p| {
                    (pt(lo.x.min(p.x), lo.y.min(p.y)), pt(hi.x.max(p.x), hi.y.max(p.y)))
                })
        })
        .collect();
    let margin = scenario.parameters.separation_margin;
    let mut conflicts = Vec::new();
    let mut closest: Vec<(f64, usize, usize)> = Vec::new();
    for i in 0..tracks.len() {
        for j in (i + 1)..tracks.len() {
            let reach = robots[i].radius + robots[j].radius + margin;
            let ((a0, a1), (b0, b1)) = (boxes[i], boxes[j]);
            if a0.x > b1.x + reach || b0.x > a1.x + reach || a0.y > b1.y + reach || b0.y > a1.y + reach {
                continue;
            }
            let gap = exact_approach(&tracks[i], &tracks[j]).distance - robots[i].radius - robots[j].radius;
            if gap < margin - GAP_TOLERANCE {
                conflicts.push((i, j));
            }
            closest.push((gap, i, j));
        }
    }
    closest.sort_by(|a, b| a.0.total_cmp(&b.0));
    for &(gap, i, j) in closest.iter().take(20) {
        let sampled = sampled_distance(&tracks[i], &tracks[j], 0.01) - robots[i].radius - robots[j].radius;
        if sampled < gap - 1e-9 {
            return Err(format!(
                "{} and {}: sampled gap {sampled} below the exact {gap}",
                robots[i].id, robots[j].id
            ));
        }
    }
    Ok(conflicts)
}

/// The built-in warehouse with its goals dealt out again by `seed` (every robot keeps a distinct
/// aisle goal while the generator has enough of them).
fn shuffled_warehouse(columns: usize, rows: usize, robots: usize, seed: u64) -> Scenario {
    let mut scenario = fleetplan::sample_maps::warehouse_scenario(columns, rows, robots);
    let mut goals: Vec<Point> = scenario.robots.iter().map(|robot| robot.goal).collect();
    let mut state = seed | 1;
    for k in (1..goals.len()).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        goals.swap(k, (state % (k as u64 + 1)) as usize);
    }
    for (robot, goal) in scenario.robots.iter_mut().zip(goals) {
        robot.goal = goal;
    }
    // Small floors repeat aisle goals: keep one robot per goal.
    let mut kept: Vec<Point> = Vec::new();
    scenario.robots.retain(|robot| {
        let fresh = kept.iter().all(|&goal| distance(goal, robot.goal) >= 1.0);
        kept.push(robot.goal);
        fresh
    });
    scenario
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    /// Random warehouse fleets of 50-200 robots with the default coordination: every robot is
    /// sound (walls, speed, endpoints), no pair comes closer than r_i + r_j + margin by the
    /// checker above, and the result reports no conflict.
    #[test]
    fn warehouse_fleets_of_fifty_to_two_hundred_robots_keep_apart(
        columns in 12usize..22,
        rows in 8usize..14,
        robots in 50usize..=200,
        seed in any::<u64>(),
    ) {
        let probe = fleetplan::sample_maps::warehouse_workspace(columns, rows);
        let capacity = (1.2 * (probe.bounds.max.x + probe.bounds.max.y)) as usize;
        let scenario = shuffled_warehouse(columns, rows, robots.min(capacity), seed);
        prop_assume!(scenario.robots.len() >= 50);
        let result = plan(&scenario).expect("warehouse fleets plan");
        let conflicts = large_fleet_conflicts(&scenario, &result).map_err(TestCaseError::fail)?;
        prop_assert!(conflicts.is_empty(), "{} robots: pairs in conflict {:?}", scenario.robots.len(), conflicts);
        prop_assert!(result.summary.conflicts.is_empty());
        prop_assert!(result.summary.planned + result.summary.failed + result.summary.unreachable == scenario.robots.len());
    }
}

/// Starts and goals exactly at the radius from obstacles (flat edges, a corner's arc, a 1 mm
/// wall) lie inside the conservative configuration space; coordinated fleets still plan every
/// robot from its true start to its true goal, clear of the original obstacles and of each other.
#[test]
fn coordinated_robots_touching_obstacles_at_the_radius_keep_clear_and_apart() {
    let r = 0.625;
    let obstacles = vec![
        rectangle("A", 4.0, 4.0, 6.0, 6.0),
        rectangle("W", 8.0, 2.0, 8.001, 8.0),
    ];
    let robots = vec![
        robot("L", (4.0 - r, 5.0), (11.0, 5.0), r, 1.0),
        robot("T", (5.0, 6.0 + r), (5.0, 1.0), r, 1.0),
        robot("W", (8.0 - r, 5.0), (1.0, 5.0), r, 1.0),
        robot("C", (6.375, 6.5), (1.0, 9.0), r, 1.0),
        robot("E", (10.0, 8.0), (8.0005, 8.0 + r), r, 1.0),
    ];
    let originals: Vec<Vec<Point>> = obstacles.iter().map(|o| o.vertices.clone()).collect();
    for coordination in [Coordination::Reservations, Coordination::Ccbs] {
        for algorithm in Algorithm::ALL {
            // CCBS's 200 ms budget does not cover five robots this close in a debug build; the two
            // meeting head-on around A remain.
            let fleet = match coordination {
                Coordination::Ccbs => vec![robots[0].clone(), robots[2].clone()],
                _ => robots.clone(),
            };
            let mut s = scenario((0.0, 0.0, 12.0, 10.0), obstacles.clone(), fleet);
            s.algorithm = algorithm;
            s.parameters.coordination = coordination;
            let label = format!("{coordination:?} {algorithm:?}");
            let result = plan(&s).unwrap_or_else(|e| panic!("{label}: {e}"));
            let gaps = check_result(&s, &result).unwrap_or_else(|e| panic!("{label}: {e}"));
            assert_eq!(
                result.summary.planned,
                s.robots.len(),
                "{label}: {:?}",
                result.robots.iter().map(|p| &p.reason).collect::<Vec<_>>()
            );
            assert!(result.summary.conflicts.is_empty(), "{label}");
            let margin = s.parameters.separation_margin;
            assert!(
                gaps.iter().all(|g| g.gap >= margin - GAP_TOLERANCE),
                "{label}: {gaps:?}"
            );
            for (robot, plan) in s.robots.iter().zip(&result.robots) {
                assert_eq!(plan.waypoints.first(), Some(&robot.start), "{label} {}", robot.id);
                assert_eq!(plan.waypoints.last(), Some(&robot.goal), "{label} {}", robot.id);
                let clearance = common::path_clearance(&plan.waypoints, &originals).unwrap();
                assert!(
                    clearance >= r - 1e-9,
                    "{label} {}: clearance {clearance}",
                    robot.id
                );
            }
        }
    }
}
