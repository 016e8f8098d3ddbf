//! Shared helpers of the integration tests: an exact collision checker, distances and a brute-force
//! shortest-path oracle, written independently of `src/geometry` and `src/graph`.
//!
//! Exactness: every decision (orientation, coordinate comparison, "is this point inside") is made
//! with exact floating-point expansion arithmetic (Dekker/Shewchuk two-sum and FMA two-product)
//! behind a conservative floating-point filter. It is exact as long as no product underflows or
//! overflows, which holds for the coordinates of the maps the tests check (|x| between 1e-100 and
//! 1e100). Distances are plain floating point: they are measurements, compared with tolerances.
//!
//! Free-space semantics (the same contract as the crate's, derived here from first principles):
//! the material is the open interior of the obstacles; boundaries are free. A segment is free when
//! no point of it lies strictly inside the material.

#![allow(dead_code)]

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use fleetplan::geometry::Point;

pub fn pt(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

// ---------------------------------------------------------------------------------------------
// Exact arithmetic
// ---------------------------------------------------------------------------------------------

/// a + b = s + e exactly.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bv = s - a;
    let av = s - bv;
    (s, (a - av) + (b - bv))
}

/// a · b = p + e exactly (FMA).
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// Exact sign of the sum of `values`: grows a nonoverlapping expansion (Shewchuk's
/// GROW-EXPANSION) whose largest nonzero component carries the sign.
pub fn exact_sign_of_sum(values: &[f64]) -> i8 {
    let mut expansion: Vec<f64> = Vec::with_capacity(values.len() + 1);
    for &value in values {
        let mut q = value;
        for component in expansion.iter_mut() {
            let (s, e) = two_sum(q, *component);
            *component = e;
            q = s;
        }
        expansion.push(q);
    }
    for &c in expansion.iter().rev() {
        if c > 0.0 {
            return 1;
        }
        if c < 0.0 {
            return -1;
        }
    }
    0
}

/// The twelve exact terms whose sum is the orientation determinant of (a, b, c):
/// ax·by − ax·cy − bx·ay + bx·cy + cx·ay − cx·by.
fn orientation_terms(a: Point, b: Point, c: Point, out: &mut Vec<f64>) {
    let products = [
        (a.x, b.y, 1.0),
        (a.x, c.y, -1.0),
        (b.x, a.y, -1.0),
        (b.x, c.y, 1.0),
        (c.x, a.y, 1.0),
        (c.x, b.y, -1.0),
    ];
    for (x, y, sign) in products {
        let (p, e) = two_product(x, y);
        out.push(sign * p);
        out.push(sign * e);
    }
}

/// Approximate orientation determinant and its magnitude sum (for the error bound).
fn orientation_approx(a: Point, b: Point, c: Point) -> (f64, f64) {
    let left = (a.x - c.x) * (b.y - c.y);
    let right = (a.y - c.y) * (b.x - c.x);
    (left - right, left.abs() + right.abs())
}

/// Exact orientation of (a, b, c): +1 when c is left of a→b, −1 right, 0 collinear.
pub fn orient(a: Point, b: Point, c: Point) -> i8 {
    let (det, sum) = orientation_approx(a, b, c);
    // Shewchuk's first-stage bound is (3 + 16ε)ε·sum ≈ 3.3e-16·sum; be generous.
    if sum.is_finite() && det.abs() > 1e-15 * sum {
        return if det > 0.0 { 1 } else { -1 };
    }
    let mut terms = Vec::with_capacity(12);
    orientation_terms(a, b, c, &mut terms);
    exact_sign_of_sum(&terms)
}

/// Exact orientation of (a, b, m) where m = (u + v) / 2 (the orientation is affine in m).
fn orient_half(a: Point, b: Point, u: Point, v: Point) -> i8 {
    if u == v {
        return orient(a, b, u);
    }
    let (du, su) = orientation_approx(a, b, u);
    let (dv, sv) = orientation_approx(a, b, v);
    let det = du + dv;
    let sum = su + sv;
    if sum.is_finite() && det.abs() > 2e-15 * sum {
        return if det > 0.0 { 1 } else { -1 };
    }
    let mut terms = Vec::with_capacity(24);
    orientation_terms(a, b, u, &mut terms);
    orientation_terms(a, b, v, &mut terms);
    exact_sign_of_sum(&terms)
}

/// Exact sign of c − (u + v)/2.
fn compare_half(c: f64, u: f64, v: f64) -> i8 {
    if c > u.max(v) {
        return 1;
    }
    if c < u.min(v) {
        return -1;
    }
    if u == v {
        return if c > u {
            1
        } else if c < u {
            -1
        } else {
            0
        };
    }
    exact_sign_of_sum(&[2.0 * c, -u, -v])
}

fn sign_cmp(a: f64, b: f64) -> i8 {
    if a > b {
        1
    } else if a < b {
        -1
    } else {
        0
    }
}

/// For v collinear with p ≠ q: is v strictly between them?
fn strictly_between(p: Point, q: Point, v: Point) -> bool {
    if p.x != q.x {
        (p.x < v.x && v.x < q.x) || (q.x < v.x && v.x < p.x)
    } else {
        (p.y < v.y && v.y < q.y) || (q.y < v.y && v.y < p.y)
    }
}

/// For v collinear with p, q: is v on the closed segment [p, q]?
fn on_closed(p: Point, q: Point, v: Point) -> bool {
    v.x >= p.x.min(q.x) && v.x <= p.x.max(q.x) && v.y >= p.y.min(q.y) && v.y <= p.y.max(q.y)
}

/// Do the closed segments [a, b] and [c, d] share a point? Exact.
pub fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o1 = orient(a, b, c);
    let o2 = orient(a, b, d);
    let o3 = orient(c, d, a);
    let o4 = orient(c, d, b);
    if o1 * o2 < 0 && o3 * o4 < 0 {
        return true;
    }
    (o1 == 0 && on_closed(a, b, c))
        || (o2 == 0 && on_closed(a, b, d))
        || (o3 == 0 && on_closed(c, d, a))
        || (o4 == 0 && on_closed(c, d, b))
}

/// Do the segments cross at a single point interior to both? Exact.
pub fn segments_cross_properly(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o1 = orient(a, b, c);
    let o2 = orient(a, b, d);
    if o1 * o2 >= 0 {
        return false;
    }
    let o3 = orient(c, d, a);
    let o4 = orient(c, d, b);
    o3 * o4 < 0
}

// ---------------------------------------------------------------------------------------------
// Regions: unions of polygons, exact point and segment tests
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    Inside,
    Outside,
    Boundary,
}

#[derive(Debug, Clone)]
struct Edge {
    a: Point,
    b: Point,
    min: Point,
    max: Point,
}

#[derive(Debug, Clone, Default)]
struct Component {
    edges: Vec<Edge>,
    vertices: Vec<Point>,
    min: Point,
    max: Point,
}

impl Component {
    fn new(loops: &[Vec<Point>]) -> Self {
        let mut edges = Vec::new();
        let mut vertices = Vec::new();
        let mut min = pt(f64::INFINITY, f64::INFINITY);
        let mut max = pt(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for ring in loops {
            let n = ring.len();
            for i in 0..n {
                let a = ring[i];
                let b = ring[(i + 1) % n];
                vertices.push(a);
                let emin = pt(a.x.min(b.x), a.y.min(b.y));
                let emax = pt(a.x.max(b.x), a.y.max(b.y));
                min = pt(min.x.min(emin.x), min.y.min(emin.y));
                max = pt(max.x.max(emax.x), max.y.max(emax.y));
                edges.push(Edge {
                    a,
                    b,
                    min: emin,
                    max: emax,
                });
            }
        }
        Self {
            edges,
            vertices,
            min,
            max,
        }
    }

    /// Even-odd location of m = (u + v)/2 (a plain point when u == v). Orientation-independent:
    /// holes, islands in holes and either winding direction all work.
    fn locate_half(&self, u: Point, v: Point) -> Location {
        let lo = pt(u.x.min(v.x), u.y.min(v.y));
        let hi = pt(u.x.max(v.x), u.y.max(v.y));
        if hi.x < self.min.x || lo.x > self.max.x || hi.y < self.min.y || lo.y > self.max.y {
            return Location::Outside;
        }
        let mut inside = false;
        for edge in &self.edges {
            // Entirely above, below or left of m: neither contains m nor crosses the ray to +x.
            if edge.min.y > hi.y || edge.max.y < lo.y || edge.max.x < lo.x {
                continue;
            }
            let ya = compare_half(edge.a.y, u.y, v.y);
            let yb = compare_half(edge.b.y, u.y, v.y);
            if (ya > 0 && yb > 0) || (ya < 0 && yb < 0) {
                continue;
            }
            let xa = compare_half(edge.a.x, u.x, v.x);
            let xb = compare_half(edge.b.x, u.x, v.x);
            if xa < 0 && xb < 0 {
                continue;
            }
            let side = orient_half(edge.a, edge.b, u, v);
            if side == 0 && xa * xb <= 0 && ya * yb <= 0 {
                return Location::Boundary;
            }
            // Half-open rule: an endpoint exactly at m's height counts as below.
            let a_above = ya > 0;
            let b_above = yb > 0;
            if a_above != b_above {
                let crosses_right = if b_above { side > 0 } else { side < 0 };
                if crosses_right {
                    inside = !inside;
                }
            }
        }
        if inside {
            Location::Inside
        } else {
            Location::Outside
        }
    }
}

/// A union of obstacle components. Each component is a set of closed loops whose material is
/// decided by the even-odd rule; a point is in the material when it is strictly inside at least
/// one component.
#[derive(Debug, Clone, Default)]
pub struct Region {
    components: Vec<Component>,
}

impl Region {
    /// The C-space rings, one even-odd component (rings have disjoint interiors).
    pub fn from_ring_points(rings: &[Vec<Point>]) -> Self {
        Self {
            components: vec![Component::new(rings)],
        }
    }

    pub fn from_rings(rings: &[fleetplan::geometry::Ring]) -> Self {
        let loops: Vec<Vec<Point>> = rings.iter().map(|r| r.points().to_vec()).collect();
        Self::from_ring_points(&loops)
    }

    /// Original obstacles: each simple polygon its own component (they may overlap).
    pub fn from_polygons(polygons: &[Vec<Point>]) -> Self {
        Self {
            components: polygons
                .iter()
                .map(|p| Component::new(std::slice::from_ref(p)))
                .collect(),
        }
    }

    fn locate_half(&self, u: Point, v: Point) -> Location {
        let mut on_boundary = false;
        for component in &self.components {
            match component.locate_half(u, v) {
                Location::Inside => return Location::Inside,
                Location::Boundary => on_boundary = true,
                Location::Outside => {}
            }
        }
        if on_boundary {
            Location::Boundary
        } else {
            Location::Outside
        }
    }

    pub fn locate(&self, p: Point) -> Location {
        self.locate_half(p, p)
    }

    /// Not strictly inside the material (boundaries are free).
    pub fn point_is_free(&self, p: Point) -> bool {
        self.locate(p) != Location::Inside
    }

    /// Does the closed segment [p, q] avoid the material? Exact.
    ///
    /// Method: a proper crossing of an obstacle edge is blocked (one side of an edge of a simple
    /// polygon is always material). Otherwise the segment meets the boundaries only at obstacle
    /// vertices lying on it and along collinear edges; split it at those vertices and locate the
    /// exact midpoint of every piece (a midpoint on a boundary is free).
    pub fn segment_is_free(&self, p: Point, q: Point) -> bool {
        if !self.point_is_free(p) || !self.point_is_free(q) {
            return false;
        }
        if p == q {
            return true;
        }
        let lo = pt(p.x.min(q.x), p.y.min(q.y));
        let hi = pt(p.x.max(q.x), p.y.max(q.y));
        let mut events = vec![p, q];
        for component in &self.components {
            if component.max.x < lo.x
                || component.min.x > hi.x
                || component.max.y < lo.y
                || component.min.y > hi.y
            {
                continue;
            }
            for edge in &component.edges {
                if edge.max.x < lo.x || edge.min.x > hi.x || edge.max.y < lo.y || edge.min.y > hi.y {
                    continue;
                }
                let oa = orient(p, q, edge.a);
                let ob = orient(p, q, edge.b);
                if oa * ob < 0 {
                    let op = orient(edge.a, edge.b, p);
                    let oq = orient(edge.a, edge.b, q);
                    if op * oq < 0 {
                        return false;
                    }
                }
                if oa == 0 && strictly_between(p, q, edge.a) {
                    events.push(edge.a);
                }
                if ob == 0 && strictly_between(p, q, edge.b) {
                    events.push(edge.b);
                }
            }
        }
        let along_x = p.x != q.x;
        let forward = if along_x { q.x > p.x } else { q.y > p.y };
        events.sort_by(|s, t| {
            let order = if along_x {
                s.x.total_cmp(&t.x)
            } else {
                s.y.total_cmp(&t.y)
            };
            if forward {
                order
            } else {
                order.reverse()
            }
        });
        events.dedup();
        events
            .windows(2)
            .all(|w| self.locate_half(w[0], w[1]) != Location::Inside)
    }

    /// Is every segment of the polyline free?
    pub fn path_is_free(&self, waypoints: &[Point]) -> Result<(), String> {
        for (i, w) in waypoints.windows(2).enumerate() {
            if !self.segment_is_free(w[0], w[1]) {
                return Err(format!("segment {i} {:?} -> {:?} enters an obstacle", w[0], w[1]));
            }
        }
        if waypoints.len() == 1 && !self.point_is_free(waypoints[0]) {
            return Err(format!("point {:?} is inside an obstacle", waypoints[0]));
        }
        Ok(())
    }

    /// All vertices of all loops.
    pub fn vertices(&self) -> Vec<Point> {
        self.components
            .iter()
            .flat_map(|c| c.vertices.iter().copied())
            .collect()
    }
}

/// Is `p` in the closed axis-aligned box [min, max]?
pub fn in_box(p: Point, min: Point, max: Point) -> bool {
    p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y
}

// ---------------------------------------------------------------------------------------------
// Polygon sanity
// ---------------------------------------------------------------------------------------------

/// Twice the signed area (shoelace).
pub fn twice_area(points: &[Point]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let a = points[i];
            let b = points[(i + 1) % n];
            a.x * b.y - b.x * a.y
        })
        .sum()
}

/// Is the polygon simple (no repeated vertex, non-adjacent edges disjoint, adjacent edges meet
/// only at their shared vertex) with nonzero area? Exact.
pub fn is_simple_polygon(points: &[Point]) -> bool {
    let n = points.len();
    if n < 3 {
        return false;
    }
    for i in 0..n {
        for j in (i + 1)..n {
            if points[i] == points[j] {
                return false;
            }
        }
    }
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        for j in (i + 1)..n {
            let c = points[j];
            let d = points[(j + 1) % n];
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if adjacent {
                // Shared vertex; they must not fold back over each other.
                let (shared, x, y) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                if orient(x, shared, y) == 0 {
                    let dot = (x - shared).dot(&(y - shared));
                    if dot > 0.0 {
                        return false;
                    }
                }
            } else if segments_intersect(a, b, c, d) {
                return false;
            }
        }
    }
    twice_area(points) != 0.0
}

// ---------------------------------------------------------------------------------------------
// Distances
// ---------------------------------------------------------------------------------------------

pub fn distance(a: Point, b: Point) -> f64 {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt()
}

pub fn point_segment_distance(v: Point, a: Point, b: Point) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let length_squared = dx * dx + dy * dy;
    if length_squared == 0.0 {
        return distance(v, a);
    }
    let t = (((v.x - a.x) * dx + (v.y - a.y) * dy) / length_squared).clamp(0.0, 1.0);
    distance(v, pt(a.x + t * dx, a.y + t * dy))
}

pub fn segment_segment_distance(p: Point, q: Point, a: Point, b: Point) -> f64 {
    if segments_intersect(p, q, a, b) {
        return 0.0;
    }
    point_segment_distance(p, a, b)
        .min(point_segment_distance(q, a, b))
        .min(point_segment_distance(a, p, q))
        .min(point_segment_distance(b, p, q))
}

/// Distance from the segment [p, q] to the closed polygon (0 when it touches or enters it).
pub fn segment_polygon_distance(p: Point, q: Point, polygon: &[Point]) -> f64 {
    let component = Component::new(std::slice::from_ref(&polygon.to_vec()));
    if component.locate_half(p, p) != Location::Outside {
        return 0.0;
    }
    let n = polygon.len();
    (0..n)
        .map(|i| segment_segment_distance(p, q, polygon[i], polygon[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Smallest distance from the polyline to any of the polygons; `None` without polygons.
pub fn path_clearance(waypoints: &[Point], polygons: &[Vec<Point>]) -> Option<f64> {
    if polygons.is_empty() || waypoints.is_empty() {
        return None;
    }
    let segments: Vec<(Point, Point)> = if waypoints.len() == 1 {
        vec![(waypoints[0], waypoints[0])]
    } else {
        waypoints.windows(2).map(|w| (w[0], w[1])).collect()
    };
    let mut best = f64::INFINITY;
    for (p, q) in segments {
        for polygon in polygons {
            best = best.min(segment_polygon_distance(p, q, polygon));
        }
    }
    Some(best)
}

pub fn path_length(waypoints: &[Point]) -> f64 {
    waypoints.windows(2).map(|w| distance(w[0], w[1])).sum()
}

// ---------------------------------------------------------------------------------------------
// Brute-force shortest-path oracle
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
pub struct OraclePath {
    pub waypoints: Vec<Point>,
    pub length: f64,
}

#[derive(PartialEq)]
struct State(f64, usize);
impl Eq for State {}
impl PartialOrd for State {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for State {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Dijkstra on a dense graph given by an adjacency matrix of optional weights.
pub fn dijkstra(points: &[Point], adjacent: &[Vec<bool>], start: usize, goal: usize) -> Option<OraclePath> {
    let n = points.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut previous = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    dist[start] = 0.0;
    heap.push(State(0.0, start));
    while let Some(State(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        if u == goal {
            break;
        }
        for v in 0..n {
            if adjacent[u][v] {
                let nd = d + distance(points[u], points[v]);
                if nd < dist[v] {
                    dist[v] = nd;
                    previous[v] = u;
                    heap.push(State(nd, v));
                }
            }
        }
    }
    if !dist[goal].is_finite() {
        return None;
    }
    let mut waypoints = vec![points[goal]];
    let mut at = goal;
    while at != start {
        at = previous[at];
        waypoints.push(points[at]);
    }
    waypoints.reverse();
    Some(OraclePath {
        waypoints,
        length: dist[goal],
    })
}

/// The brute-force visibility graph of the closed free space of `region` ∩ [min, max]: ALL
/// obstacle vertices in the box (convex or not), every pair tested edge by edge. Queries add start
/// and goal and run Dijkstra.
pub struct OracleGraph<'a> {
    region: &'a Region,
    points: Vec<Point>,
    adjacent: Vec<Vec<bool>>,
}

impl<'a> OracleGraph<'a> {
    pub fn new(region: &'a Region, min: Point, max: Point) -> Self {
        let mut points: Vec<Point> = Vec::new();
        for v in region.vertices() {
            if in_box(v, min, max) && !points.contains(&v) {
                points.push(v);
            }
        }
        let n = points.len();
        let mut adjacent = vec![vec![false; n + 2]; n + 2];
        for i in 0..n {
            for j in (i + 1)..n {
                if region.segment_is_free(points[i], points[j]) {
                    adjacent[i][j] = true;
                    adjacent[j][i] = true;
                }
            }
        }
        Self {
            region,
            points,
            adjacent,
        }
    }

    /// Shortest path between two free points of the box.
    pub fn shortest_path(&self, start: Point, goal: Point) -> Option<OraclePath> {
        let n = self.points.len();
        let mut points = self.points.clone();
        points.push(start);
        points.push(goal);
        let mut adjacent = self.adjacent.clone();
        for (k, query) in [(n, start), (n + 1, goal)] {
            for i in 0..n + 2 {
                if i != k && self.region.segment_is_free(query, points[i]) {
                    adjacent[k][i] = true;
                    adjacent[i][k] = true;
                }
            }
        }
        dijkstra(&points, &adjacent, n, n + 1)
    }
}

/// One-off oracle query (see [`OracleGraph`]).
pub fn oracle_shortest_path(
    region: &Region,
    min: Point,
    max: Point,
    start: Point,
    goal: Point,
) -> Option<OraclePath> {
    OracleGraph::new(region, min, max).shortest_path(start, goal)
}

/// |a − b| ≤ rel·max(|a|, |b|, 1).
pub fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
}

// ---------------------------------------------------------------------------------------------
// Checker self-tests (run in every test binary that includes this module; cheap)
// ---------------------------------------------------------------------------------------------

pub fn self_test() {
    let square = vec![pt(4.0, 4.0), pt(6.0, 4.0), pt(6.0, 6.0), pt(4.0, 6.0)];
    let region = Region::from_polygons(std::slice::from_ref(&square));
    assert!(!region.segment_is_free(pt(1.0, 5.0), pt(9.0, 5.0)));
    assert!(region.segment_is_free(pt(2.0, 6.0), pt(6.0, 2.0)), "grazes (4,4)");
    assert!(!region.segment_is_free(pt(4.0, 4.0), pt(6.0, 6.0)), "diagonal");
    assert!(
        region.segment_is_free(pt(2.0, 4.0), pt(8.0, 4.0)),
        "along an edge"
    );
    assert!(!region.segment_is_free(pt(5.0, 4.0), pt(5.0, 9.0)));
    assert!(region.segment_is_free(pt(5.0, 4.0), pt(5.0, 1.0)));
    assert!(!region.point_is_free(pt(5.0, 5.0)));
    assert!(region.point_is_free(pt(4.0, 5.0)));
    // Exact orientation where naive arithmetic fails.
    assert_eq!(orient(pt(0.5, 0.5), pt(12.0, 12.0), pt(24.0, 24.0)), 0);
    assert_eq!(
        orient(pt(0.5 + f64::EPSILON, 0.5), pt(12.0, 12.0), pt(24.0, 24.0)),
        -1
    );
    // Holes are free pockets, orientation does not matter.
    let outer = vec![pt(1.0, 1.0), pt(9.0, 1.0), pt(9.0, 9.0), pt(1.0, 9.0)];
    let hole = vec![pt(3.0, 3.0), pt(3.0, 7.0), pt(7.0, 7.0), pt(7.0, 3.0)];
    let rings = Region::from_ring_points(&[outer, hole]);
    assert!(rings.point_is_free(pt(5.0, 5.0)));
    assert!(!rings.point_is_free(pt(2.0, 5.0)));
    assert!(rings.segment_is_free(pt(3.0, 3.0), pt(7.0, 7.0)));
    assert!(!rings.segment_is_free(pt(5.0, 5.0), pt(0.5, 5.0)));
    // Two squares touching at a corner: passing through the pinch is free.
    let a = vec![pt(0.0, 0.0), pt(1.0, 0.0), pt(1.0, 1.0), pt(0.0, 1.0)];
    let b = vec![pt(1.0, 1.0), pt(2.0, 1.0), pt(2.0, 2.0), pt(1.0, 2.0)];
    let pinch = Region::from_polygons(&[a, b]);
    assert!(pinch.segment_is_free(pt(0.0, 2.0), pt(2.0, 0.0)));
    assert!(!pinch.segment_is_free(pt(0.0, 0.0), pt(2.0, 2.0)));
    // Distances.
    assert!(close(
        segment_polygon_distance(pt(1.0, 7.0), pt(9.0, 7.0), &square),
        1.0,
        1e-12
    ));
    assert_eq!(segment_polygon_distance(pt(5.0, 5.0), pt(5.1, 5.1), &square), 0.0);
    assert!(is_simple_polygon(&square));
    assert!(!is_simple_polygon(&[
        pt(0.0, 0.0),
        pt(1.0, 1.0),
        pt(1.0, 0.0),
        pt(0.0, 1.0)
    ]));
    assert!(!is_simple_polygon(&[pt(0.0, 0.0), pt(1.0, 0.0), pt(2.0, 0.0)]));
}
