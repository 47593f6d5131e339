//! Meta-clustering of a codebook's prototypes (Ridge 2014, Sec. 4.2.2.1,
//! Eqs. 4.24–4.32): k-means for every `k = 1 ..= K + 1`, five cluster
//! validity indices for every `k = 2 ..= K`, one vote per index for its best
//! `k`, and the `k` with most votes wins.
//!
//! The points are the prototype vectors, a flat row-major `&[f64]` of
//! `n * dim` values; a caller that weights dimensions by relevance scales
//! the points first (the geometry here is plain Euclidean).
//!
//! Two behaviours measured in the tests matter to callers (see the reading
//! notes, "A measured caution on k*"):
//!
//! * Unscaled noisy dimensions hide the classes: on the thesis's three-class
//!   set with its 11 noisy dimensions left unweighted, the vote gave k* = 2
//!   in 13 of 20 seeds and never 3; with those dimensions zeroed it gave 3
//!   every time (`thesis_three_class_needs_relevance_scaling`). Pass
//!   relevance-scaled points.
//! * On a nested layout (two close clusters and a far one) the indices
//!   disagree on the scale and the majority picks the coarse split
//!   (`nested_layout_prefers_the_coarse_split`).
//!
//! Prototypes that never won a sample lie between the data clusters and may
//! also bias the vote; leaving them out is the caller's job (not measured
//! here). Krzanowski–Lai uses `p = dim`, so dimensions scaled to zero still
//! count in its exponent; a caller can drop them instead.

mod kmeans;
mod nonfinite;
mod stability;
mod validity;

pub use kmeans::{kmeans, Clustering};
pub use validity::{
    calinski_harabasz, davies_bouldin, dunn, krzanowski_lai, silhouette_index, silhouette_samples, silhouette_score,
    within_dispersion, ValidityIndex,
};

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::LearnerError;
pub use stability::adjusted_rand_index;

use kmeans::{check_points, check_weights, Workspace};
use validity::{
    calinski_harabasz_from, cluster_mass, cluster_means, davies_bouldin_from, dunn_from, silhouette_index_from,
    silhouette_samples_from, Distances,
};

/// Parameters of the meta-clustering (Sec. 4.2.2.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetaClusterParams {
    /// `K`, the largest number of clusters tried (Eq. 4.24); default 10.
    /// Clamped to `n − 1` for `n` points, since Krzanowski–Lai at `K` needs a
    /// `K + 1` partition (Eq. 4.29). Must be at least 2.
    pub max_k: usize,
    /// Number of k-means++ restarts per `k` (best by `tr W_k`); default 5.
    pub restarts: usize,
    /// Maximum number of Lloyd iterations per restart; default 100.
    pub max_iterations: usize,
    /// Whether an index whose best value lies at the top of the range
    /// (`k = K`) votes. An optimum at the edge of the searched range is no
    /// optimum the index found — the index is still improving when the
    /// search stops — and on a SOM codebook Calinski–Harabasz grows with
    /// `k` by construction (a codebook is a continuum of prototypes, so
    /// `tr B` keeps rising), voting `K` every time (`docs/kstar.md`).
    /// `EdgeVotes::Ignore` (the default) drops such votes; `Count` is
    /// Eq. 4.32 as printed. Models saved before the option load with `Count`.
    #[serde(default = "edge_votes_before_the_option")]
    pub edge_votes: EdgeVotes,
    /// How `k*` is chosen from the candidates: the vote of Eq. 4.32
    /// ([`KSelection::Vote`], the default and what models saved before the
    /// option load with) or the most stable `k` over resamples
    /// ([`KSelection::Stability`], not in the thesis; `docs/kstar.md`).
    #[serde(default)]
    pub selection: KSelection,
}

/// How the meta-clustering chooses `k*`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KSelection {
    /// Eq. 4.32: the `k` most of the five validity indices vote for.
    #[default]
    Vote,
    /// Not in the thesis: the `k` whose k-means partitions agree most across
    /// `resamples` random subsets of 80 % of the points (each partition
    /// extended to every point by its nearest centroid; agreement is the
    /// mean adjusted Rand index over all pairs of the resamples' partitions,
    /// weighted by the points' weights; Ben-Hur, Elisseeff & Guyon 2002).
    /// The smallest `k` wins a tie. The indices are still computed and
    /// their votes reported.
    Stability {
        /// Number of random subsets per `k` (2..=100).
        resamples: usize,
    },
}

/// What to do with a validity index's vote for the largest `k` of the range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EdgeVotes {
    /// Every vote counts (Eq. 4.32 as printed).
    Count,
    /// A vote for `k = K` is no vote.
    Ignore,
}

fn edge_votes_before_the_option() -> EdgeVotes {
    EdgeVotes::Count
}

impl Default for MetaClusterParams {
    fn default() -> Self {
        MetaClusterParams {
            max_k: 10,
            restarts: 5,
            max_iterations: 100,
            edge_votes: EdgeVotes::Ignore,
            selection: KSelection::Vote,
        }
    }
}

impl MetaClusterParams {
    /// Checks every field; the error names the first bad one
    /// (`max_k >= 2`, `restarts >= 1`, `max_iterations >= 1`).
    pub fn check(&self) -> Result<(), LearnerError> {
        if self.max_k < 2 {
            return Err(LearnerError::invalid("max_k", self.max_k, "an integer >= 2"));
        }
        // Upper bounds too: a model file's values are anything, and the
        // clustering's time is their product.
        if !(1..=1000).contains(&self.restarts) {
            return Err(LearnerError::invalid(
                "restarts",
                self.restarts,
                "an integer in 1..=1000",
            ));
        }
        if !(1..=100_000).contains(&self.max_iterations) {
            return Err(LearnerError::invalid(
                "max_iterations",
                self.max_iterations,
                "an integer in 1..=100000",
            ));
        }
        if let KSelection::Stability { resamples } = self.selection {
            if !(2..=100).contains(&resamples) {
                return Err(LearnerError::invalid(
                    "selection.resamples",
                    resamples,
                    "an integer in 2..=100",
                ));
            }
        }
        Ok(())
    }
}

/// The five validity indices of one candidate partition `C_k`
/// (Eqs. 4.25–4.31). Undefined values are NaN, see [`ValidityIndex`] and the
/// `validity` functions for the degenerate-case conventions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Number of clusters `k`.
    pub k: usize,
    /// Davies–Bouldin, Eq. 4.25 (smaller is better).
    #[serde(with = "nonfinite")]
    pub davies_bouldin: f64,
    /// Dunn, Eq. 4.26.
    #[serde(with = "nonfinite")]
    pub dunn: f64,
    /// Calinski–Harabasz, Eq. 4.27 (with `n − k` in the denominator).
    #[serde(with = "nonfinite")]
    pub calinski_harabasz: f64,
    /// Krzanowski–Lai, Eqs. 4.28–4.29.
    #[serde(with = "nonfinite")]
    pub krzanowski_lai: f64,
    /// Silhouette index, Eq. 4.31 (mean over clusters of the per-cluster
    /// mean silhouette width).
    #[serde(with = "nonfinite")]
    pub silhouette: f64,
}

impl Candidate {
    /// The value of one index.
    pub fn value(&self, index: ValidityIndex) -> f64 {
        match index {
            ValidityIndex::DaviesBouldin => self.davies_bouldin,
            ValidityIndex::Dunn => self.dunn,
            ValidityIndex::CalinskiHarabasz => self.calinski_harabasz,
            ValidityIndex::KrzanowskiLai => self.krzanowski_lai,
            ValidityIndex::Silhouette => self.silhouette,
        }
    }
}

/// Result of [`meta_cluster`]: the chosen `k*` of Eq. 4.32 and its partition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetaClustering {
    /// The winning number of clusters `k*` (Eq. 4.32).
    pub k_star: usize,
    /// The k-means partition `C_{k*}` (Eq. 4.24) for `k*`.
    pub clustering: Clustering,
    /// The indices of every candidate `k = 2 ..= K` (after clamping `K`),
    /// in increasing `k`.
    pub candidates: Vec<Candidate>,
    /// Each index's chosen `k` (`f_1 .. f_5` of Eq. 4.32), in the order of
    /// [`ValidityIndex::ALL`]; an index that is NaN for every candidate
    /// casts no vote and is absent, and so is one that voted for `K` under
    /// [`EdgeVotes::Ignore`].
    pub votes: Vec<(ValidityIndex, usize)>,
    /// Under [`KSelection::Stability`], each candidate `k`'s mean adjusted
    /// Rand index across the resamples, in increasing `k`; empty under
    /// [`KSelection::Vote`].
    #[serde(default)]
    pub stability: Vec<(usize, f64)>,
}

/// Meta-clustering, Sec. 4.2.2.1.
///
/// 1. `K = min(params.max_k, n − 1)`.
/// 2. k-means ([`kmeans()`]; k-means++ seeding, `params.restarts` restarts,
///    best by `tr W_k`) for every `k = 1 ..= K + 1` (Eq. 4.24), all drawing
///    from `rng` in increasing `k`.
/// 3. For `k = 2 ..= K`: Davies–Bouldin (Eq. 4.25), Dunn (Eq. 4.26),
///    Calinski–Harabasz (Eq. 4.27, `n − k` denominator), Krzanowski–Lai
///    (Eqs. 4.28–4.29 with `p = dim` and the `tr W` of the `k − 1`, `k`,
///    `k + 1` partitions) and the silhouette index (Eq. 4.31).
/// 4. Votes (Eq. 4.32): Davies–Bouldin votes for its smallest value, the
///    others for their largest; NaN values are skipped; `+INFINITY` counts as
///    an extreme value. Under [`EdgeVotes::Ignore`] (the default) a vote for
///    `k = K` is dropped when `K > 2`. **Tie-breaks**: an index whose best value is shared by
///    several `k` votes for the smallest of them, and `k*` is the `k` with
///    most votes, the smallest such `k` on a tie (the most parsimonious
///    partition). If no index voted (impossible on valid input: DB is never
///    NaN for `k >= 2`), `k* = 2`.
///
/// Under [`KSelection::Stability`], step 4's votes are reported but `k*`
/// is the most stable `k` instead (drawing from `rng` after step 2).
///
/// Errors (no panic on any input): invalid `params` ([`MetaClusterParams::check`]),
/// `dim == 0`, a length that is not a multiple of `dim`, a NaN or infinite
/// coordinate, or fewer than 3 points. The same generator state gives a
/// bit-identical result.
///
/// Cost: `O(n²)` memory for the shared distance matrix and
/// `O(K² · restarts · iterations · n · dim)` time for the k-means runs
/// (`resamples` times more under [`KSelection::Stability`]).
///
/// ```
/// use afford_learner::meta::{meta_cluster, MetaClusterParams};
/// use rand::SeedableRng;
/// use rand_chacha::ChaCha8Rng;
///
/// // two tight groups on a line
/// let points = [0.0, 0.1, 0.2, 5.0, 5.1, 5.2];
/// let m = meta_cluster(&points, 1, &MetaClusterParams::default(), &mut ChaCha8Rng::seed_from_u64(0))?;
/// assert_eq!(m.k_star, 2);
/// # Ok::<(), afford_learner::LearnerError>(())
/// ```
pub fn meta_cluster<R: Rng + ?Sized>(
    points: &[f64],
    dim: usize,
    params: &MetaClusterParams,
    rng: &mut R,
) -> Result<MetaClustering, LearnerError> {
    params.check()?;
    let n = check_points(points, dim)?;
    meta_cluster_weighted(points, &vec![1.0; n], dim, params, rng)
}

/// [`meta_cluster`] on weighted points (not in the thesis): point `i`
/// counts as `weights[i]` points at its location in the k-means (weighted
/// means, `w D²` seeding) and in every index (see the `validity` module's
/// weights; the silhouette's `a(i)` leaves the point's own weight out).
/// With the win counts of codebook prototypes as weights this clusters the
/// training samples as the codebook quantises them, as the author's
/// implementation weights its k-means by activations (`docs/kstar.md`).
/// Unit weights give [`meta_cluster`]'s result bit for bit.
///
/// Weights are multiplicities: each finite and at least 1 (win counts are).
///
/// Errors: those of [`meta_cluster`], and a weight that is not finite or
/// below 1, or a weight count other than the number of points.
pub fn meta_cluster_weighted<R: Rng + ?Sized>(
    points: &[f64],
    weights: &[f64],
    dim: usize,
    params: &MetaClusterParams,
    rng: &mut R,
) -> Result<MetaClustering, LearnerError> {
    params.check()?;
    let n = check_points(points, dim)?;
    check_weights(weights, n)?;
    if n < 3 {
        return Err(LearnerError::InsufficientData(format!(
            "meta-clustering needs at least 3 points, got {n}"
        )));
    }
    let max_k = params.max_k.min(n - 1);
    let w_opt = if weights.iter().all(|&w| w == 1.0) {
        None
    } else {
        Some(weights)
    };

    // Eq. 4.24: partitions for k = 1 ..= K + 1 (1 and K + 1 only for KL).
    let mut ws = Workspace::new(n, dim, max_k + 1).with_weights(weights);
    let clusterings: Vec<Clustering> = (1..=max_k + 1)
        .map(|k| ws.run(points, k, params.restarts, params.max_iterations, rng))
        .collect();
    let w = |k: usize| clusterings[k - 1].within_ss;

    let dist = Distances::new(points, dim);
    let candidates: Vec<Candidate> = (2..=max_k)
        .map(|k| {
            let c = &clusterings[k - 1];
            let a = &c.assignments;
            let mut counts = vec![0usize; k];
            for &l in a {
                counts[l] += 1;
            }
            let mass = cluster_mass(a, k, w_opt);
            let centroids = cluster_means(points, dim, a, &mass, w_opt);
            let samples = silhouette_samples_from(&dist, a, &counts, &mass, w_opt);
            Candidate {
                k,
                davies_bouldin: davies_bouldin_from(points, dim, a, &mass, &centroids, w_opt),
                dunn: dunn_from(&dist, a, k),
                calinski_harabasz: calinski_harabasz_from(points, dim, a, &mass, &centroids, w_opt),
                krzanowski_lai: krzanowski_lai(w(k - 1), w(k), w(k + 1), k, dim),
                silhouette: silhouette_index_from(&samples, a, &mass, w_opt),
            }
        })
        .collect();

    let mut votes = vote(&candidates);
    if params.edge_votes == EdgeVotes::Ignore && max_k > 2 {
        votes.retain(|&(_, k)| k < max_k);
    }
    let (k_star, stability) = match params.selection {
        KSelection::Vote => (winner(&votes, max_k), Vec::new()),
        KSelection::Stability { resamples } => {
            let s = stability::stabilities(points, weights, dim, max_k, resamples, params, rng);
            (stability::most_stable(&s), s)
        }
    };
    let clustering = clusterings.into_iter().nth(k_star - 1).expect("k* is within 2..=K");
    Ok(MetaClustering {
        k_star,
        clustering,
        candidates,
        votes,
        stability,
    })
}

/// The `f_i` of Eq. 4.32: each index's best `k` (DB: argmin, others:
/// argmax), skipping NaN, the smallest `k` among equal best values.
fn vote(candidates: &[Candidate]) -> Vec<(ValidityIndex, usize)> {
    ValidityIndex::ALL
        .iter()
        .filter_map(|&index| {
            let mut best: Option<(usize, f64)> = None;
            for c in candidates {
                let v = c.value(index);
                if v.is_nan() {
                    continue;
                }
                let better = match best {
                    None => true,
                    Some((_, b)) if index.prefers_smaller() => v < b,
                    Some((_, b)) => v > b,
                };
                if better {
                    best = Some((c.k, v));
                }
            }
            best.map(|(k, _)| (index, k))
        })
        .collect()
}

/// Eq. 4.32: the `k` in `2 ..= max_k` with most votes, the smallest on ties
/// (2 if there is no vote).
fn winner(votes: &[(ValidityIndex, usize)], max_k: usize) -> usize {
    let mut best_k = 2;
    let mut best_votes = 0;
    for k in 2..=max_k {
        let count = votes.iter().filter(|&&(_, v)| v == k).count();
        if count > best_votes {
            best_k = k;
            best_votes = count;
        }
    }
    best_k
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Standard normal by Box–Muller.
    fn normal(rng: &mut ChaCha8Rng) -> f64 {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// `n` points in `dim` dims around `centres` (round-robin, so cluster
    /// sizes differ by at most one), standard deviation `sd`; also returns
    /// the true labels.
    fn blobs(centres: &[Vec<f64>], n: usize, sd: f64, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<usize>) {
        let mut pts = Vec::new();
        let mut lab = Vec::new();
        for i in 0..n {
            let c = i % centres.len();
            for &m in &centres[c] {
                pts.push(m + sd * normal(rng));
            }
            lab.push(c);
        }
        (pts, lab)
    }

    /// `m` random centres in `[0, 10]^dim` whose pairwise distances all lie
    /// in `[8, 12]`: well separated relative to blobs of standard deviation
    /// 0.5 (typical within-blob distance `0.5 √(2 dim)`, about 2.4 in 12
    /// dims), and with no pair much closer than the others, so that there is
    /// one natural scale (see `nested_layout_prefers_the_coarse_split`).
    fn centres(m: usize, dim: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        loop {
            let cs: Vec<Vec<f64>> = (0..m)
                .map(|_| (0..dim).map(|_| 10.0 * rng.random::<f64>()).collect())
                .collect();
            let ok = (0..m).all(|a| {
                (0..a).all(|b| {
                    let d = kmeans::sq_dist(&cs[a], &cs[b]).sqrt();
                    (8.0..=12.0).contains(&d)
                })
            });
            if ok {
                return cs;
            }
        }
    }

    /// Whether two labelings are the same partition (up to renaming).
    fn same_partition(a: &[usize], b: &[usize]) -> bool {
        let n = a.len();
        (0..n).all(|i| (0..n).all(|j| (a[i] == a[j]) == (b[i] == b[j])))
    }

    #[test]
    fn a_vote_at_the_top_of_the_range_is_no_vote_by_default() {
        let votes = vec![
            (ValidityIndex::DaviesBouldin, 10),
            (ValidityIndex::Dunn, 2),
            (ValidityIndex::CalinskiHarabasz, 10),
            (ValidityIndex::KrzanowskiLai, 3),
            (ValidityIndex::Silhouette, 2),
        ];
        // Eq. 4.32: most votes, the smallest k on a tie (2 and 10 have two each)
        assert_eq!(winner(&votes, 10), 2);
        let mut v = votes.clone();
        v[1].1 = 3;
        assert_eq!(winner(&v, 10), 3, "3 has two votes, 10 has two: the smallest wins");
        v[4].1 = 10;
        assert_eq!(winner(&v, 10), 10, "as printed, three votes at the edge win");
        // on points whose CH keeps growing, the edge vote is dropped
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // a continuum: points along a line, as a SOM codebook lies
        let pts: Vec<f64> = (0..40)
            .flat_map(|i| [i as f64 / 39.0, 0.01 * normal(&mut rng)])
            .collect();
        let count = MetaClusterParams {
            edge_votes: EdgeVotes::Count,
            ..Default::default()
        };
        let m = meta_cluster(&pts, 2, &count, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        let ignore = meta_cluster(
            &pts,
            2,
            &MetaClusterParams::default(),
            &mut ChaCha8Rng::seed_from_u64(1),
        )
        .unwrap();
        let at_edge = m.votes.iter().filter(|&&(_, k)| k == 10).count();
        assert!(at_edge > 0, "some index votes the edge on a continuum: {:?}", m.votes);
        assert!(ignore.votes.iter().all(|&(_, k)| k < 10), "{:?}", ignore.votes);
        assert_eq!(ignore.votes.len() + at_edge, m.votes.len());
    }

    fn recovers(true_k: usize, seed: u64) {
        let mut data_rng = ChaCha8Rng::seed_from_u64(1000 + seed);
        let cs = centres(true_k, 12, &mut data_rng);
        let (pts, lab) = blobs(&cs, 49, 0.5, &mut data_rng);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = meta_cluster(&pts, 12, &MetaClusterParams::default(), &mut rng).unwrap();
        assert_eq!(m.k_star, true_k, "votes {:?}", m.votes);
        assert_eq!(m.clustering.k, true_k);
        assert!(same_partition(&m.clustering.assignments, &lab));
        assert_eq!(m.candidates.len(), 9);
        assert_eq!(m.votes.len(), 5);
        // Well separated: every index agrees.
        assert!(m.votes.iter().all(|&(_, k)| k == true_k), "{:?}", m.votes);
    }

    #[test]
    fn recovers_three_blobs() {
        for seed in 0..5 {
            recovers(3, seed);
        }
    }

    #[test]
    fn recovers_two_blobs() {
        for seed in 0..5 {
            recovers(2, seed);
        }
    }

    #[test]
    fn recovers_five_blobs() {
        for seed in 0..5 {
            recovers(5, seed);
        }
    }

    /// The informative two dimensions of the thesis's three-class set
    /// (Sec. 7.2.1.1, output view: centres (0.50, 0.75), (0.25, 0.25),
    /// (0.75, 0.75), covariance 0.0005 I), 33 points each.
    #[test]
    fn recovers_thesis_three_class_layout() {
        let mut data_rng = ChaCha8Rng::seed_from_u64(7);
        let cs = vec![vec![0.50, 0.75], vec![0.25, 0.25], vec![0.75, 0.75]];
        let (pts, lab) = blobs(&cs, 99, 0.0005f64.sqrt(), &mut data_rng);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let m = meta_cluster(&pts, 2, &MetaClusterParams::default(), &mut rng).unwrap();
        assert_eq!(m.k_star, 3, "{:?}", m.votes);
        assert!(same_partition(&m.clustering.assignments, &lab));
    }

    /// The same set with the thesis's 11 further dimensions `x₁ + N(0, v)`,
    /// `v = 0.05, 0.145, …, 1.0`, left unweighted: their variance (5.8 in
    /// total) swamps the 0.25–0.71 separation of the classes in the first
    /// two dimensions, and the vote no longer finds the three classes (in a
    /// measured run of 20 seeds, k* was 2 thirteen times and never 3).
    /// Zeroing those dimensions (ideal relevance weights) restores k* = 3.
    /// This is the behaviour the reading notes report for the thesis's
    /// MATLAB code: the meta-clustering must be given relevance-scaled
    /// prototypes.
    #[test]
    fn thesis_three_class_needs_relevance_scaling() {
        let centres = [[0.50, 0.75], [0.25, 0.25], [0.75, 0.75]];
        let vars: Vec<f64> = (0..11).map(|i| 0.05 + 0.095 * i as f64).collect();
        let (mut raw_threes, mut scaled_threes) = (0, 0);
        for seed in 0..20 {
            let mut r = ChaCha8Rng::seed_from_u64(100 + seed);
            let (mut raw, mut scaled) = (Vec::new(), Vec::new());
            for i in 0..99 {
                let c = centres[i % 3];
                let x1 = c[0] + 0.0005f64.sqrt() * normal(&mut r);
                let x2 = c[1] + 0.0005f64.sqrt() * normal(&mut r);
                raw.extend([x1, x2]);
                scaled.extend([x1, x2]);
                for &v in &vars {
                    raw.push(x1 + v.sqrt() * normal(&mut r));
                    scaled.push(0.0);
                }
            }
            let p = MetaClusterParams::default();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            raw_threes += usize::from(meta_cluster(&raw, 13, &p, &mut rng).unwrap().k_star == 3);
            scaled_threes += usize::from(meta_cluster(&scaled, 13, &p, &mut rng).unwrap().k_star == 3);
        }
        assert!(raw_threes <= 5, "{raw_threes}");
        assert_eq!(scaled_threes, 20);
    }

    /// Two blobs 6 apart and a third 15 away (sd 0.5, 12 dims): a nested
    /// layout with two natural scales. Davies–Bouldin, Dunn and the
    /// silhouette index prefer the coarse split (k = 2), Calinski–Harabasz
    /// and Krzanowski–Lai the fine one (k = 3); the majority gives k* = 2.
    /// Not a defect of the implementation: the indices disagree on which
    /// scale is "the" clustering.
    #[test]
    fn nested_layout_prefers_the_coarse_split() {
        let mut r = ChaCha8Rng::seed_from_u64(5);
        let mut pts = Vec::new();
        for i in 0..49 {
            let c = [[0.0, 0.0], [6.0, 0.0], [3.0, 15.0]][i % 3];
            for m in c.into_iter().chain([0.0; 10]) {
                pts.push(m + 0.5 * normal(&mut r));
            }
        }
        let m = meta_cluster(
            &pts,
            12,
            &MetaClusterParams::default(),
            &mut ChaCha8Rng::seed_from_u64(0),
        )
        .unwrap();
        assert_eq!(m.k_star, 2);
        assert_eq!(
            m.votes,
            vec![
                (ValidityIndex::DaviesBouldin, 2),
                (ValidityIndex::Dunn, 2),
                (ValidityIndex::CalinskiHarabasz, 3),
                (ValidityIndex::KrzanowskiLai, 3),
                (ValidityIndex::Silhouette, 2),
            ]
        );
    }

    #[test]
    fn deterministic_and_restart_counts() {
        let mut data_rng = ChaCha8Rng::seed_from_u64(11);
        let cs = centres(3, 12, &mut data_rng);
        let (pts, lab) = blobs(&cs, 49, 0.5, &mut data_rng);
        let params = MetaClusterParams::default();
        let a = meta_cluster(&pts, 12, &params, &mut ChaCha8Rng::seed_from_u64(5)).unwrap();
        let b = meta_cluster(&pts, 12, &params, &mut ChaCha8Rng::seed_from_u64(5)).unwrap();
        assert_eq!(a, b);
        // Bit-identical, not merely equal within rounding.
        let bits = |m: &MetaClustering| -> Vec<u64> {
            m.candidates
                .iter()
                .flat_map(|c| ValidityIndex::ALL.map(|i| c.value(i).to_bits()))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        for restarts in [1, 2, 20] {
            let p = MetaClusterParams {
                restarts,
                ..params.clone()
            };
            let m = meta_cluster(&pts, 12, &p, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
            assert_eq!(m.k_star, 3);
            assert!(same_partition(&m.clustering.assignments, &lab));
            let ks: Vec<usize> = m.candidates.iter().map(|c| c.k).collect();
            assert_eq!(ks, (2..=10).collect::<Vec<_>>());
        }
    }

    #[test]
    fn max_k_is_clamped_to_n_minus_one() {
        // Three points: only k = 2 is a candidate (KL needs W_3).
        let pts = [0.0, 0.0, 1.0, 0.0, 10.0, 0.0];
        let m = meta_cluster(
            &pts,
            2,
            &MetaClusterParams::default(),
            &mut ChaCha8Rng::seed_from_u64(0),
        )
        .unwrap();
        assert_eq!(m.k_star, 2);
        assert_eq!(m.candidates.len(), 1);
        assert_eq!(m.clustering.assignments, vec![0, 0, 1]);
        // Five points, max_k = 10 → candidates 2..=4.
        let pts5 = [0.0, 1.0, 2.0, 10.0, 11.0];
        let m = meta_cluster(
            &pts5,
            1,
            &MetaClusterParams::default(),
            &mut ChaCha8Rng::seed_from_u64(0),
        )
        .unwrap();
        assert_eq!(m.candidates.len(), 3);
        assert_eq!(m.k_star, 2);
    }

    #[test]
    fn degenerate_data_does_not_panic() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        // All points identical.
        let same = [1.5; 24];
        let m = meta_cluster(&same, 2, &MetaClusterParams::default(), &mut rng).unwrap();
        assert!((2..=10).contains(&m.k_star));
        // Two locations with many duplicates.
        let mut dup = vec![0.0; 10];
        dup.extend(vec![4.0; 10]);
        let m = meta_cluster(&dup, 1, &MetaClusterParams::default(), &mut rng).unwrap();
        assert_eq!(m.k_star, 2, "{:?} {:?}", m.votes, m.candidates);
        // Huge but finite coordinates.
        let huge = [1e300, -1e300, 0.0, 1e300, 5.0, -1e300, 3.0, 2.0];
        let _ = meta_cluster(&huge, 2, &MetaClusterParams::default(), &mut rng).unwrap();
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let p = MetaClusterParams::default();
        let ok = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let name = |e: LearnerError| match e {
            LearnerError::InvalidParameter { name, .. } => name,
            other => panic!("unexpected {other:?}"),
        };
        let mut nan = ok;
        nan[3] = f64::NAN;
        assert_eq!(name(meta_cluster(&nan, 2, &p, &mut rng).unwrap_err()), "points");
        let mut inf = ok;
        inf[1] = f64::NEG_INFINITY;
        assert!(matches!(
            meta_cluster(&inf, 2, &p, &mut rng),
            Err(LearnerError::NonFinite { index: 1, .. })
        ));
        assert_eq!(name(meta_cluster(&ok, 0, &p, &mut rng).unwrap_err()), "dim");
        assert!(matches!(
            meta_cluster(&ok, 4, &p, &mut rng),
            Err(LearnerError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            meta_cluster(&ok, 3, &p, &mut rng),
            Err(LearnerError::InsufficientData(_))
        ));
        assert!(matches!(
            meta_cluster(&[], 3, &p, &mut rng),
            Err(LearnerError::InsufficientData(_))
        ));
        for (bad, field) in [
            (MetaClusterParams { max_k: 1, ..p.clone() }, "max_k"),
            (MetaClusterParams { max_k: 0, ..p.clone() }, "max_k"),
            (
                MetaClusterParams {
                    restarts: 0,
                    ..p.clone()
                },
                "restarts",
            ),
            (
                MetaClusterParams {
                    max_iterations: 0,
                    ..p.clone()
                },
                "max_iterations",
            ),
        ] {
            assert_eq!(name(bad.check().unwrap_err()), field);
            assert_eq!(name(meta_cluster(&ok, 2, &bad, &mut rng).unwrap_err()), field);
        }
        assert!(p.check().is_ok());
    }

    #[test]
    fn voting_tie_breaks() {
        let cand = |k, db, du, ch, kl, si| Candidate {
            k,
            davies_bouldin: db,
            dunn: du,
            calinski_harabasz: ch,
            krzanowski_lai: kl,
            silhouette: si,
        };
        let nan = f64::NAN;
        let cs = vec![
            cand(2, 0.5, 1.0, 10.0, nan, 0.5),
            cand(3, 0.5, 2.0, 5.0, nan, 0.7),
            cand(4, 0.4, 2.0, 10.0, nan, 0.7),
        ];
        let v = vote(&cs);
        // DB → 4, Dunn tie 3/4 → 3, CH tie 2/4 → 2, KL all NaN → no vote,
        // silhouette tie 3/4 → 3.
        assert_eq!(
            v,
            vec![
                (ValidityIndex::DaviesBouldin, 4),
                (ValidityIndex::Dunn, 3),
                (ValidityIndex::CalinskiHarabasz, 2),
                (ValidityIndex::Silhouette, 3),
            ]
        );
        assert_eq!(winner(&v, 4), 3);
        // 2 votes for 4, 2 for 2: the smaller k wins.
        let tie = [
            (ValidityIndex::DaviesBouldin, 4),
            (ValidityIndex::Dunn, 2),
            (ValidityIndex::CalinskiHarabasz, 4),
            (ValidityIndex::Silhouette, 2),
        ];
        assert_eq!(winner(&tie, 4), 2);
        assert_eq!(winner(&[], 4), 2);
        // Infinity is an extreme value, not skipped.
        let inf = vec![
            cand(2, f64::INFINITY, f64::INFINITY, 1.0, 1.0, 0.1),
            cand(3, 1.0, 1.0, f64::INFINITY, 1.0, 0.2),
        ];
        let v = vote(&inf);
        assert_eq!(v[0], (ValidityIndex::DaviesBouldin, 3));
        assert_eq!(v[1], (ValidityIndex::Dunn, 2));
        assert_eq!(v[2], (ValidityIndex::CalinskiHarabasz, 3));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Any finite input (including many coincident points, drawn from
        /// a small grid) gives a valid result and never panics.
        #[test]
        fn any_finite_input_gives_a_valid_result(
            dim in 1usize..4,
            grid in proptest::collection::vec(-3i32..3, 9..90),
            seed in 0u64..1000,
        ) {
            let n = grid.len() / dim;
            let pts: Vec<f64> = grid[..n * dim].iter().map(|&v| f64::from(v) * 0.5).collect();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let m = meta_cluster(&pts, dim, &MetaClusterParams::default(), &mut rng).unwrap();
            let max_k = 10.min(n - 1);
            proptest::prop_assert!((2..=max_k).contains(&m.k_star));
            proptest::prop_assert_eq!(m.clustering.k, m.k_star);
            proptest::prop_assert_eq!(m.candidates.len(), max_k - 1);
            let mut counts = vec![0usize; m.k_star];
            for &a in &m.clustering.assignments {
                counts[a] += 1;
            }
            proptest::prop_assert!(counts.iter().all(|&c| c > 0));
            let w = within_dispersion(&pts, dim, &m.clustering.assignments, m.k_star).unwrap();
            proptest::prop_assert!((w - m.clustering.within_ss).abs() <= 1e-9 * w.max(1.0));
        }
    }

    #[test]
    fn serde_round_trip() {
        let mut data_rng = ChaCha8Rng::seed_from_u64(2);
        let cs = centres(2, 3, &mut data_rng);
        let (pts, _) = blobs(&cs, 20, 0.3, &mut data_rng);
        let m = meta_cluster(
            &pts,
            3,
            &MetaClusterParams::default(),
            &mut ChaCha8Rng::seed_from_u64(1),
        )
        .unwrap();
        let s = serde_json::to_string(&m).unwrap();
        let back: MetaClustering = serde_json::from_str(&s).unwrap();
        assert_eq!(back.k_star, m.k_star);
        assert_eq!(back.clustering, m.clustering);
        assert_eq!(back.votes, m.votes);
        assert_eq!(back.candidates.len(), m.candidates.len());
        for (b, c) in back.candidates.iter().zip(&m.candidates) {
            for i in ValidityIndex::ALL {
                assert_eq!(b.value(i).to_bits(), c.value(i).to_bits());
            }
        }
        // Non-finite index values survive JSON.
        let c = Candidate {
            k: 2,
            davies_bouldin: f64::INFINITY,
            dunn: f64::NAN,
            calinski_harabasz: 1.0,
            krzanowski_lai: f64::NAN,
            silhouette: -0.5,
        };
        let back: Candidate = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back.davies_bouldin, f64::INFINITY);
        assert!(back.dunn.is_nan() && back.krzanowski_lai.is_nan());
    }
}
