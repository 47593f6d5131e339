//! The seam through which feature-relevance rules (Chapter 5) adapt the
//! metric's `λ` (Eq. 4.3) during LVQ-style training.
//!
//! A learner calls its [`RelevanceRule`] once per LVQ1- or GLVQ-type update,
//! before the prototypes move, with a [`RelevanceContext`] describing the
//! sample, the codebook, the distances and which prototypes were judged
//! correct or incorrect. The rule writes new weights into the buffer it is
//! given; the learner clamps them at 0 and renormalises them to sum 1. The
//! learners' own update code never changes when a rule is added: RLVQ,
//! GRLVQ, FC1 and FC2 are implementations of this trait.
//!
//! At classification time `λ` can simply be replaced (in `afford-learner`,
//! `CrossViewClassifier::set_input_relevances`).

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The prototypes an LVQ-style update is about to move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LvqEvent {
    /// LVQ1-type update of the nearest prototype: attracted when `correct`,
    /// repelled otherwise (Eqs. 4.41, 4.47–4.48).
    Winner {
        /// Index of the best-matching unit.
        winner: usize,
        /// Whether it was judged to classify the sample correctly.
        correct: bool,
    },
    /// GLVQ-type update of the nearest correct prototype `w^J` and the
    /// nearest incorrect prototype `w^K` (Eqs. 4.44–4.45, 4.49–4.52).
    Pair {
        /// `J`.
        correct: usize,
        /// `K`.
        incorrect: usize,
        /// `d_J = d²(x, w^J)`.
        d_correct: f64,
        /// `d_K = d²(x, w^K)`.
        d_incorrect: f64,
        /// `∂f/∂g` of Eq. 4.46 / 4.53 at this sample.
        dfdg: f64,
    },
}

/// Whether a prototype is a correct classifier of the current sample:
/// label equality for supervised learners, the `φ` thresholds for the
/// self-supervised learner (Sec. 5.3.1). `None` means "undecided" (inside
/// the uncertainty window, or a prototype without a Hebbian projection).
pub trait Judge {
    /// Verdict for prototype `i`.
    fn verdict(&self, i: usize) -> Option<bool>;
}

/// The supervised [`Judge`]: prototype `i` is correct when its fixed label
/// equals the sample's class (a prototype without a label is undecided).
#[derive(Debug, Clone, Copy)]
pub struct LabelJudge<'a> {
    /// Prototype labels `c^i`.
    pub labels: &'a [usize],
    /// The sample's class `y`.
    pub class: usize,
}

impl Judge for LabelJudge<'_> {
    fn verdict(&self, i: usize) -> Option<bool> {
        self.labels.get(i).map(|&c| c == self.class)
    }
}

/// Everything a relevance rule may look at for one update.
pub struct RelevanceContext<'a> {
    /// Number of samples the learner had seen before this one.
    pub step: u64,
    /// The (scaled) training sample; NaN entries are missing.
    pub sample: &'a [f64],
    /// The prototypes before this update moves them, row-major `M × dim`.
    pub prototypes: &'a [f64],
    /// Number of features.
    pub dim: usize,
    /// The current relevance weights `λ` (non-negative, summing to 1).
    pub relevances: &'a [f64],
    /// `d²(x, w^j)` for every prototype, with the current `λ`.
    pub distances: &'a [f64],
    /// What the learner is about to do.
    pub event: LvqEvent,
    /// Correctness of any prototype, computed on demand.
    pub judge: &'a dyn Judge,
}

/// A feature-relevance rule plugged into a learner.
///
/// Implementations must be deterministic (use no randomness that does not
/// come from their own serialised state) so that training stays
/// reproducible, and serialisable so that a saved learner keeps them.
pub trait RelevanceRule: Clone + std::fmt::Debug + Serialize + DeserializeOwned + Send + Sync {
    /// The name of a base algorithm with this rule applied, in the thesis's
    /// terms: `name("LVQ1")` is `"RLVQ1"` for RLVQ, `"FC2LVQ1"` for FC2.
    fn name(&self, base: &str) -> String;

    /// Whether the rule adapts `λ` at all. A learner with an adapting rule
    /// starts its metric at `λ_l = 1/n` and keeps `Σλ = 1` (Sec. 5.1.1); one
    /// without keeps the plain Euclidean metric `λ_l = 1` of Sec. 4.3.1.1.
    fn adapts(&self) -> bool {
        true
    }

    /// Validates the rule's parameters (called when the learner is built);
    /// the error message names the parameter and its allowed range.
    fn check(&self) -> Result<(), String> {
        Ok(())
    }

    /// Adapts the weights: `lambda` holds the current `λ` on entry and the
    /// new (not necessarily normalised) weights on return. Returns `false`
    /// when nothing changed.
    fn update(&mut self, ctx: &RelevanceContext<'_>, lambda: &mut [f64]) -> bool;
}

/// The default rule: `λ` stays as it is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NoRelevance;

impl RelevanceRule for NoRelevance {
    fn name(&self, base: &str) -> String {
        base.to_string()
    }

    fn adapts(&self) -> bool {
        false
    }

    fn update(&mut self, _ctx: &RelevanceContext<'_>, _lambda: &mut [f64]) -> bool {
        false
    }
}

/// Applies a rule's output: negative or non-finite weights become 0, the
/// rest is normalised to sum 1; if nothing positive remains, `λ` is kept.
/// Returns `true` when `buffer` holds new weights to install.
pub fn apply_update<R: RelevanceRule>(rule: &mut R, ctx: &RelevanceContext<'_>, buffer: &mut Vec<f64>) -> bool {
    buffer.clear();
    buffer.extend_from_slice(ctx.relevances);
    if !rule.update(ctx, buffer) {
        return false;
    }
    for v in buffer.iter_mut() {
        if !v.is_finite() || *v < 0.0 {
            *v = 0.0;
        }
    }
    let sum: f64 = buffer.iter().sum();
    if sum > 0.0 {
        buffer.iter_mut().for_each(|v| *v /= sum);
        true
    } else {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Serialize, Deserialize)]
    struct Fixed(Vec<f64>);

    impl RelevanceRule for Fixed {
        fn name(&self, base: &str) -> String {
            format!("F{base}")
        }
        fn update(&mut self, _ctx: &RelevanceContext<'_>, lambda: &mut [f64]) -> bool {
            lambda.copy_from_slice(&self.0);
            true
        }
    }

    struct All;
    impl Judge for All {
        fn verdict(&self, _i: usize) -> Option<bool> {
            Some(true)
        }
    }

    fn run(weights: Vec<f64>) -> (bool, Vec<f64>) {
        let ctx = RelevanceContext {
            step: 0,
            sample: &[0.0, 0.0, 0.0],
            prototypes: &[0.0; 6],
            dim: 3,
            relevances: &[1.0 / 3.0; 3],
            distances: &[0.0, 0.0],
            event: LvqEvent::Winner {
                winner: 0,
                correct: true,
            },
            judge: &All,
        };
        let mut buf = Vec::new();
        let changed = apply_update(&mut Fixed(weights), &ctx, &mut buf);
        (changed, buf)
    }

    #[test]
    fn updates_are_clamped_and_normalised() {
        let (changed, l) = run(vec![2.0, -1.0, f64::NAN]);
        assert!(changed);
        assert_eq!(l, vec![1.0, 0.0, 0.0]);
        let (_, l) = run(vec![1.0, 1.0, 2.0]);
        assert_eq!(l, vec![0.25, 0.25, 0.5]);
    }

    #[test]
    fn an_all_zero_update_keeps_lambda() {
        assert!(!run(vec![0.0, -2.0, 0.0]).0);
    }
}
