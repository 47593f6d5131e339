//! FC1, the thesis's first Fisher-criterion relevance rule (Sec. 5.2.1,
//! Eqs. 5.7–5.13), online during supervised LVQ training and at
//! classification time (Sec. 5.3.2).

use serde::{Deserialize, Serialize};

use crate::fisher::{
    fisher_scores, fisher_scores_into, normalise, normalise_in_place, FisherScratch, WeightedPrototypes,
};
use crate::seam::{LvqEvent, RelevanceContext, RelevanceRule};
use crate::util::argmin_by;

/// FC1 during supervised training: at every update the Fisher criterion
/// score is estimated over the weighted class prototypes (Eqs. 5.9–5.12,
/// with the square of Eq. 5.11, [`fisher_scores`]) and `λ` becomes the
/// running mean of its normalised value (Eq. 5.13):
///
/// ```text
/// λ_{l,t+1} = λ_{l,t} + ( F̂(l) / Σ_l' F̂(l') − λ_{l,t} ) / (t + 1).
/// ```
///
/// Readings taken (docs/relevance.md):
///
/// - `c^i` are the fixed prototype labels given to [`Fc1::new`];
/// - `p^i = p(x ∈ R^i | y = c^i)` (Eq. 5.7) is estimated by the number of
///   training samples of class `c^i` that prototype `i` won (its correct
///   wins, counted from the events: the nearest prototype by
///   `ctx.distances`, judged by `ctx.judge`), normalised within the class;
///   a class with no correct win yet has uniform `p^i`;
/// - the priors `N^c/N` are the class frequencies of the training samples
///   seen so far (the sample's class is the label of any prototype the
///   judge calls correct), Laplace-smoothed (`N^c + 1`) so that a class
///   not seen yet does not drop out of the score;
/// - `t` counts the updates this rule has averaged, so the first one
///   replaces the initial `λ`; an update whose scores are all zero (no
///   dimension separates the classes, e.g. all prototypes equal) carries no
///   information and is skipped, leaving `λ` and `t` unchanged.
///
/// The score is computed over the prototypes as they are *before* this
/// update moves them, and includes this sample's win.
///
/// ```
/// use afford_relevance::fc1::Fc1;
/// use afford_relevance::seam::RelevanceRule;
/// let fc1 = Fc1::new(vec![0, 1, 0, 1]);
/// assert_eq!(fc1.name("GLVQ"), "FC1GLVQ");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fc1 {
    labels: Vec<usize>,
    wins: Vec<u64>,
    class_counts: Vec<u64>,
    updates: u64,
    #[serde(skip)]
    scratch: Scratch,
}

/// Reusable buffers; not part of the state (never serialised, and equal
/// whatever they hold).
#[derive(Debug, Clone, Default)]
struct Scratch {
    classes: Vec<Option<usize>>,
    weights: Vec<f64>,
    priors: Vec<f64>,
    fisher: FisherScratch,
    scores: Vec<f64>,
}

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Fc1 {
    /// FC1 for prototypes with the fixed labels `labels` (prototype `i` has
    /// class `labels[i]`).
    pub fn new(labels: Vec<usize>) -> Self {
        let nclass = labels.iter().map(|c| c.saturating_add(1)).max().unwrap_or(0);
        Fc1 {
            wins: vec![0; labels.len()],
            class_counts: vec![0; nclass],
            labels,
            updates: 0,
            scratch: Scratch::default(),
        }
    }

    /// The prototype labels.
    pub fn labels(&self) -> &[usize] {
        &self.labels
    }

    /// How often each prototype won a training sample of its own class
    /// (the unnormalised `p^i`).
    pub fn wins(&self) -> &[u64] {
        &self.wins
    }

    /// How many training samples of each class were seen.
    pub fn class_counts(&self) -> &[u64] {
        &self.class_counts
    }

    /// The number of updates averaged so far (`t` of Eq. 5.13).
    pub fn updates(&self) -> u64 {
        self.updates
    }
}

impl RelevanceRule for Fc1 {
    fn name(&self, base: &str) -> String {
        format!("FC1{base}")
    }

    fn check(&self) -> Result<(), String> {
        let classes: std::collections::BTreeSet<usize> = self.labels.iter().copied().collect();
        if classes.len() < 2 {
            return Err(format!(
                "labels must name at least 2 classes for a Fisher score, got {}",
                classes.len()
            ));
        }
        Ok(())
    }

    fn update(&mut self, ctx: &RelevanceContext<'_>, lambda: &mut [f64]) -> bool {
        let m = self.labels.len();
        let dim = ctx.dim;
        if ctx.distances.len() != m || ctx.prototypes.len() != m * dim || lambda.len() != dim || dim == 0 {
            return false;
        }
        // (a deserialised rule may carry state of the wrong shape)
        let nclass = self.labels.iter().map(|c| c.saturating_add(1)).max().unwrap_or(0);
        self.wins.resize(m, 0);
        if self.class_counts.len() < nclass {
            self.class_counts.resize(nclass, 0);
        }
        // The sample's class, from any prototype judged correct.
        if let Some(y) = (0..m)
            .find(|&i| ctx.judge.verdict(i) == Some(true))
            .map(|i| self.labels[i])
        {
            self.class_counts[y] += 1;
        }
        let bmu = match ctx.event {
            LvqEvent::Winner { winner, .. } if winner < m => Some(winner),
            _ => argmin_by(ctx.distances, |_| true),
        };
        if let Some(b) = bmu {
            if ctx.judge.verdict(b) == Some(true) {
                self.wins[b] += 1;
            }
        }
        let s = &mut self.scratch;
        s.classes.clear();
        s.classes.extend(self.labels.iter().map(|&c| Some(c)));
        s.weights.clear();
        s.weights.extend(self.wins.iter().map(|&w| w as f64));
        s.priors.clear();
        // Laplace-smoothed, so that a class not yet seen still counts.
        s.priors.extend(self.class_counts.iter().map(|&n| n as f64 + 1.0));
        fisher_scores_into(
            &WeightedPrototypes {
                prototypes: ctx.prototypes,
                dim,
                classes: &s.classes,
                weights: &s.weights,
                priors: &s.priors,
            },
            &mut s.fisher,
            &mut s.scores,
        );
        running_mean(lambda, &mut s.scores, &mut self.updates)
    }
}

/// Eqs. 5.13 / 5.24: folds the normalised `scores` into the running mean
/// `lambda` after `t` updates; all-zero scores are skipped. Returns whether
/// `lambda` changed.
/// `scores` is normalised in place.
pub(crate) fn running_mean(lambda: &mut [f64], scores: &mut [f64], t: &mut u64) -> bool {
    if !scores.iter().any(|&v| v.is_finite() && v > 0.0) {
        return false;
    }
    normalise_in_place(scores);
    let k = (*t as f64) + 1.0;
    for (l, &f) in lambda.iter_mut().zip(scores.iter()) {
        *l += (f - *l) / k;
    }
    *t += 1;
    true
}

/// FC1 at classification time (Sec. 5.3.2, notes.md): the normalised
/// Fisher score (Eqs. 5.9–5.12) over the prototypes with a class
/// (`classes[i] = Some(c)`; pass `None` for unlabelled or culled ones),
/// with `p^i` proportional to `wins[i]` (how often prototype `i` won
/// training samples of its class) within each class, and class priors
/// proportional to the summed wins of each class. No running average.
///
/// Prototypes beyond the shortest of `classes`, `wins` and
/// `prototypes.len() / dim` are ignored. Returns weights that are
/// non-negative and sum to 1 (uniform when no dimension separates the
/// classes, or with fewer than two classes).
///
/// ```
/// use afford_relevance::fc1::fc1_relevances;
/// // two classes separated in x, equal in y
/// let w = [0.0, 1.0, 0.1, 2.0, 1.0, 1.0, 0.9, 2.0];
/// let l = fc1_relevances(&w, 2, &[Some(0), Some(0), Some(1), Some(1)], &[3, 1, 2, 2]);
/// assert!(l[0] > 0.99 && l[1] < 0.01);
/// ```
pub fn fc1_relevances(prototypes: &[f64], dim: usize, classes: &[Option<usize>], wins: &[u64]) -> Vec<f64> {
    let nclass = classes.iter().flatten().map(|c| c.saturating_add(1)).max().unwrap_or(0);
    let mut priors = vec![0.0; nclass];
    for (c, &w) in classes.iter().zip(wins) {
        if let Some(c) = c {
            priors[*c] += w as f64;
        }
    }
    fc1_relevances_with_priors(prototypes, dim, classes, wins, &priors)
}

/// [`fc1_relevances`] with explicit class priors `N^c/N` (normalised over
/// the classes present; all zero means uniform).
pub fn fc1_relevances_with_priors(
    prototypes: &[f64],
    dim: usize,
    classes: &[Option<usize>],
    wins: &[u64],
    priors: &[f64],
) -> Vec<f64> {
    let weights: Vec<f64> = wins.iter().map(|&w| w as f64).collect();
    normalise(&fisher_scores(&WeightedPrototypes {
        prototypes,
        dim,
        classes,
        weights: &weights,
        priors,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seam::apply_update;
    use crate::testing::{ctx, sq_distances, Labels};

    /// Feeds `(x, y)` to `rule` with fixed prototypes (LVQ1-type events).
    fn feed(rule: &mut Fc1, protos: &[f64], dim: usize, lambda: &mut Vec<f64>, x: &[f64], y: usize) -> bool {
        let labels = rule.labels().to_vec();
        let d = sq_distances(x, protos, lambda);
        let winner = argmin_by(&d, |_| true).unwrap();
        let judge = Labels::new(labels.clone(), y);
        let ev = LvqEvent::Winner {
            winner,
            correct: labels[winner] == y,
        };
        let rel = lambda.clone();
        let c = ctx(x, protos, dim, &rel, &d, ev, &judge);
        let mut buf = Vec::new();
        let changed = apply_update(rule, &c, &mut buf);
        if changed {
            *lambda = buf;
        }
        changed
    }

    #[test]
    fn two_one_d_classes_give_the_closed_form_fisher_score() {
        // Class 0 prototypes at 0 and 2, class 1 at 4 and 6, each winning
        // equally often: class means 1 and 5, overall 3, S_B = 4, S_W = 1,
        // F = 4 (Eqs. 5.9–5.12). In 1-D the normalised score is 1, so check
        // the score itself through the classification-time function and
        // the online rule on a second, constant dimension.
        let protos = [0.0, 7.0, 2.0, 7.0, 4.0, 7.0, 6.0, 7.0];
        let classes = [Some(0), Some(0), Some(1), Some(1)];
        let f = fisher_scores(&WeightedPrototypes {
            prototypes: &protos,
            dim: 2,
            classes: &classes,
            weights: &[5.0; 4],
            priors: &[10.0, 10.0],
        });
        assert!((f[0] - 4.0).abs() < 1e-12);
        assert_eq!(f[1], 0.0);
        let l = fc1_relevances(&protos, 2, &classes, &[5, 5, 5, 5]);
        assert_eq!(l, vec![1.0, 0.0]);
        // Online: samples at the prototypes, each winning its own.
        let mut rule = Fc1::new(vec![0, 0, 1, 1]);
        let mut lambda = vec![0.5, 0.5];
        for (x, y) in [(0.0, 0), (2.0, 0), (4.0, 1), (6.0, 1)] {
            assert!(feed(&mut rule, &protos, 2, &mut lambda, &[x, 7.0], y));
        }
        assert_eq!(rule.wins(), &[1, 1, 1, 1]);
        assert_eq!(rule.class_counts(), &[2, 2]);
        assert_eq!(rule.updates(), 4);
        assert!((lambda[0] - 1.0).abs() < 1e-12 && lambda[1].abs() < 1e-12);
    }

    #[test]
    fn running_mean_follows_eq_5_13() {
        // dim 0 separates, dim 1 ties with it while win counts are equal,
        // then falls once prototype 1 wins more.
        let protos = [0.0, 0.0, 1.0, 2.0, 10.0, 1.0];
        let mut rule = Fc1::new(vec![0, 0, 1]);
        let mut lambda = vec![0.5, 0.5];
        // first update: x won by prototype 0 (class 0): p = (1, 0) in class 0,
        // class 0 mean (0, 0), class 1 mean (10, 1); S_W = 0 in both dims (only
        // one weighted prototype per class) → both get the fallback score 1:
        // λ = (½, ½).
        assert!(feed(&mut rule, &protos, 2, &mut lambda, &[0.0, 0.0], 0));
        assert!((lambda[0] - 0.5).abs() < 1e-12);
        // second update: prototype 2 (class 1) wins, still S_W = 0: λ unchanged.
        assert!(feed(&mut rule, &protos, 2, &mut lambda, &[10.0, 1.0], 1));
        assert!((lambda[0] - 0.5).abs() < 1e-12);
        // third: prototype 1 wins for class 0: p = (½, ½) in class 0, priors
        // (2 + 1, 1 + 1) ∝ (0.6, 0.4). dim 0: class means 0.5, 10, S_B > 0,
        // S_W = 0.6·0.25 > 0; dim 1: class means 1, 1 → S_B = 0 → score 0.
        let lambda_before = lambda.clone();
        assert!(feed(&mut rule, &protos, 2, &mut lambda, &[1.0, 2.0], 0));
        // normalised score (1, 0); t = 2 → λ = λ + ((1, 0) − λ)/3
        assert!((lambda[0] - (lambda_before[0] + (1.0 - lambda_before[0]) / 3.0)).abs() < 1e-12);
        assert!((lambda[1] - (lambda_before[1] * 2.0 / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn constant_feature_gets_zero_weight_without_nan() {
        let protos = [0.0, 0.3, 0.2, 0.3, 0.8, 0.3, 1.0, 0.3];
        let mut rule = Fc1::new(vec![0, 0, 1, 1]);
        let mut lambda = vec![0.5, 0.5];
        for k in 0..40 {
            let x = (k % 10) as f64 / 9.0;
            feed(&mut rule, &protos, 2, &mut lambda, &[x, 0.3], usize::from(x > 0.5));
            assert!(lambda.iter().all(|v| v.is_finite() && *v >= 0.0));
        }
        assert!(lambda[1] < 1e-12, "{lambda:?}");
        assert!((lambda.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn all_equal_prototypes_are_skipped() {
        let protos = [0.5, 0.5, 0.5, 0.5];
        let mut rule = Fc1::new(vec![0, 1]);
        let mut lambda = vec![0.5, 0.5];
        assert!(!feed(&mut rule, &protos, 2, &mut lambda, &[0.5, 0.5], 0));
        assert_eq!(rule.updates(), 0);
        assert_eq!(lambda, vec![0.5, 0.5]);
    }

    #[test]
    fn mismatched_context_changes_nothing() {
        let mut rule = Fc1::new(vec![0, 1, 0]);
        let judge = Labels::new(vec![0, 1, 0], 0);
        let c = ctx(
            &[0.0],
            &[0.0, 1.0],
            1,
            &[1.0],
            &[0.0, 1.0],
            LvqEvent::Winner {
                winner: 0,
                correct: true,
            },
            &judge,
        );
        let mut lambda = vec![1.0];
        assert!(!rule.update(&c, &mut lambda));
        assert!(Fc1::new(vec![0, 0]).check().unwrap_err().contains("labels"));
        assert!(rule.check().is_ok());
    }

    #[test]
    fn classification_time_skips_culled_prototypes() {
        // prototype 2 (class 0) is culled: it would otherwise blur dim 0
        let w = [0.0, 0.0, 1.0, 1.0, 5.0, 0.5, 0.1, 1.0];
        let all = fc1_relevances(&w, 2, &[Some(0), Some(1), Some(0), Some(1)], &[4, 4, 1, 4]);
        let culled = fc1_relevances(&w, 2, &[Some(0), Some(1), None, Some(1)], &[4, 4, 1, 4]);
        assert!(culled[0] > all[0]);
        for l in [all, culled] {
            assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // bad input: mismatched lengths and one class
        let l = fc1_relevances(&w, 2, &[Some(0)], &[]);
        assert_eq!(l, vec![0.5, 0.5]);
        assert!(fc1_relevances(&w, 0, &[Some(0)], &[1]).is_empty());
    }
}
