//! The whole planning call with coordination, as a client sees it: `plan_with` on a warm cache
//! of configuration spaces and visibility graphs (a service's steady state), for the paper map
//! (5 robots, every algorithm) and the 500-rack warehouse (50 robots, MRPP): single-robot routes,
//! side-step roadmaps, sequential space-time reservations (λ2 order for MRPP), separation and λ2
//! measurements.
//!
//! Run: `cargo bench --bench fleet -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use fleetplan::planner::{plan_with, PlanOptions, RequestSpaces};
use fleetplan::sample_maps::{paper_scenario, warehouse_scenario};
use fleetplan::scenario::{Algorithm, Scenario};

fn report(name: &str, scenario: &Scenario, spaces: &RequestSpaces) {
    let result = plan_with(scenario, PlanOptions::on(spaces)).expect("sample scenarios plan");
    eprintln!(
        "{name}: {} planned, {} failed, {} restarts, {} conflicts, makespan {:.1} s",
        result.summary.planned,
        result.summary.failed,
        result.summary.restarts,
        result.summary.conflicts.len(),
        result.summary.makespan
    );
}

fn fleets(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan_reservations");
    group.sample_size(10);
    for algorithm in Algorithm::ALL {
        let scenario = Scenario {
            algorithm,
            ..paper_scenario()
        };
        let spaces = RequestSpaces::new();
        let name = format!("paper_5_{}", algorithm.name());
        report(&name, &scenario, &spaces);
        group.bench_function(&name, |b| {
            b.iter(|| plan_with(black_box(&scenario), PlanOptions::on(&spaces)))
        });
    }
    let warehouse = warehouse_scenario(25, 20, 50);
    let spaces = RequestSpaces::new();
    report("warehouse_500_50_mrpp", &warehouse, &spaces);
    group.bench_function("warehouse_500_50_mrpp", |b| {
        b.iter(|| plan_with(black_box(&warehouse), PlanOptions::on(&spaces)))
    });
    group.finish();
}

criterion_group!(benches, fleets);
criterion_main!(benches);
