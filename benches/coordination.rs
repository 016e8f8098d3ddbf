//! Sequential space-time reservations (SIPP per robot against those before it) on visibility
//! roadmaps of the 5-robot paper map and of 50 robots on the 500-rack warehouse. The
//! configuration space and the visibility graph are built once outside the measurement, as a warm
//! cache holds them; attaching each robot's start and goal (`VisibilityGraph::attach`, which
//! borrows the graph) is measured. Larger warehouses: `examples/reservation_timing.rs`.
//!
//! Run: `cargo bench --bench coordination -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use fleetplan::coordination::{plan_fleet, FleetMember, FleetOutcome, FleetSettings, SequencePolicy};
use fleetplan::geometry::ConfigurationSpace;
use fleetplan::graph::{AttachedQuery, VisibilityGraph};
use fleetplan::sample_maps::{paper_scenario, warehouse_scenario};
use fleetplan::scenario::Scenario;

fn settings(sequence: SequencePolicy) -> FleetSettings {
    FleetSettings {
        separation_margin: 0.1,
        max_restarts: 5,
        sequence,
        communication_range: 5.0,
        lambda2_step: 1.0,
        max_expansions: 500_000,
        goal_hold: f64::INFINITY,
    }
}

/// Plans the scenario's robots (all of one radius) in space-time on the visibility graph.
fn plan(
    scenario: &Scenario,
    cspace: &ConfigurationSpace,
    graph: &VisibilityGraph,
    sequence: SequencePolicy,
) -> FleetOutcome {
    let roadmaps: Vec<AttachedQuery<'_>> = scenario
        .robots
        .iter()
        .map(|robot| {
            graph
                .attach(cspace, robot.start, robot.goal)
                .expect("free start and goal")
        })
        .collect();
    let members: Vec<FleetMember<'_>> = scenario
        .robots
        .iter()
        .zip(&roadmaps)
        .map(|(robot, query)| FleetMember::departing_now_attached(robot, query))
        .collect();
    plan_fleet(&members, &settings(sequence))
}

fn fleets(c: &mut Criterion) {
    let mut group = c.benchmark_group("reservations");
    group.sample_size(10);
    for (name, scenario) in [
        ("paper_5", paper_scenario()),
        ("warehouse_500_racks_50", warehouse_scenario(25, 20, 50)),
    ] {
        let radius = scenario.robots[0].radius;
        let cspace = ConfigurationSpace::build(&scenario.workspace, radius, scenario.parameters.arc_segments)
            .expect("sample maps inflate");
        let graph = VisibilityGraph::build(&cspace);
        for (policy_name, policy) in [
            ("given", SequencePolicy::Given),
            ("lambda2", SequencePolicy::Lambda2),
        ] {
            let outcome = plan(&scenario, &cspace, &graph, policy);
            eprintln!(
                "{name}/{policy_name}: {} planned, {} failed, {} restarts",
                outcome.plans.iter().filter(|p| p.is_some()).count(),
                outcome.failures.len(),
                outcome.restarts
            );
            group.bench_function(format!("{name}_{policy_name}"), |b| {
                b.iter(|| plan(black_box(&scenario), &cspace, &graph, policy))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, fleets);
criterion_main!(benches);
