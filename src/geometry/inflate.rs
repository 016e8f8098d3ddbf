//! Conservative inflation of one obstacle polygon by a disc of radius r (metres).
//!
//! The result is a list of counter-clockwise pieces whose union contains the Minkowski sum of the
//! polygon with the closed disc, so every point on the boundary of that union is at least r from
//! the polygon. Straight edges are offset by exactly r; round joins are replaced by polylines
//! *circumscribed* about the arc: the polyline's edges are tangent to the circle, its vertices lie
//! at r / cos(Δ/2) with Δ ≤ 2π / `arc_segments`, so the disc is inside and the over-inflation is
//! at most r / cos(π / `arc_segments`) − r.
//!
//! A convex polygon gives a single offset polygon. A non-convex one gives the polygon itself, the
//! outward rectangle of every edge and an arc fan at every convex corner: a point within r of the
//! polygon has its nearest polygon point on an open edge (it is in that edge's rectangle) or at a
//! convex corner, inside the corner's normal cone (it is in that corner's fan); reflex corners have
//! no exterior normal cone and need nothing.

use std::f64::consts::{PI, TAU};

use nalgebra::Vector2;

use super::polygon::{all_collinear, is_convex_counter_clockwise, is_counter_clockwise};
use super::predicates::{orient, strictly_between_collinear, Orientation};
use super::Point;

/// Unit outward normal of the directed edge a→b of a counter-clockwise polygon (its right side).
fn outward_normal(a: Point, b: Point) -> Vector2<f64> {
    let direction = b - a;
    let length = direction.norm();
    if length == 0.0 || !length.is_finite() {
        return Vector2::new(0.0, 0.0);
    }
    Vector2::new(direction.y / length, -direction.x / length)
}

/// Appends the circumscribed polyline of the arc of radius `radius` around `corner` that turns
/// counter-clockwise by `turn` radians (0 ≤ turn ≤ 2π) from the unit direction `from` to the unit
/// direction `to`: the start tangent point, the vertices at the mid-angles, and the end tangent
/// point. The tangent points are computed exactly as `corner + from · radius` and
/// `corner + to · radius`, so pieces meant to share them share them bit for bit (no sliver gaps
/// between the pieces of one obstacle).
fn push_arc(
    out: &mut Vec<Point>,
    corner: Point,
    (from, to): (Vector2<f64>, Vector2<f64>),
    turn: f64,
    radius: f64,
    arc_segments: u32,
) {
    let largest_step = TAU / f64::from(arc_segments.max(3));
    let turn = if turn.is_finite() {
        turn.clamp(0.0, TAU)
    } else {
        0.0
    };
    let steps = ((turn / largest_step - 1e-9).ceil() as u32).clamp(1, arc_segments.max(3));
    let step = turn / f64::from(steps);
    let vertex_radius = radius / (step / 2.0).cos();
    let start_angle = from.y.atan2(from.x);
    out.push(corner + from * radius);
    for j in 0..steps {
        let angle = start_angle + (f64::from(j) + 0.5) * step;
        out.push(corner + Vector2::new(angle.cos(), angle.sin()) * vertex_radius);
    }
    out.push(corner + to * radius);
}

/// Counter-clockwise turn from unit direction `from` to unit direction `to`, radians in [0, 2π).
fn turn_between(from: Vector2<f64>, to: Vector2<f64>) -> f64 {
    let angle = from.perp(&to).atan2(from.dot(&to));
    if angle < 0.0 {
        angle + TAU
    } else {
        angle
    }
}

/// The offset polygon of a convex counter-clockwise polygon (no consecutive duplicates): the
/// circumscribed arc vertices of every turning corner. The tangent points are left out: each lies
/// on the line through the last arc vertex of its corner and the first of the next corner (the
/// edge offset by exactly r), so omitting them changes nothing but the vertex count.
fn convex_offset(polygon: &[Point], radius: f64, arc_segments: u32) -> Vec<Point> {
    let n = polygon.len();
    let mut out = Vec::with_capacity(n * (arc_segments as usize / 2 + 3));
    let mut arc = Vec::with_capacity(arc_segments as usize + 2);
    for i in 0..n {
        let before = polygon[(i + n - 1) % n];
        let corner = polygon[i];
        let after = polygon[(i + 1) % n];
        if orient(before, corner, after) != Orientation::Collinear {
            let incoming = outward_normal(before, corner);
            let outgoing = outward_normal(corner, after);
            let turn = turn_between(incoming, outgoing);
            arc.clear();
            push_arc(&mut arc, corner, (incoming, outgoing), turn, radius, arc_segments);
            out.extend_from_slice(&arc[1..arc.len() - 1]);
        }
    }
    out
}

/// Offset of a degenerate obstacle (a point or collinear points): a circumscribed disc or capsule.
fn degenerate_offset(points: &[Point], radius: f64, arc_segments: u32) -> Vec<Point> {
    let order = |a: &Point, b: &Point| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y));
    let lowest = points.iter().copied().min_by(order);
    let highest = points.iter().copied().max_by(order);
    let (Some(low), Some(high)) = (lowest, highest) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if low == high {
        let east = Vector2::new(1.0, 0.0);
        push_arc(&mut out, low, (east, east), TAU, radius, arc_segments);
        out.pop();
        return out;
    }
    let normal = outward_normal(low, high);
    push_arc(&mut out, high, (normal, -normal), PI, radius, arc_segments);
    push_arc(&mut out, low, (-normal, normal), PI, radius, arc_segments);
    out
}

/// The polygon without corners whose neighbours are collinear with them and on either side
/// (exact). The edge rectangles on both sides of such a corner would meet along two normals that
/// differ by rounding, leaving a sliver; merging the edges avoids it. Spikes are kept.
fn without_straight_corners(points: Vec<Point>) -> Vec<Point> {
    let straight = |before: Point, corner: Point, after: Point| {
        orient(before, corner, after) == Orientation::Collinear
            && strictly_between_collinear(before, after, corner)
    };
    let mut kept: Vec<Point> = Vec::with_capacity(points.len());
    for point in points {
        while kept.len() >= 2 && straight(kept[kept.len() - 2], kept[kept.len() - 1], point) {
            kept.pop();
        }
        kept.push(point);
    }
    loop {
        let n = kept.len();
        if n <= 3 {
            break;
        }
        if straight(kept[n - 2], kept[n - 1], kept[0]) {
            kept.pop();
        } else if straight(kept[n - 1], kept[0], kept[1]) {
            kept.remove(0);
        } else {
            break;
        }
    }
    kept
}

/// Appends to `pieces` counter-clockwise polygons whose union is `polygon` (simple, either
/// orientation, consecutive duplicates allowed) grown conservatively by `radius` metres (≥ 0).
/// A radius of 0 gives the polygon itself; degenerate polygons (collinear) then give nothing.
pub fn inflation_pieces(polygon: &[Point], radius: f64, arc_segments: u32, pieces: &mut Vec<Vec<Point>>) {
    let (mut points, _) = super::polygon::without_consecutive_duplicates(polygon);
    if points.is_empty() {
        return;
    }
    if all_collinear(&points) {
        if radius > 0.0 {
            pieces.push(degenerate_offset(&points, radius, arc_segments));
        }
        return;
    }
    if !is_counter_clockwise(&points) {
        points.reverse();
    }
    if radius <= 0.0 {
        pieces.push(points);
        return;
    }
    if is_convex_counter_clockwise(&points) {
        pieces.push(convex_offset(&points, radius, arc_segments));
        return;
    }
    let points = without_straight_corners(points);
    let n = points.len();
    let normals: Vec<_> = (0..n)
        .map(|i| outward_normal(points[i], points[(i + 1) % n]))
        .collect();
    for i in 0..n {
        let a = points[i];
        let b = points[(i + 1) % n];
        pieces.push(vec![a, a + normals[i] * radius, b + normals[i] * radius, b]);
        let before = points[(i + n - 1) % n];
        if orient(before, a, b) == Orientation::CounterClockwise {
            let incoming = normals[(i + n - 1) % n];
            let mut fan = vec![a];
            let turn = turn_between(incoming, normals[i]);
            push_arc(&mut fan, a, (incoming, normals[i]), turn, radius, arc_segments);
            pieces.push(fan);
        }
    }
    pieces.push(points);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::cspace::point_segment_distance;
    use crate::geometry::p;
    use crate::geometry::ring::twice_signed_area;

    fn distance_to_polygon(v: Point, polygon: &[Point]) -> f64 {
        (0..polygon.len())
            .map(|i| point_segment_distance(v, polygon[i], polygon[(i + 1) % polygon.len()]))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn convex_offset_edges_are_at_the_radius_and_vertices_within_the_circumscribed_bound() {
        let square = [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)];
        let mut pieces = Vec::new();
        inflation_pieces(&square, 0.5, 16, &mut pieces);
        assert_eq!(pieces.len(), 1);
        let offset = &pieces[0];
        assert!(twice_signed_area(offset) > 0.0);
        let limit = 0.5 / (PI / 16.0).cos() + 1e-12;
        for &v in offset {
            let d = distance_to_polygon(v, &square);
            assert!(d >= 0.5 - 1e-12 && d <= limit, "vertex at {d}");
        }
        // Each quarter arc of a 16-gon has 4 segments, so 4 circumscribed vertices per corner.
        assert_eq!(offset.len(), 4 * 4);
        for i in 0..offset.len() {
            let (a, b) = (offset[i], offset[(i + 1) % offset.len()]);
            let edge_distance = (0..100)
                .map(|k| distance_to_polygon(a + (b - a) * (f64::from(k) / 99.0), &square))
                .fold(f64::INFINITY, f64::min);
            assert!(edge_distance >= 0.5 - 1e-12, "edge {i} comes to {edge_distance}");
        }
    }

    #[test]
    fn clockwise_input_gives_counter_clockwise_pieces() {
        let clockwise_l = [
            p(0.0, 0.0),
            p(0.0, 2.0),
            p(1.0, 2.0),
            p(1.0, 1.0),
            p(2.0, 1.0),
            p(2.0, 0.0),
        ];
        let mut pieces = Vec::new();
        inflation_pieces(&clockwise_l, 0.2, 32, &mut pieces);
        assert!(pieces.iter().all(|piece| twice_signed_area(piece) > 0.0));
        // 6 edge rectangles, 5 convex corner fans, the polygon.
        assert_eq!(pieces.len(), 6 + 5 + 1);
    }

    #[test]
    fn straight_corners_are_merged_including_around_the_start() {
        let points = vec![
            p(1.0, 0.0),
            p(2.0, 0.0),
            p(2.0, 1.0),
            p(2.0, 2.0),
            p(0.0, 2.0),
            p(0.0, 0.0),
        ];
        assert_eq!(
            without_straight_corners(points),
            vec![p(2.0, 0.0), p(2.0, 2.0), p(0.0, 2.0), p(0.0, 0.0)]
        );
        let many: Vec<Point> = (0..20_000)
            .map(|i| p(f64::from(i), 0.0))
            .chain([p(20_000.0, 5.0), p(0.0, 5.0)])
            .collect();
        assert_eq!(without_straight_corners(many).len(), 4);
    }

    #[test]
    fn degenerate_obstacles_become_discs_and_capsules() {
        let mut pieces = Vec::new();
        inflation_pieces(&[p(1.0, 1.0), p(1.0, 1.0), p(1.0, 1.0)], 0.3, 8, &mut pieces);
        inflation_pieces(&[p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)], 0.3, 8, &mut pieces);
        inflation_pieces(&[p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)], 0.0, 8, &mut pieces);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0].len(), 1 + 8, "a tangent point and the octagon");
        assert!(pieces.iter().all(|piece| twice_signed_area(piece) > 0.0));
    }
}
