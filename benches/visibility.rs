//! Visibility graph benches: building the graph of rack-grid warehouses and answering queries on
//! the cached 2,000-rack graphs and the 1,000-obstacle clutter map with Dijkstra, A* with the
//! straight-line heuristic (`astar`: a graph built without landmarks) and A* with the landmark
//! bound (`alt`: the default build). Beside criterion's means over four cross-floor queries, the
//! query bench prints per-query medians for those and for 40 random free pairs per map.
//!
//! Two kinds of space per warehouse: `racks` are the bare rack rectangles (4 corners per rack,
//! the 8,000 corners for 2,000 racks); `inflated` is the configuration space of a
//! 0.3 m robot (`ConfigurationSpace::build`, 32 arc segments per circle), whose rounded corners
//! carry many more vertices.
//!
//! Run: `cargo bench --bench visibility -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use fleetplan::deadline::NO_DEADLINE;
use fleetplan::geometry::{ConfigurationSpace, Point, Ring};
use fleetplan::graph::VisibilityGraph;
use fleetplan::sample_maps::{clutter_workspace, warehouse_workspace};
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
fn warehouse_queries() -> Vec<(Point, Point)> {
    let bounds = warehouse_workspace(50, 40).bounds;
    let (width, height) = (bounds.max.x, bounds.max.y);
    vec![
        (Point::new(1.0, 1.0), Point::new(width - 1.0, height - 1.0)),
        (Point::new(1.0, height - 1.0), Point::new(width - 1.0, 1.0)),
        (Point::new(51.45, 1.0), Point::new(23.45, 129.35)),
        (Point::new(1.0, 73.0), Point::new(93.45, 75.35)),
    ]
}

/// The bare polygons of the 1,000-obstacle clutter map as a configuration space.
fn clutter() -> ConfigurationSpace {
    let workspace = clutter_workspace(1000, 1);
    let rings = workspace
        .obstacles
        .iter()
        .map(|obstacle| Ring::outer(obstacle.vertices.clone()))
        .collect();
    ConfigurationSpace::from_rings(workspace.bounds, 0.0, rings)
}

/// Pairs across the clutter map within its free 2 m margin: corner to corner both ways, bottom
/// to top, left to right.
fn clutter_queries(cspace: &ConfigurationSpace) -> Vec<(Point, Point)> {
    let max = cspace.bounds().max;
    vec![
        (Point::new(1.0, 1.0), Point::new(max.x - 1.0, max.y - 1.0)),
        (Point::new(1.0, max.y - 1.0), Point::new(max.x - 1.0, 1.0)),
        (Point::new(max.x / 2.0, 1.0), Point::new(max.x / 3.0, max.y - 1.0)),
        (Point::new(1.0, max.y / 2.0), Point::new(max.x - 1.0, max.y / 3.0)),
    ]
}

/// `count` pairs of free points drawn uniformly over the bounds (fixed seed).
fn random_queries(cspace: &ConfigurationSpace, count: usize) -> Vec<(Point, Point)> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let max = cspace.bounds().max;
    let mut free_point = || loop {
        let point = Point::new(uniform() * max.x, uniform() * max.y);
        if cspace.point_is_free(point) {
            return point;
        }
    };
    (0..count).map(|_| (free_point(), free_point())).collect()
}

/// Median wall-clock time of `repeats` runs of `run`, microseconds.
fn median_micros(repeats: usize, mut run: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..repeats)
        .map(|_| {
            let started = Instant::now();
            run();
            started.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[repeats / 2]
}

fn query(c: &mut Criterion) {
    let spaces = [
        ("racks_2000", racks(50, 40), warehouse_queries()),
        ("inflated_2000", inflated(50, 40), warehouse_queries()),
        ("clutter_1000", clutter(), clutter_queries(&clutter())),
    ];
    let mut group = c.benchmark_group("visibility_query");
    for (name, cspace, pairs) in &spaces {
        let started = Instant::now();
        let plain = VisibilityGraph::build_with_landmarks(cspace, &NO_DEADLINE, 0).expect("no deadline");
        let without_landmarks = started.elapsed();
        let started = Instant::now();
        let graph = VisibilityGraph::build(cspace);
        let with_landmarks = started.elapsed();
        let size = graph.size();
        eprintln!(
            "{name}: {} corners, {} edges; build without landmarks {:.0} ms, with {} landmarks {:.0} ms, table {:.1} MB",
            size.vertices,
            size.edges,
            without_landmarks.as_secs_f64() * 1e3,
            graph.landmarks().len(),
            with_landmarks.as_secs_f64() * 1e3,
            graph.landmarks().memory_bytes() as f64 / 1e6
        );
        let variants = [
            ("dijkstra", &plain, Search::Dijkstra),
            ("astar", &plain, Search::Astar),
            ("alt", &graph, Search::Astar),
        ];
        for (start, goal) in pairs {
            let (path, _) = graph.shortest_path(cspace, *start, *goal, Search::Dijkstra);
            let times: Vec<String> = variants
                .iter()
                .map(|(label, g, search)| {
                    let micros = median_micros(9, || {
                        black_box(g.shortest_path(cspace, *start, *goal, *search));
                    });
                    format!("{label} {micros:.0} µs")
                })
                .collect();
            eprintln!(
                "{name}: {start:?} → {goal:?}: length {:?}; median {}",
                path.map(|p| p.length),
                times.join(", ")
            );
        }
        let random = random_queries(cspace, 40);
        for (label, g, search) in &variants {
            let mut medians: Vec<f64> = random
                .iter()
                .map(|(start, goal)| {
                    median_micros(5, || {
                        black_box(g.shortest_path(cspace, *start, *goal, *search));
                    })
                })
                .collect();
            medians.sort_by(f64::total_cmp);
            eprintln!(
                "{name} {label}: 40 random pairs, per-query medians: median {:.0} µs, 90th percentile {:.0} µs, max {:.0} µs",
                medians[medians.len() / 2],
                medians[medians.len() * 9 / 10],
                medians[medians.len() - 1]
            );
        }
        for (label, g, search) in variants {
            group.bench_function(format!("{name}_{label}"), |b| {
                let mut next = 0;
                b.iter(|| {
                    let (start, goal) = pairs[next % pairs.len()];
                    next += 1;
                    g.shortest_path(black_box(cspace), start, goal, search)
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
