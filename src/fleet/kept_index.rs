//! The index of each map's active reservations, kept in memory between requests and brought up
//! to date from the active set each request reads (reservations granted, replaced, released or
//! expired since), so that a request does not index every other reservation of its map again.
//! Each replica keeps its own, from the active set its store gives it, for a bounded number of
//! maps (the least recently used go first; an index dropped is made again at its map's next
//! request), and each map's behind its own lock, so that bookings on different maps do not wait
//! for each other.

use std::hash::{Hash, Hasher};
use std::ops::Range;
use std::sync::{Arc, Mutex, PoisonError};

use moka::sync::Cache;
use rustc_hash::{FxHashMap, FxHasher};

use super::booking::booked_disc;
use super::clock::seconds_between;
use super::error::FleetError;
use crate::coordination::safe_intervals::{ReservationIndex, ShiftedIndex};
use crate::store::{Micros, Reservation};

/// A map's index is made again from a new origin after this many seconds (its times would
/// otherwise grow without bound).
const NEW_ORIGIN_AFTER_SECONDS: f64 = 3600.0;
/// ... or once more pieces are retired than this many plus twice the live ones.
const RETIRED_PIECES_ALLOWED: usize = 100_000;

/// The kept indexes, per map id.
#[derive(Debug)]
pub struct KeptIndexes {
    maps: Cache<String, Arc<Mutex<MapIndex>>>,
}

/// One map's index: the discs of its reservations (as [`booked_disc`] makes them at `margin`),
/// in seconds from `origin`.
#[derive(Debug)]
struct MapIndex {
    origin: Micros,
    margin: f64,
    index: Arc<ReservationIndex>,
    /// Per reservation id, what its disc was made from and its pieces.
    entries: FxHashMap<String, Entry>,
    retired: usize,
}

/// One reservation's part of a [`MapIndex`].
#[derive(Debug)]
struct Entry {
    /// The reservation as indexed: held, so that an unchanged one given again (the same
    /// allocation, as a store keeping its active set hands it out) is known without hashing.
    made_from: Arc<Reservation>,
    fingerprint: u64,
    pieces: Range<u32>,
}

impl Entry {
    /// Whether `reservation` makes the same disc as this entry's.
    fn indexes(&self, reservation: &Arc<Reservation>) -> bool {
        Arc::ptr_eq(&self.made_from, reservation) || self.fingerprint == fingerprint(reservation)
    }
}

impl MapIndex {
    fn new(origin: Micros, margin: f64, reach: f64) -> Self {
        Self {
            origin,
            margin,
            index: Arc::new(ReservationIndex::with_reach(reach)),
            entries: FxHashMap::default(),
            retired: 0,
        }
    }
}

/// What a reservation's disc is made from: its times, trajectory, radius and margin.
fn fingerprint(reservation: &Reservation) -> u64 {
    let mut hasher = FxHasher::default();
    (reservation.depart_at, reservation.ends_at()).hash(&mut hasher);
    reservation.robot.radius.to_bits().hash(&mut hasher);
    reservation.separation_margin.to_bits().hash(&mut hasher);
    for point in &reservation.trajectory {
        (
            point.t.to_bits(),
            point.point.x.to_bits(),
            point.point.y.to_bits(),
        )
            .hash(&mut hasher);
    }
    hasher.finish()
}

impl KeptIndexes {
    /// Indexes kept for at most `max_maps` maps at a time.
    pub fn new(max_maps: u64) -> Self {
        Self {
            maps: Cache::new(max_maps),
        }
    }

    /// How many maps have an index kept now (after pending evictions).
    #[cfg(test)]
    pub fn map_count(&self) -> u64 {
        self.maps.run_pending_tasks();
        self.maps.entry_count()
    }

    /// An index of exactly `others`, the active reservations of `map_id` a new robot is planned
    /// around (their discs at the new robot's `margin`), as seen from `now`. `reach` (metres)
    /// sizes the cells of a new index.
    pub fn index_of(
        &self,
        map_id: &str,
        others: &[&Arc<Reservation>],
        now: Micros,
        margin: f64,
        reach: f64,
    ) -> Result<ShiftedIndex, FleetError> {
        let kept = self
            .maps
            .get_with_by_ref(map_id, || Arc::new(Mutex::new(MapIndex::new(now, margin, reach))));
        let mut map = kept.lock().unwrap_or_else(PoisonError::into_inner);
        let map = &mut *map;
        let live = map.index.piece_count() - map.retired;
        if map.margin.to_bits() != margin.to_bits()
            || now < map.origin
            || seconds_between(map.origin, now) > NEW_ORIGIN_AFTER_SECONDS
            || map.retired > RETIRED_PIECES_ALLOWED + 2 * live
        {
            *map = MapIndex::new(now, margin, reach);
        }
        let MapIndex {
            origin,
            index,
            entries,
            retired,
            ..
        } = map;
        let index = Arc::make_mut(index);
        let wanted: FxHashMap<&str, &Arc<Reservation>> = others
            .iter()
            .map(|reservation| (reservation.id.as_str(), *reservation))
            .collect();
        entries.retain(|id, entry| {
            let keep = wanted
                .get(id.as_str())
                .is_some_and(|reservation| entry.indexes(reservation));
            if !keep {
                index.retire(entry.pieces.clone());
                *retired += entry.pieces.len();
            }
            keep
        });
        for &reservation in others {
            if entries.contains_key(&reservation.id) {
                continue;
            }
            let pieces = index.push(&booked_disc(reservation, *origin, margin)?);
            let entry = Entry {
                made_from: Arc::clone(reservation),
                fingerprint: fingerprint(reservation),
                pieces,
            };
            entries.insert(reservation.id.clone(), entry);
        }
        Ok(ShiftedIndex {
            index: map.index.clone(),
            shift: seconds_between(map.origin, now),
        })
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::coordination::safe_intervals::nearly_equal;
    use crate::fleet::test_floor::{booking, Floor};
    use crate::geometry::{distance, p};
    use crate::store::{ReservationStatus, ReservationStore};

    /// The kept index's answers (from `now`) at a grid of points and along a few edges, against
    /// an index made afresh from the same reservations.
    fn answers_match(kept: &ShiftedIndex, others: &[&Arc<Reservation>], now: Micros) {
        let margin = 0.1;
        let fresh_discs: Vec<_> = others
            .iter()
            .map(|reservation| booked_disc(reservation, now, margin).unwrap())
            .collect();
        let mut fresh = ReservationIndex::with_reach(1.0);
        for disc in &fresh_discs {
            fresh.push(disc);
        }
        let kept = ReservationIndex::on_base(1.0, kept.clone());
        let close = |a: &[_], b: &[_]| nearly_equal(a, b, 1e-6);
        for x in 0..20 {
            for y in 0..20 {
                let point = p(x as f64 + 0.5, y as f64 + 0.5);
                let (a, b) = (
                    kept.unsafe_times_at(point, 0.2, margin),
                    fresh.unsafe_times_at(point, 0.2, margin),
                );
                assert!(close(&a, &b), "at {point:?}: {a:?} against {b:?}");
                let to = p(19.5 - x as f64, y as f64 + 0.5);
                let duration = distance(point, to);
                let (a, b) = (
                    kept.unsafe_departures_within(point, to, duration, 0.2, margin, 0.0, 100.0),
                    fresh.unsafe_departures_within(point, to, duration, 0.2, margin, 0.0, 100.0),
                );
                assert!(close(&a, &b), "{point:?} to {to:?}: {a:?} against {b:?}");
            }
        }
    }

    #[test]
    fn indexes_are_kept_for_a_bounded_number_of_maps_each_its_own_and_made_again_when_dropped() {
        let floor = Floor::new();
        floor.created(booking("f", "a", [1.0, 1.0], [19.0, 19.0], 30.0));
        let now = floor.fleet().now();
        let active = floor.store.active_on_map("room", now).unwrap();
        let booked: Vec<&Arc<Reservation>> = active.iter().collect();
        let indexes = KeptIndexes::new(2);
        for (map, others) in [
            ("one", &booked[..]),
            ("two", &[]),
            ("three", &booked),
            ("one", &booked),
        ] {
            let kept = indexes.index_of(map, others, now, 0.1, 1.0).unwrap();
            answers_match(&kept, others, now);
        }
        assert!(indexes.map_count() <= 2, "{} maps kept", indexes.map_count());
    }

    #[test]
    fn the_kept_index_follows_bookings_replacements_and_releases() {
        let floor = Floor::new();
        let indexes = KeptIndexes::new(16);
        let a = floor.created(booking("f", "a", [1.0, 1.0], [19.0, 19.0], 30.0));
        floor.created(booking("f", "b", [19.0, 1.0], [1.0, 19.0], 30.0));
        let check = |indexes: &KeptIndexes| {
            let now = floor.fleet().now();
            let active = floor.store.active_on_map("room", now).unwrap();
            let others: Vec<&Arc<Reservation>> = active.iter().collect();
            let kept = indexes.index_of("room", &others, now, 0.1, 1.0).unwrap();
            answers_match(&kept, &others, now);
            active.len()
        };
        assert_eq!(check(&indexes), 2);
        // Later, with a third robot, then that one replaced (still at its start) and a released.
        floor.clock.advance(Duration::from_millis(2_500));
        floor.created(booking("f", "c", [10.0, 1.0], [10.0, 19.0], 30.0));
        assert_eq!(check(&indexes), 3);
        floor.created(booking("f", "c", [10.0, 1.0], [12.0, 10.0], 30.0));
        floor
            .fleet()
            .release("room", &a.id, ReservationStatus::Cancelled)
            .unwrap();
        assert_eq!(check(&indexes), 2);
        // Past every hold: nothing left, nothing answered.
        floor.clock.advance(Duration::from_secs(600));
        assert_eq!(check(&indexes), 0);
    }

    #[test]
    fn a_reservation_given_again_unchanged_is_kept_and_a_changed_one_is_indexed_again() {
        let floor = Floor::new();
        floor.created(booking("f", "a", [1.0, 1.0], [19.0, 19.0], 30.0));
        let now = floor.fleet().now();
        let active = floor.store.active_on_map("room", now).unwrap();
        let indexes = KeptIndexes::new(4);
        let pieces = |others: &[&Arc<Reservation>]| {
            let kept = indexes.index_of("room", others, now, 0.1, 1.0).unwrap();
            answers_match(&kept, others, now);
            kept.index.piece_count()
        };
        let first = pieces(&[&active[0]]);
        assert!(first > 0);
        assert_eq!(pieces(&[&active[0]]), first, "the same allocation");
        let copy = Arc::new(Reservation::clone(&active[0]));
        assert_eq!(pieces(&[&copy]), first, "an equal copy");
        let mut later = Reservation::clone(&active[0]);
        later.depart_at += 1_000_000;
        later.expires_at += 1_000_000;
        let later = Arc::new(later);
        assert_eq!(
            pieces(&[&later]),
            2 * first,
            "the old pieces retired, the new ones added"
        );
    }
}
