//! Landmark distance tables (ALT: A*, landmarks, triangle inequality), prepared once per
//! visibility graph and giving searches a lower bound on the remaining length far tighter than the
//! straight line on maps where paths detour around rows of obstacles.
//!
//! Landmarks are chosen by farthest-point selection: the first corner, then repeatedly the corner
//! farthest (by graph distance) from every landmark chosen so far, a corner no landmark reaches
//! first. One Dijkstra per landmark gives its distance to every corner.
//!
//! A query's goal is not a corner, and the corner graph is not a metric of the plane: two corners
//! may be joined more briefly through the goal than by corner edges (a corner sees the goal on a
//! line that is not tangent at the corner, and such a line is no edge). So the goal's landmark
//! distance is taken in the two forms that stay valid lower bounds whichever way the path runs:
//! with `c` over the corners joined to the goal and `d` the corner-graph distance,
//! `below(L) = min_c d(L, c) + |c g|` is the exact distance from `L` to the goal and gives
//! `d(v, g) ≥ below(L) − d(L, v)`; `above(L) = max_c d(L, c) − |c g|` gives
//! `d(v, g) ≥ d(L, v) − above(L)` (for the corner `c` where the path from `v` reaches the goal,
//! `d(L, v) ≤ d(L, c) + d(c, v)`). Paths that may pass through an attached start are covered by
//! folding the start's corners in the same way, with the straight line from start to goal as the
//! bound of what follows the start.

use crate::deadline::Deadline;
use crate::graph::search::distances_from;
use crate::graph::SpatialGraph;

/// Landmarks prepared per graph unless asked otherwise: on the inflated 2,000-rack warehouse
/// (64,000 corners) 16 cut a cross-floor query several-fold against 8, at 4 MB of table.
pub const DEFAULT_LANDMARKS: usize = 16;

/// Bounds are lowered by this fraction of the longest landmark distance: the table holds `f32`
/// (relative rounding 2⁻²⁴ per entry, two entries per bound), and the searches sum `f64` lengths
/// in another order than the landmark Dijkstras did.
const SLACK_PER_METRE: f64 = 1e-6;

/// Absolute part of the slack, metres.
const SLACK_MIN: f64 = 1e-9;

/// Distances from a few landmark corners to every corner of one visibility graph.
#[derive(Debug, Clone, Default)]
pub struct Landmarks {
    /// The landmark corners, in the order chosen.
    corners: Vec<u32>,
    /// `distances[corner * count + l]`: graph distance from landmark `l` to `corner`, metres; NaN
    /// where unreachable (NaN drops out of every bound).
    distances: Vec<f32>,
    /// Subtracted from every landmark bound, metres.
    slack: f64,
}

/// One goal's landmark distances (metres, NaN where the landmark does not reach it), in the two
/// forms described in the module documentation.
#[derive(Debug, Clone, Default)]
pub(crate) struct GoalBounds {
    /// The landmarks used, as indices into [`Landmarks::corners`].
    active: Vec<usize>,
    below: Vec<f64>,
    above: Vec<f64>,
}

impl GoalBounds {
    /// Keeps only the landmarks whose bound at a start joined to `from_start` (corner, length in
    /// metres) exceeds `floor` metres, at most `keep` of them, the largest first: evaluating
    /// fewer landmarks per vertex costs less than the little their bounds add.
    pub(crate) fn narrow(
        &mut self,
        landmarks: &Landmarks,
        from_start: &[(usize, f64)],
        floor: f64,
        keep: usize,
    ) {
        let mut scored: Vec<(f64, usize)> = Vec::with_capacity(self.active.len());
        for (slot, &landmark) in self.active.iter().enumerate() {
            let (below, above) = (self.below[slot], self.above[slot]);
            let mut at_start = f64::INFINITY;
            for &(corner, length) in from_start {
                let distance = f64::from(landmarks.row(corner)[landmark]);
                let bound = 0.0f64.max(below - distance).max(distance - above);
                at_start = at_start.min(length + bound);
            }
            if at_start.is_finite() && at_start > floor {
                scored.push((at_start, slot));
            }
        }
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        scored.truncate(keep);
        let slots: Vec<usize> = scored.into_iter().map(|(_, slot)| slot).collect();
        self.active = slots.iter().map(|&slot| self.active[slot]).collect();
        self.below = slots.iter().map(|&slot| self.below[slot]).collect();
        self.above = slots.iter().map(|&slot| self.above[slot]).collect();
    }

    /// Whether any landmark is left to bound with.
    pub(crate) fn is_empty(&self) -> bool {
        self.active.is_empty()
    }
}

impl Landmarks {
    /// Chooses up to `count` landmarks of `graph` (its vertices are the corners) and computes
    /// their distance tables. `None` once `deadline` expires (checked before every landmark).
    pub(super) fn select<G: SpatialGraph>(graph: &G, count: usize, deadline: &Deadline) -> Option<Self> {
        let vertex_count = graph.vertex_count();
        let count = count.min(vertex_count);
        let mut corners = Vec::with_capacity(count);
        let mut distances = vec![f32::NAN; vertex_count * count];
        let mut nearest = vec![f64::INFINITY; vertex_count];
        let mut longest = 0.0f64;
        let mut next = 0;
        for landmark in 0..count {
            if deadline.is_expired() {
                return None;
            }
            corners.push(next as u32);
            for (corner, &length) in distances_from(graph, next).iter().enumerate() {
                if length.is_finite() {
                    distances[corner * count + landmark] = length as f32;
                    longest = longest.max(length);
                    nearest[corner] = nearest[corner].min(length);
                }
            }
            next = (0..vertex_count)
                .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]))
                .unwrap_or(0);
        }
        Some(Self {
            corners,
            distances,
            slack: SLACK_MIN + SLACK_PER_METRE * longest,
        })
    }

    /// Number of landmarks (0 when none were prepared: every bound is then 0).
    pub fn len(&self) -> usize {
        self.corners.len()
    }

    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// The landmark corners (vertex indices of the corner graph).
    pub fn corners(&self) -> impl Iterator<Item = usize> + '_ {
        self.corners.iter().map(|&c| c as usize)
    }

    /// Bytes held by the distance table (landmarks × corners × 4).
    pub fn memory_bytes(&self) -> usize {
        self.distances.len() * std::mem::size_of::<f32>() + self.corners.len() * std::mem::size_of::<u32>()
    }

    fn row(&self, corner: usize) -> &[f32] {
        let count = self.corners.len();
        &self.distances[corner * count..(corner + 1) * count]
    }

    /// The landmark distances of a goal joined to `to_goal` (corner, length in metres). With
    /// `via_start` = (the corners joined to the start, straight-line length from start to goal),
    /// the bounds also hold for paths that pass through the start.
    pub(crate) fn goal_bounds(
        &self,
        to_goal: impl Iterator<Item = (usize, f64)>,
        via_start: Option<(&[(usize, f64)], f64)>,
    ) -> GoalBounds {
        let count = self.corners.len();
        let mut below = vec![f64::INFINITY; count];
        let mut above = vec![f64::NEG_INFINITY; count];
        let fold = |below: &mut [f64], above: &mut [f64], corner: usize, length: f64, extra: f64| {
            for ((low, high), &distance) in below.iter_mut().zip(above.iter_mut()).zip(self.row(corner)) {
                let distance = f64::from(distance);
                *low = low.min(distance + length + extra);
                *high = high.max(distance - length - extra);
            }
        };
        for (corner, length) in to_goal {
            fold(&mut below, &mut above, corner, length, 0.0);
        }
        if let Some((from_start, straight)) = via_start {
            for &(corner, length) in from_start {
                fold(&mut below, &mut above, corner, length, straight);
            }
        }
        let finite_or_nan = |value: f64| if value.is_finite() { value } else { f64::NAN };
        GoalBounds {
            active: (0..count).collect(),
            below: below.into_iter().map(finite_or_nan).collect(),
            above: above.into_iter().map(finite_or_nan).collect(),
        }
    }

    /// Lower bound, metres, on the length of a path from `corner` to the goal of `goal` (0 when
    /// no landmark gives one).
    pub(crate) fn lower_bound(&self, corner: usize, goal: &GoalBounds) -> f64 {
        let row = self.row(corner);
        let mut best = 0.0f64;
        for ((&landmark, &below), &above) in goal.active.iter().zip(&goal.below).zip(&goal.above) {
            let distance = f64::from(row[landmark]);
            best = best.max(below - distance).max(distance - above);
        }
        best - self.slack
    }

    /// Lower bound, metres, on the length of a path from a point joined to `joined` (corner,
    /// length in metres) to the goal of `goal`: `below(L)` minus an upper bound on the point's
    /// distance from `L`.
    pub(crate) fn lower_bound_from(&self, joined: &[(usize, f64)], goal: &GoalBounds) -> f64 {
        let mut upper = vec![f64::INFINITY; goal.active.len()];
        for &(corner, length) in joined {
            let row = self.row(corner);
            for (bound, &landmark) in upper.iter_mut().zip(&goal.active) {
                *bound = bound.min(f64::from(row[landmark]) + length);
            }
        }
        let best = upper
            .iter()
            .zip(&goal.below)
            .map(|(&upper, &below)| below - upper)
            .fold(0.0f64, f64::max);
        best - self.slack
    }

    /// Lower bound, metres, on the graph distance between corners `a` and `b`.
    pub(crate) fn between(&self, a: usize, b: usize) -> f64 {
        let best = self
            .row(a)
            .iter()
            .zip(self.row(b))
            .map(|(&x, &y)| (f64::from(x) - f64::from(y)).abs())
            .fold(0.0f64, f64::max);
        best - self.slack
    }
}
