//! Built-in sample scenarios: the paper-like 10 m × 9 m map and rack-grid warehouses. They back the
//! files in `examples/`, the benches and the tests.

use crate::geometry::Point;
use crate::scenario::{Algorithm, Bounds, Obstacle, Parameters, Robot, Scenario, Workspace};

fn pt(x: f64, y: f64) -> Point {
    Point::new(x, y)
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
        },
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
    let width = 2.0 * MARGIN + (columns.max(1) - 1) as f64 * PITCH.0 + RACK.0;
    let height = 2.0 * MARGIN + (rows.max(1) - 1) as f64 * PITCH.1 + RACK.1;
    Workspace {
        bounds: Bounds {
            min: pt(0.0, 0.0),
            max: pt(width, height),
        },
        obstacles,
    }
}

/// A warehouse scenario with `columns` × `rows` racks and `robots` robots (radius 0.3 m, 1.5 m/s)
/// that travel from the loading margin at the bottom into aisles spread over the floor.
pub fn warehouse_scenario(columns: usize, rows: usize, robots: usize) -> Scenario {
    let workspace = warehouse_workspace(columns, rows);
    let width = workspace.bounds.max.x;
    let height = workspace.bounds.max.y;
    let robots = (0..robots)
        .map(|i| {
            let start_x = 1.0 + (i as f64 * 1.3) % (width - 2.0);
            let aisle = (i * 7 + 3) % columns.max(1);
            let level = (i * 5 + 1) % rows.max(1);
            let goal_x = MARGIN + aisle as f64 * PITCH.0 + RACK.0 + (PITCH.0 - RACK.0) / 2.0;
            let goal_y = (MARGIN + level as f64 * PITCH.1 + RACK.1 / 2.0).min(height - 1.0);
            Robot {
                id: format!("AMR-{:02}", i + 1),
                start: pt(start_x, 1.0),
                goal: pt(goal_x.min(width - 1.0), goal_y),
                radius: 0.3,
                speed: 1.5,
                departure: 0.0,
            }
        })
        .collect();
    Scenario {
        workspace,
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
}
