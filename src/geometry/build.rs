//! Construction of the configuration space: obstacles grown conservatively ([`super::inflate`]),
//! merged ([`super::union`]) and clipped near the bounds, the bounds shrunk by the inflation.

use std::ops::RangeInclusive;

use super::cspace::ConfigurationSpace;
use super::inflate::inflation_pieces;
use super::polygon::Aabb;
use super::union::{union_of_pieces_until, UnionGrid};
use super::Point;
use crate::budget::MemoryBudget;
use crate::deadline::{Deadline, NO_DEADLINE};
use crate::error::{GeometryError, PlanError};

/// Accepted numbers of segments per full circle for round joins.
pub const ARC_SEGMENTS: RangeInclusive<u32> = 4..=1024;

/// Obstacle vertices inflated between two deadline checks of
/// [`ConfigurationSpace::build_within`].
pub const VERTICES_PER_DEADLINE_CHECK: usize = 4096;

/// Largest coordinate magnitude [`ConfigurationSpace::build`] accepts, metres. Validation limits
/// scenarios to ±1e6 m; this wider limit only keeps `build` total on unvalidated input.
pub const MAX_BUILD_COORDINATE: f64 = 1e12;

/// A map a configuration space is built from: the rectangle the robots must stay inside and the
/// obstacles, simple polygons in either orientation (metres). The scenario's workspace is one;
/// geometry needs no more of it.
pub trait ObstacleMap {
    /// The rectangle the robots must stay inside.
    fn bounds(&self) -> Aabb;
    /// How many obstacles there are.
    fn obstacle_count(&self) -> usize;
    /// The vertices of obstacle `index` (errors name obstacles by this index).
    fn obstacle(&self, index: usize) -> &[Point];
}

/// A shared map is the map (documents hold their workspace shared).
impl<M: ObstacleMap + ?Sized> ObstacleMap for std::sync::Arc<M> {
    fn bounds(&self) -> Aabb {
        (**self).bounds()
    }
    fn obstacle_count(&self) -> usize {
        (**self).obstacle_count()
    }
    fn obstacle(&self, index: usize) -> &[Point] {
        (**self).obstacle(index)
    }
}

/// Each obstacle's vertices, in order.
fn polygons<M: ObstacleMap + ?Sized>(map: &M) -> impl Iterator<Item = &[Point]> {
    (0..map.obstacle_count()).map(|index| map.obstacle(index))
}

impl ConfigurationSpace {
    /// The configuration space of a disc of radius `inflation` (metres) in `workspace`: every
    /// obstacle grown conservatively by `inflation` (round joins as `arc_segments` circumscribed
    /// segments per full circle), the grown obstacles merged, the bounds shrunk by `inflation`.
    ///
    /// Conservative: every point on a ring is at least `inflation` from every original obstacle,
    /// and at most `inflation / cos(π / arc_segments)` plus a margin from the nearest one. The margin
    /// (about 3e-10 of the largest coordinate of the union's window, see [`UnionGrid::margin`])
    /// absorbs the union's snapping to its integer grid; it is not added for `inflation` 0, which
    /// gives the plain union of the obstacles.
    ///
    /// Geometry is clipped to the shrunk bounds grown by the larger side of the workspace: what
    /// lies farther outside is dropped, so [`Self::clearance`] is exact only up to that distance.
    /// When the bounds shrink to nothing (huge inflation) there are no rings and no free point.
    ///
    /// Errors: a negative or non-finite `inflation`, `arc_segments` outside [`ARC_SEGMENTS`], or a
    /// coordinate that is not finite or beyond [`MAX_BUILD_COORDINATE`].
    pub fn build(
        workspace: &(impl ObstacleMap + ?Sized),
        inflation: f64,
        arc_segments: u32,
    ) -> Result<Self, PlanError> {
        Self::build_within(
            workspace,
            inflation,
            arc_segments,
            &NO_DEADLINE,
            MemoryBudget::UNLIMITED,
        )
    }

    /// [`build`](Self::build) that stops with [`PlanError::DeadlineExceeded`] once `deadline`
    /// expires (checked every [`VERTICES_PER_DEADLINE_CHECK`] obstacle vertices while inflating and
    /// between the union's engine calls) and with [`PlanError::LimitExceeded`] when the inflation
    /// pieces or the partial unions would not fit in `budget`.
    pub fn build_within(
        workspace: &(impl ObstacleMap + ?Sized),
        inflation: f64,
        arc_segments: u32,
        deadline: &Deadline,
        budget: MemoryBudget,
    ) -> Result<Self, PlanError> {
        if !(inflation.is_finite() && inflation >= 0.0) {
            return Err(GeometryError::Inflation { inflation }.into());
        }
        if !ARC_SEGMENTS.contains(&arc_segments) {
            return Err(GeometryError::ArcSegments {
                arc_segments,
                range: ARC_SEGMENTS,
            }
            .into());
        }
        check_build_coordinates(workspace)?;
        let original = workspace.bounds();
        let shift = nalgebra::Vector2::new(inflation, inflation);
        let bounds = Aabb {
            min: original.min + shift,
            max: original.max - shift,
        };
        if !(bounds.min.x <= bounds.max.x && bounds.min.y <= bounds.max.y) {
            return Ok(Self::from_rings(bounds, inflation, Vec::new()));
        }
        let size = (original.max.x - original.min.x).max(original.max.y - original.min.y);
        let pad = if size > 0.0 {
            size
        } else {
            (Aabb::of_points([&original.min, &original.max])
                .max_abs_coordinate()
                .max(inflation)
                * 1e-6)
                .max(f64::MIN_POSITIVE)
        };
        let window = Aabb {
            min: bounds.min,
            max: bounds.max,
        }
        .expanded(pad);
        let grid = UnionGrid::covering(window.max_abs_coordinate());
        let grown = if inflation > 0.0 {
            inflation + grid.margin()
        } else {
            0.0
        };
        let reach = window.expanded(2.0 * grown);
        let mut pieces = Vec::new();
        let mut piece_points = 0;
        let mut unchecked_vertices = 0;
        for vertices in polygons(workspace) {
            unchecked_vertices += vertices.len();
            if unchecked_vertices >= VERTICES_PER_DEADLINE_CHECK {
                unchecked_vertices = 0;
                if deadline.is_expired() {
                    return Err(PlanError::DeadlineExceeded);
                }
            }
            if Aabb::of_points(vertices).intersects(&reach) {
                let before = pieces.len();
                inflation_pieces(vertices, grown, arc_segments, &mut pieces);
                piece_points += pieces[before..].iter().map(Vec::len).sum::<usize>();
                budget.check(piece_points, "inflating the obstacles")?;
            }
        }
        let room = budget.units().saturating_sub(piece_points);
        let rings = union_of_pieces_until(&pieces, &window, grid, deadline, room)?;
        Ok(Self::from_rings(bounds, inflation, rings))
    }
}

/// Rejects workspaces `build` cannot handle: non-finite coordinates or coordinates beyond
/// [`MAX_BUILD_COORDINATE`].
fn check_build_coordinates(workspace: &(impl ObstacleMap + ?Sized)) -> Result<(), PlanError> {
    let usable = |p: &Point| p.x.abs() <= MAX_BUILD_COORDINATE && p.y.abs() <= MAX_BUILD_COORDINATE;
    let bounds = workspace.bounds();
    if !usable(&bounds.min) || !usable(&bounds.max) {
        return Err(GeometryError::BoundsOutOfRange {
            limit: MAX_BUILD_COORDINATE,
        }
        .into());
    }
    for (index, vertices) in polygons(workspace).enumerate() {
        if let Some(vertex) = vertices.iter().position(|v| !usable(v)) {
            return Err(GeometryError::VertexOutOfRange {
                obstacle: index,
                vertex,
                limit: MAX_BUILD_COORDINATE,
            }
            .into());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;
    use crate::geometry::cspace::point_segment_distance;
    use crate::geometry::p;
    use crate::geometry::ring::twice_signed_area;
    use crate::scenario::{Bounds, Obstacle, Workspace};

    fn polygon(vertices: &[(f64, f64)]) -> Vec<Point> {
        vertices.iter().map(|&(x, y)| p(x, y)).collect()
    }

    fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point> {
        polygon(&[(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    }

    fn workspace_with(size: f64, obstacles: Vec<Vec<Point>>) -> Workspace {
        Workspace {
            bounds: Bounds {
                min: p(0.0, 0.0),
                max: p(size, size),
            },
            obstacles: obstacles
                .into_iter()
                .enumerate()
                .map(|(i, vertices)| Obstacle {
                    id: format!("O{i}"),
                    vertices,
                })
                .collect(),
        }
    }

    fn build(obstacles: Vec<Vec<Point>>, inflation: f64) -> ConfigurationSpace {
        ConfigurationSpace::build(&workspace_with(10.0, obstacles), inflation, 32).unwrap()
    }

    fn area(cspace: &ConfigurationSpace) -> f64 {
        cspace
            .rings()
            .iter()
            .map(|ring| twice_signed_area(ring.points()) / 2.0)
            .sum()
    }

    fn distance_to_obstacles(v: Point, obstacles: &[Vec<Point>]) -> f64 {
        obstacles
            .iter()
            .flat_map(|o| (0..o.len()).map(move |i| point_segment_distance(v, o[i], o[(i + 1) % o.len()])))
            .fold(f64::INFINITY, f64::min)
    }

    /// Points every ~`spacing` metres along every ring edge that lies inside the bounds.
    fn boundary_samples(cspace: &ConfigurationSpace, spacing: f64) -> Vec<Point> {
        let mut samples = Vec::new();
        for ring in cspace.rings() {
            for (a, b) in ring.edges() {
                let steps = ((b - a).norm() / spacing).ceil().max(1.0) as usize;
                for k in 0..=steps {
                    let v = a + (b - a) * (k as f64 / steps as f64);
                    if cspace.in_bounds(v) {
                        samples.push(v);
                    }
                }
            }
        }
        samples
    }

    #[test]
    fn collinear_obstacle_edges_are_merged_and_block_exactly() {
        let with_midpoints = polygon(&[
            (2.0, 2.0),
            (4.0, 2.0),
            (6.0, 2.0),
            (6.0, 6.0),
            (4.0, 6.0),
            (2.0, 6.0),
        ]);
        let cspace = build(vec![with_midpoints], 0.0);
        assert_eq!(cspace.rings().len(), 1);
        assert_eq!(cspace.rings()[0].len(), 4);
        assert!(
            cspace.segment_is_free(p(1.0, 2.0), p(9.0, 2.0)),
            "along the collinear edge"
        );
        assert!(
            !cspace.segment_is_free(p(4.0, 1.0), p(4.0, 3.0)),
            "through the collinear vertex"
        );
        assert!(
            cspace.segment_is_free(p(4.0, 1.0), p(4.0, 2.0)),
            "up to the collinear vertex"
        );
    }

    #[test]
    fn touching_obstacles_merge_and_nothing_passes_between_them() {
        let side_by_side = vec![rectangle(3.0, 3.0, 5.0, 6.0), rectangle(5.0, 3.0, 7.0, 6.0)];
        let cspace = build(side_by_side.clone(), 0.0);
        assert_eq!(cspace.rings().len(), 1);
        assert_eq!(cspace.rings()[0].len(), 4);
        assert!(
            !cspace.segment_is_free(p(5.0, 1.0), p(5.0, 8.0)),
            "along the shared edge"
        );
        assert!(!cspace.point_is_free(p(5.0, 4.0)));
        let inflated = build(side_by_side, 0.3);
        assert_eq!(inflated.rings().len(), 1);

        // Touching at one corner: zero width, so only a point robot may pass through the contact
        // point itself; any inflation closes it.
        let corner_to_corner = vec![rectangle(3.0, 3.0, 5.0, 5.0), rectangle(5.0, 5.0, 7.0, 7.0)];
        let point_robot = build(corner_to_corner.clone(), 0.0);
        assert!(point_robot.segment_is_free(p(4.0, 6.0), p(6.0, 4.0)));
        assert!(!point_robot.segment_is_free(p(4.0, 4.0), p(6.0, 6.0)));
        let disc_robot = build(corner_to_corner, 0.1);
        assert_eq!(disc_robot.rings().len(), 1);
        assert!(!disc_robot.segment_is_free(p(4.0, 6.0), p(6.0, 4.0)));
    }

    #[test]
    fn overlapping_obstacles_block_as_their_union() {
        let cspace = build(
            vec![rectangle(2.0, 2.0, 5.0, 5.0), rectangle(4.0, 4.0, 7.0, 7.0)],
            0.0,
        );
        assert_eq!(cspace.rings().len(), 1);
        assert!((area(&cspace) - 17.0).abs() < 1e-12);
        assert!(!cspace.point_is_free(p(4.5, 4.5)));
        assert!(cspace.point_is_free(p(6.0, 3.0)));
        assert!(!cspace.segment_is_free(p(6.0, 3.0), p(3.0, 6.0)));
        assert!(
            cspace.segment_is_free(p(5.0, 1.0), p(5.0, 4.0)),
            "up to the reflex corner"
        );
        assert!(
            cspace.segment_is_free(p(5.0, 4.0), p(7.0, 4.0)),
            "along the edge from the reflex corner"
        );
    }

    #[test]
    fn segments_through_vertices_and_along_edges() {
        let diamond = polygon(&[(5.0, 3.0), (7.0, 5.0), (5.0, 7.0), (3.0, 5.0)]);
        let cspace = build(vec![diamond], 0.0);
        assert!(
            cspace.segment_is_free(p(1.0, 3.0), p(9.0, 3.0)),
            "grazes the bottom vertex"
        );
        assert!(
            !cspace.segment_is_free(p(5.0, 1.0), p(5.0, 9.0)),
            "enters at one vertex, leaves at another"
        );
        assert!(
            cspace.segment_is_free(p(5.0, 1.0), p(5.0, 3.0)),
            "ends at a vertex"
        );
        assert!(
            !cspace.segment_is_free(p(5.0, 3.0), p(5.0, 5.0)),
            "from a vertex into the interior"
        );
        assert!(
            cspace.segment_is_free(p(4.0, 2.0), p(8.0, 6.0)),
            "along an edge, beyond both ends"
        );
        assert!(
            cspace.segment_is_free(p(6.0, 4.0), p(6.5, 4.5)),
            "on part of an edge"
        );

        // The same on an inflated obstacle: extending any edge of a convex ring stays outside it.
        let inflated = build(vec![rectangle(4.0, 4.0, 6.0, 6.0)], 0.5);
        let ring = &inflated.rings()[0];
        for (a, b) in ring.edges() {
            let direction = (b - a) * 0.25;
            assert!(inflated.segment_is_free(a - direction, b + direction));
            assert!(!inflated.segment_is_free(a, p(5.0, 5.0)));
        }
    }

    #[test]
    fn four_overlapping_rectangles_leave_a_free_pocket() {
        let frame = vec![
            rectangle(2.0, 2.0, 8.0, 3.0),
            rectangle(7.0, 2.0, 8.0, 8.0),
            rectangle(2.0, 7.0, 8.0, 8.0),
            rectangle(2.0, 2.0, 3.0, 8.0),
        ];
        for inflation in [0.0, 0.5] {
            let cspace = build(frame.clone(), inflation);
            assert_eq!(
                cspace.rings().len(),
                2,
                "outer ring and hole at inflation {inflation}"
            );
            let outer = (6.0 + 2.0 * inflation).powi(2) - (4.0 - PI) * inflation * inflation;
            let pocket = (4.0 - 2.0 * inflation).powi(2);
            assert!(
                (area(&cspace) - (outer - pocket)).abs() < 0.01,
                "{}",
                area(&cspace)
            );
            assert!(cspace.point_is_free(p(5.0, 5.0)));
            assert!(!cspace.point_is_free(p(2.5, 5.0)));
            assert!(cspace.segment_is_free(p(4.0, 4.0), p(6.0, 6.0)));
            assert!(!cspace.segment_is_free(p(5.0, 5.0), p(5.0, 9.5)));
        }
    }

    fn test_obstacles() -> Vec<Vec<Point>> {
        let star: Vec<Point> = (0..14)
            .map(|i| {
                let angle = i as f64 * PI / 7.0;
                let radius = if i % 2 == 0 { 1.5 } else { 0.6 };
                p(7.0 + radius * angle.cos(), 7.0 + radius * angle.sin())
            })
            .collect();
        vec![
            polygon(&[(1.0, 1.0), (3.0, 1.2), (1.8, 2.9)]),
            polygon(&[
                (5.0, 1.0),
                (8.0, 1.0),
                (8.0, 2.0),
                (6.0, 2.0),
                (6.0, 4.0),
                (5.0, 4.0),
            ]),
            star,
            polygon(&[(1.0, 5.0), (3.5, 5.02), (1.0, 5.04)]),
            polygon(&[(1.0, 8.0), (2.0, 8.0), (2.0, 9.0), (1.5, 8.1), (1.0, 9.0)]),
        ]
    }

    #[test]
    fn every_inflated_boundary_point_keeps_the_inflation_distance() {
        let obstacles = test_obstacles();
        for arc_segments in [4, 7, 32] {
            for inflation in [0.05, 0.3, 0.8] {
                let workspace = workspace_with(10.0, obstacles.clone());
                let cspace = ConfigurationSpace::build(&workspace, inflation, arc_segments).unwrap();
                let samples = boundary_samples(&cspace, 0.01);
                assert!(samples.len() > 1000);
                for v in samples {
                    let d = distance_to_obstacles(v, &obstacles);
                    assert!(
                        d >= inflation,
                        "{d} < {inflation} at {v:?} (arc_segments {arc_segments})"
                    );
                }
                for vertex in obstacles.iter().flatten() {
                    assert!(!cspace.point_is_free(*vertex));
                }
            }
        }
    }

    #[test]
    fn over_inflation_is_bounded_by_the_circumscribed_polygon() {
        let obstacles = test_obstacles();
        for arc_segments in [4, 7, 32, 1024] {
            let inflation = 0.3;
            let workspace = workspace_with(10.0, obstacles.clone());
            let cspace = ConfigurationSpace::build(&workspace, inflation, arc_segments).unwrap();
            let limit = inflation / (PI / f64::from(arc_segments)).cos() + 1e-7;
            for v in boundary_samples(&cspace, 0.01) {
                let d = distance_to_obstacles(v, &obstacles);
                assert!(d <= limit, "{d} > {limit} at {v:?} (arc_segments {arc_segments})");
            }
        }
    }

    #[test]
    fn the_snapping_margin_is_tiny_yet_far_above_the_union_grid() {
        let workspace = crate::sample_maps::warehouse_workspace(5, 4);
        let cspace = ConfigurationSpace::build(&workspace, 0.3, 32).unwrap();
        let window_extent = 2.0 * workspace.bounds.max.x.max(workspace.bounds.max.y);
        let grid = UnionGrid::covering(window_extent);
        assert!(grid.margin() >= 1e6 * grid.step());
        assert!(grid.margin() <= 1e-9 * window_extent);
        let nearest = boundary_samples(&cspace, 0.05)
            .into_iter()
            .map(|v| {
                let obstacles: Vec<Vec<Point>> =
                    workspace.obstacles.iter().map(|o| o.vertices.clone()).collect();
                distance_to_obstacles(v, &obstacles)
            })
            .fold(f64::INFINITY, f64::min);
        assert!((0.3..=0.3 + 1e-6).contains(&nearest), "{nearest}");
    }

    #[test]
    fn bounds_shrink_and_vanish_for_huge_radii() {
        let cspace = build(vec![rectangle(4.0, 4.0, 6.0, 6.0)], 1.0);
        assert_eq!(cspace.bounds().min, p(1.0, 1.0));
        assert_eq!(cspace.bounds().max, p(9.0, 9.0));
        assert!(!cspace.point_is_free(p(0.5, 5.0)));
        let swallowed = build(vec![rectangle(4.0, 4.0, 6.0, 6.0)], 6.0);
        assert!(swallowed.rings().is_empty());
        assert!(!swallowed.point_is_free(p(5.0, 5.0)));
        let exactly_a_point = build(vec![], 5.0);
        assert!(exactly_a_point.point_is_free(p(5.0, 5.0)));
    }

    #[test]
    fn odd_arguments_are_errors_not_panics() {
        let workspace = workspace_with(10.0, vec![rectangle(4.0, 4.0, 6.0, 6.0)]);
        for inflation in [f64::NAN, -1.0, f64::INFINITY] {
            assert!(ConfigurationSpace::build(&workspace, inflation, 32).is_err());
        }
        for arc_segments in [0, 3, 1025, u32::MAX] {
            assert!(ConfigurationSpace::build(&workspace, 0.1, arc_segments).is_err());
        }
        for bad in [f64::NAN, f64::INFINITY, 1e13] {
            let garbage = workspace_with(10.0, vec![polygon(&[(1.0, 1.0), (bad, 1.0), (2.0, 2.0)])]);
            assert!(ConfigurationSpace::build(&garbage, 0.1, 32).is_err());
        }
    }

    #[test]
    fn garbage_polygons_build_without_panicking() {
        let garbage = vec![
            polygon(&[(1.0, 1.0), (3.0, 3.0), (3.0, 1.0), (1.0, 3.0)]),
            polygon(&[(5.0, 5.0), (5.0, 5.0)]),
            polygon(&[(6.0, 1.0), (8.0, 1.0), (7.0, 1.0), (7.0, 2.0)]),
            polygon(&[(1.0, 6.0), (2.0, 7.0), (3.0, 8.0)]),
            polygon(&[]),
            polygon(&[(8.0, 8.0)]),
            rectangle(1e11, 1e11, 2e11, 2e11),
            rectangle(-1e11, 4.0, 1e11, 4.5),
        ];
        for inflation in [0.0, 0.2] {
            let cspace = build(garbage.clone(), inflation);
            assert!(
                !cspace.point_is_free(p(5.0, 4.25)),
                "the long bar is kept inside the bounds"
            );
            assert!(cspace.rings().iter().all(|ring| ring.len() >= 3));
        }
        assert!(
            !build(garbage, 0.2).point_is_free(p(8.0, 8.1)),
            "a single point becomes a disc"
        );
    }

    #[test]
    fn huge_and_tiny_coordinates_build_and_answer() {
        for scale in [1e-9, 1e-3, 1.0, 1e5] {
            let scaled = |v: Vec<Point>| {
                v.into_iter()
                    .map(|q| p(q.x * scale, q.y * scale))
                    .collect::<Vec<_>>()
            };
            let obstacles: Vec<Vec<Point>> = test_obstacles().into_iter().map(scaled).collect();
            let workspace = Workspace {
                bounds: Bounds {
                    min: p(0.0, 0.0),
                    max: p(10.0 * scale, 10.0 * scale),
                },
                ..workspace_with(10.0, obstacles.clone())
            };
            let inflation = 0.1 * scale;
            let cspace = ConfigurationSpace::build(&workspace, inflation, 16).unwrap();
            assert_eq!(cspace.rings().len(), 5, "scale {scale}");
            assert!(!cspace.point_is_free(p(7.0 * scale, 7.0 * scale)));
            assert!(cspace.point_is_free(p(9.5 * scale, 9.5 * scale)));
            for v in boundary_samples(&cspace, 0.05 * scale) {
                assert!(distance_to_obstacles(v, &obstacles) >= inflation, "scale {scale}");
            }
        }
        let far = Workspace {
            bounds: Bounds {
                min: p(-1e6, -1e6),
                max: p(1e6, 1e6),
            },
            obstacles: vec![Obstacle {
                id: "far".into(),
                vertices: rectangle(999_990.0, 999_990.0, 999_999.0, 999_999.0),
            }],
        };
        let cspace = ConfigurationSpace::build(&far, 0.5, 32).unwrap();
        assert!(!cspace.point_is_free(p(999_989.6, 999_995.0)));
        assert!(cspace.point_is_free(p(999_989.4, 999_995.0)));
        let tiny = Workspace {
            bounds: Bounds {
                min: p(0.0, 0.0),
                max: p(1e-300, 1e-300),
            },
            obstacles: vec![],
        };
        assert!(ConfigurationSpace::build(&tiny, 0.0, 32).is_ok());
    }

    /// Deterministic pseudo-random numbers in [0, 1) (xorshift64*).
    fn next_random(state: &mut u64) -> f64 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A star-shaped polygon around a random centre; snapped to a coarse lattice half of the
    /// time, which produces collinear edges, touching and overlapping neighbours and sometimes
    /// non-simple garbage.
    fn random_polygon(state: &mut u64) -> Vec<Point> {
        let centre = p(2.0 + 6.0 * next_random(state), 2.0 + 6.0 * next_random(state));
        let count = 3 + (next_random(state) * 8.0) as usize;
        let mut angles: Vec<f64> = (0..count).map(|_| next_random(state) * 2.0 * PI).collect();
        angles.sort_by(f64::total_cmp);
        let snap = next_random(state) < 0.5;
        angles
            .into_iter()
            .map(|angle| {
                let radius = 0.2 + 1.3 * next_random(state);
                let v = centre + nalgebra::Vector2::new(angle.cos(), angle.sin()) * radius;
                if snap {
                    p((v.x * 4.0).round() / 4.0, (v.y * 4.0).round() / 4.0)
                } else {
                    v
                }
            })
            .collect()
    }

    #[test]
    fn random_maps_are_conservative_when_simple_and_never_panic() {
        use crate::geometry::polygon::without_consecutive_duplicates;
        use crate::geometry::simplicity::find_simplicity_defect;
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        for round in 0..200 {
            let obstacles: Vec<Vec<Point>> = (0..1 + round % 5).map(|_| random_polygon(&mut state)).collect();
            let inflation = [0.0, 0.05, 0.3, 1.0][round % 4];
            let arc_segments = [4, 5, 16, 32][(round / 4) % 4];
            let workspace = workspace_with(10.0, obstacles.clone());
            let cspace = ConfigurationSpace::build(&workspace, inflation, arc_segments).unwrap();
            let simple = obstacles.iter().all(|o| {
                let (points, _) = without_consecutive_duplicates(o);
                points.len() >= 3 && find_simplicity_defect(&points).is_none()
            });
            if !simple || inflation == 0.0 {
                continue;
            }
            let limit = inflation / (PI / f64::from(arc_segments)).cos() + 1e-7;
            for v in boundary_samples(&cspace, 0.02) {
                let d = distance_to_obstacles(v, &obstacles);
                assert!(d >= inflation && d <= limit, "round {round}: {d} at {v:?}");
            }
            for vertex in obstacles.iter().flatten() {
                assert!(!cspace.point_is_free(*vertex), "round {round}");
            }
        }
    }
}
