//! A planning deadline: a point in time after which long searches give up, and a flag that lets
//! the caller give up sooner (a service whose client went away). Checked cooperatively by the
//! planners between robots and every few hundred search expansions, and by visibility-graph
//! builds every few dozen corners.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A deadline that never expires, for callers that need a `'static` one.
pub static NO_DEADLINE: Deadline = Deadline::none();

/// When planning must stop. The default never expires.
#[derive(Debug, Clone, Default)]
pub struct Deadline {
    at: Option<Instant>,
    cancelled: Option<Arc<AtomicBool>>,
}

impl Deadline {
    /// No deadline.
    pub const fn none() -> Self {
        Self {
            at: None,
            cancelled: None,
        }
    }

    /// Expires `budget` from now.
    pub fn within(budget: Duration) -> Self {
        Self {
            at: Instant::now().checked_add(budget),
            cancelled: None,
        }
    }

    /// Expires at `at` (a request's arrival plus its budget, say).
    pub fn at(at: Instant) -> Self {
        Self {
            at: Some(at),
            cancelled: None,
        }
    }

    /// `budget` after `start`; never when that is not representable.
    pub fn after(start: Instant, budget: Duration) -> Self {
        Self {
            at: start.checked_add(budget),
            cancelled: None,
        }
    }

    /// When it expires by time (`None`: only by its flag, if any).
    pub fn instant(&self) -> Option<Instant> {
        self.at
    }

    /// Also expires as soon as `flag` is set.
    pub fn cancelled_by(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancelled = Some(flag);
        self
    }

    /// This deadline, expiring no later than `budget` from now (same cancellation flag).
    pub fn capped(&self, budget: Duration) -> Self {
        let cap = Instant::now().checked_add(budget);
        let at = match (self.at, cap) {
            (Some(at), Some(cap)) => Some(at.min(cap)),
            (at, cap) => at.or(cap),
        };
        Self {
            at,
            cancelled: self.cancelled.clone(),
        }
    }

    /// Has the deadline passed or the flag been set?
    pub fn is_expired(&self) -> bool {
        self.at.is_some_and(|at| Instant::now() >= at)
            || self
                .cancelled
                .as_ref()
                .is_some_and(|flag| flag.load(Ordering::Relaxed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_deadline_expires_by_time_or_by_its_flag() {
        assert!(!Deadline::none().is_expired());
        assert!(Deadline::within(Duration::ZERO).is_expired());
        assert!(!Deadline::within(Duration::from_secs(3600)).is_expired());
        let flag = Arc::new(AtomicBool::new(false));
        let deadline = Deadline::none().cancelled_by(flag.clone());
        assert!(!deadline.is_expired());
        flag.store(true, Ordering::Relaxed);
        assert!(deadline.is_expired());
        assert!(
            deadline.capped(Duration::from_secs(3600)).is_expired(),
            "the flag is kept"
        );
        assert!(Deadline::none().capped(Duration::ZERO).is_expired());
        assert!(!Deadline::none().capped(Duration::from_secs(3600)).is_expired());
    }
}
