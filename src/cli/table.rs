//! The plain-text report of `fleetplan plan`: one row per robot, then the fleet summary and timings.

use crate::result::{PlanResult, RobotPlan, RobotStatus};
use crate::scenario::Coordination;

const HEADERS: [&str; 8] = [
    "robot",
    "status",
    "length m",
    "min clearance m",
    "arrival s",
    "wait s",
    "refinement rounds",
    "fallback",
];
/// Columns whose cells are right-aligned (numbers).
const NUMERIC: [bool; 8] = [false, false, true, true, true, true, true, false];

/// The report for `result`; `wall_ms` is the whole command's elapsed time in milliseconds
/// (reading, planning, drawing and writing).
pub fn plan_report(result: &PlanResult, wall_ms: f64) -> String {
    let rows: Vec<[String; 8]> = result.robots.iter().map(robot_row).collect();
    let mut widths = HEADERS.map(|header| header.chars().count());
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }

    let mut out = format!(
        "algorithm: {}, coordination: {}\n",
        result.algorithm.name(),
        coordination_name(result.coordination)
    );
    push_row(&mut out, &HEADERS.map(str::to_owned), &widths);
    for row in &rows {
        push_row(&mut out, row, &widths);
    }
    for robot in &result.robots {
        if let Some(reason) = &robot.reason {
            out.push_str(&format!("{}: {reason}\n", robot.id));
        }
    }
    let summary = &result.summary;
    out.push_str(&format!(
        "summary: {} planned, {} unreachable; total length {} m, average {} m\n",
        summary.planned,
        summary.unreachable,
        fixed(summary.total_length),
        fixed(summary.average_length)
    ));
    let sequence = if summary.sequence.is_empty() {
        "- (no robot planned)".to_owned()
    } else {
        summary.sequence.join(" ")
    };
    out.push_str(&format!(
        "fleet: makespan {} s, sum of arrival times {} s, {} failed, {} restarts; sequence {sequence}\n",
        fixed(summary.makespan),
        fixed(summary.sum_of_arrival_times),
        summary.failed,
        summary.restarts,
    ));
    let spans = result.lambda2_below_minimum.len();
    out.push_str(&format!(
        "separation: min {}, {} conflicts; min lambda2 {}, {spans} {} below lambda_min\n",
        summary.min_separation.map_or_else(
            || "- (fewer than two robots)".to_owned(),
            |gap| format!("{} m", fixed(gap))
        ),
        summary.conflicts.len(),
        optional(result.min_lambda2),
        if spans == 1 { "span" } else { "spans" }
    ));
    for conflict in &summary.conflicts {
        out.push_str(&format!(
            "conflict: {} and {} at t = {} s, gap {} m < {} m\n",
            conflict.robots[0],
            conflict.robots[1],
            fixed(conflict.t),
            fixed(conflict.separation),
            fixed(conflict.required)
        ));
    }
    out.push_str(&format!(
        "timings: graph build {:.3} ms, search {:.3} ms, coordination {:.3} ms; whole command {:.1} ms\n",
        result.timings_ms.graph_build, result.timings_ms.search, result.timings_ms.coordination, wall_ms
    ));
    out
}

/// The scenario spelling of a coordination mode.
pub fn coordination_name(coordination: Coordination) -> &'static str {
    match coordination {
        Coordination::Reservations => "reservations",
        Coordination::Penalty => "penalty",
        Coordination::None => "none",
        Coordination::Ccbs => "ccbs",
    }
}

fn robot_row(robot: &RobotPlan) -> [String; 8] {
    let planned = robot.status == RobotStatus::Planned;
    [
        robot.id.clone(),
        match robot.status {
            RobotStatus::Planned => "planned".to_owned(),
            RobotStatus::Unreachable => "unreachable".to_owned(),
            RobotStatus::Failed => "failed".to_owned(),
        },
        if planned {
            fixed(robot.length)
        } else {
            "-".to_owned()
        },
        optional(robot.min_clearance),
        optional(robot.arrival_time),
        optional(robot.wait_time),
        robot.refinement_rounds.to_string(),
        if robot.fallback { "yes" } else { "no" }.to_owned(),
    ]
}

fn optional(value: Option<f64>) -> String {
    value.map_or_else(|| "-".to_owned(), fixed)
}

/// `value` with three decimals; a value that rounds to zero prints as `0.000`, never `-0.000`
/// (λ2 of a split team comes out as −1e-17, a gap of touching discs as −0.0).
fn fixed(value: f64) -> String {
    let text = format!("{value:.3}");
    match text.strip_prefix('-') {
        Some(magnitude) if magnitude.bytes().all(|byte| byte == b'0' || byte == b'.') => magnitude.to_owned(),
        _ => text,
    }
}

fn push_row(out: &mut String, cells: &[String; 8], widths: &[usize; 8]) {
    let mut line = String::new();
    for (column, cell) in cells.iter().enumerate() {
        if column > 0 {
            line.push_str("  ");
        }
        let padding = " ".repeat(widths[column] - cell.chars().count());
        if NUMERIC[column] {
            line.push_str(&padding);
            line.push_str(cell);
        } else {
            line.push_str(cell);
            line.push_str(&padding);
        }
    }
    out.push_str(line.trim_end());
    out.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point;
    use crate::result::{GraphSize, Summary, Timings};
    use crate::scenario::Algorithm;

    fn plan(id: &str, status: RobotStatus) -> RobotPlan {
        let planned = status == RobotStatus::Planned;
        RobotPlan {
            id: id.to_owned(),
            status,
            waypoints: if planned {
                vec![Point::new(0.0, 0.0), Point::new(3.0, 4.0)]
            } else {
                vec![]
            },
            length: if planned { 5.0 } else { 0.0 },
            min_clearance: planned.then_some(0.25),
            departure: 0.0,
            arrival_time: planned.then_some(2.5),
            wait_time: planned.then_some(0.0),
            trajectory: vec![],
            graph: GraphSize::default(),
            refinement_rounds: 1,
            fallback: !planned,
            candidate_waypoints: vec![],
            reason: (!planned).then(|| "goal enclosed by obstacles".to_owned()),
            solver: None,
        }
    }

    #[test]
    fn report_has_a_row_per_robot_and_the_summary() {
        let result = PlanResult {
            algorithm: Algorithm::Ca,
            robots: vec![
                plan("R1", RobotStatus::Planned),
                plan("robot-two", RobotStatus::Unreachable),
            ],
            summary: Summary {
                total_length: 5.0,
                average_length: 5.0,
                planned: 1,
                unreachable: 1,
                makespan: 2.5,
                sum_of_arrival_times: 2.5,
                sequence: vec!["R1".to_owned()],
                min_separation: Some(1.5),
                ..Summary::default()
            },
            timings_ms: Timings {
                graph_build: 1.25,
                search: 0.5,
                coordination: 0.25,
            },
            ..PlanResult::default()
        };
        let report = plan_report(&result, 12.0);
        let lines: Vec<&str> = report.lines().collect();
        assert_eq!(lines[0], "algorithm: ca, coordination: reservations");
        assert!(lines[1].starts_with("robot      status       length m  min clearance m"));
        assert_eq!(
            lines[2],
            "R1         planned         5.000            0.250      2.500   0.000                  1  no"
        );
        assert!(lines[3].starts_with("robot-two  unreachable         -                -          -"));
        assert!(lines[3].ends_with("1  yes"));
        assert_eq!(lines[4], "robot-two: goal enclosed by obstacles");
        assert!(lines[5].contains("1 planned, 1 unreachable; total length 5.000 m, average 5.000 m"));
        assert!(lines[6].contains("makespan 2.500 s, sum of arrival times 2.500 s, 0 failed, 0 restarts"));
        assert!(lines[6].ends_with("sequence R1"));
        assert!(
            lines[7].contains("min 1.500 m, 0 conflicts; min lambda2 -"),
            "{}",
            lines[7]
        );
        assert!(lines[8].contains("graph build 1.250 ms, search 0.500 ms, coordination 0.250 ms"));
    }

    #[test]
    fn a_fleet_where_every_robot_failed_prints_no_negative_zero_and_says_the_sequence_is_empty() {
        let result = PlanResult {
            robots: vec![plan("R1", RobotStatus::Failed), plan("R2", RobotStatus::Failed)],
            summary: Summary {
                failed: 2,
                min_separation: Some(-0.0),
                ..Summary::default()
            },
            min_lambda2: Some(-1.2e-17),
            ..PlanResult::default()
        };
        let report = plan_report(&result, 1.0);
        assert!(!report.contains("-0.000"), "{report}");
        assert!(
            report.contains("separation: min 0.000 m, 0 conflicts; min lambda2 0.000,"),
            "{report}"
        );
        assert!(
            report.contains("2 failed, 0 restarts; sequence - (no robot planned)\n"),
            "{report}"
        );
    }

    #[test]
    fn negative_values_keep_their_sign() {
        assert_eq!(fixed(-0.0004), "0.000");
        assert_eq!(fixed(-0.0006), "-0.001");
        assert_eq!(fixed(-2.5), "-2.500");
        assert_eq!(fixed(0.0), "0.000");
    }
}
