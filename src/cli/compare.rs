//! The plain-text report of `fleetplan compare`, laid out like the paper's Tables 1–3 and 5–7: one
//! aligned table per measure, a column per planner.

use crate::comparison::{Comparison, ComputationTime, PerAlgorithm, PercentDifferences, RobotComparison};
use crate::result::{CcbsSplitting, CcbsSummary, GraphSize, RobotStatus, Solver};
use crate::scenario::Algorithm;

use super::table::coordination_name;

/// Printed when MRPP comes out shorter, which the paper's tables do not show.
const MRPP_SHORTER_NOTE: &str = "note: negative differences mean MRPP is shorter: on exact visibility \
graphs its uncoordinated paths are the shortest possible, so the paper's ordering (CA/OCA shorter) need \
not appear";

/// The report for `comparison`; `wall_ms` is the whole command's elapsed time in milliseconds.
pub fn compare_report(comparison: &Comparison, wall_ms: f64) -> String {
    let sections = [
        format!(
            "coordination: {}; planners MRPP, CA and OCA on the same scenario\n",
            coordination_name(comparison.coordination)
        ),
        length_section(comparison),
        robot_section("arrival time, s", &comparison.robots, |robot| {
            robot.arrival_time.map(|time| optional(*time))
        }),
        robot_section("min clearance, m", &comparison.robots, |robot| {
            robot.min_clearance.map(|clearance| optional(*clearance))
        }),
        robot_section("graph size, vertices / edges", &comparison.robots, |robot| {
            robot.graph.map(graph_size)
        }),
        fleet_section(comparison),
        timing_section(comparison, wall_ms),
    ];
    let mut out = sections.join("\n");
    if comparison.differences_percent.mrpp_is_shorter() {
        out.push('\n');
        out.push_str(MRPP_SHORTER_NOTE);
        out.push('\n');
    }
    out
}

/// Header cells: `first`, then one column per planner.
fn planner_header(first: &str) -> Vec<String> {
    std::iter::once(first.to_owned())
        .chain(Algorithm::ALL.map(|algorithm| algorithm.name().to_uppercase()))
        .collect()
}

/// A row: `label`, then one cell per planner.
fn planner_row(label: &str, cells: PerAlgorithm<String>) -> Vec<String> {
    let [mrpp, ca, oca] = cells.values().map(String::clone);
    vec![label.to_owned(), mrpp, ca, oca]
}

fn length_section(comparison: &Comparison) -> String {
    let mut header = planner_header("robot");
    header.extend(["MRPP vs CA %", "MRPP vs OCA %", "CA vs OCA %"].map(str::to_owned));
    let mut rows = vec![header];
    for robot in &comparison.robots {
        let lengths = PerAlgorithm::from_fn(|algorithm| length_cell(robot, algorithm));
        let mut row = planner_row(&robot.id, lengths);
        row.extend(difference_cells(&robot.differences_percent));
        rows.push(row);
    }
    rows.push(planner_row(
        "total",
        comparison.total_length.map(|length| format!("{length:.3}")),
    ));
    let mut average = planner_row(
        "average",
        comparison.average_length.map(|length| format!("{length:.3}")),
    );
    average.extend(difference_cells(&comparison.differences_percent));
    rows.push(average);
    format!(
        "path length, m; difference (A - B) / A x 100 of A vs B\n{}",
        aligned(&rows)
    )
}

/// `robot`'s length under `algorithm`, metres, or its status when it was not planned.
fn length_cell(robot: &RobotComparison, algorithm: Algorithm) -> String {
    match robot.length.get(algorithm) {
        Some(length) => format!("{length:.3}"),
        None => status_name(*robot.status.get(algorithm)).to_owned(),
    }
}

fn difference_cells(differences: &PercentDifferences) -> [String; 3] {
    [
        differences.mrpp_vs_ca,
        differences.mrpp_vs_oca,
        differences.ca_vs_oca,
    ]
    .map(|percent| percent.map_or_else(|| "-".to_owned(), |percent| format!("{percent:+.2}")))
}

/// A table titled `title` with one row per robot, its cells given by `cells`.
fn robot_section(
    title: &str,
    robots: &[RobotComparison],
    cells: impl Fn(&RobotComparison) -> PerAlgorithm<String>,
) -> String {
    let mut rows = vec![planner_header("robot")];
    rows.extend(robots.iter().map(|robot| planner_row(&robot.id, cells(robot))));
    format!("{title}\n{}", aligned(&rows))
}

fn fleet_section(comparison: &Comparison) -> String {
    let count = |counts: &PerAlgorithm<usize>| counts.map(usize::to_string);
    let rows = vec![
        planner_header("fleet"),
        planner_row("planned", count(&comparison.planned)),
        planner_row("unreachable", count(&comparison.unreachable)),
        planner_row("failed", count(&comparison.failed)),
        planner_row(
            "makespan s",
            comparison.makespan.map(|makespan| format!("{makespan:.3}")),
        ),
        planner_row(
            "min separation m",
            comparison.min_separation.map(|separation| optional(*separation)),
        ),
        planner_row("conflicts", count(&comparison.conflicts)),
        planner_row(
            "min lambda2",
            comparison.min_lambda2.map(|lambda2| optional(*lambda2)),
        ),
    ];
    let mut rows = rows;
    rows.extend(ccbs_rows(comparison));
    aligned(&rows)
}

/// When conflict-based search ran in any of the runs (`coordination: "ccbs"`, or the CCBS fallback
/// of `reservations`): the sum of arrival times, how many robots it placed (`solver: "ccbs"`),
/// and its expansions and time ("-" for a run where it did not run).
fn ccbs_rows(comparison: &Comparison) -> Vec<Vec<String>> {
    let results = &comparison.results;
    if results
        .values()
        .iter()
        .all(|result| result.summary.ccbs.is_none())
    {
        return Vec::new();
    }
    let ccbs = |cell: fn(&CcbsSummary) -> String| {
        results.map(|result| result.summary.ccbs.as_ref().map_or_else(|| "-".to_owned(), cell))
    };
    vec![
        planner_row(
            "sum of arrivals s",
            results.map(|result| format!("{:.3}", result.summary.sum_of_arrival_times)),
        ),
        planner_row(
            "placed by ccbs",
            results.map(|result| {
                let placed = result
                    .robots
                    .iter()
                    .filter(|robot| robot.solver == Some(Solver::Ccbs))
                    .count();
                placed.to_string()
            }),
        ),
        planner_row("ccbs expansions", ccbs(|stats| stats.expansions.to_string())),
        planner_row("ccbs time ms", ccbs(|stats| format!("{:.3}", stats.time_ms))),
        planner_row(
            "ccbs splitting",
            ccbs(|stats| match stats.splitting {
                CcbsSplitting::AgainstActions => "against actions".to_owned(),
                CcbsSplitting::AgainstPlans => "against plans".to_owned(),
            }),
        ),
    ]
}

fn timing_section(comparison: &Comparison, wall_ms: f64) -> String {
    let timings = &comparison.timings_ms;
    let milliseconds =
        |value: fn(&ComputationTime) -> f64| timings.map(|timing| format!("{:.3}", value(timing)));
    let rows = vec![
        planner_header("computation time, ms"),
        planner_row("graph build", milliseconds(|timing| timing.graph_build)),
        planner_row("search", milliseconds(|timing| timing.search)),
        planner_row("coordination", milliseconds(|timing| timing.coordination)),
        planner_row("total", milliseconds(|timing| timing.total)),
    ];
    format!(
        "{}shared configuration spaces {:.3} ms (built once, not in the totals); whole command {:.1} ms\n",
        aligned(&rows),
        comparison.shared_build_ms,
        wall_ms
    )
}

fn graph_size(size: &GraphSize) -> String {
    format!("{} / {}", size.vertices, size.edges)
}

fn status_name(status: RobotStatus) -> &'static str {
    match status {
        RobotStatus::Planned => "planned",
        RobotStatus::Unreachable => "unreachable",
        RobotStatus::Failed => "failed",
    }
}

fn optional(value: Option<f64>) -> String {
    value.map_or_else(|| "-".to_owned(), |value| format!("{value:.3}"))
}

/// `rows` as text lines: the first column left-aligned, the others (numbers) right-aligned, two
/// spaces apart; rows may be shorter than the widest.
fn aligned(rows: &[Vec<String>]) -> String {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut widths = vec![0; columns];
    for row in rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    for row in rows {
        let mut line = String::new();
        for (column, (cell, width)) in row.iter().zip(&widths).enumerate() {
            let padding = " ".repeat(width - cell.chars().count());
            if column == 0 {
                line.push_str(cell);
                line.push_str(&padding);
            } else {
                line.push_str("  ");
                line.push_str(&padding);
                line.push_str(cell);
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comparison::comparison_of;
    use crate::result::{PlanResult, RobotPlan, Summary, Timings};
    use crate::sample_maps::paper_scenario;

    fn robot_plan(id: &str, length: Option<f64>) -> RobotPlan {
        RobotPlan {
            id: id.to_owned(),
            status: if length.is_some() {
                RobotStatus::Planned
            } else {
                RobotStatus::Unreachable
            },
            waypoints: vec![],
            length: length.unwrap_or(0.0),
            min_clearance: length.map(|_| 0.25),
            departure: 0.0,
            arrival_time: length.map(|length| length / 0.5),
            wait_time: length.map(|_| 0.0),
            trajectory: vec![],
            graph: GraphSize {
                vertices: 12,
                edges: 130,
            },
            refinement_rounds: 0,
            fallback: false,
            candidate_waypoints: vec![],
            reason: None,
            solver: None,
        }
    }

    fn result(algorithm: Algorithm, lengths: [Option<f64>; 2]) -> PlanResult {
        let planned: Vec<f64> = lengths.into_iter().flatten().collect();
        let total: f64 = planned.iter().sum();
        PlanResult {
            algorithm,
            robots: vec![robot_plan("R1", lengths[0]), robot_plan("robot-2", lengths[1])],
            summary: Summary {
                total_length: total,
                average_length: total / planned.len() as f64,
                planned: planned.len(),
                unreachable: 2 - planned.len(),
                makespan: planned
                    .iter()
                    .fold(0.0, |latest, length| f64::max(latest, length / 0.5)),
                min_separation: Some(0.4),
                ..Summary::default()
            },
            min_lambda2: Some(0.75),
            timings_ms: Timings {
                graph_build: 2.0,
                search: 1.0,
                coordination: 0.5,
            },
            ..PlanResult::default()
        }
    }

    fn comparison(ca_first: f64, oca_first: f64) -> Comparison {
        let mut scenario = paper_scenario();
        scenario.robots.truncate(2);
        scenario.robots[1].id = "robot-2".to_owned();
        let results = PerAlgorithm {
            mrpp: result(Algorithm::Mrpp, [Some(10.0), Some(4.0)]),
            ca: result(Algorithm::Ca, [Some(ca_first), None]),
            oca: result(Algorithm::Oca, [Some(oca_first), Some(5.0)]),
        };
        comparison_of(&scenario, results, 1.5)
    }

    fn section<'a>(report: &'a str, title: &str) -> Vec<&'a str> {
        report
            .split("\n\n")
            .find(|section| section.starts_with(title))
            .unwrap_or_else(|| panic!("no section {title} in\n{report}"))
            .lines()
            .collect()
    }

    #[test]
    fn length_table_has_a_column_per_planner_and_the_differences() {
        let report = compare_report(&comparison(11.0, 12.0), 20.0);
        assert!(report.starts_with("coordination: reservations; planners MRPP, CA and OCA"));
        let lines = section(&report, "path length");
        assert_eq!(
            lines[1],
            "robot      MRPP           CA     OCA  MRPP vs CA %  MRPP vs OCA %  CA vs OCA %"
        );
        assert_eq!(
            lines[2],
            "R1       10.000       11.000  12.000        -10.00         -20.00        -9.09"
        );
        assert_eq!(
            lines[3],
            "robot-2   4.000  unreachable   5.000             -         -25.00            -"
        );
        assert_eq!(lines[4], "total    14.000       11.000  17.000");
        assert_eq!(
            lines[5],
            "average   7.000       11.000   8.500        -57.14         -21.43       +22.73"
        );
        assert!(report.ends_with(&format!("{MRPP_SHORTER_NOTE}\n")));
    }

    #[test]
    fn per_robot_fleet_and_timing_tables() {
        let report = compare_report(&comparison(11.0, 12.0), 20.0);
        assert_eq!(
            section(&report, "arrival time, s")[1..],
            [
                "robot      MRPP      CA     OCA",
                "R1       20.000  22.000  24.000",
                "robot-2   8.000       -  10.000"
            ]
        );
        assert_eq!(
            section(&report, "min clearance, m")[3],
            "robot-2  0.250      -  0.250"
        );
        assert_eq!(
            section(&report, "graph size")[2],
            "R1       12 / 130  12 / 130  12 / 130"
        );
        let fleet = section(&report, "fleet");
        assert_eq!(fleet[0], "fleet               MRPP      CA     OCA");
        assert_eq!(fleet[1], "planned                2       1       2");
        assert_eq!(fleet[4], "makespan s        20.000  22.000  24.000");
        assert_eq!(fleet[7], "min lambda2        0.750   0.750   0.750");
        let timings = section(&report, "computation time, ms");
        assert_eq!(timings[4], "total                 3.500  3.500  3.500");
        assert!(timings[5].starts_with("shared configuration spaces 1.500 ms"));
        assert!(timings[5].ends_with("whole command 20.0 ms"));
    }

    #[test]
    fn no_note_when_mrpp_is_not_shorter() {
        let report = compare_report(&comparison(4.0, 3.0), 20.0);
        assert!(!report.contains("note:"), "{report}");
    }
}
