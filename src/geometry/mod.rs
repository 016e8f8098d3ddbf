//! Planar geometry: exact predicates, obstacle rings and the configuration space.
//!
//! Every intersection, visibility and orientation decision goes through [`predicates`], which uses
//! Shewchuk's adaptive exact orientation test (the `robust` crate). Distances and lengths are plain
//! floating point: they are measurements, not decisions.
//!
//! The configuration space ([`cspace`]) is made by [`build`]: each obstacle is grown
//! conservatively ([`inflate`]), the pieces are merged by i_overlay on an exact grid ([`union`]),
//! and queries are filtered by a uniform grid over the ring edges ([`segment_grid`]). [`polygon`] and
//! [`simplicity`] hold the polygon helpers shared with scenario validation.

pub(crate) mod build;
pub(crate) mod cspace;
pub(crate) mod inflate;
pub(crate) mod pinch;
pub(crate) mod polygon;
pub(crate) mod predicates;
pub(crate) mod ring;
pub(crate) mod segment_grid;
pub(crate) mod simplicity;
pub(crate) mod union;

pub use build::ObstacleMap;
pub use cspace::ConfigurationSpace;
pub use ring::Ring;

/// A point in the plane, metres. Serialises as `[x, y]`.
pub type Point = nalgebra::Point2<f64>;

/// `Point::new(x, y)`, shortened for the unit tests' literals.
#[cfg(test)]
pub(crate) fn p(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

/// Reproducible numbers uniform in [0, 1) from `seed`, for the unit tests' random instances
/// (a 64-bit linear congruential generator, Knuth's constants; the top 53 bits).
#[cfg(test)]
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A displacement in the plane, metres.
pub type Vector = nalgebra::Vector2<f64>;

/// Euclidean distance between two points, metres.
pub fn distance(a: Point, b: Point) -> f64 {
    (b - a).norm()
}
