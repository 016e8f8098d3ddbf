//! The visibility graph of a configuration space (MRPP's roadmap).
//!
//! Vertices are the distinct convex obstacle corners inside the bounds. Edges join mutually
//! visible corners, weighted by Euclidean length, and are kept only when their line is tangent to
//! the obstacle at both ends ("bitangent"): a shortest path bends only around a corner it wraps,
//! so the pruned edges never lie on one. An edge whose open segment passes exactly through
//! another corner is also left out: the two shorter edges through that corner are kept and give
//! the same length. Shortest path lengths are therefore those of the full visibility graph.
//!
//! The graph is built by triangular expansion over a constrained Delaunay triangulation
//! ([`expansion`], [`triangulation`]): from every corner, the visible corners are found in time
//! proportional to the triangles its visible region crosses, and only within the view cones that
//! can hold lines tangent at the corner, instead of testing all pairs against all obstacle edges.
//! A query keeps the triangulation: it locates the start and the goal and expands from them only,
//! then searches the corner graph, passing chains of two-edge corners (the rounded corners of
//! inflated obstacles) in one step ([`query`]). When the rings cannot be triangulated as a valid
//! map (crossing edges, coordinates beyond the exact predicates' range) both fall back to exact
//! pairwise tests with [`ConfigurationSpace::segment_is_free`], which is O(n²·e) to build.

mod chains;
mod corners;
mod expansion;
mod landmarks;
mod query;
mod triangulation;

use chains::{HubGraph, Rows};
use corners::CornerSet;
use expansion::{Expansion, Target};
use landmarks::GoalBounds;
pub use landmarks::{Landmarks, DEFAULT_LANDMARKS};
use query::QueryGraph;
use triangulation::{FreeSpaceTriangulation, Location, NONE};

use super::{GraphSize, Roadmap, SpatialGraph};
use crate::budget::MemoryBudget;
use crate::deadline::{Deadline, NO_DEADLINE};
use crate::error::{LimitError, PlanError};
use crate::geometry::{distance, ConfigurationSpace, Point};
use crate::graph::search::Search;

/// Corners expanded between two deadline checks of [`VisibilityGraph::build_until`]: one
/// expansion costs microseconds, a check (reading the clock) tens of nanoseconds.
pub const CORNERS_PER_DEADLINE_CHECK: usize = 64;

/// Budget units per ring point charged for the free-space triangulation and the sight map (its
/// vertices, faces and per-vertex tables) before they are built.
const TRIANGULATION_UNITS_PER_POINT: usize = 4;

/// [`PlanError::LimitExceeded`] once the edges found exceed the budget's room for them.
fn check_edges(edges: usize, max_edges: usize) -> Result<(), PlanError> {
    if edges <= max_edges {
        return Ok(());
    }
    Err(LimitError::VisibilityEdges { max_edges }.into())
}

/// A path through the visibility graph between two free points.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadmapPath {
    /// Start, the corners passed, goal (two equal points when start equals goal).
    pub waypoints: Vec<Point>,
    /// Euclidean length, metres.
    pub length: f64,
}

/// A visibility graph with one query's start and goal attached.
#[derive(Debug, Clone)]
pub struct QueryRoadmap {
    pub roadmap: Roadmap,
    /// Vertex index of the start.
    pub start: usize,
    /// Vertex index of the goal.
    pub goal: usize,
}

/// A visibility graph with one query's start and goal attached, borrowed rather than copied:
/// corner i is vertex i, the start is vertex n and the goal vertex n + 1 (n corners), exactly as
/// in [`VisibilityGraph::query_roadmap`], with the same edges.
#[derive(Debug, Clone)]
pub struct AttachedQuery<'g> {
    graph: &'g VisibilityGraph,
    start_point: Point,
    goal_point: Point,
    /// Corners joined to the start with edge lengths (metres), sorted by corner.
    from_start: Vec<(usize, f64)>,
    /// Corners joined to the goal with edge lengths (metres), sorted by corner.
    to_goal: Vec<(usize, f64)>,
    /// Start and goal see each other.
    direct: bool,
    /// The goal's landmark distances, valid for paths through the start too.
    goal_bounds: GoalBounds,
    /// Vertex index of the start.
    pub start: usize,
    /// Vertex index of the goal.
    pub goal: usize,
}

impl AttachedQuery<'_> {
    /// Lower bound, metres, on the length of every path from `vertex` to the goal in this graph
    /// (paths through the start included): the larger of the straight line and the graph's
    /// landmark bound (see [`Landmarks`]). Admissible and, up to a rounding slack of a micrometre
    /// per kilometre, consistent, so an A* over this graph or over a space-time graph built on it
    /// (where waiting only adds cost) may use it as its heuristic. 0 for out-of-range vertices.
    pub fn lower_bound(&self, vertex: usize) -> f64 {
        let straight = (1.0 - STRAIGHT_LINE_SHRINK)
            * distance(SpatialGraph::point(self, vertex.min(self.goal)), self.goal_point);
        let landmarks = &self.graph.landmarks;
        let bound = if vertex < self.start {
            landmarks.lower_bound(vertex, &self.goal_bounds)
        } else if vertex == self.start {
            landmarks.lower_bound_from(&self.from_start, &self.goal_bounds)
        } else {
            return 0.0;
        };
        straight.max(bound)
    }

    /// The attached edge from `corner` in `joined` (sorted by corner), if any.
    fn joined_length(joined: &[(usize, f64)], corner: usize) -> Option<f64> {
        joined
            .binary_search_by_key(&corner, |&(c, _)| c)
            .ok()
            .map(|position| joined[position].1)
    }
}

impl SpatialGraph for AttachedQuery<'_> {
    fn vertex_count(&self) -> usize {
        self.goal + 1
    }

    fn point(&self, vertex: usize) -> Point {
        if vertex == self.start {
            self.start_point
        } else if vertex == self.goal {
            self.goal_point
        } else {
            self.graph.corners.point(vertex)
        }
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let direct = distance(self.start_point, self.goal_point);
        if vertex == self.start {
            out.extend_from_slice(&self.from_start);
            if self.direct {
                out.push((self.goal, direct));
            }
        } else if vertex == self.goal {
            out.extend_from_slice(&self.to_goal);
            if self.direct {
                out.push((self.start, direct));
            }
        } else {
            out.extend(self.graph.neighbours_of(vertex));
            if let Some(length) = Self::joined_length(&self.from_start, vertex) {
                out.push((self.start, length));
            }
            if let Some(length) = Self::joined_length(&self.to_goal, vertex) {
                out.push((self.goal, length));
            }
        }
    }
}

/// Relative amount by which straight-line bounds are shrunk so that rounding in the edge lengths
/// (each computed separately) can never make them exceed the true remaining length.
const STRAIGHT_LINE_SHRINK: f64 = 1e-12;

/// Visibility graph over the convex corners of a configuration space, built once per
/// (map, inflation) and reused by every query.
#[derive(Debug, Clone)]
pub struct VisibilityGraph {
    corners: CornerSet,
    /// Adjacency in compressed rows: the edges of corner `c` are
    /// `neighbours[edge_start[c]..edge_start[c + 1]]`, with lengths in metres alongside.
    edge_start: Vec<usize>,
    neighbours: Vec<u32>,
    lengths: Vec<f64>,
    /// The graph between corners of other degrees than two, for searching.
    hubs: HubGraph,
    sight: Option<SightMap>,
    /// Landmark distance tables for the A* bound.
    landmarks: Landmarks,
}

/// The corner graph alone (vertex i = corner i), for whole-graph searches such as the landmark
/// Dijkstras.
impl SpatialGraph for VisibilityGraph {
    fn vertex_count(&self) -> usize {
        self.corners.len()
    }

    fn point(&self, vertex: usize) -> Point {
        self.corners.point(vertex)
    }

    fn for_each_neighbour<F: FnMut(usize, f64)>(&self, vertex: usize, mut visit: F) {
        for (neighbour, length) in self.neighbours_of(vertex) {
            visit(neighbour, length);
        }
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        self.for_each_neighbour(vertex, |neighbour, cost| out.push((neighbour, cost)));
    }
}

/// The triangulation kept for queries, with the corner at each triangulation vertex.
#[derive(Debug, Clone)]
struct SightMap {
    triangulation: FreeSpaceTriangulation,
    /// Per triangulation vertex: its corner index, or [`NONE`].
    corner_of: Vec<u32>,
    /// Per corner: its triangulation vertex.
    vertex_of: Vec<u32>,
    /// Per triangulation vertex: lines of sight end there (a corner, or outside the bounds).
    stops: Vec<bool>,
}

/// How a query's start and goal join the corner graph.
#[derive(Debug, Clone, Default)]
struct Connections {
    from_start: Vec<(u32, f64)>,
    to_goal: Vec<(u32, f64)>,
    direct: bool,
}

/// How a start and a goal join one visibility graph, worked out by
/// [`VisibilityGraph::shortest_path_attached`] and kept so that the same query's roadmap
/// ([`VisibilityGraph::attach_again`]) does not work it out a second time.
#[derive(Debug, Clone)]
pub struct Attachment {
    /// Address of the graph it belongs to: it is used only on that graph.
    graph: usize,
    start: Point,
    goal: Point,
    connections: Connections,
}

impl VisibilityGraph {
    /// Builds the graph by triangular expansion (see the module documentation).
    pub fn build(cspace: &ConfigurationSpace) -> Self {
        Self::build_until(cspace, &NO_DEADLINE).expect("a build without deadline runs to completion")
    }

    /// [`build`](Self::build) that gives up (`None`) once `deadline` expires, so that a huge map
    /// cannot hold a request past its deadline. Checked before and after the triangulation,
    /// every [`CORNERS_PER_DEADLINE_CHECK`] corners of the expansion (every row of the pairwise
    /// fallback) and before each landmark's Dijkstra.
    pub fn build_until(cspace: &ConfigurationSpace, deadline: &Deadline) -> Option<Self> {
        Self::build_within(cspace, deadline, MemoryBudget::UNLIMITED).ok()
    }

    /// [`build_until`](Self::build_until) that also stops with [`PlanError::LimitExceeded`] when
    /// the triangulation (estimated from the rings' points before it is built), the edges found
    /// so far or the landmark tables would not fit in `budget`; [`PlanError::DeadlineExceeded`]
    /// once `deadline` expires.
    pub fn build_within(
        cspace: &ConfigurationSpace,
        deadline: &Deadline,
        budget: MemoryBudget,
    ) -> Result<Self, PlanError> {
        Self::build_within_landmarks(cspace, deadline, budget, DEFAULT_LANDMARKS)
    }

    /// [`build_until`](Self::build_until) with `landmarks` landmark tables instead of
    /// [`DEFAULT_LANDMARKS`] (0: A* falls back to the straight-line bound). Lengths found do not
    /// depend on it, only the work of A*.
    pub fn build_with_landmarks(
        cspace: &ConfigurationSpace,
        deadline: &Deadline,
        landmarks: usize,
    ) -> Option<Self> {
        Self::build_within_landmarks(cspace, deadline, MemoryBudget::UNLIMITED, landmarks).ok()
    }

    fn build_within_landmarks(
        cspace: &ConfigurationSpace,
        deadline: &Deadline,
        budget: MemoryBudget,
        landmarks: usize,
    ) -> Result<Self, PlanError> {
        let mut graph = Self::build_corner_graph(cspace, deadline, budget)?;
        // One f32 per corner and landmark: 16 of them fill a unit.
        let table_units = graph.corners.len().saturating_mul(landmarks) / 16 + 1;
        budget.check(
            graph.size().vertices + graph.size().edges + table_units,
            "the visibility graph's landmark tables",
        )?;
        graph.landmarks =
            Landmarks::select(&graph, landmarks, deadline).ok_or(PlanError::DeadlineExceeded)?;
        Ok(graph)
    }

    fn build_corner_graph(
        cspace: &ConfigurationSpace,
        deadline: &Deadline,
        budget: MemoryBudget,
    ) -> Result<Self, PlanError> {
        if deadline.is_expired() {
            return Err(PlanError::DeadlineExceeded);
        }
        let ring_points: usize = cspace.rings().iter().map(|ring| ring.len()).sum();
        let base = ring_points
            .saturating_add(4)
            .saturating_mul(TRIANGULATION_UNITS_PER_POINT);
        budget.check(base, "the visibility graph's triangulation")?;
        let max_edges = budget.units().saturating_sub(base);
        let Some(triangulation) = FreeSpaceTriangulation::build(cspace) else {
            return Self::build_naive_from(cspace, CornerSet::new(cspace, &[]), deadline, max_edges);
        };
        if deadline.is_expired() {
            return Err(PlanError::DeadlineExceeded);
        }
        let corners = CornerSet::new(cspace, &triangulation.convex_obstacle_wedges());
        match SightMap::new(cspace, &corners, triangulation) {
            Some(sight) => {
                let edges = sight.bitangent_edges(&corners, deadline, max_edges)?;
                Ok(Self::assemble(corners, &edges, Some(sight)))
            }
            None => Self::build_naive_from(cspace, corners, deadline, max_edges),
        }
    }

    /// Reference builder of the tests: the same corners, every pair tested with the exact
    /// [`ConfigurationSpace::segment_is_free`], O(n²·e). Keeps every bitangent edge, including
    /// those through other corners; queries on it also test pairwise.
    #[cfg(test)]
    pub fn build_naive(cspace: &ConfigurationSpace) -> Self {
        let meeting_wedges = FreeSpaceTriangulation::build(cspace)
            .map(|triangulation| triangulation.convex_obstacle_wedges())
            .unwrap_or_default();
        let mut graph = Self::build_naive_from(
            cspace,
            CornerSet::new(cspace, &meeting_wedges),
            &NO_DEADLINE,
            usize::MAX,
        )
        .expect("a build without deadline or edge limit runs to completion");
        graph.landmarks = Landmarks::select(&graph, DEFAULT_LANDMARKS, &NO_DEADLINE)
            .expect("a selection without deadline runs to completion");
        graph
    }

    fn build_naive_from(
        cspace: &ConfigurationSpace,
        corners: CornerSet,
        deadline: &Deadline,
        max_edges: usize,
    ) -> Result<Self, PlanError> {
        let mut edges = Vec::new();
        for a in 0..corners.len() {
            if deadline.is_expired() {
                return Err(PlanError::DeadlineExceeded);
            }
            check_edges(edges.len(), max_edges)?;
            for b in a + 1..corners.len() {
                let (pa, pb) = (corners.point(a), corners.point(b));
                if corners.is_tangent(a, pb) && corners.is_tangent(b, pa) && cspace.segment_is_free(pa, pb) {
                    edges.push((a as u32, b as u32));
                }
            }
        }
        Ok(Self::assemble(corners, &edges, None))
    }

    fn assemble(corners: CornerSet, edges: &[(u32, u32)], sight: Option<SightMap>) -> Self {
        let mut edge_start = vec![0usize; corners.len() + 1];
        for &(a, b) in edges {
            edge_start[a as usize + 1] += 1;
            edge_start[b as usize + 1] += 1;
        }
        for c in 0..corners.len() {
            edge_start[c + 1] += edge_start[c];
        }
        let mut fill = edge_start.clone();
        let mut neighbours = vec![0u32; 2 * edges.len()];
        let mut lengths = vec![0.0; 2 * edges.len()];
        for &(a, b) in edges {
            let length = distance(corners.point(a as usize), corners.point(b as usize));
            for (from, to) in [(a, b), (b, a)] {
                let slot = &mut fill[from as usize];
                neighbours[*slot] = to;
                lengths[*slot] = length;
                *slot += 1;
            }
        }
        let hubs = HubGraph::new(&Rows {
            edge_start: &edge_start,
            neighbours: &neighbours,
            lengths: &lengths,
        });
        Self {
            corners,
            edge_start,
            neighbours,
            lengths,
            hubs,
            sight,
            landmarks: Landmarks::default(),
        }
    }

    /// The landmark tables prepared with the graph.
    pub fn landmarks(&self) -> &Landmarks {
        &self.landmarks
    }

    /// Lower bound, metres, on the graph distance between corners `a` and `b`: the larger of the
    /// straight line and the landmark bound. 0 for out-of-range corners.
    pub fn lower_bound(&self, a: usize, b: usize) -> f64 {
        let n = self.corners.len();
        if a >= n || b >= n {
            return 0.0;
        }
        let straight = (1.0 - STRAIGHT_LINE_SHRINK) * distance(self.corners.point(a), self.corners.point(b));
        straight.max(self.landmarks.between(a, b))
    }

    /// Vertices and edges of the corner graph (without any query's start and goal).
    pub fn size(&self) -> GraphSize {
        GraphSize {
            vertices: self.corners.len(),
            edges: self.neighbours.len() / 2,
        }
    }

    /// The corners (graph vertices), metres, in lexicographic (x, y) order.
    pub fn corners(&self) -> &[Point] {
        self.corners.points()
    }

    /// Every edge once, as corner indices (a, b) with a < b.
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.corners.len()).flat_map(move |a| {
            self.neighbours_of(a)
                .filter(move |&(b, _)| a < b)
                .map(move |(b, _)| (a, b))
        })
    }

    /// Neighbours of `corner` with edge lengths, metres.
    pub fn neighbours_of(&self, corner: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.edge_start[corner]..self.edge_start[corner + 1];
        self.neighbours[range.clone()]
            .iter()
            .zip(&self.lengths[range])
            .map(|(&b, &length)| (b as usize, length))
    }

    /// The corner graph as a [`Roadmap`] (vertex i = corner i), for analyses such as λ2.
    pub fn to_roadmap(&self) -> Roadmap {
        let mut roadmap = Roadmap::new(self.corners.points().to_vec());
        for a in 0..self.corners.len() {
            for (b, length) in self.neighbours_of(a) {
                if a < b {
                    roadmap.add_edge(a, b, length);
                }
            }
        }
        roadmap
    }

    /// The corner graph with `start` and `goal` attached as a [`Roadmap`] (corner i = vertex i,
    /// start = vertex n, goal = vertex n + 1), for planners that need an owned [`Roadmap`].
    /// `None` when start or goal is not free. Copies the whole graph: O(vertices + edges) per
    /// call; [`Self::attach`] gives the same graph by reference.
    pub fn query_roadmap(
        &self,
        cspace: &ConfigurationSpace,
        start: Point,
        goal: Point,
    ) -> Option<QueryRoadmap> {
        let usable = |q: Point| q.x.is_finite() && q.y.is_finite() && cspace.in_bounds(q);
        if !usable(start) || !usable(goal) {
            return None;
        }
        let connections = match &self.sight {
            Some(sight) => sight.connect(&self.corners, cspace, start, goal),
            None => connect_pairwise(&self.corners, cspace, start, goal),
        }?;
        let mut roadmap = self.to_roadmap();
        let start_vertex = roadmap.add_vertex(start);
        let goal_vertex = roadmap.add_vertex(goal);
        for &(corner, length) in &connections.from_start {
            roadmap.add_edge(start_vertex, corner as usize, length);
        }
        for &(corner, length) in &connections.to_goal {
            roadmap.add_edge(corner as usize, goal_vertex, length);
        }
        if connections.direct {
            roadmap.add_edge(start_vertex, goal_vertex, distance(start, goal));
        }
        Some(QueryRoadmap {
            roadmap,
            start: start_vertex,
            goal: goal_vertex,
        })
    }

    /// The corner graph with `start` and `goal` attached, borrowing the graph instead of copying
    /// it (vertex numbering and edges as in [`Self::query_roadmap`]): O(edges at start and goal)
    /// per call. `None` when start or goal is not free.
    pub fn attach(
        &self,
        cspace: &ConfigurationSpace,
        start: Point,
        goal: Point,
    ) -> Option<AttachedQuery<'_>> {
        let usable = |q: Point| q.x.is_finite() && q.y.is_finite() && cspace.in_bounds(q);
        if !usable(start) || !usable(goal) {
            return None;
        }
        let connections = match &self.sight {
            Some(sight) => sight.connect(&self.corners, cspace, start, goal),
            None => connect_pairwise(&self.corners, cspace, start, goal),
        }?;
        Some(self.attach_connected(start, goal, &connections))
    }

    /// [`Self::attach`] of `start` and `goal` joined as `attachment` says, when it was worked
    /// out for them on this graph; `None` when it was not.
    pub fn attach_again(
        &self,
        attachment: &Attachment,
        start: Point,
        goal: Point,
    ) -> Option<AttachedQuery<'_>> {
        let same = attachment.graph == self as *const Self as usize
            && attachment.start == start
            && attachment.goal == goal;
        same.then(|| self.attach_connected(start, goal, &attachment.connections))
    }

    fn attach_connected(&self, start: Point, goal: Point, connections: &Connections) -> AttachedQuery<'_> {
        let sorted = |joined: &[(u32, f64)]| {
            let mut joined: Vec<(usize, f64)> =
                joined.iter().map(|&(c, length)| (c as usize, length)).collect();
            joined.sort_by_key(|&(c, _)| c);
            joined
        };
        let n = self.corners.len();
        let from_start = sorted(&connections.from_start);
        let to_goal = sorted(&connections.to_goal);
        let goal_bounds = self.landmarks.goal_bounds(
            to_goal.iter().copied(),
            Some((from_start.as_slice(), distance(start, goal))),
        );
        AttachedQuery {
            graph: self,
            start_point: start,
            goal_point: goal,
            from_start,
            to_goal,
            direct: connections.direct,
            goal_bounds,
            start: n,
            goal: n + 1,
        }
    }

    /// Was the graph built (and are queries answered) by triangular expansion rather than by the
    /// pairwise fallback?
    pub fn is_triangulated(&self) -> bool {
        self.sight.is_some()
    }

    /// Shortest collision-free path from `start` to `goal` (both free points of `cspace`, the
    /// space this graph was built from), or `None` when they are not connected or not free. The
    /// returned size counts the corner graph plus start, goal and their connecting edges. `search`
    /// may also be the scenario document's [`crate::scenario::Search`].
    pub fn shortest_path(
        &self,
        cspace: &ConfigurationSpace,
        start: Point,
        goal: Point,
        search: impl Into<Search>,
    ) -> (Option<RoadmapPath>, GraphSize) {
        let (path, size, _) = self.shortest_path_attached(cspace, start, goal, search);
        (path, size)
    }

    /// [`Self::shortest_path`] that also returns how start and goal joined the graph (`None`
    /// when they could not), for [`Self::attach_again`].
    pub fn shortest_path_attached(
        &self,
        cspace: &ConfigurationSpace,
        start: Point,
        goal: Point,
        search: impl Into<Search>,
    ) -> (Option<RoadmapPath>, GraphSize, Option<Attachment>) {
        let search = search.into();
        let corner_size = self.size();
        let mut size = GraphSize {
            vertices: corner_size.vertices + 2,
            edges: corner_size.edges,
        };
        let usable = |q: Point| q.x.is_finite() && q.y.is_finite() && cspace.in_bounds(q);
        if !usable(start) || !usable(goal) {
            return (None, size, None);
        }
        let connections = match &self.sight {
            Some(sight) => sight.connect(&self.corners, cspace, start, goal),
            None => connect_pairwise(&self.corners, cspace, start, goal),
        };
        let Some(connections) = connections else {
            return (None, size, None);
        };
        size.edges += connections.from_start.len() + connections.to_goal.len() + connections.direct as usize;
        let query = QueryGraph::new(self, start, goal, &connections);
        let path = query
            .shortest_path(search)
            .map(|(waypoints, length)| RoadmapPath { waypoints, length });
        let attachment = Attachment {
            graph: self as *const Self as usize,
            start,
            goal,
            connections,
        };
        (path, size, Some(attachment))
    }
}

impl SightMap {
    fn new(
        cspace: &ConfigurationSpace,
        corners: &CornerSet,
        triangulation: FreeSpaceTriangulation,
    ) -> Option<Self> {
        let mut corner_of = vec![NONE; triangulation.points().len()];
        let mut vertex_of = Vec::with_capacity(corners.len());
        for (corner, &point) in corners.points().iter().enumerate() {
            let vertex = triangulation.vertex_at(point)?;
            corner_of[vertex as usize] = corner as u32;
            vertex_of.push(vertex);
        }
        let stops = triangulation
            .points()
            .iter()
            .zip(&corner_of)
            .map(|(&point, &corner)| corner != NONE || !cspace.in_bounds(point))
            .collect();
        Some(Self {
            triangulation,
            corner_of,
            vertex_of,
            stops,
        })
    }

    /// Bitangent edges between mutually visible corners, each once as (a, b) with a < b.
    /// `None` once `deadline` expires.
    fn bitangent_edges(
        &self,
        corners: &CornerSet,
        deadline: &Deadline,
        max_edges: usize,
    ) -> Result<Vec<(u32, u32)>, PlanError> {
        let mut expansion = Expansion::new(&self.triangulation, &self.stops);
        let mut edges = Vec::new();
        for (corner, &vertex) in self.vertex_of.iter().enumerate() {
            if corner % CORNERS_PER_DEADLINE_CHECK == 0 {
                if deadline.is_expired() {
                    return Err(PlanError::DeadlineExceeded);
                }
                check_edges(edges.len(), max_edges)?;
            }
            let apex = corners.point(corner);
            let location = Location {
                vertex: Some(vertex),
                faces: self.triangulation.faces_around(vertex).to_vec(),
                ..Location::default()
            };
            let wedge = corners.single_wedge(corner);
            expansion.run(apex, &location, None, wedge, &mut |seen: u32| {
                let other = self.corner_of[seen as usize];
                if other != NONE
                    && other as usize > corner
                    && corners.is_tangent(corner, corners.point(other as usize))
                    && corners.is_tangent(other as usize, apex)
                {
                    edges.push((corner as u32, other));
                }
            });
        }
        check_edges(edges.len(), max_edges)?;
        Ok(edges)
    }

    /// Corners seen from `point` along lines tangent at the corner, with distances; a corner at
    /// `point` itself is joined at distance 0. Also reports what was learned about `target`.
    fn tangent_corners(
        &self,
        expansion: &mut Expansion<'_>,
        corners: &CornerSet,
        point: Point,
        location: &Location,
        target: Option<Target<'_>>,
    ) -> (Vec<(u32, f64)>, expansion::TargetSight) {
        let mut joined = Vec::new();
        if let Some(corner) = location
            .vertex
            .map(|v| self.corner_of[v as usize])
            .filter(|&c| c != NONE)
        {
            joined.push((corner, 0.0));
        }
        let sight = expansion.run(point, location, target, None, &mut |seen: u32| {
            let corner = self.corner_of[seen as usize];
            if corner != NONE && corners.is_tangent(corner as usize, point) {
                joined.push((corner, distance(point, corners.point(corner as usize))));
            }
        });
        (joined, sight)
    }

    /// Joins start and goal to the graph; `None` when either lies inside an obstacle.
    fn connect(
        &self,
        corners: &CornerSet,
        cspace: &ConfigurationSpace,
        start: Point,
        goal: Point,
    ) -> Option<Connections> {
        let start_location = self.triangulation.locate(start);
        let goal_location = self.triangulation.locate(goal);
        if !start_location.is_free() || !goal_location.is_free() {
            return None;
        }
        if start == goal {
            return Some(Connections {
                direct: true,
                ..Connections::default()
            });
        }
        let target = Target {
            point: goal,
            location: &goal_location,
        };
        let mut expansion = Expansion::new(&self.triangulation, &self.stops);
        let (from_start, sight) =
            self.tangent_corners(&mut expansion, corners, start, &start_location, Some(target));
        let (to_goal, _) = self.tangent_corners(&mut expansion, corners, goal, &goal_location, None);
        // Only a start or goal on an obstacle boundary with no free face around it can be seen
        // without a line of sight entering one of its faces.
        let undecided = sight.undecided
            || start_location.faces.is_empty()
            || (goal_location.faces.is_empty() && goal_location.vertex.is_none());
        let direct = sight.visible || (undecided && cspace.segment_is_free(start, goal));
        Some(Connections {
            from_start,
            to_goal,
            direct,
        })
    }
}

/// [`SightMap::connect`] by exact pairwise tests, for graphs built without a triangulation.
fn connect_pairwise(
    corners: &CornerSet,
    cspace: &ConfigurationSpace,
    start: Point,
    goal: Point,
) -> Option<Connections> {
    if !cspace.point_is_free(start) || !cspace.point_is_free(goal) {
        return None;
    }
    let join = |point: Point| -> Vec<(u32, f64)> {
        (0..corners.len())
            .filter(|&c| corners.is_tangent(c, point) && cspace.segment_is_free(point, corners.point(c)))
            .map(|c| (c as u32, distance(point, corners.point(c))))
            .collect()
    };
    Some(Connections {
        from_start: join(start),
        to_goal: join(goal),
        direct: cspace.segment_is_free(start, goal),
    })
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;
    use crate::geometry::p;
    use crate::geometry::predicates::on_open_segment;
    use crate::geometry::Ring;
    use crate::graph::{search, shortest_path};
    use crate::scenario::Bounds;

    fn space_in(size: f64, rings: Vec<Ring>) -> ConfigurationSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(size, size),
        };
        ConfigurationSpace::from_rings(bounds, 0.0, rings)
    }

    fn space(rings: Vec<Ring>) -> ConfigurationSpace {
        space_in(10.0, rings)
    }

    /// Shortest length by brute force: every ring vertex, all pairs tested against every obstacle
    /// edge, no pruning, Dijkstra.
    fn oracle_length(cspace: &ConfigurationSpace, start: Point, goal: Point) -> Option<f64> {
        let mut points = vec![start, goal];
        for ring in cspace.rings() {
            points.extend(ring.points().iter().filter(|&&q| cspace.point_is_free(q)));
        }
        let mut roadmap = Roadmap::new(points.clone());
        for a in 0..points.len() {
            for b in a + 1..points.len() {
                if cspace.segment_is_free(points[a], points[b]) {
                    roadmap.add_edge(a, b, distance(points[a], points[b]));
                }
            }
        }
        shortest_path(&roadmap, 0, 1, Search::Dijkstra, 1.0).map(|found| found.cost)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    /// The path's length from both builders and both searches, after checking that they agree
    /// with each other and with the oracle and that every segment is collision-free.
    fn checked_length(cspace: &ConfigurationSpace, start: Point, goal: Point) -> Option<f64> {
        let fast = VisibilityGraph::build(cspace);
        assert!(fast.is_triangulated());
        let naive = VisibilityGraph::build_naive(cspace);
        let oracle = oracle_length(cspace, start, goal);
        let mut lengths = Vec::new();
        for graph in [&fast, &naive] {
            for search in [Search::Dijkstra, Search::Astar] {
                let (path, _) = graph.shortest_path(cspace, start, goal, search);
                if let Some(path) = &path {
                    assert_eq!(path.waypoints.first(), Some(&start));
                    assert_eq!(path.waypoints.last(), Some(&goal));
                    let walked: f64 = path.waypoints.windows(2).map(|w| distance(w[0], w[1])).sum();
                    assert!(close(walked, path.length));
                    for w in path.waypoints.windows(2) {
                        assert!(
                            cspace.segment_is_free(w[0], w[1]),
                            "{:?} → {:?} collides",
                            w[0],
                            w[1]
                        );
                    }
                }
                lengths.push(path.map(|path| path.length));
            }
        }
        for length in &lengths {
            match (length, oracle) {
                (Some(a), Some(b)) => {
                    assert!(close(*a, b), "{start:?} → {goal:?}: {lengths:?} vs oracle {b}")
                }
                (None, None) => {}
                _ => panic!("{start:?} → {goal:?}: {lengths:?} vs oracle {oracle:?}"),
            }
        }
        oracle
    }

    fn edge_set(graph: &VisibilityGraph) -> HashSet<(usize, usize)> {
        graph.edges().collect()
    }

    /// The fast graph has a subset of the naive bitangent edges; each one it lacks passes
    /// exactly through another corner.
    fn assert_edges_match_naive(cspace: &ConfigurationSpace) {
        let fast = VisibilityGraph::build(cspace);
        let naive = VisibilityGraph::build_naive(cspace);
        assert_eq!(fast.corners(), naive.corners());
        let (fast_edges, naive_edges) = (edge_set(&fast), edge_set(&naive));
        assert!(
            fast_edges.is_subset(&naive_edges),
            "extra edges: {:?}",
            fast_edges.difference(&naive_edges)
        );
        let corners = fast.corners();
        for &(a, b) in naive_edges.difference(&fast_edges) {
            assert!(
                corners
                    .iter()
                    .any(|&c| on_open_segment(corners[a], corners[b], c)),
                "missing edge {:?} – {:?}",
                corners[a],
                corners[b]
            );
        }
    }

    #[test]
    fn graphs_can_be_shared_between_threads() {
        fn shareable<T: Send + Sync>() {}
        shareable::<VisibilityGraph>();
    }

    #[test]
    fn around_a_single_square() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let expected = 2.0 + 2.0 * 10f64.sqrt();
        assert!(close(
            checked_length(&cspace, p(1.0, 5.0), p(9.0, 5.0)).unwrap(),
            expected
        ));
        let graph = VisibilityGraph::build(&cspace);
        assert_eq!(
            graph.size(),
            GraphSize {
                vertices: 4,
                edges: 4
            }
        );
        let (_, size) = graph.shortest_path(&cspace, p(1.0, 5.0), p(9.0, 5.0), Search::Dijkstra);
        assert_eq!(
            size,
            GraphSize {
                vertices: 6,
                edges: 8
            }
        );
    }

    #[test]
    fn between_two_squares() {
        let cspace = space(vec![
            Ring::rectangle(2.0, 2.0, 4.0, 4.0),
            Ring::rectangle(6.0, 6.0, 8.0, 8.0),
        ]);
        let expected = 2.0 * 10f64.sqrt() + 4.0 * 2f64.sqrt();
        assert!(close(
            checked_length(&cspace, p(1.0, 1.0), p(9.0, 9.0)).unwrap(),
            expected
        ));
        assert_edges_match_naive(&cspace);
    }

    #[test]
    fn through_a_corridor_between_walls_that_reach_the_bounds() {
        let cspace = space(vec![
            Ring::rectangle(2.0, 0.0, 8.0, 4.0),
            Ring::rectangle(2.0, 6.0, 8.0, 10.0),
        ]);
        let expected = 4.0 * 10f64.sqrt();
        assert!(close(
            checked_length(&cspace, p(1.0, 1.0), p(9.0, 9.0)).unwrap(),
            expected
        ));
    }

    #[test]
    fn out_of_the_pocket_of_a_u_shaped_obstacle() {
        let u_shape = Ring::outer(vec![
            p(2.0, 2.0),
            p(8.0, 2.0),
            p(8.0, 3.0),
            p(3.0, 3.0),
            p(3.0, 7.0),
            p(8.0, 7.0),
            p(8.0, 8.0),
            p(2.0, 8.0),
        ]);
        let cspace = space(vec![u_shape]);
        let expected = 20f64.sqrt() + 7.0 + 10f64.sqrt();
        assert!(close(
            checked_length(&cspace, p(4.0, 5.0), p(1.0, 5.0)).unwrap(),
            expected
        ));
    }

    #[test]
    fn an_enclosed_pocket_is_reachable_only_from_inside() {
        let outer = Ring::outer(vec![p(1.0, 1.0), p(9.0, 1.0), p(9.0, 9.0), p(1.0, 9.0)]);
        let hole = Ring::hole(vec![p(3.0, 3.0), p(7.0, 3.0), p(7.0, 7.0), p(3.0, 7.0)]);
        let cspace = space(vec![outer, hole]);
        assert_eq!(checked_length(&cspace, p(4.0, 4.0), p(0.5, 0.5)), None);
        let inside = checked_length(&cspace, p(4.0, 4.0), p(6.0, 6.5)).unwrap();
        assert!(close(inside, (4.0f64 + 6.25).sqrt()));
        assert!(close(
            checked_length(&cspace, p(3.0, 3.0), p(7.0, 7.0)).unwrap(),
            32f64.sqrt()
        ));
    }

    #[test]
    fn paths_bend_where_two_pockets_touch() {
        // Two square pockets in one block touch at (5, 5): neither hole has a convex corner
        // there, but the obstacle sector between them is convex and the path bends around it.
        let block = Ring::outer(vec![p(1.0, 1.0), p(9.0, 1.0), p(9.0, 9.0), p(1.0, 9.0)]);
        let lower = Ring::hole(vec![p(2.0, 2.0), p(5.0, 2.0), p(5.0, 5.0), p(2.0, 5.0)]);
        let upper = Ring::hole(vec![p(5.0, 5.0), p(8.0, 5.0), p(8.0, 8.0), p(5.0, 8.0)]);
        let cspace = space(vec![block, lower, upper]);
        let graph = VisibilityGraph::build(&cspace);
        assert!(graph.corners().contains(&p(5.0, 5.0)));
        // `segment_is_free` judges each ring on its own, and a hole's "interior" there includes
        // the other pocket, so the pairwise builder and the oracle are not used here.
        let path = |start, goal| graph.shortest_path(&cspace, start, goal, Search::Dijkstra).0;
        let bent = path(p(3.0, 4.0), p(7.0, 6.0)).unwrap();
        assert_eq!(bent.waypoints, vec![p(3.0, 4.0), p(5.0, 5.0), p(7.0, 6.0)]);
        assert!(close(bent.length, 2.0 * 5f64.sqrt()));
        let straight = path(p(3.0, 3.0), p(7.0, 7.0)).unwrap();
        assert!(close(straight.length, 32f64.sqrt()));
        assert_eq!(path(p(3.0, 3.0), p(0.5, 0.5)), None);
        assert_eq!(path(p(3.0, 3.0), p(8.5, 5.0)), None);
    }

    #[test]
    fn start_equal_to_goal_and_mutually_visible_points() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let graph = VisibilityGraph::build(&cspace);
        let (path, _) = graph.shortest_path(&cspace, p(2.0, 2.0), p(2.0, 2.0), Search::Dijkstra);
        let path = path.unwrap();
        assert_eq!(
            (path.waypoints, path.length),
            (vec![p(2.0, 2.0), p(2.0, 2.0)], 0.0)
        );
        let (path, _) = graph.shortest_path(&cspace, p(1.0, 1.0), p(9.0, 2.0), Search::Astar);
        assert_eq!(path.unwrap().waypoints, vec![p(1.0, 1.0), p(9.0, 2.0)]);
        assert!(close(
            checked_length(&cspace, p(1.0, 1.0), p(9.0, 2.0)).unwrap(),
            65f64.sqrt()
        ));
    }

    #[test]
    fn without_obstacles_the_path_is_straight() {
        let cspace = space(vec![]);
        let graph = VisibilityGraph::build(&cspace);
        assert_eq!(graph.size(), GraphSize::default());
        let (path, size) = graph.shortest_path(&cspace, p(1.0, 1.0), p(9.0, 9.0), Search::Dijkstra);
        assert!(close(path.unwrap().length, 8.0 * 2f64.sqrt()));
        assert_eq!(
            size,
            GraphSize {
                vertices: 2,
                edges: 1
            }
        );
    }

    #[test]
    fn starts_and_goals_on_obstacle_corners_and_edges() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        assert!(close(
            checked_length(&cspace, p(4.0, 4.0), p(6.0, 6.0)).unwrap(),
            4.0
        ));
        assert!(close(
            checked_length(&cspace, p(5.0, 4.0), p(5.0, 6.0)).unwrap(),
            2.0 + 2.0
        ));
        assert!(close(
            checked_length(&cspace, p(4.0, 4.0), p(4.0, 6.0)).unwrap(),
            2.0
        ));
        assert!(close(
            checked_length(&cspace, p(0.0, 0.0), p(10.0, 10.0)).unwrap(),
            2.0 * 52f64.sqrt()
        ));
    }

    #[test]
    fn points_inside_obstacles_or_outside_the_bounds_are_unreachable() {
        let cspace = space(vec![Ring::rectangle(4.0, 4.0, 6.0, 6.0)]);
        let graph = VisibilityGraph::build(&cspace);
        for (start, goal) in [
            (p(5.0, 5.0), p(1.0, 1.0)),
            (p(1.0, 1.0), p(5.0, 5.0)),
            (p(-1.0, 1.0), p(1.0, 1.0)),
            (p(f64::NAN, 1.0), p(1.0, 1.0)),
        ] {
            assert_eq!(
                graph.shortest_path(&cspace, start, goal, Search::Dijkstra).0,
                None
            );
        }
    }

    #[test]
    fn collinear_corners_drop_only_edges_through_a_corner() {
        let cspace = space(vec![
            Ring::rectangle(1.0, 1.0, 2.0, 2.0),
            Ring::rectangle(4.0, 1.0, 5.0, 2.0),
            Ring::rectangle(7.0, 1.0, 8.0, 2.0),
            Ring::rectangle(4.0, 4.0, 5.0, 5.0),
            Ring::rectangle(7.0, 7.0, 8.0, 8.0),
        ]);
        assert_edges_match_naive(&cspace);
        assert!(
            VisibilityGraph::build(&cspace).size().edges < VisibilityGraph::build_naive(&cspace).size().edges
        );
        assert!(close(
            checked_length(&cspace, p(0.0, 1.0), p(9.0, 1.0)).unwrap(),
            9.0
        ));
        assert!(checked_length(&cspace, p(0.5, 0.5), p(9.0, 9.0)).is_some());
        checked_length(&cspace, p(3.0, 1.5), p(9.0, 2.0));
    }

    #[test]
    fn lines_of_sight_pass_straight_corners_and_touching_corners() {
        let with_straight_corner = Ring::outer(vec![
            p(2.0, 2.0),
            p(4.0, 2.0),
            p(6.0, 2.0),
            p(6.0, 4.0),
            p(2.0, 4.0),
        ]);
        let cspace = space(vec![with_straight_corner]);
        assert_eq!(
            edge_set(&VisibilityGraph::build(&cspace)),
            edge_set(&VisibilityGraph::build_naive(&cspace))
        );
        assert!(close(
            checked_length(&cspace, p(1.0, 2.0), p(7.0, 2.0)).unwrap(),
            6.0
        ));
        assert!(close(
            checked_length(&cspace, p(1.0, 1.0), p(7.0, 5.0)).unwrap(),
            26f64.sqrt() + 10f64.sqrt()
        ));

        let touching = space(vec![
            Ring::rectangle(2.0, 2.0, 4.0, 4.0),
            Ring::rectangle(4.0, 4.0, 6.0, 6.0),
        ]);
        assert_edges_match_naive(&touching);
        assert!(close(
            checked_length(&touching, p(3.0, 5.0), p(5.0, 3.0)).unwrap(),
            8f64.sqrt()
        ));
        assert!(close(
            checked_length(&touching, p(2.0, 6.0), p(6.0, 2.0)).unwrap(),
            32f64.sqrt()
        ));
        checked_length(&touching, p(1.0, 1.0), p(7.0, 7.0));
    }

    #[test]
    fn dijkstra_and_astar_agree_on_the_paper_like_map() {
        let rings: Vec<Ring> = crate::sample_maps::paper_scenario()
            .workspace
            .obstacles
            .iter()
            .filter(|o| o.id != "O12" && o.id != "O13")
            .map(|o| Ring::outer(o.vertices.clone()))
            .collect();
        let cspace = space(rings);
        assert_edges_match_naive(&cspace);
        let graph = VisibilityGraph::build(&cspace);
        for (start, goal) in [
            (p(0.4, 0.4), p(9.5, 8.5)),
            (p(9.6, 4.5), p(0.4, 4.5)),
            (p(5.0, 0.3), p(6.5, 8.7)),
        ] {
            let dijkstra = graph
                .shortest_path(&cspace, start, goal, Search::Dijkstra)
                .0
                .unwrap();
            let astar = graph
                .shortest_path(&cspace, start, goal, Search::Astar)
                .0
                .unwrap();
            assert!(close(dijkstra.length, astar.length));
            checked_length(&cspace, start, goal);
        }
    }

    /// xorshift64*: a tiny deterministic generator for the random maps.
    struct Random(u64);

    impl Random {
        fn below(&mut self, bound: u64) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 32) % bound
        }
    }

    /// Up to six axis-aligned rectangles with integer corners on a 12 m square (many collinear
    /// corners), pairwise disjoint; with `touching`, rectangles may also share a single corner.
    fn random_map(random: &mut Random, touching: bool) -> ConfigurationSpace {
        let mut boxes: Vec<[u64; 4]> = Vec::new();
        let wanted = 1 + random.below(6);
        for _ in 0..40 {
            if boxes.len() as u64 == wanted {
                break;
            }
            let (x0, y0) = (random.below(11), random.below(11));
            let (x1, y1) = (
                (x0 + 1 + random.below(4)).min(12),
                (y0 + 1 + random.below(4)).min(12),
            );
            let fits = boxes.iter().all(|&[a0, b0, a1, b1]| {
                let apart = x1 < a0 || a1 < x0 || y1 < b0 || b1 < y0;
                let corner_to_corner = (x1 == a0 || a1 == x0) && (y1 == b0 || b1 == y0);
                apart || (touching && corner_to_corner)
            });
            if fits {
                boxes.push([x0, y0, x1, y1]);
            }
        }
        let rings = boxes
            .iter()
            .map(|&[x0, y0, x1, y1]| Ring::rectangle(x0 as f64, y0 as f64, x1 as f64, y1 as f64))
            .collect();
        space_in(12.0, rings)
    }

    /// A regular polygon of `sides` vertices around (x, y): its corners form chains of corners
    /// that see only their ring neighbours, like the rounded corners of inflated obstacles.
    fn disc(x: f64, y: f64, radius: f64, sides: usize) -> Ring {
        Ring::outer(
            (0..sides)
                .map(|i| {
                    let angle = std::f64::consts::TAU * i as f64 / sides as f64;
                    p(x + radius * angle.cos(), y + radius * angle.sin())
                })
                .collect(),
        )
    }

    #[test]
    fn paths_wrap_around_chains_of_corners() {
        let cspace = space(vec![
            disc(5.0, 5.0, 2.0, 24),
            disc(2.0, 8.0, 1.0, 12),
            Ring::rectangle(7.5, 1.0, 8.0, 4.0),
        ]);
        assert_edges_match_naive(&cspace);
        let graph = VisibilityGraph::build(&cspace);
        let chained = (0..graph.corners().len()).filter(|&c| graph.neighbours_of(c).count() == 2);
        assert!(chained.count() > 10);
        for (start, goal) in [
            (p(1.0, 5.0), p(9.0, 5.0)),
            (p(5.0, 0.5), p(5.0, 9.5)),
            (p(5.0, 3.0), p(5.0, 7.0)),
            (p(7.0, 5.0), p(3.0, 5.0)),
            (p(0.5, 9.5), p(9.5, 0.5)),
        ] {
            assert!(checked_length(&cspace, start, goal).is_some());
        }
        let around = checked_length(&cspace, p(1.0, 5.0), p(9.0, 5.0)).unwrap();
        assert!(around > 8.0 && around < 2.0 * 3.0 + std::f64::consts::PI * 2.0);
    }

    #[test]
    fn a_chain_that_returns_to_its_hub_still_leads_to_the_goal() {
        // Inflated by 0.01 m, the lower corners of the left block and of the L-shaped wall form
        // one chain whose both ends are the left block's upper right corner.
        let rect = |x0: f64, y0: f64, x1: f64, y1: f64| crate::scenario::Obstacle {
            id: format!("{x0} {y0}"),
            vertices: vec![p(x0, y0), p(x1, y0), p(x1, y1), p(x0, y1)],
        };
        let workspace = crate::scenario::Workspace {
            bounds: Bounds {
                min: p(0.0, 0.0),
                max: p(5.5, 5.25),
            },
            obstacles: vec![
                rect(0.0, 2.0, 1.75, 4.0),
                rect(2.0, 2.0, 5.5, 2.25),
                rect(2.0, 2.0, 2.25, 5.25),
            ],
        };
        let cspace = ConfigurationSpace::build(&workspace, 0.01, 6).unwrap();
        let length = checked_length(&cspace, p(1.66, 4.07), p(5.25, 0.75)).unwrap();
        assert!(length > 5.5 && length < 5.7);
    }

    #[test]
    fn inflated_workspaces_agree_with_the_oracle() {
        let mut random = Random(0x2545_f491_4f6c_dd1d);
        let mut scenario = crate::sample_maps::paper_scenario();
        let mut spaces = vec![ConfigurationSpace::build(&scenario.workspace, 0.2, 16).unwrap()];
        for _ in 0..12 {
            std::sync::Arc::make_mut(&mut scenario.workspace).obstacles = (0..4)
                .map(|i| {
                    let (x, y) = (
                        1.0 + random.below(70) as f64 / 10.0,
                        1.0 + random.below(60) as f64 / 10.0,
                    );
                    let (w, h) = (
                        0.3 + random.below(20) as f64 / 10.0,
                        0.3 + random.below(20) as f64 / 10.0,
                    );
                    crate::scenario::Obstacle {
                        id: format!("O{i}"),
                        vertices: vec![p(x, y), p(x + w, y), p(x + w, y + h), p(x, y + h)],
                    }
                })
                .collect();
            spaces.push(ConfigurationSpace::build(&scenario.workspace, 0.3, 16).unwrap());
        }
        for cspace in &spaces {
            assert!(VisibilityGraph::build(cspace).is_triangulated());
            assert_edges_match_naive(cspace);
            let mut queries = 0;
            while queries < 5 {
                let mut point = || {
                    p(
                        0.2 + random.below(96) as f64 / 10.0,
                        0.2 + random.below(86) as f64 / 10.0,
                    )
                };
                let (start, goal) = (point(), point());
                if cspace.point_is_free(start) && cspace.point_is_free(goal) {
                    checked_length(cspace, start, goal);
                    queries += 1;
                }
            }
        }
    }

    #[test]
    fn fast_and_naive_builders_agree_on_random_maps() {
        let mut random = Random(0x9e37_79b9_7f4a_7c15);
        for map in 0..400 {
            let cspace = random_map(&mut random, map % 2 == 1);
            assert_edges_match_naive(&cspace);
            let mut queries = 0;
            while queries < 6 {
                let mut point = || p(random.below(25) as f64 / 2.0, random.below(25) as f64 / 2.0);
                let (start, goal) = (point(), point());
                if cspace.point_is_free(start) && cspace.point_is_free(goal) {
                    checked_length(&cspace, start, goal);
                    queries += 1;
                }
            }
        }
    }

    fn sorted_neighbours(graph: &dyn SpatialGraph, vertex: usize) -> Vec<(usize, f64)> {
        let mut neighbours = Vec::new();
        graph.neighbours_into(vertex, &mut neighbours);
        neighbours.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        neighbours
    }

    #[test]
    fn attached_queries_have_the_vertices_and_edges_of_the_copied_roadmap() {
        let scenario = crate::sample_maps::paper_scenario();
        let cspace = ConfigurationSpace::build(&scenario.workspace, 0.2, 32).unwrap();
        let graphs = [
            VisibilityGraph::build(&cspace),
            VisibilityGraph::build_naive(&cspace),
        ];
        for (graph, other) in [(&graphs[0], &graphs[1]), (&graphs[1], &graphs[0])] {
            let mut queries: Vec<(Point, Point)> =
                scenario.robots.iter().map(|r| (r.start, r.goal)).collect();
            queries.push((p(0.4, 0.4), p(0.4, 0.4)));
            queries.push((p(0.4, 0.4), p(0.9, 0.4)));
            for (start, goal) in queries {
                let copied = graph.query_roadmap(&cspace, start, goal).unwrap();
                let (_, _, attachment) =
                    graph.shortest_path_attached(&cspace, start, goal, crate::graph::search::Search::Astar);
                let attachment = attachment.unwrap();
                assert!(
                    other.attach_again(&attachment, start, goal).is_none(),
                    "another graph's"
                );
                assert!(graph.attach_again(&attachment, goal, start).is_none() || start == goal);
                for attached in [
                    graph.attach(&cspace, start, goal).unwrap(),
                    graph.attach_again(&attachment, start, goal).unwrap(),
                ] {
                    assert_eq!((attached.start, attached.goal), (copied.start, copied.goal));
                    assert_eq!(
                        SpatialGraph::vertex_count(&attached),
                        copied.roadmap.vertex_count()
                    );
                    for vertex in 0..copied.roadmap.vertex_count() {
                        assert_eq!(
                            SpatialGraph::point(&attached, vertex),
                            copied.roadmap.point(vertex)
                        );
                        assert_eq!(
                            sorted_neighbours(&attached, vertex),
                            sorted_neighbours(&copied.roadmap, vertex),
                            "{start:?} -> {goal:?}, vertex {vertex}"
                        );
                    }
                }
            }
        }
        assert!(VisibilityGraph::build(&cspace)
            .attach(&cspace, p(1.5, 1.5), p(0.4, 0.4))
            .is_none());
    }

    /// Spaces for the landmark tests: a small inflated warehouse and clutter maps bare and
    /// inflated.
    fn landmark_spaces() -> Vec<ConfigurationSpace> {
        let clutter = crate::sample_maps::clutter_workspace(64, 3);
        let bare_clutter = ConfigurationSpace::from_rings(
            clutter.bounds,
            0.0,
            clutter
                .obstacles
                .iter()
                .map(|obstacle| Ring::outer(obstacle.vertices.clone()))
                .collect(),
        );
        vec![
            ConfigurationSpace::build(&crate::sample_maps::warehouse_workspace(8, 5), 0.3, 16).unwrap(),
            bare_clutter,
            ConfigurationSpace::build(&clutter, 0.25, 12).unwrap(),
        ]
    }

    fn random_free_point(random: &mut Random, cspace: &ConfigurationSpace) -> Point {
        let max = cspace.bounds().max;
        loop {
            let point = p(
                random.below(10_000) as f64 / 10_000.0 * max.x,
                random.below(10_000) as f64 / 10_000.0 * max.y,
            );
            if cspace.point_is_free(point) {
                return point;
            }
        }
    }

    #[test]
    fn landmark_bounds_never_exceed_the_true_remaining_length() {
        let mut random = Random(0x5851_f42d_4c95_7f2d);
        for cspace in landmark_spaces() {
            let graph = VisibilityGraph::build(&cspace);
            assert_eq!(graph.landmarks().len(), DEFAULT_LANDMARKS);
            let n = graph.corners().len();
            let mut tighter = 0;
            for _ in 0..12 {
                let (start, goal) = (
                    random_free_point(&mut random, &cspace),
                    random_free_point(&mut random, &cspace),
                );
                let attached = graph.attach(&cspace, start, goal).unwrap();
                // Every path in the attached graph, through the start or not.
                let copied = graph.query_roadmap(&cspace, start, goal).unwrap();
                let to_goal_any = search::distances_from(&copied.roadmap, copied.goal);
                // Paths that never pass through the start, as the query search takes them.
                let mut without_start = graph.to_roadmap();
                let goal_vertex = without_start.add_vertex(goal);
                for &(corner, length) in &attached.to_goal {
                    without_start.add_edge(corner, goal_vertex, length);
                }
                let to_goal_direct = search::distances_from(&without_start, goal_vertex);
                let joined = attached.to_goal.iter().copied();
                let mut search_bounds = graph.landmarks.goal_bounds(joined, None);
                let all_bounds = search_bounds.clone();
                search_bounds.narrow(&graph.landmarks, &attached.from_start, 0.0, 4);
                for vertex in 0..n + 2 {
                    let bound = attached.lower_bound(vertex);
                    assert!(
                        bound <= to_goal_any[vertex],
                        "{start:?} → {goal:?}, vertex {vertex}: bound {bound} > {}",
                        to_goal_any[vertex]
                    );
                    if vertex < n {
                        let truth = to_goal_direct[vertex];
                        for bounds in [&all_bounds, &search_bounds] {
                            let bound = graph.landmarks.lower_bound(vertex, bounds);
                            assert!(bound <= truth, "vertex {vertex}: {bound} > {truth}");
                        }
                        let straight = distance(graph.corners()[vertex], goal);
                        if graph.landmarks.lower_bound(vertex, &all_bounds) > straight + 1.0 {
                            tighter += 1;
                        }
                    }
                }
                assert_eq!(attached.lower_bound(attached.goal), 0.0);
                let corner = random.below(n as u64) as usize;
                let from_corner = search::distances_from(&graph, corner);
                for (other, &length) in from_corner.iter().enumerate() {
                    assert!(graph.lower_bound(corner, other) <= length);
                }
            }
            assert!(
                tighter > 0,
                "the landmarks never beat the straight line by a metre"
            );
        }
    }

    #[test]
    fn an_expired_deadline_stops_the_build_and_a_later_build_gives_the_same_graph() {
        let workspace = crate::sample_maps::warehouse_workspace(4, 3);
        let cspace = ConfigurationSpace::build(&workspace, 0.2, 16).unwrap();
        let expired = crate::deadline::Deadline::within(std::time::Duration::ZERO);
        assert!(VisibilityGraph::build_until(&cspace, &expired).is_none());
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
        let cancelled = crate::deadline::Deadline::none().cancelled_by(flag);
        assert!(VisibilityGraph::build_until(&cspace, &cancelled).is_none());
        let corner_graph = VisibilityGraph::build_with_landmarks(&cspace, &NO_DEADLINE, 0).unwrap();
        assert!(corner_graph.landmarks().is_empty());
        assert!(Landmarks::select(&corner_graph, 4, &expired).is_none());
        let later = VisibilityGraph::build_until(&cspace, &NO_DEADLINE).expect("no deadline");
        assert_eq!(later.landmarks().len(), DEFAULT_LANDMARKS);
        let reference = VisibilityGraph::build(&cspace);
        assert!(reference.size().edges > 0);
        assert_eq!(later.corners(), reference.corners());
        assert_eq!(
            later.edges().collect::<Vec<_>>(),
            reference.edges().collect::<Vec<_>>()
        );
    }
}
