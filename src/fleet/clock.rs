//! Schedule time: microseconds since the Unix epoch from an injected [`Clock`].

use std::sync::atomic::{AtomicI64, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use crate::store::Micros;

/// Where the fleet manager reads the time from.
pub trait Clock: Send + Sync + std::fmt::Debug {
    /// Now, microseconds since the Unix epoch.
    fn now(&self) -> Micros;
}

/// The system's wall clock.
#[derive(Debug, Clone, Copy, Default)]
pub struct SystemClock;

impl Clock for SystemClock {
    fn now(&self) -> Micros {
        SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, micros_in)
    }
}

/// A clock that moves only when told to (tests); share it through an `Arc`.
#[derive(Debug, Default)]
pub struct ManualClock {
    now: AtomicI64,
}

impl ManualClock {
    /// Stopped at `now`, microseconds since the Unix epoch.
    pub fn at(now: Micros) -> Self {
        Self {
            now: AtomicI64::new(now),
        }
    }

    /// Stopped at the system clock's present time.
    pub fn at_system_time() -> Self {
        Self::at(SystemClock.now())
    }

    pub fn set(&self, now: Micros) {
        self.now.store(now, Ordering::SeqCst);
    }

    /// Moves the time on by `step` (to the microsecond).
    pub fn advance(&self, step: Duration) {
        self.now.fetch_add(micros_in(step), Ordering::SeqCst);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Micros {
        self.now.load(Ordering::SeqCst)
    }
}

/// Seconds from `from` to `to`.
pub fn seconds_between(from: Micros, to: Micros) -> f64 {
    (to - from) as f64 / 1e6
}

/// `seconds` as whole microseconds (rounded).
pub fn micros_of(seconds: f64) -> Micros {
    (seconds * 1e6).round() as Micros
}

/// `duration` in whole microseconds, saturating.
pub fn micros_in(duration: Duration) -> Micros {
    Micros::try_from(duration.as_micros()).unwrap_or(Micros::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manual_clock_moves_only_when_told() {
        let clock = ManualClock::at(1_000);
        assert_eq!(clock.now(), 1_000);
        assert_eq!(clock.now(), 1_000);
        clock.advance(Duration::from_millis(2));
        assert_eq!(clock.now(), 3_000);
        clock.set(-5);
        assert_eq!(clock.now(), -5);
    }

    #[test]
    fn the_system_clock_reads_todays_epoch_time() {
        let now = SystemClock.now();
        assert!(now > 1_700_000_000_000_000, "{now}");
        assert!(SystemClock.now() >= now);
    }

    #[test]
    fn seconds_and_microseconds_convert_both_ways() {
        assert_eq!(seconds_between(1_000_000, 3_500_000), 2.5);
        assert_eq!(seconds_between(3_500_000, 1_000_000), -2.5);
        assert_eq!(micros_of(2.5000004), 2_500_000);
        assert_eq!(micros_in(Duration::from_secs(86_400)), 86_400_000_000);
    }
}
