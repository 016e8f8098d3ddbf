//! Triangular expansion (Bungiu, Hemmer, Hershberger, Huang, Kröller, "Efficient computation of
//! visibility polygons", 2014): the vertices of the triangulation seen from a point, found by
//! pushing a view cone from face to face through non-constraint edges.
//!
//! A cone is bounded by the rays from the apex through two triangulation vertices, so every test
//! is one exact orientation of input points. Cone boundaries are open: a vertex exactly on a
//! boundary ray lies behind the vertex that created the ray. When that nearer vertex is a
//! *stop* (a graph corner, or a vertex outside the bounds) the farther one is not reported — the
//! path through the nearer corner has the same length. Otherwise the single ray is followed
//! beyond it (straight obstacle corners, bounds corners, points where obstacles touch). The work
//! is proportional to the number of triangles the visible region crosses. Sliding along an
//! obstacle boundary edge counts as visible, as in [`ConfigurationSpace::segment_is_free`].
//!
//! [`ConfigurationSpace::segment_is_free`]: crate::geometry::ConfigurationSpace::segment_is_free

use super::triangulation::{FreeSpaceTriangulation, Location};
use crate::geometry::predicates::{orient_sign, strictly_between_collinear};
use crate::geometry::Point;

/// A view cone about to enter `face` through its edge `edge`; `right` and `left` are the vertices
/// through which the cone's boundary rays pass, as seen from the apex.
#[derive(Debug, Clone, Copy)]
struct Cone {
    face: u32,
    edge: usize,
    right: u32,
    left: u32,
}

/// A point whose visibility from the apex is wanted, and where it lies.
#[derive(Debug, Clone, Copy)]
pub(super) struct Target<'t> {
    pub point: Point,
    pub location: &'t Location,
}

impl Target<'_> {
    fn in_face(&self, face: u32) -> bool {
        self.location.faces.contains(&face)
    }
}

/// What the expansion learned about the target.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct TargetSight {
    /// The target is certainly visible from the apex.
    pub visible: bool,
    /// A line of sight through a vertex reached one of the target's faces: decide with an exact
    /// segment test instead.
    pub undecided: bool,
}

/// Reusable state of repeated expansions over one triangulation.
#[derive(Debug, Clone)]
pub(super) struct Expansion<'a> {
    triangulation: &'a FreeSpaceTriangulation,
    /// Per triangulation vertex: lines of sight end there.
    stops: &'a [bool],
    /// `reached[v] == round` when vertex `v` has been reported in the current expansion.
    reached: Vec<u32>,
    round: u32,
    stack: Vec<Cone>,
    /// For the current apex: (apex, next, previous) of its obstacle wedge when only lines tangent
    /// there are wanted.
    tangent_only: Option<[Point; 3]>,
}

/// One expansion's apex, target and reporting callback.
struct Run<'r, 't, F> {
    apex: Point,
    target: Option<Target<'t>>,
    sight: TargetSight,
    visit: &'r mut F,
}

impl<'a> Expansion<'a> {
    pub(super) fn new(triangulation: &'a FreeSpaceTriangulation, stops: &'a [bool]) -> Self {
        Self {
            triangulation,
            stops,
            reached: vec![0; triangulation.points().len()],
            round: 0,
            stack: Vec::new(),
            tangent_only: None,
        }
    }

    /// Calls `visit(vertex)` once for every triangulation vertex visible from `apex` (located at
    /// `location`) whose line of sight passes no stop vertex, except the apex's own vertex.
    /// Whether `target` is visible is reported back. With `tangent_wedge` = (previous, next)
    /// ring neighbours of the apex, cones that hold no line tangent to that wedge are not expanded
    /// (vertices seen only within them may then go unreported).
    pub(super) fn run<F: FnMut(u32)>(
        &mut self,
        apex: Point,
        location: &Location,
        target: Option<Target<'_>>,
        tangent_wedge: Option<[Point; 2]>,
        visit: &mut F,
    ) -> TargetSight {
        self.tangent_only = tangent_wedge.map(|[previous, next]| [apex, next, previous]);
        self.round = self.round.wrapping_add(1);
        if self.round == 0 {
            self.reached.fill(0);
            self.round = 1;
        }
        let mut run = Run {
            apex,
            target,
            sight: TargetSight::default(),
            visit,
        };
        let triangulation = self.triangulation;
        if let Some(vertex) = location.vertex {
            self.reached[vertex as usize] = self.round;
            for &neighbour in triangulation.boundary_neighbours(vertex) {
                self.reach(&mut run, neighbour);
            }
        }
        for vertex in location.edge.into_iter().flatten() {
            self.reach(&mut run, vertex);
        }
        let points = triangulation.points();
        for &face in &location.faces {
            let triangle = triangulation.triangle(face);
            if target.is_some_and(|target| target.in_face(face)) {
                run.sight.visible = true;
            }
            for edge in 0..3 {
                let (right, left) = (triangle[edge], triangle[(edge + 1) % 3]);
                if orient_sign(points[right as usize], points[left as usize], apex) != 0 {
                    self.push_across(face, edge, right, left);
                }
            }
            for vertex in triangle {
                self.reach(&mut run, vertex);
            }
        }
        while let Some(cone) = self.stack.pop() {
            self.step(&mut run, cone);
        }
        run.sight
    }

    fn push_across(&mut self, face: u32, edge: usize, right: u32, left: u32) {
        if let Some([apex, next, previous]) = self.tangent_only {
            // Both boundary rays in the closed reflection −W of the wedge W: every line through
            // the apex and a direction strictly inside the cone crosses W, so none is tangent.
            let points = self.triangulation.points();
            let reflected = |vertex: u32| {
                let toward = points[vertex as usize];
                orient_sign(apex, next, toward) <= 0 && orient_sign(apex, previous, toward) >= 0
            };
            if reflected(right) && reflected(left) {
                return;
            }
        }
        if let Some((face, edge)) = self.triangulation.across(face, edge) {
            self.stack.push(Cone {
                face,
                edge,
                right,
                left,
            });
        }
    }

    /// Processes a cone entering its face: the face's third vertex either lies outside the cone
    /// (the cone leaves through one edge) or splits it in two.
    fn step<F: FnMut(u32)>(&mut self, run: &mut Run<'_, '_, F>, cone: Cone) {
        let points = self.triangulation.points();
        let apex = run.apex;
        let right = points[cone.right as usize];
        let left = points[cone.left as usize];
        if let Some(target) = run.target {
            if target.in_face(cone.face) {
                let right_side = orient_sign(apex, right, target.point);
                let left_side = orient_sign(apex, left, target.point);
                if right_side > 0 && left_side < 0 {
                    run.sight.visible = true;
                } else if right_side >= 0 && left_side <= 0 {
                    run.sight.undecided = true;
                }
            }
        }
        let triangle = self.triangulation.triangle(cone.face);
        let third = triangle[(cone.edge + 2) % 3];
        let right_edge = (cone.edge + 1) % 3;
        let left_edge = (cone.edge + 2) % 3;
        if orient_sign(apex, right, points[third as usize]) <= 0 {
            self.push_across(cone.face, left_edge, cone.right, cone.left);
        } else if orient_sign(apex, left, points[third as usize]) >= 0 {
            self.push_across(cone.face, right_edge, cone.right, cone.left);
        } else {
            self.reach(run, third);
            self.push_across(cone.face, right_edge, cone.right, third);
            self.push_across(cone.face, left_edge, third, cone.left);
        }
    }

    /// Reports a vertex seen from the apex and, unless it stops lines of sight, follows the ray
    /// beyond it.
    fn reach<F: FnMut(u32)>(&mut self, run: &mut Run<'_, '_, F>, vertex: u32) {
        if self.reached[vertex as usize] == self.round {
            return;
        }
        self.reached[vertex as usize] = self.round;
        self.note_target_vertex(run, vertex);
        (run.visit)(vertex);
        if !self.stops[vertex as usize] {
            self.follow_ray(run, vertex);
        }
    }

    /// Follows the ray from the apex through `through` beyond that vertex, reporting the vertices
    /// it meets until it is blocked or meets a stop vertex.
    fn follow_ray<F: FnMut(u32)>(&mut self, run: &mut Run<'_, '_, F>, through: u32) {
        let triangulation = self.triangulation;
        let points = triangulation.points();
        let apex = run.apex;
        let along = points[through as usize];
        let side = |vertex: u32| orient_sign(apex, along, points[vertex as usize]);
        let mut at = through;
        'vertices: loop {
            let here = points[at as usize];
            let ahead = |vertex: u32| {
                side(vertex) == 0 && strictly_between_collinear(apex, points[vertex as usize], here)
            };
            for &vertex in triangulation.boundary_neighbours(at) {
                if ahead(vertex) {
                    if !self.arrive(run, vertex) {
                        return;
                    }
                    at = vertex;
                    continue 'vertices;
                }
            }
            let mut leave = None;
            for &face in triangulation.faces_around(at) {
                let triangle = triangulation.triangle(face);
                let Some(i) = triangle.iter().position(|&v| v == at) else {
                    continue;
                };
                let (next, previous) = (triangle[(i + 1) % 3], triangle[(i + 2) % 3]);
                if side(next) < 0 && side(previous) > 0 {
                    leave = Some((face, (i + 1) % 3));
                    break;
                }
                for vertex in [next, previous] {
                    if ahead(vertex) {
                        if !self.arrive(run, vertex) {
                            return;
                        }
                        at = vertex;
                        continue 'vertices;
                    }
                }
            }
            let Some((mut face, mut edge)) = leave else {
                return;
            };
            self.note_target_on_ray(run, face);
            loop {
                let Some((next_face, entry)) = triangulation.across(face, edge) else {
                    return;
                };
                self.note_target_on_ray(run, next_face);
                let third = triangulation.triangle(next_face)[(entry + 2) % 3];
                match side(third) {
                    0 => {
                        if !self.arrive(run, third) {
                            return;
                        }
                        at = third;
                        continue 'vertices;
                    }
                    s if s > 0 => edge = (entry + 1) % 3,
                    _ => edge = (entry + 2) % 3,
                }
                face = next_face;
            }
        }
    }

    /// A followed ray meets `vertex`: reports it and says whether the ray goes on.
    fn arrive<F: FnMut(u32)>(&mut self, run: &mut Run<'_, '_, F>, vertex: u32) -> bool {
        if self.reached[vertex as usize] == self.round {
            return false;
        }
        self.reached[vertex as usize] = self.round;
        self.note_target_vertex(run, vertex);
        (run.visit)(vertex);
        !self.stops[vertex as usize]
    }

    fn note_target_vertex<F>(&self, run: &mut Run<'_, '_, F>, vertex: u32) {
        if run
            .target
            .is_some_and(|target| target.location.vertex == Some(vertex))
        {
            run.sight.visible = true;
        }
    }

    fn note_target_on_ray<F>(&self, run: &mut Run<'_, '_, F>, face: u32) {
        if run.target.is_some_and(|target| target.in_face(face)) {
            run.sight.undecided = true;
        }
    }
}
