//! Relevance of output-view features for class discovery (Sec. 5.3.2.1).
//!
//! The output view has no classes yet, so each feature is scored by how
//! well histogram partitions of the prototypes along it separate them:
//! dimension `i`'s range is split into `k` equal bins, the bins serve as
//! the classes of the Fisher score (Eqs. 5.9–5.12) of dimension `i`, the
//! score is averaged over `k = 2, 4, 6, 8, 10`, and the features whose
//! weight exceeds the mean weight are kept for meta-clustering.

use crate::fisher::{fisher_scores, fisher_scores_into, normalise, FisherScratch, WeightedPrototypes};

/// The bin counts the thesis averages over.
pub const THESIS_BINS: [usize; 5] = [2, 4, 6, 8, 10];

/// Histogram-partition relevance weights `λ_i` (normalised to sum 1) of
/// every feature of a prototype matrix (`M × dim`, row-major). Prototype
/// `j` has weight `weights[j]` within its bin (pass equal weights, or win
/// counts to favour prototypes that quantise data), and bins have priors
/// proportional to their summed weights.
///
/// ```
/// use afford_relevance::output_view::{histogram_relevance, select_above_mean, THESIS_BINS};
/// // dim 0: two tight modes; dim 1: evenly spread
/// let mut w = Vec::new();
/// for j in 0..20 {
///     w.push(if j < 10 { 0.0 + 0.001 * j as f64 } else { 1.0 - 0.001 * j as f64 });
///     w.push(j as f64 / 19.0);
/// }
/// let lambda = histogram_relevance(&w, 2, &[1.0; 20], &THESIS_BINS);
/// assert!(lambda[0] > lambda[1]);
/// assert_eq!(select_above_mean(&lambda), vec![true, false]);
/// ```
pub fn histogram_relevance(prototypes: &[f64], dim: usize, weights: &[f64], bins: &[usize]) -> Vec<f64> {
    let m = weights.len();
    let mut score = vec![0.0; dim];
    let mut classes = vec![None; m];
    let mut column_values = vec![0.0; m];
    let mut scratch = FisherScratch::default();
    let mut one = Vec::with_capacity(1);
    for i in 0..dim {
        let column = |j: usize| prototypes[j * dim + i];
        let (lo, hi) = (0..m)
            .map(column)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if hi <= lo || !hi.is_finite() || !lo.is_finite() {
            continue; // constant feature: no partition separates anything
        }
        for (j, v) in column_values.iter_mut().enumerate() {
            *v = column(j);
        }
        let mut acc = 0.0;
        let mut used = 0usize;
        for &k in bins.iter().filter(|&&k| k >= 2) {
            let mut priors = vec![0.0; k];
            for j in 0..m {
                let b = (((column(j) - lo) / (hi - lo)) * k as f64).floor().min(k as f64 - 1.0) as usize;
                classes[j] = Some(b);
                priors[b] += weights[j].max(0.0);
            }
            // The score of dimension i under its own partition: S_B and S_W
            // of that one column. Only a positive S_B over a zero S_W
            // depends on the other dimensions (it takes the largest finite
            // score among them, [`crate::fisher::ratio_scores`]); then the
            // scores of every dimension are computed.
            fisher_scores_into(
                &WeightedPrototypes {
                    prototypes: &column_values,
                    dim: 1,
                    classes: &classes,
                    weights,
                    priors: &priors,
                },
                &mut scratch,
                &mut one,
            );
            let (sb, sw) = scratch.between_within();
            let f = if sb[0] > 1e-300 && sb[0].is_finite() && !(sw[0] > 1e-300 && (sb[0] / sw[0]).is_finite()) {
                let wp = WeightedPrototypes {
                    prototypes,
                    dim,
                    classes: &classes,
                    weights,
                    priors: &priors,
                };
                fisher_scores(&wp)[i]
            } else {
                one[0]
            };
            if f.is_finite() {
                acc += f;
                used += 1;
            }
        }
        if used > 0 {
            score[i] = acc / used as f64;
        }
    }
    normalise(&score)
}

/// Keeps the features whose weight is above the mean weight (the
/// threshold of Sec. 5.3.2.1). Never returns an empty selection: if no
/// weight exceeds the mean (all equal), every feature is kept.
pub fn select_above_mean(lambda: &[f64]) -> Vec<bool> {
    let mean = lambda.iter().sum::<f64>() / lambda.len().max(1) as f64;
    let keep: Vec<bool> = lambda.iter().map(|&v| v > mean + 1e-12).collect();
    if keep.iter().any(|&k| k) {
        keep
    } else {
        vec![true; lambda.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The definition, computing every dimension's score under each
    /// partition and keeping the partitioned dimension's (O(dim²)).
    fn by_definition(prototypes: &[f64], dim: usize, weights: &[f64], bins: &[usize]) -> Vec<f64> {
        let m = weights.len();
        let mut score = vec![0.0; dim];
        for i in 0..dim {
            let column = |j: usize| prototypes[j * dim + i];
            let (lo, hi) = (0..m)
                .map(column)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            if hi <= lo {
                continue;
            }
            let (mut acc, mut used) = (0.0, 0);
            for &k in bins.iter().filter(|&&k| k >= 2) {
                let mut priors = vec![0.0; k];
                let classes: Vec<Option<usize>> = (0..m)
                    .map(|j| {
                        let b = (((column(j) - lo) / (hi - lo)) * k as f64).floor().min(k as f64 - 1.0) as usize;
                        priors[b] += weights[j];
                        Some(b)
                    })
                    .collect();
                let f = fisher_scores(&WeightedPrototypes {
                    prototypes,
                    dim,
                    classes: &classes,
                    weights,
                    priors: &priors,
                })[i];
                if f.is_finite() {
                    acc += f;
                    used += 1;
                }
            }
            if used > 0 {
                score[i] = acc / used as f64;
            }
        }
        normalise(&score)
    }

    #[test]
    fn one_column_per_partition_gives_the_definitions_scores() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for case in 0..30 {
            let (m, dim) = (rng.random_range(4..40), rng.random_range(1..8));
            let mut w: Vec<f64> = (0..m * dim).map(|_| rng.random_range(0.0..1.0)).collect();
            // A two-valued feature: zero variance within its bins, the
            // case that borrows the other dimensions' scores.
            if dim > 1 && case % 2 == 0 {
                for j in 0..m {
                    w[j * dim] = (j % 2) as f64;
                }
            }
            let weights: Vec<f64> = (0..m).map(|_| rng.random_range(0..5) as f64).collect();
            assert_eq!(
                histogram_relevance(&w, dim, &weights, &THESIS_BINS),
                by_definition(&w, dim, &weights, &THESIS_BINS),
                "case {case}"
            );
        }
    }
}
