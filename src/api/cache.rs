//! The graph cache: configuration spaces with their visibility graphs, keyed by (map hash,
//! inflation, arc segments), weighted by estimated size within a memory budget. Concurrent misses
//! for one key build it once (moka's `try_get_with`).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use moka::sync::Cache;

use crate::budget::{MemoryBudget, BYTES_PER_UNIT};
use crate::deadline::{Deadline, NO_DEADLINE};
use crate::error::PlanError;
use crate::geometry::ObstacleMap;
use crate::planner::{PreparedSpace, SpaceKey, SpaceSource};

/// Estimated bytes per unit of [`PreparedSpace::weight`] (a ring point, a graph vertex or edge,
/// with their index structures).
pub const BYTES_PER_WEIGHT_UNIT: u64 = BYTES_PER_UNIT;

/// Built spaces shared by every request.
#[derive(Debug, Clone)]
pub struct GraphCache {
    spaces: Cache<(String, SpaceKey), Arc<PreparedSpace>>,
    hits: Arc<AtomicU64>,
    misses: Arc<AtomicU64>,
}

impl GraphCache {
    /// A cache of at most `budget_bytes` estimated bytes; entries unused for `idle` are dropped.
    pub fn new(budget_bytes: u64, idle: Option<Duration>) -> Self {
        let mut builder =
            Cache::builder()
                .max_capacity(budget_bytes)
                .weigher(|_key, space: &Arc<PreparedSpace>| {
                    let bytes = space.weight() as u64 * BYTES_PER_WEIGHT_UNIT;
                    u32::try_from(bytes).unwrap_or(u32::MAX)
                });
        if let Some(idle) = idle {
            builder = builder.time_to_idle(idle);
        }
        Self {
            spaces: builder.build(),
            hits: Arc::default(),
            misses: Arc::default(),
        }
    }

    /// A [`SpaceSource`] for one request on the map with hash `map_hash`, without deadline.
    pub fn source<'a>(&'a self, map_hash: &'a str) -> CachedSpaces<'a> {
        self.source_until(map_hash, &NO_DEADLINE)
    }

    /// A [`SpaceSource`] for one request on the map with hash `map_hash` whose builds give up
    /// with [`PlanError::DeadlineExceeded`] once `deadline` expires; a space whose build was given
    /// up is not cached.
    pub fn source_until<'a>(&'a self, map_hash: &'a str, deadline: &'a Deadline) -> CachedSpaces<'a> {
        self.source_within(map_hash, deadline, MemoryBudget::UNLIMITED)
    }

    /// [`source_until`](Self::source_until) whose builds also stop with
    /// [`PlanError::LimitExceeded`] when they would not fit in `budget`.
    pub fn source_within<'a>(
        &'a self,
        map_hash: &'a str,
        deadline: &'a Deadline,
        budget: MemoryBudget,
    ) -> CachedSpaces<'a> {
        CachedSpaces {
            cache: self,
            map_hash,
            deadline,
            budget,
            missed: AtomicBool::new(false),
        }
    }

    pub fn hits(&self) -> u64 {
        self.hits.load(Ordering::Relaxed)
    }

    pub fn misses(&self) -> u64 {
        self.misses.load(Ordering::Relaxed)
    }

    /// Entries and their total estimated bytes (after pending maintenance).
    pub fn usage(&self) -> (u64, u64) {
        self.spaces.run_pending_tasks();
        (self.spaces.entry_count(), self.spaces.weighted_size())
    }
}

/// The cache seen from one request: remembers whether anything had to be built.
#[derive(Debug)]
pub struct CachedSpaces<'a> {
    cache: &'a GraphCache,
    map_hash: &'a str,
    deadline: &'a Deadline,
    budget: MemoryBudget,
    missed: AtomicBool,
}

impl CachedSpaces<'_> {
    /// Did this request build any space (a miss), or did every lookup hit?
    pub fn missed(&self) -> bool {
        self.missed.load(Ordering::Relaxed)
    }
}

impl SpaceSource for CachedSpaces<'_> {
    fn prepared_space(
        &self,
        workspace: &dyn ObstacleMap,
        inflation: f64,
        arc_segments: u32,
    ) -> Result<Arc<PreparedSpace>, PlanError> {
        let key = (self.map_hash.to_owned(), SpaceKey::new(inflation, arc_segments));
        let mut built = false;
        let space = loop {
            let outcome = self.cache.spaces.try_get_with(key.clone(), || {
                built = true;
                let space = PreparedSpace::build_within(
                    workspace,
                    inflation,
                    arc_segments,
                    self.deadline,
                    self.budget,
                )?;
                space.visibility_graph_until(self.deadline)?;
                Ok::<_, PlanError>(Arc::new(space))
            });
            match outcome {
                Ok(space) => break space,
                // A concurrent request's build, which this one waited for, ran out of its own
                // deadline: build again under this request's deadline.
                Err(error) if *error == PlanError::DeadlineExceeded && !self.deadline.is_expired() => {}
                Err(error) => return Err((*error).clone()),
            }
        };
        let counter = if built {
            self.missed.store(true, Ordering::Relaxed);
            &self.cache.misses
        } else {
            &self.cache.hits
        };
        counter.fetch_add(1, Ordering::Relaxed);
        Ok(space)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_maps::paper_scenario;

    #[test]
    fn a_second_lookup_hits_and_skips_the_build() {
        let cache = GraphCache::new(1 << 30, None);
        let workspace = paper_scenario().workspace;
        let first = cache.source("paper");
        let built = first.prepared_space(&workspace, 0.2, 32).unwrap();
        assert!(first.missed());
        assert!(
            built.has_visibility_graph(),
            "built eagerly, so its weight counts"
        );
        let second = cache.source("paper");
        let again = second.prepared_space(&workspace, 0.2, 32).unwrap();
        assert!(!second.missed());
        assert!(Arc::ptr_eq(&built, &again));
        assert_eq!((cache.hits(), cache.misses()), (1, 1));
        let (entries, bytes) = cache.usage();
        assert_eq!(entries, 1);
        assert!(bytes > 0);
    }

    #[test]
    fn a_build_cut_short_by_its_deadline_is_not_cached() {
        let cache = GraphCache::new(1 << 30, None);
        let workspace = paper_scenario().workspace;
        let expired = Deadline::within(Duration::ZERO);
        let outcome = cache
            .source_until("paper", &expired)
            .prepared_space(&workspace, 0.2, 32);
        assert_eq!(outcome.map(|_| ()), Err(PlanError::DeadlineExceeded));
        assert_eq!(cache.usage().0, 0);
        let again = cache.source("paper");
        let built = again.prepared_space(&workspace, 0.2, 32).unwrap();
        assert!(again.missed() && built.has_visibility_graph());
    }

    #[test]
    fn the_budget_evicts() {
        let cache = GraphCache::new(1, None);
        let workspace = paper_scenario().workspace;
        cache.source("paper").prepared_space(&workspace, 0.2, 32).unwrap();
        let (entries, _) = cache.usage();
        assert_eq!(entries, 0, "one entry is larger than the whole budget");
    }
}
