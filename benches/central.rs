//! CA and OCA benches on the paper-like map: one robot at a time on prepared (cached) spaces, as a
//! service answers once its graph cache is warm, and the full `plan()` of the 5-robot scenario per
//! algorithm, configuration spaces and visibility graphs included.
//!
//! Run: `cargo bench --bench central -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use fleetplan::planner::{plan, plan_robot, PreparedSpace, RobotSpaces};
use fleetplan::sample_maps::paper_scenario;
use fleetplan::scenario::{Algorithm, Scenario};

/// The prepared spaces of every robot of `scenario`, visibility graphs built, as a warm cache
/// would hold them.
fn warm_spaces(scenario: &Scenario) -> Vec<RobotSpaces> {
    let parameters = &scenario.parameters;
    let build = |inflation: f64| {
        let space = PreparedSpace::build(&scenario.workspace, inflation, parameters.arc_segments)
            .expect("the paper map inflates");
        space.visibility_graph();
        Arc::new(space)
    };
    scenario
        .robots
        .iter()
        .map(|robot| RobotSpaces {
            robot: build(robot.radius),
            safety: Some(build(robot.radius + parameters.safety_distance)),
        })
        .collect()
}

fn one_robot(c: &mut Criterion) {
    let scenario = paper_scenario();
    let spaces = warm_spaces(&scenario);
    let mut group = c.benchmark_group("paper_one_robot");
    for algorithm in [Algorithm::Ca, Algorithm::Oca] {
        for (robot, spaces) in scenario.robots.iter().zip(&spaces) {
            let route = plan_robot(robot, algorithm, &scenario.parameters, spaces);
            eprintln!(
                "{} {}: graph {:?}, refinement rounds {}, fallback {}",
                algorithm.name(),
                robot.id,
                route.graph,
                route.refinement_rounds,
                route.fallback
            );
            let name = format!("{}_{}", algorithm.name(), robot.id);
            group.bench_function(name, |b| {
                b.iter(|| plan_robot(black_box(robot), algorithm, &scenario.parameters, spaces))
            });
        }
    }
    group.finish();
}

fn whole_scenario(c: &mut Criterion) {
    let mut group = c.benchmark_group("paper_plan");
    group.sample_size(20);
    for algorithm in Algorithm::ALL {
        let scenario = Scenario {
            algorithm,
            ..paper_scenario()
        };
        group.bench_function(algorithm.name(), |b| b.iter(|| plan(black_box(&scenario))));
    }
    group.finish();
}

criterion_group!(benches, one_robot, whole_scenario);
criterion_main!(benches);
