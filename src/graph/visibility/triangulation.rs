//! Constrained Delaunay triangulation of the configuration space (spade), with every obstacle
//! boundary edge as a constraint and every triangle marked free or inside an obstacle: the map on
//! which lines of sight are traced by triangular expansion.
//!
//! Spade decides every orientation with Shewchuk's exact predicates and inserts no new points, so
//! the triangulation is exact for the `f64` ring vertices.

use std::panic::{catch_unwind, AssertUnwindSafe};

use spade::handles::{FixedDirectedEdgeHandle, FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{ConstrainedDelaunayTriangulation, PositionInTriangulation, Triangulation};

use super::corners::lexicographic;
use crate::geometry::predicates::{on_open_segment, orient_sign};
use crate::geometry::{ConfigurationSpace, Point};

/// Marker for "no face" / "blocked" in the compact arrays.
pub(super) const NONE: u32 = u32::MAX;

type Cdt =
    ConstrainedDelaunayTriangulation<spade::Point2<f64>, (), (), (), spade::HierarchyHintGenerator<f64>>;

/// The triangulation in compact arrays indexed by spade's face and vertex indices (face 0 is
/// spade's outer face and is never free).
#[derive(Debug, Clone)]
pub(super) struct FreeSpaceTriangulation {
    cdt: Cdt,
    points: Vec<Point>,
    /// Counter-clockwise vertices of each face; edge `i` runs from vertex `i` to vertex `i + 1`.
    triangles: Vec<[u32; 3]>,
    /// Per face and edge: the free face across it as `face << 2 | edge index there`, or [`NONE`]
    /// when a line of sight cannot cross (constraint edge, obstacle or outside).
    across: Vec<[u32; 3]>,
    free: Vec<bool>,
    /// `around[around_start[v]..around_start[v + 1]]` are the free faces incident to vertex `v`.
    around_start: Vec<u32>,
    around: Vec<u32>,
    /// `boundary[boundary_start[v]..boundary_start[v + 1]]` are the vertices joined to `v` by a
    /// constraint edge: sliding along an obstacle boundary is free even where no free face
    /// borders it (an obstacle edge on the bounds, two obstacles sharing an edge).
    boundary_start: Vec<u32>,
    boundary: Vec<u32>,
}

/// Where a query point lies: the free faces whose closure contains it, and the vertex or edge it
/// lies on, if any.
#[derive(Debug, Clone, Default)]
pub(super) struct Location {
    pub vertex: Option<u32>,
    /// Endpoints of the edge whose relative interior holds the point.
    pub edge: Option<[u32; 2]>,
    pub faces: Vec<u32>,
    /// The point lies on an obstacle boundary (a constraint edge or one of its vertices).
    pub on_boundary: bool,
}

impl Location {
    /// Is the point in the closed free space (of the triangulated region)?
    pub(super) fn is_free(&self) -> bool {
        !self.faces.is_empty() || self.on_boundary
    }
}

/// Largest coordinate magnitude spade's exact predicates accept without overflow.
fn coordinate_is_supported(value: f64) -> bool {
    value.is_finite()
        && value.abs() <= spade::MAX_ALLOWED_VALUE
        && (value == 0.0 || value.abs() >= spade::MIN_ALLOWED_VALUE)
}

impl FreeSpaceTriangulation {
    /// Triangulates the rings and the bounds rectangle of `cspace`. `None` when the rings cannot be
    /// triangulated as a valid map (crossing or overlapping boundary edges, unsupported coordinates):
    /// the caller then falls back to exact pairwise tests.
    pub(super) fn build(cspace: &ConfigurationSpace) -> Option<Self> {
        let bounds = cspace.bounds();
        let mut points: Vec<Point> = cspace
            .rings()
            .iter()
            .flat_map(|ring| ring.points().iter().copied())
            .collect();
        points.extend([
            bounds.min,
            bounds.max,
            Point::new(bounds.min.x, bounds.max.y),
            Point::new(bounds.max.x, bounds.min.y),
        ]);
        if !points
            .iter()
            .all(|q| coordinate_is_supported(q.x) && coordinate_is_supported(q.y))
        {
            return None;
        }
        points.sort_by(lexicographic);
        points.dedup_by(|a, b| a == b);
        let index_of = |q: Point| points.binary_search_by(|probe| lexicographic(probe, &q)).ok();

        let mut ring_edges = Vec::new();
        for ring in cspace.rings() {
            for (a, b) in ring.edges() {
                let (a, b) = (index_of(a)?, index_of(b)?);
                if a != b {
                    ring_edges.push([a, b]);
                }
            }
        }
        let vertices: Vec<spade::Point2<f64>> = points.iter().map(|q| spade::Point2::new(q.x, q.y)).collect();
        // Spade has had panicking corner cases in constraint insertion (issues #107, #109, #111,
        // #116 of Stoeoef/spade); a panic there must not take the planner down.
        let mut conflict = false;
        let cdt = catch_unwind(AssertUnwindSafe(|| {
            Cdt::try_bulk_load_cdt(vertices, ring_edges.clone(), |_| conflict = true)
        }))
        .ok()?
        .ok()?;
        if conflict || cdt.num_vertices() != points.len() {
            return None;
        }
        let order_kept = cdt.vertices().enumerate().all(|(i, v)| {
            v.fix().index() == i && v.position() == spade::Point2::new(points[i].x, points[i].y)
        });
        if !order_kept {
            return None;
        }
        let mut triangulation = Self {
            cdt,
            points,
            triangles: Vec::new(),
            across: Vec::new(),
            free: Vec::new(),
            around_start: Vec::new(),
            around: Vec::new(),
            boundary_start: Vec::new(),
            boundary: Vec::new(),
        };
        let obstacle = triangulation.obstacle_faces(&ring_edges)?;
        triangulation.fill_arrays(&obstacle);
        Some(triangulation)
    }

    /// Marks the faces inside obstacles: the face left of every directed ring edge (the interior
    /// side), flooded across non-constraint edges. `None` when a ring edge is missing from the
    /// triangulation or both sides of one edge claim to be interior.
    fn obstacle_faces(&self, ring_edges: &[[usize; 2]]) -> Option<Vec<bool>> {
        let cdt = &self.cdt;
        let mut claimed = vec![false; cdt.num_directed_edges()];
        let mut obstacle = vec![false; cdt.num_all_faces()];
        let mut pending = Vec::new();
        for &[from, to] in ring_edges {
            for edge in self.constraint_chain(from, to)? {
                let reverse = edge.rev();
                if claimed[reverse.index()] {
                    return None;
                }
                claimed[edge.index()] = true;
                if let Some(face) = cdt.directed_edge(edge).face().as_inner() {
                    if !obstacle[face.fix().index()] {
                        obstacle[face.fix().index()] = true;
                        pending.push(face.fix());
                    }
                }
            }
        }
        while let Some(face) = pending.pop() {
            for edge in cdt.face(face).adjacent_edges() {
                if edge.is_constraint_edge() {
                    continue;
                }
                if let Some(next) = edge.rev().face().as_inner() {
                    if !obstacle[next.fix().index()] {
                        obstacle[next.fix().index()] = true;
                        pending.push(next.fix());
                    }
                }
            }
        }
        Some(obstacle)
    }

    /// The constraint edges that make up the ring edge from vertex `from` to vertex `to` (spade
    /// splits a constraint at every vertex lying exactly on it), directed from `from` to `to`.
    fn constraint_chain(&self, from: usize, to: usize) -> Option<Vec<FixedDirectedEdgeHandle>> {
        let end = self.points[to];
        let mut chain = Vec::new();
        let mut current = from;
        while current != to {
            if chain.len() > self.points.len() {
                return None;
            }
            let step = self
                .cdt
                .vertex(FixedVertexHandle::from_index(current))
                .out_edges()
                .find(|edge| {
                    let next = edge.to().fix().index();
                    edge.is_constraint_edge()
                        && (next == to || on_open_segment(self.points[current], end, self.points[next]))
                })?;
            chain.push(step.fix());
            current = step.to().fix().index();
        }
        Some(chain)
    }

    fn fill_arrays(&mut self, obstacle: &[bool]) {
        let cdt = &self.cdt;
        let face_count = cdt.num_all_faces();
        self.triangles = vec![[NONE; 3]; face_count];
        self.across = vec![[NONE; 3]; face_count];
        self.free = vec![false; face_count];
        for face in cdt.inner_faces() {
            let index = face.fix().index();
            self.triangles[index] = face.vertices().map(|v| v.fix().index() as u32);
            self.free[index] = !obstacle[index];
        }
        for face in cdt.inner_faces() {
            let index = face.fix().index();
            if !self.free[index] {
                continue;
            }
            for (i, edge) in face.adjacent_edges().into_iter().enumerate() {
                if edge.is_constraint_edge() {
                    continue;
                }
                let Some(next) = edge.rev().face().as_inner() else {
                    continue;
                };
                let next_index = next.fix().index();
                if !self.free[next_index] {
                    continue;
                }
                let shared_start = edge.to().fix().index() as u32;
                if let Some(j) = self.triangles[next_index].iter().position(|&v| v == shared_start) {
                    self.across[index][i] = (next_index as u32) << 2 | j as u32;
                }
            }
        }
        let mut around = Vec::new();
        for (face, triangle) in self.triangles.iter().enumerate() {
            if self.free[face] {
                around.extend(triangle.iter().map(|&v| (v, face as u32)));
            }
        }
        (self.around_start, self.around) = compressed_rows(self.points.len(), around);
        let boundary = cdt
            .undirected_edges()
            .filter(|edge| edge.is_constraint_edge())
            .flat_map(|edge| {
                let [a, b] = edge.vertices().map(|v| v.fix().index() as u32);
                [(a, b), (b, a)]
            })
            .collect();
        (self.boundary_start, self.boundary) = compressed_rows(self.points.len(), boundary);
    }

    pub(super) fn points(&self) -> &[Point] {
        &self.points
    }

    pub(super) fn triangle(&self, face: u32) -> [u32; 3] {
        self.triangles[face as usize]
    }

    /// The free face across edge `edge` of `face` and the index of the shared edge there.
    pub(super) fn across(&self, face: u32, edge: usize) -> Option<(u32, usize)> {
        let code = self.across[face as usize][edge];
        (code != NONE).then_some((code >> 2, (code & 3) as usize))
    }

    /// Free faces incident to `vertex`.
    pub(super) fn faces_around(&self, vertex: u32) -> &[u32] {
        let v = vertex as usize;
        &self.around[self.around_start[v] as usize..self.around_start[v + 1] as usize]
    }

    /// Convex obstacle wedges seen from the free space at every vertex, including those formed by
    /// the edges of two different rings (two holes touching at a point leave a pinch whose
    /// obstacle sector is convex although each ring's own corner there is reflex). Each maximal
    /// counter-clockwise run of obstacle faces around a vertex, with free faces on both sides and
    /// an angle below 180°, gives (vertex, [previous, next]): `next` ends the run's first edge and
    /// `previous` its last, as for a ring corner with the obstacle on the left.
    pub(super) fn convex_obstacle_wedges(&self) -> Vec<(Point, [Point; 2])> {
        const OUTER: u8 = 0;
        const FREE: u8 = 1;
        const OBSTACLE: u8 = 2;
        let mut wedges = Vec::new();
        let mut around = Vec::new();
        for vertex in self.cdt.vertices() {
            around.clear();
            around.extend(vertex.out_edges().map(|edge| {
                let state = match edge.face().as_inner() {
                    None => OUTER,
                    Some(face) if self.free[face.fix().index()] => FREE,
                    Some(_) => OBSTACLE,
                };
                (edge.to().fix().index(), state)
            }));
            let Some(first_free) = around.iter().position(|&(_, state)| state == FREE) else {
                continue;
            };
            around.rotate_left(first_free);
            let apex = self.points[vertex.fix().index()];
            let mut i = 0;
            while i < around.len() {
                if around[i].1 != OBSTACLE {
                    i += 1;
                    continue;
                }
                let run_start = i;
                while i < around.len() && around[i].1 == OBSTACLE {
                    i += 1;
                }
                let after = around.get(i).map_or(FREE, |&(_, state)| state);
                if around[run_start - 1].1 == FREE && after == FREE {
                    let next = self.points[around[run_start].0];
                    let previous = self.points[around[i % around.len()].0];
                    if orient_sign(apex, next, previous) > 0 {
                        wedges.push((apex, [previous, next]));
                    }
                }
            }
        }
        wedges
    }

    /// Vertices joined to `vertex` by an obstacle boundary edge.
    pub(super) fn boundary_neighbours(&self, vertex: u32) -> &[u32] {
        let v = vertex as usize;
        &self.boundary[self.boundary_start[v] as usize..self.boundary_start[v + 1] as usize]
    }

    /// Vertex index at exactly `point`, if any.
    pub(super) fn vertex_at(&self, point: Point) -> Option<u32> {
        self.points
            .binary_search_by(|probe| lexicographic(probe, &point))
            .ok()
            .map(|i| i as u32)
    }

    /// Locates `point` (which must have finite coordinates). A point inside an obstacle or outside
    /// the triangulated region has no faces.
    pub(super) fn locate(&self, point: Point) -> Location {
        if !(coordinate_is_supported(point.x) && coordinate_is_supported(point.y)) {
            return Location::default();
        }
        let free_inner = |face: Option<FixedFaceHandle<InnerTag>>| {
            face.map(|f| f.index() as u32).filter(|&f| self.free[f as usize])
        };
        match self.cdt.locate(spade::Point2::new(point.x, point.y)) {
            PositionInTriangulation::OnVertex(vertex) => {
                let vertex = vertex.index() as u32;
                Location {
                    vertex: Some(vertex),
                    faces: self.faces_around(vertex).to_vec(),
                    on_boundary: !self.boundary_neighbours(vertex).is_empty(),
                    ..Location::default()
                }
            }
            PositionInTriangulation::OnEdge(edge) => {
                let edge = self.cdt.directed_edge(edge);
                let faces = [edge.face(), edge.rev().face()]
                    .into_iter()
                    .filter_map(|face| free_inner(face.as_inner().map(|f| f.fix())))
                    .collect();
                Location {
                    edge: Some([edge.from(), edge.to()].map(|v| v.fix().index() as u32)),
                    faces,
                    on_boundary: edge.is_constraint_edge(),
                    ..Location::default()
                }
            }
            PositionInTriangulation::OnFace(face) => Location {
                faces: free_inner(Some(face)).into_iter().collect(),
                ..Location::default()
            },
            PositionInTriangulation::OutsideOfConvexHull(_) | PositionInTriangulation::NoTriangulation => {
                Location::default()
            }
        }
    }

    #[cfg(test)]
    pub(super) fn face_count(&self) -> usize {
        self.triangles.len()
    }

    #[cfg(test)]
    pub(super) fn is_free(&self, face: u32) -> bool {
        self.free[face as usize]
    }
}

/// Compressed rows of (row, value) pairs: `values[start[r]..start[r + 1]]` belong to row `r`.
fn compressed_rows(rows: usize, pairs: Vec<(u32, u32)>) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; rows + 1];
    for &(row, _) in &pairs {
        start[row as usize + 1] += 1;
    }
    for row in 0..rows {
        start[row + 1] += start[row];
    }
    let mut fill = start.clone();
    let mut values = vec![0; pairs.len()];
    for (row, value) in pairs {
        values[fill[row as usize] as usize] = value;
        fill[row as usize] += 1;
    }
    (start, values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::Ring;
    use crate::scenario::Bounds;

    fn space(rings: Vec<Ring>) -> ConfigurationSpace {
        let bounds = Bounds {
            min: p(0.0, 0.0),
            max: p(10.0, 10.0),
        };
        ConfigurationSpace::from_rings(bounds, 0.0, rings)
    }

    fn free_area(triangulation: &FreeSpaceTriangulation) -> f64 {
        (0..triangulation.face_count() as u32)
            .filter(|&f| triangulation.is_free(f))
            .map(|f| {
                let [a, b, c] = triangulation
                    .triangle(f)
                    .map(|v| triangulation.points()[v as usize]);
                ((b - a).perp(&(c - a)) / 2.0).abs()
            })
            .sum()
    }

    #[test]
    fn faces_inside_obstacles_are_not_free() {
        let cspace = space(vec![
            Ring::rectangle(2.0, 2.0, 4.0, 4.0),
            Ring::rectangle(6.0, 1.0, 7.0, 9.0),
        ]);
        let triangulation = FreeSpaceTriangulation::build(&cspace).unwrap();
        assert!((free_area(&triangulation) - (100.0 - 4.0 - 8.0)).abs() < 1e-9);
        assert!(triangulation.locate(p(3.0, 3.0)).faces.is_empty());
        let outside = triangulation.locate(p(5.0, 5.0));
        assert!(outside.vertex.is_none() && outside.edge.is_none() && outside.faces.len() == 1);
    }

    #[test]
    fn holes_are_free_and_the_material_around_them_is_not() {
        let outer = Ring::outer(vec![p(1.0, 1.0), p(9.0, 1.0), p(9.0, 9.0), p(1.0, 9.0)]);
        let hole = Ring::hole(vec![p(3.0, 3.0), p(7.0, 3.0), p(7.0, 7.0), p(3.0, 7.0)]);
        let triangulation = FreeSpaceTriangulation::build(&space(vec![outer, hole])).unwrap();
        assert!((free_area(&triangulation) - (100.0 - 64.0 + 16.0)).abs() < 1e-9);
        assert!(!triangulation.locate(p(5.0, 5.0)).faces.is_empty());
        assert!(triangulation.locate(p(2.0, 5.0)).faces.is_empty());
    }

    #[test]
    fn a_vertex_on_another_rings_edge_splits_that_constraint() {
        // The triangle's corner (4, 3) lies on the rectangle's top edge.
        let triangle = Ring::outer(vec![p(4.0, 3.0), p(5.0, 4.0), p(3.0, 4.0)]);
        let cspace = space(vec![Ring::rectangle(2.0, 1.0, 6.0, 3.0), triangle]);
        let triangulation = FreeSpaceTriangulation::build(&cspace).unwrap();
        assert!((free_area(&triangulation) - (100.0 - 8.0 - 1.0)).abs() < 1e-9);
        let on_vertex = triangulation.locate(p(4.0, 3.0));
        assert!(on_vertex.vertex.is_some() && !on_vertex.faces.is_empty());
        let on_edge = triangulation.locate(p(3.0, 3.0));
        assert_eq!((on_edge.vertex, on_edge.faces.len()), (None, 1));
    }

    #[test]
    fn crossing_rings_are_rejected() {
        let cspace = space(vec![
            Ring::rectangle(2.0, 2.0, 5.0, 5.0),
            Ring::rectangle(4.0, 4.0, 7.0, 7.0),
        ]);
        assert!(FreeSpaceTriangulation::build(&cspace).is_none());
        let huge = space(vec![Ring::rectangle(2.0, 2.0, 1e300, 5.0)]);
        assert!(FreeSpaceTriangulation::build(&huge).is_none());
    }
}
