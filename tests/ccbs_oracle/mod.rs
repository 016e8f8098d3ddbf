//! A brute-force, test-only reference solver for two robots on a tiny roadmap, independent of
//! `fleetplan::coordination` (issue 12 item 4): the least sum of arrival times over
//!
//! - every pair of *walks* (vertex sequences along roadmap edges, repeats allowed, so a robot can
//!   drive into a pocket and back out) from each robot's start to its goal with at most
//!   `max_edges` edges, each robot driving every edge straight at its full speed, and
//! - every choice of waits at the walk's vertices (the start included, the goal excluded: the
//!   robot stays there for ever once it arrives) in whole multiples of `step` seconds, at most
//!   `max_wait` seconds in all per robot,
//!
//! such that the discs stay `margin` apart at all times, checked exactly (closed-form closest
//! approach of linear pieces, [`crate::fleet_check::exact_approach`]) on every common time window.
//!
//! What it does **not** cover: waits that are not multiples of `step` (so its optimum is at most
//! the continuous optimum over the same walks plus about `step` per wait needed), longer walks,
//! and slowing down along an edge. The continuous optimum CCBS claims is therefore at most this
//! oracle's (up to CCBS's own planning slack), which is what the tests assert.
//!
//! The search is A* over joint states (walk position, accumulated wait steps and the kind of the
//! last action, per robot), always extending the robot whose timeline is known least far, so
//! every stretch of both timelines is checked once both are known; the heuristic is the
//! remaining driving time. Walk pairs are tried shortest first and cut off by the best sum found.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashSet};

use crate::fleet_check::{exact_approach, Track};
use fleetplan::geometry::Point;
use fleetplan::graph::Roadmap;

/// One robot of an oracle instance.
#[derive(Debug, Clone, Copy)]
pub struct OracleRobot {
    pub start: usize,
    pub goal: usize,
    /// Metres.
    pub radius: f64,
    /// Metres per second.
    pub speed: f64,
}

/// The oracle's limits.
#[derive(Debug, Clone, Copy)]
pub struct OracleLimits {
    /// Wait resolution, seconds.
    pub step: f64,
    /// Most wait per robot, seconds.
    pub max_wait: f64,
    /// Most edges per walk.
    pub max_edges: usize,
    /// Required gap beyond the sum of radii, metres.
    pub margin: f64,
}

/// The best joint schedule found.
#[derive(Debug, Clone)]
pub struct OracleSolution {
    /// Sum of arrival times, seconds.
    pub sum: f64,
    pub walks: [Vec<usize>; 2],
    /// The robots' full tracks (for an end-to-end check with the fleet checker).
    pub tracks: [Track; 2],
    /// Joint states expanded over all walk pairs.
    pub expanded: usize,
}

/// Every walk from `start` to `goal` with at most `max_edges` edges.
pub fn walks(roadmap: &Roadmap, start: usize, goal: usize, max_edges: usize) -> Vec<Vec<usize>> {
    let mut found = Vec::new();
    let mut stack = vec![vec![start]];
    while let Some(walk) = stack.pop() {
        let last = *walk.last().unwrap();
        if last == goal {
            found.push(walk.clone());
        }
        if walk.len() > max_edges {
            continue;
        }
        for &(next, _) in roadmap.neighbours(last) {
            let mut longer = walk.clone();
            longer.push(next);
            stack.push(longer);
        }
    }
    found
}

/// A robot following a fixed walk.
struct Driver<'r> {
    points: Vec<Point>,
    /// Driving time of each edge of the walk, seconds.
    legs: Vec<f64>,
    /// Driving time to vertex k of the walk, seconds.
    reach: Vec<f64>,
    _roadmap: &'r Roadmap,
}

impl<'r> Driver<'r> {
    fn new(roadmap: &'r Roadmap, walk: &[usize], speed: f64) -> Self {
        let points: Vec<Point> = walk.iter().map(|&v| roadmap.point(v)).collect();
        let legs: Vec<f64> = points
            .windows(2)
            .map(|p| ((p[1].x - p[0].x).hypot(p[1].y - p[0].y)) / speed)
            .collect();
        let mut reach = vec![0.0];
        for leg in &legs {
            reach.push(reach.last().unwrap() + leg);
        }
        Self {
            points,
            legs,
            reach,
            _roadmap: roadmap,
        }
    }

    fn last(&self) -> usize {
        self.points.len() - 1
    }
}

/// Joint state: per robot the walk index reached, the wait steps so far and whether the last
/// action was a wait (else a move into the vertex, or nothing yet at the start).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct State {
    k: [usize; 2],
    w: [u32; 2],
    waited: [bool; 2],
}

struct Entry {
    f: f64,
    g: f64,
    state: State,
    parent: usize,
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
        other.f.total_cmp(&self.f).then(other.g.total_cmp(&self.g))
    }
}

/// Where robot `i`'s timeline stands: the time up to which it is known (∞ once at the goal) and
/// its last action as a linear piece `(t0, p0, t1, p1)`.
fn last_piece(driver: &Driver<'_>, state: &State, i: usize, step: f64) -> (f64, (f64, Point, f64, Point)) {
    let k = state.k[i];
    let t = driver.reach[k] + step * f64::from(state.w[i]);
    let at = driver.points[k];
    let piece = if k > 0 && !state.waited[i] {
        (t - driver.legs[k - 1], driver.points[k - 1], t, at)
    } else {
        ((t - step).max(0.0), at, t, at)
    };
    let horizon = if k == driver.last() { f64::INFINITY } else { t };
    (horizon, piece)
}

fn lerp(piece: (f64, Point, f64, Point), t: f64) -> Point {
    let (t0, p0, t1, p1) = piece;
    if t1 <= t0 || t >= t1 {
        return p1;
    }
    let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    Point::new(p0.x + (p1.x - p0.x) * s, p0.y + (p1.y - p0.y) * s)
}

/// The track of `piece` restricted to `[s, e]` (constant outside), with an extra breakpoint at
/// the piece's end inside the window.
fn clipped(piece: (f64, Point, f64, Point), s: f64, e: f64) -> Track {
    let mut times = vec![s];
    if piece.2 > s && piece.2 < e {
        times.push(piece.2);
    }
    times.push(e);
    let points: Vec<(f64, Point)> = times.iter().map(|&t| (t, lerp(piece, t))).collect();
    Track {
        start: points[0].1,
        points,
    }
}

/// The least sum of arrival times of `robots` on `roadmap` within `limits` (see the module
/// documentation), or `None` when no schedule within the limits is separated.
pub fn oracle(roadmap: &Roadmap, robots: [OracleRobot; 2], limits: &OracleLimits) -> Option<OracleSolution> {
    let reach = robots[0].radius + robots[1].radius + limits.margin;
    let mut candidates: Vec<Vec<Vec<usize>>> = robots
        .iter()
        .map(|r| walks(roadmap, r.start, r.goal, limits.max_edges))
        .collect();
    for (list, robot) in candidates.iter_mut().zip(&robots) {
        list.sort_by(|a, b| {
            let da = Driver::new(roadmap, a, robot.speed)
                .reach
                .last()
                .copied()
                .unwrap();
            let db = Driver::new(roadmap, b, robot.speed)
                .reach
                .last()
                .copied()
                .unwrap();
            da.total_cmp(&db)
        });
    }
    let max_steps = (limits.max_wait / limits.step).round() as u32;
    let mut best: Option<OracleSolution> = None;
    let mut expanded = 0;
    for walk_a in &candidates[0] {
        for walk_b in &candidates[1] {
            let drivers = [
                Driver::new(roadmap, walk_a, robots[0].speed),
                Driver::new(roadmap, walk_b, robots[1].speed),
            ];
            let bound = best.as_ref().map_or(f64::INFINITY, |b| b.sum);
            if drivers[0].reach.last().unwrap() + drivers[1].reach.last().unwrap() >= bound - 1e-12 {
                continue;
            }
            if let Some((sum, tracks)) = search(&drivers, reach, limits.step, max_steps, bound, &mut expanded)
            {
                best = Some(OracleSolution {
                    sum,
                    walks: [walk_a.clone(), walk_b.clone()],
                    tracks,
                    expanded: 0,
                });
            }
        }
    }
    best.map(|b| OracleSolution { expanded, ..b })
}

/// A* over the joint states of two drivers; the least sum below `bound` and the tracks.
fn search(
    drivers: &[Driver<'_>; 2],
    reach: f64,
    step: f64,
    max_steps: u32,
    bound: f64,
    expanded: &mut usize,
) -> Option<(f64, [Track; 2])> {
    let start = State {
        k: [0, 0],
        w: [0, 0],
        waited: [true, true],
    };
    // Start positions must already be apart.
    if distance(drivers[0].points[0], drivers[1].points[0]) < reach {
        return None;
    }
    let remaining =
        |state: &State, i: usize| drivers[i].reach[drivers[i].last()] - drivers[i].reach[state.k[i]];
    let time = |state: &State, i: usize| drivers[i].reach[state.k[i]] + step * f64::from(state.w[i]);
    let mut nodes: Vec<State> = vec![start];
    let mut parents: Vec<usize> = vec![usize::MAX];
    let mut open = BinaryHeap::new();
    let h0 = remaining(&start, 0) + remaining(&start, 1);
    open.push(Entry {
        f: h0,
        g: 0.0,
        state: start,
        parent: 0,
    });
    let mut closed = HashSet::new();
    while let Some(Entry { f, g, state, parent }) = open.pop() {
        if f >= bound - 1e-12 {
            return None;
        }
        if !closed.insert(state) {
            continue;
        }
        *expanded += 1;
        let node = parent;
        let finished = [state.k[0] == drivers[0].last(), state.k[1] == drivers[1].last()];
        if finished[0] && finished[1] {
            return Some((g, tracks_of(drivers, &nodes, &parents, node, step)));
        }
        let (h0, p0) = last_piece(&drivers[0], &state, 0, step);
        let (h1, p1) = last_piece(&drivers[1], &state, 1, step);
        let i = if h0 <= h1 { 0 } else { 1 };
        let (t, other, other_horizon) = if i == 0 { (h0, p1, h1) } else { (h1, p0, h0) };
        let k = state.k[i];
        let mut options = Vec::with_capacity(2);
        if state.w[i] < max_steps {
            let mut next = state;
            next.w[i] += 1;
            next.waited[i] = true;
            options.push((next, (t, drivers[i].points[k], t + step, drivers[i].points[k])));
        }
        let mut next = state;
        next.k[i] += 1;
        next.waited[i] = false;
        options.push((
            next,
            (
                t,
                drivers[i].points[k],
                t + drivers[i].legs[k],
                drivers[i].points[k + 1],
            ),
        ));
        for (next, piece) in options {
            if closed.contains(&next) {
                continue;
            }
            let window_end = piece.2.min(other_horizon);
            if window_end >= t {
                let approach = exact_approach(&clipped(piece, t, window_end), &clipped(other, t, window_end));
                if approach.distance < reach {
                    continue;
                }
            }
            let g_next = time(&next, 0) + time(&next, 1);
            let f_next = g_next + remaining(&next, 0) + remaining(&next, 1);
            nodes.push(next);
            parents.push(node);
            open.push(Entry {
                f: f_next,
                g: g_next,
                state: next,
                parent: nodes.len() - 1,
            });
        }
    }
    None
}

fn distance(a: Point, b: Point) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

/// The tracks of the schedule ending at `node`: the timed vertices per robot.
fn tracks_of(
    drivers: &[Driver<'_>; 2],
    nodes: &[State],
    parents: &[usize],
    node: usize,
    step: f64,
) -> [Track; 2] {
    let mut chain = vec![node];
    while let Some(&parent) = parents.get(*chain.last().unwrap()).filter(|&&p| p != usize::MAX) {
        chain.push(parent);
    }
    chain.reverse();
    let mut tracks: [Vec<(f64, Point)>; 2] = [
        vec![(0.0, drivers[0].points[0])],
        vec![(0.0, drivers[1].points[0])],
    ];
    for pair in chain.windows(2) {
        let (before, after) = (nodes[pair[0]], nodes[pair[1]]);
        for i in 0..2 {
            if before.k[i] != after.k[i] || before.w[i] != after.w[i] {
                let t = drivers[i].reach[after.k[i]] + step * f64::from(after.w[i]);
                tracks[i].push((t, drivers[i].points[after.k[i]]));
            }
        }
    }
    tracks.map(|points| Track {
        start: points[0].1,
        points,
    })
}
