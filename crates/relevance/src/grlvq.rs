//! GRLVQ (Hammer & Villmann, 2002; thesis Sec. 5.1.2, Eqs. 5.2–5.3): the
//! relevance update that follows the gradient of the GLVQ cost.

use serde::{Deserialize, Serialize};

use crate::rlvq::relevance_name;
use crate::seam::{LvqEvent, RelevanceContext, RelevanceRule};

/// GRLVQ's relevance update, Eqs. 5.2–5.3: with `w^J` the nearest correct
/// and `w^K` the nearest incorrect prototype, `d_J`, `d_K` their squared
/// weighted distances and `f' = ∂f/∂g` (Eq. 4.46),
///
/// ```text
/// λ_l := λ_l − β f' ( d_K/(d_J + d_K)² (x_l − w^J_l)² − d_J/(d_J + d_K)² (x_l − w^K_l)² )
/// ```
///
/// for every dimension `l`, followed by clamping at 0 and normalising
/// ([`crate::seam::apply_update`]). The factor 2 of Hammer & Villmann's
/// gradient is absorbed in `β`, as in the thesis. Missing (NaN) sample
/// entries leave their dimension untouched; when `d_J + d_K = 0` there is
/// no gradient and nothing changes. LVQ1-type [`LvqEvent::Winner`] events
/// are ignored (use [`crate::rlvq::Rlvq`] there).
///
/// ```
/// use afford_relevance::grlvq::Grlvq;
/// use afford_relevance::seam::RelevanceRule;
/// assert_eq!(Grlvq { beta: 0.01 }.name("GLVQ"), "GRLVQ");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grlvq {
    /// The learning rate `β ∈ (0, 1)`.
    pub beta: f64,
}

impl Default for Grlvq {
    /// `β = 0.1`, the one-epoch setting of Sec. 7.1.3.
    fn default() -> Self {
        Grlvq { beta: 0.1 }
    }
}

impl RelevanceRule for Grlvq {
    fn name(&self, base: &str) -> String {
        relevance_name(base)
    }

    fn check(&self) -> Result<(), String> {
        crate::rlvq::check_rate("beta", self.beta)
    }

    fn update(&mut self, ctx: &RelevanceContext<'_>, lambda: &mut [f64]) -> bool {
        let LvqEvent::Pair {
            correct: j,
            incorrect: k,
            d_correct: dj,
            d_incorrect: dk,
            dfdg,
        } = ctx.event
        else {
            return false;
        };
        let dim = ctx.dim;
        let (Some(wj), Some(wk)) = (
            crate::util::row(ctx.prototypes, j, dim),
            crate::util::row(ctx.prototypes, k, dim),
        ) else {
            return false;
        };
        let denom = (dj + dk) * (dj + dk);
        if !(denom > 0.0 && denom.is_finite() && dfdg.is_finite()) {
            return false;
        }
        let (cj, ck) = (dk / denom, dj / denom);
        let mut changed = false;
        for (l, lam) in lambda.iter_mut().enumerate().take(dim) {
            let x = ctx.sample.get(l).copied().unwrap_or(f64::NAN);
            let (a, b) = (x - wj[l], x - wk[l]);
            let step = self.beta * dfdg * (cj * a * a - ck * b * b);
            if step.is_finite() {
                *lam -= step;
                changed = true;
            }
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{ctx, Labels};

    /// The raw update (before clamping and normalising) is `−β ∇_λ E` with
    /// `E = f(g)/2`: Eq. 4.42 under the weighted distance gives
    /// `∂g/∂λ_l = 2(d_K (x_l − w^J_l)² − d_J (x_l − w^K_l)²)/(d_J + d_K)²`,
    /// and Eqs. 5.2–5.3 absorb the 2 in `β`. Central differences on random
    /// cases, `f` the sigmoid of steepness 1.
    #[test]
    fn raw_update_is_minus_beta_times_the_numerical_gradient() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let dim = 4;
        let judge = Labels::new(vec![0, 1], 0);
        for case in 0..50 {
            let protos: Vec<f64> = (0..2 * dim).map(|_| rng.random_range(0.0..1.0)).collect();
            let x: Vec<f64> = (0..dim).map(|_| rng.random_range(0.0..1.0)).collect();
            let raw: Vec<f64> = (0..dim).map(|_| rng.random_range(0.1..1.0)).collect();
            let total: f64 = raw.iter().sum();
            let lambda: Vec<f64> = raw.iter().map(|r| r / total).collect();
            let d = |lam: &[f64], w: &[f64]| -> f64 { (0..dim).map(|l| lam[l] * (x[l] - w[l]).powi(2)).sum() };
            let cost = |lam: &[f64]| -> f64 {
                let (dj, dk) = (d(lam, &protos[..dim]), d(lam, &protos[dim..]));
                0.5 / (1.0 + (-(dj - dk) / (dj + dk)).exp())
            };
            let (dj, dk) = (d(&lambda, &protos[..dim]), d(&lambda, &protos[dim..]));
            let f = 1.0 / (1.0 + (-(dj - dk) / (dj + dk)).exp());
            let ev = LvqEvent::Pair {
                correct: 0,
                incorrect: 1,
                d_correct: dj,
                d_incorrect: dk,
                dfdg: f * (1.0 - f),
            };
            let dists = [dj, dk];
            let c = ctx(&x, &protos, dim, &lambda, &dists, ev, &judge);
            let beta = 0.1;
            let mut updated = lambda.clone();
            Grlvq { beta }.update(&c, &mut updated);
            for l in 0..dim {
                let h = 1e-6;
                let (mut a, mut b) = (lambda.clone(), lambda.clone());
                a[l] += h;
                b[l] -= h;
                let numerical = -beta * (cost(&a) - cost(&b)) / (2.0 * h);
                let analytic = updated[l] - lambda[l];
                assert!(
                    (analytic - numerical).abs() <= 1e-6 * analytic.abs().max(numerical.abs()).max(1e-9),
                    "case {case}, λ_{l}: {analytic} vs {numerical}"
                );
            }
        }
    }

    #[test]
    fn hand_computed_pair_update() {
        // x = (0, 0); w^J = (1, 0), w^K = (0, 2); λ = (½, ½):
        // d_J = ½·1 = 0.5, d_K = ½·4 = 2; (d_J + d_K)² = 6.25.
        // f' = 0.2, β = 0.5:
        //   l = 0: 0.5·0.2·(2/6.25·1 − 0.5/6.25·0) = 0.032  → λ_0 = 0.468
        //   l = 1: 0.5·0.2·(0 − 0.5/6.25·4)       = −0.032 → λ_1 = 0.532
        let judge = Labels::new(vec![0, 1], 0);
        let protos = [1.0, 0.0, 0.0, 2.0];
        let ev = LvqEvent::Pair {
            correct: 0,
            incorrect: 1,
            d_correct: 0.5,
            d_incorrect: 2.0,
            dfdg: 0.2,
        };
        let c = ctx(&[0.0, 0.0], &protos, 2, &[0.5, 0.5], &[0.5, 2.0], ev, &judge);
        let mut lambda = vec![0.5, 0.5];
        assert!(Grlvq { beta: 0.5 }.update(&c, &mut lambda));
        assert!((lambda[0] - 0.468).abs() < 1e-15, "{lambda:?}");
        assert!((lambda[1] - 0.532).abs() < 1e-15, "{lambda:?}");
    }

    #[test]
    fn degenerate_pairs_and_winners_change_nothing() {
        let judge = Labels::new(vec![0, 1], 0);
        let protos = [0.0, 0.0];
        let zero = LvqEvent::Pair {
            correct: 0,
            incorrect: 1,
            d_correct: 0.0,
            d_incorrect: 0.0,
            dfdg: 0.25,
        };
        let mut lambda = vec![1.0];
        let c = ctx(&[0.0], &protos, 1, &[1.0], &[0.0, 0.0], zero, &judge);
        assert!(!Grlvq::default().update(&c, &mut lambda));
        let win = LvqEvent::Winner {
            winner: 0,
            correct: true,
        };
        let c = ctx(&[0.0], &protos, 1, &[1.0], &[0.0, 0.0], win, &judge);
        assert!(!Grlvq::default().update(&c, &mut lambda));
        assert_eq!(lambda, vec![1.0]);
    }

    #[test]
    fn missing_entries_are_untouched() {
        let judge = Labels::new(vec![0, 1], 0);
        let protos = [1.0, 0.0, 0.0, 2.0];
        let ev = LvqEvent::Pair {
            correct: 0,
            incorrect: 1,
            d_correct: 0.5,
            d_incorrect: 0.0,
            dfdg: 0.2,
        };
        let c = ctx(&[0.0, f64::NAN], &protos, 2, &[0.5, 0.5], &[0.5, 0.0], ev, &judge);
        let mut lambda = vec![0.5, 0.5];
        assert!(Grlvq { beta: 0.5 }.update(&c, &mut lambda));
        assert_eq!(lambda[1], 0.5);
    }
}
