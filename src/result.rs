//! The result document returned by the planners (and later by `POST /v1/plan`).
//! Field names are a public contract.

use serde::{Deserialize, Serialize};

use crate::geometry::Point;
use crate::scenario::Algorithm;

/// Outcome of one robot's planning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobotStatus {
    /// A collision-free path was found.
    Planned,
    /// No path connects start and goal in the configuration space.
    Unreachable,
}

/// A timed point of a trajectory: position (metres) at time `t` (seconds from departure).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    pub t: f64,
    pub x: f64,
    pub y: f64,
}

/// Size of the roadmap a robot was planned on (including its start and goal).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GraphSize {
    pub vertices: usize,
    pub edges: usize,
}

/// The plan of one robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotPlan {
    pub id: String,
    pub status: RobotStatus,
    /// Path corners from start to goal (metres); empty when unreachable.
    pub waypoints: Vec<Point>,
    /// Euclidean path length, metres (0 when unreachable).
    pub length: f64,
    /// Smallest distance from the path to an original (uninflated) obstacle, metres; `null` when the
    /// map has no obstacles or the robot is unreachable.
    pub min_clearance: Option<f64>,
    /// Time of arrival at the goal, seconds after departure; `null` when unreachable.
    pub arrival_time: Option<f64>,
    /// Timed trajectory: one point per waypoint.
    pub trajectory: Vec<TrajectoryPoint>,
    /// Roadmap the path was searched on.
    pub graph: GraphSize,
    /// CA/OCA: rounds of waypoint refinement needed beyond the first (0 for MRPP).
    pub refinement_rounds: u32,
    /// CA/OCA: true when the reduced graph found no path and the visibility graph was used.
    pub fallback: bool,
    /// CA/OCA: the candidate detour waypoints that were generated (for drawing); empty for MRPP.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub candidate_waypoints: Vec<Point>,
    /// Why the robot is unreachable, when it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// Fleet totals over the planned robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Sum of planned path lengths, metres.
    pub total_length: f64,
    /// Mean planned path length, metres (0 when nothing was planned).
    pub average_length: f64,
    pub planned: usize,
    pub unreachable: usize,
}

/// Wall-clock time spent, milliseconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Configuration space (inflation and union) and roadmap construction.
    pub graph_build: f64,
    /// Path searches, all robots.
    pub search: f64,
}

/// The result of planning a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    pub algorithm: Algorithm,
    pub robots: Vec<RobotPlan>,
    pub summary: Summary,
    pub timings_ms: Timings,
}
