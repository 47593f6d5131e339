//! Supervised relevance neural gas, SRNG (Hammer, Strickert & Villmann,
//! 2005), the relevance-learning baseline of the thesis's Secs. 7.2.3.2 and
//! 7.3.3.2, as a complete online learner over flat matrices.
//!
//! **Source.** B. Hammer, M. Strickert and T. Villmann, "Supervised neural
//! gas with general similarity measure", *Neural Processing Letters*
//! 21:21–44, 2005; building on GRLVQ (B. Hammer and T. Villmann,
//! "Generalized relevance learning vector quantization", *Neural Networks*
//! 15:1059–1068, 2002) and neural gas (T. Martinetz, S. Berkovich and
//! K. Schulten, IEEE Trans. Neural Networks 4:558–569, 1993). The thesis
//! cites the first as ref. 70 and does not restate the algorithm.
//!
//! **Algorithm.** With the weighted squared Euclidean distance
//! `d_i = Σ_l λ_l (x_l − w^i_l)²`, SRNG minimises by stochastic gradient
//! descent
//!
//! ```text
//! E = Σ_x Σ_{w^j ∈ W_y} h_γ(r_j) / C(γ, K_y) · sgd(μ_j(x)),    μ_j = (d_j − d_−)/(d_j + d_−),
//! ```
//!
//! where `W_y` are the `K_y` prototypes of the sample's class, `r_j ∈ {0,
//! …, K_y − 1}` is the rank of `w^j` among them by distance, `h_γ(r) =
//! exp(−r/γ)`, `C(γ, K) = Σ_{r<K} h_γ(r)`, `d_−` the distance of the
//! closest prototype `w^−` of another class, and `sgd(z) = 1/(1 + e^{−ξz})`.
//! With `g_j = sgd'(μ_j) h_γ(r_j)/C`, `ξ⁺_j = 2 d_−/(d_j + d_−)²` and
//! `ξ⁻_j = 2 d_j/(d_j + d_−)²`, one sample moves
//!
//! ```text
//! Δw^j_l = α⁺ g_j ξ⁺_j · 2 λ_l (x_l − w^j_l)                      for every w^j ∈ W_y,
//! Δw^−_l = −α⁻ Σ_j g_j ξ⁻_j · 2 λ_l (x_l − w^−_l),
//! Δλ_l   = −β Σ_j g_j (ξ⁺_j (x_l − w^j_l)² − ξ⁻_j (x_l − w^−_l)²),
//! ```
//!
//! all from the prototypes and `λ` before the step; then `λ` is clamped at
//! 0 and normalised to sum 1. The neighbourhood range `γ` decays
//! exponentially from `γ_start` to `γ_end` over `anneal_steps` samples (the
//! neural-gas schedule, `γ(t) = γ_s (γ_e/γ_s)^{t/T}`) and stays at `γ_end`
//! afterwards; as `γ → 0` SRNG becomes GRLVQ.
//!
//! Missing (NaN) sample entries are skipped in distances and updates.

use std::fmt;

use serde::{Deserialize, Serialize};

/// SRNG's parameters. See [`SrngParams::default`] for the defaults and
/// their source.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SrngParams {
    /// `α⁺ = ε⁺`, the learning rate of the prototypes of the sample's class.
    pub alpha_plus: f64,
    /// `α⁻ = ε⁻`, the learning rate of the closest wrong prototype.
    pub alpha_minus: f64,
    /// `β = ε_λ`, the learning rate of the relevances (≪ `α⁺`).
    pub beta: f64,
    /// The initial neighbourhood range `γ`.
    pub gamma_start: f64,
    /// The final neighbourhood range.
    pub gamma_end: f64,
    /// Samples over which `γ` decays from `gamma_start` to `gamma_end`
    /// (0: `gamma_end` from the start).
    pub anneal_steps: u64,
    /// Steepness `ξ` of the sigmoid `sgd`.
    pub steepness: f64,
}

impl Default for SrngParams {
    /// `α⁺ = 0.1`, `α⁻ = 0.05`, `β = 0.01`, `γ` from 2 to 0.01 over 1000
    /// samples, `ξ = 1`.
    ///
    /// Sources: the paper gives no universal values (its experiments set
    /// rates per dataset, with `ε⁻` below `ε⁺` and `ε_λ` much smaller); the
    /// rates here follow the thesis's own supervised settings (`α = 0.1`,
    /// `β = 0.01`, Sec. 7.1.3 and 7.3.3.2) with `α⁻ = α⁺/2`. The `γ`
    /// schedule is the neural-gas one of Martinetz et al. (1993): start at
    /// half the number of prototypes per class (2 for the thesis's 3–5 per
    /// class; use [`SrngParams::annealed`] to derive it) and decay
    /// exponentially to 0.01. `ξ = 1` is the logistic function of the paper
    /// and of the thesis's GLVQ.
    fn default() -> Self {
        SrngParams {
            alpha_plus: 0.1,
            alpha_minus: 0.05,
            beta: 0.01,
            gamma_start: 2.0,
            gamma_end: 0.01,
            anneal_steps: 1000,
            steepness: 1.0,
        }
    }
}

impl SrngParams {
    /// The defaults with the neural-gas schedule for `per_class`
    /// prototypes per class (`γ_start = max(per_class/2, γ_end)`) over a
    /// training run of `steps` samples.
    pub fn annealed(per_class: usize, steps: u64) -> Self {
        let d = SrngParams::default();
        SrngParams {
            gamma_start: (per_class as f64 / 2.0).max(d.gamma_end),
            anneal_steps: steps,
            ..d
        }
    }

    /// Validates the parameters, naming the offending one.
    pub fn check(&self) -> Result<(), SrngError> {
        let bad = |name: &'static str, value: f64, allowed: &'static str| {
            Err(SrngError::InvalidParameter { name, value, allowed })
        };
        for (name, v) in [("alpha_plus", self.alpha_plus), ("alpha_minus", self.alpha_minus)] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return bad(name, v, "a finite number in (0, 1]");
            }
        }
        if !(self.beta.is_finite() && (0.0..=1.0).contains(&self.beta)) {
            return bad(
                "beta",
                self.beta,
                "a finite number in [0, 1] (0: no relevance learning)",
            );
        }
        if !(self.gamma_end.is_finite() && self.gamma_end > 0.0) {
            return bad("gamma_end", self.gamma_end, "a finite number > 0");
        }
        if !(self.gamma_start.is_finite() && self.gamma_start >= self.gamma_end) {
            return bad("gamma_start", self.gamma_start, "a finite number ≥ gamma_end");
        }
        if !(self.steepness.is_finite() && self.steepness > 0.0) {
            return bad("steepness", self.steepness, "a finite number > 0");
        }
        Ok(())
    }

    /// `γ` after `t` samples.
    pub fn gamma_at(&self, t: u64) -> f64 {
        if self.anneal_steps == 0 || t >= self.anneal_steps {
            return self.gamma_end;
        }
        let frac = t as f64 / self.anneal_steps as f64;
        self.gamma_start * (self.gamma_end / self.gamma_start).powf(frac)
    }
}

/// What can go wrong building or using an [`Srng`].
#[derive(Debug, Clone, PartialEq)]
pub enum SrngError {
    /// A parameter outside its range.
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// A slice of the wrong length.
    DimensionMismatch {
        /// What was given.
        what: &'static str,
        /// The expected length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A prototype entry that is not finite.
    NonFinite {
        /// The prototype.
        prototype: usize,
    },
    /// Fewer than two classes among the prototype labels.
    TooFewClasses(usize),
    /// A training label no prototype has.
    UnknownClass(usize),
    /// A sample with every entry missing.
    AllMissing,
}

impl fmt::Display for SrngError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SrngError::InvalidParameter { name, value, allowed } => {
                write!(f, "SRNG parameter `{name}` is {value}; it must be {allowed}")
            }
            SrngError::DimensionMismatch { what, expected, got } => {
                write!(f, "{what} has length {got}, expected {expected}")
            }
            SrngError::NonFinite { prototype } => write!(f, "prototype {prototype} has a non-finite entry"),
            SrngError::TooFewClasses(n) => {
                write!(f, "SRNG needs prototypes of at least 2 classes, the labels name {n}")
            }
            SrngError::UnknownClass(y) => write!(f, "class {y} has no prototype"),
            SrngError::AllMissing => write!(f, "every entry of the sample is missing (NaN)"),
        }
    }
}

impl std::error::Error for SrngError {}

/// An SRNG classifier: `M` labelled prototypes of `dim` features with
/// adaptive relevances, trained online one labelled sample at a time.
///
/// ```
/// use afford_relevance::srng::{Srng, SrngParams};
/// // dim 0 carries the class, dim 1 is noise
/// let mut s = Srng::new(vec![0.4, 0.5, 0.45, 0.5, 0.6, 0.5, 0.55, 0.5], 2, vec![0, 0, 1, 1], SrngParams::default()).unwrap();
/// for k in 0..400 {
///     let noise = (k * 37 % 100) as f64 / 100.0;
///     s.partial_fit(&[0.2, noise], 0).unwrap();
///     s.partial_fit(&[0.8, 1.0 - noise], 1).unwrap();
/// }
/// assert_eq!(s.predict(&[0.1, 0.9]).unwrap(), 0);
/// assert_eq!(s.predict(&[0.9, 0.1]).unwrap(), 1);
/// assert!(s.relevances()[0] > s.relevances()[1]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Srng {
    prototypes: Vec<f64>,
    dim: usize,
    labels: Vec<usize>,
    relevances: Vec<f64>,
    params: SrngParams,
    step: u64,
    #[serde(skip)]
    scratch: Scratch,
}

/// Reusable buffers; not part of the state (never serialised, and equal
/// whatever they hold).
#[derive(Debug, Clone, Default)]
struct Scratch {
    dist: Vec<f64>,
    own: Vec<usize>,
    dw: Vec<f64>,
    dlambda: Vec<f64>,
}

impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Srng {
    /// An SRNG learner with the row-major `M × dim` `prototypes`, their
    /// labels and uniform relevances.
    pub fn new(prototypes: Vec<f64>, dim: usize, labels: Vec<usize>, params: SrngParams) -> Result<Self, SrngError> {
        params.check()?;
        if dim == 0 {
            return Err(SrngError::InvalidParameter {
                name: "dim",
                value: 0.0,
                allowed: "at least 1",
            });
        }
        if prototypes.len() != labels.len() * dim {
            return Err(SrngError::DimensionMismatch {
                what: "prototype matrix",
                expected: labels.len() * dim,
                got: prototypes.len(),
            });
        }
        if let Some(i) = prototypes.iter().position(|v| !v.is_finite()) {
            return Err(SrngError::NonFinite { prototype: i / dim });
        }
        let classes: std::collections::BTreeSet<usize> = labels.iter().copied().collect();
        if classes.len() < 2 {
            return Err(SrngError::TooFewClasses(classes.len()));
        }
        Ok(Srng {
            prototypes,
            dim,
            labels,
            relevances: vec![1.0 / dim as f64; dim],
            params,
            step: 0,
            scratch: Scratch::default(),
        })
    }

    /// The prototypes, row-major `M × dim`.
    pub fn prototypes(&self) -> &[f64] {
        &self.prototypes
    }

    /// The number of features.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The prototype labels.
    pub fn labels(&self) -> &[usize] {
        &self.labels
    }

    /// The relevances `λ` (non-negative, summing to 1).
    pub fn relevances(&self) -> &[f64] {
        &self.relevances
    }

    /// Replaces the relevances (normalised; negative or non-finite entries
    /// become 0; all-zero input is refused).
    pub fn set_relevances(&mut self, lambda: &[f64]) -> Result<(), SrngError> {
        if lambda.len() != self.dim {
            return Err(SrngError::DimensionMismatch {
                what: "relevances",
                expected: self.dim,
                got: lambda.len(),
            });
        }
        let clean: Vec<f64> = lambda
            .iter()
            .map(|&v| if v.is_finite() && v > 0.0 { v } else { 0.0 })
            .collect();
        let sum: f64 = clean.iter().sum();
        if sum <= 0.0 {
            return Err(SrngError::InvalidParameter {
                name: "relevances",
                value: sum,
                allowed: "weights with a positive sum",
            });
        }
        self.relevances = clean.into_iter().map(|v| v / sum).collect();
        Ok(())
    }

    /// The parameters.
    pub fn params(&self) -> &SrngParams {
        &self.params
    }

    /// Samples seen so far.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// The current neighbourhood range `γ`.
    pub fn gamma(&self) -> f64 {
        self.params.gamma_at(self.step)
    }

    fn check_sample(&self, x: &[f64]) -> Result<(), SrngError> {
        // (a deserialised learner may be inconsistent)
        if self.prototypes.len() != self.labels.len() * self.dim || self.relevances.len() != self.dim {
            return Err(SrngError::DimensionMismatch {
                what: "prototype matrix",
                expected: self.labels.len() * self.dim,
                got: self.prototypes.len(),
            });
        }
        if x.len() != self.dim {
            return Err(SrngError::DimensionMismatch {
                what: "sample",
                expected: self.dim,
                got: x.len(),
            });
        }
        if x.iter().all(|v| v.is_nan()) {
            return Err(SrngError::AllMissing);
        }
        Ok(())
    }

    fn distance(&self, x: &[f64], i: usize) -> f64 {
        let w = &self.prototypes[i * self.dim..(i + 1) * self.dim];
        let mut d = 0.0;
        for ((&a, &b), &l) in x.iter().zip(w).zip(&self.relevances) {
            let t = l * (a - b) * (a - b);
            if !t.is_nan() {
                d += t;
            }
        }
        d
    }

    /// The label of the nearest prototype (first on ties).
    pub fn predict(&self, x: &[f64]) -> Result<usize, SrngError> {
        self.check_sample(x)?;
        let mut best = (0, f64::INFINITY);
        for i in 0..self.labels.len() {
            let d = self.distance(x, i);
            if d < best.1 {
                best = (i, d);
            }
        }
        Ok(self.labels[best.0])
    }

    /// One online SRNG step with the labelled sample `(x, y)`.
    pub fn partial_fit(&mut self, x: &[f64], y: usize) -> Result<(), SrngError> {
        self.check_sample(x)?;
        if !self.labels.contains(&y) {
            return Err(SrngError::UnknownClass(y));
        }
        let (m, dim) = (self.labels.len(), self.dim);
        let gamma = self.gamma();
        let mut s = std::mem::take(&mut self.scratch);
        s.dist.clear();
        s.dist.extend((0..m).map(|i| self.distance(x, i)));
        s.own.clear();
        s.own.extend((0..m).filter(|&i| self.labels[i] == y));
        // ranks within the class: a stable sort keeps index order on ties
        s.own.sort_by(|&a, &b| s.dist[a].total_cmp(&s.dist[b]));
        let Some(wrong) = (0..m)
            .filter(|&i| self.labels[i] != y)
            .min_by(|&a, &b| s.dist[a].total_cmp(&s.dist[b]))
        else {
            // only possible for a deserialised learner with one class
            self.scratch = s;
            return Err(SrngError::TooFewClasses(1));
        };
        let dk = s.dist[wrong];
        let norm: f64 = (0..s.own.len()).map(|r| (-(r as f64) / gamma).exp()).sum();
        s.dw.clear();
        s.dw.resize(m * dim, 0.0);
        s.dlambda.clear();
        s.dlambda.resize(dim, 0.0);
        let p = self.params;
        let wk = &self.prototypes[wrong * dim..(wrong + 1) * dim];
        for (r, &j) in s.own.iter().enumerate() {
            let dj = s.dist[j];
            let sum = dj + dk;
            if sum.is_nan() || sum <= 0.0 {
                continue;
            }
            let mu = (dj - dk) / sum;
            let f = 1.0 / (1.0 + (-p.steepness * mu).exp());
            let g = p.steepness * f * (1.0 - f) * (-(r as f64) / gamma).exp() / norm;
            if g.is_nan() || g <= 1e-300 {
                continue; // beyond the neighbourhood's reach
            }
            let (xi_plus, xi_minus) = (2.0 * dk / (sum * sum), 2.0 * dj / (sum * sum));
            let wj = &self.prototypes[j * dim..(j + 1) * dim];
            for l in 0..dim {
                let (a, b) = (x[l] - wj[l], x[l] - wk[l]);
                if a.is_nan() {
                    continue;
                }
                let lam = self.relevances[l];
                s.dw[j * dim + l] += p.alpha_plus * g * xi_plus * 2.0 * lam * a;
                s.dw[wrong * dim + l] -= p.alpha_minus * g * xi_minus * 2.0 * lam * b;
                s.dlambda[l] -= p.beta * g * (xi_plus * a * a - xi_minus * b * b);
            }
        }
        for (w, d) in self.prototypes.iter_mut().zip(&s.dw) {
            if d.is_finite() {
                *w += d;
            }
        }
        if p.beta > 0.0 {
            let new: Vec<f64> = self
                .relevances
                .iter()
                .zip(&s.dlambda)
                .map(|(&l, &d)| {
                    let v = l + d;
                    if v.is_finite() && v > 0.0 {
                        v
                    } else {
                        0.0
                    }
                })
                .collect();
            let sum: f64 = new.iter().sum();
            if sum > 0.0 {
                self.relevances = new.into_iter().map(|v| v / sum).collect();
            }
        }
        self.scratch = s;
        self.step += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Rng;

    fn sgd_prime(mu: f64) -> f64 {
        let f = 1.0 / (1.0 + (-mu).exp());
        f * (1.0 - f)
    }

    #[test]
    fn one_step_by_hand() {
        // 1-D... in 2-D with λ = (½, ½): w⁰ = (0, 0) class 0, w¹ = (2, 0)
        // class 1; x = (1, 1), y = 0. d₀ = ½(1 + 1) = 1, d₋ = ½(1 + 1) = 1:
        // μ = 0, sgd' = ¼, K = 1 so h/C = 1; ξ⁺ = ξ⁻ = 2/4 = ½.
        // Δw⁰ = α⁺·¼·½·2·½·(1, 1) = α⁺/8 (1, 1)
        // Δw¹ = −α⁻·¼·½·2·½·(−1, 1) = α⁻/8 (1, −1)
        // Δλ = −β·¼·(½(1, 1) − ½(1, 1)) = 0.
        let params = SrngParams {
            alpha_plus: 0.4,
            alpha_minus: 0.2,
            beta: 0.1,
            ..SrngParams::default()
        };
        let mut s = Srng::new(vec![0.0, 0.0, 2.0, 0.0], 2, vec![0, 1], params).unwrap();
        s.partial_fit(&[1.0, 1.0], 0).unwrap();
        let w = s.prototypes();
        assert!((w[0] - 0.05).abs() < 1e-15 && (w[1] - 0.05).abs() < 1e-15, "{w:?}");
        assert!((w[2] - 2.025).abs() < 1e-15 && (w[3] + 0.025).abs() < 1e-15, "{w:?}");
        assert_eq!(s.relevances(), &[0.5, 0.5]);
        assert_eq!(s.step(), 1);
    }

    #[test]
    fn relevance_step_and_rank_neighbourhood_by_hand() {
        // 1 feature + 1 noise; class 0 has two prototypes (ranks 0 and 1).
        // λ = (½, ½); w⁰ = (0, 0), w¹ = (0, 3) (class 0), w² = (2, 0) (class 1);
        // x = (0, 1), y = 0: d₀ = ½, d₁ = 2, d₋ = ½·4 + ½·1 = 2.5.
        let params = SrngParams {
            alpha_plus: 0.1,
            alpha_minus: 0.05,
            beta: 0.1,
            gamma_start: 1.0,
            gamma_end: 1.0,
            anneal_steps: 0,
            steepness: 1.0,
        };
        let mut s = Srng::new(vec![0.0, 0.0, 0.0, 3.0, 2.0, 0.0], 2, vec![0, 0, 1], params).unwrap();
        s.partial_fit(&[0.0, 1.0], 0).unwrap();
        let norm = 1.0 + (-1.0f64).exp();
        let mut dl = [0.0; 2];
        let mut dw0 = [0.0; 2];
        let mut dw1 = [0.0; 2];
        let mut dw2 = [0.0; 2];
        let x = [0.0, 1.0];
        let w = [[0.0, 0.0], [0.0, 3.0], [2.0, 0.0]];
        for (rank, j, dj) in [(0.0f64, 0usize, 0.5), (1.0, 1usize, 2.0)] {
            let dk = 2.5;
            let sum: f64 = dj + dk;
            let g = sgd_prime((dj - dk) / sum) * (-rank).exp() / norm;
            let (xp, xm) = (2.0 * dk / (sum * sum), 2.0 * dj / (sum * sum));
            for l in 0..2 {
                let (a, b) = (x[l] - w[j][l], x[l] - w[2][l]);
                let dwj = 0.1 * g * xp * 2.0 * 0.5 * a;
                if j == 0 {
                    dw0[l] += dwj;
                } else {
                    dw1[l] += dwj;
                }
                dw2[l] -= 0.05 * g * xm * 2.0 * 0.5 * b;
                dl[l] -= 0.1 * g * (xp * a * a - xm * b * b);
            }
        }
        let p = s.prototypes();
        for l in 0..2 {
            assert!((p[l] - (w[0][l] + dw0[l])).abs() < 1e-15);
            assert!((p[2 + l] - (w[1][l] + dw1[l])).abs() < 1e-15);
            assert!((p[4 + l] - (w[2][l] + dw2[l])).abs() < 1e-15);
        }
        let raw = [0.5 + dl[0], 0.5 + dl[1]];
        let sum = raw[0] + raw[1];
        assert!((s.relevances()[0] - raw[0] / sum).abs() < 1e-15);
        // the informative feature gains weight
        assert!(s.relevances()[0] > 0.5);
    }

    #[test]
    fn gamma_decays_exponentially_then_stays() {
        let p = SrngParams {
            gamma_start: 4.0,
            gamma_end: 0.04,
            anneal_steps: 100,
            ..SrngParams::default()
        };
        assert_eq!(p.gamma_at(0), 4.0);
        assert!((p.gamma_at(50) - 0.4).abs() < 1e-12);
        assert_eq!(p.gamma_at(100), 0.04);
        assert_eq!(p.gamma_at(10_000), 0.04);
        assert_eq!(SrngParams::annealed(5, 7).gamma_start, 2.5);
    }

    #[test]
    fn learns_relevant_dimensions_on_noisy_data() {
        // dims 0–1 carry the class (two Gaussian blobs), dims 2–7 are noise
        let dim = 8;
        let mut rng = Rng(11);
        let sample = |c: usize, rng: &mut Rng| -> Vec<f64> {
            (0..dim)
                .map(|l| {
                    if l < 2 {
                        0.3 + 0.4 * c as f64 + 0.08 * rng.normal()
                    } else {
                        rng.uniform()
                    }
                })
                .collect()
        };
        let mut protos = Vec::new();
        let labels = vec![0, 1, 0, 1, 0, 1];
        for &c in &labels {
            protos.extend(sample(c, &mut rng));
        }
        let params = SrngParams::annealed(3, 3000);
        let mut s = Srng::new(protos, dim, labels, params).unwrap();
        for k in 0..3000 {
            let c = k % 2;
            let x = sample(c, &mut rng);
            s.partial_fit(&x, c).unwrap();
        }
        let l = s.relevances();
        assert!(l.iter().all(|v| v.is_finite() && *v >= 0.0));
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(l[0] + l[1] > 0.5, "{l:?}");
        let correct = (0..200)
            .filter(|&k| {
                let c = k % 2;
                s.predict(&sample(c, &mut rng)).unwrap() == c
            })
            .count();
        assert!(correct >= 190, "{correct}/200");
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let ok = SrngParams::default();
        assert!(matches!(
            Srng::new(vec![0.0; 3], 2, vec![0, 1], ok),
            Err(SrngError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            Srng::new(vec![0.0; 4], 2, vec![0, 0], ok),
            Err(SrngError::TooFewClasses(1))
        ));
        assert!(matches!(
            Srng::new(vec![0.0, f64::NAN, 0.0, 0.0], 2, vec![0, 1], ok),
            Err(SrngError::NonFinite { prototype: 0 })
        ));
        assert!(Srng::new(vec![], 0, vec![], ok).is_err());
        for bad in [
            SrngParams { alpha_plus: 0.0, ..ok },
            SrngParams {
                alpha_minus: f64::NAN,
                ..ok
            },
            SrngParams { beta: -1.0, ..ok },
            SrngParams { gamma_end: 0.0, ..ok },
            SrngParams {
                gamma_start: 0.001,
                ..ok
            },
            SrngParams { steepness: 0.0, ..ok },
        ] {
            let e = Srng::new(vec![0.0, 1.0], 1, vec![0, 1], bad).unwrap_err();
            assert!(matches!(e, SrngError::InvalidParameter { .. }), "{e}");
            assert!(e.to_string().contains("must be"), "{e}");
        }
        let mut s = Srng::new(vec![0.0, 1.0], 1, vec![0, 1], ok).unwrap();
        assert!(matches!(
            s.partial_fit(&[0.0, 1.0], 0),
            Err(SrngError::DimensionMismatch { .. })
        ));
        assert_eq!(s.partial_fit(&[0.5], 7), Err(SrngError::UnknownClass(7)));
        assert_eq!(s.predict(&[f64::NAN]), Err(SrngError::AllMissing));
        assert!(s.set_relevances(&[0.0]).is_err());
        // a sample on top of every prototype (d = 0) is no gradient, not NaN
        let mut z = Srng::new(vec![0.0, 0.0], 1, vec![0, 1], ok).unwrap();
        z.partial_fit(&[0.0], 0).unwrap();
        assert_eq!(z.prototypes(), &[0.0, 0.0]);
        assert_eq!(z.relevances(), &[1.0]);
    }

    #[test]
    fn missing_entries_are_skipped() {
        let mut s = Srng::new(vec![0.0, 0.0, 1.0, 1.0], 2, vec![0, 1], SrngParams::default()).unwrap();
        s.partial_fit(&[0.2, f64::NAN], 0).unwrap();
        assert_eq!(s.prototypes()[1], 0.0);
        assert_eq!(s.prototypes()[3], 1.0);
        assert!(s.relevances().iter().all(|v| v.is_finite()));
        assert_eq!(s.predict(&[f64::NAN, 0.9]).unwrap(), 1);
    }
}
