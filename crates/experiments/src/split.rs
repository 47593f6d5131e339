//! Splitting sample indices for held-out scoring, from a seed.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Splits `0..n` into (train, test) with `round(fraction·n)` test samples
/// drawn at random (at least one of each when `0 < fraction < 1` and
/// `n ≥ 2`). Both parts are in ascending order.
pub fn holdout(n: usize, fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut k = (fraction.clamp(0.0, 1.0) * n as f64).round() as usize;
    if fraction > 0.0 && fraction < 1.0 && n >= 2 {
        k = k.clamp(1, n - 1);
    }
    let (mut test, mut train) = (idx[..k].to_vec(), idx[k..].to_vec());
    test.sort_unstable();
    train.sort_unstable();
    (train, test)
}

/// A stratified hold-out: within every class, `fraction` of its samples
/// (rounded, at least one when the class has two or more) go to the test
/// part. Both parts are in ascending order.
pub fn stratified_holdout(labels: &[usize], fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for c in 0..classes {
        let mut members: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        members.shuffle(&mut rng);
        let mut k = (fraction.clamp(0.0, 1.0) * members.len() as f64).round() as usize;
        if fraction > 0.0 && members.len() >= 2 {
            k = k.clamp(1, members.len() - 1);
        }
        test.extend_from_slice(&members[..k]);
        train.extend_from_slice(&members[k..]);
    }
    train.sort_unstable();
    test.sort_unstable();
    (train, test)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holdout_partitions() {
        let (tr, te) = holdout(10, 0.3, 1);
        assert_eq!((tr.len(), te.len()), (7, 3));
        let mut all = [tr.clone(), te.clone()].concat();
        all.sort_unstable();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        assert_eq!(holdout(10, 0.3, 1), (tr, te));
    }

    #[test]
    fn stratified_keeps_class_shares() {
        let labels: Vec<usize> = (0..30).map(|i| i / 10).collect();
        let (tr, te) = stratified_holdout(&labels, 0.2, 3);
        assert_eq!(te.len(), 6);
        for c in 0..3 {
            assert_eq!(te.iter().filter(|&&i| labels[i] == c).count(), 2);
        }
        assert_eq!(tr.len() + te.len(), 30);
    }
}
