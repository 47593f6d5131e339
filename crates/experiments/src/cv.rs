//! Repeated stratified k-fold cross-validation (Sec. 7.1.2) and per-fold
//! min–max scaling fitted on the training folds only.

use afford_learner::scaling::MinMaxScaler;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::dataset::Dataset;
use crate::error::{ExperimentError, Result};

/// Mixes a seed with a stream of indices into a new, well-spread seed
/// (SplitMix64 finaliser), so that every (trial, fold) draws from its own
/// generator and results do not depend on the order jobs run in.
pub fn derive_seed(seed: u64, path: &[u64]) -> u64 {
    let mut z = seed ^ 0x9E37_79B9_7F4A_7C15;
    for &p in path {
        z = z.wrapping_add(p.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// Checks that every class has at least `k` samples, so that stratified
/// k-fold cross-validation puts a sample of every class into every test
/// fold (and leaves the rest for training). Needs `k ≥ 2`.
pub fn check_stratifiable(data: &Dataset, k: usize) -> Result<()> {
    if k < 2 {
        return Err(ExperimentError::Usage(format!(
            "cross-validation needs at least 2 folds, got {k}"
        )));
    }
    for (c, &n) in data.class_counts().iter().enumerate() {
        if n < k {
            return Err(ExperimentError::TooFewSamples {
                class: data.class_names[c].clone(),
                count: n,
                folds: k,
            });
        }
    }
    Ok(())
}

/// Stratified k-fold split of `0..labels.len()`: within each class the
/// samples are shuffled and dealt to the folds in turn (the dealing
/// continues across classes, so fold sizes differ by at most one). Returns
/// the `k` test folds, each in ascending order; fold `f`'s training set is
/// every other index. Fails when a class has fewer than `k` samples.
pub fn stratified_kfold(labels: &[usize], class_names: &[String], k: usize, seed: u64) -> Result<Vec<Vec<usize>>> {
    if k < 2 {
        return Err(ExperimentError::Usage(format!(
            "cross-validation needs at least 2 folds, got {k}"
        )));
    }
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut folds = vec![Vec::new(); k];
    let mut next = 0;
    for c in 0..classes {
        let mut members: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        if members.is_empty() {
            continue;
        }
        if members.len() < k {
            return Err(ExperimentError::TooFewSamples {
                class: class_names.get(c).cloned().unwrap_or_else(|| c.to_string()),
                count: members.len(),
                folds: k,
            });
        }
        members.shuffle(&mut rng);
        for i in members {
            folds[next].push(i);
            next = (next + 1) % k;
        }
    }
    for f in &mut folds {
        f.sort_unstable();
    }
    Ok(folds)
}

/// The training indices of fold `f`: every index of `0..n` not in `test`.
pub fn complement(n: usize, test: &[usize]) -> Vec<usize> {
    let mut is_test = vec![false; n];
    for &i in test {
        is_test[i] = true;
    }
    (0..n).filter(|&i| !is_test[i]).collect()
}

/// One fold's data, scaled by a min–max scaler fitted on its training
/// samples only (the test samples may fall outside `[0, 1]`).
#[derive(Debug, Clone)]
pub struct ScaledFold {
    /// Scaled training samples, in the dataset's order.
    pub train_x: Vec<Vec<f64>>,
    /// Their labels.
    pub train_y: Vec<usize>,
    /// Scaled test samples.
    pub test_x: Vec<Vec<f64>>,
    /// Their labels.
    pub test_y: Vec<usize>,
    /// The scaler, fitted on the training samples.
    pub scaler: MinMaxScaler,
}

impl ScaledFold {
    /// Splits `data` into the training set (`train`) and test set (`test`)
    /// and scales both with a scaler fitted on the training set.
    pub fn new(data: &Dataset, train: &[usize], test: &[usize]) -> Result<ScaledFold> {
        let raw_train: Vec<&[f64]> = train.iter().map(|&i| data.features[i].as_slice()).collect();
        let scaler = MinMaxScaler::fit(&raw_train)?;
        let scale =
            |idx: &[usize]| -> Vec<Vec<f64>> { idx.iter().map(|&i| scaler.transform(&data.features[i])).collect() };
        Ok(ScaledFold {
            train_x: scale(train),
            train_y: train.iter().map(|&i| data.labels[i]).collect(),
            test_x: scale(test),
            test_y: test.iter().map(|&i| data.labels[i]).collect(),
            scaler: scaler.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(k: usize) -> Vec<String> {
        (0..k).map(|c| c.to_string()).collect()
    }

    #[test]
    fn folds_are_stratified_disjoint_and_cover_everything() {
        let data = Dataset::wine();
        let folds = stratified_kfold(&data.labels, &data.class_names, 10, 5).unwrap();
        assert_eq!(folds.len(), 10);
        let mut all: Vec<usize> = folds.concat();
        all.sort_unstable();
        assert_eq!(all, (0..data.len()).collect::<Vec<_>>(), "disjoint and covering");
        let counts = data.class_counts();
        for f in &folds {
            assert!((17..=18).contains(&f.len()), "{}", f.len());
            for (c, &n) in counts.iter().enumerate() {
                let in_fold = f.iter().filter(|&&i| data.labels[i] == c).count();
                assert!(in_fold == n / 10 || in_fold == n / 10 + 1, "class {c}: {in_fold}");
            }
            let train = complement(data.len(), f);
            assert_eq!(train.len() + f.len(), data.len());
            assert!(train.iter().all(|i| f.binary_search(i).is_err()));
        }
        assert_eq!(folds, stratified_kfold(&data.labels, &data.class_names, 10, 5).unwrap());
        assert_ne!(folds, stratified_kfold(&data.labels, &data.class_names, 10, 6).unwrap());
    }

    #[test]
    fn a_class_with_one_sample_is_a_clear_error() {
        let labels = vec![0, 0, 0, 1, 1, 1, 2];
        let e = stratified_kfold(&labels, &["a".into(), "b".into(), "lonely".into()], 3, 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("class `lonely` has 1 sample") && e.contains("3-fold"), "{e}");
        assert!(stratified_kfold(&labels, &names(3), 1, 0).is_err());
    }

    #[test]
    fn scaling_is_fitted_on_the_training_fold_only() {
        let data = Dataset {
            name: "t".into(),
            features: vec![vec![0.0], vec![10.0], vec![5.0], vec![100.0]],
            labels: vec![0, 1, 0, 1],
            class_names: names(2),
            feature_names: vec!["f".into()],
        };
        let fold = ScaledFold::new(&data, &[0, 1, 2], &[3]).unwrap();
        assert_eq!(fold.train_x, vec![vec![0.0], vec![1.0], vec![0.5]]);
        assert_eq!(
            fold.test_x,
            vec![vec![10.0]],
            "test sample scaled by the training range"
        );
        assert_eq!(fold.train_y, vec![0, 1, 0]);
        assert_eq!(fold.test_y, vec![1]);
    }

    #[test]
    fn derived_seeds_differ() {
        assert_ne!(derive_seed(1, &[0, 1]), derive_seed(1, &[1, 0]));
        assert_ne!(derive_seed(1, &[0]), derive_seed(2, &[0]));
        assert_eq!(derive_seed(7, &[3, 4]), derive_seed(7, &[3, 4]));
    }
}
