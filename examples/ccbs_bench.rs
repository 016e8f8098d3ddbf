//! CCBS (issue 12) time and expansions on the cases of `tests/ccbs.rs`: the corridor with
//! a pocket (every algorithm, both orders, radii 0.2/0.3/0.35), the one-lane loop, the plus-shaped
//! junction, and the random corridor family (the same deterministic proptest draws as the test,
//! only members where prioritized planning fails), with independent and with equal radii.
//!
//! Run: `cargo run --release --example ccbs_bench` (add `--limit-ms N` to change
//! `ccbs_time_limit_ms` from the default 200 ms for every case).

use fleetplan::geometry::Point;
use fleetplan::planner::plan;
use fleetplan::result::{PlanResult, RobotStatus};
use fleetplan::scenario::{
    Algorithm, Bounds, Coordination, Obstacle, Parameters, Robot, Scenario, Workspace,
};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;

fn rectangle(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
    Obstacle {
        id: id.to_owned(),
        vertices: vec![
            Point::new(x0, y0),
            Point::new(x1, y0),
            Point::new(x1, y1),
            Point::new(x0, y1),
        ],
    }
}

fn robot(id: &str, start: (f64, f64), goal: (f64, f64), radius: f64) -> Robot {
    Robot {
        id: id.to_owned(),
        start: Point::new(start.0, start.1),
        goal: Point::new(goal.0, goal.1),
        radius,
        speed: 1.0,
        departure: 0.0,
    }
}

fn scenario(max: (f64, f64), obstacles: Vec<Obstacle>, robots: Vec<Robot>, limit_ms: u32) -> Scenario {
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: Point::new(0.0, 0.0),
                max: Point::new(max.0, max.1),
            },
            obstacles,
        }
        .into(),
        robots,
        algorithm: Algorithm::Mrpp,
        parameters: Parameters {
            coordination: Coordination::Ccbs,
            separation_margin: 0.05,
            ccbs_time_limit_ms: limit_ms,
            ..Parameters::default()
        },
    }
}

/// A corridor 1 m wide (y 2–3), `length` long, pocket `width` × 2 m below it from `pocket_x`.
fn corridor(length: f64, pocket_x: f64, width: f64, robots: Vec<Robot>, limit_ms: u32) -> Scenario {
    scenario(
        (length, 3.0),
        vec![
            rectangle("left", 0.0, 0.0, pocket_x, 2.0),
            rectangle("right", pocket_x + width, 0.0, length, 2.0),
        ],
        robots,
        limit_ms,
    )
}

fn on_ring(s: f64) -> (f64, f64) {
    let s = s.rem_euclid(16.0);
    match s {
        s if s < 4.0 => (0.5 + s, 0.5),
        s if s < 8.0 => (4.5, 0.5 + (s - 4.0)),
        s if s < 12.0 => (4.5 - (s - 8.0), 4.5),
        s => (0.5, 4.5 - (s - 12.0)),
    }
}

fn one_lane_loop(limit_ms: u32) -> Scenario {
    let s = [1.0, 1.0 + 16.0 / 3.0, 1.0 + 32.0 / 3.0];
    let robots = (0..3)
        .map(|k| robot(&format!("r{k}"), on_ring(s[k]), on_ring(s[(k + 1) % 3]), 0.3))
        .collect();
    scenario(
        (5.0, 5.0),
        vec![rectangle("block", 1.0, 1.0, 4.0, 4.0)],
        robots,
        limit_ms,
    )
}

fn plus_junction(limit_ms: u32) -> Scenario {
    scenario(
        (9.0, 9.0),
        vec![
            rectangle("sw-west", 0.0, 0.0, 2.0, 4.0),
            rectangle("sw-south", 2.0, 0.0, 3.0, 2.0),
            rectangle("sw-east", 3.0, 0.0, 4.0, 4.0),
            rectangle("se", 5.0, 0.0, 9.0, 4.0),
            rectangle("nw", 0.0, 5.0, 4.0, 9.0),
            rectangle("ne", 5.0, 5.0, 9.0, 9.0),
        ],
        vec![
            robot("west", (0.5, 4.5), (8.5, 4.5), 0.3),
            robot("east", (8.5, 4.5), (0.5, 4.5), 0.3),
            robot("south", (4.5, 0.5), (4.5, 8.5), 0.3),
            robot("north", (4.5, 8.5), (4.5, 0.5), 0.3),
        ],
        limit_ms,
    )
}

/// What one CCBS run did.
struct Run {
    solved: bool,
    expansions: usize,
    ms: f64,
    sum: f64,
}

fn run(scenario: &Scenario) -> Run {
    let result: PlanResult = plan(scenario).expect("valid scenario");
    let stats = result.summary.ccbs.expect("ccbs ran");
    Run {
        solved: result.robots.iter().all(|r| r.status == RobotStatus::Planned),
        expansions: stats.expansions,
        ms: stats.time_ms,
        sum: result.summary.sum_of_arrival_times,
    }
}

fn row(name: &str, runs: &[Run]) {
    let solved = runs.iter().filter(|r| r.solved).count();
    let solved_runs: Vec<&Run> = runs.iter().filter(|r| r.solved).collect();
    let median = |mut values: Vec<f64>| {
        if values.is_empty() {
            return f64::NAN;
        }
        values.sort_by(f64::total_cmp);
        values[values.len() / 2]
    };
    let max = |values: Vec<f64>| values.into_iter().fold(f64::NAN, f64::max);
    let expansions = |runs: &[&Run]| runs.iter().map(|r| r.expansions as f64).collect::<Vec<_>>();
    let ms = |runs: &[&Run]| runs.iter().map(|r| r.ms).collect::<Vec<_>>();
    let all: Vec<&Run> = runs.iter().collect();
    println!(
        "| {name} | {solved} / {} | {:.0} | {:.0} | {:.2} | {:.2} | {:.0} | {:.1} |",
        runs.len(),
        median(expansions(&solved_runs)),
        max(expansions(&solved_runs)),
        median(ms(&solved_runs)),
        max(ms(&solved_runs)),
        max(expansions(&all)),
        max(ms(&all)),
    );
}

#[derive(Debug, Clone, Copy)]
struct Member {
    length: f64,
    pocket_x: f64,
    width: f64,
    radii: (f64, f64),
    west_first: bool,
}

/// The strategy of `tests/ccbs.rs` (`corridor_strategy`), same deterministic seed.
fn family(equal_radii: bool, cases: usize, limit_ms: u32) -> Vec<Run> {
    use proptest::prelude::any;
    let strategy = (
        8.0..14.0f64,
        0.0..1.0f64,
        0.9..1.3f64,
        0.2..=0.35f64,
        0.2..=0.35f64,
        any::<bool>(),
    )
        .prop_map(|(length, at, width, ra, rb, west_first)| Member {
            length,
            pocket_x: 1.5 + at * (length - 3.0 - width),
            width,
            radii: (ra, rb),
            west_first,
        });
    let mut runner = TestRunner::deterministic();
    let mut runs = Vec::new();
    while runs.len() < cases {
        let mut member = strategy.new_tree(&mut runner).unwrap().current();
        if equal_radii {
            member.radii.1 = member.radii.0;
        }
        let east = robot("a", (0.5, 2.5), (member.length - 0.5, 2.5), member.radii.0);
        let west = robot("b", (member.length - 0.5, 2.5), (0.5, 2.5), member.radii.1);
        let robots = if member.west_first {
            vec![east, west]
        } else {
            vec![west, east]
        };
        let mut scenario = corridor(member.length, member.pocket_x, member.width, robots, limit_ms);
        scenario.parameters.coordination = Coordination::Reservations;
        if plan(&scenario).unwrap().summary.ccbs.is_none() {
            continue; // prioritized planning solved it: not a member of the family
        }
        scenario.parameters.coordination = Coordination::Ccbs;
        runs.push(run(&scenario));
    }
    runs
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let limit_ms = args
        .iter()
        .position(|a| a == "--limit-ms")
        .and_then(|i| args.get(i + 1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(Parameters::default().ccbs_time_limit_ms);
    println!("ccbs_time_limit_ms {limit_ms}; expansions and ms of the solved runs (median, max), then max over all runs");
    println!();
    println!("| case | solved | expansions median | expansions max | ms median | ms max | expansions max (all) | ms max (all) |");
    println!("|---|---|---|---|---|---|---|---|");
    for algorithm in Algorithm::ALL {
        let mut runs = Vec::new();
        for radius in [0.2, 0.3, 0.35] {
            let east = robot("a", (0.5, 2.5), (9.5, 2.5), radius);
            let west = robot("b", (9.5, 2.5), (0.5, 2.5), radius);
            for robots in [vec![east.clone(), west.clone()], vec![west, east]] {
                let mut scenario = corridor(10.0, 4.5, 1.0, robots, limit_ms);
                scenario.algorithm = algorithm;
                runs.push(run(&scenario));
            }
        }
        row(
            &format!("issue corridor, {} (3 radii x 2 orders)", algorithm.name()),
            &runs,
        );
    }
    let goal_on_start = corridor(
        10.0,
        4.5,
        1.0,
        vec![
            robot("a", (0.5, 2.5), (9.5, 2.5), 0.3),
            robot("b", (9.5, 2.5), (3.0, 2.5), 0.3),
        ],
        limit_ms,
    );
    row("goal on the other's start, mrpp", &[run(&goal_on_start)]);
    let ring = run(&one_lane_loop(limit_ms));
    println!("  (loop: sum of arrivals {:.3} s)", ring.sum);
    row("one-lane loop, 3 robots rotating", &[ring]);
    row(
        "plus junction with a pocket, 4 robots",
        &[run(&plus_junction(limit_ms))],
    );
    row("random corridors, equal radii (20)", &family(true, 20, limit_ms));
    row(
        "random corridors, radii 0.2-0.35 (20)",
        &family(false, 20, limit_ms),
    );
}
