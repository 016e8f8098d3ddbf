//! Per-map serialisation: one booking or release at a time on a map's schedule.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use tokio::sync::OwnedMutexGuard;

/// One lock per map id. Entries stay for the process's life: one small lock per map ever
/// reserved on, and maps are bounded by the registry.
#[derive(Debug, Default)]
pub struct MapLocks {
    locks: Mutex<HashMap<String, Arc<tokio::sync::Mutex<()>>>>,
}

impl MapLocks {
    /// Waits for exclusive use of `map_id`'s schedule.
    pub async fn lock(&self, map_id: &str) -> OwnedMutexGuard<()> {
        let lock = {
            let mut locks = self.locks.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            locks.entry(map_id.to_owned()).or_default().clone()
        };
        lock.lock_owned().await
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_map_in_use_waits_and_other_maps_do_not() {
        let locks = MapLocks::default();
        let held = locks.lock("a").await;
        let other = tokio::time::timeout(std::time::Duration::from_secs(5), locks.lock("b")).await;
        assert!(other.is_ok(), "another map is free");
        let same = tokio::time::timeout(std::time::Duration::from_millis(50), locks.lock("a")).await;
        assert!(same.is_err(), "the map in use waits");
        drop(held);
        let again = tokio::time::timeout(std::time::Duration::from_secs(5), locks.lock("a")).await;
        assert!(again.is_ok(), "free once released");
    }
}
