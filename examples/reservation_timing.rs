//! Wall-clock timing of sequential space-time reservations on the sample warehouses, for runs too
//! slow for a criterion loop. The configuration space and visibility graph are built first and
//! not timed; attaching starts and goals and planning the fleet are.
//!
//! Run: `cargo run --release --example reservation_timing -- [given|lambda2] [columns rows robots...]`
//! (default: both policies, `25 20 50`, then `50 40` with 25, 50, 100 and 200 robots).

use std::time::Instant;

use fleetplan::coordination::{plan_fleet, FleetMember, FleetSettings, SequencePolicy};
use fleetplan::geometry::ConfigurationSpace;
use fleetplan::graph::{AttachedQuery, VisibilityGraph};
use fleetplan::sample_maps::warehouse_scenario;

/// The settings of the coordination bench.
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

/// Times one warehouse with each robot count in `counts` under both sequence policies.
fn time_warehouse(columns: usize, rows: usize, counts: &[usize], policies: &[(&str, SequencePolicy)]) {
    let largest = warehouse_scenario(columns, rows, counts.iter().copied().max().unwrap_or(0));
    let radius = 0.3;
    let cspace = ConfigurationSpace::build(&largest.workspace, radius, largest.parameters.arc_segments)
        .expect("sample warehouses inflate");
    let graph = VisibilityGraph::build(&cspace);
    for &count in counts {
        let scenario = warehouse_scenario(columns, rows, count);
        for &(policy_name, policy) in policies {
            let clock = Instant::now();
            let roadmaps: Vec<AttachedQuery<'_>> = scenario
                .robots
                .iter()
                .map(|robot| {
                    graph
                        .attach(&cspace, robot.start, robot.goal)
                        .expect("free start and goal")
                })
                .collect();
            let members: Vec<FleetMember<'_>> = scenario
                .robots
                .iter()
                .zip(&roadmaps)
                .map(|(robot, query)| FleetMember::departing_now_attached(robot, query))
                .collect();
            let outcome = plan_fleet(&members, &settings(policy));
            let seconds = clock.elapsed().as_secs_f64();
            println!(
                "{columns}x{rows} racks, {count} robots, {policy_name}: {seconds:.3} s, {} planned, {} failed, {} restarts",
                outcome.plans.iter().filter(|p| p.is_some()).count(),
                outcome.failures.len(),
                outcome.restarts
            );
        }
    }
}

fn main() {
    let mut arguments: Vec<String> = std::env::args().skip(1).collect();
    let both = [
        ("given", SequencePolicy::Given),
        ("lambda2", SequencePolicy::Lambda2),
    ];
    let policies: Vec<(&str, SequencePolicy)> = match arguments.first().map(String::as_str) {
        Some("given") => vec![both[0]],
        Some("lambda2") => vec![both[1]],
        _ => both.to_vec(),
    };
    if policies.len() == 1 {
        arguments.remove(0);
    }
    let numbers: Vec<usize> = arguments.iter().map(|a| a.parse().expect("numbers")).collect();
    if numbers.len() >= 3 {
        time_warehouse(numbers[0], numbers[1], &numbers[2..], &policies);
    } else {
        time_warehouse(25, 20, &[50], &policies);
        time_warehouse(50, 40, &[25, 50, 100, 200], &policies);
    }
}
