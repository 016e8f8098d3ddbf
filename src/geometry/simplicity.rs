//! Simplicity of obstacle polygons (no self-intersection), decided with the exact predicates.
//!
//! A polygon is simple when consecutive edges meet only at their shared vertex and other edges do
//! not meet at all (touching counts). Candidate edge pairs come from the uniform grid of
//! [`EdgeGrid`], so typical polygons take near-linear time; polygons whose edges are too long for
//! the grid fall back to all pairs with bounding-box rejection (about 0.2 s for 20,000 vertices).

use std::ops::ControlFlow;

use super::polygon::{all_collinear, Aabb};
use super::predicates::{orient, segments_intersect, strictly_between_collinear, Orientation};
use super::ring::Ring;
use super::segment_grid::EdgeGrid;
use super::Point;

/// Why a polygon is not simple. Indices refer to the vertex list given to
/// [`find_simplicity_defect`]; edge `i` runs from vertex `i` to vertex `i + 1` (cyclically).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimplicityDefect {
    /// Vertex `vertex` is the same point as the earlier vertex `earlier` (the polygon touches
    /// itself there).
    RepeatedVertex { earlier: usize, vertex: usize },
    /// The two edges at `vertex` are collinear and overlap: the boundary folds back on itself.
    Spike { vertex: usize },
    /// Non-consecutive edges `first` < `second` share a point.
    EdgesMeet { first: usize, second: usize },
}

/// The first defect found that keeps `points` from being a simple polygon, or `None` when it is
/// simple. `points` must have no consecutive duplicates (the closing edge is implicit), at least
/// three vertices and not be all collinear; such inputs are reported as a spike or a repeat.
pub fn find_simplicity_defect(points: &[Point]) -> Option<SimplicityDefect> {
    let n = points.len();
    if n < 3 {
        return Some(SimplicityDefect::Spike { vertex: 0 });
    }
    if let Some(defect) = find_repeated_vertex(points) {
        return Some(defect);
    }
    for vertex in 0..n {
        let before = points[(vertex + n - 1) % n];
        let corner = points[vertex];
        let after = points[(vertex + 1) % n];
        if orient(before, corner, after) == Orientation::Collinear
            && (strictly_between_collinear(corner, before, after)
                || strictly_between_collinear(corner, after, before))
        {
            return Some(SimplicityDefect::Spike { vertex });
        }
    }
    if all_collinear(points) {
        return Some(SimplicityDefect::Spike { vertex: 0 });
    }
    let edges_meet = |first: usize, second: usize| {
        segments_intersect(
            points[first],
            points[(first + 1) % n],
            points[second],
            points[(second + 1) % n],
        )
    };
    let consecutive = |first: usize, second: usize| {
        let gap = first.abs_diff(second);
        gap <= 1 || gap == n - 1
    };
    let ring = Ring::with_interior_on_left(points.to_vec());
    let Some(grid) = EdgeGrid::new(std::slice::from_ref(&ring)) else {
        return find_meeting_edges_by_pairs(points);
    };
    let mut last_checked_by = vec![usize::MAX; n];
    let mut defect = None;
    for first in 0..n {
        let (a, b) = (points[first], points[(first + 1) % n]);
        let _ = grid.visit_near_segment(a, b, 0.0, |edge| {
            let second = edge.edge as usize;
            if second <= first || consecutive(first, second) || last_checked_by[second] == first {
                return ControlFlow::Continue(());
            }
            last_checked_by[second] = first;
            if edges_meet(first, second) {
                defect = Some(SimplicityDefect::EdgesMeet { first, second });
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        });
        if defect.is_some() {
            return defect;
        }
    }
    None
}

/// Two vertices at the same point, found by sorting.
fn find_repeated_vertex(points: &[Point]) -> Option<SimplicityDefect> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&i, &j| {
        let (a, b) = (points[i], points[j]);
        a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)).then(i.cmp(&j))
    });
    order.windows(2).find_map(|pair| {
        (points[pair[0]] == points[pair[1]]).then(|| SimplicityDefect::RepeatedVertex {
            earlier: pair[0].min(pair[1]),
            vertex: pair[0].max(pair[1]),
        })
    })
}

/// All pairs of non-consecutive edges, sorted by the left end of their boxes so that each edge
/// is only compared with the edges whose x-range overlaps its own.
fn find_meeting_edges_by_pairs(points: &[Point]) -> Option<SimplicityDefect> {
    let n = points.len();
    let boxes: Vec<Aabb> = (0..n)
        .map(|i| Aabb::of_points([&points[i], &points[(i + 1) % n]]))
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| boxes[i].min.x.total_cmp(&boxes[j].min.x));
    let mut found: Option<(usize, usize)> = None;
    for (position, &first) in order.iter().enumerate() {
        for &second in &order[position + 1..] {
            if boxes[second].min.x > boxes[first].max.x {
                break;
            }
            let gap = first.abs_diff(second);
            if gap <= 1 || gap == n - 1 || !boxes[first].intersects(&boxes[second]) {
                continue;
            }
            let (low, high) = (first.min(second), first.max(second));
            if segments_intersect(
                points[low],
                points[(low + 1) % n],
                points[high],
                points[(high + 1) % n],
            ) && found.is_none_or(|best| (low, high) < best)
            {
                found = Some((low, high));
            }
        }
        if found.is_some() {
            break;
        }
    }
    found.map(|(first, second)| SimplicityDefect::EdgesMeet { first, second })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use std::time::Instant;

    #[test]
    fn simple_polygons_pass_including_collinear_vertices() {
        let square = [p(0.0, 0.0), p(1.0, 0.0), p(2.0, 0.0), p(2.0, 2.0), p(0.0, 2.0)];
        assert_eq!(find_simplicity_defect(&square), None);
        let l_shape = [
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.0),
            p(0.0, 2.0),
        ];
        assert_eq!(find_simplicity_defect(&l_shape), None);
    }

    #[test]
    fn bow_tie_crossing_is_found() {
        let bow_tie = [p(0.0, 0.0), p(2.0, 2.0), p(2.0, 0.0), p(0.0, 2.0)];
        assert_eq!(
            find_simplicity_defect(&bow_tie),
            Some(SimplicityDefect::EdgesMeet { first: 0, second: 2 })
        );
    }

    #[test]
    fn touching_a_vertex_to_an_edge_and_repeating_a_vertex_are_defects() {
        // Vertex 3 lies on edge 0.
        let touching = [p(0.0, 0.0), p(4.0, 0.0), p(4.0, 2.0), p(2.0, 0.0), p(0.0, 2.0)];
        assert!(matches!(
            find_simplicity_defect(&touching),
            Some(SimplicityDefect::EdgesMeet { .. })
        ));
        let figure_eight = [
            p(0.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 2.0),
            p(4.0, 2.0),
            p(4.0, 4.0),
            p(2.0, 4.0),
            p(2.0, 2.0),
            p(0.0, 2.0),
        ];
        assert_eq!(
            find_simplicity_defect(&figure_eight),
            Some(SimplicityDefect::RepeatedVertex {
                earlier: 2,
                vertex: 6
            })
        );
    }

    #[test]
    fn a_spike_folding_back_is_a_defect() {
        let spike = [p(0.0, 0.0), p(3.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)];
        assert_eq!(
            find_simplicity_defect(&spike),
            Some(SimplicityDefect::Spike { vertex: 1 })
        );
    }

    #[test]
    fn the_pair_fallback_agrees_with_the_grid() {
        let bow_tie = [p(0.0, 0.0), p(2.0, 2.0), p(2.0, 0.0), p(0.0, 2.0)];
        assert_eq!(
            find_meeting_edges_by_pairs(&bow_tie),
            Some(SimplicityDefect::EdgesMeet { first: 0, second: 2 })
        );
        let square = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)];
        assert_eq!(find_meeting_edges_by_pairs(&square), None);
    }

    /// A simple comb of `teeth` long thin teeth: many long, nearly parallel edges.
    fn serpentine(teeth: usize) -> Vec<Point> {
        let mut points = Vec::new();
        for i in 0..teeth {
            let x = i as f64 * 2.0;
            points.push(p(x, 0.0));
            points.push(p(x, 1000.0));
            points.push(p(x + 1.0, 1000.0));
            points.push(p(x + 1.0, 1.0));
        }
        points.push(p(teeth as f64 * 2.0, 1.0));
        points.push(p(teeth as f64 * 2.0, -1.0));
        points.push(p(0.0, -1.0));
        points
    }

    #[test]
    fn twenty_thousand_vertex_polygons_are_checked() {
        let comb = serpentine(5000);
        assert!(comb.len() > 20_000);
        let start = Instant::now();
        assert_eq!(find_simplicity_defect(&comb), None);
        let lying_comb: Vec<Point> = comb.iter().map(|v| p(v.y, v.x)).collect();
        assert_eq!(find_simplicity_defect(&lying_comb), None);
        let circle: Vec<Point> = (0..20_000)
            .map(|i| {
                let angle = i as f64 * std::f64::consts::TAU / 20_000.0;
                p(angle.cos() * 100.0, angle.sin() * 100.0)
            })
            .collect();
        assert_eq!(find_simplicity_defect(&circle), None);
        let pairs_start = Instant::now();
        assert_eq!(find_meeting_edges_by_pairs(&comb), None);
        eprintln!(
            "simplicity of 3 × 20,000 vertices: {:?} (all-pairs fallback on the comb: {:?})",
            pairs_start - start,
            pairs_start.elapsed()
        );
    }
}
