//! The paper's coordination by edge-weight adjustment (Appendix A.3, "Edge weight adjustment"):
//! robots are planned in sequence on their roadmaps, and an edge costs more for every robot
//! planned earlier whose path passes within separation distance of it. Paths are timed without
//! waits, so robots may still meet; the conflicts are measured and reported, not prevented.

use super::fleet::{Coordinated, FleetRun, RobotRoadmap};
use crate::coordination::history::lambda2_history;
use crate::coordination::motion::{Motion, TimedPoint};
use crate::coordination::sipp::TimedPlan;
use crate::deadline::Deadline;
use crate::error::PlanError;
use crate::geometry::cspace::segment_distance;
use crate::geometry::{distance, Point};
use crate::graph::search::{search_graph, Search};
use crate::graph::SpatialGraph;
use crate::scenario::{Robot, Scenario, Sequence};

/// A path planned earlier: its corners, the robot's radius and the path's bounding box.
#[derive(Debug, Clone)]
struct EarlierPath {
    corners: Vec<Point>,
    radius: f64,
    min: Point,
    max: Point,
}

impl EarlierPath {
    fn new(corners: Vec<Point>, radius: f64) -> Self {
        let mut min = Point::new(f64::INFINITY, f64::INFINITY);
        let mut max = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for corner in &corners {
            min = Point::new(min.x.min(corner.x), min.y.min(corner.y));
            max = Point::new(max.x.max(corner.x), max.y.max(corner.y));
        }
        Self {
            corners,
            radius,
            min,
            max,
        }
    }

    /// Does the segment [a, b] come within `reach` metres of this path?
    fn passes_near(&self, a: Point, b: Point, reach: f64) -> bool {
        let outside = a.x.max(b.x) < self.min.x - reach
            || a.x.min(b.x) > self.max.x + reach
            || a.y.max(b.y) < self.min.y - reach
            || a.y.min(b.y) > self.max.y + reach;
        if outside {
            return false;
        }
        match self.corners.as_slice() {
            [only] => segment_distance(a, b, *only, *only) < reach,
            corners => corners
                .windows(2)
                .any(|pair| segment_distance(a, b, pair[0], pair[1]) < reach),
        }
    }
}

/// A robot's roadmap with edge costs raised near the paths of robots planned before it:
/// cost × (1 + `weight` × number of earlier paths within r + r_j + margin of the edge).
#[derive(Debug)]
struct PenalisedRoadmap<'a> {
    roadmap: &'a dyn SpatialGraph,
    earlier: &'a [EarlierPath],
    radius: f64,
    margin: f64,
    weight: f64,
}

impl SpatialGraph for PenalisedRoadmap<'_> {
    fn vertex_count(&self) -> usize {
        self.roadmap.vertex_count()
    }

    fn point(&self, vertex: usize) -> Point {
        self.roadmap.point(vertex)
    }

    fn for_each_neighbour<F: FnMut(usize, f64)>(&self, vertex: usize, mut visit: F) {
        let from = self.roadmap.point(vertex);
        let mut neighbours = Vec::new();
        self.roadmap.neighbours_into(vertex, &mut neighbours);
        for (neighbour, cost) in neighbours {
            let to = self.roadmap.point(neighbour);
            let crowding = self
                .earlier
                .iter()
                .filter(|path| path.passes_near(from, to, self.radius + path.radius + self.margin))
                .count();
            visit(neighbour, cost * (1.0 + self.weight * crowding as f64));
        }
    }

    fn neighbours_into(&self, vertex: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        self.for_each_neighbour(vertex, |neighbour, cost| out.push((neighbour, cost)));
    }
}

/// Plans the fleet in the scenario's sequence with penalised edge costs; robots without a
/// roadmap (unreachable) keep their independent outcome.
pub fn penalise(
    scenario: &Scenario,
    roadmaps: &[Option<RobotRoadmap<'_>>],
    deadline: &Deadline,
) -> Result<FleetRun, PlanError> {
    let robots = &scenario.robots;
    let mut run = FleetRun::independent(robots.len());
    run.sequence.clear();
    let mut earlier: Vec<EarlierPath> = Vec::new();
    let mut motions: Vec<Option<Motion>> = vec![None; robots.len()];
    let mut remaining: Vec<usize> = (0..robots.len()).filter(|&i| roadmaps[i].is_some()).collect();
    let sequence = scenario.parameters.sequence_for(scenario.algorithm);
    if sequence == Sequence::LongestFirst {
        remaining.sort_by(|&a, &b| {
            straight_line(&robots[b])
                .total_cmp(&straight_line(&robots[a]))
                .then(robots[a].id.cmp(&robots[b].id))
        });
    }
    while !remaining.is_empty() {
        if deadline.is_expired() {
            return Err(PlanError::DeadlineExceeded);
        }
        let position = if sequence == Sequence::Lambda2 {
            best_by_lambda2(scenario, roadmaps, &earlier, &motions, &remaining)
        } else {
            0
        };
        let index = remaining.remove(position);
        run.sequence.push(index);
        let roadmap = roadmaps[index]
            .as_ref()
            .expect("only robots with a roadmap remain");
        match penalised_plan(scenario, index, roadmap, &earlier) {
            Some(plan) => {
                let corners = plan.motion.points().iter().map(|p| p.point).collect();
                earlier.push(EarlierPath::new(corners, robots[index].radius));
                motions[index] = Some(plan.motion.clone());
                run.robots[index] = Coordinated::Timed(plan);
            }
            None => {
                run.robots[index] =
                    Coordinated::Failed("no path on the penalised roadmap joins start and goal".to_owned())
            }
        }
    }
    Ok(run)
}

/// The cheapest path of robot `index` on its penalised roadmap, timed from its departure.
fn penalised_plan(
    scenario: &Scenario,
    index: usize,
    roadmap: &RobotRoadmap,
    earlier: &[EarlierPath],
) -> Option<TimedPlan> {
    let robot = &scenario.robots[index];
    let parameters = &scenario.parameters;
    let graph = PenalisedRoadmap {
        roadmap: roadmap.graph(),
        earlier,
        radius: robot.radius,
        margin: parameters.separation_margin,
        weight: parameters.penalty_weight,
    };
    let search = Search::from(parameters.search);
    let heuristic = match search {
        Search::Dijkstra => 0.0,
        Search::Astar => roadmap.cost_per_metre,
    };
    let found = search_graph(&graph, roadmap.start, roadmap.goal, search, heuristic)?;
    Some(timed_without_waits(robot, roadmap.graph(), found.vertices))
}

/// The path through `vertices` driven at the robot's speed from its departure, never waiting.
fn timed_without_waits(robot: &Robot, roadmap: &dyn SpatialGraph, vertices: Vec<usize>) -> TimedPlan {
    let mut t = robot.departure;
    let mut length = 0.0;
    let mut points: Vec<TimedPoint> = Vec::with_capacity(vertices.len());
    for &vertex in &vertices {
        let point = roadmap.point(vertex);
        if let Some(previous) = points.last() {
            let step = distance(previous.point, point);
            length += step;
            t += step / robot.speed;
        }
        points.push(TimedPoint { t, point });
    }
    let motion = Motion::new(points).unwrap_or_else(|| Motion::parked(robot.start));
    TimedPlan {
        arrival_time: motion.end_time().max(robot.departure),
        motion,
        vertices,
        wait_time: 0.0,
        length,
    }
}

fn straight_line(robot: &Robot) -> f64 {
    distance(robot.start, robot.goal)
}

/// Position in `remaining` of the robot whose penalised plan keeps the team's minimum λ2 highest
/// (robots not yet planned at their starts); ties by longer straight line, then id.
fn best_by_lambda2(
    scenario: &Scenario,
    roadmaps: &[Option<RobotRoadmap<'_>>],
    earlier: &[EarlierPath],
    motions: &[Option<Motion>],
    remaining: &[usize],
) -> usize {
    let robots = &scenario.robots;
    let parameters = &scenario.parameters;
    let parked: Vec<Motion> = robots.iter().map(|robot| Motion::parked(robot.start)).collect();
    let mut best: Option<(usize, f64)> = None;
    for (position, &index) in remaining.iter().enumerate() {
        let roadmap = roadmaps[index]
            .as_ref()
            .expect("only robots with a roadmap remain");
        let score = match penalised_plan(scenario, index, roadmap, earlier) {
            Some(plan) => {
                let team: Vec<&Motion> = (0..robots.len())
                    .map(|i| {
                        if i == index {
                            &plan.motion
                        } else {
                            motions[i].as_ref().unwrap_or(&parked[i])
                        }
                    })
                    .collect();
                let step = parameters.lambda2_step;
                lambda2_history(&team, parameters.communication_range, step, 0.0).min_lambda2
            }
            None => f64::NEG_INFINITY,
        };
        let better = best.is_none_or(|(current, current_score)| {
            let (candidate, incumbent) = (&robots[index], &robots[remaining[current]]);
            score > current_score + 1e-12
                || ((score - current_score).abs() <= 1e-12
                    && straight_line(candidate)
                        .total_cmp(&straight_line(incumbent))
                        .then(incumbent.id.cmp(&candidate.id))
                        .is_gt())
        });
        if better {
            best = Some((position, score));
        }
    }
    best.map_or(0, |(position, _)| position)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::graph::Roadmap;
    use crate::planner::fleet::RoadmapBase;

    /// Two parallel lanes, y = 0 and y = 1, joined at both ends.
    fn two_lanes() -> RobotRoadmap<'static> {
        let points = vec![
            p(0.0, 0.0),
            p(10.0, 0.0),
            p(0.0, 1.0),
            p(10.0, 1.0),
            p(-1.0, 0.5),
            p(11.0, 0.5),
        ];
        let mut roadmap = Roadmap::new(points);
        for (a, b) in [(0, 1), (2, 3), (4, 0), (4, 2), (1, 5), (3, 5)] {
            let length = distance(roadmap.point(a), roadmap.point(b));
            roadmap.add_edge(a, b, length);
        }
        RobotRoadmap {
            base: RoadmapBase::Owned(roadmap),
            start: 4,
            goal: 5,
            cost_per_metre: 1.0,
        }
    }

    #[test]
    fn a_lane_used_earlier_costs_more_and_the_next_robot_takes_the_other() {
        let roadmap = two_lanes();
        let earlier = [EarlierPath::new(
            vec![p(-1.0, 0.5), p(0.0, 0.0), p(10.0, 0.0), p(11.0, 0.5)],
            0.3,
        )];
        let graph = PenalisedRoadmap {
            roadmap: roadmap.graph(),
            earlier: &earlier,
            radius: 0.3,
            margin: 0.1,
            weight: 1.0,
        };
        let mut lower_lane = 0.0;
        graph.for_each_neighbour(0, |neighbour, cost| {
            if neighbour == 1 {
                lower_lane = cost;
            }
        });
        assert_eq!(lower_lane, 20.0, "one earlier path nearby doubles the cost");
        let path = search_graph(&graph, 4, 5, Search::Dijkstra, 0.0).unwrap();
        assert_eq!(path.vertices, vec![4, 2, 3, 5]);
    }

    #[test]
    fn timing_without_waits_starts_at_the_departure() {
        let roadmap = two_lanes();
        let robot = Robot {
            id: "R".into(),
            start: p(-1.0, 0.5),
            goal: p(11.0, 0.5),
            radius: 0.3,
            speed: 2.0,
            departure: 3.0,
        };
        let plan = timed_without_waits(&robot, roadmap.graph(), vec![4, 0, 1, 5]);
        let expected = 10.0 + 2.0 * 1.25f64.sqrt();
        assert!((plan.length - expected).abs() < 1e-12);
        assert!((plan.arrival_time - (3.0 + expected / 2.0)).abs() < 1e-12);
        assert_eq!(plan.motion.points()[0].t, 3.0);
        assert_eq!(plan.wait_time, 0.0);
    }
}
