//! The scenario document: a workspace, a fleet of robots, the algorithm and its parameters.
//! This is also the body of `POST /v1/plan`; field names are a public contract (snake_case).

use std::borrow::Cow;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use utoipa::openapi::schema::{ArrayBuilder, KnownFormat, ObjectBuilder, SchemaFormat, Type};
use utoipa::openapi::{RefOr, Schema};

use crate::geometry::Point;
use crate::validate::MAX_COORDINATE;

/// Integer fields that accept an integral number written with a fraction (`32.0`), as JSON
/// Schema's `integer` does; `32.5`, negative numbers and values out of range are refused.
pub mod integer {
    use serde::de::{Deserializer, Error, Unexpected, Visitor};

    struct Integral<T>(std::marker::PhantomData<T>);

    impl<T: TryFrom<u64>> Visitor<'_> for Integral<T> {
        type Value = T;

        fn expecting(&self, formatter: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(
                formatter,
                "a non-negative integer of at most {} bits",
                std::mem::size_of::<T>() * 8
            )
        }

        fn visit_u64<E: Error>(self, value: u64) -> Result<T, E> {
            T::try_from(value).map_err(|_| E::invalid_value(Unexpected::Unsigned(value), &self))
        }

        fn visit_i64<E: Error>(self, value: i64) -> Result<T, E> {
            u64::try_from(value)
                .map_err(|_| E::invalid_value(Unexpected::Signed(value), &self))
                .and_then(|value| self.visit_u64(value))
        }

        fn visit_f64<E: Error>(self, value: f64) -> Result<T, E> {
            if value.fract() == 0.0 && (0.0..u64::MAX as f64).contains(&value) {
                self.visit_u64(value as u64)
            } else {
                Err(E::invalid_value(Unexpected::Float(value), &self))
            }
        }
    }

    /// Deserializes an unsigned integer (`u32`, `u64`).
    pub fn deserialize<'de, D: Deserializer<'de>, T: TryFrom<u64>>(deserializer: D) -> Result<T, D::Error> {
        deserializer.deserialize_any(Integral(std::marker::PhantomData))
    }

    /// Deserializes an optional unsigned integer: `null` is `None`.
    pub fn optional<'de, D: Deserializer<'de>, T: TryFrom<u64>>(
        deserializer: D,
    ) -> Result<Option<T>, D::Error> {
        struct Wrapper<T>(T);
        impl<'de, T: TryFrom<u64>> serde::Deserialize<'de> for Wrapper<T> {
            fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
                deserialize(deserializer).map(Wrapper)
            }
        }
        Ok(
            <Option<Wrapper<T>> as serde::Deserialize>::deserialize(deserializer)?
                .map(|Wrapper(value)| value),
        )
    }
}

/// OpenAPI schema (`Point`) of a point of a request: `[x, y]`, metres, each coordinate within
/// ±[`MAX_COORDINATE`].
///
/// Ids and names carry the pattern of what validation accepts ([`is_valid_name`]): no control
/// character and at least one that is not white space in Rust's sense (`char::is_whitespace`),
/// spelled out so every regex engine agrees.
pub struct PointSchema;

/// Whether `name` may be an id or name (robot, obstacle, fleet): it has a character that is not
/// white space and no control character (`char::is_control`: U+0000-U+001F, U+007F-U+009F),
/// which would forge lines in logs, tables and SVG text.
pub fn is_valid_name(name: &str) -> bool {
    !name.trim().is_empty() && !name.chars().any(char::is_control)
}

impl utoipa::PartialSchema for PointSchema {
    fn schema() -> RefOr<Schema> {
        let coordinate = ObjectBuilder::new()
            .schema_type(Type::Number)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double)))
            .minimum(Some(-MAX_COORDINATE))
            .maximum(Some(MAX_COORDINATE));
        ArrayBuilder::new()
            .items(coordinate)
            .min_items(Some(2))
            .max_items(Some(2))
            .description(Some("A point [x, y], metres, each coordinate within ±1000000"))
            .examples([serde_json::json!([0.4, 0.4])])
            .into()
    }
}

impl utoipa::ToSchema for PointSchema {
    fn name() -> Cow<'static, str> {
        Cow::Borrowed("Point")
    }
}

/// Decoding of points from their document form `[x, y]` (exactly two numbers), for
/// `#[serde(deserialize_with = …)]`; errors say `expected [x, y]`. Points are written by
/// nalgebra's own `Serialize`, in the same form.
pub mod point_form {
    use std::fmt;

    use serde::de::{Error, IgnoredAny, SeqAccess, Visitor};
    use serde::{Deserialize, Deserializer};

    use crate::geometry::Point;

    struct PointVisitor;

    impl<'de> Visitor<'de> for PointVisitor {
        type Value = Point;

        fn expecting(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
            formatter.write_str("[x, y]")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Point, A::Error> {
            let x: f64 = seq
                .next_element()?
                .ok_or_else(|| Error::invalid_length(0, &self))?;
            let y: f64 = seq
                .next_element()?
                .ok_or_else(|| Error::invalid_length(1, &self))?;
            let mut length = 2;
            while seq.next_element::<IgnoredAny>()?.is_some() {
                length += 1;
            }
            if length != 2 {
                return Err(Error::invalid_length(length, &self));
            }
            Ok(Point::new(x, y))
        }
    }

    /// One point in document form.
    struct DocumentPoint(Point);

    impl<'de> Deserialize<'de> for DocumentPoint {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            deserializer.deserialize_seq(PointVisitor).map(DocumentPoint)
        }
    }

    /// A point `[x, y]`.
    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Point, D::Error> {
        deserializer.deserialize_seq(PointVisitor)
    }

    /// A list of points `[[x, y], …]`.
    pub fn deserialize_vec<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<Point>, D::Error> {
        let points = Vec::<DocumentPoint>::deserialize(deserializer)?;
        Ok(points.into_iter().map(|point| point.0).collect())
    }
}

/// Axis-aligned rectangle the robots must stay inside (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"min": [0.0, 0.0], "max": [10.0, 9.0]}))]
pub struct Bounds {
    /// Lower left corner; less than `max` on both axes.
    #[schema(value_type = PointSchema)]
    #[serde(deserialize_with = "point_form::deserialize")]
    pub min: Point,
    #[schema(value_type = PointSchema)]
    #[serde(deserialize_with = "point_form::deserialize")]
    pub max: Point,
}

impl From<Bounds> for crate::geometry::polygon::Aabb {
    fn from(bounds: Bounds) -> Self {
        Self {
            min: bounds.min,
            max: bounds.max,
        }
    }
}

/// A static obstacle: a simple polygon, in either orientation, convex or not (metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Unique among the workspace's obstacles; not blank.
    #[schema(
        min_length = 1,
        pattern = "^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\u0000-\\u0020\\u007f-\\u00a0\\u1680\\u2000-\\u200a\\u2028\\u2029\\u202f\\u205f\\u3000][^\\u0000-\\u001f\\u007f-\\u009f]*$"
    )]
    pub id: String,
    /// At least 3 distinct vertices, non-zero area, no self-intersection.
    #[schema(value_type = Vec<PointSchema>, min_items = 3)]
    #[serde(deserialize_with = "point_form::deserialize_vec")]
    pub vertices: Vec<Point>,
}

/// The map: bounds and obstacles. Overlapping or touching obstacles block as their union.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Workspace {
    pub bounds: Bounds,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

impl crate::geometry::ObstacleMap for Workspace {
    fn bounds(&self) -> crate::geometry::polygon::Aabb {
        self.bounds.into()
    }

    fn obstacle_count(&self) -> usize {
        self.obstacles.len()
    }

    fn obstacle(&self, index: usize) -> &[Point] {
        &self.obstacles[index].vertices
    }
}

/// A disc-shaped robot moving at constant speed from `start` to `goal`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"id": "R1", "start": [0.4, 0.4], "goal": [9.5, 8.5], "radius": 0.2, "speed": 1.0}))]
pub struct Robot {
    /// Unique among the request's robots; not blank, at most 200 characters.
    #[schema(
        min_length = 1,
        max_length = 200,
        pattern = "^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\u0000-\\u0020\\u007f-\\u00a0\\u1680\\u2000-\\u200a\\u2028\\u2029\\u202f\\u205f\\u3000][^\\u0000-\\u001f\\u007f-\\u009f]*$"
    )]
    pub id: String,
    /// Inside the workspace bounds (closed) and free of the inflated obstacles.
    #[schema(value_type = PointSchema)]
    #[serde(deserialize_with = "point_form::deserialize")]
    pub start: Point,
    /// Inside the workspace bounds (closed) and free of the inflated obstacles.
    #[schema(value_type = PointSchema)]
    #[serde(deserialize_with = "point_form::deserialize")]
    pub goal: Point,
    /// Disc radius, metres, 0–1000000. Default 0.
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 1e6, default = 0.0)]
    pub radius: f64,
    /// Cruise speed, metres per second, 0.001–1000. Default 1.
    #[serde(default = "default_speed")]
    #[schema(minimum = 0.001, maximum = 1000.0, default = 1.0)]
    pub speed: f64,
    /// Time the robot leaves its start, seconds after the plan's t = 0, 0–1000000; it sits at its
    /// start until then. Default 0 (not written when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    #[schema(minimum = 0.0, maximum = 1e6, default = 0.0)]
    pub departure: f64,
}

impl crate::coordination::prioritized::RobotBody for Robot {
    fn id(&self) -> &str {
        &self.id
    }

    fn radius(&self) -> f64 {
        self.radius
    }

    fn speed(&self) -> f64 {
        self.speed
    }
}

fn is_zero(value: &f64) -> bool {
    *value == 0.0
}

fn default_speed() -> f64 {
    1.0
}

/// The planner to use (Appendix A of the paper).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// Visibility graph + shortest path search (A.3).
    #[default]
    Mrpp,
    /// Central algorithm: detour waypoints around obstacles crossed by the start–goal baseline (A.4).
    Ca,
    /// Optimisation central algorithm: CA on safety-inflated obstacles, clearance-weighted edges (A.5).
    Oca,
}

impl Algorithm {
    pub const ALL: [Algorithm; 3] = [Algorithm::Mrpp, Algorithm::Ca, Algorithm::Oca];

    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Mrpp => "mrpp",
            Algorithm::Ca => "ca",
            Algorithm::Oca => "oca",
        }
    }
}

/// Graph search used on the roadmaps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Search {
    /// Dijkstra's algorithm (the paper's choice).
    Dijkstra,
    /// A* (the default): on the visibility graph with landmark (ALT) bounds prepared with the
    /// cached graph, elsewhere with the Euclidean distance to the goal. Same lengths as Dijkstra,
    /// far fewer expansions (about 4x faster per query on the 2,000-rack warehouse).
    #[default]
    Astar,
}

impl From<Search> for crate::graph::search::Search {
    fn from(search: Search) -> Self {
        match search {
            Search::Dijkstra => Self::Dijkstra,
            Search::Astar => Self::Astar,
        }
    }
}

impl From<&Parameters> for crate::planner::central::CentralSettings {
    fn from(parameters: &Parameters) -> Self {
        Self {
            clearance: parameters.clearance,
            max_refinement_rounds: parameters.max_refinement_rounds,
            search: parameters.search.into(),
        }
    }
}

impl From<&Parameters> for crate::planner::oca::OcaSettings {
    fn from(parameters: &Parameters) -> Self {
        Self {
            central: parameters.into(),
            alpha: parameters.alpha,
            beta: parameters.beta,
        }
    }
}

/// How the robots of a fleet keep clear of each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Coordination {
    /// Sequential space-time reservations: each robot is planned with waits against the
    /// trajectories of those before it; separation is guaranteed.
    #[default]
    Reservations,
    /// The paper's edge-weight adjustment: roadmap edges near earlier robots' paths cost more.
    /// Conflicts are measured and reported, not prevented.
    Penalty,
    /// Independent shortest paths; conflicts are measured and reported.
    None,
    /// Continuous-time conflict-based search (CCBS) on the same roadmaps (with side steps and
    /// wait points in pockets beside the routes): minimises the sum of arrival times, separation
    /// guaranteed; within `ccbs_time_limit_ms`, else every robot is `failed`.
    Ccbs,
}

/// Order in which the robots of a fleet are planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Sequence {
    /// Greedy by algebraic connectivity: next the robot whose plan keeps the team's minimum λ2
    /// highest (MRPP's default); at each step the first 16 remaining robots by longer
    /// straight-line distance, then id, are scored.
    Lambda2,
    /// Input order (CA's and OCA's default).
    Given,
    /// Longest straight-line start–goal distance first.
    LongestFirst,
}

/// Which instants the result's λ2 history holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Lambda2HistoryMode {
    /// Every multiple of `lambda2_step` from 0 to the makespan, and the makespan: a history whose
    /// size follows the plan's duration. `min_lambda2` and the spans below `lambda_min` are
    /// taken over these samples.
    #[default]
    Sampled,
    /// Also every trajectory event of every robot (thousands in a large fleet): exact at each
    /// waypoint and wait, as before this option existed.
    Events,
    /// No history: `lambda2_history` and `relay_suggestions` are empty and `min_lambda2` is null.
    None,
}

/// Tuning parameters. Every field has a default, so `{}` is a valid value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Parameters {
    /// OCA safety distance D_s added to the robot radius when inflating obstacles, metres, ≥ 0.
    /// Default 0.2.
    #[schema(minimum = 0.0, maximum = 1e6)]
    pub safety_distance: f64,
    /// CA/OCA waypoint clearance δ beyond the farthest obstacle vertex, metres, > 0. Default 0.1.
    #[schema(exclusive_minimum = 0.0, maximum = 1e6)]
    pub clearance: f64,
    /// OCA weight of edge length in w = α·d + β/δ, ≥ 0. Default 1.0.
    #[schema(minimum = 0.0)]
    pub alpha: f64,
    /// OCA weight of inverse clearance in w = α·d + β/δ, metres², ≥ 0. Default 0.1.
    #[schema(minimum = 0.0)]
    pub beta: f64,
    /// Number of straight segments that approximate a full circle when obstacles are inflated
    /// (round joins, circumscribed), 4–1024. Default 32.
    #[schema(minimum = 4, maximum = 1024)]
    #[serde(deserialize_with = "integer::deserialize")]
    pub arc_segments: u32,
    /// Graph search on the roadmap. Default `astar` (same lengths as `dijkstra`, the paper's choice).
    pub search: Search,
    /// CA/OCA completion: maximum rounds of adding waypoints for obstacles that block candidate
    /// edges before falling back to the visibility graph, 0–64. Default 8.
    #[schema(minimum = 0, maximum = 64)]
    #[serde(deserialize_with = "integer::deserialize")]
    pub max_refinement_rounds: u32,
    /// How robots keep clear of each other. Default `reservations`.
    pub coordination: Coordination,
    /// Extra gap required between two robots' discs beyond the sum of their radii, metres, ≥ 0.
    /// Default 0.1.
    #[schema(minimum = 0.0, maximum = 1e6)]
    pub separation_margin: f64,
    /// Reservations: how many times planning restarts with the robots that could not be planned
    /// moved to the front, 0–1000. Default 8.
    #[schema(minimum = 0, maximum = 1000)]
    #[serde(deserialize_with = "integer::deserialize")]
    pub max_restarts: u32,
    /// Planning order; `null` (default) means `lambda2` for MRPP and `given` for CA and OCA.
    pub sequence: Option<Sequence>,
    /// Two robots communicate when their centres are at most this far apart, metres, > 0.
    /// Default 5.0.
    #[schema(exclusive_minimum = 0.0, maximum = 2828427.1247461904)]
    pub communication_range: f64,
    /// λ2 threshold below which the team counts as poorly connected, ≥ 0. Default 0.5.
    #[schema(minimum = 0.0, maximum = 1e6)]
    pub lambda_min: f64,
    /// λ2 history sampling step, seconds, > 0. Default 0.5.
    #[schema(minimum = 0.001, maximum = 1e6)]
    pub lambda2_step: f64,
    /// Which instants the λ2 history holds: `sampled` (default: every `lambda2_step`),
    /// `events` (also every trajectory event) or `none`.
    pub lambda2_history: Lambda2HistoryMode,
    /// Penalty mode: relative extra cost of a roadmap edge per earlier robot whose path passes
    /// within separation distance of it, ≥ 0. Default 1.0.
    #[schema(minimum = 0.0, maximum = 1e6)]
    pub penalty_weight: f64,
    /// Reservations: bound on space-time search expansions per robot, 1–10,000,000.
    /// Default 1,000,000.
    #[schema(minimum = 1, maximum = 10000000)]
    #[serde(deserialize_with = "integer::deserialize")]
    pub max_expansions: u32,
    /// CCBS: wall-clock budget of the conflict-based search, milliseconds, 1–60,000 (also bounded
    /// by the request deadline). Default 200.
    #[schema(minimum = 1, maximum = 60000)]
    #[serde(deserialize_with = "integer::deserialize")]
    pub ccbs_time_limit_ms: u32,
}

impl Default for Parameters {
    fn default() -> Self {
        Self {
            safety_distance: 0.2,
            clearance: 0.1,
            alpha: 1.0,
            beta: 0.1,
            arc_segments: 32,
            search: Search::Astar,
            max_refinement_rounds: 8,
            coordination: Coordination::Reservations,
            separation_margin: 0.1,
            max_restarts: 8,
            sequence: None,
            communication_range: 5.0,
            lambda_min: 0.5,
            lambda2_step: 0.5,
            lambda2_history: Lambda2HistoryMode::Sampled,
            penalty_weight: 1.0,
            max_expansions: 1_000_000,
            ccbs_time_limit_ms: 200,
        }
    }
}

impl Parameters {
    /// The planning order used for `algorithm`: the explicit `sequence`, else λ2 for MRPP and the
    /// input order for CA and OCA.
    pub fn sequence_for(&self, algorithm: Algorithm) -> Sequence {
        self.sequence.unwrap_or(match algorithm {
            Algorithm::Mrpp => Sequence::Lambda2,
            Algorithm::Ca | Algorithm::Oca => Sequence::Given,
        })
    }
}

/// A complete planning request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    // Shared, so that planning a registered map's scenario does not copy the map.
    #[schema(value_type = Workspace)]
    pub workspace: Arc<Workspace>,
    /// At least one robot (a server also caps the number: `FLEETPLAN_MAX_ROBOTS`).
    #[schema(min_items = 1)]
    pub robots: Vec<Robot>,
    #[serde(default)]
    pub algorithm: Algorithm,
    #[serde(default)]
    pub parameters: Parameters,
}
