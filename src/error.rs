//! Error types of the core. The HTTP layer maps them to problem+json once, in `api/`.

use std::fmt;

use nalgebra::Point2;

/// A number as messages print it: the shortest text that reads back as the same `f64`, in
/// exponent form when the plain form would be long (`1e308`, `2.5e-9`, not 309 digits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Number(pub f64);

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = self.0;
        let magnitude = value.abs();
        if value.is_finite() && value != 0.0 && !(1e-4..1e16).contains(&magnitude) {
            write!(f, "{value:e}")
        } else {
            write!(f, "{value}")
        }
    }
}

/// A point as messages print it, in the document's own form: `[x, y]` (a `geometry::Point`,
/// named by its nalgebra type so that this foundation module needs no geometry).
pub fn format_point(point: Point2<f64>) -> String {
    format!("[{}, {}]", Number(point.x), Number(point.y))
}

/// One step of a path into the scenario document: an object key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FieldSegment {
    Key(String),
    Index(usize),
}

/// Location of a field in the scenario document, e.g. `workspace.obstacles[3].vertices`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FieldPath(pub Vec<FieldSegment>);

impl FieldPath {
    pub fn root() -> Self {
        Self(Vec::new())
    }

    /// This path extended by an object key.
    pub fn key(&self, key: &str) -> Self {
        let mut segments = self.0.clone();
        segments.push(FieldSegment::Key(key.to_owned()));
        Self(segments)
    }

    /// This path extended by an array index.
    pub fn index(&self, index: usize) -> Self {
        let mut segments = self.0.clone();
        segments.push(FieldSegment::Index(index));
        Self(segments)
    }

    /// RFC 6901 JSON pointer of the field, e.g. `/workspace/obstacles/3/vertices`.
    pub fn json_pointer(&self) -> String {
        let mut pointer = String::new();
        for segment in &self.0 {
            pointer.push('/');
            match segment {
                FieldSegment::Key(key) => pointer.push_str(&key.replace('~', "~0").replace('/', "~1")),
                FieldSegment::Index(index) => pointer.push_str(&index.to_string()),
            }
        }
        pointer
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(document)");
        }
        for (position, segment) in self.0.iter().enumerate() {
            match segment {
                FieldSegment::Key(key) if position == 0 => write!(f, "{key}")?,
                FieldSegment::Key(key) => write!(f, ".{key}")?,
                FieldSegment::Index(index) => write!(f, "[{index}]")?,
            }
        }
        Ok(())
    }
}

/// A scenario that cannot be planned as given; `field` names the offending input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct InvalidInput {
    pub field: FieldPath,
    pub message: String,
}

impl InvalidInput {
    pub fn new(field: FieldPath, message: impl Into<String>) -> Self {
        Self {
            field,
            message: message.into(),
        }
    }
}

/// Why a whole planning request failed. A robot whose goal is unreachable is not an error: it is
/// reported per robot in the result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error(transparent)]
    Invalid(#[from] InvalidInput),
    /// The configuration space could not be computed from what was given.
    #[error("geometry failure: {0}")]
    Geometry(#[from] GeometryError),
    /// Planning did not finish before its [`crate::deadline::Deadline`].
    #[error("planning did not finish before its deadline")]
    DeadlineExceeded,
    /// The work would need more memory than the request's budget allows.
    #[error(transparent)]
    LimitExceeded(#[from] LimitError),
}

/// Why a configuration space or a trajectory could not be built from values that passed (or
/// skipped) the documents' validation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// An inflation distance (metres) that is negative or not finite.
    #[error("inflation must be a finite distance of at least 0 m, got {inflation}")]
    Inflation { inflation: f64 },
    /// A number of segments per full circle for round joins outside `range` (the scenario's
    /// validation names the request field; this is the geometry's own check).
    #[error("arc segments must be between {} and {}, got {arc_segments}", range.start(), range.end())]
    ArcSegments {
        arc_segments: u32,
        range: std::ops::RangeInclusive<u32>,
    },
    /// A bounds corner beyond `limit` metres from the origin, or not finite.
    #[error("bounds must be finite and within ±{limit} m")]
    BoundsOutOfRange { limit: f64 },
    /// Vertex `vertex` of obstacle `obstacle` (indices) beyond `limit` metres, or not finite.
    #[error("obstacle {obstacle} vertex {vertex} must be finite and within ±{limit} m")]
    VertexOutOfRange {
        obstacle: usize,
        vertex: usize,
        limit: f64,
    },
    /// A scheduled trajectory without points, or with times going back.
    #[error("the scheduled trajectory is empty or out of order")]
    TrajectoryOutOfOrder,
}

/// Which stage of a request outgrew its memory budget.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LimitError {
    /// `stage` would need `needed_mib` MiB, more than the request's `budget_mib`.
    #[error("{stage} would need about {needed_mib} MiB, more than this request's memory budget of {budget_mib} MiB")]
    Memory {
        stage: &'static str,
        needed_mib: u64,
        budget_mib: u64,
    },
    /// The visibility graph found more than `max_edges` edges.
    #[error(
        "the visibility graph grew past {max_edges} edges, more than this request's memory budget allows"
    )]
    VisibilityEdges { max_edges: usize },
    /// The partial unions of the inflated obstacles held more than `max_points` points at once.
    #[error("the union of the inflated obstacles grew past {max_points} points, more than this request's memory budget allows")]
    UnionPoints { max_points: usize },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_compactly_and_read_back() {
        assert_eq!(Number(1e308).to_string(), "1e308");
        assert_eq!(Number(-2.5e-9).to_string(), "-2.5e-9");
        assert_eq!(Number(0.2).to_string(), "0.2");
        assert_eq!(Number(1_000_000.0).to_string(), "1000000");
        assert_eq!(Number(0.0).to_string(), "0");
        assert_eq!(Number(f64::NAN).to_string(), "NaN");
        for value in [1e308, 1.234_567_890_123_4e-300, 3.0e16, 0.1 + 0.2] {
            assert_eq!(Number(value).to_string().parse::<f64>().unwrap(), value);
        }
        assert_eq!(format_point(Point2::new(5.0, 1e20)), "[5, 1e20]");
    }
}
