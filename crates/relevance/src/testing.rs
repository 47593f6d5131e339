//! Helpers for the unit tests of the rules.

use crate::seam::{Judge, LvqEvent, RelevanceContext};

/// An owned label judge.
pub(crate) struct Labels {
    pub labels: Vec<usize>,
    pub class: usize,
}

impl Labels {
    pub fn new(labels: Vec<usize>, class: usize) -> Self {
        Labels { labels, class }
    }
}

impl Judge for Labels {
    fn verdict(&self, i: usize) -> Option<bool> {
        self.labels.get(i).map(|&c| c == self.class)
    }
}

/// A fixed verdict per prototype.
pub(crate) struct Verdicts(pub Vec<Option<bool>>);

impl Judge for Verdicts {
    fn verdict(&self, i: usize) -> Option<bool> {
        self.0.get(i).copied().flatten()
    }
}

pub(crate) fn ctx<'a>(
    sample: &'a [f64],
    prototypes: &'a [f64],
    dim: usize,
    relevances: &'a [f64],
    distances: &'a [f64],
    event: LvqEvent,
    judge: &'a dyn Judge,
) -> RelevanceContext<'a> {
    RelevanceContext {
        step: 0,
        sample,
        prototypes,
        dim,
        relevances,
        distances,
        event,
        judge,
    }
}

/// Squared weighted distances from `x` to every prototype (NaN skipped).
pub(crate) fn sq_distances(x: &[f64], prototypes: &[f64], lambda: &[f64]) -> Vec<f64> {
    let dim = x.len();
    prototypes
        .chunks_exact(dim)
        .map(|w| {
            x.iter()
                .zip(w)
                .zip(lambda)
                .map(|((a, b), l)| l * (a - b) * (a - b))
                .filter(|v| !v.is_nan())
                .sum()
        })
        .collect()
}

/// A small deterministic generator (SplitMix64) for test data.
pub(crate) struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}
