//! Visibility graph benches: building the graph of rack-grid warehouses and answering queries on
//! the cached 2,000-rack graph with Dijkstra and A*.
//!
//! Two kinds of space per warehouse: `racks` are the bare rack rectangles (4 corners per rack,
//! the 8,000 corners for 2,000 racks); `inflated` is the configuration space of a
//! 0.3 m robot (`ConfigurationSpace::build`, 32 arc segments per circle), whose rounded corners
//! carry many more vertices.
//!
//! Run: `cargo bench --bench visibility -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use fleetplan::geometry::{ConfigurationSpace, Point, Ring};
use fleetplan::graph::VisibilityGraph;
use fleetplan::sample_maps::warehouse_workspace;
use fleetplan::scenario::Search;

/// The bare racks of a `columns` × `rows` warehouse as a configuration space (no inflation).
fn racks(columns: usize, rows: usize) -> ConfigurationSpace {
    let workspace = warehouse_workspace(columns, rows);
    let rings = workspace
        .obstacles
        .iter()
        .map(|obstacle| Ring::outer(obstacle.vertices.clone()))
        .collect();
    ConfigurationSpace::from_rings(workspace.bounds, 0.0, rings)
}

/// The configuration space of a 0.3 m robot in a `columns` × `rows` warehouse.
fn inflated(columns: usize, rows: usize) -> ConfigurationSpace {
    ConfigurationSpace::build(&warehouse_workspace(columns, rows), 0.3, 32).expect("warehouse inflates")
}

fn describe(name: &str, cspace: &ConfigurationSpace) {
    let graph = VisibilityGraph::build(cspace);
    let size = graph.size();
    let ring_vertices: usize = cspace.rings().iter().map(Ring::len).sum();
    eprintln!(
        "{name}: {} rings, {ring_vertices} ring vertices, {} corners, {} edges, triangulated: {}",
        cspace.rings().len(),
        size.vertices,
        size.edges,
        graph.is_triangulated()
    );
}

fn build(c: &mut Criterion) {
    let spaces = [
        ("racks_500", racks(25, 20)),
        ("racks_2000", racks(50, 40)),
        ("inflated_500", inflated(25, 20)),
        ("inflated_2000", inflated(50, 40)),
    ];
    let mut group = c.benchmark_group("visibility_build");
    group.sample_size(10);
    for (name, cspace) in &spaces {
        describe(name, cspace);
        group.bench_function(*name, |b| b.iter(|| VisibilityGraph::build(black_box(cspace))));
    }
    group.finish();
}

/// Start/goal pairs across the floor of the 50 × 40 warehouse (free in both spaces): corner to
/// corner both ways, loading margin into a far aisle, left margin into an aisle on the right.
fn queries() -> Vec<(Point, Point)> {
    let bounds = warehouse_workspace(50, 40).bounds;
    let (width, height) = (bounds.max.x, bounds.max.y);
    vec![
        (Point::new(1.0, 1.0), Point::new(width - 1.0, height - 1.0)),
        (Point::new(1.0, height - 1.0), Point::new(width - 1.0, 1.0)),
        (Point::new(51.45, 1.0), Point::new(23.45, 129.35)),
        (Point::new(1.0, 73.0), Point::new(93.45, 75.35)),
    ]
}

fn query(c: &mut Criterion) {
    let spaces = [("racks_2000", racks(50, 40)), ("inflated_2000", inflated(50, 40))];
    let mut group = c.benchmark_group("visibility_query");
    for (name, cspace) in &spaces {
        let graph = VisibilityGraph::build(cspace);
        let pairs = queries();
        for (start, goal) in &pairs {
            let (path, size) = graph.shortest_path(cspace, *start, *goal, Search::Dijkstra);
            eprintln!(
                "{name}: {start:?} → {goal:?}: length {:?}, query graph {size:?}",
                path.map(|p| p.length)
            );
        }
        for (label, search) in [("dijkstra", Search::Dijkstra), ("astar", Search::Astar)] {
            group.bench_function(format!("{name}_{label}"), |b| {
                let mut next = 0;
                b.iter(|| {
                    let (start, goal) = pairs[next % pairs.len()];
                    next += 1;
                    graph.shortest_path(black_box(cspace), start, goal, search)
                })
            });
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_secs(1));
    targets = build, query
}
criterion_main!(benches);
