//! Side-step vertices beside a robot's route, where it can pull over to let others pass: a roadmap
//! of shortest paths has no room to give way (in an open room it is the single start–goal edge).
//!
//! The side steps of one route segment depend only on its two ends, the spacing, the
//! configuration space and whether the whole route is free there, so a prepared space keeps them
//! ([`SideStepCache`]): robots of a fleet share aisle segments, and a service plans the same
//! routes again and again.

use std::sync::{Arc, Mutex};

use rustc_hash::FxHashMap;

use super::central::path_is_free;
use crate::geometry::{distance, ConfigurationSpace, Point, Vector};
use crate::graph::{ExtendedGraph, SpatialGraph};

/// Distance multiples (of the side-step spacing) at which side-step vertices are placed.
pub const SIDE_STEP_LEVELS: [f64; 2] = [1.0, 2.0];
/// Most stations (points with side steps) per path segment.
pub const MAX_STATIONS: usize = 16;
/// Fewest side-step vertices a [`SideStepCache`] may keep, whatever the size of its space.
const MIN_CACHED_VERTICES: usize = 4096;

/// The side steps of one route segment as they are added to a roadmap: vertices in the order
/// added, and edges in the order added between local vertex numbers (0 the segment's first end,
/// 1 its last, 2 + k the k-th added vertex), each with its length, metres.
#[derive(Debug, Default, PartialEq)]
pub struct SegmentSideSteps {
    vertices: Vec<Point>,
    edges: Vec<(u32, u32, f64)>,
}

/// A segment's identity for [`SideStepCache`]: both ends and the spacing bit for bit, and
/// whether the whole route was free (then its stations are taken as free without a test).
type SegmentKey = ([u64; 5], bool);

/// The side steps of segments worked out in one configuration space, kept for the plans that
/// meet the same segments again (shared by the threads planning on that space). It keeps at
/// most [`Self::capacity`] vertices (each with its edges about 64 bytes); segments met after it
/// is full are worked out each time, as without a cache.
#[derive(Debug)]
pub struct SideStepCache {
    kept: Mutex<KeptSideSteps>,
    capacity: usize,
}

#[derive(Debug, Default)]
struct KeptSideSteps {
    segments: FxHashMap<SegmentKey, Arc<SegmentSideSteps>>,
    vertices: usize,
}

impl SideStepCache {
    /// An empty cache for a space with `ring_points` obstacle corners: it keeps as many
    /// side-step vertices as the space has corners, at least [`MIN_CACHED_VERTICES`].
    pub fn for_space(ring_points: usize) -> Self {
        Self {
            kept: Mutex::default(),
            capacity: ring_points.max(MIN_CACHED_VERTICES),
        }
    }

    /// Most side-step vertices kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The side steps of the segment `from`–`to` in `cspace` (which must be the space this cache
    /// belongs to), from the cache or worked out and kept while there is room.
    fn segment(
        &self,
        from: Point,
        to: Point,
        cspace: &ConfigurationSpace,
        spacing: f64,
        path_free: bool,
    ) -> Arc<SegmentSideSteps> {
        let key = ([from.x, from.y, to.x, to.y, spacing].map(f64::to_bits), path_free);
        if let Some(found) = self.lock().segments.get(&key) {
            return Arc::clone(found);
        }
        let steps = Arc::new(segment_side_steps(from, to, cspace, spacing, path_free));
        let mut kept = self.lock();
        let room = kept.vertices + steps.vertices.len() <= self.capacity;
        if room && !kept.segments.contains_key(&key) {
            kept.vertices += steps.vertices.len();
            kept.segments.insert(key, Arc::clone(&steps));
        }
        steps
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, KeptSideSteps> {
        self.kept.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Segments kept.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.lock().segments.len()
    }
}

/// The side steps beside the segment `from`–`to` (see [`with_side_steps`]); its stations are
/// taken as free when `path_free` says the whole route is.
fn segment_side_steps(
    from: Point,
    to: Point,
    cspace: &ConfigurationSpace,
    spacing: f64,
    path_free: bool,
) -> SegmentSideSteps {
    let mut steps = SegmentSideSteps::default();
    let along = to - from;
    let length = along.norm();
    if length == 0.0 {
        return steps;
    }
    let point = |steps: &SegmentSideSteps, local: u32| match local {
        0 => from,
        1 => to,
        added => steps.vertices[added as usize - 2],
    };
    let add_vertex = |steps: &mut SegmentSideSteps, at: Point| {
        steps.vertices.push(at);
        steps.vertices.len() as u32 + 1
    };
    let join_if_free = |steps: &mut SegmentSideSteps, a: u32, b: u32| {
        let (p, q) = (point(steps, a), point(steps, b));
        if cspace.segment_is_free(p, q) {
            steps.edges.push((a, b, distance(p, q)));
        }
    };
    let normal = Vector::new(-along.y, along.x) / length;
    let stations = ((length / (2.0 * spacing)).ceil() as usize).clamp(1, MAX_STATIONS);
    let mut previous: Option<(u32, [[Option<u32>; 2]; 2])> = None;
    for station in 0..=stations {
        let on_path = match station {
            0 => 0,
            last if last == stations => 1,
            _ => add_vertex(&mut steps, from + along * (station as f64 / stations as f64)),
        };
        let station_point = point(&steps, on_path);
        let mut sides = [[None; 2]; 2];
        let station_free = path_free || cspace.point_is_free(station_point);
        for (side_index, side) in [1.0, -1.0].into_iter().enumerate() {
            if !station_free {
                break;
            }
            let mut inner = on_path;
            for (level, &multiple) in SIDE_STEP_LEVELS.iter().enumerate() {
                let side_point = station_point + normal * (side * multiple * spacing);
                let inner_point = point(&steps, inner);
                if !cspace.step_is_free(inner_point, side_point) {
                    break;
                }
                let vertex = add_vertex(&mut steps, side_point);
                steps
                    .edges
                    .push((inner, vertex, distance(inner_point, side_point)));
                if let Some(before) = previous.and_then(|(_, sides)| sides[side_index][level]) {
                    join_if_free(&mut steps, before, vertex);
                }
                sides[side_index][level] = Some(vertex);
                inner = vertex;
            }
        }
        if let Some((before, _)) = previous {
            if station < stations || stations > 1 {
                join_if_free(&mut steps, before, on_path);
            }
        }
        previous = Some((on_path, sides));
    }
    steps
}

/// `graph` with side-step vertices beside `path` (the robot's own route on it, from vertex
/// `start`): the path's
/// segments are split into stations about two `spacing`s apart (at most [`MAX_STATIONS`] per
/// segment), and at every station vertices sit `spacing` and twice `spacing` metres to either
/// side (around the point for a robot that stays where it is), where free in `cspace`. Each is
/// joined by free straight edges to its station, to the other level there and to the same level
/// at the previous station. Edge weights are lengths, metres. With `cache` (which must belong to
/// `cspace`) segments met before are not worked out again; the roadmap is the same either way.
pub fn with_side_steps<'g>(
    graph: &'g dyn SpatialGraph,
    start: usize,
    path: &[Point],
    cspace: &ConfigurationSpace,
    spacing: f64,
    cache: Option<&SideStepCache>,
) -> ExtendedGraph<'g> {
    let mut extended = ExtendedGraph::new(graph);
    let Some(vertices) = path_vertices(graph, start, path) else {
        return extended;
    };
    // An OCA route may start or end inside the safety space's obstacles (within the safety
    // distance): no side steps from there, as the free-segment test needs a free end point.
    let path_free = path_is_free(cspace, path);
    if vertices.len() == 1 {
        let at = vertices[0];
        if !path_free && !cspace.point_is_free(graph.point(at)) {
            return extended;
        }
        let directions = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)];
        for (dx, dy) in directions {
            let point = graph.point(at) + Vector::new(dx, dy) * spacing;
            if cspace.step_is_free(graph.point(at), point) {
                let side = extended.add_vertex(point);
                extended.add_edge(at, side, spacing);
            }
        }
        return extended;
    }
    let mut in_graph = Vec::new();
    for pair in vertices.windows(2) {
        let (from, to) = (graph.point(pair[0]), graph.point(pair[1]));
        let steps = match cache {
            Some(cache) => cache.segment(from, to, cspace, spacing, path_free),
            None => Arc::new(segment_side_steps(from, to, cspace, spacing, path_free)),
        };
        in_graph.clear();
        in_graph.extend([pair[0], pair[1]]);
        in_graph.extend(steps.vertices.iter().map(|&point| extended.add_vertex(point)));
        for &(a, b, length) in &steps.edges {
            extended.add_edge(in_graph[a as usize], in_graph[b as usize], length);
        }
    }
    extended
}

/// The vertex indices of `path` on `graph`, walking its edges from `start`; `None` when a
/// waypoint is not a neighbour of the one before (the path was not found on this graph).
pub fn path_vertices(graph: &dyn SpatialGraph, start: usize, path: &[Point]) -> Option<Vec<usize>> {
    let mut vertices = vec![start];
    let mut neighbours = Vec::new();
    for &waypoint in path.iter().skip(1) {
        let current = *vertices.last()?;
        graph.neighbours_into(current, &mut neighbours);
        let next = neighbours
            .iter()
            .map(|&(vertex, _)| vertex)
            .find(|&vertex| graph.point(vertex) == waypoint)?;
        vertices.push(next);
    }
    Some(vertices)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::fleet::corridor;
    use crate::planner::{plan, PreparedSpace};
    use crate::sample_maps::paper_scenario;

    /// Every vertex's point and neighbour list, in vertex order.
    fn layout(graph: &dyn SpatialGraph) -> Vec<(Point, Vec<(usize, f64)>)> {
        (0..graph.vertex_count())
            .map(|vertex| {
                let mut neighbours = Vec::new();
                graph.neighbours_into(vertex, &mut neighbours);
                (graph.point(vertex), neighbours)
            })
            .collect()
    }

    /// The paper's routes (its robots are alike) and the space of their radius.
    fn paper_routes() -> (Vec<Vec<Point>>, f64, PreparedSpace) {
        let scenario = paper_scenario();
        let result = plan(&scenario).unwrap();
        let radius = scenario.robots[0].radius;
        assert!(scenario.robots.iter().all(|robot| robot.radius == radius));
        let space =
            PreparedSpace::build(&scenario.workspace, radius, scenario.parameters.arc_segments).unwrap();
        let routes = result
            .robots
            .into_iter()
            .map(|planned| planned.waypoints)
            .collect();
        (routes, radius, space)
    }

    #[test]
    fn corridors_from_the_cache_are_the_corridors_worked_out_afresh() {
        let (routes, radius, space) = paper_routes();
        let cache = space.side_steps();
        let mut side_steps = 0;
        for (robot, path) in routes.iter().enumerate() {
            // Two spacings on the same segments: each is kept apart.
            for spacing in [2.0 * radius + 0.05, 3.0 * radius] {
                let fresh = layout(corridor(path, space.cspace(), spacing, None).graph());
                let first = layout(corridor(path, space.cspace(), spacing, Some(cache)).graph());
                let kept = cache.len();
                let again = layout(corridor(path, space.cspace(), spacing, Some(cache)).graph());
                assert_eq!(first, fresh, "robot {robot} at spacing {spacing}");
                assert_eq!(again, fresh, "robot {robot} at spacing {spacing}");
                assert_eq!(
                    cache.len(),
                    kept,
                    "robot {robot}: the second corridor came from the cache"
                );
                side_steps += fresh.len() - path.len();
            }
        }
        assert!(
            side_steps > 20,
            "the paper's routes have room to step aside: {side_steps}"
        );
        assert!(
            cache.len() > routes.len(),
            "every route segment kept: {}",
            cache.len()
        );
    }

    #[test]
    fn a_full_cache_keeps_no_more_and_still_answers() {
        let (routes, _, space) = paper_routes();
        let tiny = SideStepCache {
            kept: Mutex::default(),
            capacity: 10,
        };
        for path in &routes {
            let fresh = layout(corridor(path, space.cspace(), 0.45, None).graph());
            assert_eq!(
                layout(corridor(path, space.cspace(), 0.45, Some(&tiny)).graph()),
                fresh
            );
            assert!(tiny.lock().vertices <= 10, "{}", tiny.lock().vertices);
        }
        let kept: usize = tiny
            .lock()
            .segments
            .values()
            .map(|steps| steps.vertices.len())
            .sum();
        assert_eq!(kept, tiny.lock().vertices, "the count is of the segments kept");
    }

    #[test]
    fn a_segment_of_no_length_has_no_side_steps() {
        let space = PreparedSpace::build(&paper_scenario().workspace, 0.2, 32).unwrap();
        let at = Point::new(1.0, 1.0);
        assert_eq!(
            segment_side_steps(at, at, space.cspace(), 0.5, true),
            SegmentSideSteps::default()
        );
    }
}
