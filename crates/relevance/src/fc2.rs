//! FC2, the thesis's second Fisher-criterion relevance rule (Sec. 5.2.2,
//! Eqs. 5.14–5.24): a local Fisher score between the nearest prototypes
//! of different classes, from per-prototype Gaussian kernels.

use serde::{Deserialize, Serialize};

use crate::fc1::running_mean;
use crate::fisher::ratio_scores_into;
use crate::seam::{LvqEvent, RelevanceContext, RelevanceRule};
use crate::util::argmin_by;

/// FC2. Every prototype `w^i` carries a diagonal Gaussian `N(μ^i, Σ^i)`
/// (Eqs. 5.14–5.15) estimating the part of its receptive field it
/// classifies correctly: when the nearest prototype `w^j` classifies the
/// sample correctly, its mean and variance are updated online in each
/// dimension (Welford's method, Eqs. 5.16–5.17):
///
/// ```text
/// μ^j_{l,t} = μ^j_{l,t−1} + (x_l − μ^j_{l,t−1}) / t
/// ŝ^j_{l,t} = ŝ^j_{l,t−1} + (x_l − μ^j_{l,t−1})(x_l − μ^j_{l,t}),   s^j_{l,t} = ŝ^j_{l,t} / (t − 1)
/// ```
///
/// (`t` counting that prototype's updates in dimension `l`; missing (NaN)
/// entries are not counted). Then the Fisher score is estimated over the
/// set `W′` of the nearest prototype of each class (Eqs. 5.18–5.19):
///
/// ```text
/// F̃(l) = S̃_B(l) / S̃_W(l),  S̃_B(l) = (1/C) Σ_c (μ^c_l − μ̄_l)²,  μ̄_l = (1/C) Σ_c μ^c_l,  S̃_W(l) = Σ_c s^c_l
/// ```
///
/// (Eqs. 5.20–5.23) and `λ` becomes the running mean of its normalised
/// value (Eq. 5.24, as Eq. 5.13 for FC1).
///
/// Two modes:
///
/// - [`Fc2::supervised`]: prototypes have fixed labels; `W′` holds the
///   nearest prototype of every class (by `ctx.distances`).
/// - [`Fc2::self_supervised`] (Sec. 5.3.1, notes.md): no labels; `W′ =
///   {w^J, w^K}`, the nearest correct and nearest incorrect prototype —
///   from a GLVQ-type [`LvqEvent::Pair`], or for an LVQ1-type
///   [`LvqEvent::Winner`] found by asking `ctx.judge` for the prototypes
///   in increasing distance order.
///
/// "Correct" for the kernel update is the event's verdict for LVQ1-type
/// updates and `ctx.judge`'s verdict on the nearest prototype for
/// GLVQ-type ones.
///
/// **Before enough updates.** A variance needs two observations, so a
/// prototype's kernel is *ready* once it has been updated at least twice
/// in every dimension, and `W′` is taken over the prototypes with ready
/// kernels ("assuming a sufficient number of updates have been performed
/// on the relevant prototypes", Sec. 5.2.2): the nearest *ready* prototype
/// of each class, or the nearest ready correct and incorrect ones. Once
/// every prototype has a kernel this is exactly Eqs. 5.18–5.19; before,
/// prototypes that have never classified a sample correctly (no estimate
/// of their accurate receptive field) are passed over rather than
/// stalling the rule. If fewer than two members are found, `λ` is left
/// unchanged and the update is not counted in `t`. Likewise an update whose scores are all zero. A
/// dimension with zero within-class variance gets the degenerate-dimension
/// scores of [`ratio_scores`](crate::fisher::ratio_scores). So `λ` never becomes NaN, and stays at its
/// initial value until the first informative update, which replaces it.
///
/// ```
/// use afford_relevance::fc2::Fc2;
/// use afford_relevance::seam::RelevanceRule;
/// assert_eq!(Fc2::supervised(vec![0, 1]).name("LVQ1"), "FC2LVQ1");
/// assert_eq!(Fc2::self_supervised(49, 13).name("GLVQ"), "FC2GLVQ");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fc2 {
    labels: Option<Vec<usize>>,
    m: usize,
    dim: usize,
    counts: Vec<u64>,
    mean: Vec<f64>,
    m2: Vec<f64>,
    updates: u64,
    #[serde(skip)]
    scratch: Scratch,
}

/// Reusable buffers; not part of the state (never serialised, and equal
/// whatever they hold).
#[derive(Debug, Clone, Default)]
struct Scratch {
    order: Vec<usize>,
    members: Vec<usize>,
    nearest: Vec<Option<usize>>,
    sb: Vec<f64>,
    sw: Vec<f64>,
    scores: Vec<f64>,
}

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Fc2 {
    /// FC2 for a supervised learner whose prototype `i` has the fixed label
    /// `labels[i]`.
    pub fn supervised(labels: Vec<usize>) -> Self {
        let m = labels.len();
        Self::build(Some(labels), m, 0)
    }

    /// FC2 for the self-supervised learner (no prototype labels) with `m`
    /// prototypes of `dim` features.
    pub fn self_supervised(m: usize, dim: usize) -> Self {
        Self::build(None, m, dim)
    }

    fn build(labels: Option<Vec<usize>>, m: usize, dim: usize) -> Self {
        Fc2 {
            labels,
            m,
            dim,
            counts: vec![0; m * dim],
            mean: vec![0.0; m * dim],
            m2: vec![0.0; m * dim],
            updates: 0,
            scratch: Scratch::default(),
        }
    }

    /// The prototype labels (supervised mode).
    pub fn labels(&self) -> Option<&[usize]> {
        self.labels.as_deref()
    }

    /// The number of updates averaged so far (`t` of Eq. 5.24).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// How often prototype `i`'s kernel was updated in each dimension.
    pub fn counts(&self, i: usize) -> Option<&[u64]> {
        crate::util::row(&self.counts, i, self.dim)
    }

    /// The kernel mean `μ^i` (Eq. 5.16), once updated in every dimension.
    pub fn mean(&self, i: usize) -> Option<&[f64]> {
        let c = self.counts(i)?;
        if self.dim == 0 || c.contains(&0) {
            return None;
        }
        crate::util::row(&self.mean, i, self.dim)
    }

    /// The kernel variances `s^i` (Eq. 5.17), once ready (two updates in
    /// every dimension).
    pub fn variance(&self, i: usize) -> Option<Vec<f64>> {
        if !self.ready(i) {
            return None;
        }
        let m2 = crate::util::row(&self.m2, i, self.dim)?;
        let counts = self.counts(i)?;
        Some(m2.iter().zip(counts).map(|(s, &n)| s / (n - 1) as f64).collect())
    }

    fn ready(&self, i: usize) -> bool {
        self.dim > 0 && self.counts(i).is_some_and(|c| c.iter().all(|&n| n >= 2))
    }

    /// Resizes the kernels when the learner's shape differs from the one
    /// the rule was built for (e.g. `supervised` does not know `dim`).
    fn fit_shape(&mut self, m: usize, dim: usize) -> bool {
        if let Some(l) = &self.labels {
            if l.len() != m {
                return false;
            }
        }
        let n = m * dim;
        if self.m != m || self.dim != dim || self.counts.len() != n || self.mean.len() != n || self.m2.len() != n {
            *self = Self::build(self.labels.take(), m, dim);
        }
        true
    }

    /// Eqs. 5.16–5.17 for prototype `j`.
    fn welford(&mut self, j: usize, x: &[f64]) {
        let dim = self.dim;
        for l in 0..dim {
            let v = x.get(l).copied().unwrap_or(f64::NAN);
            if !v.is_finite() {
                continue;
            }
            let k = j * dim + l;
            self.counts[k] += 1;
            let old = self.mean[k];
            let new = old + (v - old) / self.counts[k] as f64;
            self.mean[k] = new;
            self.m2[k] += (v - old) * (v - new);
        }
    }

    /// Fills `scratch.members` with `W′`: the nearest prototype with a
    /// ready kernel of every class (supervised), or the nearest ready
    /// correct and nearest ready incorrect prototype (self-supervised).
    fn select(&mut self, ctx: &RelevanceContext<'_>) {
        let m = ctx.distances.len();
        let mut members = std::mem::take(&mut self.scratch.members);
        members.clear();
        if let Some(labels) = &self.labels {
            let nclass = labels.iter().map(|c| c.saturating_add(1)).max().unwrap_or(0);
            let mut nearest = std::mem::take(&mut self.scratch.nearest);
            nearest.clear();
            nearest.resize(nclass, None);
            for (i, &d) in ctx.distances.iter().enumerate() {
                let c = labels[i];
                if !d.is_nan() && self.ready(i) && nearest[c].is_none_or(|b| d < ctx.distances[b]) {
                    nearest[c] = Some(i);
                }
            }
            members.extend(nearest.iter().flatten());
            self.scratch.nearest = nearest;
        } else {
            // A GLVQ-type event names J and K; use them when their kernels
            // are ready, otherwise (and for LVQ1-type events) ask the judge
            // in increasing distance order.
            let (mut j, mut k) = match ctx.event {
                LvqEvent::Pair { correct, incorrect, .. } => (
                    (correct < m && self.ready(correct)).then_some(correct),
                    (incorrect < m && self.ready(incorrect)).then_some(incorrect),
                ),
                LvqEvent::Winner { .. } => (None, None),
            };
            if j.is_none() || k.is_none() {
                let mut order = std::mem::take(&mut self.scratch.order);
                order.clear();
                order.extend((0..m).filter(|&i| !ctx.distances[i].is_nan() && self.ready(i)));
                // a stable sort: ties keep index order
                order.sort_by(|&a, &b| ctx.distances[a].total_cmp(&ctx.distances[b]));
                for &i in &order {
                    if j.is_some() && k.is_some() {
                        break;
                    }
                    match ctx.judge.verdict(i) {
                        Some(true) if j.is_none() => j = Some(i),
                        Some(false) if k.is_none() => k = Some(i),
                        _ => {}
                    }
                }
                self.scratch.order = order;
            }
            members.extend(j.into_iter().chain(k));
        }
        self.scratch.members = members;
    }
}

impl RelevanceRule for Fc2 {
    fn name(&self, base: &str) -> String {
        format!("FC2{base}")
    }

    fn check(&self) -> Result<(), String> {
        if let Some(labels) = &self.labels {
            let classes: std::collections::BTreeSet<usize> = labels.iter().copied().collect();
            if classes.len() < 2 {
                return Err(format!(
                    "labels must name at least 2 classes for a Fisher score, got {}",
                    classes.len()
                ));
            }
        }
        Ok(())
    }

    fn update(&mut self, ctx: &RelevanceContext<'_>, lambda: &mut [f64]) -> bool {
        let (m, dim) = (ctx.distances.len(), ctx.dim);
        if dim == 0 || ctx.prototypes.len() != m * dim || lambda.len() != dim || !self.fit_shape(m, dim) {
            return false;
        }
        let kernel_update = match ctx.event {
            LvqEvent::Winner { winner, correct } => (correct && winner < m).then_some(winner),
            LvqEvent::Pair { .. } => argmin_by(ctx.distances, |_| true).filter(|&b| ctx.judge.verdict(b) == Some(true)),
        };
        if let Some(j) = kernel_update {
            self.welford(j, ctx.sample);
        }
        self.select(ctx);
        let mut members = std::mem::take(&mut self.scratch.members);
        members.dedup();
        let changed = if members.len() >= 2 {
            let c = members.len() as f64;
            let s = &mut self.scratch;
            s.sb.clear();
            s.sw.clear();
            for l in 0..dim {
                // relative to the first member: exact zeros for a constant feature
                let reference = self.mean[members[0] * dim + l];
                let mu = |k: usize| self.mean[k * dim + l] - reference;
                let mean = members.iter().map(|&k| mu(k)).sum::<f64>() / c;
                s.sb.push(members.iter().map(|&k| (mu(k) - mean).powi(2)).sum::<f64>() / c);
                s.sw.push(
                    members
                        .iter()
                        .map(|&k| self.m2[k * dim + l] / (self.counts[k * dim + l] - 1) as f64)
                        .sum::<f64>(),
                );
            }
            ratio_scores_into(&s.sb, &s.sw, &mut s.scores);
            running_mean(lambda, &mut s.scores, &mut self.updates)
        } else {
            false
        };
        self.scratch.members = members;
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fisher::{fisher_scores, WeightedPrototypes};
    use crate::seam::apply_update;
    use crate::testing::{ctx, sq_distances, Labels, Rng, Verdicts};

    /// One LVQ1-type step over fixed prototypes with labels.
    fn feed(rule: &mut Fc2, protos: &[f64], labels: &[usize], lambda: &mut Vec<f64>, x: &[f64], y: usize) -> bool {
        let d = sq_distances(x, protos, lambda);
        let winner = argmin_by(&d, |_| true).unwrap();
        let judge = Labels::new(labels.to_vec(), y);
        let ev = LvqEvent::Winner {
            winner,
            correct: labels[winner] == y,
        };
        let rel = lambda.clone();
        let c = ctx(x, protos, x.len(), &rel, &d, ev, &judge);
        let mut buf = Vec::new();
        let changed = apply_update(rule, &c, &mut buf);
        if changed {
            *lambda = buf;
        }
        changed
    }

    #[test]
    fn hand_computed_local_score() {
        // Prototype 0 (class 0) sees x = (0, 0), (2, 2); prototype 1 (class 1)
        // sees (10, 0), (12, 4). μ⁰ = (1, 1), s⁰ = (2, 2); μ¹ = (11, 2),
        // s¹ = (2, 8). C = 2: S_B = ((1 − 6)² + (11 − 6)²)/2 = 25 in x,
        // ((1 − 1.5)² + (2 − 1.5)²)/2 = 0.25 in y; S_W = 4 in x, 10 in y.
        // F = (6.25, 0.025) → λ = (6.25, 0.025)/6.275 after the first score.
        let protos = [1.0, 1.0, 11.0, 2.0];
        let labels = [0, 1];
        let mut rule = Fc2::supervised(labels.to_vec());
        let mut lambda = vec![0.5, 0.5];
        assert!(!feed(&mut rule, &protos, &labels, &mut lambda, &[0.0, 0.0], 0));
        assert!(!feed(&mut rule, &protos, &labels, &mut lambda, &[2.0, 2.0], 0));
        assert!(!feed(&mut rule, &protos, &labels, &mut lambda, &[10.0, 0.0], 1));
        assert_eq!(lambda, vec![0.5, 0.5], "no score before both kernels are ready");
        assert!(feed(&mut rule, &protos, &labels, &mut lambda, &[12.0, 4.0], 1));
        assert_eq!(rule.mean(1).unwrap(), &[11.0, 2.0]);
        assert_eq!(rule.variance(1).unwrap(), vec![2.0, 8.0]);
        assert_eq!(rule.updates(), 1);
        assert!((lambda[0] - 6.25 / 6.275).abs() < 1e-12, "{lambda:?}");
        assert!((lambda[1] - 0.025 / 6.275).abs() < 1e-12, "{lambda:?}");
    }

    #[test]
    fn wrong_winners_do_not_update_kernels() {
        let protos = [0.0, 10.0];
        let labels = [0, 1];
        let mut rule = Fc2::supervised(labels.to_vec());
        let mut lambda = vec![1.0];
        feed(&mut rule, &protos, &labels, &mut lambda, &[1.0], 1); // won by class 0: wrong
        assert_eq!(rule.counts(0).unwrap(), &[0]);
        assert_eq!(rule.counts(1).unwrap(), &[0]);
        assert!(rule.mean(0).is_none() && rule.variance(0).is_none());
    }

    /// Figure 5.2(b)/(c): two classes, each with two modes, separable in x
    /// within each pair of modes but with a poor global Fisher score; the
    /// y-dimension overlaps everywhere.
    #[test]
    fn figure_5_2_multimodal_example_scores_x_above_y() {
        let centres = [(0.0, 0.0, 0), (1.0, 0.0, 1), (10.0, 3.0, 0), (11.0, 3.0, 1)];
        let protos: Vec<f64> = centres.iter().flat_map(|&(x, y, _)| [x, y]).collect();
        let labels: Vec<usize> = centres.iter().map(|c| c.2).collect();
        let mut rng = Rng(52);
        let mut data = Vec::new();
        for k in 0..400 {
            let (cx, cy, c) = centres[k % 4];
            data.push(([cx + 0.1 * rng.normal(), cy + rng.normal()], c));
        }
        // the global Fisher score of x over the data (Eqs. 5.4–5.6) is poor
        let global = {
            let flat: Vec<f64> = data.iter().flat_map(|(x, _)| *x).collect();
            let classes: Vec<Option<usize>> = data.iter().map(|(_, c)| Some(*c)).collect();
            fisher_scores(&WeightedPrototypes {
                prototypes: &flat,
                dim: 2,
                classes: &classes,
                weights: &vec![1.0; data.len()],
                priors: &[1.0, 1.0],
            })
        };
        assert!(global[0] < 0.1, "{global:?}");
        let mut rule = Fc2::supervised(labels.clone());
        let mut lambda = vec![0.5, 0.5];
        for (x, y) in &data {
            feed(&mut rule, &protos, &labels, &mut lambda, x, *y);
            assert!(lambda.iter().all(|v| v.is_finite() && *v >= 0.0));
        }
        assert!(lambda[0] > 0.95, "{lambda:?}");
    }

    #[test]
    fn constant_feature_gets_zero_weight_without_nan() {
        let protos = [0.0, 0.7, 1.0, 0.7, 0.5, 0.7];
        let labels = [0, 1, 2];
        let mut rule = Fc2::supervised(labels.to_vec());
        let mut lambda = vec![0.5, 0.5];
        let mut rng = Rng(3);
        for k in 0..300 {
            let c = k % 3;
            let x = [protos[2 * c] + 0.1 * rng.normal(), 0.7];
            feed(&mut rule, &protos, &labels, &mut lambda, &x, c);
            assert!(lambda.iter().all(|v| v.is_finite() && *v >= 0.0));
        }
        assert!(rule.updates() > 0);
        assert_eq!(lambda[1], 0.0, "{lambda:?}");
        assert!((lambda[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn self_supervised_uses_the_judge_in_distance_order() {
        // 3 prototypes on a line; verdicts: 0 correct, 1 undecided, 2 wrong.
        let protos = [0.0, 0.0, 1.0, 5.0, 2.0, 1.0];
        let judge = Verdicts(vec![Some(true), None, Some(false)]);
        let mut rule = Fc2::self_supervised(3, 2);
        // make kernels 0 and 2 ready by hand (two correct wins each)
        rule.welford(0, &[0.0, 0.0]);
        rule.welford(0, &[0.2, 1.0]);
        rule.welford(2, &[2.0, 1.0]);
        rule.welford(2, &[2.2, 2.0]);
        let x = [0.1, 0.5];
        let d = sq_distances(&x, &protos, &[0.5, 0.5]);
        let ev = LvqEvent::Winner {
            winner: 0,
            correct: true,
        };
        let c = ctx(&x, &protos, 2, &[0.5, 0.5], &d, ev, &judge);
        let mut lambda = vec![0.5, 0.5];
        assert!(rule.update(&c, &mut lambda));
        // kernel 0 now has 3 points in x: 0, 0.2, 0.1 → μ = 0.1, s = 0.01; in y: 0, 1, 0.5 → μ 0.5, s 0.25
        // kernel 2: μ = (2.1, 1.5), s = (0.02, 0.5)
        // x: S_B = (1²+1²)/2 = 1, S_W = 0.03; y: S_B = 0.25, S_W = 0.75
        let fx = 1.0 / 0.03;
        let fy = 0.25 / 0.75;
        assert!((lambda[0] - fx / (fx + fy)).abs() < 1e-9, "{lambda:?}");
        // the same with a Pair event names J and K directly
        let mut rule2 = rule.clone();
        let mut l2 = vec![0.5, 0.5];
        let pair = LvqEvent::Pair {
            correct: 0,
            incorrect: 2,
            d_correct: d[0],
            d_incorrect: d[2],
            dfdg: 0.25,
        };
        let c = ctx(&x, &protos, 2, &[0.5, 0.5], &d, pair, &judge);
        assert!(rule2.update(&c, &mut l2));
        assert!(l2.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn shape_mismatch_and_checks() {
        let mut rule = Fc2::supervised(vec![0, 1, 0]);
        let judge = Labels::new(vec![0, 1], 0);
        let ev = LvqEvent::Winner {
            winner: 0,
            correct: true,
        };
        let c = ctx(&[0.0], &[0.0, 1.0], 1, &[1.0], &[0.0, 1.0], ev, &judge);
        let mut lambda = vec![1.0];
        assert!(!rule.update(&c, &mut lambda));
        assert!(rule.check().is_ok());
        assert!(Fc2::supervised(vec![1, 1]).check().is_err());
        // a self-supervised rule built for another shape adapts
        let mut ss = Fc2::self_supervised(5, 5);
        assert!(!ss.update(&c, &mut lambda));
        assert_eq!(ss.counts(0).unwrap(), &[1]);
    }
}
