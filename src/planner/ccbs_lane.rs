//! The roadmap a robot is searched on by conflict-based search: its own route cut into a chain of
//! stations, with side steps beside the stations and *wait points* in the pockets and side
//! openings along the route (issue 12 item 3).
//!
//! Conflict-based search branches once per way a robot can repeat a conflict, so equivalent
//! alternatives (the route's long edge next to the same edge cut into stations, as the
//! reservation corridors of [`super::fleet`] have) multiply its tree. Here the route exists once,
//! as the chain; every other vertex is a place to step aside:
//!
//! - side steps at each station (about two spacings apart, at most [`MAX_STATIONS`] per segment),
//!   one and two spacings out to either side where free, joined to the station, to each other and
//!   to the same level at the previous station, as in [`super::side_steps::with_side_steps`];
//! - wait points: the route is probed every [`PROBE_STEP`] metres for the deepest free point
//!   straight out to either side among [`DEPTHS`] × spacing (at least one spacing: far enough from
//!   the lane for a passing robot); each run of consecutive probes with one is an opening (a
//!   pocket narrower than the station spacing, a dead end, a side aisle), and its middle probe
//!   becomes a vertex of the chain with wait points one, two and three spacings out (as far as
//!   free, and the deepest) joined to it. Side-step stations closer than a spacing to it are
//!   dropped: a robot waiting at one would stand in the way of one pulling in (and vertices
//!   closer than the separation multiply the conflicts the search must resolve: in the issue's
//!   corridor with radius 0.3, stations 0.64 m either side of the pocket made CCBS exceed
//!   145,000 expansions; without them it needs 55).
//!
//! The visibility graph alone does not suffice in the issue's corridor: its only vertices near
//! the pocket are the entrance corners, about a radius below the lane, too close for a robot
//! there to let another pass. Edge weights are lengths, metres.

use super::side_steps::{MAX_STATIONS, SIDE_STEP_LEVELS};
use crate::geometry::{distance, ConfigurationSpace, Point, Vector};
use crate::graph::Roadmap;

/// Distance between probe points along the route, metres.
pub const PROBE_STEP: f64 = 0.1;
/// Most probe points per route segment.
const MAX_PROBES: usize = 400;
/// Depths of wait points tried, deepest first, in multiples of the spacing.
const DEPTHS: [f64; 5] = [3.0, 2.5, 2.0, 1.5, 1.0];
/// Wait points between the chain and the deepest one, in multiples of the spacing: a robot pulls
/// in only as far as it must.
const WAIT_LEVELS: [f64; 3] = [1.0, 2.0, 3.0];

/// The chain of a robot's route with side steps and wait points.
#[derive(Debug, Clone)]
pub struct Lane {
    pub roadmap: Roadmap,
    /// Vertex of the route's first point.
    pub start: usize,
    /// Vertex of the route's last point.
    pub goal: usize,
    /// Openings found (each with one to four wait points).
    #[cfg(test)]
    pub wait_points: usize,
}

/// What happens at one point of the chain along a segment (fraction of the segment, 0–1).
#[derive(Debug, Clone, Copy)]
enum Stop {
    /// Side steps here.
    Station,
    /// Wait points straight out along this offset (metres) from the chain: at one, two and three
    /// spacings ([`WAIT_LEVELS`]) as far as free, and at the offset itself (the deepest).
    Wait(Vector),
}

/// The lane of `path` (the robot's route, free segments) in `cspace`, side steps and wait points
/// placed in multiples of `spacing` metres (the side-step spacing r_i + r_max + margin, with
/// slack).
pub fn ccbs_lane(path: &[Point], cspace: &ConfigurationSpace, spacing: f64) -> Lane {
    let first = path.first().copied().unwrap_or(Point::new(0.0, 0.0));
    let mut roadmap = Roadmap::new(vec![first]);
    let mut lane_end = 0;
    #[cfg(test)]
    let mut wait_points = 0;
    if path.len() == 1 && cspace.point_is_free(first) {
        for direction in [
            Vector::new(1.0, 0.0),
            Vector::new(0.0, 1.0),
            Vector::new(-1.0, 0.0),
            Vector::new(0.0, -1.0),
        ] {
            let point = first + direction * spacing;
            if cspace.segment_is_free(first, point) && cspace.point_is_free(point) {
                let side = roadmap.add_vertex(point);
                roadmap.add_edge(0, side, spacing);
            }
        }
    }
    for pair in path.windows(2) {
        let (from, to) = (pair[0], pair[1]);
        let along = to - from;
        let length = along.norm();
        if length == 0.0 {
            continue;
        }
        let normal = Vector::new(-along.y, along.x) / length;
        let openings = openings(cspace, from, along, normal, spacing);
        #[cfg(test)]
        {
            wait_points += openings.len();
        }
        let mut stops = stations(length, spacing);
        // A station closer than a spacing to an opening would hold a robot in the way of one
        // pulling in there: the opening's vertex serves as the station instead.
        stops.retain(|&(fraction, _)| {
            fraction == 0.0
                || fraction == 1.0
                || openings
                    .iter()
                    .all(|&(at, _)| (at - fraction).abs() * length >= spacing)
        });
        stops.extend(openings);
        stops.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut chain = lane_end;
        let mut previous_sides: Option<[[Option<usize>; 2]; 2]> = None;
        let mut at_fraction = 0.0;
        for (fraction, stop) in stops {
            if fraction > at_fraction {
                let point = if fraction >= 1.0 {
                    to
                } else {
                    from + along * fraction
                };
                let next = roadmap.add_vertex(point);
                roadmap.add_edge(chain, next, distance(roadmap.point(chain), point));
                chain = next;
                at_fraction = fraction;
            }
            match stop {
                Stop::Station => {
                    let sides = side_steps(&mut roadmap, cspace, chain, normal, spacing, previous_sides);
                    previous_sides = Some(sides);
                }
                Stop::Wait(offset) => add_wait_points(&mut roadmap, chain, offset, spacing),
            }
        }
        if at_fraction < 1.0 {
            let next = roadmap.add_vertex(to);
            roadmap.add_edge(chain, next, distance(roadmap.point(chain), to));
            chain = next;
        }
        lane_end = chain;
    }
    Lane {
        roadmap,
        start: 0,
        goal: lane_end,
        #[cfg(test)]
        wait_points,
    }
}

/// Wait points from chain vertex `at` straight out to `at + offset`: at each of [`WAIT_LEVELS`]
/// × `spacing` short of the offset's length and at its end, each joined to the one before.
fn add_wait_points(roadmap: &mut Roadmap, at: usize, offset: Vector, spacing: f64) {
    let deepest = offset.norm();
    if deepest == 0.0 {
        return;
    }
    let direction = offset / deepest;
    let here = roadmap.point(at);
    let mut inner = at;
    let depths = WAIT_LEVELS
        .iter()
        .map(|multiple| multiple * spacing)
        .filter(|&depth| depth < deepest - 1e-9)
        .chain([deepest]);
    for depth in depths {
        let point = here + direction * depth;
        let vertex = roadmap.add_vertex(point);
        roadmap.add_edge(inner, vertex, distance(roadmap.point(inner), point));
        inner = vertex;
    }
}

/// Side-step stations along a segment of `length` metres: fractions 0, 1/k, …, 1 for k stations
/// about two spacings apart.
fn stations(length: f64, spacing: f64) -> Vec<(f64, Stop)> {
    let count = ((length / (2.0 * spacing)).ceil() as usize).clamp(1, MAX_STATIONS);
    (0..=count)
        .map(|k| (k as f64 / count as f64, Stop::Station))
        .collect()
}

/// Side steps at chain vertex `at`: one and two spacings out along ±`normal` where free, joined
/// to each other and to the same level at the previous station (`previous`, [side][level]).
fn side_steps(
    roadmap: &mut Roadmap,
    cspace: &ConfigurationSpace,
    at: usize,
    normal: Vector,
    spacing: f64,
    previous: Option<[[Option<usize>; 2]; 2]>,
) -> [[Option<usize>; 2]; 2] {
    let mut sides = [[None; 2]; 2];
    // A route point inside `cspace`'s obstacles (an OCA start within the safety distance) gets
    // none: the free-segment test needs a free end point.
    if !cspace.point_is_free(roadmap.point(at)) {
        return sides;
    }
    for (side_index, side) in [1.0, -1.0].into_iter().enumerate() {
        let mut inner = at;
        for (level, multiple) in SIDE_STEP_LEVELS.iter().enumerate() {
            let inner_point = roadmap.point(inner);
            let point = roadmap.point(at) + normal * (side * multiple * spacing);
            if !cspace.segment_is_free(inner_point, point) || !cspace.point_is_free(point) {
                break;
            }
            let vertex = roadmap.add_vertex(point);
            roadmap.add_edge(inner, vertex, distance(inner_point, point));
            if let Some(before) = previous.and_then(|sides| sides[side_index][level]) {
                let before_point = roadmap.point(before);
                if cspace.segment_is_free(before_point, point) {
                    roadmap.add_edge(before, vertex, distance(before_point, point));
                }
            }
            sides[side_index][level] = Some(vertex);
            inner = vertex;
        }
    }
    sides
}

/// The openings beside the segment from `from` along `along` (unit `normal`): per side, one wait
/// point at the middle probe of each run of probes with a free point straight out.
fn openings(
    cspace: &ConfigurationSpace,
    from: Point,
    along: Vector,
    normal: Vector,
    spacing: f64,
) -> Vec<(f64, Stop)> {
    let probes = ((along.norm() / PROBE_STEP).ceil() as usize).clamp(2, MAX_PROBES);
    let mut found = Vec::new();
    for side in [1.0, -1.0] {
        let depths: Vec<Option<f64>> = (1..probes)
            .map(|k| {
                let on_route = from + along * (k as f64 / probes as f64);
                deepest_free(cspace, on_route, normal * side, spacing)
            })
            .collect();
        for middle in run_middles(&depths) {
            if let Some(depth) = depths[middle] {
                let fraction = (middle + 1) as f64 / probes as f64;
                found.push((fraction, Stop::Wait(normal * (side * depth))));
            }
        }
    }
    found
}

/// Deepest free point straight out from `on_route` along the unit `direction`: the depth
/// (metres) among [`DEPTHS`] × `spacing` whose point and segment from `on_route` are free.
fn deepest_free(
    cspace: &ConfigurationSpace,
    on_route: Point,
    direction: Vector,
    spacing: f64,
) -> Option<f64> {
    if !cspace.point_is_free(on_route) {
        return None;
    }
    DEPTHS.iter().map(|multiple| multiple * spacing).find(|&depth| {
        let point = on_route + direction * depth;
        cspace.point_is_free(point) && cspace.segment_is_free(on_route, point)
    })
}

/// The middle index of every run of consecutive `Some` entries.
fn run_middles<T>(found: &[Option<T>]) -> Vec<usize> {
    let mut middles = Vec::new();
    let mut run_start = None;
    for index in 0..=found.len() {
        let present = found.get(index).is_some_and(Option::is_some);
        match (present, run_start) {
            (true, None) => run_start = Some(index),
            (false, Some(first)) => {
                middles.push((first + index - 1) / 2);
                run_start = None;
            }
            _ => {}
        }
    }
    middles
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Bounds, Obstacle, Workspace};

    #[test]
    fn runs_are_found_by_their_middles() {
        let found = [
            None,
            Some(1),
            Some(2),
            Some(3),
            None,
            Some(4),
            None,
            Some(5),
            Some(6),
        ];
        assert_eq!(run_middles(&found), vec![2, 5, 7]);
        assert!(run_middles::<u8>(&[None, None]).is_empty());
    }

    #[test]
    fn the_issues_corridor_gets_a_wait_point_deep_in_its_pocket() {
        // Configuration space of a robot of radius 0.3 in the issue's corridor: lane y = 2.5,
        // pocket x 4.5–5.5 below it.
        let rectangle = |id: &str, x0: f64, x1: f64| Obstacle {
            id: id.to_owned(),
            vertices: vec![
                Point::new(x0, 0.0),
                Point::new(x1, 0.0),
                Point::new(x1, 2.0),
                Point::new(x0, 2.0),
            ],
        };
        let workspace = Workspace {
            bounds: Bounds {
                min: Point::new(0.0, 0.0),
                max: Point::new(10.0, 3.0),
            },
            obstacles: vec![rectangle("left", 0.0, 4.5), rectangle("right", 5.5, 10.0)],
        };
        let cspace = ConfigurationSpace::build(&workspace, 0.3, 32).unwrap();
        let spacing = 1.1 * (0.3 + 0.3 + 0.05);
        let lane = ccbs_lane(&[Point::new(0.5, 2.5), Point::new(9.5, 2.5)], &cspace, spacing);
        assert_eq!(lane.wait_points, 1, "{:?}", lane.roadmap.points());
        // One spacing down (as shallow as lets another pass), two, and the deepest (three).
        let mut in_pocket: Vec<f64> = lane
            .roadmap
            .points()
            .iter()
            .filter(|p| p.y < 2.5 - spacing + 1e-9 && (p.x - 5.0).abs() < 0.2)
            .map(|p| 2.5 - p.y)
            .collect();
        in_pocket.sort_by(f64::total_cmp);
        assert_eq!(in_pocket.len(), 3, "{in_pocket:?}");
        assert!((in_pocket[0] - spacing).abs() < 1e-9 && (in_pocket[2] - 3.0 * spacing).abs() < 1e-9);
        assert_eq!(lane.roadmap.point(lane.goal), Point::new(9.5, 2.5));
        assert_eq!(lane.roadmap.point(lane.start), Point::new(0.5, 2.5));
    }
}
