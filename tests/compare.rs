//! `fleetplan compare` run as a user would, on the committed paper example.

use std::path::PathBuf;

mod binary;
mod common;
mod fleet_check;

use binary::{fleetplan, text};
use fleetplan::comparison::Comparison;
use fleetplan::decode::parse_scenario;
use fleetplan::planner::plan;
use fleetplan::scenario::{Algorithm, Scenario};

fn paper_path() -> PathBuf {
    binary::example("paper.json")
}

fn paper_scenario() -> Scenario {
    parse_scenario(&std::fs::read_to_string(paper_path()).unwrap()).unwrap()
}

#[test]
fn compares_the_paper_example_into_tables_json_and_svg() {
    let directory = tempfile::tempdir().unwrap();
    let out = directory.path().join("compare.json");
    let svg = directory.path().join("compare.svg");
    let output = fleetplan(&[
        "compare",
        paper_path().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let stdout = text(&output.stdout);
    assert!(
        output.status.success(),
        "stdout: {stdout}\nstderr: {}",
        text(&output.stderr)
    );
    let header = stdout
        .lines()
        .find(|line| line.starts_with("robot") && line.contains("MRPP vs CA %"))
        .unwrap_or_else(|| panic!("no length table header in\n{stdout}"));
    for column in ["MRPP", "CA", "OCA", "MRPP vs OCA %", "CA vs OCA %"] {
        assert!(header.contains(column), "{header}");
    }
    let average = stdout
        .lines()
        .find(|line| line.starts_with("average"))
        .unwrap_or_else(|| panic!("no average row in\n{stdout}"));
    assert_eq!(average.split_whitespace().count(), 7, "{average}");
    for section in [
        "arrival time, s",
        "min clearance, m",
        "graph size",
        "computation time, ms",
    ] {
        assert!(stdout.contains(section), "{section} missing from\n{stdout}");
    }

    let comparison: Comparison = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let scenario = paper_scenario();
    assert_eq!(comparison.robots.len(), scenario.robots.len());
    for algorithm in Algorithm::ALL {
        let direct = plan(&Scenario {
            algorithm,
            ..scenario.clone()
        })
        .unwrap();
        assert_eq!(comparison.results.get(algorithm).algorithm, algorithm);
        for (robot, plan) in comparison.robots.iter().zip(&direct.robots) {
            assert_eq!(robot.id, plan.id);
            let length = robot.length.get(algorithm).expect("every paper robot is planned");
            assert!(
                (length - plan.length).abs() <= 1e-9,
                "{algorithm:?} {}: {length} vs {}",
                robot.id,
                plan.length
            );
            assert!(stdout.contains(&format!("{length:.3}")), "{length:.3} missing");
        }
    }
    let negative = comparison.differences_percent.mrpp_vs_ca.unwrap() < 0.0
        || comparison.differences_percent.mrpp_vs_oca.unwrap() < 0.0;
    assert_eq!(
        stdout.contains("note: negative differences mean MRPP is shorter"),
        negative
    );

    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg"));
    assert_eq!(drawing.matches("<svg class=\"panel\"").count(), 3);
    for algorithm in ["mrpp", "ca", "oca"] {
        assert!(drawing.contains(&format!("data-algorithm=\"{algorithm}\"")));
    }
    assert_eq!(drawing.matches("<polyline class=\"path\"").count(), 15);
}

#[test]
fn json_on_standard_output() {
    let output = fleetplan(&["compare", paper_path().to_str().unwrap(), "--format", "json"]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let comparison: Comparison = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(comparison.planned.oca, 5);
}

#[test]
fn invalid_scenario_exits_with_two_and_names_the_field() {
    let directory = tempfile::tempdir().unwrap();
    let original = std::fs::read_to_string(paper_path()).unwrap();
    let first_robot = r#"{"id": "R1", "start": [0.4, 0.4], "goal": [9.5, 8.5], "radius": 0.2, "speed": 1.0}"#;
    assert!(original.contains(first_robot));
    let negative_radius = directory.path().join("negative-radius.json");
    std::fs::write(
        &negative_radius,
        original.replace(first_robot, &first_robot.replace("0.2,", "-0.2,")),
    )
    .unwrap();
    let output = fleetplan(&["compare", negative_radius.to_str().unwrap()]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.matches("robots[0].radius").count(), 1, "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
}

/// The issue 12 corridor (1 m wide, a pocket below its middle) with two robots swapping ends, as
/// a scenario file with `coordination: "ccbs"`.
fn ccbs_corridor() -> Scenario {
    let json = serde_json::json!({
        "workspace": {
            "bounds": {"min": [0.0, 0.0], "max": [10.0, 3.0]},
            "obstacles": [
                {"id": "left", "vertices": [[0.0, 0.0], [4.5, 0.0], [4.5, 2.0], [0.0, 2.0]]},
                {"id": "right", "vertices": [[5.5, 0.0], [10.0, 0.0], [10.0, 2.0], [5.5, 2.0]]}
            ]
        },
        "robots": [
            {"id": "a", "start": [0.5, 2.5], "goal": [9.5, 2.5], "radius": 0.3, "speed": 1.0},
            {"id": "b", "start": [9.5, 2.5], "goal": [0.5, 2.5], "radius": 0.3, "speed": 1.0}
        ],
        "algorithm": "mrpp",
        "parameters": {"coordination": "ccbs", "separation_margin": 0.05}
    });
    parse_scenario(&json.to_string()).unwrap()
}

/// `fleetplan compare` with `coordination: "ccbs"` (issue 12 item 7): all three planners place
/// both robots with CCBS, the runs check out independently, and the table shows the mode, the sum
/// of arrival times, the robots CCBS placed and its expansions.
#[test]
fn compares_with_ccbs_coordination_and_shows_it() {
    let directory = tempfile::tempdir().unwrap();
    let scenario_path = directory.path().join("corridor.json");
    let scenario = ccbs_corridor();
    std::fs::write(&scenario_path, serde_json::to_string(&scenario).unwrap()).unwrap();
    let out = directory.path().join("compare.json");
    let output = fleetplan(&[
        "compare",
        scenario_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = text(&output.stdout);
    assert!(
        output.status.success(),
        "stdout: {stdout}\nstderr: {}",
        text(&output.stderr)
    );
    assert!(stdout.contains("coordination: ccbs;"), "{stdout}");
    let row = |label: &str| {
        stdout
            .lines()
            .find(|line| line.starts_with(label))
            .unwrap_or_else(|| panic!("no {label} row in\n{stdout}"))
            .split_whitespace()
            .skip(label.split_whitespace().count())
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    assert_eq!(row("placed by ccbs"), ["2", "2", "2"], "{stdout}");
    assert_eq!(row("planned"), ["2", "2", "2"], "{stdout}");
    let comparison: Comparison = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(comparison.coordination, fleetplan::scenario::Coordination::Ccbs);
    let sums = row("sum of arrivals s");
    let expansions = row("ccbs expansions");
    for (k, algorithm) in Algorithm::ALL.into_iter().enumerate() {
        let result = comparison.results.get(algorithm);
        let scenario = Scenario {
            algorithm,
            ..scenario.clone()
        };
        fleet_check::check_result(&scenario, result).unwrap_or_else(|e| panic!("{algorithm:?}: {e}"));
        assert_eq!(
            result.summary.objective,
            fleetplan::result::Objective::SumOfArrivalTimes
        );
        assert_eq!(sums[k], format!("{:.3}", result.summary.sum_of_arrival_times));
        let stats = result.summary.ccbs.expect("ccbs ran");
        assert_eq!(expansions[k], stats.expansions.to_string());
        for robot in &result.robots {
            assert_eq!(robot.solver, Some(fleetplan::result::Solver::Ccbs));
        }
    }
}

/// Without CCBS in any run the table has no CCBS rows.
#[test]
fn the_paper_comparison_has_no_ccbs_rows() {
    let output = fleetplan(&["compare", paper_path().to_str().unwrap()]);
    let stdout = text(&output.stdout);
    assert!(output.status.success());
    assert!(!stdout.contains("placed by ccbs"), "{stdout}");
}
