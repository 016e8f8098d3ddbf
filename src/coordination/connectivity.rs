//! Algebraic connectivity λ2 of a robot team's communication graph.
//!
//! Robots within `communication_range` metres of each other share a link of weight 1. With the
//! graph Laplacian L = D − A, λ2 (the second-smallest eigenvalue, "algebraic connectivity") is
//! positive exactly when the team is connected, and the number of zero eigenvalues equals the
//! number of connected components.

use nalgebra::{DMatrix, SymmetricEigen};

use crate::geometry::{distance, Point};

/// Eigenvalues below this (absolute, per robot) count as zero when counting components.
const ZERO_EIGENVALUE_TOLERANCE: f64 = 1e-9;

/// Spectrum summary of a communication graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Connectivity {
    /// Algebraic connectivity λ2 (0 for a single robot or a split team).
    pub lambda2: f64,
    /// Connected components, counted as zero eigenvalues of the Laplacian.
    pub components: usize,
}

/// Adjacency of the communication graph: robots closer than or exactly at `range` metres are
/// linked with weight 1.
pub fn adjacency(positions: &[Point], range: f64) -> DMatrix<f64> {
    let n = positions.len();
    DMatrix::from_fn(n, n, |i, j| {
        if i != j && distance(positions[i], positions[j]) <= range {
            1.0
        } else {
            0.0
        }
    })
}

/// Laplacian L = D − A of a symmetric weighted adjacency matrix.
pub fn laplacian(adjacency: &DMatrix<f64>) -> DMatrix<f64> {
    let mut laplacian = -adjacency.clone();
    for i in 0..adjacency.nrows() {
        laplacian[(i, i)] = adjacency.row(i).sum() - adjacency[(i, i)];
    }
    laplacian
}

/// λ2 and the component count of the graph with Laplacian `laplacian` (nalgebra's symmetric
/// eigen-decomposition).
pub fn spectrum(laplacian: &DMatrix<f64>) -> Connectivity {
    let n = laplacian.nrows();
    if n == 0 {
        return Connectivity {
            lambda2: 0.0,
            components: 0,
        };
    }
    let mut eigenvalues: Vec<f64> = SymmetricEigen::new(laplacian.clone())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    eigenvalues.sort_by(f64::total_cmp);
    let tolerance = ZERO_EIGENVALUE_TOLERANCE * n as f64;
    let components = eigenvalues
        .iter()
        .filter(|value| value.abs() <= tolerance)
        .count()
        .max(1);
    let lambda2 = eigenvalues
        .get(1)
        .map_or(0.0, |&value| if value.abs() <= tolerance { 0.0 } else { value });
    Connectivity { lambda2, components }
}

/// λ2 and components of the team at `positions` with links up to `range` metres.
pub fn connectivity(positions: &[Point], range: f64) -> Connectivity {
    spectrum(&laplacian(&adjacency(positions, range)))
}

/// [`connectivity`] that counts components by graph search first and skips the
/// eigen-decomposition when the team is split (λ2 is then exactly 0): the common case on large
/// floors, where it saves the O(n³) work.
pub fn fast_connectivity(positions: &[Point], range: f64) -> Connectivity {
    let adjacency = adjacency(positions, range);
    let labels = component_labels(&adjacency);
    let components = labels.iter().copied().max().map_or(0, |largest| largest + 1);
    if components > 1 {
        return Connectivity {
            lambda2: 0.0,
            components,
        };
    }
    spectrum(&laplacian(&adjacency))
}

/// A link between two robots in different components whose addition raises λ2 the most
/// (Appendix A.3 iv, eq. A1): where a relay would help most.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelaySuggestion {
    /// Indices of the two robots to link.
    pub robots: (usize, usize),
    /// λ2 with that link added.
    pub lambda2_with_link: f64,
    /// Distance between the two robots, metres.
    pub gap: f64,
}

/// When the communication graph is split, the cross-component link that maximises λ2(L + L_ij);
/// ties (e.g. more than two components, where one link cannot reconnect the team) go to the
/// shorter gap. `None` when the team is connected or has fewer than two robots.
pub fn best_relay_link(positions: &[Point], range: f64) -> Option<RelaySuggestion> {
    let adjacency = adjacency(positions, range);
    let base = laplacian(&adjacency);
    let component = component_labels(&adjacency);
    let components = component.iter().copied().max().map_or(0, |largest| largest + 1);
    if components <= 1 {
        return None;
    }
    // With three or more components one link leaves the team split: λ2 stays 0 for every
    // candidate, so no eigen-decomposition is needed to rank them.
    let reconnects = components == 2;
    let mut best: Option<RelaySuggestion> = None;
    for i in 0..positions.len() {
        for j in (i + 1)..positions.len() {
            if component[i] == component[j] {
                continue;
            }
            let lambda2_with_link = if reconnects {
                let mut candidate = base.clone();
                candidate[(i, i)] += 1.0;
                candidate[(j, j)] += 1.0;
                candidate[(i, j)] -= 1.0;
                candidate[(j, i)] -= 1.0;
                spectrum(&candidate).lambda2
            } else {
                0.0
            };
            let suggestion = RelaySuggestion {
                robots: (i, j),
                lambda2_with_link,
                gap: distance(positions[i], positions[j]),
            };
            let better = match &best {
                None => true,
                Some(current) => {
                    suggestion.lambda2_with_link > current.lambda2_with_link + 1e-12
                        || ((suggestion.lambda2_with_link - current.lambda2_with_link).abs() <= 1e-12
                            && suggestion.gap < current.gap)
                }
            };
            if better {
                best = Some(suggestion);
            }
        }
    }
    best
}

/// Connected-component label of every vertex of an adjacency matrix (breadth-first search).
fn component_labels(adjacency: &DMatrix<f64>) -> Vec<usize> {
    let n = adjacency.nrows();
    let mut label = vec![usize::MAX; n];
    let mut next_label = 0;
    for root in 0..n {
        if label[root] != usize::MAX {
            continue;
        }
        label[root] = next_label;
        let mut queue = vec![root];
        while let Some(vertex) = queue.pop() {
            for other in 0..n {
                if adjacency[(vertex, other)] > 0.0 && label[other] == usize::MAX {
                    label[other] = next_label;
                    queue.push(other);
                }
            }
        }
        next_label += 1;
    }
    label
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_connectivity_agrees_with_the_spectrum() {
        let layouts = [
            vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0), Point::new(2.0, 0.0)],
            vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0), Point::new(9.0, 0.0)],
            vec![
                Point::new(0.0, 0.0),
                Point::new(5.0, 0.0),
                Point::new(10.0, 0.0),
                Point::new(20.0, 0.0),
            ],
            vec![Point::new(0.0, 0.0)],
        ];
        for positions in layouts {
            let exact = connectivity(&positions, 1.5);
            let fast = fast_connectivity(&positions, 1.5);
            assert_eq!(fast.components, exact.components, "{positions:?}");
            assert!((fast.lambda2 - exact.lambda2).abs() < 1e-9, "{positions:?}");
        }
    }

    fn graph_laplacian(n: usize, edges: &[(usize, usize)]) -> DMatrix<f64> {
        let mut adjacency = DMatrix::zeros(n, n);
        for &(a, b) in edges {
            adjacency[(a, b)] = 1.0;
            adjacency[(b, a)] = 1.0;
        }
        laplacian(&adjacency)
    }

    fn assert_close(actual: f64, expected: f64) {
        assert!((actual - expected).abs() < 1e-9, "{actual} != {expected}");
    }

    #[test]
    fn complete_graph_has_lambda2_equal_to_n() {
        for n in 2..7 {
            let edges: Vec<(usize, usize)> = (0..n).flat_map(|a| ((a + 1)..n).map(move |b| (a, b))).collect();
            let result = spectrum(&graph_laplacian(n, &edges));
            assert_close(result.lambda2, n as f64);
            assert_eq!(result.components, 1);
        }
    }

    #[test]
    fn path_and_cycle_match_their_closed_forms() {
        let n = 6;
        let path: Vec<(usize, usize)> = (0..n - 1).map(|i| (i, i + 1)).collect();
        let expected_path = 2.0 * (1.0 - (std::f64::consts::PI / n as f64).cos());
        assert_close(spectrum(&graph_laplacian(n, &path)).lambda2, expected_path);
        let mut cycle = path.clone();
        cycle.push((n - 1, 0));
        let expected_cycle = 2.0 * (1.0 - (2.0 * std::f64::consts::PI / n as f64).cos());
        assert_close(spectrum(&graph_laplacian(n, &cycle)).lambda2, expected_cycle);
    }

    #[test]
    fn split_team_has_zero_lambda2_and_counts_components() {
        let result = spectrum(&graph_laplacian(5, &[(0, 1), (2, 3)]));
        assert_eq!(result.lambda2, 0.0);
        assert_eq!(result.components, 3);
    }

    #[test]
    fn positions_within_range_are_linked() {
        let positions = [Point::new(0.0, 0.0), Point::new(1.0, 0.0), Point::new(2.0, 0.0)];
        let linked = connectivity(&positions, 1.0);
        assert_eq!(linked.components, 1);
        assert_close(linked.lambda2, 1.0);
        assert_eq!(connectivity(&positions, 0.5).components, 3);
    }

    #[test]
    fn relay_suggestion_bridges_the_two_closest_useful_robots() {
        let positions = [
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(5.0, 0.0),
            Point::new(6.0, 0.0),
        ];
        let suggestion = best_relay_link(&positions, 1.5).expect("team is split");
        assert_eq!(
            suggestion.robots,
            (1, 2),
            "linking the middle robots gives a path graph"
        );
        assert_close(suggestion.lambda2_with_link, 2.0 - 2f64.sqrt());
        assert!(best_relay_link(&positions, 10.0).is_none());
    }
}
