//! Choosing `k*` by the stability of the k-means partitions across random
//! subsets of the points ([`super::KSelection::Stability`]; not in the
//! thesis, one of the remedies the learner-fidelity study measured, see
//! `docs/kstar.md`). The idea is Ben-Hur, Elisseeff & Guyon (2002): a `k`
//! that matches the data's structure is found again, whichever part of the
//! data k-means sees; a `k` that cuts a cluster in two cuts it differently
//! each time.
//!
//! For each candidate `k`, k-means (the meta-clustering's restarts and
//! iterations) runs on `resamples` random subsets of
//! `max(⌈0.8 n⌉, K)` points drawn without replacement; each partition is
//! extended to all `n` points by their nearest centroid, and the
//! stability of `k` is the mean adjusted Rand index (Hubert & Arabie
//! 1985) over every pair of these partitions, the points weighted by their
//! weights.

use rand::Rng;

use super::kmeans::Workspace;
use super::MetaClusterParams;
use crate::error::LearnerError;

/// Share of the points each resample keeps.
const SUBSAMPLE: f64 = 0.8;

/// Adjusted Rand index of two labelings of the same points (Hubert &
/// Arabie 1985; scikit-learn's `adjusted_rand_score`): 1 for the same
/// partition up to renaming, about 0 for independent ones, negative for
/// less agreement than chance. Two labelings that both put every point in
/// one cluster (or both every point alone) give 1.
///
/// ```
/// use afford_learner::meta::adjusted_rand_index;
///
/// assert_eq!(adjusted_rand_index(&[0, 0, 1, 1], &[1, 1, 0, 0])?, 1.0);
/// assert!((adjusted_rand_index(&[0, 0, 1, 1], &[0, 0, 1, 2])? - 4.0 / 7.0).abs() < 1e-12);
/// # Ok::<(), afford_learner::LearnerError>(())
/// ```
///
/// Errors: labelings of different lengths.
pub fn adjusted_rand_index(a: &[usize], b: &[usize]) -> Result<f64, LearnerError> {
    if a.len() != b.len() {
        return Err(LearnerError::DimensionMismatch {
            what: "second labeling".to_string(),
            expected: a.len(),
            got: b.len(),
        });
    }
    Ok(weighted_ari(a, b, None))
}

/// The adjusted Rand index with point `i` counted `weights[i]` times
/// (`None`: once).
pub(crate) fn weighted_ari(a: &[usize], b: &[usize], weights: Option<&[f64]>) -> f64 {
    let ka = a.iter().max().map_or(0, |m| m + 1);
    let kb = b.iter().max().map_or(0, |m| m + 1);
    let mut table = vec![0.0; ka * kb];
    let mut rows = vec![0.0; ka];
    let mut cols = vec![0.0; kb];
    let mut total = 0.0;
    for (i, (&x, &y)) in a.iter().zip(b).enumerate() {
        let w = weights.map_or(1.0, |w| w[i]);
        table[x * kb + y] += w;
        rows[x] += w;
        cols[y] += w;
        total += w;
    }
    let pairs = |m: f64| m * (m - 1.0) / 2.0;
    let index: f64 = table.iter().map(|&m| pairs(m)).sum();
    let sum_a: f64 = rows.iter().map(|&m| pairs(m)).sum();
    let sum_b: f64 = cols.iter().map(|&m| pairs(m)).sum();
    let all = pairs(total);
    if all <= 0.0 {
        return 1.0;
    }
    let expected = sum_a * sum_b / all;
    let max = (sum_a + sum_b) / 2.0;
    if max == expected {
        // Both labelings trivial in the same way (one cluster, or singletons).
        return 1.0;
    }
    (index - expected) / (max - expected)
}

/// The stability of every `k = 2 ..= max_k` (checked input: `n > max_k`,
/// positive weights), drawing from `rng` in increasing `k`.
pub(crate) fn stabilities<R: Rng + ?Sized>(
    points: &[f64],
    weights: &[f64],
    dim: usize,
    max_k: usize,
    resamples: usize,
    params: &MetaClusterParams,
    rng: &mut R,
) -> Vec<(usize, f64)> {
    let n = weights.len();
    let m = ((SUBSAMPLE * n as f64).ceil() as usize).max(max_k).min(n);
    let unit = weights.iter().all(|&w| w == 1.0);
    let w_opt = (!unit).then_some(weights);
    let mut sub_points = vec![0.0; m * dim];
    let mut sub_weights = vec![0.0; m];
    (2..=max_k)
        .map(|k| {
            let labelings: Vec<Vec<usize>> = (0..resamples)
                .map(|_| {
                    let mut chosen = rand::seq::index::sample(rng, n, m).into_vec();
                    chosen.sort_unstable();
                    for (slot, &i) in chosen.iter().enumerate() {
                        sub_points[slot * dim..(slot + 1) * dim].copy_from_slice(&points[i * dim..(i + 1) * dim]);
                        sub_weights[slot] = weights[i];
                    }
                    let c = Workspace::new(m, dim, k).with_weights(&sub_weights).run(
                        &sub_points,
                        k,
                        params.restarts,
                        params.max_iterations,
                        rng,
                    );
                    points.chunks_exact(dim).map(|x| c.nearest_centroid(x)).collect()
                })
                .collect();
            let mut sum = 0.0;
            let mut count = 0usize;
            for i in 0..labelings.len() {
                for j in (i + 1)..labelings.len() {
                    sum += weighted_ari(&labelings[i], &labelings[j], w_opt);
                    count += 1;
                }
            }
            (k, sum / count as f64)
        })
        .collect()
}

/// The most stable `k` (the smallest on a tie; NaN skipped; 2 if none).
pub(crate) fn most_stable(stability: &[(usize, f64)]) -> usize {
    let mut best: Option<(usize, f64)> = None;
    for &(k, s) in stability {
        if s.is_nan() {
            continue;
        }
        if best.is_none_or(|(_, b)| s > b) {
            best = Some((k, s));
        }
    }
    best.map_or(2, |(k, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::meta::{meta_cluster, meta_cluster_weighted, KSelection};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Values from scikit-learn 1.x `adjusted_rand_score`.
    #[test]
    fn agrees_with_scikit_learn() {
        let cases: [(&[usize], &[usize], f64); 4] = [
            (&[0, 0, 1, 1], &[0, 0, 1, 2], 0.571_428_571_428_571_4),
            (&[0, 0, 1, 1, 2, 2, 2], &[1, 1, 0, 2, 2, 2, 0], 0.2125),
            (&[0, 0, 0, 0], &[0, 1, 2, 3], 0.0),
            (&[0, 0, 1, 1], &[1, 1, 0, 0], 1.0),
        ];
        for (a, b, want) in cases {
            let got = adjusted_rand_index(a, b).unwrap();
            assert!((got - want).abs() < 1e-12, "{a:?} {b:?}: {got} != {want}");
        }
        assert!(adjusted_rand_index(&[0, 1], &[0]).is_err());
    }

    #[test]
    fn integer_weights_are_repeated_points() {
        let a = [0, 0, 1, 1, 2];
        let b = [0, 1, 1, 1, 0];
        let w = [2.0, 1.0, 3.0, 1.0, 2.0];
        let (mut ra, mut rb) = (Vec::new(), Vec::new());
        for i in 0..a.len() {
            for _ in 0..w[i] as usize {
                ra.push(a[i]);
                rb.push(b[i]);
            }
        }
        let weighted = weighted_ari(&a, &b, Some(&w));
        let repeated = adjusted_rand_index(&ra, &rb).unwrap();
        assert!((weighted - repeated).abs() < 1e-12, "{weighted} vs {repeated}");
    }

    /// Three groups on a line, one of them wide: stability finds three.
    /// Splitting the wide group in two is as stable here (k-means with
    /// restarts cuts it the same way on every resample), so the tie rule
    /// decides between 3 and 4; two groups merged is unstable.
    #[test]
    fn stability_finds_well_separated_groups_and_is_seeded() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut pts = Vec::new();
        for (centre, spread) in [(0.0, 0.3), (10.0, 0.3), (20.0, 1.5)] {
            for _ in 0..15 {
                pts.push(centre + spread * (rng.random::<f64>() - 0.5));
                pts.push(rng.random::<f64>() * 0.1);
            }
        }
        let params = MetaClusterParams {
            selection: KSelection::Stability { resamples: 6 },
            ..Default::default()
        };
        let m = meta_cluster(&pts, 2, &params, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!(m.k_star, 3, "{:?}", m.stability);
        assert_eq!(m.stability.len(), 9);
        let s3 = m.stability[1].1;
        assert!(
            (s3 - 1.0).abs() < 1e-12,
            "three clear groups are found every time: {s3}"
        );
        assert!(
            m.stability[0].1 < 0.9,
            "merging two groups is unstable: {:?}",
            m.stability
        );
        assert!(m.stability.iter().all(|&(_, s)| s <= s3), "{:?}", m.stability);
        let again = meta_cluster(&pts, 2, &params, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!(m, again);
        // the vote itself is unchanged by the selection rule
        let vote = meta_cluster(
            &pts,
            2,
            &MetaClusterParams::default(),
            &mut ChaCha8Rng::seed_from_u64(1),
        )
        .unwrap();
        assert_eq!(vote.votes, m.votes);
        assert_eq!(vote.candidates, m.candidates);
        assert!(vote.stability.is_empty());
    }

    #[test]
    fn stability_takes_weights() {
        // four points per group, the last group's points weighted 5
        let pts = [0.0, 0.1, 0.2, 0.3, 5.0, 5.1, 5.2, 5.3, 9.0, 9.1, 9.2, 9.3];
        let mut w = [1.0; 12];
        w[8..].fill(5.0);
        let params = MetaClusterParams {
            selection: KSelection::Stability { resamples: 4 },
            ..Default::default()
        };
        let m = meta_cluster_weighted(&pts, &w, 1, &params, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        assert_eq!(m.k_star, 3, "{:?}", m.stability);
        let bad = MetaClusterParams {
            selection: KSelection::Stability { resamples: 1 },
            ..Default::default()
        };
        let err = meta_cluster(&pts, 1, &bad, &mut ChaCha8Rng::seed_from_u64(2)).unwrap_err();
        assert!(err.to_string().contains("resamples"), "{err}");
        // Weights are multiplicities: below 1, NaN or missing is an error naming them.
        for w_bad in [0.5, f64::NAN, 0.0] {
            let mut w2 = w;
            w2[3] = w_bad;
            let e = meta_cluster_weighted(&pts, &w2, 1, &params, &mut ChaCha8Rng::seed_from_u64(2)).unwrap_err();
            assert!(
                e.to_string().contains("weights") && e.to_string().contains("point 3"),
                "{e}"
            );
        }
        assert!(meta_cluster_weighted(&pts, &w[..11], 1, &params, &mut ChaCha8Rng::seed_from_u64(2)).is_err());
    }

    #[test]
    fn ties_go_to_the_smallest_k() {
        assert_eq!(most_stable(&[(2, 0.5), (3, 0.9), (4, 0.9)]), 3);
        assert_eq!(most_stable(&[(2, f64::NAN), (3, 0.1)]), 3);
        assert_eq!(most_stable(&[]), 2);
    }
}
