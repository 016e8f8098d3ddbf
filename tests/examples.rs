//! The committed scenario files in `examples/` are exactly what the generators print, parse, and
//! plan.

use std::path::{Path, PathBuf};

use fleetplan::cli::to_pretty_json;
use fleetplan::cli::{example_scenario, ExampleName, WarehouseSize};
use fleetplan::decode::parse_scenario;
use fleetplan::planner::plan;
use fleetplan::result::RobotStatus;
use fleetplan::scenario::{Algorithm, Coordination, Scenario};

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
}

/// Every scenario file in `examples/`, sorted.
fn example_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(examples_dir())
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|extension| extension == "json"))
        .collect();
    files.sort();
    files
}

fn read_example(path: &Path) -> Scenario {
    let text = std::fs::read_to_string(path).unwrap();
    parse_scenario(&text).unwrap_or_else(|error| panic!("{}: {error}", path.display()))
}

fn assert_committed_file_is_generated(file: &str, name: ExampleName, command: &str) {
    let committed = std::fs::read_to_string(examples_dir().join(file)).unwrap();
    let generated = to_pretty_json(&example_scenario(name, WarehouseSize::DEFAULT)).unwrap();
    assert!(
        committed == generated,
        "examples/{file} differs from the generator; regenerate it with `{command}`"
    );
}

#[test]
fn paper_json_is_the_paper_generator_output() {
    assert_committed_file_is_generated(
        "paper.json",
        ExampleName::Paper,
        "cargo run -- example paper --out examples/paper.json",
    );
}

#[test]
fn warehouse_json_is_the_500_rack_generator_output() {
    assert_committed_file_is_generated(
        "warehouse-500.json",
        ExampleName::Warehouse,
        "cargo run -- example warehouse --out examples/warehouse-500.json",
    );
}

#[test]
fn every_example_parses_and_the_samples_have_their_promised_size() {
    let files = example_files();
    assert!(files.len() >= 2);
    for path in &files {
        assert!(!read_example(path).robots.is_empty(), "{}", path.display());
    }

    let paper = read_example(&examples_dir().join("paper.json"));
    assert_eq!(paper.workspace.bounds.max.x - paper.workspace.bounds.min.x, 10.0);
    assert_eq!(paper.workspace.bounds.max.y - paper.workspace.bounds.min.y, 9.0);
    assert_eq!(paper.workspace.obstacles.len(), 13);
    assert_eq!(paper.robots.len(), 5);

    let warehouse = read_example(&examples_dir().join("warehouse-500.json"));
    assert!(warehouse.workspace.obstacles.len() >= 500);
}

#[test]
fn every_example_plans_every_robot_with_every_algorithm_and_mrpp_is_shortest() {
    for path in example_files() {
        let file = path.display();
        let mut scenario = read_example(&path);
        // Independent paths: MRPP's are the shortest possible; coordinated ones may detour.
        scenario.parameters.coordination = Coordination::None;
        let mut lengths = Vec::new();
        for algorithm in Algorithm::ALL {
            scenario.algorithm = algorithm;
            let result = plan(&scenario).unwrap_or_else(|error| panic!("{file} {algorithm:?}: {error}"));
            assert_eq!(result.algorithm, algorithm);
            assert_eq!(result.summary.unreachable, 0, "{file} {algorithm:?}");
            assert!(
                result
                    .robots
                    .iter()
                    .all(|robot| robot.status == RobotStatus::Planned),
                "{file} {algorithm:?}"
            );
            lengths.push(
                result
                    .robots
                    .iter()
                    .map(|robot| robot.length)
                    .collect::<Vec<f64>>(),
            );
        }
        for (robot, &shortest) in lengths[0].iter().enumerate() {
            for (algorithm, other) in Algorithm::ALL.iter().zip(&lengths).skip(1) {
                assert!(
                    shortest <= other[robot] * (1.0 + 1e-9),
                    "{file} robot {robot}: MRPP {shortest} m longer than {algorithm:?} {} m",
                    other[robot]
                );
            }
        }
    }
}

#[test]
fn the_paper_example_is_reserved_without_conflicts_by_every_algorithm() {
    let mut scenario = read_example(&examples_dir().join("paper.json"));
    assert_eq!(scenario.parameters.coordination, Coordination::Reservations);
    for algorithm in Algorithm::ALL {
        scenario.algorithm = algorithm;
        let result = plan(&scenario).unwrap();
        assert_eq!(result.summary.planned, 5, "{algorithm:?}");
        assert!(result.summary.conflicts.is_empty(), "{algorithm:?}");
        let separation = result.summary.min_separation.unwrap();
        assert!(
            separation >= scenario.parameters.separation_margin - 1e-6,
            "{algorithm:?}"
        );
    }
}
