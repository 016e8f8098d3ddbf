//! An indexed 4-ary min-heap of vertices keyed by `f64` priorities, with decrease-key.
//!
//! Written here because the searches need decrease-key on dense vertex indices: a plain
//! `BinaryHeap` with lazy deletion holds one entry per improvement (hundreds of thousands on the
//! warehouse graphs) and measured several times slower; the crates offering decrease-key key it by
//! hashing.

/// Position marker of a vertex that is not in the heap.
const ABSENT: u32 = u32::MAX;

/// Min-heap over vertices `0..vertex_count`, each present at most once.
#[derive(Debug, Clone)]
pub(super) struct IndexedHeap {
    entries: Vec<(f64, u32)>,
    position: Vec<u32>,
}

impl IndexedHeap {
    pub(super) fn new(vertex_count: usize) -> Self {
        Self {
            entries: Vec::new(),
            position: vec![ABSENT; vertex_count],
        }
    }

    /// Inserts `vertex` with `priority`, or lowers its priority if it is queued with a higher one.
    pub(super) fn push_or_decrease(&mut self, vertex: usize, priority: f64) {
        let slot = match self.position[vertex] {
            ABSENT => {
                self.entries.push((priority, vertex as u32));
                self.entries.len() - 1
            }
            slot => {
                let slot = slot as usize;
                if self.entries[slot].0 <= priority {
                    return;
                }
                self.entries[slot].0 = priority;
                slot
            }
        };
        self.sift_up(slot);
    }

    /// Removes and returns the vertex with the smallest priority.
    pub(super) fn pop(&mut self) -> Option<usize> {
        let last = self.entries.pop()?;
        let top = match self.entries.first_mut() {
            Some(first) => std::mem::replace(first, last),
            None => last,
        };
        self.position[top.1 as usize] = ABSENT;
        if !self.entries.is_empty() {
            self.sift_down(0);
        }
        Some(top.1 as usize)
    }

    fn sift_up(&mut self, mut slot: usize) {
        let entry = self.entries[slot];
        while slot > 0 {
            let parent = (slot - 1) / 4;
            if self.entries[parent].0 <= entry.0 {
                break;
            }
            self.entries[slot] = self.entries[parent];
            self.position[self.entries[slot].1 as usize] = slot as u32;
            slot = parent;
        }
        self.entries[slot] = entry;
        self.position[entry.1 as usize] = slot as u32;
    }

    fn sift_down(&mut self, mut slot: usize) {
        let entry = self.entries[slot];
        let length = self.entries.len();
        loop {
            let first_child = 4 * slot + 1;
            if first_child >= length {
                break;
            }
            let mut best = first_child;
            for child in first_child + 1..(first_child + 4).min(length) {
                if self.entries[child].0 < self.entries[best].0 {
                    best = child;
                }
            }
            if self.entries[best].0 >= entry.0 {
                break;
            }
            self.entries[slot] = self.entries[best];
            self.position[self.entries[slot].1 as usize] = slot as u32;
            slot = best;
        }
        self.entries[slot] = entry;
        self.position[entry.1 as usize] = slot as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_priority_order_after_decreases() {
        let mut heap = IndexedHeap::new(20);
        for vertex in 0..20 {
            heap.push_or_decrease(vertex, ((vertex * 7) % 20) as f64);
        }
        heap.push_or_decrease(19, -1.0);
        heap.push_or_decrease(3, 100.0);
        let mut order = Vec::new();
        while let Some(vertex) = heap.pop() {
            order.push(vertex);
        }
        assert_eq!(order.len(), 20);
        assert_eq!(order[0], 19);
        let keys: Vec<usize> = order[1..].iter().map(|&v| (v * 7) % 20).collect();
        assert!(keys.windows(2).all(|w| w[0] <= w[1]));
        heap.push_or_decrease(5, 1.0);
        assert_eq!((heap.pop(), heap.pop()), (Some(5), None));
    }
}
