//! Relevance of output-view features for class discovery (Sec. 5.3.2.1).
//!
//! The output view has no classes yet, so each feature is scored by how
//! well histogram partitions of the prototypes along it separate them:
//! dimension `i`'s range is split into `k` equal bins, the bins serve as
//! the classes of the Fisher score (Eqs. 5.9–5.12) of dimension `i`, the
//! score is averaged over `k = 2, 4, 6, 8, 10`, and the features whose
//! weight exceeds the mean weight are kept for meta-clustering.

use crate::fisher::{fisher_scores, normalise, WeightedPrototypes};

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
    for i in 0..dim {
        let column = |j: usize| prototypes[j * dim + i];
        let (lo, hi) = (0..m)
            .map(column)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if hi <= lo || !hi.is_finite() || !lo.is_finite() {
            continue; // constant feature: no partition separates anything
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
            let wp = WeightedPrototypes {
                prototypes,
                dim,
                classes: &classes,
                weights,
                priors: &priors,
            };
            // The score of dimension i under its own partition.
            let f = fisher_scores(&wp)[i];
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
