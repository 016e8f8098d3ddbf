//! Boundary points where several rings meet ("pinches"): two holes touching at a corner, or a
//! corner resting on another ring's edge. There a single ring's corner test can call a direction
//! blocked that in fact leads into another ring's free pocket, so the decision is made by the
//! winding number of the whole configuration space just beside the point. Exact.

use super::predicates::{on_open_segment, orient, Orientation};
use super::ring::{twice_signed_area, Ring};
use super::Point;

/// How a ring passes through a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// The ring's corner with this index is the point.
    Corner(usize),
    /// The point lies inside the ring's edge from this corner to the next.
    Edge(usize),
}

/// The contacts of ring `ring` with `point` found on the edge `edge` (from corner `edge` to the
/// next), if any. A contact at the edge's end corner is reported by the following edge.
pub fn contact(ring: &Ring, edge: usize, point: Point) -> Option<Contact> {
    let a = ring.point(edge);
    if a == point {
        Some(Contact::Corner(edge))
    } else if on_open_segment(a, ring.next(edge), point) {
        Some(Contact::Edge(edge))
    } else {
        None
    }
}

/// Does the direction from the boundary point `point` towards `target` lead into obstacle
/// material? `contacts` lists every ring through `point` (ring index, contact); `base_winding`
/// is the winding number at `point` of all other rings. A direction along a ring's edge is on
/// the boundary and free. `None` when a ring passes through the point both at a corner and
/// inside an edge (not produced by the union); callers then keep the conservative verdict.
pub fn direction_enters_material(
    rings: &[Ring],
    contacts: &[(usize, Contact)],
    base_winding: i32,
    point: Point,
    target: Point,
) -> Option<bool> {
    let mut winding = base_winding;
    let mut handled: Vec<usize> = Vec::new();
    for &(ring_index, contact) in contacts {
        if handled.contains(&ring_index) {
            continue;
        }
        handled.push(ring_index);
        let ring = &rings[ring_index];
        let passes: Vec<Contact> = contacts
            .iter()
            .filter(|(other, _)| *other == ring_index)
            .map(|&(_, c)| c)
            .collect();
        if passes.len() == 1 {
            match local_winding(ring, contact, point, target) {
                Some(local) => winding += local,
                None => return Some(false),
            }
            continue;
        }
        // A ring through the point several times is the sum of the loops it makes between
        // consecutive passes, each through the point once.
        let mut corners = Vec::with_capacity(passes.len());
        for pass in passes {
            match pass {
                Contact::Corner(corner) => corners.push(corner),
                Contact::Edge(_) => return None,
            }
        }
        corners.sort_unstable();
        for (position, &first) in corners.iter().enumerate() {
            let end = corners
                .get(position + 1)
                .copied()
                .unwrap_or(corners[0] + ring.len());
            let points: Vec<Point> = (first..end).map(|i| ring.point(i % ring.len())).collect();
            if points.len() < 3 {
                continue;
            }
            match local_winding(
                &Ring::with_interior_on_left(points),
                Contact::Corner(0),
                point,
                target,
            ) {
                Some(local) => winding += local,
                None => return Some(false),
            }
        }
    }
    Some(winding != 0)
}

/// Winding number of a ring that passes through `point` once, just beside `point` in the
/// direction of `target`; `None` when that direction runs along the ring (boundary: free).
fn local_winding(ring: &Ring, contact: Contact, point: Point, target: Point) -> Option<i32> {
    let inside_left = match contact {
        Contact::Corner(corner) => {
            if along_ray(point, ring.next(corner), target) || along_ray(point, ring.previous(corner), target)
            {
                return None;
            }
            ring.direction_enters_interior(corner, target)
        }
        Contact::Edge(edge) => match orient(ring.point(edge), ring.next(edge), target) {
            Orientation::Collinear => return None,
            side => side == Orientation::CounterClockwise,
        },
    };
    // A counter-clockwise ring winds +1 around the material on its left; a clockwise one (a
    // hole) winds −1 around the free pocket on its right.
    let is_hole = twice_signed_area(ring.points()) < 0.0;
    Some(match (is_hole, inside_left) {
        (false, true) => 1,
        (true, false) => -1,
        _ => 0,
    })
}

/// Does the ray from `origin` towards `target` run along the ray from `origin` towards `towards`?
fn along_ray(origin: Point, towards: Point, target: Point) -> bool {
    orient(origin, towards, target) == Orientation::Collinear
        && (towards - origin).dot(&(target - origin)) > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;

    /// Material [0,4]² with two square pockets [1,2]² and [2,3]² touching at the corner (2,2).
    fn touching_pockets() -> Vec<Ring> {
        vec![
            Ring::outer(vec![p(0.0, 0.0), p(4.0, 0.0), p(4.0, 4.0), p(0.0, 4.0)]),
            Ring::hole(vec![p(1.0, 1.0), p(2.0, 1.0), p(2.0, 2.0), p(1.0, 2.0)]),
            Ring::hole(vec![p(2.0, 2.0), p(3.0, 2.0), p(3.0, 3.0), p(2.0, 3.0)]),
        ]
    }

    fn contacts(rings: &[Ring], point: Point) -> Vec<(usize, Contact)> {
        rings
            .iter()
            .enumerate()
            .flat_map(|(index, ring)| {
                (0..ring.len()).filter_map(move |edge| Some((index, contact(ring, edge, point)?)))
            })
            .collect()
    }

    #[test]
    fn directions_into_either_pocket_are_free_and_into_the_material_are_not() {
        let rings = touching_pockets();
        let pinch = p(2.0, 2.0);
        let found = contacts(&rings, pinch);
        assert_eq!(found.len(), 2);
        // The outer ring does not pass through the pinch: its winding there is +1.
        let base = 1;
        assert_eq!(
            direction_enters_material(&rings, &found, base, pinch, p(1.5, 1.5)),
            Some(false)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, base, pinch, p(2.5, 2.5)),
            Some(false)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, base, pinch, p(1.5, 2.5)),
            Some(true)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, base, pinch, p(2.5, 1.5)),
            Some(true)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, base, pinch, p(2.0, 1.5)),
            Some(false),
            "along an edge"
        );
    }

    #[test]
    fn two_obstacles_touching_at_a_corner_block_only_their_own_quadrants() {
        let rings = vec![
            Ring::outer(vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)]),
            Ring::outer(vec![p(1.0, 1.0), p(2.0, 1.0), p(2.0, 2.0), p(1.0, 2.0)]),
        ];
        let pinch = p(1.0, 1.0);
        let found = contacts(&rings, pinch);
        assert_eq!(
            direction_enters_material(&rings, &found, 0, pinch, p(0.5, 0.5)),
            Some(true)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 0, pinch, p(1.5, 1.5)),
            Some(true)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 0, pinch, p(0.5, 1.5)),
            Some(false)
        );
    }

    #[test]
    fn a_corner_resting_on_an_edge() {
        // Square [1,2]×[1,2] whose corner (1.5... no: triangle corner (2,1) resting on the square's
        // bottom edge from below is outside; use a triangle below touching the edge at (1.5, 1).
        let rings = vec![
            Ring::outer(vec![p(1.0, 1.0), p(2.0, 1.0), p(2.0, 2.0), p(1.0, 2.0)]),
            Ring::outer(vec![p(1.0, 0.0), p(2.0, 0.0), p(1.5, 1.0)]),
        ];
        let touch = p(1.5, 1.0);
        let found = contacts(&rings, touch);
        assert_eq!(found.len(), 2);
        assert_eq!(
            direction_enters_material(&rings, &found, 0, touch, p(1.5, 1.5)),
            Some(true),
            "into the square"
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 0, touch, p(1.5, 0.5)),
            Some(true),
            "into the triangle"
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 0, touch, p(1.0, 0.8)),
            Some(false),
            "between them"
        );
    }

    #[test]
    fn a_ring_touching_itself_is_split_into_its_loops() {
        // Pocket [3,7]² (a hole of the outer block) with a triangular island attached at (3,5),
        // all in one ring that passes through (3,5) twice.
        let rings = vec![
            Ring::outer(vec![p(1.0, 1.0), p(9.0, 1.0), p(9.0, 9.0), p(1.0, 9.0)]),
            Ring::hole(vec![
                p(3.0, 3.0),
                p(3.0, 5.0),
                p(5.0, 5.0),
                p(5.0, 6.0),
                p(3.0, 5.0),
                p(3.0, 7.0),
                p(7.0, 7.0),
                p(7.0, 3.0),
            ]),
        ];
        let pinch = p(3.0, 5.0);
        let found = contacts(&rings, pinch);
        assert_eq!(found.len(), 2);
        assert_eq!(
            direction_enters_material(&rings, &found, 1, pinch, p(4.0, 4.0)),
            Some(false)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 1, pinch, p(4.0, 6.5)),
            Some(false)
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 1, pinch, p(4.5, 5.2)),
            Some(true),
            "island"
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 1, pinch, p(2.0, 5.0)),
            Some(true),
            "wall"
        );
        assert_eq!(
            direction_enters_material(&rings, &found, 1, pinch, p(5.0, 5.0)),
            Some(false),
            "along"
        );
    }
}
