//! Brute-force oracle property tests: on hundreds of random small maps, the visibility graph's
//! shortest paths (Dijkstra and A*) and the planners' paths are compared with an independent
//! oracle: all ring vertices in the bounds (convex and reflex) plus start and goal, all-pairs
//! visibility tested edge by edge with the exact checker of `tests/common`, then Dijkstra.
//!
//! Maps use a coarse 0.25 m grid so that collinear, touching and pass-through-a-vertex cases are
//! frequent: overlapping and touching rectangles, convex hulls with straight (collinear) corners,
//! star-shaped and orthogonal non-convex polygons, walls that cut the map (unreachable goals) or
//! end exactly on the bounds. Radii are 0 or positive.
//!
//! Case counts: `PROPTEST_CASES` overrides the defaults below.

mod common;

use common::{
    close, distance, in_box, is_simple_polygon, orient, path_clearance, path_length, pt, OracleGraph,
    OraclePath, Region,
};
use fleetplan::geometry::{ConfigurationSpace, Point};
use fleetplan::graph::VisibilityGraph;
use fleetplan::planner::plan;
use fleetplan::result::RobotStatus;
use fleetplan::scenario::{
    Algorithm, Bounds, Coordination, Obstacle, Parameters, Robot, Scenario, Search, Workspace,
};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Grid step of generated coordinates, metres.
const UNIT: f64 = 0.25;

fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

// ---------------------------------------------------------------------------------------------
// Random maps
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
enum Shape {
    /// Axis-aligned rectangle; `extra` puts a straight (collinear) vertex in the middle of the
    /// bottom edge when it falls on the grid. `rotate` changes the first vertex.
    Rect {
        x: i32,
        y: i32,
        w: i32,
        h: i32,
        reverse: bool,
        rotate: usize,
        extra: bool,
    },
    /// Convex hull of random grid points, optionally with a straight vertex inserted.
    Hull {
        x: i32,
        y: i32,
        points: Vec<(i32, i32)>,
        reverse: bool,
        extra: bool,
    },
    /// Star-shaped polygon (usually non-convex), dropped when snapping breaks simplicity.
    Star {
        x: i32,
        y: i32,
        radii: Vec<i32>,
        phase: u8,
        reverse: bool,
    },
    /// L-shaped (u = false) or U-shaped (u = true) orthogonal polygon.
    Orthogonal {
        x: i32,
        y: i32,
        a: i32,
        b: i32,
        c: i32,
        d: i32,
        u: bool,
        reverse: bool,
    },
    /// A rectangular frame of four bars (overlapping or touching at the corners) around an
    /// inner pocket, optionally with a door: its union has a hole.
    Frame {
        x: i32,
        y: i32,
        w: i32,
        h: i32,
        thickness: i32,
        touching: bool,
        door: Option<i32>,
    },
    /// A wall across the whole map, beyond the bounds (`flush` = ending exactly on them), with an
    /// optional gap (the two halves are separate obstacles).
    Wall {
        horizontal: bool,
        at: f64,
        thickness: i32,
        gap: Option<(f64, i32)>,
        flush: bool,
    },
}

#[derive(Debug, Clone)]
enum Candidate {
    /// A grid point, as a fraction of the bounds.
    Grid(f64, f64),
    /// An arbitrary point, as a fraction of the bounds.
    Anywhere(f64, f64),
    /// A vertex of an obstacle (free only for radius 0: starts and goals on corners).
    Vertex(usize, usize),
}

#[derive(Debug, Clone)]
struct MapSpec {
    min: (i32, i32),
    size: (i32, i32),
    shapes: Vec<Shape>,
    radius: f64,
    arc_segments: u32,
    candidates: Vec<Candidate>,
}

fn shape_strategy() -> impl Strategy<Value = Shape> {
    let rect = (
        -2..44i32,
        -2..44i32,
        1..20i32,
        1..20i32,
        any::<bool>(),
        0..4usize,
        prop::bool::weighted(0.2),
    )
        .prop_map(|(x, y, w, h, reverse, rotate, extra)| Shape::Rect {
            x,
            y,
            w,
            h,
            reverse,
            rotate,
            extra,
        });
    let hull = (
        -2..40i32,
        -2..40i32,
        prop::collection::vec((0..10i32, 0..10i32), 3..9),
        any::<bool>(),
        prop::bool::weighted(0.3),
    )
        .prop_map(|(x, y, points, reverse, extra)| Shape::Hull {
            x,
            y,
            points,
            reverse,
            extra,
        });
    let star = (
        0..44i32,
        0..44i32,
        prop::collection::vec(1..9i32, 5..10),
        any::<u8>(),
        any::<bool>(),
    )
        .prop_map(|(x, y, radii, phase, reverse)| Shape::Star {
            x,
            y,
            radii,
            phase,
            reverse,
        });
    let orthogonal = (
        -2..40i32,
        -2..40i32,
        3..14i32,
        3..14i32,
        1..13i32,
        1..13i32,
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(x, y, a, b, c, d, u, reverse)| Shape::Orthogonal {
            x,
            y,
            a,
            b,
            c: c.min(a - 1),
            d: d.min(b - 1),
            u,
            reverse,
        });
    let wall = (
        any::<bool>(),
        0.15..0.85f64,
        1..4i32,
        prop::option::weighted(0.5, (0.1..0.9f64, 0..6i32)),
        prop::bool::weighted(0.3),
    )
        .prop_map(|(horizontal, at, thickness, gap, flush)| Shape::Wall {
            horizontal,
            at,
            thickness,
            gap,
            flush,
        });
    let frame = (
        -2..36i32,
        -2..36i32,
        6..24i32,
        6..24i32,
        1..3i32,
        any::<bool>(),
        prop::option::weighted(0.3, 1..4i32),
    )
        .prop_map(|(x, y, w, h, thickness, touching, door)| Shape::Frame {
            x,
            y,
            w,
            h,
            thickness,
            touching,
            door,
        });
    prop_oneof![4 => rect, 3 => hull, 2 => star, 2 => orthogonal, 1 => wall, 1 => frame]
}

fn candidate_strategy() -> impl Strategy<Value = Candidate> {
    prop_oneof![
        5 => (0.0..=1.0f64, 0.0..=1.0f64).prop_map(|(x, y)| Candidate::Grid(x, y)),
        3 => (0.0..=1.0f64, 0.0..=1.0f64).prop_map(|(x, y)| Candidate::Anywhere(x, y)),
        2 => (0..8usize, 0..16usize).prop_map(|(o, v)| Candidate::Vertex(o, v)),
    ]
}

fn radius_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => Just(0.0),
        1 => Just(0.25),
        1 => Just(0.5),
        3 => (1..=24u32).prop_map(|k| k as f64 * 0.025),
        1 => 0.01..0.6f64,
    ]
}

/// CA/OCA parameters: mostly the defaults, sometimes extreme but valid values.
fn parameters_strategy() -> impl Strategy<Value = Parameters> {
    (
        prop_oneof![3 => Just(0.2), 1 => Just(0.0), 1 => Just(0.05), 1 => Just(0.5)],
        prop_oneof![3 => Just(0.1), 1 => Just(0.01), 1 => Just(0.3), 1 => Just(1.0)],
        prop_oneof![3 => Just(1.0), 1 => Just(0.0), 1 => Just(3.0)],
        prop_oneof![3 => Just(0.1), 1 => Just(0.0), 1 => Just(2.0)],
        prop_oneof![Just(Search::Dijkstra), Just(Search::Astar)],
        prop_oneof![3 => Just(8u32), 1 => Just(0), 1 => Just(1), 1 => Just(64)],
    )
        .prop_map(
            |(safety_distance, clearance, alpha, beta, search, max_refinement_rounds)| Parameters {
                safety_distance,
                clearance,
                alpha,
                // Both zero is rejected by validation (the edge cost would vanish).
                beta: if alpha == 0.0 && beta == 0.0 { 0.1 } else { beta },
                search,
                max_refinement_rounds,
                ..Parameters::default()
            },
        )
}

fn map_strategy() -> impl Strategy<Value = MapSpec> {
    (
        (-8..8i32, -8..8i32),
        (16..48i32, 16..48i32),
        prop::collection::vec(shape_strategy(), 1..=8),
        radius_strategy(),
        prop_oneof![Just(4u32), Just(6), Just(8), Just(12), Just(16)],
        prop::collection::vec(candidate_strategy(), 12),
    )
        .prop_map(|(min, size, shapes, radius, arc_segments, candidates)| MapSpec {
            min,
            size,
            shapes,
            radius,
            arc_segments,
            candidates,
        })
}

/// Convex hull (exact, strictly convex: collinear points dropped), counter-clockwise.
fn convex_hull(mut points: Vec<Point>) -> Vec<Point> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let mut lower: Vec<Point> = Vec::new();
    for &p in &points {
        while lower.len() >= 2 && orient(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<Point> = Vec::new();
    for &p in points.iter().rev() {
        while upper.len() >= 2 && orient(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// Inserts the midpoint of edge 0 as a straight vertex when it lies on the grid.
fn with_straight_vertex(mut polygon: Vec<Point>) -> Vec<Point> {
    let a = polygon[0];
    let b = polygon[1];
    let m = pt((a.x + b.x) / 2.0, (a.y + b.y) / 2.0);
    if (m.x / UNIT).fract() == 0.0 && (m.y / UNIT).fract() == 0.0 {
        polygon.insert(1, m);
    }
    polygon
}

fn finish(mut polygon: Vec<Point>, reverse: bool) -> Vec<Point> {
    if reverse {
        polygon.reverse();
    }
    polygon
}

/// The obstacles of a map spec (polygons that are not simple are dropped), in metres.
fn polygons_of(spec: &MapSpec) -> Vec<Vec<Point>> {
    let (mx, my) = spec.min;
    let (w, h) = spec.size;
    let g = |x: i32, y: i32| pt((mx + x) as f64 * UNIT, (my + y) as f64 * UNIT);
    // Anchors are drawn in 0..44 grid units; spread them over this map's size.
    let ax = |x: i32| x * w / 44;
    let ay = |y: i32| y * h / 44;
    let mut polygons = Vec::new();
    for shape in &spec.shapes {
        match shape {
            Shape::Rect {
                x,
                y,
                w,
                h,
                reverse,
                rotate,
                extra,
            } => {
                let (x, y) = (ax(*x), ay(*y));
                let mut polygon = vec![g(x, y), g(x + w, y), g(x + w, y + h), g(x, y + h)];
                if *extra {
                    polygon = with_straight_vertex(polygon);
                }
                let n = polygon.len();
                polygon.rotate_left(rotate % n);
                polygons.push(finish(polygon, *reverse));
            }
            Shape::Hull {
                x,
                y,
                points,
                reverse,
                extra,
            } => {
                let (x, y) = (ax(*x), ay(*y));
                let hull = convex_hull(points.iter().map(|&(px, py)| g(x + px, y + py)).collect());
                if hull.len() >= 3 {
                    let hull = if *extra { with_straight_vertex(hull) } else { hull };
                    polygons.push(finish(hull, *reverse));
                }
            }
            Shape::Star {
                x,
                y,
                radii,
                phase,
                reverse,
            } => {
                let (x, y) = (ax(*x), ay(*y));
                let k = radii.len();
                let polygon: Vec<Point> = radii
                    .iter()
                    .enumerate()
                    .map(|(i, &r)| {
                        let angle = std::f64::consts::TAU * (i as f64 + *phase as f64 / 256.0) / k as f64;
                        g(
                            x + (r as f64 * angle.cos()).round() as i32,
                            y + (r as f64 * angle.sin()).round() as i32,
                        )
                    })
                    .collect();
                if is_simple_polygon(&polygon) {
                    polygons.push(finish(polygon, *reverse));
                }
            }
            Shape::Orthogonal {
                x,
                y,
                a,
                b,
                c,
                d,
                u,
                reverse,
            } => {
                let (x, y, a, b, c, d) = (ax(*x), ay(*y), *a, *b, *c, *d);
                let polygon = if *u && a >= 3 {
                    // U: a notch of width a - 2·(a/3) from the top, depth d.
                    let side = (a / 3).max(1);
                    vec![
                        g(x, y),
                        g(x + a, y),
                        g(x + a, y + b),
                        g(x + a - side, y + b),
                        g(x + a - side, y + b - d),
                        g(x + side, y + b - d),
                        g(x + side, y + b),
                        g(x, y + b),
                    ]
                } else {
                    vec![
                        g(x, y),
                        g(x + a, y),
                        g(x + a, y + d),
                        g(x + c, y + d),
                        g(x + c, y + b),
                        g(x, y + b),
                    ]
                };
                if is_simple_polygon(&polygon) {
                    polygons.push(finish(polygon, *reverse));
                }
            }
            Shape::Frame {
                x,
                y,
                w,
                h,
                thickness,
                touching,
                door,
            } => {
                let (x, y, w, h, t) = (ax(*x), ay(*y), *w, *h, *thickness);
                let rect =
                    |x0: i32, y0: i32, x1: i32, y1: i32| vec![g(x0, y0), g(x1, y0), g(x1, y1), g(x0, y1)];
                // Bottom and top span the full width; the sides either overlap them or only touch.
                let (side_lo, side_hi) = if *touching { (y + t, y + h - t) } else { (y, y + h) };
                polygons.push(rect(x, y, x + w, y + t));
                polygons.push(rect(x, y + h - t, x + w, y + h));
                polygons.push(rect(x, side_lo, x + t, side_hi));
                match door {
                    Some(d) if side_hi - side_lo > d + 2 => {
                        let mid = (side_lo + side_hi) / 2;
                        polygons.push(rect(x + w - t, side_lo, x + w, mid));
                        polygons.push(rect(x + w - t, mid + d, x + w, side_hi));
                    }
                    _ => polygons.push(rect(x + w - t, side_lo, x + w, side_hi)),
                }
            }
            Shape::Wall {
                horizontal,
                at,
                thickness,
                gap,
                flush,
            } => {
                let length = if *horizontal { w } else { h };
                let across = if *horizontal { h } else { w };
                let position = ((across as f64 * at) as i32).clamp(1, (across - thickness - 1).max(1));
                let (lo, hi) = if *flush { (0, length) } else { (-3, length + 3) };
                let mut spans = vec![(lo, hi)];
                if let Some((where_, width)) = gap {
                    let start = ((length as f64 * where_) as i32).clamp(1, length - 1);
                    spans = vec![(lo, start), (start + width, hi)];
                }
                for (s, e) in spans {
                    if e <= s {
                        continue;
                    }
                    let polygon = if *horizontal {
                        vec![
                            g(s, position),
                            g(e, position),
                            g(e, position + thickness),
                            g(s, position + thickness),
                        ]
                    } else {
                        vec![
                            g(position, s),
                            g(position + thickness, s),
                            g(position + thickness, e),
                            g(position, e),
                        ]
                    };
                    polygons.push(polygon);
                }
            }
        }
    }
    polygons.retain(|polygon| is_simple_polygon(polygon));
    polygons
}

fn workspace_of(spec: &MapSpec, polygons: &[Vec<Point>]) -> Workspace {
    let (mx, my) = spec.min;
    let (w, h) = spec.size;
    Workspace {
        bounds: Bounds {
            min: pt(mx as f64 * UNIT, my as f64 * UNIT),
            max: pt((mx + w) as f64 * UNIT, (my + h) as f64 * UNIT),
        },
        obstacles: polygons
            .iter()
            .enumerate()
            .map(|(i, vertices)| Obstacle {
                id: format!("O{i}"),
                vertices: vertices.clone(),
            })
            .collect(),
    }
}

fn candidate_points(spec: &MapSpec, polygons: &[Vec<Point>], bounds: &Bounds) -> Vec<Point> {
    let (w, h) = spec.size;
    spec.candidates
        .iter()
        .map(|candidate| match *candidate {
            Candidate::Grid(fx, fy) => pt(
                bounds.min.x + ((fx * w as f64).round()) * UNIT,
                bounds.min.y + ((fy * h as f64).round()) * UNIT,
            ),
            Candidate::Anywhere(fx, fy) => pt(
                bounds.min.x + fx * (bounds.max.x - bounds.min.x),
                bounds.min.y + fy * (bounds.max.y - bounds.min.y),
            ),
            Candidate::Vertex(o, v) => {
                let polygon = &polygons[o % polygons.len()];
                polygon[v % polygon.len()]
            }
        })
        .collect()
}

/// A map with its configuration space for `radius`, and free query points chosen by the
/// independent checker.
struct Map {
    polygons: Vec<Vec<Point>>,
    workspace: Workspace,
    cspace: ConfigurationSpace,
    region: Region,
    free_points: Vec<Point>,
}

fn make_map(spec: &MapSpec, radius: f64) -> Result<Option<Map>, TestCaseError> {
    let polygons = polygons_of(spec);
    if polygons.is_empty() {
        return Ok(None);
    }
    let workspace = workspace_of(spec, &polygons);
    let cspace = ConfigurationSpace::build(&workspace, radius, spec.arc_segments)
        .map_err(|e| TestCaseError::fail(format!("C-space build failed on a valid map: {e}")))?;
    let b = cspace.bounds();
    let shrunk_min = workspace.bounds.min + nalgebra::Vector2::new(radius, radius);
    let shrunk_max = workspace.bounds.max - nalgebra::Vector2::new(radius, radius);
    prop_assert!(
        close(b.min.x, shrunk_min.x, 1e-12)
            && close(b.min.y, shrunk_min.y, 1e-12)
            && close(b.max.x, shrunk_max.x, 1e-12)
            && close(b.max.y, shrunk_max.y, 1e-12),
        "C-space bounds {:?} are not the bounds shrunk by {radius}",
        b
    );
    let region = Region::from_rings(cspace.rings());
    let mut free_points: Vec<Point> = Vec::new();
    for c in candidate_points(spec, &polygons, &workspace.bounds) {
        if in_box(c, b.min, b.max) && region.point_is_free(c) && !free_points.contains(&c) {
            free_points.push(c);
        }
    }
    Ok(Some(Map {
        polygons,
        workspace,
        cspace,
        region,
        free_points,
    }))
}

/// Up to three queries between far-apart points: repeatedly the farthest pair of the points not
/// used yet.
fn query_pairs(points: &[Point]) -> Vec<(Point, Point)> {
    let mut left: Vec<Point> = points.to_vec();
    let mut pairs = Vec::new();
    while left.len() >= 2 && pairs.len() < 3 {
        let mut best = (0, 1, -1.0);
        for i in 0..left.len() {
            for j in (i + 1)..left.len() {
                let d = distance(left[i], left[j]);
                if d > best.2 {
                    best = (i, j, d);
                }
            }
        }
        pairs.push((left[best.0], left[best.1]));
        left.remove(best.1);
        left.remove(best.0);
    }
    pairs
}

fn oracle_graph(map: &Map) -> OracleGraph<'_> {
    let b = map.cspace.bounds();
    OracleGraph::new(&map.region, b.min, b.max)
}

fn check_polyline_ends(waypoints: &[Point], start: Point, goal: Point) -> Result<(), TestCaseError> {
    prop_assert!(
        waypoints.len() >= 2,
        "path has fewer than 2 waypoints: {:?}",
        waypoints
    );
    prop_assert_eq!(waypoints[0], start, "path does not start at the start");
    prop_assert_eq!(*waypoints.last().unwrap(), goal, "path does not end at the goal");
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Visibility graph against the oracle
// ---------------------------------------------------------------------------------------------

fn check_visibility_graph(spec: &MapSpec) -> Result<(), TestCaseError> {
    let Some(map) = make_map(spec, spec.radius)? else {
        return Ok(());
    };
    prop_assume!(map.free_points.len() >= 2);
    let graph = VisibilityGraph::build(&map.cspace);
    let ring_vertices = map.region.vertices();
    let b = map.cspace.bounds();
    let oracle = oracle_graph(&map);
    for (start, goal) in query_pairs(&map.free_points) {
        let expected = oracle.shortest_path(start, goal);
        for search in [Search::Dijkstra, Search::Astar] {
            let (path, size) = graph.shortest_path(&map.cspace, start, goal, search);
            prop_assert!(size.vertices >= 2, "graph size {:?} lacks start and goal", size);
            match (&expected, &path) {
                (None, None) => {}
                (Some(o), None) => prop_assert!(
                    false,
                    "{search:?}: visibility graph finds no path {start:?} -> {goal:?}, oracle finds {} via {:?}",
                    o.length,
                    o.waypoints
                ),
                (None, Some(p)) => prop_assert!(
                    false,
                    "{search:?}: visibility graph returns {:?} ({}) but the oracle finds no path",
                    p.waypoints,
                    p.length
                ),
                (Some(o), Some(p)) => {
                    check_polyline_ends(&p.waypoints, start, goal)?;
                    if let Err(message) = map.region.path_is_free(&p.waypoints) {
                        prop_assert!(false, "{search:?}: returned path {:?}: {message}", p.waypoints);
                    }
                    for w in &p.waypoints {
                        prop_assert!(in_box(*w, b.min, b.max), "waypoint {:?} outside the bounds", w);
                    }
                    for w in &p.waypoints[1..p.waypoints.len() - 1] {
                        prop_assert!(ring_vertices.contains(w), "waypoint {:?} is not a ring corner", w);
                    }
                    prop_assert!(
                        close(p.length, path_length(&p.waypoints), 1e-9),
                        "reported length {} != length of its waypoints {}",
                        p.length,
                        path_length(&p.waypoints)
                    );
                    prop_assert!(
                        close(p.length, o.length, 1e-9),
                        "{search:?}: length {} via {:?} != oracle {} via {:?}",
                        p.length,
                        p.waypoints,
                        o.length,
                        o.waypoints
                    );
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(1024), max_global_rejects: 4096, ..ProptestConfig::default() })]

    #[test]
    fn visibility_graph_matches_brute_force_oracle(spec in map_strategy()) {
        check_visibility_graph(&spec)?;
    }
}

// ---------------------------------------------------------------------------------------------
// The checker itself against the crate's free-space tests on disjoint rings
// ---------------------------------------------------------------------------------------------

/// Keeps the polygons that do not touch any polygon kept before them (closed-disjoint).
fn disjoint_subset(polygons: Vec<Vec<Point>>) -> Vec<Vec<Point>> {
    let mut kept: Vec<Vec<Point>> = Vec::new();
    for polygon in polygons {
        let touches = kept.iter().any(|other| {
            let n = polygon.len();
            let m = other.len();
            let edges_meet = (0..n).any(|i| {
                (0..m).any(|j| {
                    common::segments_intersect(polygon[i], polygon[(i + 1) % n], other[j], other[(j + 1) % m])
                })
            });
            edges_meet
                || !Region::from_polygons(std::slice::from_ref(other)).point_is_free(polygon[0])
                || !Region::from_polygons(std::slice::from_ref(&polygon)).point_is_free(other[0])
        });
        if !touches {
            kept.push(polygon);
        }
    }
    kept
}

fn check_checker_against_crate(spec: &MapSpec, picks: &[(usize, usize)]) -> Result<(), TestCaseError> {
    let polygons = disjoint_subset(polygons_of(spec));
    prop_assume!(!polygons.is_empty());
    let workspace = workspace_of(spec, &polygons);
    let rings: Vec<fleetplan::geometry::Ring> = polygons
        .iter()
        .map(|p| fleetplan::geometry::Ring::outer(p.clone()))
        .collect();
    let cspace = ConfigurationSpace::from_rings(workspace.bounds, 0.0, rings);
    let mine = Region::from_polygons(&polygons);
    let mut points = candidate_points(spec, &polygons, &workspace.bounds);
    points.extend(polygons.iter().flatten().copied());
    for p in &points {
        prop_assert_eq!(
            mine.point_is_free(*p),
            cspace.point_is_free(*p) || !cspace.in_bounds(*p),
            "point {:?}",
            p
        );
    }
    let free: Vec<Point> = points
        .iter()
        .copied()
        .filter(|p| mine.point_is_free(*p))
        .collect();
    prop_assume!(free.len() >= 2);
    for &(i, j) in picks {
        let (p, q) = (free[i % free.len()], free[j % free.len()]);
        prop_assert_eq!(
            mine.segment_is_free(p, q),
            cspace.segment_is_free(p, q),
            "segment {:?} -> {:?} (mine vs crate) among {:?}",
            p,
            q,
            polygons
        );
    }
    Ok(())
}

/// The checker and `ConfigurationSpace::point_is_free` / `segment_is_free` on built C-spaces
/// (merged obstacles, holes, rings touching at pinch points), between ring vertices and free
/// candidates.
fn check_checker_against_built_cspace(spec: &MapSpec, picks: &[(usize, usize)]) -> Result<(), TestCaseError> {
    let Some(map) = make_map(spec, spec.radius)? else {
        return Ok(());
    };
    let b = map.cspace.bounds();
    let mut points = map.free_points.clone();
    points.extend(
        map.region
            .vertices()
            .into_iter()
            .filter(|v| in_box(*v, b.min, b.max)),
    );
    for p in candidate_points(spec, &map.polygons, &map.workspace.bounds) {
        if in_box(p, b.min, b.max) {
            prop_assert_eq!(
                map.region.point_is_free(p),
                map.cspace.point_is_free(p),
                "point {:?}",
                p
            );
        }
    }
    prop_assume!(points.len() >= 2);
    for &(i, j) in picks {
        let (p, q) = (points[i % points.len()], points[j % points.len()]);
        prop_assert_eq!(
            map.region.segment_is_free(p, q),
            map.cspace.segment_is_free(p, q),
            "segment {:?} -> {:?} (checker vs crate); rings {:?}",
            p,
            q,
            map.cspace
                .rings()
                .iter()
                .map(|r| r.points().to_vec())
                .collect::<Vec<_>>()
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(512), max_global_rejects: 4096, ..ProptestConfig::default() })]

    /// Two independent exact implementations must agree on built configuration spaces.
    #[test]
    fn checker_agrees_with_crate_on_built_configuration_spaces(
        spec in map_strategy(),
        picks in prop::collection::vec((0..256usize, 0..256usize), 60),
    ) {
        check_checker_against_built_cspace(&spec, &picks)?;
    }

    /// Two independent exact implementations must agree on every degenerate grid case.
    #[test]
    fn checker_agrees_with_crate_on_disjoint_polygons(
        spec in map_strategy(),
        picks in prop::collection::vec((0..64usize, 0..64usize), 40),
    ) {
        check_checker_against_crate(&spec, &picks)?;
    }
}

// ---------------------------------------------------------------------------------------------
// Planners against the oracle
// ---------------------------------------------------------------------------------------------

fn check_planners(
    spec: &MapSpec,
    second_radius: f64,
    speeds: &[f64],
    parameters: &Parameters,
) -> Result<(), TestCaseError> {
    let radii = [spec.radius, second_radius];
    let safety = parameters.safety_distance;
    let mut maps = Vec::new();
    // The OCA spaces: obstacles grown by radius + safety distance.
    let mut safety_maps = Vec::new();
    for &radius in &radii {
        match (make_map(spec, radius)?, make_map(spec, radius + safety)?) {
            (Some(map), Some(safety_map)) => {
                maps.push(map);
                safety_maps.push(safety_map);
            }
            _ => return Ok(()),
        }
    }
    // Robot i uses radius i % 2 and its own pair of free points for that radius.
    let mut robots = Vec::new();
    let mut robot_map = Vec::new();
    for (i, &speed) in speeds.iter().enumerate() {
        let which = i % 2;
        let pairs = query_pairs(&maps[which].free_points);
        if let Some(&(start, goal)) = pairs.get(i / 2) {
            robots.push(Robot {
                id: format!("R{i}"),
                start,
                goal,
                radius: radii[which],
                speed,
                departure: 0.0,
            });
            robot_map.push(which);
        }
    }
    prop_assume!(!robots.is_empty());
    // Single-robot exactness: robots share starts and goals, so they are planned independently
    // (tests/fleet.rs checks the coordinated fleets).
    let parameters = Parameters {
        arc_segments: spec.arc_segments,
        coordination: Coordination::None,
        ..parameters.clone()
    };
    let oracles: Vec<OracleGraph<'_>> = maps.iter().map(oracle_graph).collect();
    let expected: Vec<Option<OraclePath>> = robots
        .iter()
        .zip(&robot_map)
        .map(|(robot, &which)| oracles[which].shortest_path(robot.start, robot.goal))
        .collect();
    for algorithm in Algorithm::ALL {
        let scenario = Scenario {
            workspace: maps[0].workspace.clone().into(),
            robots: robots.clone(),
            algorithm,
            parameters: parameters.clone(),
        };
        if let Err(e) = fleetplan::validate::validate_scenario(&scenario) {
            prop_assert!(false, "valid scenario rejected: {e}");
        }
        let result = match plan(&scenario) {
            Ok(result) => result,
            Err(e) => return Err(TestCaseError::fail(format!("{algorithm:?}: plan failed: {e}"))),
        };
        prop_assert_eq!(result.algorithm, algorithm);
        prop_assert_eq!(result.robots.len(), robots.len());
        let mut total = 0.0;
        let mut planned = 0;
        for (i, (robot, plan)) in robots.iter().zip(&result.robots).enumerate() {
            let map = &maps[robot_map[i]];
            let name = format!("{algorithm:?} robot {} (r = {})", robot.id, robot.radius);
            prop_assert_eq!(&plan.id, &robot.id);
            match &expected[i] {
                None => {
                    prop_assert_eq!(
                        plan.status,
                        RobotStatus::Unreachable,
                        "{}: oracle finds no path",
                        name
                    );
                    prop_assert!(
                        plan.waypoints.is_empty(),
                        "{}: unreachable but has waypoints",
                        name
                    );
                    prop_assert_eq!(plan.arrival_time, None);
                }
                Some(o) => {
                    prop_assert_eq!(
                        plan.status,
                        RobotStatus::Planned,
                        "{}: unreachable, but the oracle finds {} via {:?}",
                        name,
                        o.length,
                        o.waypoints
                    );
                    planned += 1;
                    total += plan.length;
                    check_polyline_ends(&plan.waypoints, robot.start, robot.goal)?;
                    if let Err(message) = map.region.path_is_free(&plan.waypoints) {
                        prop_assert!(false, "{name}: {:?}: {message}", plan.waypoints);
                    }
                    let b = map.cspace.bounds();
                    for w in &plan.waypoints {
                        prop_assert!(
                            in_box(*w, b.min, b.max),
                            "{}: waypoint {:?} outside the bounds",
                            name,
                            w
                        );
                    }
                    prop_assert!(
                        close(plan.length, path_length(&plan.waypoints), 1e-9),
                        "{}: reported length {} != waypoint length {}",
                        name,
                        plan.length,
                        path_length(&plan.waypoints)
                    );
                    if algorithm == Algorithm::Mrpp {
                        prop_assert!(
                            close(plan.length, o.length, 1e-9),
                            "{}: length {} via {:?} != oracle {} via {:?}",
                            name,
                            plan.length,
                            plan.waypoints,
                            o.length,
                            o.waypoints
                        );
                    } else {
                        prop_assert!(
                            plan.length >= o.length - 1e-9 * o.length.max(1.0),
                            "{}: length {} shorter than the optimum {}",
                            name,
                            plan.length,
                            o.length
                        );
                    }
                    let clearance = path_clearance(&plan.waypoints, &map.polygons);
                    // OCA without fallback, between points that are free in the safety space,
                    // keeps radius + safety distance from the obstacles.
                    let safety_map = &safety_maps[robot_map[i]];
                    let sb = safety_map.cspace.bounds();
                    let roomy = |p: Point| in_box(p, sb.min, sb.max) && safety_map.region.point_is_free(p);
                    if algorithm == Algorithm::Oca
                        && !plan.fallback
                        && roomy(robot.start)
                        && roomy(robot.goal)
                    {
                        if let Err(message) = safety_map.region.path_is_free(&plan.waypoints) {
                            prop_assert!(
                                false,
                                "{name}: OCA path without fallback leaves the safety space: {:?}: {message}",
                                plan.waypoints
                            );
                        }
                        if let Some(c) = clearance {
                            prop_assert!(
                                c >= robot.radius + safety - 1e-9,
                                "{}: OCA clearance {} < radius + safety distance {}",
                                name,
                                c,
                                robot.radius + safety
                            );
                        }
                    }
                    match (clearance, plan.min_clearance) {
                        (Some(mine), Some(reported)) => {
                            prop_assert!(
                                mine >= robot.radius - 1e-9,
                                "{}: path comes within {} of an obstacle (radius {})",
                                name,
                                mine,
                                robot.radius
                            );
                            prop_assert!(
                                (mine - reported).abs() <= 1e-9,
                                "{}: reported min_clearance {} != recomputed {}",
                                name,
                                reported,
                                mine
                            );
                        }
                        (mine, reported) => prop_assert!(
                            false,
                            "{}: min_clearance {:?}, recomputed {:?}",
                            name,
                            reported,
                            mine
                        ),
                    }
                    let arrival = plan.arrival_time.unwrap_or(f64::NAN);
                    prop_assert!(
                        close(arrival, plan.length / robot.speed, 1e-9),
                        "{}: arrival_time {} != length / speed {}",
                        name,
                        arrival,
                        plan.length / robot.speed
                    );
                    prop_assert_eq!(plan.trajectory.len(), plan.waypoints.len());
                    let mut travelled = 0.0;
                    for (j, (point, w)) in plan.trajectory.iter().zip(&plan.waypoints).enumerate() {
                        if j > 0 {
                            travelled += distance(plan.waypoints[j - 1], *w);
                        }
                        prop_assert!(
                            point.x == w.x && point.y == w.y,
                            "{}: trajectory point {} moved",
                            name,
                            j
                        );
                        prop_assert!(
                            close(point.t, travelled / robot.speed, 1e-9),
                            "{}: trajectory time {} != {}",
                            name,
                            point.t,
                            travelled / robot.speed
                        );
                    }
                }
            }
        }
        prop_assert_eq!(result.summary.planned, planned);
        prop_assert_eq!(result.summary.unreachable, robots.len() - planned);
        prop_assert!(close(result.summary.total_length, total, 1e-9));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(512), max_global_rejects: 4096, ..ProptestConfig::default() })]

    #[test]
    fn planners_agree_with_brute_force_oracle(
        spec in map_strategy(),
        second_radius in radius_strategy(),
        speeds in prop::collection::vec(prop_oneof![Just(1.0), Just(0.5), Just(1.5), 0.1..3.0f64], 1..=3),
        parameters in parameters_strategy(),
    ) {
        check_planners(&spec, second_radius, &speeds, &parameters)?;
    }
}

#[test]
fn checker_self_test() {
    common::self_test();
}

// ---------------------------------------------------------------------------------------------
// Regressions: minimal maps the properties above found
// ---------------------------------------------------------------------------------------------

fn grid_candidates(points: &[(f64, f64)]) -> Vec<Candidate> {
    points.iter().map(|&(x, y)| Candidate::Anywhere(x, y)).collect()
}

/// Two free pockets (holes of the union) meet where a corner of one obstacle touches the edge of
/// another; the path bends at the pinch (3.25, 0.5), which is not a convex corner of either ring.
#[test]
fn regression_path_bends_where_two_holes_touch() {
    let spec = MapSpec {
        min: (0, 0),
        size: (18, 16),
        shapes: vec![
            Shape::Star {
                x: 42,
                y: 9,
                radii: vec![1, 7, 1, 1, 3, 8, 1, 2, 2],
                phase: 76,
                reverse: false,
            },
            Shape::Rect {
                x: 5,
                y: 20,
                w: 18,
                h: 2,
                reverse: false,
                rotate: 0,
                extra: false,
            },
            Shape::Hull {
                x: 27,
                y: 17,
                points: vec![(7, 5), (0, 0), (0, 6)],
                reverse: false,
                extra: false,
            },
            Shape::Hull {
                x: 0,
                y: 0,
                points: vec![(1, 3), (2, 0), (1, 4)],
                reverse: false,
                extra: false,
            },
            Shape::Orthogonal {
                x: 0,
                y: 6,
                a: 13,
                b: 13,
                c: 1,
                d: 1,
                u: true,
                reverse: false,
            },
            Shape::Rect {
                x: 0,
                y: 25,
                w: 6,
                h: 7,
                reverse: false,
                rotate: 0,
                extra: false,
            },
            Shape::Star {
                x: 15,
                y: 0,
                radii: vec![7, 1, 2, 2, 1, 2, 1, 2, 1],
                phase: 0,
                reverse: false,
            },
        ],
        radius: 0.0,
        arc_segments: 4,
        // (2.25, 0.25) and (4.269940533470537, 1.3326559415819061) in the 4.5 m × 4 m bounds.
        candidates: grid_candidates(&[(0.5, 0.0625), (4.269940533470537 / 4.5, 1.3326559415819061 / 4.0)]),
    };
    check_visibility_graph(&spec).unwrap();
    check_planners(&spec, 0.0, &[1.0], &Parameters::default()).unwrap();
}

/// The oracle and the visibility graph on one explicit workspace and query.
fn check_explicit(
    obstacles: &[Vec<Point>],
    max: Point,
    radius: f64,
    arc_segments: u32,
    start: Point,
    goal: Point,
) {
    let workspace = Workspace {
        bounds: Bounds {
            min: pt(0.0, 0.0),
            max,
        },
        obstacles: obstacles
            .iter()
            .enumerate()
            .map(|(i, v)| Obstacle {
                id: format!("O{i}"),
                vertices: v.clone(),
            })
            .collect(),
    };
    let cspace = ConfigurationSpace::build(&workspace, radius, arc_segments).unwrap();
    let region = Region::from_rings(cspace.rings());
    let b = cspace.bounds();
    assert!(region.point_is_free(start) && region.point_is_free(goal));
    let expected = OracleGraph::new(&region, b.min, b.max).shortest_path(start, goal);
    let graph = VisibilityGraph::build(&cspace);
    for search in [Search::Dijkstra, Search::Astar] {
        let (found, _) = graph.shortest_path(&cspace, start, goal, search);
        assert_eq!(
            found.as_ref().map(|p| p.length),
            expected.as_ref().map(|p| p.length),
            "{search:?}: visibility graph {found:?}, oracle {expected:?}"
        );
    }
}

fn rectangle_points(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point> {
    vec![pt(x0, y0), pt(x1, y0), pt(x1, y1), pt(x0, y1)]
}

/// The only way down is a 0.23 m corridor between a rectangle and a bar that both reach the
/// bounds, crossed diagonally from the rectangle's top-right corner to the bar's bottom-left corner
/// (radius 0.01): start → (1.754, 4.01) → (1.76, 4.004) → (1.99, 1.996) → (1.996, 1.99) → goal,
/// length 5.6336. Every segment is free for both the crate's `segment_is_free` and the checker.
#[test]
fn regression_diagonal_through_a_corridor() {
    check_explicit(
        &[
            rectangle_points(0.0, 2.0, 1.75, 4.0),
            rectangle_points(2.0, 2.0, 5.5, 2.25),
            rectangle_points(2.0, 2.0, 2.25, 5.25),
        ],
        pt(5.5, 5.25),
        0.01,
        6,
        pt(1.6613375678793598, 4.074839513739414),
        pt(5.25, 0.75),
    );
}

/// A hole ring that touches itself: the pocket [3,7]² holds a triangular island (3,5), (5,5),
/// (5,6) attached to the pocket's wall at (3,5), all in one ring (as the union can return it).
/// Sliding along the island's bottom edge from the pinch is free; entering the island is not.
#[test]
fn regression_segments_at_a_pinch_inside_one_ring() {
    use fleetplan::geometry::Ring;
    let block = Ring::outer(vec![pt(1.0, 1.0), pt(9.0, 1.0), pt(9.0, 9.0), pt(1.0, 9.0)]);
    let pocket = Ring::hole(vec![
        pt(3.0, 3.0),
        pt(3.0, 5.0),
        pt(5.0, 5.0),
        pt(5.0, 6.0),
        pt(3.0, 5.0),
        pt(3.0, 7.0),
        pt(7.0, 7.0),
        pt(7.0, 3.0),
    ]);
    let rings = vec![block, pocket];
    let region = Region::from_rings(&rings);
    let mut wrong = Vec::new();
    let cspace = ConfigurationSpace::from_rings(
        Bounds {
            min: pt(0.0, 0.0),
            max: pt(10.0, 10.0),
        },
        0.0,
        rings,
    );
    for (p, q, free) in [
        (pt(3.0, 5.0), pt(5.0, 5.0), true),
        (pt(3.0, 5.0), pt(4.0, 4.0), true),
        (pt(3.0, 5.0), pt(4.0, 6.5), true),
        (pt(3.0, 5.0), pt(6.0, 5.0), true),
        (pt(3.0, 5.0), pt(3.0, 6.0), true),
        (pt(3.0, 5.0), pt(4.0, 5.4), false),
        (pt(3.0, 5.0), pt(2.0, 5.0), false),
        (pt(4.0, 4.0), pt(4.0, 5.0), true),
        (pt(4.0, 4.0), pt(4.0, 6.5), false),
    ] {
        assert_eq!(region.segment_is_free(p, q), free, "checker: {p:?} -> {q:?}");
        if cspace.segment_is_free(p, q) != free {
            wrong.push(format!(
                "{p:?} -> {q:?} should be {}",
                if free { "free" } else { "blocked" }
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "ConfigurationSpace::segment_is_free is wrong on: {wrong:?}"
    );
}
