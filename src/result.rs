//! The result document returned by the planners (and later by `POST /v1/plan`).
//! Field names are a public contract.

use serde::{Deserialize, Serialize};

use crate::geometry::Point;
use crate::scenario::{Algorithm, Coordination};

/// Outcome of one robot's planning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum RobotStatus {
    /// A collision-free path was found.
    Planned,
    /// No path connects start and goal in the configuration space; the robot stays at its start.
    Unreachable,
    /// Reservations: no plan keeps clear of the other robots (after the restarts); the robot stays
    /// parked at its start, where the others avoid it.
    Failed,
}

/// A timed point of a trajectory: position (metres) at time `t` (seconds from the plan's t = 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct TrajectoryPoint {
    pub t: f64,
    pub x: f64,
    pub y: f64,
}

/// Size of the roadmap a robot was planned on (including its start and goal).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct GraphSize {
    pub vertices: usize,
    pub edges: usize,
}

impl From<crate::graph::GraphSize> for GraphSize {
    fn from(size: crate::graph::GraphSize) -> Self {
        Self {
            vertices: size.vertices,
            edges: size.edges,
        }
    }
}

/// The obstacles as a group of robots saw them: inflated by the distance their centres kept
/// (the configuration space they were planned in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ConfigurationSpaceOutline {
    /// Inflation, metres: the robots' radius, plus OCA's `safety_distance` for the robots whose
    /// route kept it (not for those that fell back to their radius space and leave the safety one).
    pub inflation: f64,
    /// Ids of the robots planned in this space, in the scenario's order.
    pub robots: Vec<String>,
    /// Boundary rings of the inflated obstacles (overlapping ones merged into one outline),
    /// each a closed polyline of corners, metres, its first corner not repeated at the end;
    /// obstacle material lies to the left of each ring (holes in merged obstacles run clockwise).
    #[schema(value_type = Vec<Vec<[f64; 2]>>)]
    pub rings: Vec<Vec<Point>>,
}

/// The plan of one robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct RobotPlan {
    pub id: String,
    pub status: RobotStatus,
    /// Path corners from start to goal (metres); empty when unreachable or failed.
    #[schema(value_type = Vec<[f64; 2]>)]
    pub waypoints: Vec<Point>,
    /// Euclidean path length, metres (0 when unreachable or failed).
    pub length: f64,
    /// Smallest distance from the path to an original (uninflated) obstacle, metres; `null` when the
    /// map has no obstacles or the robot is unreachable.
    pub min_clearance: Option<f64>,
    /// Seconds after t = 0 at which the robot may leave its start (the scenario's `departure`).
    pub departure: f64,
    /// Time of arrival at the goal, seconds after the plan's t = 0 (departure, travel and waits);
    /// `null` when unreachable or failed.
    pub arrival_time: Option<f64>,
    /// Time spent waiting between departure and arrival, seconds; `null` when not planned.
    pub wait_time: Option<f64>,
    /// Timed trajectory: a point at every waypoint and at each wait's start and end, from the
    /// departure (t = `departure`) to the arrival; a robot not planned has its start at t = 0.
    /// Before its first point a robot is at its start, after its last at its last point.
    pub trajectory: Vec<TrajectoryPoint>,
    /// Roadmap the path was searched on.
    pub graph: GraphSize,
    /// CA/OCA: rounds of waypoint refinement needed beyond the first (0 for MRPP).
    pub refinement_rounds: u32,
    /// CA/OCA: true when the reduced graph found no path and the visibility graph was used.
    pub fallback: bool,
    /// CA/OCA: the candidate detour waypoints that were generated (for drawing); empty for MRPP.
    #[serde(default)]
    #[schema(value_type = Vec<[f64; 2]>, required = true)]
    pub candidate_waypoints: Vec<Point>,
    /// Why the robot is unreachable, when it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// `reservations` and `ccbs`: which coordination solver placed this planned robot
    /// (`prioritized`, or `ccbs` also when `reservations` fell back to it for the robots that
    /// prioritized planning could not place); omitted otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<Solver>,
}

/// The coordination solver that placed a robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// Sequential space-time reservations (prioritized planning).
    Prioritized,
    /// Continuous-time conflict-based search.
    Ccbs,
}

/// Two robots closer than their radii plus the separation margin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Conflict {
    /// Ids of the two robots.
    pub robots: [String; 2],
    /// A time of their closest approach, seconds.
    pub t: f64,
    /// Gap between their discs then (centre distance − both radii), metres; negative when they
    /// overlap.
    pub separation: f64,
    /// The gap that was required (`separation_margin`), metres.
    pub required: f64,
}

/// Fleet totals.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Summary {
    /// Sum of planned path lengths, metres.
    pub total_length: f64,
    /// Mean planned path length, metres (0 when nothing was planned).
    pub average_length: f64,
    pub planned: usize,
    pub unreachable: usize,
    pub failed: usize,
    /// Latest arrival of a planned robot, seconds (0 when nothing was planned).
    pub makespan: f64,
    /// Sum of the planned robots' arrival times, seconds.
    pub sum_of_arrival_times: f64,
    /// Robot ids in the order they were planned (input order for `coordination: none`).
    pub sequence: Vec<String>,
    /// Reservations: times planning started over with a failing robot moved to the front.
    pub restarts: u32,
    /// Smallest gap between any two robots' discs at any instant (centre distance − both radii),
    /// metres, measured in continuous time over the returned trajectories (robots not planned
    /// count at their starts); `null` with fewer than two robots.
    pub min_separation: Option<f64>,
    /// Robot pairs whose gap falls below `separation_margin`, each at its closest approach. Empty
    /// for `reservations` and `ccbs` (up to rounding); measured, not prevented, for `penalty` and
    /// `none`.
    pub conflicts: Vec<Conflict>,
    /// What the coordination mode optimised: `sum_of_arrival_times` for `ccbs`.
    #[serde(default)]
    pub objective: Objective,
    /// `ccbs`, or `reservations` when it fell back to CCBS for robots prioritized planning could
    /// not place: what the conflict-based search did (also when it failed); `null` otherwise.
    #[serde(default)]
    pub ccbs: Option<CcbsSummary>,
}

/// What a coordination mode optimises.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// `reservations`: each robot's earliest arrival given the robots planned before it, on its
    /// corridor or detour region (on its whole roadmap within a factor 1.5, see the README).
    #[default]
    SequentialEarliestArrival,
    /// `ccbs`: the sum of all robots' arrival times, over the whole fleet at once.
    SumOfArrivalTimes,
    /// `penalty` and `none`: each robot's own shortest (penalised) path, not coordinated in time.
    IndividualShortestPaths,
}

/// Statistics of a continuous-time conflict-based search.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct CcbsSummary {
    /// High-level nodes expanded (constraint sets whose plans were checked for conflicts).
    pub expansions: usize,
    /// High-level nodes generated, the root included.
    pub generated: usize,
    /// Single-robot space-time (SIPP) searches run.
    pub low_level_searches: usize,
    /// Wall-clock time of the search, milliseconds.
    pub time_ms: f64,
    /// Robots the search planned together (for `reservations`: the robots prioritized planning
    /// could not place and those whose plans come near their routes; 0 when it did not run).
    pub group_size: usize,
    /// How the search tree that answered split its conflicts: `against_actions` (the paper's
    /// split: the least sum of arrival times on these roadmaps) or `against_plans` (tried after
    /// 1,000 expansions or half of `ccbs_time_limit_ms`: each constraint keeps a robot out of the other's whole planned passage;
    /// conflict-free, but the sum of arrival times is not proven least). On a failure, the tree
    /// searched last.
    pub splitting: CcbsSplitting,
}

/// How a conflict-based search split its conflicts (see [`CcbsSummary::splitting`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CcbsSplitting {
    /// Against the other robot's conflicting action.
    #[default]
    AgainstActions,
    /// Against the other robot's whole plan.
    AgainstPlans,
}

/// λ2 of the communication graph at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Lambda2Point {
    /// Seconds.
    pub t: f64,
    pub lambda2: f64,
    /// Connected components of the communication graph.
    pub components: usize,
}

/// A closed time span, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct TimeSpan {
    pub start: f64,
    pub end: f64,
}

/// Where a relay link would help most while the team's communication graph is split (Appendix
/// A.3 iv): the robot pair across components whose link maximises λ2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct RelaySuggestion {
    /// First instant of the split, seconds.
    pub t: f64,
    /// Ids of the two robots to link.
    pub robots: [String; 2],
    /// Distance between them then, metres.
    pub gap: f64,
    /// λ2 with that link added.
    pub lambda2_with_link: f64,
}

/// Wall-clock time spent, milliseconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Timings {
    /// Configuration space (inflation and union) and roadmap construction.
    pub graph_build: f64,
    /// Path searches, all robots.
    pub search: f64,
    /// Coordination: space-time reservations or penalty re-planning, sequencing, and the
    /// separation and λ2 measurements.
    pub coordination: f64,
}

/// The result of planning a scenario.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PlanResult {
    pub algorithm: Algorithm,
    pub coordination: Coordination,
    pub robots: Vec<RobotPlan>,
    pub summary: Summary,
    /// λ2 at every trajectory event and every `lambda2_step` seconds until the last arrival;
    /// empty with fewer than two robots.
    pub lambda2_history: Vec<Lambda2Point>,
    /// Smallest λ2 in the history; `null` with fewer than two robots.
    pub min_lambda2: Option<f64>,
    /// Time spans (between samples) in which λ2 < `lambda_min`.
    pub lambda2_below_minimum: Vec<TimeSpan>,
    /// One suggestion per span in which the communication graph is split.
    pub relay_suggestions: Vec<RelaySuggestion>,
    pub timings_ms: Timings,
}
