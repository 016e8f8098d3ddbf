//! Whole coordinated fleet plans on a warm cache (configuration spaces and visibility graphs built
//! beforehand, as the service's cache holds them, and the map validated once, as when it was
//! registered): the paper map and warehouses of 500 and 2,000
//! racks, every robot checked for separation by a checker written here (exact closest approach
//! per common linear piece of two piecewise-linear tracks), then a scaling run over fleet sizes on
//! the 2,000-rack map with its growth and a curve drawn into an SVG file.
//!
//! Run: `cargo run --release --example fleet_scaling -- [--quick] [--svg docs/fleet_scaling.svg]`;
//! `--only N` plans N robots on the 2,000-rack map once, `--only paper` the paper map 2,000 times
//! (both for profiling).

use std::time::Instant;

use clap::Parser;

use fleetplan::geometry::Point;
use fleetplan::planner::{plan_with, PlanOptions, RequestSpaces};
use fleetplan::result::{PlanResult, RobotStatus, Solver};
use fleetplan::sample_maps::{paper_scenario, warehouse_scenario};
use fleetplan::scenario::{Algorithm, Scenario};
use fleetplan::validate::validate_fleet;

/// A robot's centre over time: parked at its first point before it, linear between points,
/// parked at its last point after it.
struct Track {
    points: Vec<(f64, Point)>,
}

impl Track {
    fn position(&self, t: f64) -> Point {
        let points = &self.points;
        if t <= points[0].0 {
            return points[0].1;
        }
        for pair in points.windows(2) {
            let ((t0, a), (t1, b)) = (pair[0], pair[1]);
            if t <= t1 {
                if t1 <= t0 {
                    return b;
                }
                return a + (b - a) * ((t - t0) / (t1 - t0));
            }
        }
        points[points.len() - 1].1
    }
}

/// Smallest centre distance of two tracks over all time, metres: the union of their event times
/// cuts time into pieces where both move linearly; the closest approach of each is closed form.
fn closest(a: &Track, b: &Track) -> f64 {
    let mut times: Vec<f64> = a.points.iter().chain(&b.points).map(|p| p.0).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut best = (a.position(times[0]) - b.position(times[0])).norm();
    for pair in times.windows(2) {
        let (t0, t1) = (pair[0], pair[1]);
        let d0 = a.position(t0) - b.position(t0);
        let d1 = a.position(t1) - b.position(t1);
        let velocity = d1 - d0;
        let s = if velocity.norm_squared() > 0.0 {
            (-d0.dot(&velocity) / velocity.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min((d0 + velocity * s).norm()).min(d1.norm());
    }
    best
}

/// Pairs closer than their radii plus the margin (less 1e-6 m), counted by [`closest`] on every
/// pair whose tracks' bounding boxes come within reach.
fn conflicts(scenario: &Scenario, result: &PlanResult) -> usize {
    let tracks: Vec<Track> = scenario
        .robots
        .iter()
        .zip(&result.robots)
        .map(|(robot, plan)| Track {
            points: if plan.status == RobotStatus::Planned && !plan.trajectory.is_empty() {
                plan.trajectory
                    .iter()
                    .map(|p| (p.t, Point::new(p.x, p.y)))
                    .collect()
            } else {
                vec![(0.0, robot.start)]
            },
        })
        .collect();
    let boxes: Vec<(Point, Point)> = tracks
        .iter()
        .map(|track| {
            track.points.iter().fold(
                (Point::new(f64::MAX, f64::MAX), Point::new(f64::MIN, f64::MIN)),
                |(lo, hi), &(_, p)| {
                    (
                        Point::new(lo.x.min(p.x), lo.y.min(p.y)),
                        Point::new(hi.x.max(p.x), hi.y.max(p.y)),
                    )
                },
            )
        })
        .collect();
    let margin = scenario.parameters.separation_margin;
    let mut count = 0;
    for i in 0..tracks.len() {
        for j in i + 1..tracks.len() {
            let reach = scenario.robots[i].radius + scenario.robots[j].radius + margin;
            let ((lo_a, hi_a), (lo_b, hi_b)) = (boxes[i], boxes[j]);
            if lo_a.x > hi_b.x + reach
                || lo_b.x > hi_a.x + reach
                || lo_a.y > hi_b.y + reach
                || lo_b.y > hi_a.y + reach
            {
                continue;
            }
            if closest(&tracks[i], &tracks[j]) < reach - 1e-6 {
                count += 1;
            }
        }
    }
    count
}

/// One measured row.
struct Row {
    planned: usize,
    failed: usize,
    conflicts: usize,
    /// Fastest whole plan of the repetitions, seconds.
    best: f64,
    coordination_ms: f64,
    /// Robots placed by the CCBS fallback of `reservations` (`solver: "ccbs"`), when it ran, and
    /// its time, ms.
    ccbs: Option<(usize, f64)>,
}

/// Plans `scenario` once to warm the cache, then `repetitions` times as the service plans a
/// request naming a registered map: the workspace was validated once (at registration, here by
/// the first plan), so each plan validates only the fleet and its parameters.
fn measure(scenario: &Scenario, repetitions: usize) -> Row {
    let spaces = RequestSpaces::new();
    let warm = plan_with(scenario, PlanOptions::on(&spaces)).expect("sample scenarios plan");
    let mut best = f64::INFINITY;
    let mut result = warm;
    for _ in 0..repetitions {
        let started = Instant::now();
        validate_fleet(scenario).expect("sample fleets are valid");
        result = plan_with(scenario, PlanOptions::on(&spaces).validated()).expect("sample scenarios plan");
        best = best.min(started.elapsed().as_secs_f64());
    }
    Row {
        planned: result.summary.planned,
        failed: scenario.robots.len() - result.summary.planned,
        conflicts: conflicts(scenario, &result),
        best,
        coordination_ms: result.timings_ms.coordination,
        ccbs: result.summary.ccbs.as_ref().map(|stats| {
            let placed = result
                .robots
                .iter()
                .filter(|robot| robot.solver == Some(Solver::Ccbs))
                .count();
            (placed, stats.time_ms)
        }),
    }
}

fn with_algorithm(scenario: Scenario, algorithm: Algorithm) -> Scenario {
    Scenario {
        algorithm,
        ..scenario
    }
}

fn print_row(name: &str, algorithm: Algorithm, robots: usize, row: &Row) {
    println!(
        "| {name} | {} | {robots} | {} | {} | {} | {:.3} ms | {:.3} ms | {} |",
        algorithm.name(),
        row.planned,
        row.failed,
        row.conflicts,
        row.best * 1e3,
        row.coordination_ms,
        row.ccbs.map_or_else(
            || "not needed".to_owned(),
            |(placed, ms)| format!("placed {placed}, {ms:.1} ms")
        )
    );
}

/// What to measure; `--only` runs one case for profiling.
#[derive(Debug, Parser)]
struct Args {
    /// Fewer repetitions (one per row, 50 of the paper map) and fleet sizes up to 200 only.
    #[arg(long)]
    quick: bool,
    /// Draw the scaling curve into this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<String>,
    /// `paper`: the paper map 2,000 times; a number N: N robots on the 2,000-rack map once.
    #[arg(long, value_name = "paper|N", value_parser = parse_only)]
    only: Option<Only>,
}

#[derive(Debug, Clone, Copy)]
enum Only {
    Paper,
    Robots(usize),
}

fn parse_only(value: &str) -> Result<Only, String> {
    match value {
        "paper" => Ok(Only::Paper),
        number => match number.parse::<usize>() {
            Ok(robots) if robots > 0 => Ok(Only::Robots(robots)),
            _ => Err(format!(
                "expected `paper` or a robot count above 0, got `{number}`"
            )),
        },
    }
}

fn main() {
    let Args { quick, svg, only } = Args::parse();
    if let Some(Only::Paper) = only {
        let repetitions = if quick { 50 } else { 2_000 };
        print_row(
            "paper",
            Algorithm::Mrpp,
            5,
            &measure(&with_algorithm(paper_scenario(), Algorithm::Mrpp), repetitions),
        );
        return;
    }
    if let Some(Only::Robots(robots)) = only {
        let scenario = warehouse_scenario(50, 40, robots);
        print_row("2,000 racks", Algorithm::Mrpp, robots, &measure(&scenario, 1));
        return;
    }
    println!(
        "| scenario | algorithm | robots | planned | failed | conflicts | whole plan (best) | coordination | ccbs fallback |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let rows: Vec<(&str, Scenario, usize)> = vec![
        ("paper", paper_scenario(), 50),
        ("500 racks", warehouse_scenario(25, 20, 50), 3),
        ("500 racks", warehouse_scenario(25, 20, 100), 2),
    ];
    for (name, scenario, repetitions) in rows {
        let robots = scenario.robots.len();
        for algorithm in Algorithm::ALL {
            let scenario = with_algorithm(scenario.clone(), algorithm);
            print_row(
                name,
                algorithm,
                robots,
                &measure(&scenario, if quick { 1 } else { repetitions }),
            );
        }
    }
    let sizes: &[usize] = if quick {
        &[25, 50, 100, 200]
    } else {
        &[25, 50, 100, 200, 400, 500]
    };
    let mut curve = Vec::new();
    for &robots in sizes {
        let scenario = warehouse_scenario(50, 40, robots);
        let row = measure(&scenario, 1);
        print_row("2,000 racks", Algorithm::Mrpp, robots, &row);
        curve.push((robots, row.best));
    }
    println!();
    println!(
        "| robots on 2,000 racks | whole plan | growth from {} robots |",
        curve[0].0
    );
    println!("|---|---|---|");
    for &(robots, seconds) in &curve {
        println!("| {robots} | {:.3} s | {:.1}x |", seconds, seconds / curve[0].1);
    }
    if let Some(path) = svg {
        std::fs::write(&path, draw(&curve)).expect("write the curve");
        eprintln!("curve written to {path}");
    }
}

/// The scaling curve as a small SVG line chart (robots on x, seconds on y, linear axes).
fn draw(curve: &[(usize, f64)]) -> String {
    let (width, height, pad) = (640.0, 360.0, 50.0);
    let max_x = curve.iter().map(|c| c.0).max().unwrap_or(1) as f64;
    let max_y = curve.iter().map(|c| c.1).fold(0.0, f64::max).max(1e-3) * 1.1;
    let x = |r: f64| pad + r / max_x * (width - 2.0 * pad);
    let y = |s: f64| height - pad - s / max_y * (height - 2.0 * pad);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    out += &format!(
        "<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">Coordinated MRPP plan on 2,000 racks (warm cache)</text>\n",
        width / 2.0
    );
    out += &format!(
        "<line x1=\"{pad}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{pad}\" y1=\"{pad}\" x2=\"{pad}\" y2=\"{}\" stroke=\"black\"/>\n",
        height - pad, width - pad, height - pad, height - pad
    );
    for k in 0..=4 {
        let s = max_y * k as f64 / 4.0;
        out += &format!(
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{:.2} s</text>\n",
            pad - 6.0,
            y(s) + 4.0,
            s
        );
    }
    let points: Vec<String> = curve
        .iter()
        .map(|&(r, s)| format!("{:.1},{:.1}", x(r as f64), y(s)))
        .collect();
    out += &format!(
        "<polyline fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"2\" points=\"{}\"/>\n",
        points.join(" ")
    );
    for &(r, s) in curve {
        out += &format!(
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"#1f77b4\"/><text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{r}</text>\n",
            x(r as f64),
            y(s),
            x(r as f64),
            height - pad + 16.0
        );
    }
    out += &format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">robots</text>\n</svg>\n",
        width / 2.0,
        height - 10.0
    );
    out
}
