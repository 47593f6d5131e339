//! The pieces of self-supervised LVQ (Sec. 4.3.2): running statistics of the
//! Hellinger distance that set the thresholds `ε` and `δ`, and the
//! uncertainty-aware GLVQ cost of Appendix A.

use serde::{Deserialize, Serialize};

/// Running mean and standard deviation (Knuth/Welford, as Eqs. 5.16–5.17)
/// of the normalised Hellinger distance `d` between the input BMU's
/// Hebbian projection and the output activation distribution. Counted from
/// the first self-supervised step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RunningStats {
    count: u64,
    mean: f64,
    m2: f64,
}

/// The window `[m − s, m + s]` of Eq. 4.48 with `ε = m`, `δ = s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// `m − s`: a prototype with `d` below it counts as correct.
    pub lower: f64,
    /// `m + s`: a prototype with `d` above it counts as incorrect.
    pub upper: f64,
}

impl RunningStats {
    /// Adds one observation (Eqs. 5.16–5.17).
    pub fn push(&mut self, d: f64) {
        self.count += 1;
        let delta = d - self.mean;
        self.mean += delta / self.count as f64;
        self.m2 += delta * (d - self.mean);
    }

    /// Observations so far.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Running mean `m`.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// Running sample standard deviation `s` (0 before two observations).
    pub fn std_dev(&self) -> f64 {
        if self.count < 2 {
            0.0
        } else {
            (self.m2 / (self.count - 1) as f64).sqrt()
        }
    }

    /// The thresholds, once at least two distances have been seen (before
    /// that `s` is undefined and no self-supervised update is made).
    pub fn thresholds(&self) -> Option<Thresholds> {
        (self.count >= 2).then(|| {
            let (m, s) = (self.mean, self.std_dev());
            Thresholds {
                lower: m - s,
                upper: m + s,
            }
        })
    }
}

/// Appendix A: the GLVQ cost with uncertain prototype classes.
pub mod ss_glvq_factors {
    /// Appendix A's `g(x) = (2d_j − 2d_k − (1 − φ(w^j) − φ(w^k))|d_j − d_k|) / (2(d_j + d_k))`.
    #[inline]
    pub fn g(dj: f64, dk: f64, phi_j: f64, phi_k: f64) -> f64 {
        (2.0 * dj - 2.0 * dk - (1.0 - phi_j - phi_k) * (dj - dk).abs()) / (2.0 * (dj + dk))
    }

    /// The distance factors of Eqs. 4.51–4.52 as printed:
    /// `d_k (φ_j + φ_k + 1) / (d_j + d_k)²` for `w^j` and
    /// `d_j (φ_j + φ_k + 1) / (d_j + d_k)²` for `w^k`. They are `∂g/∂d_j` and
    /// `−∂g/∂d_k` of [`g`] only where `d_j ≥ d_k` ([`super::SsGlvqFactor::AsPrinted`]).
    #[inline]
    pub fn rates(dj: f64, dk: f64, phi_j: f64, phi_k: f64) -> (f64, f64) {
        let c = (phi_j + phi_k + 1.0) / ((dj + dk) * (dj + dk));
        (dk * c, dj * c)
    }

    /// `∂g/∂d_j` and `−∂g/∂d_k` of Appendix A's [`g`], in both of its cases.
    /// With `c = 1 − φ_j − φ_k` and `D = d_j − d_k`, `g = (2D − c|D|)/(2(d_j + d_k))`:
    ///
    /// - `d_j ≥ d_k` (`|D| = D`): `g = (1 + φ_j + φ_k) D / (2(d_j + d_k))`, so
    ///   the factor is `(1 + φ_j + φ_k)`, as Eqs. 4.51–4.52 print it;
    /// - `d_j < d_k` (`|D| = −D`): `g = (3 − φ_j − φ_k) D / (2(d_j + d_k))`, so
    ///   the factor is `(3 − φ_j − φ_k)`;
    ///
    /// each times `d_k / (d_j + d_k)²` for `w^j` and `d_j / (d_j + d_k)²` for
    /// `w^k`, because `∂(D/(d_j + d_k))/∂d_j = 2d_k/(d_j + d_k)²` (the 2
    /// cancels the ½). At `d_j = d_k`, where `g` has a kink, the first case
    /// is used ([`super::SsGlvqFactor::Gradient`]).
    #[inline]
    pub fn gradient_rates(dj: f64, dk: f64, phi_j: f64, phi_k: f64) -> (f64, f64) {
        let factor = if dj >= dk {
            1.0 + phi_j + phi_k
        } else {
            3.0 - phi_j - phi_k
        };
        let c = factor / ((dj + dk) * (dj + dk));
        (dk * c, dj * c)
    }
}

/// Which distance factors the self-supervised GLVQ step (Eqs. 4.51–4.52)
/// uses.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SsGlvqFactor {
    /// The gradient of Appendix A's cost in both of its cases
    /// ([`ss_glvq_factors::gradient_rates`]): the default, because Appendix
    /// A presents the rules as the stochastic gradient descent of that cost.
    #[default]
    Gradient,
    /// `(1 + φ_j + φ_k)` whatever the case, as printed
    /// ([`ss_glvq_factors::rates`]); the gradient only where `d_j ≥ d_k`.
    AsPrinted,
}

impl SsGlvqFactor {
    /// `(rate for w^j, rate for w^k)` before `α f'`.
    #[inline]
    pub fn rates(self, dj: f64, dk: f64, phi_j: f64, phi_k: f64) -> (f64, f64) {
        match self {
            SsGlvqFactor::Gradient => ss_glvq_factors::gradient_rates(dj, dk, phi_j, phi_k),
            SsGlvqFactor::AsPrinted => ss_glvq_factors::rates(dj, dk, phi_j, phi_k),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Item of Appendix A: the gradient factors are `∂g/∂d_j` and
    /// `−∂g/∂d_k` of `g` in both of its cases, by central differences on
    /// random cases; the printed factor agrees only where `d_j > d_k`.
    #[test]
    fn gradient_rates_are_the_numerical_partials_of_g_in_both_cases() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let h = 1e-7;
        let (mut above, mut below) = (0, 0);
        for _ in 0..200 {
            let (dj, dk): (f64, f64) = (rng.random_range(0.01..2.0), rng.random_range(0.01..2.0));
            if (dj - dk).abs() < 1e-3 {
                continue;
            }
            let (pj, pk) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            let dg_dj = (ss_glvq_factors::g(dj + h, dk, pj, pk) - ss_glvq_factors::g(dj - h, dk, pj, pk)) / (2.0 * h);
            let dg_dk = (ss_glvq_factors::g(dj, dk + h, pj, pk) - ss_glvq_factors::g(dj, dk - h, pj, pk)) / (2.0 * h);
            let (rj, rk) = ss_glvq_factors::gradient_rates(dj, dk, pj, pk);
            for (a, b, what) in [(rj, dg_dj, "w^j"), (rk, -dg_dk, "w^k")] {
                assert!(
                    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()),
                    "{what} at d_j {dj}, d_k {dk}: {a} vs {b}"
                );
            }
            let (pj_rate, _) = ss_glvq_factors::rates(dj, dk, pj, pk);
            if dj > dk {
                above += 1;
                assert!((pj_rate - rj).abs() <= 1e-12 * rj.abs());
            } else {
                below += 1;
                let expected_ratio = (1.0 + pj + pk) / (3.0 - pj - pk);
                assert!((pj_rate / rj - expected_ratio).abs() < 1e-12);
            }
        }
        assert!(above > 50 && below > 50);
    }

    #[test]
    fn running_stats_by_hand() {
        let mut s = RunningStats::default();
        assert!(s.thresholds().is_none());
        for d in [0.2, 0.4, 0.6] {
            s.push(d);
        }
        assert!((s.mean() - 0.4).abs() < 1e-15);
        assert!((s.std_dev() - 0.2).abs() < 1e-15);
        let t = s.thresholds().unwrap();
        assert!((t.lower - 0.2).abs() < 1e-15 && (t.upper - 0.6).abs() < 1e-15);
    }

    #[test]
    fn appendix_a_g_reduces_to_glvq_for_certain_prototypes() {
        // φ_j = 1, φ_k = 1 makes the |·| term vanish... with (1 − φ_j − φ_k) = −1;
        // φ_j + φ_k = 1 gives exactly Eq. 4.42.
        let (dj, dk) = (0.3, 0.7);
        assert!((ss_glvq_factors::g(dj, dk, 0.6, 0.4) - (dj - dk) / (dj + dk)).abs() < 1e-15);
        // by hand: dj = 1, dk = 3, φ_j = 0.5, φ_k = 0.25: (2 − 6 − 0.25·2)/8 = −0.5625
        assert!((ss_glvq_factors::g(1.0, 3.0, 0.5, 0.25) + 0.5625).abs() < 1e-15);
        let (a, b) = ss_glvq_factors::rates(1.0, 3.0, 0.5, 0.25);
        assert!((a - 3.0 * 1.75 / 16.0).abs() < 1e-15);
        assert!((b - 1.75 / 16.0).abs() < 1e-15);
    }
}
