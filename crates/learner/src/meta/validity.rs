//! The five cluster validity indices of Ridge (2014), Sec. 4.2.2.1
//! (Eqs. 4.25–4.31), in their standard definitions (see the project's
//! reading notes): Davies–Bouldin (1979), Dunn (1974), Calinski–Harabasz
//! (1974), Krzanowski–Lai (1988) and the silhouette of Rousseeuw (1987).
//!
//! All distances are Euclidean. The public functions take a partition as
//! `(points, dim, assignments, k)`: `points` is a flat row-major buffer of
//! `n * dim` finite values and `assignments[i]` in `0..k` is point `i`'s
//! cluster. A malformed partition (`dim == 0`, a length that is not a
//! multiple of `dim`, a non-finite coordinate, `assignments.len() != n`, a
//! label `>= k`, or an empty cluster) is an error.
//!
//! # Degenerate cases
//!
//! None of these functions panics on finite input. An index that is
//! *undefined* returns `NaN` (the voting of Eq. 4.32 skips NaN); an index
//! whose denominator vanishes while its numerator does not returns
//! `+INFINITY` (the most extreme value, as a limit):
//!
//! | index | NaN when | `+INFINITY` when | other conventions |
//! | --- | --- | --- | --- |
//! | Davies–Bouldin | `k < 2` | two centroids coincide (`M_ij = 0`: not separated, worst) | — |
//! | Dunn | `k < 2` | every cluster has zero diameter and no two clusters touch | two clusters sharing a location give 0 |
//! | Calinski–Harabasz | `k < 2`, `k >= n`, or `tr W = tr B = 0` | `tr W = 0 < tr B` | — |
//! | Krzanowski–Lai | `k < 2`, `p == 0`, or `diff(k) = diff(k+1) = 0` | `diff(k+1) = 0 != diff(k)` | — |
//! | silhouette | `k < 2` (every value) | never | `s(i) = 0` in a singleton cluster and when `a(i) = b(i) = 0` |
//!
//! scikit-learn differs only in degenerate cases: its Davies–Bouldin returns
//! 0 when all intra-cluster distances or all centroid distances are ~0 and
//! treats a zero centroid distance as infinite (ratio 0), its
//! Calinski–Harabasz returns 1 when `tr W = 0`, and it raises an error for
//! `k < 2` or `k >= n`.

use serde::{Deserialize, Serialize};

use super::kmeans::{check_points, sq_dist};
use crate::error::LearnerError;

/// The five validity indices of Sec. 4.2.2.1, each of which casts one vote
/// in Eq. 4.32.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ValidityIndex {
    /// Davies–Bouldin, Eq. 4.25 (smaller is better).
    DaviesBouldin,
    /// Dunn, Eq. 4.26 (larger is better).
    Dunn,
    /// Calinski–Harabasz, Eq. 4.27 (larger is better).
    CalinskiHarabasz,
    /// Krzanowski–Lai, Eqs. 4.28–4.29 (larger is better).
    KrzanowskiLai,
    /// Silhouette index, Eq. 4.31 (larger is better).
    Silhouette,
}

impl ValidityIndex {
    /// All five indices, in the order of the functions `f_1 .. f_5` of
    /// Eq. 4.32 (also the order of [`super::MetaClustering::votes`]).
    pub const ALL: [ValidityIndex; 5] = [
        ValidityIndex::DaviesBouldin,
        ValidityIndex::Dunn,
        ValidityIndex::CalinskiHarabasz,
        ValidityIndex::KrzanowskiLai,
        ValidityIndex::Silhouette,
    ];

    /// Whether the index votes for its minimum (`f_1` of Eq. 4.32:
    /// Davies–Bouldin) rather than its maximum (`f_2 .. f_5`).
    pub fn prefers_smaller(self) -> bool {
        matches!(self, ValidityIndex::DaviesBouldin)
    }
}

/// Checks a partition and returns the cluster sizes.
fn check_partition(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> Result<Vec<usize>, LearnerError> {
    let n = check_points(points, dim)?;
    if n == 0 {
        return Err(LearnerError::InsufficientData(
            "a validity index needs at least one point".to_string(),
        ));
    }
    if assignments.len() != n {
        return Err(LearnerError::DimensionMismatch {
            what: "cluster assignments".to_string(),
            expected: n,
            got: assignments.len(),
        });
    }
    let mut counts = vec![0usize; k];
    for (i, &a) in assignments.iter().enumerate() {
        if a >= k {
            return Err(LearnerError::invalid(
                "assignments",
                format!("{a} at point {i}"),
                format!("a cluster index < k = {k}"),
            ));
        }
        counts[a] += 1;
    }
    if let Some(j) = counts.iter().position(|&m| m == 0) {
        return Err(LearnerError::InsufficientData(format!(
            "cluster {j} of {k} has no points"
        )));
    }
    Ok(counts)
}

/// Point weights of the meta-clustering: `None` is a weight of 1 for every
/// point. With weights, every index below is the index of the point set in
/// which point `i` stands for `w_i` points at one location (for integer
/// weights: the point repeated `w_i` times), except the silhouette's `a(i)`,
/// which averages over the *other* points only (see
/// [`silhouette_samples_from`]). Unit weights give the unweighted values
/// bit for bit.
pub(crate) type Weights<'a> = Option<&'a [f64]>;

#[inline]
fn weight(weights: Weights, i: usize) -> f64 {
    weights.map_or(1.0, |w| w[i])
}

/// The weight of every cluster, `Σ_{a(i) = l} w_i` (the cluster sizes as
/// `f64` when unweighted).
pub(crate) fn cluster_mass(assignments: &[usize], k: usize, weights: Weights) -> Vec<f64> {
    let mut mass = vec![0.0; k];
    for (i, &l) in assignments.iter().enumerate() {
        mass[l] += weight(weights, i);
    }
    mass
}

/// Cluster means (`k * dim` values) of a checked partition, weighted.
pub(crate) fn cluster_means(
    points: &[f64],
    dim: usize,
    assignments: &[usize],
    mass: &[f64],
    weights: Weights,
) -> Vec<f64> {
    let k = mass.len();
    let mut c = vec![0.0; k * dim];
    for (i, (x, &l)) in points.chunks_exact(dim).zip(assignments).enumerate() {
        let w = weight(weights, i);
        for (s, v) in c[l * dim..(l + 1) * dim].iter_mut().zip(x) {
            *s += w * v;
        }
    }
    for (row, &m) in c.chunks_exact_mut(dim).zip(mass) {
        for v in row {
            *v /= m;
        }
    }
    c
}

/// [`cluster_mass`] and [`cluster_means`] of a checked, unweighted partition.
fn unweighted_means(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> (Vec<f64>, Vec<f64>) {
    let mass = cluster_mass(assignments, k, None);
    let centroids = cluster_means(points, dim, assignments, &mass, None);
    (mass, centroids)
}

/// The symmetric `n x n` matrix of pairwise Euclidean distances, computed
/// once and shared by the silhouette (Eq. 4.30) and Dunn (Eq. 4.26) indices.
pub(crate) struct Distances {
    n: usize,
    d: Vec<f64>,
}

impl Distances {
    /// Pairwise distances of `n = points.len() / dim` points (`dim >= 1`).
    pub(crate) fn new(points: &[f64], dim: usize) -> Self {
        let n = points.len() / dim;
        let mut d = vec![0.0; n * n];
        for i in 0..n {
            let xi = &points[i * dim..(i + 1) * dim];
            for j in (i + 1)..n {
                let v = sq_dist(xi, &points[j * dim..(j + 1) * dim]).sqrt();
                d[i * n + j] = v;
                d[j * n + i] = v;
            }
        }
        Distances { n, d }
    }

    /// Row `i`: distances from point `i` to every point.
    #[inline]
    fn row(&self, i: usize) -> &[f64] {
        &self.d[i * self.n..(i + 1) * self.n]
    }
}

/// Davies–Bouldin index, Eq. 4.25, with Davies & Bouldin's (1979) choices
/// (as in scikit-learn): the intra-cluster distance `Δ(X_i) = S_i` is the
/// mean Euclidean distance of the cluster's points to its centroid and the
/// inter-cluster distance `δ(X_i, X_j) = M_ij` is the distance between the
/// centroids; `DB = (1/k) Σ_i max_{j≠i} (S_i + S_j) / M_ij`. Smaller is
/// better. NaN for `k < 2`; `+INFINITY` if two centroids coincide.
pub fn davies_bouldin(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> Result<f64, LearnerError> {
    check_partition(points, dim, assignments, k)?;
    let (mass, centroids) = unweighted_means(points, dim, assignments, k);
    Ok(davies_bouldin_from(points, dim, assignments, &mass, &centroids, None))
}

/// Eq. 4.25 on a checked partition with its cluster weights and centroids
/// (`S_i` the weighted mean distance to the centroid).
pub(crate) fn davies_bouldin_from(
    points: &[f64],
    dim: usize,
    assignments: &[usize],
    mass: &[f64],
    centroids: &[f64],
    weights: Weights,
) -> f64 {
    let k = mass.len();
    if k < 2 {
        return f64::NAN;
    }
    let mut s = vec![0.0; k];
    for (i, (x, &l)) in points.chunks_exact(dim).zip(assignments).enumerate() {
        s[l] += weight(weights, i) * sq_dist(x, &centroids[l * dim..(l + 1) * dim]).sqrt();
    }
    for (s, &m) in s.iter_mut().zip(mass) {
        *s /= m;
    }
    let mut total = 0.0;
    for i in 0..k {
        let ci = &centroids[i * dim..(i + 1) * dim];
        let mut worst = f64::NEG_INFINITY;
        for j in (0..k).filter(|&j| j != i) {
            let m = sq_dist(ci, &centroids[j * dim..(j + 1) * dim]).sqrt();
            let r = if m > 0.0 { (s[i] + s[j]) / m } else { f64::INFINITY };
            if r > worst {
                worst = r;
            }
        }
        total += worst;
    }
    total / k as f64
}

/// Dunn index, Eq. 4.26, with Dunn's (1974) choices: the inter-cluster
/// distance `δ(X_i, X_j)` is the single-linkage (closest pair) distance and
/// `Δ(X_l)` the cluster diameter (farthest pair);
/// `DU = min_{i≠j} δ(X_i, X_j) / max_l Δ(X_l)`. Larger is better. NaN for
/// `k < 2`; 0 when two clusters share a location (`min δ = 0`, whatever the
/// diameters); `+INFINITY` when `min δ > 0` and every diameter is 0.
pub fn dunn(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> Result<f64, LearnerError> {
    check_partition(points, dim, assignments, k)?;
    Ok(dunn_from(&Distances::new(points, dim), assignments, k))
}

/// Eq. 4.26 from the distance matrix of a checked partition. Weights do not
/// change it (repeating a point adds no pair distance beyond those there).
pub(crate) fn dunn_from(dist: &Distances, assignments: &[usize], k: usize) -> f64 {
    if k < 2 {
        return f64::NAN;
    }
    let mut min_sep = f64::INFINITY;
    let mut max_diam = 0.0f64;
    for i in 0..dist.n {
        let row = dist.row(i);
        let li = assignments[i];
        for (j, &d) in row.iter().enumerate().skip(i + 1) {
            if assignments[j] == li {
                max_diam = max_diam.max(d);
            } else {
                min_sep = min_sep.min(d);
            }
        }
    }
    if min_sep == 0.0 {
        0.0
    } else if max_diam == 0.0 {
        f64::INFINITY
    } else {
        min_sep / max_diam
    }
}

/// Calinski–Harabasz index, Eq. 4.27 in its standard form (the thesis's
/// second `k − 1` is a typo for `n − k`, see the reading notes):
/// `CH = (tr B_k / (k − 1)) / (tr W_k / (n − k))`, with
/// `tr B_k = Σ_j n_j |c_j − x̄|²` and `tr W_k = Σ_i |x_i − c_{a(i)}|²`
/// (scikit-learn's definition). Larger is better. NaN for `k < 2`, `k >= n`
/// or `tr W = tr B = 0`; `+INFINITY` when `tr W = 0 < tr B`.
pub fn calinski_harabasz(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> Result<f64, LearnerError> {
    check_partition(points, dim, assignments, k)?;
    let (mass, centroids) = unweighted_means(points, dim, assignments, k);
    Ok(calinski_harabasz_from(
        points,
        dim,
        assignments,
        &mass,
        &centroids,
        None,
    ))
}

/// Eq. 4.27 on a checked partition with its cluster weights and centroids;
/// weighted, `n` is the total weight and the scatters are weighted.
pub(crate) fn calinski_harabasz_from(
    points: &[f64],
    dim: usize,
    assignments: &[usize],
    mass: &[f64],
    centroids: &[f64],
    weights: Weights,
) -> f64 {
    let k = mass.len();
    let n: f64 = mass.iter().sum();
    if k < 2 || k >= assignments.len() || k as f64 >= n {
        return f64::NAN;
    }
    let mut mean = vec![0.0; dim];
    for (i, x) in points.chunks_exact(dim).enumerate() {
        let w = weight(weights, i);
        for (m, v) in mean.iter_mut().zip(x) {
            *m += w * v;
        }
    }
    for m in &mut mean {
        *m /= n;
    }
    let tr_b: f64 = centroids
        .chunks_exact(dim)
        .zip(mass)
        .map(|(c, &m)| m * sq_dist(c, &mean))
        .sum();
    let tr_w = super::kmeans::weighted_within_ss(points, dim, assignments, centroids, weights);
    if tr_w == 0.0 {
        return if tr_b > 0.0 { f64::INFINITY } else { f64::NAN };
    }
    tr_b * (n - k as f64) / (tr_w * (k - 1) as f64)
}

/// Krzanowski–Lai index, Eqs. 4.28–4.29:
/// `KL(k) = |diff(k)| / |diff(k + 1)|` with
/// `diff(k) = (k − 1)^{2/p} tr W_{k−1} − k^{2/p} tr W_k`, from the
/// within-cluster dispersions `w_prev = tr W_{k−1}`, `w_k = tr W_k` and
/// `w_next = tr W_{k+1}` of the best `k − 1`, `k` and `k + 1` partitions and
/// the dimension `p`. Larger is better. NaN for `k < 2`, `p == 0`, NaN input
/// or `diff(k) = diff(k + 1) = 0`; `+INFINITY` when only `diff(k + 1) = 0`.
pub fn krzanowski_lai(w_prev: f64, w_k: f64, w_next: f64, k: usize, p: usize) -> f64 {
    if k < 2 || p == 0 {
        return f64::NAN;
    }
    let e = 2.0 / p as f64;
    let kf = k as f64;
    let diff_k = (kf - 1.0).powf(e) * w_prev - kf.powf(e) * w_k;
    let diff_next = kf.powf(e) * w_k - (kf + 1.0).powf(e) * w_next;
    let (num, den) = (diff_k.abs(), diff_next.abs());
    if num.is_nan() || den.is_nan() {
        f64::NAN
    } else if den == 0.0 {
        if num == 0.0 {
            f64::NAN
        } else {
            f64::INFINITY
        }
    } else {
        num / den
    }
}

/// Within-cluster dispersion `tr W_k = Σ_i |x_i − c_{a(i)}|²` of a partition
/// (the `tr W` of Eqs. 4.27 and 4.29), the centroids being the cluster means.
pub fn within_dispersion(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> Result<f64, LearnerError> {
    check_partition(points, dim, assignments, k)?;
    let (_, centroids) = unweighted_means(points, dim, assignments, k);
    Ok(super::kmeans::within_ss(points, dim, assignments, &centroids))
}

/// Silhouette widths `s(x_i)` of every point, Eq. 4.30, with Rousseeuw's
/// (1987) and scikit-learn's conventions: `a(i)` is the mean distance to the
/// *other* points of `i`'s cluster, `b(i)` the smallest mean distance to the
/// points of another cluster, `s(i) = (b − a) / max(a, b)`; `s(i) = 0` for a
/// point alone in its cluster and when `a = b = 0`. Every value is NaN for
/// `k < 2`.
pub fn silhouette_samples(
    points: &[f64],
    dim: usize,
    assignments: &[usize],
    k: usize,
) -> Result<Vec<f64>, LearnerError> {
    let counts = check_partition(points, dim, assignments, k)?;
    let mass = cluster_mass(assignments, k, None);
    Ok(silhouette_samples_from(
        &Distances::new(points, dim),
        assignments,
        &counts,
        &mass,
        None,
    ))
}

/// Eq. 4.30 from the distance matrix of a checked partition with its sizes
/// and weights. Weighted, `a(i)` is the weighted mean distance to the other
/// points of `i`'s cluster (its own weight left out, so a heavy point alone
/// in a cluster still has `s(i) = 0`) and `b(i)` the smallest weighted mean
/// distance to another cluster.
pub(crate) fn silhouette_samples_from(
    dist: &Distances,
    assignments: &[usize],
    counts: &[usize],
    mass: &[f64],
    weights: Weights,
) -> Vec<f64> {
    let k = counts.len();
    let n = dist.n;
    if k < 2 {
        return vec![f64::NAN; n];
    }
    let mut sums = vec![0.0; k];
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let own = assignments[i];
        if counts[own] == 1 {
            out.push(0.0);
            continue;
        }
        sums.fill(0.0);
        for (j, (&d, &l)) in dist.row(i).iter().zip(assignments).enumerate() {
            sums[l] += weight(weights, j) * d;
        }
        let a = sums[own] / (mass[own] - weight(weights, i));
        let b = sums
            .iter()
            .zip(mass)
            .enumerate()
            .filter(|&(j, _)| j != own)
            .map(|(_, (&s, &m))| s / m)
            .fold(f64::INFINITY, f64::min);
        let m = a.max(b);
        out.push(if m > 0.0 { (b - a) / m } else { 0.0 });
    }
    out
}

/// Mean silhouette width over all points (scikit-learn's
/// `silhouette_score`). Note that this is *not* Eq. 4.31 when the clusters
/// differ in size; see [`silhouette_index`]. NaN for `k < 2`.
pub fn silhouette_score(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> Result<f64, LearnerError> {
    let s = silhouette_samples(points, dim, assignments, k)?;
    Ok(s.iter().sum::<f64>() / s.len() as f64)
}

/// Silhouette index, Eq. 4.31: the mean over the `k` clusters of each
/// cluster's mean silhouette width (every cluster weighs the same, whatever
/// its size). This is the value that votes in Eq. 4.32. Larger is better;
/// NaN for `k < 2`.
pub fn silhouette_index(points: &[f64], dim: usize, assignments: &[usize], k: usize) -> Result<f64, LearnerError> {
    let counts = check_partition(points, dim, assignments, k)?;
    let mass = cluster_mass(assignments, k, None);
    let s = silhouette_samples_from(&Distances::new(points, dim), assignments, &counts, &mass, None);
    Ok(silhouette_index_from(&s, assignments, &mass, None))
}

/// Eq. 4.31 from the silhouette widths of a checked partition (each
/// cluster's weighted mean width).
pub(crate) fn silhouette_index_from(samples: &[f64], assignments: &[usize], mass: &[f64], weights: Weights) -> f64 {
    let k = mass.len();
    if k < 2 {
        return f64::NAN;
    }
    let mut sums = vec![0.0; k];
    for (i, (&s, &l)) in samples.iter().zip(assignments).enumerate() {
        sums[l] += weight(weights, i) * s;
    }
    sums.iter().zip(mass).map(|(&s, &m)| s / m).sum::<f64>() / k as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed 1-D example (also the fixture case `hand_1d`):
    /// points 0, 2, 9, 10, 11 with clusters A = {0, 2}, B = {9, 10, 11}.
    const HAND: [f64; 5] = [0.0, 2.0, 9.0, 10.0, 11.0];
    const HAND_LABELS: [usize; 5] = [0, 0, 1, 1, 1];

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn hand_computed_1d() {
        // Centroids c_A = 1, c_B = 10, overall mean 32/5 = 6.4.
        // DB: S_A = (1 + 1)/2 = 1, S_B = (1 + 0 + 1)/3 = 2/3, M_AB = 9,
        //     R = (1 + 2/3)/9 = 5/27 for both clusters, so DB = 5/27.
        let db = davies_bouldin(&HAND, 1, &HAND_LABELS, 2).unwrap();
        assert!(close(db, 5.0 / 27.0, 1e-15), "{db}");
        // Dunn: closest pair across clusters 2..9 = 7; diameters 2 and 2;
        //       DU = 7/2.
        let du = dunn(&HAND, 1, &HAND_LABELS, 2).unwrap();
        assert_eq!(du, 3.5);
        // CH: tr W = (1 + 1) + (1 + 0 + 1) = 4,
        //     tr B = 2 (1 − 6.4)² + 3 (10 − 6.4)² = 58.32 + 38.88 = 97.2,
        //     CH = (97.2 / 1) / (4 / 3) = 72.9.
        let ch = calinski_harabasz(&HAND, 1, &HAND_LABELS, 2).unwrap();
        assert!(close(ch, 72.9, 1e-14), "{ch}");
        assert_eq!(within_dispersion(&HAND, 1, &HAND_LABELS, 2).unwrap(), 4.0);
        // Silhouette: point 0: a = 2, b = (9+10+11)/3 = 10, s = 8/10;
        //   point 2: a = 2, b = (7+8+9)/3 = 8, s = 6/8;
        //   point 9: a = (1+2)/2 = 1.5, b = (9+7)/2 = 8, s = 6.5/8;
        //   point 10: a = 1, b = (10+8)/2 = 9, s = 8/9;
        //   point 11: a = 1.5, b = (11+9)/2 = 10, s = 8.5/10.
        let s = silhouette_samples(&HAND, 1, &HAND_LABELS, 2).unwrap();
        let want = [0.8, 0.75, 0.8125, 8.0 / 9.0, 0.85];
        for (got, want) in s.iter().zip(want) {
            assert!(close(*got, want, 1e-15), "{got} vs {want}");
        }
        // Mean over points: 2953/3600. Eq. 4.31: ((0.8 + 0.75)/2 +
        // (0.8125 + 8/9 + 0.85)/3)/2 = (1674 + 1837)/(2160 · 2) = 3511/4320.
        let score = silhouette_score(&HAND, 1, &HAND_LABELS, 2).unwrap();
        assert!(close(score, 2953.0 / 3600.0, 1e-15));
        let index = silhouette_index(&HAND, 1, &HAND_LABELS, 2).unwrap();
        assert!(close(index, 3511.0 / 4320.0, 1e-15));
    }

    #[test]
    fn hand_computed_krzanowski_lai() {
        // Same points. tr W_1 = 6.4² + 4.4² + 2.6² + 3.6² + 4.6² = 101.2
        // (= tr W_2 + tr B_2 = 4 + 97.2); tr W_2 = 4; the best 3-partition
        // is {0}, {2}, {9, 10, 11} with tr W_3 = 2.
        // p = 1: diff(2) = 1·101.2 − 4·4 = 85.2, diff(3) = 4·4 − 9·2 = −2,
        //        KL(2) = 85.2 / 2 = 42.6.
        assert!(close(krzanowski_lai(101.2, 4.0, 2.0, 2, 1), 42.6, 1e-14));
        // p = 2: diff(2) = 101.2 − 2·4 = 93.2, diff(3) = 2·4 − 3·2 = 2,
        //        KL(2) = 46.6.
        assert!(close(krzanowski_lai(101.2, 4.0, 2.0, 2, 2), 46.6, 1e-14));
        // p = 4 (exponent 1/2), k = 3, W = 10, 4, 1, 0.5:
        // diff(3) = √2·10 − √3·4 = 7.2137..., diff(4) = √3·4 − 2·1 = 4.9282...
        let want = (2f64.sqrt() * 10.0 - 3f64.sqrt() * 4.0) / (3f64.sqrt() * 4.0 - 2.0);
        assert!(close(krzanowski_lai(10.0, 4.0, 1.0, 3, 4), want, 1e-14));
        // Degenerate cases.
        assert!(krzanowski_lai(1.0, 0.5, 0.2, 1, 2).is_nan());
        assert!(krzanowski_lai(1.0, 0.5, 0.2, 2, 0).is_nan());
        assert!(krzanowski_lai(f64::NAN, 0.5, 0.2, 2, 2).is_nan());
        // p = 2: diff(3) = 2·1 − 3·(2/3) = 0, diff(2) = 5 − 2 = 3 → ∞.
        assert_eq!(krzanowski_lai(5.0, 1.0, 2.0 / 3.0, 2, 2), f64::INFINITY);
        // diff(2) = 2 − 2 = 0 and diff(3) = 0 → NaN.
        assert!(krzanowski_lai(2.0, 1.0, 2.0 / 3.0, 2, 2).is_nan());
    }

    #[test]
    fn hand_computed_dunn_2d() {
        // Three clusters in the plane:
        //   A = (0,0), (0,1)        diameter 1
        //   B = (4,0), (4,3)        diameter 3
        //   C = (0,5)               diameter 0
        // Closest cross pair: (0,1)–(0,5) = 4, (0,0)–(4,0) = 4, (0,1)-(4,0)
        // = √17, (4,3)–(0,5) = √20, so min δ = 4 and DU = 4/3.
        let pts = [0.0, 0.0, 4.0, 0.0, 0.0, 1.0, 0.0, 5.0, 4.0, 3.0];
        let lab = [0, 1, 0, 2, 1];
        let du = dunn(&pts, 2, &lab, 3).unwrap();
        assert!(close(du, 4.0 / 3.0, 1e-15), "{du}");
        // Moving (4,3) to (1,1) makes B's diameter √10 and the closest cross
        // pair (0,1)–(1,1) = 1: DU = 1/√10.
        let pts2 = [0.0, 0.0, 4.0, 0.0, 0.0, 1.0, 0.0, 5.0, 1.0, 1.0];
        let du2 = dunn(&pts2, 2, &lab, 3).unwrap();
        assert!(close(du2, 1.0 / 10f64.sqrt(), 1e-15), "{du2}");
    }

    #[test]
    fn degenerate_cases() {
        // Two locations, each a cluster of coincident points.
        let pts = [0.0, 0.0, 0.0, 5.0, 5.0];
        let lab = [0, 0, 0, 1, 1];
        assert_eq!(davies_bouldin(&pts, 1, &lab, 2).unwrap(), 0.0);
        assert_eq!(dunn(&pts, 1, &lab, 2).unwrap(), f64::INFINITY);
        assert_eq!(calinski_harabasz(&pts, 1, &lab, 2).unwrap(), f64::INFINITY);
        assert_eq!(silhouette_score(&pts, 1, &lab, 2).unwrap(), 1.0);
        // Splitting one location in two: coincident centroids.
        let lab3 = [0, 0, 2, 1, 1];
        assert_eq!(davies_bouldin(&pts, 1, &lab3, 3).unwrap(), f64::INFINITY);
        assert_eq!(dunn(&pts, 1, &lab3, 3).unwrap(), 0.0);
        // All points identical.
        let same = [3.0; 4];
        let lab2 = [0, 1, 0, 1];
        assert_eq!(davies_bouldin(&same, 1, &lab2, 2).unwrap(), f64::INFINITY);
        assert_eq!(dunn(&same, 1, &lab2, 2).unwrap(), 0.0);
        assert!(calinski_harabasz(&same, 1, &lab2, 2).unwrap().is_nan());
        assert_eq!(silhouette_samples(&same, 1, &lab2, 2).unwrap(), vec![0.0; 4]);
        // k = 1 and k = n.
        let one = [0, 0, 0, 0, 0];
        assert!(davies_bouldin(&pts, 1, &one, 1).unwrap().is_nan());
        assert!(dunn(&pts, 1, &one, 1).unwrap().is_nan());
        assert!(calinski_harabasz(&pts, 1, &one, 1).unwrap().is_nan());
        assert!(silhouette_index(&pts, 1, &one, 1).unwrap().is_nan());
        assert!(silhouette_samples(&pts, 1, &one, 1).unwrap().iter().all(|s| s.is_nan()));
        let line = [0.0, 1.0, 3.0];
        assert!(calinski_harabasz(&line, 1, &[0, 1, 2], 3).unwrap().is_nan());
        // Singletons only: every s(i) = 0.
        assert_eq!(silhouette_samples(&line, 1, &[0, 1, 2], 3).unwrap(), vec![0.0; 3]);
    }

    #[test]
    fn malformed_partitions_are_errors() {
        let pts = [0.0, 1.0, 2.0, 3.0];
        assert!(davies_bouldin(&pts, 0, &[0, 1], 2).is_err());
        assert!(davies_bouldin(&pts, 3, &[0, 1], 2).is_err());
        assert!(dunn(&pts, 1, &[0, 1, 1], 2).is_err());
        assert!(calinski_harabasz(&pts, 1, &[0, 1, 2, 1], 2).is_err());
        assert!(silhouette_samples(&pts, 1, &[0, 0, 2, 2], 3).is_err());
        assert!(silhouette_index(&[0.0, f64::NAN], 1, &[0, 1], 2).is_err());
        assert!(within_dispersion(&[], 1, &[], 0).is_err());
    }

    #[derive(serde::Deserialize)]
    struct Fixture {
        cases: Vec<Case>,
    }

    #[derive(serde::Deserialize)]
    struct Case {
        name: String,
        dim: usize,
        k: usize,
        points: Vec<f64>,
        assignments: Vec<usize>,
        davies_bouldin: f64,
        calinski_harabasz: f64,
        silhouette_samples: Vec<f64>,
        silhouette_score: f64,
        silhouette_index: f64,
        dunn: f64,
    }

    /// Agreement with scikit-learn 1.9 (fixture written by
    /// `tools/oracles/validity_indices.py`) to 1e-9, relative for values
    /// above 1.
    #[test]
    fn agrees_with_scikit_learn() {
        let fx: Fixture = serde_json::from_str(include_str!("../../fixtures/validity_indices.json")).unwrap();
        assert!(fx.cases.len() >= 7);
        let tol = 1e-9;
        for c in &fx.cases {
            let (p, d, a, k) = (&c.points[..], c.dim, &c.assignments[..], c.k);
            let db = davies_bouldin(p, d, a, k).unwrap();
            assert!(close(db, c.davies_bouldin, tol), "{}: DB {db}", c.name);
            let ch = calinski_harabasz(p, d, a, k).unwrap();
            assert!(close(ch, c.calinski_harabasz, tol), "{}: CH {ch}", c.name);
            let s = silhouette_samples(p, d, a, k).unwrap();
            assert_eq!(s.len(), c.silhouette_samples.len());
            for (i, (got, want)) in s.iter().zip(&c.silhouette_samples).enumerate() {
                assert!(close(*got, *want, tol), "{}: s({i}) {got} vs {want}", c.name);
            }
            let sc = silhouette_score(p, d, a, k).unwrap();
            assert!(close(sc, c.silhouette_score, tol), "{}: score", c.name);
            let si = silhouette_index(p, d, a, k).unwrap();
            assert!(close(si, c.silhouette_index, tol), "{}: index", c.name);
            let du = dunn(p, d, a, k).unwrap();
            assert!(close(du, c.dunn, tol), "{}: Dunn {du}", c.name);
        }
        // The fixture really exercises a singleton cluster and 2, 5, 12 dims.
        assert!(fx
            .cases
            .iter()
            .any(|c| { (0..c.k).any(|j| c.assignments.iter().filter(|&&a| a == j).count() == 1) }));
        for dim in [2, 5, 12] {
            assert!(fx.cases.iter().any(|c| c.dim == dim));
        }
    }

    /// Integer weights are the points repeated: Davies–Bouldin,
    /// Calinski–Harabasz, Dunn and `tr W` of a weighted partition equal those
    /// of the repeated points; the silhouette's `a(i)` leaves the point's own
    /// weight out, so it equals the repeated points' silhouette only where
    /// every weight is 1 (checked on the unit-weight half of the data).
    #[test]
    fn integer_weights_are_repeated_points() {
        let points = [0.0, 0.5, 1.0, 4.0, 4.5, 9.0, 9.2, 10.0];
        let assignments = [0, 0, 0, 1, 1, 2, 2, 2];
        let w = [3.0, 1.0, 2.0, 1.0, 4.0, 1.0, 1.0, 2.0];
        let k = 3;
        let (mut rp, mut ra) = (Vec::new(), Vec::new());
        for i in 0..points.len() {
            for _ in 0..w[i] as usize {
                rp.push(points[i]);
                ra.push(assignments[i]);
            }
        }
        let mass = cluster_mass(&assignments, k, Some(&w));
        assert_eq!(mass, vec![6.0, 5.0, 4.0]);
        let c = cluster_means(&points, 1, &assignments, &mass, Some(&w));
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12 * b.abs().max(1.0);
        let db = davies_bouldin_from(&points, 1, &assignments, &mass, &c, Some(&w));
        assert!(near(db, davies_bouldin(&rp, 1, &ra, k).unwrap()), "{db}");
        let ch = calinski_harabasz_from(&points, 1, &assignments, &mass, &c, Some(&w));
        assert!(near(ch, calinski_harabasz(&rp, 1, &ra, k).unwrap()), "{ch}");
        let du = dunn_from(&Distances::new(&points, 1), &assignments, k);
        assert!(near(du, dunn(&rp, 1, &ra, k).unwrap()), "{du}");
        let tw = super::super::kmeans::weighted_within_ss(&points, 1, &assignments, &c, Some(&w));
        assert!(near(tw, within_dispersion(&rp, 1, &ra, k).unwrap()), "{tw}");
        // a heavy point alone in its cluster still has s = 0
        let counts = [1, 2];
        let m2 = [5.0, 2.0];
        let s = silhouette_samples_from(
            &Distances::new(&[0.0, 3.0, 3.5], 1),
            &[0, 1, 1],
            &counts,
            &m2,
            Some(&[5.0, 1.0, 1.0]),
        );
        assert_eq!(s[0], 0.0);
        // unit weights in a weighted call: the unweighted widths
        let ones = [1.0; 3];
        let s1 = silhouette_samples_from(
            &Distances::new(&[0.0, 3.0, 3.5], 1),
            &[0, 1, 1],
            &counts,
            &[1.0, 2.0],
            Some(&ones),
        );
        let s0 = silhouette_samples(&[0.0, 3.0, 3.5], 1, &[0, 1, 1], 2).unwrap();
        assert_eq!(s1, s0);
    }
}
