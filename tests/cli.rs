//! The real `fleetplan` binary, run as a user would.

mod binary;

use binary::{fleetplan, text};
use fleetplan::result::RobotStatus;
use fleetplan::PlanResult;

fn example(name: &str) -> String {
    binary::example(name).display().to_string()
}

#[test]
fn plans_the_paper_example_into_a_json_result_and_an_svg() {
    let directory = tempfile::tempdir().unwrap();
    let out = directory.path().join("result.json");
    let svg = directory.path().join("plan.svg");
    let output = fleetplan(&[
        "plan",
        &example("paper.json"),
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
    assert!(stdout.contains("algorithm: oca"), "{stdout}");
    assert!(stdout.contains("summary: 5 planned, 0 unreachable"), "{stdout}");

    let result: PlanResult = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(result.robots.len(), 5);
    assert!(result
        .robots
        .iter()
        .all(|robot| robot.status == RobotStatus::Planned));
    for robot in &result.robots {
        assert!(stdout.contains(&robot.id), "table lists {}", robot.id);
    }

    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.starts_with("<svg"));
    assert_eq!(drawing.matches("<polyline class=\"path\"").count(), 5);
    assert!(drawing.contains("class=\"inflated-obstacles\""));
    assert!(
        !drawing.contains("class=\"candidate\""),
        "candidates are off by default"
    );
    for robot in &result.robots {
        let entry = format!(
            ">{} · arrival {:.1} s · wait {:.1} s",
            robot.id,
            robot.arrival_time.unwrap(),
            robot.wait_time.unwrap()
        );
        assert!(drawing.contains(&entry), "legend entry {entry}");
    }

    let output = fleetplan(&[
        "plan",
        &example("paper.json"),
        "--svg",
        svg.to_str().unwrap(),
        "--candidates",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.contains("<circle class=\"candidate\""));
}

#[test]
fn algorithm_override_and_json_on_standard_output() {
    let output = fleetplan(&[
        "plan",
        "--example",
        "paper",
        "--algorithm",
        "mrpp",
        "--format",
        "json",
    ]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let result: PlanResult = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(result.algorithm.name(), "mrpp");
    assert_eq!(result.summary.planned, 5);
}

#[test]
fn invalid_scenario_exits_non_zero_and_names_the_field() {
    let directory = tempfile::tempdir().unwrap();
    let original = std::fs::read_to_string(example("paper.json")).unwrap();
    let first_robot = r#"{"id": "R1", "start": [0.4, 0.4], "goal": [9.5, 8.5], "radius": 0.2, "speed": 1.0}"#;
    assert!(original.contains(first_robot));

    let negative_speed = directory.path().join("negative-speed.json");
    std::fs::write(
        &negative_speed,
        original.replace(first_robot, &first_robot.replace("1.0}", "-1.0}")),
    )
    .unwrap();
    let output = fleetplan(&["plan", negative_speed.to_str().unwrap()]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.matches("robots[0].speed").count(), 1, "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");

    let wrong_type = directory.path().join("wrong-type.json");
    std::fs::write(
        &wrong_type,
        original.replace(first_robot, &first_robot.replace("1.0}", "\"fast\"}")),
    )
    .unwrap();
    let output = fleetplan(&["plan", wrong_type.to_str().unwrap()]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("robots[0].speed: invalid type"), "{stderr}");
}

#[test]
fn missing_file_is_a_plain_failure() {
    let output = fleetplan(&["plan", "no/such/scenario.json"]);
    assert_eq!(output.status.code(), Some(1));
    assert!(text(&output.stderr).contains("reading no/such/scenario.json"));
}

#[test]
fn example_command_prints_the_committed_file() {
    let output = fleetplan(&["example", "paper"]);
    assert!(output.status.success());
    assert_eq!(
        text(&output.stdout),
        std::fs::read_to_string(example("paper.json")).unwrap()
    );
}

#[test]
fn example_warehouse_refuses_what_it_cannot_place_naming_the_option() {
    let cases: [(&[&str], &str); 6] = [
        (
            &["example", "warehouse", "--robots", "0"],
            "--robots must be at least 1",
        ),
        (
            &["example", "warehouse", "--robots", "100000"],
            "--robots 100000: a 25 × 20 warehouse",
        ),
        (&["example", "warehouse", "--robots", "406"], "at most 405 robots"),
        (
            &["example", "warehouse", "--columns", "1000000"],
            "--columns: 1000000 × 20 racks exceed",
        ),
        (
            &["example", "warehouse", "--rows", "0"],
            "--rows must be at least 1",
        ),
        (
            &["example", "paper", "--columns", "3"],
            "--columns applies to `example warehouse` only",
        ),
    ];
    for (arguments, expected) in cases {
        let output = fleetplan(arguments);
        let stderr = text(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{arguments:?}: {stderr}");
        assert!(stderr.contains(expected), "{arguments:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{arguments:?}: {stderr}");
        assert!(output.stdout.is_empty(), "{arguments:?} wrote a scenario");
    }
    let output = fleetplan(&[
        "example",
        "warehouse",
        "--columns",
        "3",
        "--rows",
        "2",
        "--robots",
        "100",
    ]);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output.stderr));
    let output = fleetplan(&["example", "warehouse", "--robots", "405"]);
    assert!(output.status.success(), "{}", text(&output.stderr));
}

#[test]
fn a_scenario_file_in_array_form_is_refused() {
    let directory = tempfile::tempdir().unwrap();
    let path = directory.path().join("array.json");
    std::fs::write(
        &path,
        r#"[{"bounds": {"min": [0, 0], "max": [10, 9]}}, [{"id": "R1", "start": [1, 1], "goal": [2, 2]}]]"#,
    )
    .unwrap();
    let output = fleetplan(&["plan", path.to_str().unwrap()]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("invalid type: sequence, expected struct Scenario"),
        "{stderr}"
    );
}

/// A scenario of one star-shaped obstacle with `vertices` corners (radii 40 m and 30 m around
/// (50, 50)) and one robot of radius 0.2 m.
fn star_scenario(vertices: usize) -> String {
    let corners: Vec<String> = (0..vertices)
        .map(|i| {
            let angle = std::f64::consts::TAU * i as f64 / vertices as f64;
            let radius = if i % 2 == 0 { 40.0 } else { 30.0 };
            format!(
                "[{}, {}]",
                50.0 + radius * angle.cos(),
                50.0 + radius * angle.sin()
            )
        })
        .collect();
    format!(
        r#"{{"workspace": {{"bounds": {{"min": [0, 0], "max": [100, 100]}},
            "obstacles": [{{"id": "star", "vertices": [{}]}}]}},
          "robots": [{{"id": "R1", "start": [2, 2], "goal": [98, 98], "radius": 0.2, "speed": 1.0}}]}}"#,
        corners.join(", ")
    )
}

#[test]
fn the_service_limits_apply_on_the_command_line() {
    let directory = tempfile::tempdir().unwrap();
    let star = directory.path().join("star.json");
    std::fs::write(&star, star_scenario(20_000)).unwrap();
    let star = star.to_str().unwrap();

    let output = fleetplan(&["plan", star, "--max-vertices", "1000"]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("workspace.obstacles") && stderr.contains("--max-vertices"),
        "{stderr}"
    );

    let output = fleetplan(&["compare", star, "--max-file-bytes", "1000"]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--max-file-bytes"), "{stderr}");

    let output = fleetplan(&["plan", star, "--memory-mib", "1"]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("memory budget of 1 MiB"), "{stderr}");

    let output = fleetplan(&["plan", &example("paper.json"), "--max-robots", "4"]);
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("robots: 5 robots exceed the limit of 4"),
        "{stderr}"
    );
}
