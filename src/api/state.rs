//! The state every handler receives (`State<AppState>`): configuration, registered maps, the
//! graph cache, the planning pool, the metrics, and the fleet manager's store, clock and locks.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use moka::sync::Cache;
use tokio::sync::Semaphore;

use super::auth::ApiKeys;
use super::cache::GraphCache;
use super::config::ServeConfig;
use super::metrics::Metrics;
use super::problem::ApiError;
use crate::budget::MemoryBudget;
use crate::deadline::Deadline;
use crate::fleet::{Clock, Fleet, FleetError, KeptIndexes, MapLocks, SystemClock};
use crate::scenario::Workspace;
use crate::store::{ReservationStore, StoreError};

/// Shared state of the service.
#[derive(Debug, Clone)]
pub struct AppState {
    pub config: Arc<ServeConfig>,
    /// Registered maps by map id (their content hash).
    pub maps: Cache<String, Arc<Workspace>>,
    pub graphs: GraphCache,
    pub planning: Arc<PlanningPool>,
    pub metrics: Arc<Metrics>,
    /// Set when shutdown began: `/readyz` then answers 503.
    pub shutting_down: Arc<AtomicBool>,
    /// Maps and reservations, durable.
    pub store: Arc<dyn ReservationStore>,
    /// API keys of the reservation endpoints (none: open).
    pub keys: Arc<ApiKeys>,
    /// Serialises reservations per map.
    pub map_locks: Arc<MapLocks>,
    /// The schedule's time.
    pub clock: Arc<dyn Clock>,
    /// Places for open change streams (`--max-event-streams`).
    pub event_streams: Arc<Semaphore>,
    /// The reservation index of each map, kept between bookings.
    pub kept_indexes: Arc<KeptIndexes>,
}

impl AppState {
    /// Opens the database (applying migrations) and reads the API keys; the schedule runs on the
    /// system clock.
    pub fn new(config: ServeConfig) -> anyhow::Result<Self> {
        Self::with_clock(config, Arc::new(SystemClock))
    }

    /// [`new`](Self::new) with the schedule on `clock`.
    pub fn with_clock(config: ServeConfig, clock: Arc<dyn Clock>) -> anyhow::Result<Self> {
        let store = crate::store::open(&config.db)?;
        let keys = ApiKeys::load(config.api_keys.as_deref(), config.api_keys_file.as_deref())?;
        Ok(Self::around(config, store, keys, clock))
    }

    /// The state around an opened `store`.
    pub fn around(
        config: ServeConfig,
        store: Arc<dyn ReservationStore>,
        keys: ApiKeys,
        clock: Arc<dyn Clock>,
    ) -> Self {
        let idle = config.cache_idle_seconds.map(Duration::from_secs);
        Self {
            store,
            keys: Arc::new(keys),
            map_locks: Arc::default(),
            clock,
            maps: Cache::new(config.max_maps),
            graphs: GraphCache::new(config.cache_mib.saturating_mul(1 << 20), idle),
            planning: Arc::new(PlanningPool::new(config.planning_workers, config.planning_queue)),
            metrics: Arc::new(Metrics::new()),
            shutting_down: Arc::default(),
            event_streams: Arc::new(Semaphore::new(config.max_event_streams)),
            kept_indexes: Arc::new(KeptIndexes::new(config.max_maps)),
            config: Arc::new(config),
        }
    }

    /// The workspace of a registered map: from memory, else from the store (then kept in memory).
    pub async fn workspace(&self, map_id: &str) -> Result<Arc<Workspace>, ApiError> {
        if let Some(workspace) = self.maps.get(map_id) {
            return Ok(workspace);
        }
        let id = map_id.to_owned();
        let stored = self
            .with_store("load_map", move |store| store.load_map(&id))
            .await?;
        let workspace = Arc::new(stored.ok_or_else(|| ApiError::UnknownMap(map_id.to_owned()))?);
        self.maps.insert(map_id.to_owned(), workspace.clone());
        Ok(workspace)
    }

    /// The fleet manager on this state's store and clock, reporting to its metrics.
    pub fn fleet(&self) -> Fleet<'_> {
        Fleet {
            store: self.store.as_ref(),
            clock: self.clock.as_ref(),
            latency: self.metrics.as_ref(),
            indexes: self.kept_indexes.as_ref(),
        }
    }

    /// Runs `operation` on the store off the async workers, timing it as `name`.
    pub async fn with_store<T: Send + 'static>(
        &self,
        name: &'static str,
        operation: impl FnOnce(&dyn ReservationStore) -> Result<T, StoreError> + Send + 'static,
    ) -> Result<T, ApiError> {
        self.with_fleet(move |fleet| fleet.timed(name, operation)).await
    }

    /// Runs `operation` on the fleet manager off the async workers.
    pub async fn with_fleet<T: Send + 'static>(
        &self,
        operation: impl FnOnce(Fleet<'_>) -> Result<T, FleetError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let (store, clock, metrics) = (self.store.clone(), self.clock.clone(), self.metrics.clone());
        let indexes = self.kept_indexes.clone();
        tokio::task::spawn_blocking(move || {
            let fleet = Fleet {
                store: store.as_ref(),
                clock: clock.as_ref(),
                latency: metrics.as_ref(),
                indexes: indexes.as_ref(),
            };
            operation(fleet).map_err(ApiError::from)
        })
        .await
        .map_err(|error| ApiError::Internal(format!("store task failed: {error}")))?
    }

    /// The deadline of a request that arrived at `arrived` asking for `requested_ms` (the default
    /// when `None`), capped by the server maximum; with the milliseconds granted. Counted from the
    /// arrival, so reading the body and waiting in the planning queue use up the same budget.
    pub fn deadline(&self, requested_ms: Option<u64>, arrived: Instant) -> (Deadline, u64) {
        let granted = requested_ms
            .unwrap_or(self.config.default_deadline_ms)
            .min(self.config.max_deadline_ms);
        (Deadline::after(arrived, Duration::from_millis(granted)), granted)
    }

    /// The memory budget of one planning request (`request_memory_mib`).
    pub fn memory_budget(&self) -> MemoryBudget {
        MemoryBudget::mib(self.config.request_memory_mib)
    }

    /// Runs a planning job on the pool ([`PlanningPool::run`]); a refusal (503) is counted in
    /// the metrics (`fleetplan_planning_rejected_total`).
    pub async fn run_planning<T: Send + 'static>(
        &self,
        deadline: Deadline,
        granted_ms: u64,
        job: impl FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        self.count_refusal(self.planning.run(deadline, granted_ms, job).await)
    }

    /// [`run_planning`](Self::run_planning) for a job without side effects: when it is still
    /// running [`ANSWER_GRACE`] after its deadline (a stage that cannot check the deadline), the
    /// request is answered 504 at once and the job is left to end on its own, still holding its
    /// worker.
    pub async fn run_planning_answering_by_deadline<T: Send + 'static>(
        &self,
        deadline: Deadline,
        granted_ms: u64,
        job: impl FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let answer_by = deadline.instant().and_then(|at| at.checked_add(ANSWER_GRACE));
        let outcome = match answer_by {
            Some(answer_by) => {
                tokio::time::timeout_at(answer_by.into(), self.planning.run(deadline, granted_ms, job))
                    .await
                    .unwrap_or(Err(ApiError::DeadlineExceeded(granted_ms)))
            }
            None => self.planning.run(deadline, granted_ms, job).await,
        };
        self.count_refusal(outcome)
    }

    fn count_refusal<T>(&self, outcome: Result<T, ApiError>) -> Result<T, ApiError> {
        if matches!(outcome, Err(ApiError::Saturated(_))) {
            self.metrics.count_rejection();
        }
        outcome
    }
}

/// CPU-bound planning off the async workers: at most `workers` jobs run at once on tokio's
/// blocking pool, at most `queue` more wait; beyond that a request is refused at once.
#[derive(Debug)]
pub struct PlanningPool {
    running: Arc<Semaphore>,
    admitted: AtomicUsize,
    capacity: usize,
}

/// How long after its deadline a side-effect-free job's request is answered 504 even when the job
/// has not stopped yet ([`AppState::run_planning_answering_by_deadline`]).
pub const ANSWER_GRACE: Duration = Duration::from_secs(1);

/// Seconds a refused client is asked to wait (`Retry-After`).
pub const RETRY_AFTER_SECONDS: u64 = 1;

impl PlanningPool {
    pub fn new(workers: usize, queue: usize) -> Self {
        let workers = workers.max(1);
        Self {
            running: Arc::new(Semaphore::new(workers)),
            admitted: AtomicUsize::new(0),
            capacity: workers + queue,
        }
    }

    /// Runs `job` on the blocking pool once a worker is free. Waiting for the worker ends with
    /// [`ApiError::DeadlineExceeded`] (`granted_ms`) when `deadline` passes first; the job gets the
    /// deadline and must check it itself; if the client goes away, the deadline's cancel flag is
    /// set so the job stops early.
    pub async fn run<T: Send + 'static>(
        &self,
        deadline: Deadline,
        granted_ms: u64,
        job: impl FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    ) -> Result<T, ApiError> {
        let admission = Admission::take(self)?;
        let acquire = self.running.clone().acquire_owned();
        let permit = match deadline.instant() {
            Some(at) => tokio::time::timeout_at(at.into(), acquire)
                .await
                .map_err(|_| ApiError::DeadlineExceeded(granted_ms))?,
            None => acquire.await,
        }
        .map_err(|_| ApiError::ShuttingDown)?;
        let cancel = Arc::new(AtomicBool::new(false));
        let _cancel_on_drop = CancelOnDrop(cancel.clone());
        let deadline = deadline.cancelled_by(cancel);
        if deadline.is_expired() {
            return Err(ApiError::DeadlineExceeded(granted_ms));
        }
        let handle = tokio::task::spawn_blocking(move || {
            let _permit = permit;
            job(&deadline)
        });
        let outcome = handle.await.map_err(|error| {
            if error.is_panic() {
                ApiError::Internal("planning panicked".to_owned())
            } else {
                ApiError::ShuttingDown
            }
        })?;
        drop(admission);
        // The job's deadline is this request's: its 504 names the budget granted, whatever the
        // job's own error carried (a core `PlanError` knows no budget).
        outcome.map_err(|error| match error {
            ApiError::DeadlineExceeded(_) => ApiError::DeadlineExceeded(granted_ms),
            error => error,
        })
    }
}

/// A place among the admitted requests, given back on drop.
struct Admission<'a>(&'a PlanningPool);

impl<'a> Admission<'a> {
    fn take(pool: &'a PlanningPool) -> Result<Self, ApiError> {
        let before = pool.admitted.fetch_add(1, Ordering::AcqRel);
        if before >= pool.capacity {
            pool.admitted.fetch_sub(1, Ordering::AcqRel);
            return Err(ApiError::Saturated(RETRY_AFTER_SECONDS));
        }
        Ok(Self(pool))
    }
}

impl Drop for Admission<'_> {
    fn drop(&mut self) {
        self.0.admitted.fetch_sub(1, Ordering::AcqRel);
    }
}

/// Sets the flag when the request future is dropped (the client disconnected) or finishes.
struct CancelOnDrop(Arc<AtomicBool>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_full_pool_refuses_with_retry_after() {
        let pool = Arc::new(PlanningPool::new(1, 0));
        let (release, wait) = std::sync::mpsc::channel::<()>();
        let busy = {
            let pool = pool.clone();
            tokio::spawn(async move {
                pool.run(Deadline::none(), 1000, move |_| {
                    wait.recv().ok();
                    Ok(())
                })
                .await
            })
        };
        while pool.admitted.load(Ordering::Acquire) == 0 {
            tokio::task::yield_now().await;
        }
        let refused = pool.run(Deadline::none(), 1000, |_| Ok(())).await;
        assert_eq!(refused, Err(ApiError::Saturated(RETRY_AFTER_SECONDS)));
        release.send(()).unwrap();
        assert_eq!(busy.await.unwrap(), Ok(()));
        assert_eq!(pool.run(Deadline::none(), 1000, |_| Ok(7)).await, Ok(7));
    }

    #[tokio::test]
    async fn a_job_stopped_by_its_deadline_names_the_budget_granted() {
        let pool = PlanningPool::new(1, 0);
        let stopped = pool
            .run(Deadline::none(), 750, |_| {
                Err::<(), _>(ApiError::DeadlineExceeded(0))
            })
            .await;
        assert_eq!(stopped, Err(ApiError::DeadlineExceeded(750)));
    }

    #[tokio::test]
    async fn waiting_for_a_worker_uses_up_the_deadline() {
        let pool = Arc::new(PlanningPool::new(1, 4));
        let (release, wait) = std::sync::mpsc::channel::<()>();
        let (started, running) = tokio::sync::oneshot::channel::<()>();
        let busy = {
            let pool = pool.clone();
            tokio::spawn(async move {
                pool.run(Deadline::none(), 1000, move |_| {
                    started.send(()).ok();
                    wait.recv().ok();
                    Ok(())
                })
                .await
            })
        };
        running.await.unwrap();
        let queued = tokio::time::timeout(
            Duration::from_secs(30),
            pool.run(Deadline::within(Duration::from_millis(50)), 50, |_| Ok(())),
        )
        .await
        .expect("the queued request answers while the worker is still busy");
        assert_eq!(queued, Err(ApiError::DeadlineExceeded(50)));
        assert!(!busy.is_finished(), "the worker was never freed");
        release.send(()).unwrap();
        assert_eq!(busy.await.unwrap(), Ok(()));
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_job_that_ignores_its_deadline_is_answered_504_and_keeps_its_worker() {
        let mut config = ServeConfig::for_tests();
        config.planning_workers = 1;
        let state = AppState::new(config).unwrap();
        let (release, wait) = std::sync::mpsc::channel::<()>();
        let (done, finished) = std::sync::mpsc::channel::<()>();
        let answered = tokio::time::timeout(
            Duration::from_secs(30),
            state.run_planning_answering_by_deadline(
                Deadline::within(Duration::from_millis(20)),
                20,
                move |_| {
                    wait.recv().ok();
                    done.send(()).ok();
                    Ok(())
                },
            ),
        )
        .await
        .expect("answered without waiting for the job");
        assert_eq!(answered, Err(ApiError::DeadlineExceeded(20)));
        assert!(finished.try_recv().is_err(), "the job is still running");
        assert_eq!(
            state.planning.running.available_permits(),
            0,
            "and holds its worker"
        );
        release.send(()).unwrap();
        finished.recv().unwrap();
    }
}
