//! Staged relevance determination (Sec. 7.4.2): train, threshold the
//! feature relevances, discard the features below the threshold, retrain
//! on the rest, and repeat.
//!
//! In the thesis (KUKA-LWR/Kinect experiment) three rounds were run: after
//! the first only the output-view features were reduced, after the second
//! both views; the threshold was the mean relevance plus one standard
//! deviation, and the output view's shape-difference and motion features
//! were thresholded separately. Here each such set of features is a
//! *group*, thresholded on its own, and a plan says which groups are
//! reduced after which stage.

use std::fmt;

/// Keeps the features whose relevance is at least `mean + k·s.d.` of
/// `lambda` (population standard deviation; `k = 1` in Sec. 7.4.2). Never
/// returns an empty selection: when no feature reaches the threshold (e.g.
/// `[0, 1, 1]`), the features of the largest relevance are kept; all equal
/// relevances keep everything. Non-finite relevances count as 0.
///
/// ```
/// use afford_relevance::staged::select_above_mean_sd;
/// assert_eq!(select_above_mean_sd(&[0.1, 0.1, 0.1, 0.7], 1.0), vec![false, false, false, true]);
/// assert_eq!(select_above_mean_sd(&[0.25; 4], 1.0), vec![true; 4]);
/// ```
pub fn select_above_mean_sd(lambda: &[f64], k: f64) -> Vec<bool> {
    let n = lambda.len();
    if n == 0 {
        return Vec::new();
    }
    let v: Vec<f64> = lambda.iter().map(|&x| if x.is_finite() { x } else { 0.0 }).collect();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let scale = v.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(f64::MIN_POSITIVE);
    let eps = 1e-12 * scale;
    let threshold = mean + if k.is_finite() { k } else { 1.0 } * sd;
    let keep: Vec<bool> = v.iter().map(|&x| x >= threshold - eps).collect();
    if keep.contains(&true) {
        return keep;
    }
    let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    v.iter().map(|&x| x >= max - eps).collect()
}

/// One stage of a staged run.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// The features (original indices) each group trained with.
    pub features: Vec<Vec<usize>>,
    /// The relevances the retraining returned, per group, aligned with
    /// `features`.
    pub relevances: Vec<Vec<f64>>,
    /// The features each group keeps for the next stage (equal to
    /// `features` for groups not reduced after this stage).
    pub kept: Vec<Vec<usize>>,
}

/// Why a staged run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum StagedError<E> {
    /// The retraining callback failed.
    Retrain {
        /// The stage (0-based).
        stage: usize,
        /// Its error.
        error: E,
    },
    /// The callback returned relevances of the wrong shape.
    Shape {
        /// The stage (0-based).
        stage: usize,
        /// The group (`None`: the number of groups was wrong).
        group: Option<usize>,
        /// The expected length.
        expected: usize,
        /// The length returned.
        got: usize,
    },
    /// A plan row has a different number of groups than `groups`.
    Plan {
        /// The stage.
        stage: usize,
        /// The number of groups.
        expected: usize,
        /// The row's length.
        got: usize,
    },
}

impl<E: fmt::Display> fmt::Display for StagedError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StagedError::Retrain { stage, error } => write!(f, "retraining at stage {} failed: {error}", stage + 1),
            StagedError::Shape {
                stage,
                group,
                expected,
                got,
            } => match group {
                Some(g) => write!(
                    f,
                    "stage {}: group {g} has {expected} features but {got} relevances were returned",
                    stage + 1
                ),
                None => write!(
                    f,
                    "stage {}: {got} relevance groups returned, expected {expected}",
                    stage + 1
                ),
            },
            StagedError::Plan { stage, expected, got } => write!(
                f,
                "the plan for stage {} names {got} groups, expected {expected}",
                stage + 1
            ),
        }
    }
}

impl<E: fmt::Debug + fmt::Display> std::error::Error for StagedError<E> {}

/// Runs staged relevance determination (Sec. 7.4.2).
///
/// `groups` partitions the features into separately thresholded groups
/// (original feature indices, e.g. `[input, output shape, output motion]`).
/// `plan[s][g]` says whether group `g` is reduced after stage `s`; there
/// are `plan.len()` stages. At each stage `retrain(stage, &features)` is
/// called with the features every group currently keeps and must return
/// their relevances, group by group in the same order (any non-negative
/// scale: each group is thresholded at its own mean + `k` s.d., see
/// [`select_above_mean_sd`]). Returns every stage's features, relevances
/// and kept features; the final selection is the last stage's `kept`.
///
/// ```
/// use afford_relevance::staged::staged_relevance;
/// // input features 0–3, output features 4–7; the thesis's plan: output
/// // only after stage 1, both after stage 2, a final stage without reduction
/// let groups = vec![vec![0, 1, 2, 3], vec![4, 5, 6, 7]];
/// let plan = vec![vec![false, true], vec![true, true], vec![false, false]];
/// let stages = staged_relevance(&groups, &plan, 1.0, |_, feats: &[Vec<usize>]| {
///     // a "learner" that finds features 1 and 5 relevant
///     Ok::<_, String>(feats.iter().map(|g| g.iter().map(|&f| if f == 1 || f == 5 { 1.0 } else { 0.1 }).collect()).collect())
/// }).unwrap();
/// assert_eq!(stages[0].kept, vec![vec![0, 1, 2, 3], vec![5]]);
/// assert_eq!(stages[2].features, vec![vec![1], vec![5]]);
/// ```
pub fn staged_relevance<E, F>(
    groups: &[Vec<usize>],
    plan: &[Vec<bool>],
    k: f64,
    mut retrain: F,
) -> Result<Vec<Stage>, StagedError<E>>
where
    F: FnMut(usize, &[Vec<usize>]) -> Result<Vec<Vec<f64>>, E>,
{
    let mut current: Vec<Vec<usize>> = groups.to_vec();
    let mut stages = Vec::with_capacity(plan.len());
    for (stage, reduce) in plan.iter().enumerate() {
        if reduce.len() != groups.len() {
            return Err(StagedError::Plan {
                stage,
                expected: groups.len(),
                got: reduce.len(),
            });
        }
        let relevances = retrain(stage, &current).map_err(|error| StagedError::Retrain { stage, error })?;
        if relevances.len() != current.len() {
            return Err(StagedError::Shape {
                stage,
                group: None,
                expected: current.len(),
                got: relevances.len(),
            });
        }
        let mut kept = Vec::with_capacity(current.len());
        for (g, (feats, rel)) in current.iter().zip(&relevances).enumerate() {
            if rel.len() != feats.len() {
                return Err(StagedError::Shape {
                    stage,
                    group: Some(g),
                    expected: feats.len(),
                    got: rel.len(),
                });
            }
            if reduce[g] {
                let keep = select_above_mean_sd(rel, k);
                kept.push(feats.iter().zip(keep).filter(|(_, k)| *k).map(|(&f, _)| f).collect());
            } else {
                kept.push(feats.clone());
            }
        }
        stages.push(Stage {
            features: std::mem::replace(&mut current, kept.clone()),
            relevances,
            kept,
        });
    }
    Ok(stages)
}

/// The plan of Sec. 7.4.2 for `[input, output groups…]`: three stages;
/// after the first only the output groups are reduced, after the second
/// all groups, and the third trains on what remains.
pub fn thesis_plan(output_groups: usize) -> Vec<Vec<bool>> {
    let n = 1 + output_groups;
    let first = (0..n).map(|g| g > 0).collect();
    vec![first, vec![true; n], vec![false; n]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_is_mean_plus_one_sd() {
        // mean 0.2, population s.d. 0.2 → threshold 0.4
        let l = [0.0, 0.1, 0.1, 0.4, 0.4];
        let m = 0.2;
        let sd = ((0.04 + 0.01 + 0.01 + 0.04 + 0.04) / 5.0f64).sqrt();
        assert!((m + sd - 0.367_4).abs() < 1e-3);
        assert_eq!(select_above_mean_sd(&l, 1.0), vec![false, false, false, true, true]);
        // k = 0 is the plain mean of Sec. 5.3.2.1
        assert_eq!(select_above_mean_sd(&l, 0.0), vec![false, false, false, true, true]);
        // nothing reaches the threshold: the maxima are kept
        assert_eq!(select_above_mean_sd(&[0.0, 1.0, 1.0], 1.0), vec![false, true, true]);
        assert_eq!(select_above_mean_sd(&[f64::NAN, 1.0], 1.0), vec![false, true]);
        assert!(select_above_mean_sd(&[], 1.0).is_empty());
    }

    #[test]
    fn groups_are_thresholded_separately_and_follow_the_plan() {
        // group 1 (output shape) has high values throughout; group 2
        // (motion) low ones — a joint threshold would drop all of group 2.
        let groups = vec![vec![0, 1, 2], vec![3, 4, 5, 6], vec![7, 8, 9, 10]];
        let rel = |f: usize| match f {
            3..=6 => [0.9, 0.9, 0.9, 3.0][f - 3],
            7..=10 => [0.01, 0.01, 0.2, 0.01][f - 7],
            _ => [0.1, 0.5, 0.1][f],
        };
        let mut calls = Vec::new();
        let stages = staged_relevance(&groups, &thesis_plan(2), 1.0, |s, feats: &[Vec<usize>]| {
            calls.push((s, feats.to_vec()));
            Ok::<_, ()>(feats.iter().map(|g| g.iter().map(|&f| rel(f)).collect()).collect())
        })
        .unwrap();
        assert_eq!(stages.len(), 3);
        assert_eq!(stages[0].kept, vec![vec![0, 1, 2], vec![6], vec![9]]);
        assert_eq!(stages[1].kept, vec![vec![1], vec![6], vec![9]]);
        assert_eq!(stages[2].features, stages[1].kept);
        assert_eq!(stages[2].kept, stages[2].features);
        assert_eq!(calls.len(), 3);
        assert_eq!(calls[1].1, stages[0].kept);
    }

    #[test]
    fn errors_are_reported() {
        let groups = vec![vec![0, 1], vec![2]];
        let e = staged_relevance(&groups, &[vec![true]], 1.0, |_, _| Ok::<_, ()>(vec![])).unwrap_err();
        assert!(matches!(e, StagedError::Plan { .. }));
        let e = staged_relevance(&groups, &[vec![true, true]], 1.0, |_, _| Ok::<_, ()>(vec![vec![1.0]])).unwrap_err();
        assert!(matches!(e, StagedError::Shape { group: None, .. }));
        let e = staged_relevance(&groups, &[vec![true, true]], 1.0, |_, _| {
            Ok::<_, String>(vec![vec![1.0], vec![1.0]])
        })
        .unwrap_err();
        assert!(e.to_string().contains("group 0 has 2 features"), "{e}");
        let e = staged_relevance(&groups, &[vec![true, true]], 1.0, |_, _| {
            Err::<Vec<Vec<f64>>, _>("boom")
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "retraining at stage 1 failed: boom");
    }
}
