//! The roadmap a robot is searched on when its corridor has no conflict-free plan, before the
//! whole graph: the region around a static detour that keeps clear of the robots parked for ever
//! (at their goals), as an induced subgraph of the wider roadmap.
//!
//! Why: a corridor fails mostly because an earlier robot parks on it for good. Space-time search
//! of the whole visibility graph then floods every vertex the goal distance underestimates, tens
//! of thousands of states on a 2,000-rack floor (4-7 s per robot, seen at 250 robots). A static
//! A* around the parked discs costs milliseconds and names the aisle to take; SIPP on its
//! neighbourhood then decides the timing. The region only narrows the search: every plan found
//! in it is checked against every reservation like any other, so safety never depends on the
//! static test (plain floating point, a choice of where to look).

use rustc_hash::FxHashMap;
use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::safe_intervals::{segment_distance, PLANNING_SLACK};
use crate::geometry::{distance, Point};
use crate::graph::SpatialGraph;

/// Discs standing still for ever (robots at their goals), bucketed in a uniform grid.
#[derive(Debug, Clone)]
pub struct ParkedDiscs {
    discs: Vec<(Point, f64)>,
    /// Side of a square cell, metres.
    cell_size: f64,
    cells: FxHashMap<(i64, i64), Vec<u32>>,
    /// Largest radius, metres.
    largest_radius: f64,
}

impl ParkedDiscs {
    /// No discs; queries will reach about `reach` metres (cells of twice that, at least 0.5 m).
    pub fn with_reach(reach: f64) -> Self {
        Self {
            discs: Vec::new(),
            cell_size: (2.0 * reach).max(0.5),
            cells: FxHashMap::default(),
            largest_radius: 0.0,
        }
    }

    /// Adds a disc of `radius` metres standing at `centre`.
    pub fn push(&mut self, centre: Point, radius: f64) {
        if !centre.x.is_finite() || !centre.y.is_finite() {
            return;
        }
        self.largest_radius = self.largest_radius.max(radius);
        let cell = (self.cell_of(centre.x), self.cell_of(centre.y));
        self.cells.entry(cell).or_default().push(self.discs.len() as u32);
        self.discs.push((centre, radius));
    }

    fn cell_of(&self, value: f64) -> i64 {
        // Saturating float-to-int conversion.
        (value / self.cell_size).floor() as i64
    }

    /// Does the segment `a`–`b`, swept by a disc of `radius`, come within `margin` metres of a
    /// parked disc?
    pub fn blocks(&self, a: Point, b: Point, radius: f64, margin: f64) -> bool {
        if self.discs.is_empty() {
            return false;
        }
        let grow = radius + self.largest_radius + margin + PLANNING_SLACK;
        let hit = |&(centre, other): &(Point, f64)| {
            segment_distance(a, b, centre, centre) < radius + other + margin + PLANNING_SLACK
        };
        let (x0, x1) = (
            self.cell_of(a.x.min(b.x) - grow),
            self.cell_of(a.x.max(b.x) + grow),
        );
        let (y0, y1) = (
            self.cell_of(a.y.min(b.y) - grow),
            self.cell_of(a.y.max(b.y) + grow),
        );
        let cells = (x1.saturating_sub(x0) + 1).saturating_mul(y1.saturating_sub(y0) + 1);
        if cells as usize > self.cells.len() {
            return self.discs.iter().any(hit);
        }
        (y0..=y1).any(|row| {
            (x0..=x1).any(|column| {
                self.cells
                    .get(&(column, row))
                    .is_some_and(|numbers| numbers.iter().any(|&n| hit(&self.discs[n as usize])))
            })
        })
    }
}

/// A roadmap seen through a set of allowed vertices: the others and their edges are left out.
/// Vertex numbers are those of the underlying roadmap, so its distance tables stay valid bounds.
#[derive(Debug)]
pub struct Restricted<'a> {
    roadmap: &'a dyn SpatialGraph,
    allowed: Vec<bool>,
}

impl SpatialGraph for Restricted<'_> {
    fn vertex_count(&self) -> usize {
        self.roadmap.vertex_count()
    }

    fn point(&self, vertex: usize) -> Point {
        self.roadmap.point(vertex)
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        if !self.allowed[vertex] {
            out.clear();
            return;
        }
        self.roadmap.neighbours_into(vertex, out);
        out.retain(|&(next, _)| self.allowed[next]);
    }
}

/// The roadmap with the edges a disc of `radius` cannot drive past the parked discs, as the
/// static searches see it (costs = lengths).
#[derive(Debug)]
struct AroundParked<'a> {
    roadmap: &'a dyn SpatialGraph,
    parked: &'a ParkedDiscs,
    radius: f64,
    margin: f64,
    scratch: RefCell<Vec<(usize, f64)>>,
}

impl<'a> AroundParked<'a> {
    fn new(roadmap: &'a dyn SpatialGraph, parked: &'a ParkedDiscs, radius: f64, margin: f64) -> Self {
        Self {
            roadmap,
            parked,
            radius,
            margin,
            scratch: RefCell::new(Vec::new()),
        }
    }
}

impl SpatialGraph for AroundParked<'_> {
    fn vertex_count(&self) -> usize {
        self.roadmap.vertex_count()
    }

    fn point(&self, vertex: usize) -> Point {
        self.roadmap.point(vertex)
    }

    fn for_each_neighbour<F: FnMut(usize, f64)>(&self, vertex: usize, mut visit: F) {
        let mut neighbours = self.scratch.borrow_mut();
        self.roadmap.neighbours_into(vertex, &mut neighbours);
        let here = self.roadmap.point(vertex);
        for &(next, _) in neighbours.iter() {
            let there = self.roadmap.point(next);
            if !self.parked.blocks(here, there, self.radius, self.margin) {
                visit(next, distance(here, there));
            }
        }
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        self.for_each_neighbour(vertex, |neighbour, cost| out.push((neighbour, cost)));
    }
}

/// The shortest static path (vertices) of a disc of `radius` metres from `start` to `goal` on
/// `roadmap` around the `parked` discs, kept `margin` metres clear; `None` when there is none.
///
/// Lazy A* (straight-line bound): an edge is tested against the parked discs only when the
/// search is about to settle a vertex through it, not whenever a vertex is expanded. On a
/// visibility graph a vertex has hundreds of edges, most never on the way, and the disc test was
/// most of a detour's cost. Written here because the graph searches of [`crate::graph::search`]
/// relax every edge they see; every entry of the queue is kept (an entry whose edge turns out
/// blocked must not hide a dearer one that is not), so the path is a shortest one.
pub fn static_detour(
    roadmap: &dyn SpatialGraph,
    start: usize,
    goal: usize,
    radius: f64,
    margin: f64,
    parked: &ParkedDiscs,
) -> Option<Vec<usize>> {
    let vertex_count = roadmap.vertex_count();
    if start >= vertex_count || goal >= vertex_count {
        return None;
    }
    let goal_point = roadmap.point(goal);
    // Shrunk so that rounding never makes the Euclidean bound exceed a path's length.
    let bound = |vertex: usize| distance(roadmap.point(vertex), goal_point) * (1.0 - 1e-12);
    let mut parent = vec![usize::MAX; vertex_count];
    let mut settled = vec![false; vertex_count];
    let mut queue = BinaryHeap::new();
    queue.push(Entry {
        estimate: bound(start),
        cost: 0.0,
        vertex: start,
        via: usize::MAX,
    });
    let mut neighbours = Vec::new();
    while let Some(Entry {
        cost, vertex, via, ..
    }) = queue.pop()
    {
        if settled[vertex] {
            continue;
        }
        let here = roadmap.point(vertex);
        if via != usize::MAX && parked.blocks(roadmap.point(via), here, radius, margin) {
            continue;
        }
        settled[vertex] = true;
        parent[vertex] = via;
        if vertex == goal {
            let mut path = vec![goal];
            while let Some(&last) = path.last() {
                match parent[last] {
                    usize::MAX => break,
                    previous => path.push(previous),
                }
            }
            path.reverse();
            return Some(path);
        }
        roadmap.neighbours_into(vertex, &mut neighbours);
        for &(next, _) in &neighbours {
            if next < vertex_count && !settled[next] {
                let cost = cost + distance(here, roadmap.point(next));
                queue.push(Entry {
                    estimate: cost + bound(next),
                    cost,
                    vertex: next,
                    via: vertex,
                });
            }
        }
    }
    None
}

/// A queue entry of [`static_detour`]: `vertex` reached from `via` at `cost` metres, ordered by
/// the smallest `estimate` (cost plus the straight-line bound) first.
#[derive(Debug, Clone, Copy)]
struct Entry {
    estimate: f64,
    cost: f64,
    vertex: usize,
    via: usize,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .estimate
            .total_cmp(&self.estimate)
            .then_with(|| self.cost.total_cmp(&other.cost))
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}

/// Does every edge of `path` keep clear of the `parked` discs? (Then it is still the shortest
/// static detour: more parked discs only remove ways.)
pub fn path_is_clear(
    roadmap: &dyn SpatialGraph,
    path: &[usize],
    radius: f64,
    margin: f64,
    parked: &ParkedDiscs,
) -> bool {
    path.windows(2)
        .all(|pair| !parked.blocks(roadmap.point(pair[0]), roadmap.point(pair[1]), radius, margin))
}

/// The region of `roadmap` to search a robot of `radius` metres in before the whole roadmap:
/// the vertices of `path` (its [`static_detour`]), every vertex within `near` metres of one of
/// them that is joined to it and not itself blocked, and every vertex within `ball` metres of
/// the path's ends reached through unblocked edges (where a robot waits for its goal or makes
/// way at its start).
pub fn region_around<'a>(
    roadmap: &'a dyn SpatialGraph,
    path: &[usize],
    radius: f64,
    margin: f64,
    parked: &ParkedDiscs,
    near: f64,
    ball: f64,
) -> Restricted<'a> {
    let around = AroundParked::new(roadmap, parked, radius, margin);
    let mut allowed = vec![false; roadmap.vertex_count()];
    let mut neighbours = Vec::new();
    for &vertex in path {
        allowed[vertex] = true;
        let here = roadmap.point(vertex);
        roadmap.neighbours_into(vertex, &mut neighbours);
        for &(next, _) in &neighbours {
            let there = roadmap.point(next);
            if !allowed[next] && distance(here, there) <= near && !parked.blocks(there, there, radius, margin)
            {
                allowed[next] = true;
            }
        }
    }
    for centre in [path.first(), path.last()].into_iter().flatten() {
        flood_within(&around, *centre, ball, &mut allowed);
    }
    Restricted { roadmap, allowed }
}

/// Marks every vertex within `ball` metres of `centre` (straight-line) that is joined to it by
/// unblocked edges through such vertices.
fn flood_within(around: &AroundParked<'_>, centre: usize, ball: f64, allowed: &mut [bool]) {
    let middle = around.roadmap.point(centre);
    let mut reached = vec![centre];
    let mut seen = std::collections::HashSet::from([centre]);
    while let Some(vertex) = reached.pop() {
        allowed[vertex] = true;
        around.for_each_neighbour(vertex, |next, _| {
            if distance(around.roadmap.point(next), middle) <= ball && seen.insert(next) {
                reached.push(next);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::graph::Roadmap;

    /// Two parallel lanes y = 0 and y = 4 from x = 0 to x = 10, joined at both ends, with a
    /// pocket vertex beside each lane's middle.
    fn two_lanes() -> Roadmap {
        let points = vec![
            p(0.0, 0.0),
            p(5.0, 0.0),
            p(10.0, 0.0),
            p(0.0, 4.0),
            p(5.0, 4.0),
            p(10.0, 4.0),
            p(5.0, 1.0),
            p(5.0, 3.0),
        ];
        let mut roadmap = Roadmap::new(points.clone());
        for (a, b) in [(0, 1), (1, 2), (3, 4), (4, 5), (0, 3), (2, 5), (1, 6), (4, 7)] {
            roadmap.add_edge(a, b, distance(points[a], points[b]));
        }
        roadmap
    }

    #[test]
    fn the_detour_takes_the_free_lane_and_its_pocket() {
        let roadmap = two_lanes();
        let mut parked = ParkedDiscs::with_reach(1.0);
        parked.push(p(7.5, 0.0), 0.3);
        let path = static_detour(&roadmap, 0, 2, 0.3, 0.1, &parked).expect("a detour");
        assert_eq!(path, vec![0, 3, 4, 5, 2]);
        assert!(path_is_clear(&roadmap, &path, 0.3, 0.1, &parked));
        assert!(!path_is_clear(&roadmap, &[0, 1, 2], 0.3, 0.1, &parked));
        let region = region_around(&roadmap, &path, 0.3, 0.1, &parked, 1.5, 0.0);
        let allowed: Vec<usize> = (0..8).filter(|&v| region.allowed[v]).collect();
        assert_eq!(allowed, vec![0, 2, 3, 4, 5, 7]);
        let mut out = Vec::new();
        region.neighbours_into(0, &mut out);
        assert_eq!(out.iter().map(|n| n.0).collect::<Vec<_>>(), vec![3]);
    }

    #[test]
    fn no_detour_when_the_goal_is_taken() {
        let roadmap = two_lanes();
        let mut parked = ParkedDiscs::with_reach(1.0);
        parked.push(p(10.0, 0.0), 0.3);
        assert!(static_detour(&roadmap, 0, 2, 0.3, 0.1, &parked).is_none());
    }

    #[test]
    fn the_balls_take_in_what_lies_near_the_ends() {
        let roadmap = two_lanes();
        let parked = ParkedDiscs::with_reach(1.0);
        let path = static_detour(&roadmap, 0, 2, 0.3, 0.1, &parked).expect("a path");
        assert_eq!(path, vec![0, 1, 2]);
        let region = region_around(&roadmap, &path, 0.3, 0.1, &parked, 0.5, 4.0);
        let allowed: Vec<usize> = (0..8).filter(|&v| region.allowed[v]).collect();
        // Pocket 6 is 1 m from vertex 1 (beyond `near`); 3 and 5 are 4 m from the ends.
        assert_eq!(allowed, vec![0, 1, 2, 3, 5]);
    }

    #[test]
    fn blocking_counts_radii_and_margin() {
        let mut parked = ParkedDiscs::with_reach(1.0);
        parked.push(p(0.0, 1.0), 0.3);
        assert!(parked.blocks(p(-5.0, 0.0), p(5.0, 0.0), 0.3, 0.41));
        assert!(!parked.blocks(p(-5.0, 0.0), p(5.0, 0.0), 0.3, 0.39));
        // A long segment whose box covers more cells than are filled scans the discs directly.
        assert!(parked.blocks(p(-500.0, 0.0), p(500.0, 2.0), 0.3, 0.5));
        assert!(!ParkedDiscs::with_reach(1.0).blocks(p(0.0, 0.0), p(1.0, 0.0), 0.3, 0.1));
    }

    /// The lazy search finds paths exactly as short as an eager A* that tests every edge it
    /// relaxes (the graph search of `crate::graph::search` over [`AroundParked`]), and clear.
    #[test]
    fn the_lazy_detour_is_as_short_as_the_eager_search() {
        let mut uniform = crate::geometry::uniform(0x9e37_79b9_7f4a_7c15);
        let side = 12;
        for _ in 0..40 {
            let points: Vec<Point> = (0..side * side)
                .map(|i| {
                    p(
                        (i % side) as f64 + 0.2 * uniform(),
                        (i / side) as f64 + 0.2 * uniform(),
                    )
                })
                .collect();
            let mut roadmap = Roadmap::new(points.clone());
            for i in 0..side * side {
                for j in [i + 1, i + side, i + side + 1] {
                    let same_row = j != i + 1 || (i + 1) % side != 0;
                    let diagonal_ok = j != i + side + 1 || (i + 1) % side != 0;
                    if j < side * side && same_row && diagonal_ok && uniform() < 0.8 {
                        roadmap.add_edge(i, j, distance(points[i], points[j]));
                    }
                }
            }
            let mut parked = ParkedDiscs::with_reach(1.0);
            for _ in 0..25 {
                parked.push(p(uniform() * side as f64, uniform() * side as f64), 0.2);
            }
            let (start, goal) = (0, side * side - 1);
            let lazy = static_detour(&roadmap, start, goal, 0.2, 0.05, &parked);
            let around = AroundParked::new(&roadmap, &parked, 0.2, 0.05);
            let eager = crate::graph::search::search_with(&around, start, goal, |_| 0.0);
            assert_eq!(lazy.is_some(), eager.is_some());
            if let (Some(lazy), Some(eager)) = (lazy, eager) {
                let length: f64 = lazy
                    .windows(2)
                    .map(|w| distance(points[w[0]], points[w[1]]))
                    .sum();
                assert!((length - eager.cost).abs() < 1e-9, "{length} vs {}", eager.cost);
                assert!(path_is_clear(&roadmap, &lazy, 0.2, 0.05, &parked));
                assert_eq!((lazy[0], *lazy.last().unwrap()), (start, goal));
            }
        }
    }
}
