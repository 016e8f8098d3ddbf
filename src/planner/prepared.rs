//! Prepared spaces: a configuration space and its lazily built visibility graph, shared behind an
//! `Arc` so that one build serves every robot of a request and, through a [`SpaceSource`] backed by
//! a cache, every request for the same (map, inflation).

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use crate::budget::MemoryBudget;
use crate::deadline::{Deadline, NO_DEADLINE};
use crate::error::PlanError;
use crate::geometry::{ConfigurationSpace, ObstacleMap};
use crate::graph::VisibilityGraph;

use super::side_steps::SideStepCache;

/// A configuration space with the roadmaps derived from it. The visibility graph is built on first
/// use, so CA and OCA requests that never fall back do not pay for it.
#[derive(Debug)]
pub struct PreparedSpace {
    cspace: ConfigurationSpace,
    cspace_build_time: Duration,
    visibility: OnceLock<(VisibilityGraph, Duration)>,
    /// Held while the visibility graph is built, so concurrent callers wait for one build rather
    /// than each starting their own; a build cut short by its deadline leaves `visibility` empty.
    building: Mutex<()>,
    /// Memory budget of the visibility graph build.
    budget: MemoryBudget,
    /// Side steps of route segments met in coordinated plans on this space.
    side_steps: SideStepCache,
}

impl PreparedSpace {
    /// Wraps an already computed configuration space (for example one made with
    /// [`ConfigurationSpace::from_rings`]).
    pub fn new(cspace: ConfigurationSpace) -> Self {
        Self {
            side_steps: SideStepCache::for_space(ring_points(&cspace)),
            cspace,
            cspace_build_time: Duration::ZERO,
            visibility: OnceLock::new(),
            building: Mutex::new(()),
            budget: MemoryBudget::UNLIMITED,
        }
    }

    /// Builds the configuration space of `workspace` for a disc of radius `inflation` metres, with
    /// round joins approximated by `arc_segments` segments per full circle.
    pub fn build(workspace: &dyn ObstacleMap, inflation: f64, arc_segments: u32) -> Result<Self, PlanError> {
        Self::build_within(
            workspace,
            inflation,
            arc_segments,
            &NO_DEADLINE,
            MemoryBudget::UNLIMITED,
        )
    }

    /// [`build`](Self::build) under `deadline` and `budget`
    /// ([`ConfigurationSpace::build_within`]); the visibility graph, built later, is held to the
    /// same `budget`.
    pub fn build_within(
        workspace: &dyn ObstacleMap,
        inflation: f64,
        arc_segments: u32,
        deadline: &Deadline,
        budget: MemoryBudget,
    ) -> Result<Self, PlanError> {
        let started = Instant::now();
        let cspace = ConfigurationSpace::build_within(workspace, inflation, arc_segments, deadline, budget)?;
        Ok(Self {
            side_steps: SideStepCache::for_space(ring_points(&cspace)),
            cspace,
            cspace_build_time: started.elapsed(),
            visibility: OnceLock::new(),
            building: Mutex::new(()),
            budget,
        })
    }

    pub fn cspace(&self) -> &ConfigurationSpace {
        &self.cspace
    }

    /// The side steps of route segments worked out on this space so far (see
    /// [`super::side_steps`]).
    pub fn side_steps(&self) -> &SideStepCache {
        &self.side_steps
    }

    /// Wall-clock time the configuration space took to build (zero when it was given).
    pub fn cspace_build_time(&self) -> Duration {
        self.cspace_build_time
    }

    /// The visibility graph of this space, built on the first call.
    pub fn visibility_graph(&self) -> &VisibilityGraph {
        self.visibility_graph_timed().0
    }

    /// The visibility graph and the time this call spent building it: zero when an earlier call
    /// (or a concurrent one that won the race) built it. Lets callers charge the build to
    /// `graph_build` rather than to the search that happened to trigger it.
    pub fn visibility_graph_timed(&self) -> (&VisibilityGraph, Duration) {
        self.visibility_graph_until(&NO_DEADLINE)
            .expect("a build without deadline runs to completion")
    }

    /// [`visibility_graph_timed`](Self::visibility_graph_timed) that gives up with
    /// [`PlanError::DeadlineExceeded`] once `deadline` expires, or with
    /// [`PlanError::LimitExceeded`] when the graph outgrows the space's memory budget. A build given
    /// up is not kept: the next call builds again. A caller waiting for another caller's build waits for it to end.
    pub fn visibility_graph_until(
        &self,
        deadline: &Deadline,
    ) -> Result<(&VisibilityGraph, Duration), PlanError> {
        if let Some((graph, _)) = self.visibility.get() {
            return Ok((graph, Duration::ZERO));
        }
        let _building = self
            .building
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some((graph, _)) = self.visibility.get() {
            return Ok((graph, Duration::ZERO));
        }
        let started = Instant::now();
        let graph = VisibilityGraph::build_within(&self.cspace, deadline, self.budget)?;
        let spent = started.elapsed();
        let (graph, _) = self.visibility.get_or_init(|| (graph, spent));
        Ok((graph, spent))
    }

    /// Whether the visibility graph has been built already.
    pub fn has_visibility_graph(&self) -> bool {
        self.visibility.get().is_some()
    }

    /// A rough size measure for cache weighing: ring points, the side steps the space may keep
    /// (one unit each), and, once built, the visibility graph's vertices and edges and one unit
    /// per 64 bytes of its landmark table.
    pub fn weight(&self) -> usize {
        let points = ring_points(&self.cspace) + self.side_steps.capacity();
        let graph = self.visibility.get().map_or(0, |(graph, _)| {
            let size = graph.size();
            size.vertices + size.edges + graph.landmarks().memory_bytes().div_ceil(64)
        });
        points + graph
    }
}

/// Corners of all obstacle rings of `cspace`.
fn ring_points(cspace: &ConfigurationSpace) -> usize {
    cspace.rings().iter().map(|ring| ring.len()).sum()
}

/// Identity of a prepared space within one map: the inflation (metres, compared bit for bit after
/// folding −0 into +0) and the arc resolution. A cross-request cache keys by (map hash, `SpaceKey`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SpaceKey {
    inflation_bits: u64,
    arc_segments: u32,
}

impl SpaceKey {
    pub fn new(inflation: f64, arc_segments: u32) -> Self {
        let inflation = if inflation == 0.0 { 0.0 } else { inflation };
        Self {
            inflation_bits: inflation.to_bits(),
            arc_segments,
        }
    }

    /// Inflation distance, metres.
    pub fn inflation(&self) -> f64 {
        f64::from_bits(self.inflation_bits)
    }

    /// Straight segments per full circle of the round joins.
    pub fn arc_segments(&self) -> u32 {
        self.arc_segments
    }
}

/// Where the planner gets its prepared spaces. Every call within one planning request passes the
/// same `workspace`; an implementation may therefore key by a hash of it computed once (the HTTP
/// layer's cache) or by [`SpaceKey`] alone (the per-request [`RequestSpaces`]).
pub trait SpaceSource {
    /// The space of `workspace` inflated by `inflation` metres with `arc_segments` per circle.
    fn prepared_space(
        &self,
        workspace: &dyn ObstacleMap,
        inflation: f64,
        arc_segments: u32,
    ) -> Result<Arc<PreparedSpace>, PlanError>;
}

/// An in-memory source for one request (or for several requests on the same workspace): each
/// distinct [`SpaceKey`] is built once.
#[derive(Debug, Default)]
pub struct RequestSpaces {
    spaces: Mutex<HashMap<SpaceKey, Arc<PreparedSpace>>>,
    /// Memory budget of each space built.
    budget: MemoryBudget,
}

impl RequestSpaces {
    pub fn new() -> Self {
        Self::default()
    }

    /// A source whose spaces are each built within `budget`
    /// ([`PreparedSpace::build_within`]).
    pub fn within(budget: MemoryBudget) -> Self {
        Self {
            spaces: Mutex::default(),
            budget,
        }
    }

    /// Number of distinct spaces built so far.
    pub fn len(&self) -> usize {
        self.spaces
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl SpaceSource for RequestSpaces {
    fn prepared_space(
        &self,
        workspace: &dyn ObstacleMap,
        inflation: f64,
        arc_segments: u32,
    ) -> Result<Arc<PreparedSpace>, PlanError> {
        let key = SpaceKey::new(inflation, arc_segments);
        let mut spaces = self
            .spaces
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(space) = spaces.get(&key) {
            return Ok(Arc::clone(space));
        }
        let space = Arc::new(PreparedSpace::build_within(
            workspace,
            key.inflation(),
            arc_segments,
            &NO_DEADLINE,
            self.budget,
        )?);
        spaces.insert(key, Arc::clone(&space));
        Ok(space)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_maps::paper_scenario;

    fn assert_send_sync<T: Send + Sync>() {}

    #[test]
    fn prepared_spaces_can_be_shared_between_threads() {
        assert_send_sync::<PreparedSpace>();
        assert_send_sync::<RequestSpaces>();
    }

    #[test]
    fn space_keys_fold_negative_zero_and_keep_the_inflation() {
        assert_eq!(SpaceKey::new(0.0, 32), SpaceKey::new(-0.0, 32));
        assert_ne!(SpaceKey::new(0.2, 32), SpaceKey::new(0.2, 16));
        assert_ne!(SpaceKey::new(0.2, 32), SpaceKey::new(0.4, 32));
        assert_eq!(SpaceKey::new(0.25, 8).inflation(), 0.25);
    }

    #[test]
    fn request_spaces_build_each_inflation_once() {
        let workspace = paper_scenario().workspace;
        let spaces = RequestSpaces::new();
        let first = spaces.prepared_space(&workspace, 0.2, 32).unwrap();
        let again = spaces.prepared_space(&workspace, 0.2, 32).unwrap();
        assert!(Arc::ptr_eq(&first, &again));
        let other = spaces.prepared_space(&workspace, 0.4, 32).unwrap();
        assert!(!Arc::ptr_eq(&first, &other));
        assert_eq!(spaces.len(), 2);
    }

    #[test]
    fn the_visibility_graph_is_built_once_and_its_build_time_reported_once() {
        let space = PreparedSpace::build(&paper_scenario().workspace, 0.2, 32).unwrap();
        assert!(!space.has_visibility_graph());
        let (_, first) = space.visibility_graph_timed();
        let (_, second) = space.visibility_graph_timed();
        assert!(space.has_visibility_graph());
        assert!(first > Duration::ZERO);
        assert_eq!(second, Duration::ZERO);
    }

    #[test]
    fn a_visibility_graph_build_cut_short_by_its_deadline_is_not_kept() {
        let space = PreparedSpace::build(&paper_scenario().workspace, 0.2, 32).unwrap();
        let expired = Deadline::within(Duration::ZERO);
        assert_eq!(
            space.visibility_graph_until(&expired).map(|_| ()),
            Err(PlanError::DeadlineExceeded)
        );
        assert!(!space.has_visibility_graph());
        let (graph, spent) = space.visibility_graph_until(&Deadline::none()).unwrap();
        assert!(spent > Duration::ZERO);
        assert_eq!(graph.size(), VisibilityGraph::build(space.cspace()).size());
        assert!(space.visibility_graph_until(&expired).is_ok(), "kept once built");
    }
}
