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
    // Eigenvalues only: the same values as a full decomposition (the same rotations of the
    // tridiagonal form), without accumulating the O(n³) eigenvectors.
    let mut eigenvalues: Vec<f64> = laplacian.symmetric_eigenvalues().iter().copied().collect();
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

/// [`connectivity`] that counts components first ([`component_count`]) and skips the
/// eigen-decomposition when the team is split (λ2 is then exactly 0): the common case on large
/// floors, where it saves the O(n²) matrix and the O(n³) work.
pub fn fast_connectivity(positions: &[Point], range: f64) -> Connectivity {
    let components = component_count(positions, range);
    if components > 1 {
        return Connectivity {
            lambda2: 0.0,
            components,
        };
    }
    spectrum(&laplacian(&adjacency(positions, range)))
}

/// Connected components of the communication graph of robots at `positions` (links up to
/// `range` metres, as in [`adjacency`]), found with a union–find over a uniform grid of
/// `range`-sized cells, so that only robots in neighbouring cells are compared: O(n) for teams
/// spread over a floor instead of the O(n²) of a dense adjacency matrix.
pub fn component_count(positions: &[Point], range: f64) -> usize {
    let n = positions.len();
    if n < 2 {
        return n;
    }
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut vertex: usize) -> usize {
        while parent[vertex] != vertex {
            parent[vertex] = parent[parent[vertex]];
            vertex = parent[vertex];
        }
        vertex
    }
    let mut components = n;
    let mut link = |parent: &mut [usize], a: usize, b: usize| {
        let (ra, rb) = (root(parent, a), root(parent, b));
        if ra != rb {
            parent[ra] = rb;
            components -= 1;
        }
    };
    if !(range.is_finite() && range > 0.0) {
        for a in 0..n {
            for b in a + 1..n {
                if distance(positions[a], positions[b]) <= range {
                    link(&mut parent, a, b);
                }
            }
        }
        return components;
    }
    let (mut low, mut high) = (positions[0], positions[0]);
    for p in positions {
        low = Point::new(low.x.min(p.x), low.y.min(p.y));
        high = Point::new(high.x.max(p.x), high.y.max(p.y));
    }
    // At most about 4n cells: a sparse team over a wide floor gets larger cells (still correct,
    // only with more comparisons per cell).
    let (width, height) = (high.x - low.x, high.y - low.y);
    let side = range
        .max((width * height / (4 * n) as f64).sqrt())
        .max(width.max(height) / (4 * n) as f64);
    let columns = (width / side) as usize + 1;
    let rows = (height / side) as usize + 1;
    let cell_of = |p: Point| {
        let column = (((p.x - low.x) / side) as usize).min(columns - 1);
        let row = (((p.y - low.y) / side) as usize).min(rows - 1);
        row * columns + column
    };
    // Robots bucketed by cell: a counting sort into `order`, cell c holding
    // order[start[c]..start[c + 1]].
    let mut start = vec![0u32; columns * rows + 1];
    let cells: Vec<usize> = positions.iter().map(|&p| cell_of(p)).collect();
    for &cell in &cells {
        start[cell + 1] += 1;
    }
    for cell in 0..columns * rows {
        start[cell + 1] += start[cell];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; n];
    for (robot, &cell) in cells.iter().enumerate() {
        order[fill[cell] as usize] = robot as u32;
        fill[cell] += 1;
    }
    let members = |column: usize, row: usize| {
        let cell = row * columns + column;
        &order[start[cell] as usize..start[cell + 1] as usize]
    };
    for row in 0..rows {
        for column in 0..columns {
            let here = members(column, row);
            if here.is_empty() {
                continue;
            }
            let neighbours = [(0isize, 0isize), (1, -1), (1, 0), (1, 1), (0, 1)];
            for (dx, dy) in neighbours {
                let (other_column, other_row) = (column as isize + dx, row as isize + dy);
                if other_column < 0
                    || other_row < 0
                    || other_column as usize >= columns
                    || other_row as usize >= rows
                {
                    continue;
                }
                let there = members(other_column as usize, other_row as usize);
                for (k, &a) in here.iter().enumerate() {
                    let candidates = if (dx, dy) == (0, 0) {
                        &there[k + 1..]
                    } else {
                        there
                    };
                    for &b in candidates {
                        if distance(positions[a as usize], positions[b as usize]) <= range {
                            link(&mut parent, a as usize, b as usize);
                        }
                    }
                }
            }
        }
    }
    components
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

/// Most cross-component links whose λ2 is evaluated by [`best_relay_link`]: the shortest gaps.
pub const RELAY_CANDIDATES: usize = 32;

/// When the communication graph is split, the cross-component link that maximises λ2(L + L_ij)
/// among the [`RELAY_CANDIDATES`] shortest cross-component gaps (every such link in teams of up
/// to 9 robots; in larger teams a relay across a long gap is no practical suggestion, and each
/// candidate costs an eigen-decomposition); ties (e.g. more than two components, where one link
/// cannot reconnect the team) go to the shorter gap. `None` when the team is connected or has
/// fewer than two robots.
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
    let mut links: Vec<(f64, usize, usize)> = Vec::new();
    for i in 0..positions.len() {
        for j in (i + 1)..positions.len() {
            if component[i] != component[j] {
                links.push((distance(positions[i], positions[j]), i, j));
            }
        }
    }
    if links.len() > RELAY_CANDIDATES {
        links.select_nth_unstable_by(RELAY_CANDIDATES - 1, |a, b| a.0.total_cmp(&b.0));
        links.truncate(RELAY_CANDIDATES);
    }
    links.sort_by_key(|&(_, i, j)| (i, j));
    let large = reconnects && positions.len() > DIRECT_RELAY_TEAM;
    let decomposed = large.then(|| SymmetricEigen::new(base.clone()));
    let mut best: Option<RelaySuggestion> = None;
    for &(_, i, j) in &links {
        {
            let lambda2_with_link = match &decomposed {
                _ if !reconnects => 0.0,
                Some(decomposed) => lambda2_with_link_by_update(decomposed, i, j),
                None => lambda2_with_link_directly(&base, i, j),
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

/// Largest team whose relay candidates each get their own eigen-decomposition
/// ([`lambda2_with_link_directly`]); larger teams share one ([`lambda2_with_link_by_update`]),
/// which turns 32 O(n³) decompositions into one and O(n) per candidate.
const DIRECT_RELAY_TEAM: usize = 48;

/// λ2 of the team with Laplacian `base` (split in exactly two components) once robots `i` and `j`
/// are linked: the spectrum of L + L_ij, decomposed.
fn lambda2_with_link_directly(base: &DMatrix<f64>, i: usize, j: usize) -> f64 {
    let mut candidate = base.clone();
    candidate[(i, i)] += 1.0;
    candidate[(j, j)] += 1.0;
    candidate[(i, j)] -= 1.0;
    candidate[(j, i)] -= 1.0;
    spectrum(&candidate).lambda2
}

/// [`lambda2_with_link_directly`] from the eigen-decomposition L = Q Λ Qᵀ of a Laplacian split in
/// exactly two components, as a rank-one update: L + L_ij = L + v vᵀ with v = e_i − e_j. With
/// z = Qᵀ v (z_k = q_k[i] − q_k[j]), the eigenvalues of the update that are not eigenvalues of L
/// are the roots of the secular equation f(μ) = 1 + Σ_k z_k² / (λ_k − μ) (Golub 1973). The null
/// space of L (the two components' indicator vectors) keeps 0 for the constant vector, and f is
/// increasing on (0, q), q the smallest positive eigenvalue of L; by interlacing λ2 of the update
/// lies in (0, q], so it is f's root there or q itself when f < 0 on all of it. Found by
/// bisection to the last bits, so it agrees with the direct decomposition to about 1e-12.
fn lambda2_with_link_by_update(decomposed: &SymmetricEigen<f64, nalgebra::Dyn>, i: usize, j: usize) -> f64 {
    let n = decomposed.eigenvalues.len();
    let tolerance = ZERO_EIGENVALUE_TOLERANCE * n as f64;
    let mut null_weight = 0.0;
    let mut poles: Vec<(f64, f64)> = Vec::with_capacity(n);
    for k in 0..n {
        let vector = decomposed.eigenvectors.column(k);
        let z = vector[i] - vector[j];
        let value = decomposed.eigenvalues[k];
        if value.abs() <= tolerance {
            null_weight += z * z;
        } else {
            poles.push((value, z * z));
        }
    }
    let largest = poles.iter().map(|pole| pole.0).fold(0.0, f64::max);
    // No positive eigenvalue: two isolated robots, whose link gives λ2 = |v|² = 2.
    let smallest_positive = poles.iter().map(|pole| pole.0).fold(f64::INFINITY, f64::min);
    let upper = if smallest_positive.is_finite() {
        smallest_positive
    } else {
        largest + 2.0
    };
    let secular = |mu: f64| {
        1.0 - null_weight / mu
            + poles
                .iter()
                .map(|&(value, weight)| weight / (value - mu))
                .sum::<f64>()
    };
    let (mut low, mut high) = (0.0, upper);
    for _ in 0..200 {
        let middle = 0.5 * (low + high);
        if middle <= low || middle >= high {
            break;
        }
        if secular(middle) < 0.0 {
            low = middle;
        } else {
            high = middle;
        }
    }
    high.min(upper)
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
    fn grid_component_count_agrees_with_the_adjacency_matrix() {
        let mut next = crate::geometry::uniform(7);
        for team in 0..200 {
            let n = 1 + team % 40;
            let size = 2.0 + (team % 7) as f64 * 5.0;
            let positions: Vec<Point> = (0..n)
                .map(|_| Point::new(next() * size - 3.0, next() * size))
                .collect();
            // Points exactly at the range, across cell borders, count as linked.
            let mut positions = positions;
            positions.push(Point::new(-5.0, 0.0));
            positions.push(Point::new(-2.5, 0.0));
            for range in [0.5, 2.5, 4.0] {
                let labels = component_labels(&adjacency(&positions, range));
                let expected = labels.iter().copied().max().map_or(0, |m| m + 1);
                assert_eq!(
                    component_count(&positions, range),
                    expected,
                    "team {team} range {range}"
                );
            }
        }
        assert_eq!(component_count(&[], 1.0), 0);
        assert_eq!(component_count(&[Point::new(1.0, 1.0)], 1.0), 1);
    }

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
    fn relay_lambda2_by_rank_one_update_matches_the_direct_decomposition() {
        let mut next = crate::geometry::uniform(11);
        let mut compared = 0;
        for team in 0..40 {
            // Two clusters far apart (always exactly two components after the filter below),
            // with repeated eigenvalues from symmetric layouts in some teams.
            let n = 3 + team % 60;
            let positions: Vec<Point> = (0..n)
                .map(|k| {
                    let (x, y) = if team % 5 == 0 {
                        ((k / 2) as f64, (k % 2) as f64)
                    } else {
                        (next() * 6.0, next() * 6.0)
                    };
                    let offset = if k % 2 == 0 { 0.0 } else { 20.0 };
                    Point::new(x + offset, y)
                })
                .collect();
            let adjacency = adjacency(&positions, 2.5);
            let labels = component_labels(&adjacency);
            if labels.iter().copied().max() != Some(1) {
                continue;
            }
            let base = laplacian(&adjacency);
            let decomposed = SymmetricEigen::new(base.clone());
            for (i, j) in [(0, 1), (n - 2, n - 1), (0, n - 1)] {
                if labels[i] == labels[j] {
                    continue;
                }
                let direct = lambda2_with_link_directly(&base, i, j);
                let updated = lambda2_with_link_by_update(&decomposed, i, j);
                assert!(
                    (direct - updated).abs() <= 1e-9 * (1.0 + direct),
                    "team {team} link {i}-{j}: {direct} vs {updated}"
                );
                compared += 1;
            }
        }
        assert!(compared > 20, "only {compared} links compared");
        let pair = SymmetricEigen::new(DMatrix::zeros(2, 2));
        assert!((lambda2_with_link_by_update(&pair, 0, 1) - 2.0).abs() < 1e-12);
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
