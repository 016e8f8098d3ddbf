//! Built-in sample scenarios: the paper-like 10 m × 9 m map and rack-grid warehouses. They back the
//! files in `examples/`, the benches and the tests.

use crate::geometry::Point;
use crate::scenario::{Algorithm, Bounds, Obstacle, Parameters, Robot, Scenario, Workspace};

/// A point with both coordinates rounded to the micrometre, so that generated maps print as the
/// short decimals they were designed with (2 + 2 × 3.6 + 2.7 is 11.899999999999999 in binary).
fn pt(x: f64, y: f64) -> Point {
    let micrometres = |value: f64| (value * 1e6).round() / 1e6;
    Point::new(micrometres(x), micrometres(y))
}

fn polygon(id: &str, vertices: &[(f64, f64)]) -> Obstacle {
    Obstacle {
        id: id.to_owned(),
        vertices: vertices.iter().map(|&(x, y)| pt(x, y)).collect(),
    }
}

fn rectangle(id: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Obstacle {
    polygon(id, &[(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
}

fn robot(id: &str, start: (f64, f64), goal: (f64, f64)) -> Robot {
    Robot {
        id: id.to_owned(),
        start: pt(start.0, start.1),
        goal: pt(goal.0, goal.1),
        radius: 0.2,
        speed: 1.0,
        departure: 0.0,
    }
}

/// A 10 m × 9 m map in the spirit of the paper's experiments: 13 polygonal obstacles (convex and
/// not, two of them touching) and 5 robots of radius 0.2 m whose routes cross.
pub fn paper_scenario() -> Scenario {
    let obstacles = vec![
        rectangle("O1", 1.0, 1.0, 2.0, 2.2),
        polygon("O2", &[(3.0, 0.8), (4.6, 0.8), (3.8, 2.2)]),
        rectangle("O3", 6.0, 0.6, 7.2, 1.8),
        polygon(
            "O4",
            &[(8.0, 2.0), (9.0, 1.8), (9.4, 2.6), (8.8, 3.3), (8.0, 3.0)],
        ),
        polygon(
            "O5",
            &[
                (1.2, 3.4),
                (2.8, 3.4),
                (2.8, 4.0),
                (1.8, 4.0),
                (1.8, 5.2),
                (1.2, 5.2),
            ],
        ),
        rectangle("O6", 3.8, 3.0, 5.0, 4.2),
        polygon("O7", &[(6.6, 3.0), (7.4, 3.8), (6.6, 4.6), (5.8, 3.8)]),
        rectangle("O8", 0.6, 6.2, 1.8, 7.0),
        polygon("O9", &[(2.8, 5.6), (4.2, 5.4), (3.4, 6.8)]),
        polygon(
            "O10",
            &[
                (5.0, 5.6),
                (5.6, 5.2),
                (6.2, 5.6),
                (6.2, 6.3),
                (5.6, 6.7),
                (5.0, 6.3),
            ],
        ),
        rectangle("O11", 7.4, 5.4, 8.4, 7.0),
        rectangle("O12", 2.2, 7.6, 4.6, 8.2),
        rectangle("O13", 4.6, 7.6, 5.4, 8.4),
    ];
    Scenario {
        workspace: Workspace {
            bounds: Bounds {
                min: pt(0.0, 0.0),
                max: pt(10.0, 9.0),
            },
            obstacles,
        }
        .into(),
        robots: vec![
            robot("R1", (0.4, 0.4), (9.5, 8.5)),
            robot("R2", (0.4, 8.5), (9.4, 0.6)),
            robot("R3", (9.6, 4.5), (0.4, 4.5)),
            robot("R4", (5.0, 0.3), (6.5, 8.7)),
            robot("R5", (9.5, 7.8), (2.5, 2.6)),
        ],
        algorithm: Algorithm::Oca,
        parameters: Parameters::default(),
    }
}

/// Rack size along x and y, metres.
const RACK: (f64, f64) = (0.9, 2.7);
/// Distance between rack origins along x and y, metres (aisles of 1.1 m and cross-aisles of 0.9 m).
const PITCH: (f64, f64) = (2.0, 3.6);
/// Free margin between the rack grid and the walls, metres.
const MARGIN: f64 = 2.0;

/// A warehouse floor with `columns` × `rows` rectangular racks (0.9 m × 2.7 m) separated by
/// 1.1 m aisles and 0.9 m cross-aisles, with a 2 m margin to the walls.
pub fn warehouse_workspace(columns: usize, rows: usize) -> Workspace {
    let mut obstacles = Vec::with_capacity(columns * rows);
    for row in 0..rows {
        for column in 0..columns {
            let x = MARGIN + column as f64 * PITCH.0;
            let y = MARGIN + row as f64 * PITCH.1;
            obstacles.push(rectangle(
                &format!("rack-{row}-{column}"),
                x,
                y,
                x + RACK.0,
                y + RACK.1,
            ));
        }
    }
    let (width, height) = floor_size(columns, rows);
    Workspace {
        bounds: Bounds {
            min: pt(0.0, 0.0),
            max: pt(width, height),
        },
        obstacles,
    }
}

/// Side of the square cell holding one clutter obstacle, metres.
const CLUTTER_CELL: f64 = 5.0;

/// A cluttered floor of `obstacles` convex polygons (3 to 7 vertices, 0.8–2.2 m from centre to
/// vertex, random orientation) scattered one per 5 m cell of a near-square grid, with a 2 m free
/// margin to the walls; the same `seed` gives the same map. Neighbouring polygons stay at least
/// 0.6 m apart, so every gap is passable. The benches' and tests' second map kind beside the
/// rack grid.
pub fn clutter_workspace(obstacles: usize, seed: u64) -> Workspace {
    let mut state = seed;
    let mut uniform = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    let columns = ((obstacles as f64).sqrt().ceil() as usize).max(1);
    let rows = obstacles.div_ceil(columns).max(1);
    let mut placed = Vec::with_capacity(obstacles);
    for index in 0..obstacles {
        let (column, row) = (index % columns, index / columns);
        let radius = 0.8 + 1.4 * uniform();
        let slack = CLUTTER_CELL / 2.0 - 0.3 - radius;
        let centre = (
            MARGIN + (column as f64 + 0.5) * CLUTTER_CELL + slack * (2.0 * uniform() - 1.0),
            MARGIN + (row as f64 + 0.5) * CLUTTER_CELL + slack * (2.0 * uniform() - 1.0),
        );
        let sides = 3 + (uniform() * 5.0) as usize % 5;
        let turn = std::f64::consts::TAU / sides as f64;
        let offset = uniform() * turn;
        let vertices: Vec<(f64, f64)> = (0..sides)
            .map(|k| {
                let angle = offset + turn * (k as f64 + 0.6 * (uniform() - 0.5));
                (centre.0 + radius * angle.cos(), centre.1 + radius * angle.sin())
            })
            .collect();
        placed.push(polygon(&format!("clutter-{index}"), &vertices));
    }
    Workspace {
        bounds: Bounds {
            min: pt(0.0, 0.0),
            max: pt(
                2.0 * MARGIN + columns as f64 * CLUTTER_CELL,
                2.0 * MARGIN + rows as f64 * CLUTTER_CELL,
            ),
        },
        obstacles: placed,
    }
}

/// Distance of the outer ring of start slots from the walls, metres (0.2 m inside the free band
/// of a 0.3 m robot, which leaves a 1.2 m-wide lane between it and the rack corners).
const START_INSET: f64 = 0.5;
/// Distance of the inner ring of start slots from the walls, metres (used only when the outer
/// ring is full; still 0.2 m clear of the inflated rack corners of a 0.3 m robot).
const INNER_START_INSET: f64 = 1.5;
/// Smallest spacing of start slots along a ring, metres (2 · 0.3 m radius + 0.1 m margin plus
/// room to pass diagonally around a ring corner: two slots 1.5 m apart along a ring are at least
/// 1.5 / √2 ≈ 1.06 m apart in the plane).
const START_SPACING: f64 = 1.5;

/// The point at arc length `s` metres along the rectangle inset `inset` metres from the walls of
/// a `width` × `height` floor, walked counter-clockwise from its bottom-left corner.
fn along_ring(width: f64, height: f64, inset: f64, s: f64) -> Point {
    let (ring_width, ring_height) = (width - 2.0 * inset, height - 2.0 * inset);
    let s = s.rem_euclid(2.0 * (ring_width + ring_height));
    if s < ring_width {
        pt(inset + s, inset)
    } else if s < ring_width + ring_height {
        pt(width - inset, inset + s - ring_width)
    } else if s < 2.0 * ring_width + ring_height {
        pt(width - inset - (s - ring_width - ring_height), height - inset)
    } else {
        pt(inset, height - inset - (s - 2.0 * ring_width - ring_height))
    }
}

/// `count` start slots along the wall margins of a `width` × `height` floor: evenly spread over
/// the outer ring while they are at least [`START_SPACING`] apart along it, then the rest evenly
/// over the inner ring. Slots are pairwise at least 1 m apart as long as both rings have room
/// (about 1.3 · (width + height) robots); beyond that the inner ring wraps around.
fn start_slots(width: f64, height: f64, count: usize) -> Vec<Point> {
    let ring_length = |inset: f64| 2.0 * (width + height - 4.0 * inset);
    let outer_capacity = (ring_length(START_INSET) / START_SPACING).floor().max(1.0) as usize;
    let outer = count.min(outer_capacity);
    let inner = count - outer;
    let mut slots: Vec<Point> = (0..outer)
        .map(|k| {
            along_ring(
                width,
                height,
                START_INSET,
                k as f64 * ring_length(START_INSET) / outer as f64,
            )
        })
        .collect();
    let inner_spacing = ring_length(INNER_START_INSET) / inner.max(1) as f64;
    slots.extend((0..inner).map(|k| {
        along_ring(
            width,
            height,
            INNER_START_INSET,
            START_SPACING / 2.0 + k as f64 * inner_spacing,
        )
    }));
    slots
}

/// Most racks of a generated warehouse: 50,000 racks are 200,000 obstacle vertices, the
/// service's default `--max-vertices`, and a scenario file of about 10 MB.
pub const MAX_WAREHOUSE_RACKS: usize = 50_000;

/// How many robots [`warehouse_scenario`] can place on a `columns` × `rows` floor with every two
/// starts at least [`START_SPACING`] apart along their ring (both rings full) and every two
/// goals at distinct aisle places (2 m or more apart).
pub fn warehouse_robot_capacity(columns: usize, rows: usize) -> usize {
    let (width, height) = floor_size(columns, rows);
    let outer = outer_ring_capacity(width, height);
    let ring = ring_capacity(width, height);
    let small = aisle_places(columns, rows, width, height, false).len().min(outer);
    let clear = aisle_places(columns, rows, width, height, true).len();
    // Beyond the outer ring: n goals and the n − ring starts past both rings share the places
    // clear of the rings.
    let large = if clear <= ring { clear } else { (clear + ring) / 2 };
    if large > outer {
        large
    } else {
        small
    }
}

/// Start slots the outer wall ring holds, [`START_SPACING`] apart.
fn outer_ring_capacity(width: f64, height: f64) -> usize {
    (2.0 * (width + height - 4.0 * START_INSET) / START_SPACING)
        .floor()
        .max(1.0) as usize
}

/// Distance, metres, from `point` to the nearer start ring (the rectangles `START_INSET` and
/// `INNER_START_INSET` inside the walls).
fn distance_to_rings(point: Point, width: f64, height: f64) -> f64 {
    [START_INSET, INNER_START_INSET]
        .into_iter()
        .map(|inset| {
            let (x0, y0, x1, y1) = (inset, inset, width - inset, height - inset);
            let outside = (x0 - point.x)
                .max(0.0)
                .max(point.x - x1)
                .hypot((y0 - point.y).max(0.0).max(point.y - y1));
            if outside > 0.0 {
                outside
            } else {
                (point.x - x0)
                    .min(x1 - point.x)
                    .min(point.y - y0)
                    .min(y1 - point.y)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Start slots both wall rings hold with neighbours [`START_SPACING`] apart along them.
fn ring_capacity(width: f64, height: f64) -> usize {
    let ring = |inset: f64| {
        (2.0 * (width + height - 4.0 * inset) / START_SPACING)
            .floor()
            .max(0.0) as usize
    };
    ring(START_INSET) + ring(INNER_START_INSET)
}

/// Every distinct aisle place of the floor (the middle of one aisle segment, per (aisle, rack
/// level) pair), in the order goals take them: first the spread sequence of [`goal_slot`] until
/// it repeats, then the remaining places in a stride order that spreads them over the floor.
/// Starts beyond the wall rings take places from the end of this list.
///
/// With `clear_of_rings`, places closer than a metre to a start ring (the aisle beyond the last
/// rack column runs along the inner ring) are left out: fleets larger than the outer ring use both
/// rings and aisle starts.
fn aisle_places(columns: usize, rows: usize, width: f64, height: f64, clear_of_rings: bool) -> Vec<Point> {
    let (columns, rows) = (columns.max(1), rows.max(1));
    let total = columns * rows;
    let mut seen = std::collections::HashSet::new();
    let mut places = Vec::new();
    for i in 0..total {
        let place = goal_slot(i, columns, rows, width, height);
        if !seen.insert((place.x.to_bits(), place.y.to_bits())) {
            break;
        }
        places.push(place);
    }
    if clear_of_rings {
        places.retain(|&place| distance_to_rings(place, width, height) >= 1.0);
    }
    // A stride coprime with `total` visits every (aisle, level) pair once.
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let stride = (total * 3 / 8..=total)
        .find(|&stride| stride > 0 && gcd(stride, total) == 1)
        .unwrap_or(1);
    for k in 0..total {
        let slot = k * stride % total;
        let place = aisle_place(slot % columns, slot / columns, width, height);
        let clear = !clear_of_rings || distance_to_rings(place, width, height) >= 1.0;
        if seen.insert((place.x.to_bits(), place.y.to_bits())) && clear {
            places.push(place);
        }
    }
    places
}

/// Width and height of the floor of a `columns` × `rows` warehouse, metres.
fn floor_size(columns: usize, rows: usize) -> (f64, f64) {
    (
        2.0 * MARGIN + (columns.max(1) - 1) as f64 * PITCH.0 + RACK.0,
        2.0 * MARGIN + (rows.max(1) - 1) as f64 * PITCH.1 + RACK.1,
    )
}

/// The goal of robot `i` of a `columns` × `rows` warehouse of `width` × `height` metres: the
/// middle of an aisle segment, aisles and rack levels stepped by 7 and 5.
fn goal_slot(i: usize, columns: usize, rows: usize, width: f64, height: f64) -> Point {
    let aisle = (i * 7 + 3) % columns.max(1);
    let level = (i * 5 + 1) % rows.max(1);
    aisle_place(aisle, level, width, height)
}

/// The middle of the segment of aisle `aisle` beside rack level `level`.
fn aisle_place(aisle: usize, level: usize, width: f64, height: f64) -> Point {
    let goal_x = MARGIN + aisle as f64 * PITCH.0 + RACK.0 + (PITCH.0 - RACK.0) / 2.0;
    let goal_y = (MARGIN + level as f64 * PITCH.1 + RACK.1 / 2.0).min(height - 1.0);
    pt(goal_x.min(width - 1.0), goal_y)
}

/// A warehouse scenario with `columns` × `rows` racks and `robots` robots (radius 0.3 m, 1.5 m/s)
/// that travel from start slots spread along the wall margins into aisles spread over the floor.
/// Starts are pairwise at least 1 m apart (see [`start_slots`]); goals are the middles of
/// distinct aisle segments (one per (aisle, rack level) pair, [`aisle_places`]). Robots beyond
/// what the wall rings hold start in aisle places no goal takes, so up to
/// [`warehouse_robot_capacity`] robots have separated starts and goals.
pub fn warehouse_scenario(columns: usize, rows: usize, robots: usize) -> Scenario {
    let workspace = warehouse_workspace(columns, rows);
    let width = workspace.bounds.max.x;
    let height = workspace.bounds.max.y;
    let beyond_outer_ring = robots > outer_ring_capacity(width, height);
    let places = aisle_places(columns, rows, width, height, beyond_outer_ring);
    let on_rings = robots.min(ring_capacity(width, height));
    let mut starts = start_slots(width, height, on_rings);
    let spare = places.len().saturating_sub(robots);
    starts.extend(places.iter().rev().take((robots - on_rings).min(spare)).copied());
    let robots = starts
        .into_iter()
        .enumerate()
        .map(|(i, start)| Robot {
            id: format!("AMR-{:02}", i + 1),
            start,
            goal: places[i % places.len()],
            radius: 0.3,
            speed: 1.5,
            departure: 0.0,
        })
        .collect();
    Scenario {
        workspace: workspace.into(),
        robots,
        algorithm: Algorithm::Mrpp,
        parameters: Parameters::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_map_has_thirteen_obstacles_and_five_robots() {
        let scenario = paper_scenario();
        assert_eq!(scenario.workspace.obstacles.len(), 13);
        assert_eq!(scenario.robots.len(), 5);
    }

    #[test]
    fn warehouse_has_the_requested_racks_inside_its_bounds() {
        let workspace = warehouse_workspace(25, 20);
        assert_eq!(workspace.obstacles.len(), 500);
        for obstacle in &workspace.obstacles {
            for v in &obstacle.vertices {
                assert!(
                    v.x > 0.0 && v.x < workspace.bounds.max.x && v.y > 0.0 && v.y < workspace.bounds.max.y
                );
            }
        }
    }

    fn min_pairwise_distance(points: &[Point]) -> f64 {
        let mut best = f64::INFINITY;
        for (i, a) in points.iter().enumerate() {
            for b in &points[i + 1..] {
                best = best.min(crate::geometry::distance(*a, *b));
            }
        }
        best
    }

    #[test]
    fn warehouse_starts_and_goals_are_pairwise_a_metre_apart_and_free() {
        for (columns, rows, count) in [(25, 20, 50), (50, 40, 200)] {
            let scenario = warehouse_scenario(columns, rows, count);
            assert_eq!(scenario.robots.len(), count);
            let starts: Vec<Point> = scenario.robots.iter().map(|r| r.start).collect();
            let goals: Vec<Point> = scenario.robots.iter().map(|r| r.goal).collect();
            assert!(min_pairwise_distance(&starts) >= 1.0, "{columns}x{rows}: starts");
            assert!(min_pairwise_distance(&goals) >= 1.0, "{columns}x{rows}: goals");
            let cspace = crate::geometry::ConfigurationSpace::build(&scenario.workspace, 0.3, 32).unwrap();
            for robot in &scenario.robots {
                assert!(
                    cspace.point_is_free(robot.start),
                    "{}: start {:?}",
                    robot.id,
                    robot.start
                );
                assert!(
                    cspace.point_is_free(robot.goal),
                    "{}: goal {:?}",
                    robot.id,
                    robot.goal
                );
            }
        }
    }

    #[test]
    fn clutter_maps_are_repeatable_convex_and_inside_their_bounds() {
        let workspace = clutter_workspace(1000, 7);
        assert_eq!(workspace.obstacles.len(), 1000);
        assert_eq!(workspace.obstacles, clutter_workspace(1000, 7).obstacles);
        assert_ne!(workspace.obstacles, clutter_workspace(1000, 8).obstacles);
        for obstacle in &workspace.obstacles {
            let v = &obstacle.vertices;
            assert!((3..=7).contains(&v.len()));
            for (i, a) in v.iter().enumerate() {
                let (b, c) = (v[(i + 1) % v.len()], v[(i + 2) % v.len()]);
                let turn = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
                assert!(turn > 0.0, "{}: not convex counter-clockwise", obstacle.id);
                assert!(a.x > 2.0 && a.y > 2.0);
                assert!(a.x < workspace.bounds.max.x - 2.0 && a.y < workspace.bounds.max.y - 2.0);
            }
        }
    }

    #[test]
    fn a_warehouse_filled_to_its_capacity_keeps_starts_and_goals_apart() {
        let (width, height) = floor_size(50, 40);
        let ring = ring_capacity(width, height);
        assert!(ring < 2000);
        let capacity = warehouse_robot_capacity(50, 40);
        assert!(
            (1000..=(2000 + ring) / 2).contains(&capacity),
            "2,000 aisle places shared by goals and the starts beyond the rings: {capacity}"
        );
        for (columns, rows) in [(3, 2), (1, 1), (25, 20), (50, 40), (7, 5)] {
            let capacity = warehouse_robot_capacity(columns, rows);
            assert!(capacity >= 1, "{columns}x{rows}");
            let scenario = warehouse_scenario(columns, rows, capacity);
            let starts: Vec<Point> = scenario.robots.iter().map(|r| r.start).collect();
            let goals: Vec<Point> = scenario.robots.iter().map(|r| r.goal).collect();
            assert!(min_pairwise_distance(&starts) >= 1.0, "{columns}x{rows}: starts");
            assert!(min_pairwise_distance(&goals) >= 1.0, "{columns}x{rows}: goals");
            let both: Vec<Point> = starts.iter().chain(&goals).copied().collect();
            assert!(
                min_pairwise_distance(&both) >= 0.9,
                "{columns}x{rows}: starts and goals"
            );
        }
        let capacity = warehouse_robot_capacity(25, 20);
        let over = warehouse_scenario(25, 20, capacity + 1);
        let places: Vec<Point> = over.robots.iter().flat_map(|r| [r.start, r.goal]).collect();
        assert!(
            over.robots.len() <= capacity || min_pairwise_distance(&places) < 0.9,
            "one robot more than the capacity has no separated places"
        );
    }

    #[test]
    fn fleets_within_the_wall_rings_keep_their_first_goals() {
        // The first goals follow the spread aisle sequence, so existing examples stay the same.
        let (width, height) = floor_size(50, 40);
        let scenario = warehouse_scenario(50, 40, 200);
        for (i, robot) in scenario.robots.iter().enumerate() {
            assert_eq!(robot.goal, goal_slot(i, 50, 40, width, height), "robot {i}");
        }
    }

    #[test]
    fn crowded_warehouse_starts_use_the_inner_ring_and_stay_apart() {
        let scenario = warehouse_scenario(3, 2, 30);
        let starts: Vec<Point> = scenario.robots.iter().map(|r| r.start).collect();
        assert!(min_pairwise_distance(&starts) >= 1.0);
    }
}
