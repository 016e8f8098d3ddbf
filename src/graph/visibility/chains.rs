//! Chains of two-edge corners and the graph between the other corners ("hubs") with every chain
//! replaced by one arc, computed once per graph so that queries do not walk the chains.
//!
//! Inflated obstacles have rounded corners made of many convex vertices that see nothing but
//! their two ring neighbours (40,000 of the 64,000 corners of the inflated 2,000-rack warehouse).
//! A path can only run along such a chain, so a search may step from hub to hub with the chain's
//! summed length and settle hubs only.

use super::triangulation::NONE;

/// A step from a hub: to `target` (a hub), directly or along the chain that starts at `entry`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct HubArc {
    pub target: u32,
    /// First chain corner passed, or [`NONE`] for a direct edge.
    pub entry: u32,
    /// Total length, metres.
    pub length: f64,
    /// Length of the first edge (to `entry`, or to `target` when direct), metres.
    pub entry_length: f64,
}

/// The hub graph of a corner graph given in compressed rows.
#[derive(Debug, Clone, Default)]
pub(super) struct HubGraph {
    /// Per corner: the chain it lies on, or [`NONE`] for hubs.
    chain_of: Vec<u32>,
    chain_count: usize,
    /// `arcs[arc_start[c]..arc_start[c + 1]]` are the steps from hub `c` (none for chain corners).
    arc_start: Vec<usize>,
    arcs: Vec<HubArc>,
}

/// A corner graph in compressed rows: `neighbours[edge_start[c]..edge_start[c + 1]]`.
pub(super) struct Rows<'a> {
    pub edge_start: &'a [usize],
    pub neighbours: &'a [u32],
    pub lengths: &'a [f64],
}

impl Rows<'_> {
    fn on_chain(&self, corner: u32) -> bool {
        let c = corner as usize;
        self.edge_start[c + 1] - self.edge_start[c] == 2
    }

    /// The neighbour of a chain corner other than `previous`, with the edge length.
    pub(super) fn onward(&self, corner: u32, previous: u32) -> (u32, f64) {
        let first = self.edge_start[corner as usize];
        let index = if self.neighbours[first] == previous {
            first + 1
        } else {
            first
        };
        (self.neighbours[index], self.lengths[index])
    }
}

impl HubGraph {
    pub(super) fn new(rows: &Rows<'_>) -> Self {
        let corner_count = rows.edge_start.len() - 1;
        let mut chain_of = vec![NONE; corner_count];
        let mut chain_count = 0u32;
        let mut pending = Vec::new();
        for corner in 0..corner_count as u32 {
            if !rows.on_chain(corner) || chain_of[corner as usize] != NONE {
                continue;
            }
            chain_of[corner as usize] = chain_count;
            pending.push(corner);
            while let Some(current) = pending.pop() {
                let range = rows.edge_start[current as usize]..rows.edge_start[current as usize + 1];
                for &next in &rows.neighbours[range] {
                    if rows.on_chain(next) && chain_of[next as usize] == NONE {
                        chain_of[next as usize] = chain_count;
                        pending.push(next);
                    }
                }
            }
            chain_count += 1;
        }
        let mut arc_start = Vec::with_capacity(corner_count + 1);
        let mut arcs = Vec::new();
        for hub in 0..corner_count as u32 {
            arc_start.push(arcs.len());
            if rows.on_chain(hub) {
                continue;
            }
            let range = rows.edge_start[hub as usize]..rows.edge_start[hub as usize + 1];
            for (&entry, &entry_length) in rows.neighbours[range.clone()].iter().zip(&rows.lengths[range]) {
                if !rows.on_chain(entry) {
                    arcs.push(HubArc {
                        target: entry,
                        entry: NONE,
                        length: entry_length,
                        entry_length,
                    });
                    continue;
                }
                let (mut behind, mut corner, mut length) = (hub, entry, entry_length);
                for _ in 0..corner_count {
                    if !rows.on_chain(corner) {
                        break;
                    }
                    let (next, edge) = rows.onward(corner, behind);
                    (behind, corner, length) = (corner, next, length + edge);
                }
                // A chain returning to its own hub is kept: it is walked when it holds a corner
                // that sees the goal.
                if !rows.on_chain(corner) {
                    arcs.push(HubArc {
                        target: corner,
                        entry,
                        length,
                        entry_length,
                    });
                }
            }
        }
        arc_start.push(arcs.len());
        Self {
            chain_of,
            chain_count: chain_count as usize,
            arc_start,
            arcs,
        }
    }

    /// Is the corner inside a chain (exactly two edges), so not a hub?
    pub(super) fn on_chain(&self, corner: u32) -> bool {
        self.chain_of[corner as usize] != NONE
    }

    /// The chain a chain corner lies on.
    pub(super) fn chain_of(&self, corner: u32) -> u32 {
        self.chain_of[corner as usize]
    }

    pub(super) fn chain_count(&self) -> usize {
        self.chain_count
    }

    /// Steps from `hub` (empty for chain corners).
    pub(super) fn arcs(&self, hub: usize) -> &[HubArc] {
        &self.arcs[self.arc_start[hub]..self.arc_start[hub + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_between_hubs_become_single_arcs() {
        // Hub 0 – 1 – 2 – hub 3, hub 0 – hub 3 directly, dead ends 0 – 5 and 3 – 4.
        let edges = [
            (0u32, 1u32, 1.0),
            (1, 2, 2.0),
            (2, 3, 3.0),
            (0, 3, 5.0),
            (3, 4, 1.5),
            (0, 5, 0.5),
        ];
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); 6];
        for &(a, b, length) in &edges {
            rows[a as usize].push((b, length));
            rows[b as usize].push((a, length));
        }
        let mut edge_start = vec![0];
        let (mut neighbours, mut lengths) = (Vec::new(), Vec::new());
        for row in &rows {
            neighbours.extend(row.iter().map(|&(b, _)| b));
            lengths.extend(row.iter().map(|&(_, length)| length));
            edge_start.push(neighbours.len());
        }
        let hubs = HubGraph::new(&Rows {
            edge_start: &edge_start,
            neighbours: &neighbours,
            lengths: &lengths,
        });
        assert_eq!(hubs.chain_count(), 1);
        assert!(hubs.on_chain(1) && hubs.on_chain(2) && !hubs.on_chain(0) && !hubs.on_chain(4));
        let from_zero: Vec<(u32, u32, f64)> = hubs
            .arcs(0)
            .iter()
            .map(|a| (a.target, a.entry, a.length))
            .collect();
        assert_eq!(from_zero, vec![(3, 1, 6.0), (3, NONE, 5.0), (5, NONE, 0.5)]);
        let from_three: Vec<(u32, u32, f64)> = hubs
            .arcs(3)
            .iter()
            .map(|a| (a.target, a.entry, a.length))
            .collect();
        assert_eq!(from_three, vec![(0, 2, 6.0), (0, NONE, 5.0), (4, NONE, 1.5)]);
        assert!(hubs.arcs(1).is_empty());
    }
}
