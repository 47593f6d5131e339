//! The RBF-kernel SVM baseline of Table 7.3, from `linfa-svm` (the
//! maintained SVM of the linfa project; C-SVC solved by SMO).
//!
//! Multi-class problems are decomposed one-vs-one, as LIBSVM (the thesis's
//! reference 19) does: one binary SVM per pair of classes, and the class
//! with most votes wins (ties go to the lower class index). The kernel is
//! `k(x, x') = exp(−γ ‖x − x'‖²)`; linfa's `gaussian_kernel(eps)` is the
//! same kernel with `eps = 1/γ`.
//!
//! `C` and `γ` are chosen for every outer training fold by an inner
//! stratified cross-validation on that training fold only
//! ([`SvmGrid`]); the chosen pair is then refitted on the whole training
//! fold and scored on the test fold. Data are min–max scaled on the outer
//! training fold; missing values are replaced by the training fold's
//! feature mean.

use indicatif::ProgressBar;
use linfa::prelude::*;
use linfa_svm::Svm;
use ndarray::{Array1, Array2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cv::{complement, derive_seed, stratified_kfold, ScaledFold};
use crate::dataset::Dataset;
use crate::error::{ExperimentError, Result};
use crate::protocol::{mean_sd, trial_folds, CellResult, Protocol};

/// The grid searched for `C` and `γ`, and the inner cross-validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SvmGrid {
    /// Candidate `C`.
    pub c: Vec<f64>,
    /// Candidate `γ`, as multiples of `1/n` (`n` features; LIBSVM's default
    /// `γ` is `1/n`).
    pub gamma_times_n: Vec<f64>,
    /// Folds of the inner cross-validation.
    pub inner_folds: usize,
}

impl Default for SvmGrid {
    /// `C ∈ {1, 10, 100, 1000}`, `γ·n ∈ {0.5, 2, 8, 32}`, 3 inner folds.
    fn default() -> Self {
        SvmGrid {
            c: vec![1.0, 10.0, 100.0, 1000.0],
            gamma_times_n: vec![0.5, 2.0, 8.0, 32.0],
            inner_folds: 3,
        }
    }
}

/// A trained one-vs-one RBF SVM.
pub struct OneVsOneSvm {
    classes: usize,
    /// `(a, b, model)`: `true` votes for `a`.
    pairs: Vec<(usize, usize, Svm<f64, bool>)>,
    /// A class present alone in the training data (no pair to train).
    only: Option<usize>,
}

impl OneVsOneSvm {
    /// Fits the SVM with penalty `c` and kernel width `gamma`.
    pub fn fit(x: &[Vec<f64>], y: &[usize], classes: usize, c: f64, gamma: f64) -> Result<OneVsOneSvm> {
        let present: Vec<usize> = (0..classes).filter(|k| y.contains(k)).collect();
        let mut pairs = Vec::new();
        for (i, &a) in present.iter().enumerate() {
            for &b in &present[i + 1..] {
                let idx: Vec<usize> = (0..y.len()).filter(|&s| y[s] == a || y[s] == b).collect();
                let dim = x[0].len();
                let records = Array2::from_shape_fn((idx.len(), dim), |(r, l)| x[idx[r]][l]);
                let targets = Array1::from_iter(idx.iter().map(|&s| y[s] == a));
                let data = linfa::Dataset::new(records, targets);
                let model = Svm::<f64, bool>::params()
                    .pos_neg_weights(c, c)
                    .gaussian_kernel(1.0 / gamma)
                    .fit(&data)
                    .map_err(|e| ExperimentError::Svm(e.to_string()))?;
                pairs.push((a, b, model));
            }
        }
        let only = if present.len() == 1 { Some(present[0]) } else { None };
        if present.is_empty() {
            return Err(ExperimentError::Svm("no training samples".into()));
        }
        Ok(OneVsOneSvm { classes, pairs, only })
    }

    /// The predicted class of `x`.
    pub fn predict(&self, x: &[f64]) -> usize {
        if let Some(c) = self.only {
            return c;
        }
        let v = ndarray::ArrayView1::from(x);
        let mut votes = vec![0usize; self.classes];
        for (a, b, m) in &self.pairs {
            if m.predict(v) {
                votes[*a] += 1;
            } else {
                votes[*b] += 1;
            }
        }
        let mut best = 0;
        for (k, &n) in votes.iter().enumerate() {
            if n > votes[best] {
                best = k;
            }
        }
        best
    }

    /// Accuracy on a labelled set.
    pub fn accuracy(&self, x: &[Vec<f64>], y: &[usize]) -> f64 {
        let ok = x.iter().zip(y).filter(|(s, &l)| self.predict(s) == l).count();
        ok as f64 / x.len().max(1) as f64
    }
}

/// Replaces NaN by the per-feature mean of `train` (in place in both sets).
fn impute(fold: &mut ScaledFold) {
    let dim = fold.train_x.first().map_or(0, Vec::len);
    for l in 0..dim {
        let vals: Vec<f64> = fold.train_x.iter().map(|r| r[l]).filter(|v| !v.is_nan()).collect();
        let mean = if vals.is_empty() {
            0.0
        } else {
            vals.iter().sum::<f64>() / vals.len() as f64
        };
        for r in fold.train_x.iter_mut().chain(fold.test_x.iter_mut()) {
            if r[l].is_nan() {
                r[l] = mean;
            }
        }
    }
}

/// Chooses `(C, γ)` by inner stratified cross-validation on one training
/// fold; the first best pair in grid order wins ties.
pub fn select(x: &[Vec<f64>], y: &[usize], classes: usize, grid: &SvmGrid, seed: u64) -> Result<(f64, f64)> {
    let names: Vec<String> = (0..classes).map(|c| c.to_string()).collect();
    let min_class = (0..classes)
        .map(|c| y.iter().filter(|&&l| l == c).count())
        .filter(|&n| n > 0)
        .min();
    let k = grid.inner_folds.min(min_class.unwrap_or(0));
    let n = x.first().map_or(1, Vec::len) as f64;
    let mut best = (grid.c[0], grid.gamma_times_n[0] / n, f64::NEG_INFINITY);
    if k < 2 {
        return Ok((best.0, best.1));
    }
    let present: Vec<usize> = y.to_vec();
    let folds = stratified_kfold(&present, &names, k, seed)?;
    for &c in &grid.c {
        for &g in &grid.gamma_times_n {
            let gamma = g / n;
            let mut acc = 0.0;
            for test in &folds {
                let train = complement(y.len(), test);
                let tx: Vec<Vec<f64>> = train.iter().map(|&i| x[i].clone()).collect();
                let ty: Vec<usize> = train.iter().map(|&i| y[i]).collect();
                let vx: Vec<Vec<f64>> = test.iter().map(|&i| x[i].clone()).collect();
                let vy: Vec<usize> = test.iter().map(|&i| y[i]).collect();
                acc += OneVsOneSvm::fit(&tx, &ty, classes, c, gamma)?.accuracy(&vx, &vy);
            }
            if acc > best.2 {
                best = (c, gamma, acc);
            }
        }
    }
    Ok((best.0, best.1))
}

/// Table 7.3's SVM column for one dataset: `trials` trials of stratified
/// `protocol.folds`-fold cross-validation (the same folds as the LVQ
/// learners get from the same seed), with `(C, γ)` selected on each
/// training fold. Jobs run in parallel; `progress` advances per fold.
pub fn evaluate_svm(
    data: &Dataset,
    trials: usize,
    protocol: &Protocol,
    grid: &SvmGrid,
    progress: &ProgressBar,
) -> Result<CellResult> {
    data.validate()?;
    let folds = trial_folds(data, protocol, trials)?;
    let jobs: Vec<(usize, usize)> = (0..trials)
        .flat_map(|t| (0..protocol.folds).map(move |f| (t, f)))
        .collect();
    let accuracies: Vec<f64> = jobs
        .par_iter()
        .map(|&(t, f)| {
            let test = &folds[t][f];
            let train = complement(data.len(), test);
            let mut fold = ScaledFold::new(data, &train, test)?;
            impute(&mut fold);
            let seed = derive_seed(protocol.seed, &[t as u64, f as u64, 3]);
            let (c, gamma) = select(&fold.train_x, &fold.train_y, data.classes(), grid, seed)?;
            let model = OneVsOneSvm::fit(&fold.train_x, &fold.train_y, data.classes(), c, gamma)?;
            progress.inc(1);
            Ok(model.accuracy(&fold.test_x, &fold.test_y))
        })
        .collect::<Result<_>>()?;
    let (mean, sd) = mean_sd(&accuracies);
    Ok(CellResult {
        learner: "SVM".into(),
        dataset: data.name.clone(),
        regime: "svm".into(),
        accuracies,
        mean,
        sd,
        mean_relevances: Vec::new(),
        one_class_folds: 0,
        mean_prototypes_outside: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separates_three_blobs() {
        let mut x = Vec::new();
        let mut y = Vec::new();
        for (c, (cx, cy)) in [(0.1, 0.1), (0.9, 0.1), (0.5, 0.9)].into_iter().enumerate() {
            for i in 0..10 {
                let d = i as f64 * 0.01;
                x.push(vec![cx + d, cy - d]);
                y.push(c);
            }
        }
        let m = OneVsOneSvm::fit(&x, &y, 3, 10.0, 2.0).unwrap();
        assert_eq!(m.accuracy(&x, &y), 1.0);
        assert_eq!(m.predict(&[0.5, 0.85]), 2);
        let (c, g) = select(&x, &y, 3, &SvmGrid::default(), 1).unwrap();
        assert!(c > 0.0 && g > 0.0);
    }

    #[test]
    fn iris_cross_validated() {
        let r = evaluate_svm(
            &Dataset::iris(),
            1,
            &Protocol::default(),
            &SvmGrid::default(),
            &ProgressBar::hidden(),
        )
        .unwrap();
        assert_eq!(r.accuracies.len(), 10);
        assert!(r.mean > 0.9, "{}", r.mean);
    }
}
