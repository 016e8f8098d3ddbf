//! Content hash of a workspace that does not depend on how the map was written: the same bounds
//! and obstacles, with polygons starting at another vertex, in the other orientation, listed in
//! another order, or with repeated consecutive vertices, hash the same. Obstacle ids are part of
//! the map (results and errors name them) and so are hashed too.

use sha2::{Digest, Sha256};

use crate::geometry::ring::twice_signed_area;
use crate::geometry::Point;
use crate::scenario::Workspace;

/// The hex SHA-256 of the canonical form of `workspace` (64 characters).
pub fn map_hash(workspace: &Workspace) -> String {
    let mut obstacles: Vec<(Vec<[u64; 2]>, &str)> = workspace
        .obstacles
        .iter()
        .map(|obstacle| (canonical_ring(&obstacle.vertices), obstacle.id.as_str()))
        .collect();
    obstacles.sort();
    let mut hasher = Sha256::new();
    hasher.update(b"fleetplan-map-v1");
    for point in [workspace.bounds.min, workspace.bounds.max] {
        hasher.update(bits(point)[0].to_le_bytes());
        hasher.update(bits(point)[1].to_le_bytes());
    }
    hasher.update((obstacles.len() as u64).to_le_bytes());
    for (ring, id) in &obstacles {
        hasher.update((id.len() as u64).to_le_bytes());
        hasher.update(id.as_bytes());
        hasher.update((ring.len() as u64).to_le_bytes());
        for [x, y] in ring {
            hasher.update(x.to_le_bytes());
            hasher.update(y.to_le_bytes());
        }
    }
    hex(&hasher.finalize())
}

/// `bytes` as lower-case hex, two characters a byte.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|byte| format!("{byte:02x}")).collect()
}

/// Coordinates as bit patterns with −0 folded into +0, so that equal numbers compare equal and
/// the ordering below is total.
fn bits(point: Point) -> [u64; 2] {
    let fold = |value: f64| if value == 0.0 { 0.0f64 } else { value };
    [fold(point.x).to_bits(), fold(point.y).to_bits()]
}

/// The polygon without repeated consecutive vertices (the closing one included), counter-clockwise,
/// starting at its smallest vertex (by x, then y).
fn canonical_ring(vertices: &[Point]) -> Vec<Point2Bits> {
    let mut ring: Vec<Point> = Vec::with_capacity(vertices.len());
    for &vertex in vertices {
        if ring.last() != Some(&vertex) {
            ring.push(vertex);
        }
    }
    while ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    if twice_signed_area(&ring) < 0.0 {
        ring.reverse();
    }
    let smallest = (0..ring.len())
        .min_by(|&a, &b| {
            ring[a]
                .x
                .total_cmp(&ring[b].x)
                .then(ring[a].y.total_cmp(&ring[b].y))
        })
        .unwrap_or(0);
    ring.rotate_left(smallest);
    ring.into_iter().map(bits).collect()
}

type Point2Bits = [u64; 2];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_maps::paper_scenario;
    use crate::scenario::Obstacle;

    #[test]
    fn rewriting_the_same_map_keeps_its_hash() {
        let workspace = std::sync::Arc::unwrap_or_clone(paper_scenario().workspace);
        let original = map_hash(&workspace);
        assert_eq!(original.len(), 64);
        let mut rewritten = workspace.clone();
        rewritten.obstacles.reverse();
        for obstacle in &mut rewritten.obstacles {
            obstacle.vertices.rotate_left(1);
            obstacle.vertices.reverse();
            let first = obstacle.vertices[0];
            obstacle.vertices.insert(0, first);
            obstacle.vertices.push(first);
        }
        assert_eq!(map_hash(&rewritten), original);
        let json = serde_json::to_value(&workspace).unwrap();
        let reparsed: Workspace = serde_json::from_value(json).unwrap();
        assert_eq!(map_hash(&reparsed), original);
    }

    #[test]
    fn a_moved_vertex_a_renamed_obstacle_or_other_bounds_change_the_hash() {
        let workspace = std::sync::Arc::unwrap_or_clone(paper_scenario().workspace);
        let original = map_hash(&workspace);
        let mut moved = workspace.clone();
        moved.obstacles[2].vertices[1].x += 1e-9;
        assert_ne!(map_hash(&moved), original);
        let mut renamed = workspace.clone();
        renamed.obstacles[0].id = "other".to_owned();
        assert_ne!(map_hash(&renamed), original);
        let mut wider = workspace.clone();
        wider.bounds.max.x += 1.0;
        assert_ne!(map_hash(&wider), original);
        let mut fewer = workspace;
        fewer.obstacles.pop();
        assert_ne!(map_hash(&fewer), original);
    }

    #[test]
    fn negative_zero_is_zero() {
        let mut workspace = std::sync::Arc::unwrap_or_clone(paper_scenario().workspace);
        let original = map_hash(&workspace);
        workspace.bounds.min.x = -0.0;
        assert_eq!(map_hash(&workspace), original);
        workspace.obstacles.push(Obstacle {
            id: "Z".to_owned(),
            vertices: vec![Point::new(-0.0, 0.0), Point::new(1.0, 0.0), Point::new(0.0, 1.0)],
        });
        let with_zero = map_hash(&workspace);
        workspace.obstacles.last_mut().unwrap().vertices[0].x = 0.0;
        assert_eq!(map_hash(&workspace), with_zero);
    }
}
