//! k-means clustering (Ridge 2014, Sec. 4.1.1.1), the base clusterer of the
//! meta-clustering of Sec. 4.2.2.1 (the partitions `C_k` of Eq. 4.24).
//!
//! Seeding is k-means++ (Arthur & Vassilvitskii 2007), refinement is Lloyd's
//! algorithm, and the best of several restarts by within-cluster sum of
//! squares `tr W_k` is kept. Everything is plain Euclidean geometry on a flat
//! row-major `&[f64]` of `n * dim` values.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::LearnerError;

/// One k-partition `C_k` of a point set (an element of the collection of
/// Eq. 4.24), as found by [`kmeans()`].
///
/// Labels are canonical: cluster 0 is the cluster of point 0, cluster 1 the
/// cluster of the first point not in cluster 0, and so on, so two runs that
/// find the same partition report identical `assignments` and `centroids`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Clustering {
    /// Number of clusters `k` (every cluster has at least one point).
    pub k: usize,
    /// Cluster index in `0..k` of every point, in point order.
    pub assignments: Vec<usize>,
    /// The `k` cluster means, `k * dim` values row-major.
    pub centroids: Vec<f64>,
    /// Dimension of the points and centroids.
    pub dim: usize,
    /// Within-cluster sum of squares `tr W_k` (the dispersion used by
    /// Eqs. 4.27 and 4.29): `sum_i |x_i - c_{a(i)}|^2`, the centroids being the
    /// means of their clusters.
    #[serde(with = "super::nonfinite")]
    pub within_ss: f64,
}

impl Clustering {
    /// Index of the centroid nearest to `x` in Euclidean distance (the
    /// nearest-prototype rule of Eq. 4.6, applied to the meta-cluster means).
    ///
    /// Following the crate's missing-value convention, NaN components of `x`
    /// take no part in the distance (so an all-NaN `x` is equally near every
    /// centroid). `x` should have `dim` values; extra values are ignored and a
    /// shorter `x` is compared on its leading components. Ties go to the lowest
    /// index; a clustering with `k == 0` or `dim == 0` returns 0.
    pub fn nearest_centroid(&self, x: &[f64]) -> usize {
        if self.dim == 0 {
            return 0;
        }
        let mut best = 0;
        let mut best_d = f64::INFINITY;
        for (j, c) in self.centroids.chunks_exact(self.dim).take(self.k).enumerate() {
            let d: f64 = x
                .iter()
                .zip(c)
                .filter(|(xi, _)| !xi.is_nan())
                .map(|(xi, ci)| (xi - ci) * (xi - ci))
                .sum();
            if d < best_d {
                best = j;
                best_d = d;
            }
        }
        best
    }
}

/// Checks a flat point buffer and returns the number of points `n`.
///
/// Errors: `dim == 0`, a length that is not a multiple of `dim`, or a
/// non-finite coordinate (NaN or infinite: the meta-clustering has no
/// missing-value handling, its inputs are codebook prototypes).
pub(crate) fn check_points(points: &[f64], dim: usize) -> Result<usize, LearnerError> {
    if dim == 0 {
        return Err(LearnerError::invalid("dim", dim, "an integer >= 1"));
    }
    let n = points.len() / dim;
    if points.len() % dim != 0 {
        return Err(LearnerError::DimensionMismatch {
            what: format!("point {n} (the trailing values of the point buffer)"),
            expected: dim,
            got: points.len() % dim,
        });
    }
    if let Some(pos) = points.iter().position(|v| !v.is_finite()) {
        let (i, j) = (pos / dim, pos % dim);
        if points[pos].is_nan() {
            return Err(LearnerError::invalid(
                "points",
                format!("NaN at point {i}, feature {j}"),
                "finite coordinates (meta-clustering takes no missing values)",
            ));
        }
        return Err(LearnerError::NonFinite {
            what: format!("meta-clustering point {i}"),
            index: j,
        });
    }
    Ok(n)
}

/// k-means with k-means++ seeding and Lloyd iterations; the best of
/// `restarts` runs by `within_ss` (`tr W_k`) is returned (the first run wins
/// ties). Produces one partition `C_k` of Eq. 4.24.
///
/// * Assignment ties go to the lowest centroid index.
/// * A cluster left empty by an assignment step is re-seeded with the point
///   farthest from its own centroid (taken from a cluster of two or more
///   points, which always exists since `k <= n`), so every returned cluster
///   is non-empty, even on data with coincident points.
/// * A run stops when an assignment step (after re-seeding) changes no
///   label, or after `max_iterations` steps; the centroids are always the
///   means of the returned clusters.
///
/// `k == 1` is allowed (Krzanowski–Lai needs `tr W_1`, Eq. 4.29); `k <= n`
/// is required. Errors: `dim == 0`, a length not a multiple of `dim`,
/// non-finite coordinates, no points, `k` outside `1..=n`, `restarts == 0`
/// or `max_iterations == 0`. The same generator state gives a bit-identical
/// result.
pub fn kmeans<R: Rng + ?Sized>(
    points: &[f64],
    dim: usize,
    k: usize,
    restarts: usize,
    max_iterations: usize,
    rng: &mut R,
) -> Result<Clustering, LearnerError> {
    let n = check_points(points, dim)?;
    if n == 0 {
        return Err(LearnerError::InsufficientData(
            "k-means needs at least one point".to_string(),
        ));
    }
    if k == 0 || k > n {
        return Err(LearnerError::invalid(
            "k",
            k,
            format!("an integer in 1..={n} (the number of points)"),
        ));
    }
    if restarts == 0 {
        return Err(LearnerError::invalid("restarts", restarts, "an integer >= 1"));
    }
    if max_iterations == 0 {
        return Err(LearnerError::invalid(
            "max_iterations",
            max_iterations,
            "an integer >= 1",
        ));
    }
    let mut ws = Workspace::new(n, dim, k);
    Ok(ws.run(points, k, restarts, max_iterations, rng))
}

/// Checks point weights: one per point, each a finite multiplicity ≥ 1
/// (below 1 the pair counts of the adjusted Rand index and the `n − k` of
/// Calinski–Harabasz lose their meaning).
pub(crate) fn check_weights(weights: &[f64], n: usize) -> Result<(), LearnerError> {
    if weights.len() != n {
        return Err(LearnerError::DimensionMismatch {
            what: "point weights".to_string(),
            expected: n,
            got: weights.len(),
        });
    }
    if let Some(i) = weights.iter().position(|w| !(w.is_finite() && *w >= 1.0)) {
        return Err(LearnerError::invalid(
            "weights",
            format!("{} at point {i}", weights[i]),
            "finite multiplicities >= 1",
        ));
    }
    Ok(())
}

/// Reusable buffers for k-means on `n` points of `dim` values with up to
/// `max_k` clusters, so that the Lloyd loop allocates nothing.
///
/// The points may carry weights, multiplicities ≥ 1
/// ([`Workspace::with_weights`]): k-means then
/// minimises `Σ_i w_i |x_i − c_{a(i)}|²`, its centroids are weighted means
/// and its k-means++ draws are proportional to `w_i D²(x_i)` (the first
/// centre proportional to `w_i`). For an integer weight this is k-means on
/// the point repeated `w_i` times. Unit weights (the default) give the
/// unweighted algorithm bit for bit.
pub(crate) struct Workspace {
    n: usize,
    dim: usize,
    max_k: usize,
    /// `None`: every weight is 1.
    weights: Option<Vec<f64>>,
    /// Weight of each cluster (its point count when unweighted).
    mass: Vec<f64>,
    centroids: Vec<f64>,
    sums: Vec<f64>,
    counts: Vec<usize>,
    labels: Vec<usize>,
    prev: Vec<usize>,
    own_d2: Vec<f64>,
    best_labels: Vec<usize>,
    best_centroids: Vec<f64>,
}

impl Workspace {
    /// Buffers for up to `max_k` clusters.
    pub(crate) fn new(n: usize, dim: usize, max_k: usize) -> Self {
        Workspace {
            n,
            dim,
            max_k,
            weights: None,
            mass: vec![0.0; max_k],
            centroids: vec![0.0; max_k * dim],
            sums: vec![0.0; max_k * dim],
            counts: vec![0; max_k],
            labels: vec![0; n],
            prev: vec![0; n],
            own_d2: vec![0.0; n],
            best_labels: vec![0; n],
            best_centroids: vec![0.0; max_k * dim],
        }
    }

    /// The same buffers for weighted points (checked by the caller, one
    /// finite weight ≥ 1 per point). All-unit weights are the
    /// unweighted workspace.
    pub(crate) fn with_weights(mut self, weights: &[f64]) -> Self {
        debug_assert_eq!(weights.len(), self.n);
        self.weights = if weights.iter().all(|&w| w == 1.0) {
            None
        } else {
            Some(weights.to_vec())
        };
        self
    }

    /// Weight of point `i`.
    #[inline]
    fn weight(&self, i: usize) -> f64 {
        self.weights.as_ref().map_or(1.0, |w| w[i])
    }

    /// Best-of-`restarts` k-means on already validated input
    /// (`1 <= k <= min(n, max_k)`, `restarts >= 1`, `max_iterations >= 1`).
    pub(crate) fn run<R: Rng + ?Sized>(
        &mut self,
        points: &[f64],
        k: usize,
        restarts: usize,
        max_iterations: usize,
        rng: &mut R,
    ) -> Clustering {
        debug_assert!(k >= 1 && k <= self.n && k <= self.max_k);
        debug_assert_eq!(points.len(), self.n * self.dim);
        let kd = k * self.dim;
        let mut best_ss = f64::INFINITY;
        for r in 0..restarts.max(1) {
            let ss = self.lloyd(points, k, max_iterations.max(1), rng);
            if r == 0 || ss < best_ss {
                best_ss = ss;
                self.best_labels.copy_from_slice(&self.labels);
                self.best_centroids[..kd].copy_from_slice(&self.centroids[..kd]);
            }
        }
        self.canonical(k, best_ss)
    }

    /// One k-means++ seeding followed by Lloyd iterations; returns `tr W_k`
    /// of the final partition (left in `labels` / `centroids`).
    fn lloyd<R: Rng + ?Sized>(&mut self, points: &[f64], k: usize, max_iterations: usize, rng: &mut R) -> f64 {
        let (n, dim) = (self.n, self.dim);
        self.seed_plus_plus(points, k, rng);
        self.prev.fill(usize::MAX);
        for _ in 0..max_iterations {
            // Assignment step (ties to the lowest index).
            self.counts[..k].fill(0);
            for i in 0..n {
                let x = &points[i * dim..(i + 1) * dim];
                let (j, d2) = nearest(x, &self.centroids[..k * dim], dim);
                self.labels[i] = j;
                self.own_d2[i] = d2;
                self.counts[j] += 1;
            }
            self.reseed_empty(k);
            if self.labels == self.prev {
                break;
            }
            self.prev.copy_from_slice(&self.labels);
            // Update step: centroids are the cluster means.
            self.update_means(points, k);
        }
        weighted_within_ss(
            points,
            dim,
            &self.labels,
            &self.centroids[..k * dim],
            self.weights.as_deref(),
        )
    }

    /// k-means++ seeding: the first centre uniformly at random, each further
    /// centre drawn with probability proportional to its squared distance to
    /// the nearest centre chosen so far. If every point already coincides
    /// with a centre, the next centre is drawn uniformly (the resulting empty
    /// cluster is re-seeded by the Lloyd loop).
    fn seed_plus_plus<R: Rng + ?Sized>(&mut self, points: &[f64], k: usize, rng: &mut R) {
        let (n, dim) = (self.n, self.dim);
        let first = match &self.weights {
            None => rng.random_range(0..n),
            Some(w) => draw(w.iter().copied(), w.iter().sum(), rng).unwrap_or(n - 1),
        };
        self.centroids[..dim].copy_from_slice(&points[first * dim..(first + 1) * dim]);
        // `own_d2` holds the squared distance to the nearest chosen centre.
        for i in 0..n {
            self.own_d2[i] = sq_dist(&points[i * dim..(i + 1) * dim], &self.centroids[..dim]);
        }
        for c in 1..k {
            let pick = match &self.weights {
                None => {
                    let total: f64 = self.own_d2.iter().sum();
                    draw(self.own_d2.iter().copied(), total, rng)
                }
                Some(w) => {
                    let mass = || self.own_d2.iter().zip(w).map(|(d2, w)| d2 * w);
                    draw(mass(), mass().sum(), rng)
                }
            }
            .unwrap_or_else(|| rng.random_range(0..n));
            let centre = &mut self.centroids[c * dim..(c + 1) * dim];
            centre.copy_from_slice(&points[pick * dim..(pick + 1) * dim]);
            for i in 0..n {
                let d2 = sq_dist(&points[i * dim..(i + 1) * dim], centre);
                if d2 < self.own_d2[i] {
                    self.own_d2[i] = d2;
                }
            }
        }
    }

    /// Moves, for each empty cluster, the point farthest from its centroid
    /// (among clusters with at least two points) into it.
    fn reseed_empty(&mut self, k: usize) {
        for j in 0..k {
            if self.counts[j] != 0 {
                continue;
            }
            let mut far = None;
            let mut far_d = f64::NEG_INFINITY;
            for i in 0..self.n {
                if self.counts[self.labels[i]] > 1 && self.own_d2[i] > far_d {
                    far = Some(i);
                    far_d = self.own_d2[i];
                }
            }
            if let Some(i) = far {
                self.counts[self.labels[i]] -= 1;
                self.labels[i] = j;
                self.counts[j] = 1;
                self.own_d2[i] = 0.0;
            }
        }
    }

    /// Sets every centroid to the mean of its cluster (clusters are non-empty
    /// after [`Workspace::reseed_empty`]; an empty one would keep its centre).
    fn update_means(&mut self, points: &[f64], k: usize) {
        let dim = self.dim;
        self.sums[..k * dim].fill(0.0);
        self.mass[..k].fill(0.0);
        for i in 0..self.n {
            let l = self.labels[i];
            let w = self.weight(i);
            self.mass[l] += w;
            let s = &mut self.sums[l * dim..(l + 1) * dim];
            for (s, x) in s.iter_mut().zip(&points[i * dim..(i + 1) * dim]) {
                *s += w * x;
            }
        }
        for j in 0..k {
            if self.counts[j] == 0 {
                continue;
            }
            let m = self.mass[j];
            let c = &mut self.centroids[j * dim..(j + 1) * dim];
            for (c, s) in c.iter_mut().zip(&self.sums[j * dim..(j + 1) * dim]) {
                *c = s / m;
            }
        }
    }

    /// Builds the result from the best run, relabelling clusters in order of
    /// first appearance.
    fn canonical(&self, k: usize, within_ss: f64) -> Clustering {
        let dim = self.dim;
        let mut new_of_old = vec![usize::MAX; k];
        let mut next = 0;
        let mut assignments = Vec::with_capacity(self.n);
        for &l in &self.best_labels {
            if new_of_old[l] == usize::MAX {
                new_of_old[l] = next;
                next += 1;
            }
            assignments.push(new_of_old[l]);
        }
        // Every cluster is non-empty, so `next == k`; be defensive anyway.
        for slot in new_of_old.iter_mut().filter(|s| **s == usize::MAX) {
            *slot = next;
            next += 1;
        }
        let mut centroids = vec![0.0; k * dim];
        for (old, &new) in new_of_old.iter().enumerate() {
            centroids[new * dim..(new + 1) * dim].copy_from_slice(&self.best_centroids[old * dim..(old + 1) * dim]);
        }
        Clustering {
            k,
            assignments,
            centroids,
            dim,
            within_ss,
        }
    }
}

/// Squared Euclidean distance.
#[inline]
pub(crate) fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Nearest centroid (lowest index on ties) and its squared distance.
#[inline]
fn nearest(x: &[f64], centroids: &[f64], dim: usize) -> (usize, f64) {
    let mut best = 0;
    let mut best_d = f64::INFINITY;
    for (j, c) in centroids.chunks_exact(dim).enumerate() {
        let d = sq_dist(x, c);
        if d < best_d {
            best = j;
            best_d = d;
        }
    }
    (best, best_d)
}

/// `tr W = sum_i |x_i - c_{l(i)}|^2` for given labels and centroids.
pub(crate) fn within_ss(points: &[f64], dim: usize, labels: &[usize], centroids: &[f64]) -> f64 {
    points
        .chunks_exact(dim)
        .zip(labels)
        .map(|(x, &l)| sq_dist(x, &centroids[l * dim..(l + 1) * dim]))
        .sum()
}

/// `tr W = sum_i w_i |x_i - c_{l(i)}|^2`; `None` is unit weights.
pub(crate) fn weighted_within_ss(
    points: &[f64],
    dim: usize,
    labels: &[usize],
    centroids: &[f64],
    weights: Option<&[f64]>,
) -> f64 {
    match weights {
        None => within_ss(points, dim, labels, centroids),
        Some(w) => points
            .chunks_exact(dim)
            .zip(labels)
            .zip(w)
            .map(|((x, &l), w)| w * sq_dist(x, &centroids[l * dim..(l + 1) * dim]))
            .sum(),
    }
}

/// Draws an index with probability proportional to its mass (the masses
/// summing to `total`), or `None` when the total is not positive and finite.
/// Zero masses are never drawn.
fn draw<R: Rng + ?Sized>(masses: impl Iterator<Item = f64>, total: f64, rng: &mut R) -> Option<usize> {
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    let r = rng.random::<f64>() * total;
    let mut acc = 0.0;
    let mut last_positive = 0;
    for (i, m) in masses.enumerate() {
        if m > 0.0 {
            acc += m;
            last_positive = i;
            if acc > r {
                return Some(i);
            }
        }
    }
    // Rounding can leave `acc` just short of `r`.
    Some(last_positive)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    #[test]
    fn two_groups_in_1d() {
        // {0, 1, 2} and {10, 11}: centroids 1 and 10.5,
        // tr W = (1 + 0 + 1) + (0.25 + 0.25) = 2.5.
        let pts = [0.0, 10.0, 1.0, 11.0, 2.0];
        let c = kmeans(&pts, 1, 2, 3, 100, &mut rng(1)).unwrap();
        assert_eq!(c.assignments, vec![0, 1, 0, 1, 0]);
        assert_eq!(c.centroids, vec![1.0, 10.5]);
        assert!((c.within_ss - 2.5).abs() < 1e-12);
        assert_eq!(c.nearest_centroid(&[3.0]), 0);
        assert_eq!(c.nearest_centroid(&[7.0]), 1);
    }

    #[test]
    fn k_one_is_the_total_scatter() {
        // Mean 1.5 of {0, 1, 2, 3}: tr W_1 = 2.25 + 0.25 + 0.25 + 2.25 = 5.
        let pts = [0.0, 1.0, 2.0, 3.0];
        let c = kmeans(&pts, 1, 1, 2, 10, &mut rng(2)).unwrap();
        assert_eq!(c.assignments, vec![0; 4]);
        assert_eq!(c.centroids, vec![1.5]);
        assert!((c.within_ss - 5.0).abs() < 1e-12);
    }

    #[test]
    fn k_equal_n_puts_every_point_alone() {
        let pts = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 5.0, 5.0];
        let c = kmeans(&pts, 2, 4, 2, 50, &mut rng(3)).unwrap();
        assert_eq!(c.assignments, vec![0, 1, 2, 3]);
        assert_eq!(c.within_ss, 0.0);
        assert_eq!(c.centroids, pts.to_vec());
    }

    #[test]
    fn coincident_points_never_leave_a_cluster_empty() {
        // Two distinct locations, four clusters: re-seeding must keep every
        // cluster non-empty.
        let pts = [1.0, 1.0, 1.0, 1.0, 1.0, 7.0, 7.0, 7.0];
        for seed in 0..20 {
            let c = kmeans(&pts, 1, 4, 2, 100, &mut rng(seed)).unwrap();
            let mut counts = [0usize; 4];
            for &a in &c.assignments {
                counts[a] += 1;
            }
            assert!(counts.iter().all(|&m| m > 0), "{counts:?}");
            assert_eq!(c.within_ss, 0.0);
        }
        // All points identical.
        let same = [2.0; 6];
        let c = kmeans(&same, 2, 3, 2, 100, &mut rng(9)).unwrap();
        let mut counts = [0usize; 3];
        for &a in &c.assignments {
            counts[a] += 1;
        }
        assert!(counts.iter().all(|&m| m > 0));
    }

    #[test]
    fn same_seed_same_result() {
        let pts: Vec<f64> = (0..60).map(|i| ((i * 37) % 17) as f64 * 0.3).collect();
        let a = kmeans(&pts, 3, 4, 5, 100, &mut rng(42)).unwrap();
        let b = kmeans(&pts, 3, 4, 5, 100, &mut rng(42)).unwrap();
        assert_eq!(a, b);
        // within_ss is the dispersion of the reported partition.
        let w = within_ss(&pts, 3, &a.assignments, &a.centroids);
        assert!((w - a.within_ss).abs() <= 1e-12 * w.max(1.0));
    }

    #[test]
    fn more_restarts_never_worse() {
        let pts: Vec<f64> = (0..80).map(|i| ((i * 53) % 29) as f64).collect();
        let one = kmeans(&pts, 2, 6, 1, 100, &mut rng(5)).unwrap();
        let mut r = rng(5);
        let many = kmeans(&pts, 2, 6, 10, 100, &mut r).unwrap();
        // The first restart of `many` is the run of `one`.
        assert!(many.within_ss <= one.within_ss);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut r = rng(0);
        assert!(kmeans(&[1.0, 2.0], 0, 1, 1, 1, &mut r).is_err());
        assert!(kmeans(&[1.0, 2.0, 3.0], 2, 1, 1, 1, &mut r).is_err());
        assert!(kmeans(&[], 2, 1, 1, 1, &mut r).is_err());
        assert!(kmeans(&[1.0, 2.0], 1, 0, 1, 1, &mut r).is_err());
        assert!(kmeans(&[1.0, 2.0], 1, 3, 1, 1, &mut r).is_err());
        assert!(kmeans(&[1.0, 2.0], 1, 1, 0, 1, &mut r).is_err());
        assert!(kmeans(&[1.0, 2.0], 1, 1, 1, 0, &mut r).is_err());
        assert!(kmeans(&[1.0, f64::NAN], 1, 1, 1, 1, &mut r).is_err());
        assert!(kmeans(&[1.0, f64::INFINITY], 1, 1, 1, 1, &mut r).is_err());
    }

    #[test]
    fn nearest_centroid_skips_missing_and_degenerate() {
        let c = Clustering {
            k: 2,
            assignments: vec![0, 1],
            centroids: vec![0.0, 0.0, 10.0, 1.0],
            dim: 2,
            within_ss: 0.0,
        };
        assert_eq!(c.nearest_centroid(&[9.0, 0.0]), 1);
        assert_eq!(c.nearest_centroid(&[f64::NAN, 0.9]), 1);
        assert_eq!(c.nearest_centroid(&[f64::NAN, f64::NAN]), 0);
        assert_eq!(c.nearest_centroid(&[]), 0);
        let empty = Clustering {
            k: 0,
            assignments: vec![],
            centroids: vec![],
            dim: 0,
            within_ss: 0.0,
        };
        assert_eq!(empty.nearest_centroid(&[1.0]), 0);
    }
}
