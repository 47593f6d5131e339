//! Learning vector quantization with fixed prototype labels: LVQ1
//! (Eq. 4.41) and GLVQ (Eqs. 4.42–4.46), the fully-supervised baselines of
//! Secs. 7.1 and 7.2, with prototype initialisation from class means.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::codebook::{check_sample, Codebook};
use crate::error::{LearnerError, Result};
use crate::lattice::{Lattice, LatticeShape};
use crate::meta::kmeans;
use crate::relevance::{apply_update, Judge, LvqEvent, NoRelevance, RelevanceContext, RelevanceRule};
use crate::schedule::Schedule;

/// The GLVQ sigmoid `f(g) = 1 / (1 + e^{−ξ g})` with a constant steepness
/// `ξ` and its derivative `∂f/∂g = ξ f (1 − f)` ([`GlvqSigmoid::Constant`];
/// Eq. 4.46 for `ξ = 1`).
#[inline]
pub fn sigmoid_derivative(g: f64, steepness: f64) -> f64 {
    let f = 1.0 / (1.0 + (-steepness * g).exp());
    steepness * f * (1.0 - f)
}

/// The steepness of the author's supervised GRLVQ and FC2GLVQ rules
/// ([`GlvqSigmoid::Steep10Unsquared`]).
pub const AUTHOR_SUPERVISED_STEEPNESS: f64 = 10.0;

/// Which sigmoid `f` and which distance factor the GLVQ steps use. Eq. 4.43
/// prints `f_t(g) = 1 / (1 + e^{−g t})`, Eq. 4.46 `∂f/∂g = f_t (1 − f_t)`,
/// and Eqs. 4.44–4.45 the factor `d_k / (d_j + d_k)²`; Sec. 4.3.1.1 says
/// "the t subscripts denote prototype states at different training steps".
///
/// - [`Self::PhaseTime`]: `t` is the number of samples seen in
///   the current training phase, counted from 0 at its start, and
///   `f' = f_t (1 − f_t)` as Eq. 4.46 prints it — Sato and Yamada's
///   time-dependent sigmoid. The thesis's text reads this way, and so does
///   the author's published code for plain GLVQ and the self-supervised
///   GLVQs. As `t` grows, `f'` vanishes except near the class border
///   (`g ≈ 0`), so the prototypes settle.
/// - [`Self::Constant`]: `t` read as a constant steepness `ξ` (1 in the
///   thesis's runs), `f' = ξ f (1 − f)`: the project's reading before the
///   author's code was consulted, and the exact gradient of `f(g)`.
/// - [`Self::Steep10Unsquared`]: what the author's supervised GRLVQ and
///   FC2GLVQ rules run: steepness 10, `f' = 10 f (1 − f)`, and the factor
///   `d_k / (d_j + d_k)` with an unsquared denominator. It is not the
///   gradient of any cost (the mixed partial derivatives of its factors
///   differ); the relevance updates keep Eqs. 5.2–5.3 as printed under it.
/// - [`Self::AuthorsCode`] (the default): each learner as the author's code runs it —
///   [`Self::Steep10Unsquared`] for the supervised GLVQs whose metric adapts
///   (GRLVQ, FC1GLVQ, FC2GLVQ), [`Self::PhaseTime`] for plain GLVQ and the
///   self-supervised GLVQ ([`Self::resolve`]).
///
/// Table 7.2 under each is in `docs/results/table-7.2.md`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GlvqSigmoid {
    /// `f_t(g) = 1/(1 + e^{−g t})`, `t` the samples seen in the phase.
    PhaseTime,
    /// `f(g) = 1/(1 + e^{−ξ g})` with the learner's constant steepness `ξ`.
    Constant,
    /// `f(g) = 1/(1 + e^{−10 g})`, factor `d_k / (d_j + d_k)`.
    #[serde(rename = "steep-10-unsquared")]
    Steep10Unsquared,
    /// [`Self::Steep10Unsquared`] for supervised relevance GLVQs,
    /// [`Self::PhaseTime`] otherwise: the default.
    #[default]
    AuthorsCode,
}

impl GlvqSigmoid {
    /// Every reading, in the order the docs list them.
    pub const ALL: [GlvqSigmoid; 4] = [
        GlvqSigmoid::PhaseTime,
        GlvqSigmoid::Constant,
        GlvqSigmoid::Steep10Unsquared,
        GlvqSigmoid::AuthorsCode,
    ];

    /// The reading a learner runs: [`Self::AuthorsCode`] becomes
    /// [`Self::Steep10Unsquared`] for a supervised learner whose metric
    /// adapts and [`Self::PhaseTime`] for any other; the rest are
    /// themselves.
    ///
    /// ```
    /// use afford_learner::lvq::GlvqSigmoid;
    /// assert_eq!(GlvqSigmoid::AuthorsCode.resolve(true), GlvqSigmoid::Steep10Unsquared);
    /// assert_eq!(GlvqSigmoid::AuthorsCode.resolve(false), GlvqSigmoid::PhaseTime);
    /// assert_eq!(GlvqSigmoid::Constant.resolve(true), GlvqSigmoid::Constant);
    /// ```
    pub fn resolve(self, supervised_relevance: bool) -> GlvqSigmoid {
        match self {
            GlvqSigmoid::AuthorsCode if supervised_relevance => GlvqSigmoid::Steep10Unsquared,
            GlvqSigmoid::AuthorsCode => GlvqSigmoid::PhaseTime,
            g => g,
        }
    }

    /// The name used on the command line and in results.
    pub fn name(self) -> &'static str {
        match self {
            GlvqSigmoid::PhaseTime => "phase-time",
            GlvqSigmoid::Constant => "constant",
            GlvqSigmoid::Steep10Unsquared => "steep-10-unsquared",
            GlvqSigmoid::AuthorsCode => "authors-code",
        }
    }

    /// Parses [`Self::name`].
    ///
    /// ```
    /// use afford_learner::lvq::GlvqSigmoid;
    /// assert_eq!(GlvqSigmoid::parse("constant").unwrap(), GlvqSigmoid::Constant);
    /// assert!(GlvqSigmoid::parse("time").unwrap_err().to_string().contains("glvq_sigmoid"));
    /// ```
    pub fn parse(s: &str) -> Result<GlvqSigmoid> {
        let s_low = s.trim().to_ascii_lowercase();
        GlvqSigmoid::ALL.into_iter().find(|g| g.name() == s_low).ok_or_else(|| {
            LearnerError::invalid(
                "glvq_sigmoid",
                s,
                "`phase-time`, `constant`, `steep-10-unsquared` or `authors-code`",
            )
        })
    }

    /// `∂f/∂g` at `g` for a learner of constant steepness `steepness` that
    /// has seen `t` samples in the current phase (Eqs. 4.43 and 4.46);
    /// [`Self::AuthorsCode`] is taken as its [`Self::resolve`]`(false)`.
    ///
    /// ```
    /// use afford_learner::lvq::GlvqSigmoid;
    /// // At the phase's start the time-dependent sigmoid is flat at ½.
    /// assert_eq!(GlvqSigmoid::PhaseTime.derivative(-0.7, 1.0, 0), 0.25);
    /// assert!(GlvqSigmoid::PhaseTime.derivative(-0.7, 1.0, 1000) < 1e-100);
    /// ```
    #[inline]
    pub fn derivative(self, g: f64, steepness: f64, t: u64) -> f64 {
        match self {
            GlvqSigmoid::PhaseTime | GlvqSigmoid::AuthorsCode => {
                let f = 1.0 / (1.0 + (-g * t as f64).exp());
                f * (1.0 - f)
            }
            GlvqSigmoid::Constant => sigmoid_derivative(g, steepness),
            GlvqSigmoid::Steep10Unsquared => sigmoid_derivative(g, AUTHOR_SUPERVISED_STEEPNESS),
        }
    }

    /// The denominator of the distance factors: `(d_j + d_k)²`, or
    /// `d_j + d_k` for [`Self::Steep10Unsquared`].
    #[inline]
    pub fn denominator(self, dj: f64, dk: f64) -> f64 {
        match self {
            GlvqSigmoid::Steep10Unsquared => dj + dk,
            _ => (dj + dk) * (dj + dk),
        }
    }
}

/// What files saved before [`GlvqSigmoid`] existed were trained with.
pub(crate) fn sigmoid_before_the_option() -> GlvqSigmoid {
    GlvqSigmoid::Constant
}

/// What files saved before [`GlvqGradient`]'s default changed were trained with.
pub(crate) fn gradient_before_the_default() -> GlvqGradient {
    GlvqGradient::AsPrinted
}

/// Eq. 4.42: `g(x) = (d_j − d_k) / (d_j + d_k)`.
#[inline]
pub fn glvq_mu(d_j: f64, d_k: f64) -> f64 {
    (d_j - d_k) / (d_j + d_k)
}

/// How the GLVQ prototype steps use the relevance weights `λ` of an
/// adapting metric (GRLVQ, FC1GLVQ, FC2GLVQ, and the self-supervised GLVQ
/// with GRLVQ or FC2). Under the Euclidean metric (`λ = 1`, plain GLVQ)
/// both are the same update.
///
/// The thesis prints Eqs. 4.44–4.45 (and 4.51–4.52) with `(x − w)` and
/// `d_j`, `d_k` from the weighted metric of Eq. 4.3, and says that in GRLVQ
/// "the prototype updates in Equation (4.44) and Equation (4.45) are thus
/// accompanied by" the weight update of Eqs. 5.2–5.3 (Sec. 5.1.2):
/// [`Self::AsPrinted`]. The GRLVQ paper it takes Eqs. 5.2–5.3
/// from (Hammer & Villmann 2002, its \[69\]) derives both updates from one
/// relevance-weighted cost, whose gradient with respect to a prototype is
/// `Λ (x − w)`, `Λ = diag(λ)`: [`Self::RelevanceWeighted`]. With `Σλ = 1`
/// (Sec. 5.1.1) the distances are about `1/n` of the Euclidean ones and the
/// printed step, which scales as `1/d`, moves prototypes about `n` times
/// further than plain GLVQ does; the weighted step at `λ_l = 1/n` is exactly
/// plain GLVQ's. Table 7.2 under both is in `docs/results/table-7.2.md`.
///
/// [`Self::RelevanceWeighted`] is the default: the author's published code
/// multiplies the prototype step by `λ` in every relevance GLVQ rule
/// (supervised GRLVQ and FC2GLVQ, and the self-supervised ones), and it is
/// the gradient of the relevance-weighted cost by the chain rule that
/// Appendix A applies (`∂d/∂w = −2Λ(x − w)` under Eq. 4.3).
///
/// On data with many features the printed step grows with them (49 times
/// plain GLVQ's for the 49 KUKA object features at `λ_l = 1/n`), so the
/// thesis's rates may overshoot; [`Self::RelevanceWeighted`] keeps plain
/// GLVQ's scale whatever `n`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GlvqGradient {
    /// Eqs. 4.44–4.45 as printed: `w^j += α f' d_k/(d_j + d_k)² (x − w^j)`.
    AsPrinted,
    /// The gradient of the relevance-weighted GLVQ cost (\[69\]):
    /// `w^j += α f' d_k/(d_j + d_k)² Λ (x − w^j)`.
    #[default]
    RelevanceWeighted,
}

impl GlvqGradient {
    /// The name used on the command line and in results: `as-printed` or
    /// `relevance-weighted`.
    pub fn name(self) -> &'static str {
        match self {
            GlvqGradient::AsPrinted => "as-printed",
            GlvqGradient::RelevanceWeighted => "relevance-weighted",
        }
    }

    /// Parses [`Self::name`].
    ///
    /// ```
    /// use afford_learner::lvq::GlvqGradient;
    /// assert_eq!(GlvqGradient::parse("relevance-weighted").unwrap(), GlvqGradient::RelevanceWeighted);
    /// assert!(GlvqGradient::parse("weighted").unwrap_err().to_string().contains("glvq_gradient"));
    /// ```
    pub fn parse(s: &str) -> Result<GlvqGradient> {
        match s.trim().to_ascii_lowercase().as_str() {
            "as-printed" => Ok(GlvqGradient::AsPrinted),
            "relevance-weighted" => Ok(GlvqGradient::RelevanceWeighted),
            _ => Err(LearnerError::invalid(
                "glvq_gradient",
                s,
                "`as-printed` or `relevance-weighted`",
            )),
        }
    }
}

/// Which LVQ update a learner applies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum LvqRule {
    /// Eq. 4.41.
    Lvq1,
    /// Eqs. 4.42–4.46.
    Glvq {
        /// The constant steepness `ξ` of [`GlvqSigmoid::Constant`] (1 in the
        /// thesis's runs); the other readings do not use it.
        steepness: f64,
        /// How the prototype steps use the metric's relevances. Files saved
        /// without it were trained as printed.
        #[serde(default = "gradient_before_the_default")]
        gradient: GlvqGradient,
        /// The sigmoid and distance factor. Files saved without it were
        /// trained with [`GlvqSigmoid::Constant`].
        #[serde(default = "sigmoid_before_the_option")]
        sigmoid: GlvqSigmoid,
    },
}

impl LvqRule {
    /// GLVQ with the project's defaults: the sigmoid each learner has in
    /// the author's code (the time-dependent `f_t` of Eq. 4.43 for plain
    /// GLVQ) and the relevance-weighted step ([`GlvqSigmoid::AuthorsCode`],
    /// [`GlvqGradient`]).
    pub const fn glvq() -> LvqRule {
        LvqRule::Glvq {
            steepness: 1.0,
            gradient: GlvqGradient::RelevanceWeighted,
            sigmoid: GlvqSigmoid::AuthorsCode,
        }
    }
}

impl LvqRule {
    /// The rule's name in the thesis: `LVQ1` or `GLVQ`.
    pub fn name(&self) -> &'static str {
        match self {
            LvqRule::Lvq1 => "LVQ1",
            LvqRule::Glvq { .. } => "GLVQ",
        }
    }
}

/// Parameters of a supervised LVQ learner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LvqParams {
    /// The update rule.
    pub rule: LvqRule,
    /// Learning rate `α_t` (constant 0.1 in Sec. 7.2.3.1; 0.3 or 0.1 in Sec. 7.1.3).
    pub alpha: Schedule,
}

impl LvqParams {
    /// Validates the parameters, naming the offending field.
    pub fn check(&self) -> Result<()> {
        self.alpha.check("alpha", 0.0, 1.0)?;
        if let LvqRule::Glvq { steepness, .. } = self.rule {
            if !(steepness.is_finite() && steepness > 0.0) {
                return Err(LearnerError::invalid("steepness", steepness, "a finite number > 0"));
            }
        }
        Ok(())
    }
}

struct LabelJudge<'a> {
    labels: &'a [usize],
    class: usize,
}

impl Judge for LabelJudge<'_> {
    fn verdict(&self, i: usize) -> Option<bool> {
        Some(self.labels[i] == self.class)
    }
}

/// A fully-supervised LVQ classifier: a codebook whose prototype `i`
/// carries the fixed label `c^i` (Eq. 4.39), trained online one labelled
/// sample at a time. Samples are expected already scaled.
///
/// ```
/// use afford_learner::lvq::{balanced_labels, LvqParams, LvqRule, SupervisedLvq};
/// use afford_learner::codebook::Codebook;
/// use afford_learner::lattice::{Lattice, LatticeShape};
/// use afford_learner::schedule::Schedule;
/// let lattice = Lattice::new(1, 2, LatticeShape::Rectangular).unwrap();
/// let cb = Codebook::from_prototypes(lattice, 1, vec![0.4, 0.6]).unwrap();
/// let params = LvqParams { rule: LvqRule::Lvq1, alpha: Schedule::Constant(0.1) };
/// let mut lvq = SupervisedLvq::new(cb, balanced_labels(2, 2), params).unwrap();
/// for _ in 0..50 {
///     lvq.partial_fit(&[0.0], 0).unwrap();
///     lvq.partial_fit(&[1.0], 1).unwrap();
/// }
/// assert_eq!(lvq.predict(&[0.1]).unwrap(), 0);
/// assert_eq!(lvq.predict(&[0.9]).unwrap(), 1);
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SupervisedLvq<R = NoRelevance> {
    codebook: Codebook,
    labels: Vec<usize>,
    params: LvqParams,
    relevance: R,
    step: u64,
    correct_wins: Vec<u64>,
    #[serde(skip)]
    scratch: Vec<f64>,
    #[serde(skip)]
    lambda_buf: Vec<f64>,
}

impl SupervisedLvq<NoRelevance> {
    /// A learner with the given prototypes and labels and no relevance rule.
    pub fn new(codebook: Codebook, labels: Vec<usize>, params: LvqParams) -> Result<Self> {
        Self::with_relevance(codebook, labels, params, NoRelevance)
    }
}

impl<R: RelevanceRule> SupervisedLvq<R> {
    /// A learner whose metric is adapted by `relevance` during training.
    pub fn with_relevance(codebook: Codebook, labels: Vec<usize>, params: LvqParams, relevance: R) -> Result<Self> {
        params.check()?;
        relevance
            .check()
            .map_err(|m| LearnerError::invalid("relevance", relevance.name("LVQ"), m))?;
        if labels.len() != codebook.len() {
            return Err(LearnerError::DimensionMismatch {
                what: "prototype labels".into(),
                expected: codebook.len(),
                got: labels.len(),
            });
        }
        let m = codebook.len();
        let mut codebook = codebook;
        if relevance.adapts() {
            codebook.use_normalised_relevances();
        }
        Ok(SupervisedLvq {
            codebook,
            labels,
            params,
            relevance,
            step: 0,
            correct_wins: vec![0; m],
            scratch: Vec::new(),
            lambda_buf: Vec::new(),
        })
    }

    /// The codebook.
    pub fn codebook(&self) -> &Codebook {
        &self.codebook
    }

    /// Mutable access to the codebook (e.g. to set `λ` at classification time).
    pub fn codebook_mut(&mut self) -> &mut Codebook {
        &mut self.codebook
    }

    /// The fixed prototype labels `c^i`.
    pub fn labels(&self) -> &[usize] {
        &self.labels
    }

    /// The relevance rule and its state.
    pub fn relevance(&self) -> &R {
        &self.relevance
    }

    /// Samples seen so far.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// How often each prototype won a training sample of its own class —
    /// the update-frequency histogram used for prototype culling of
    /// supervised learners (Sec. 7.2.3.1) and for the `p^i` of FC1.
    pub fn correct_wins(&self) -> &[u64] {
        &self.correct_wins
    }

    /// The name in the thesis's notation, e.g. `GLVQ` or `FC2GLVQ`.
    pub fn name(&self) -> String {
        self.relevance.name(self.params.rule.name())
    }

    /// One online update with the labelled sample `(x, y)`.
    pub fn partial_fit(&mut self, x: &[f64], y: usize) -> Result<()> {
        check_sample(x, self.codebook.dim(), "training sample")?;
        let m = self.codebook.len();
        self.scratch.resize(m, 0.0);
        let mut dists = std::mem::take(&mut self.scratch);
        self.codebook.distances_into(x, &mut dists);
        let alpha = self.params.alpha.at(self.step);
        // The GLVQ reading this learner runs (unused by LVQ1).
        let sigmoid = match self.params.rule {
            LvqRule::Glvq { sigmoid, .. } => sigmoid.resolve(self.relevance.adapts()),
            LvqRule::Lvq1 => GlvqSigmoid::Constant,
        };
        let event = match self.params.rule {
            LvqRule::Lvq1 => {
                let winner = argmin(&dists, |_| true).expect("codebook is never empty");
                LvqEvent::Winner {
                    winner,
                    correct: self.labels[winner] == y,
                }
            }
            LvqRule::Glvq { steepness, .. } => {
                let j = argmin(&dists, |i| self.labels[i] == y);
                let k = argmin(&dists, |i| self.labels[i] != y);
                match (j, k) {
                    (Some(j), Some(k)) => {
                        let (dj, dk) = (dists[j], dists[k]);
                        let dfdg = if dj + dk > 0.0 {
                            // A supervised learner has one phase: t is its step.
                            sigmoid.derivative(glvq_mu(dj, dk), steepness, self.step)
                        } else {
                            0.0
                        };
                        LvqEvent::Pair {
                            correct: j,
                            incorrect: k,
                            d_correct: dj,
                            d_incorrect: dk,
                            dfdg,
                        }
                    }
                    _ => {
                        // No prototype of the sample's class (or no other
                        // class): GLVQ has no gradient; count the step only.
                        self.scratch = dists;
                        self.step += 1;
                        return Ok(());
                    }
                }
            }
        };
        let bmu = argmin(&dists, |_| true).expect("codebook is never empty");
        if self.labels[bmu] == y {
            self.correct_wins[bmu] += 1;
        }
        let judge = LabelJudge {
            labels: &self.labels,
            class: y,
        };
        let ctx = RelevanceContext {
            step: self.step,
            sample: x,
            prototypes: self.codebook.prototypes(),
            dim: self.codebook.dim(),
            relevances: self.codebook.relevances(),
            distances: &dists,
            event,
            judge: &judge,
        };
        let changed = apply_update(&mut self.relevance, &ctx, &mut self.lambda_buf);
        match event {
            LvqEvent::Winner { winner, correct } => {
                // Eq. 4.41
                self.codebook
                    .move_towards(winner, x, if correct { alpha } else { -alpha });
            }
            LvqEvent::Pair {
                correct,
                incorrect,
                d_correct: dj,
                d_incorrect: dk,
                dfdg,
            } => {
                let denom = sigmoid.denominator(dj, dk);
                if denom > 0.0 {
                    // Eq. 4.44; Eq. 4.45 with the sign Appendix A derives (w^k repelled).
                    let (to_j, to_k) = (alpha * dfdg * dk / denom, -alpha * dfdg * dj / denom);
                    // Under the Euclidean metric (no adapting rule, λ = 1)
                    // the weighted step is the plain one.
                    let weighted = matches!(
                        self.params.rule,
                        LvqRule::Glvq {
                            gradient: GlvqGradient::RelevanceWeighted,
                            ..
                        }
                    ) && self.relevance.adapts();
                    if weighted {
                        self.codebook.move_towards_weighted(correct, x, to_j);
                        self.codebook.move_towards_weighted(incorrect, x, to_k);
                    } else {
                        self.codebook.move_towards(correct, x, to_j);
                        self.codebook.move_towards(incorrect, x, to_k);
                    }
                }
            }
        }
        if changed {
            let buf = std::mem::take(&mut self.lambda_buf);
            self.codebook.set_relevances_unchecked(&buf);
            self.lambda_buf = buf;
        }
        self.scratch = dists;
        self.step += 1;
        Ok(())
    }

    /// The label of the nearest prototype (Eq. 4.6).
    pub fn predict(&self, x: &[f64]) -> Result<usize> {
        check_sample(x, self.codebook.dim(), "sample")?;
        Ok(self.labels[self.codebook.bmu(x).0])
    }

    /// The nearest prototype among those that won at least one sample of
    /// their class during training (prototype culling, PC); falls back to
    /// all prototypes when none has.
    pub fn predict_culled(&self, x: &[f64]) -> Result<usize> {
        check_sample(x, self.codebook.dim(), "sample")?;
        let mut best = None;
        for i in 0..self.codebook.len() {
            if self.correct_wins[i] > 0 {
                let d = self.codebook.distance(x, i);
                if best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((i, d));
                }
            }
        }
        Ok(match best {
            Some((i, _)) => self.labels[i],
            None => self.labels[self.codebook.bmu(x).0],
        })
    }
}

/// Index of the smallest entry among those `keep` accepts, the first on
/// ties; NaN entries are never chosen (the rule of every argmin in the
/// workspace).
fn argmin(d: &[f64], keep: impl Fn(usize) -> bool) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &v) in d.iter().enumerate() {
        if !v.is_nan() && keep(i) && best.is_none_or(|(_, b)| v < b) {
            best = Some((i, v));
        }
    }
    best.map(|(i, _)| i)
}

/// Labels for `m` prototypes shared as evenly as possible among `classes`
/// classes: prototype `i` gets class `i mod classes`, so the first
/// `m mod classes` classes get one prototype more.
pub fn balanced_labels(m: usize, classes: usize) -> Vec<usize> {
    (0..m).map(|i| i % classes.max(1)).collect()
}

/// Prototypes at class-cluster means (Sec. 7.1.2): for each class `c`,
/// k-means with `k = per_class[c]` on that class's (scaled) samples; the
/// centroids become the prototypes of class `c`. Returns a 1×M codebook and
/// the labels. Missing values are replaced by the class's feature mean
/// before clustering.
pub fn class_mean_prototypes<R: Rng + ?Sized, S: AsRef<[f64]>>(
    samples: &[S],
    labels: &[usize],
    per_class: &[usize],
    rng: &mut R,
) -> Result<(Codebook, Vec<usize>)> {
    if samples.len() != labels.len() {
        return Err(LearnerError::DimensionMismatch {
            what: "labels".into(),
            expected: samples.len(),
            got: labels.len(),
        });
    }
    let dim = samples
        .first()
        .ok_or_else(|| LearnerError::InsufficientData("cannot compute class means of no samples".into()))?
        .as_ref()
        .len();
    let mut weights = Vec::new();
    let mut protolabels = Vec::new();
    for (c, &k) in per_class.iter().enumerate() {
        if k == 0 {
            continue;
        }
        let rows: Vec<&[f64]> = samples
            .iter()
            .zip(labels)
            .filter(|(_, &l)| l == c)
            .map(|(s, _)| s.as_ref())
            .collect();
        if rows.len() < k {
            return Err(LearnerError::InsufficientData(format!(
                "class {c} has {} training samples, fewer than its {k} prototypes",
                rows.len()
            )));
        }
        let mut mean = vec![0.0; dim];
        let mut count = vec![0usize; dim];
        for r in &rows {
            if r.len() != dim {
                return Err(LearnerError::DimensionMismatch {
                    what: "sample".into(),
                    expected: dim,
                    got: r.len(),
                });
            }
            for (l, &v) in r.iter().enumerate() {
                if !v.is_nan() {
                    mean[l] += v;
                    count[l] += 1;
                }
            }
        }
        for l in 0..dim {
            mean[l] = if count[l] > 0 { mean[l] / count[l] as f64 } else { 0.5 };
        }
        let flat: Vec<f64> = rows
            .iter()
            .flat_map(|r| r.iter().enumerate().map(|(l, &v)| if v.is_nan() { mean[l] } else { v }))
            .collect();
        let clustering = kmeans(&flat, dim, k, 5, 100, rng)?;
        weights.extend_from_slice(&clustering.centroids);
        protolabels.extend(std::iter::repeat_n(c, k));
    }
    let m = protolabels.len();
    let lattice = Lattice::new(1, m.max(2), LatticeShape::Rectangular)?;
    if m < 2 {
        return Err(LearnerError::invalid(
            "per_class",
            format!("{per_class:?}"),
            "at least 2 prototypes in total",
        ));
    }
    Ok((Codebook::from_prototypes(lattice, dim, weights)?, protolabels))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn two_protos(a: f64, b: f64) -> Codebook {
        let l = Lattice::new(1, 2, LatticeShape::Rectangular).unwrap();
        Codebook::from_prototypes(l, 1, vec![a, b]).unwrap()
    }

    #[test]
    fn lvq1_attracts_and_repels_by_hand() {
        let p = LvqParams {
            rule: LvqRule::Lvq1,
            alpha: Schedule::Constant(0.5),
        };
        let mut lvq = SupervisedLvq::new(two_protos(0.0, 1.0), vec![0, 1], p).unwrap();
        lvq.partial_fit(&[0.2], 0).unwrap(); // w0 correct: 0 + 0.5·0.2
        assert!((lvq.codebook().prototype(0)[0] - 0.1).abs() < 1e-15);
        lvq.partial_fit(&[0.3], 1).unwrap(); // w0 wins but wrong: 0.1 − 0.5·0.2
        assert!((lvq.codebook().prototype(0)[0] - 0.0).abs() < 1e-15);
        assert_eq!(lvq.correct_wins(), &[1, 0]);
    }

    #[test]
    fn glvq_by_hand() {
        let p = LvqParams {
            rule: LvqRule::Glvq {
                steepness: 1.0,
                gradient: GlvqGradient::RelevanceWeighted,
                sigmoid: GlvqSigmoid::Constant,
            },
            alpha: Schedule::Constant(1.0),
        };
        let mut lvq = SupervisedLvq::new(two_protos(0.0, 1.0), vec![0, 1], p).unwrap();
        // x = 0.25, class 0: d_j = ¼·... with λ = 1 (1-D): d_j = 0.0625, d_k = 0.5625
        lvq.partial_fit(&[0.25], 0).unwrap();
        let (dj, dk): (f64, f64) = (0.0625, 0.5625);
        let mu = (dj - dk) / (dj + dk);
        let f = 1.0 / (1.0 + (-mu).exp());
        let fp = f * (1.0 - f);
        let wj = 0.0 + fp * dk / ((dj + dk) * (dj + dk)) * 0.25;
        let wk = 1.0 - fp * dj / ((dj + dk) * (dj + dk)) * (0.25 - 1.0);
        assert!((lvq.codebook().prototype(0)[0] - wj).abs() < 1e-15);
        assert!((lvq.codebook().prototype(1)[0] - wk).abs() < 1e-15);
        assert!(lvq.codebook().prototype(1)[0] > 1.0, "w^k is repelled");
    }

    /// A rule that switches the metric to `Σλ = 1` and then never changes it.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    struct Frozen;

    impl RelevanceRule for Frozen {
        fn name(&self, base: &str) -> String {
            format!("Frozen{base}")
        }
        fn update(&mut self, _ctx: &RelevanceContext<'_>, _lambda: &mut [f64]) -> bool {
            false
        }
    }

    #[test]
    fn relevance_weighted_glvq_starts_as_plain_glvq_and_as_printed_moves_n_times_further() {
        let lattice = Lattice::new(1, 2, LatticeShape::Rectangular).unwrap();
        let w = vec![0.1, 0.5, 0.9, 0.8, 0.2, 0.4];
        let cb = Codebook::from_prototypes(lattice, 3, w.clone()).unwrap();
        let x = [0.3, 0.3, 0.6];
        let params = |gradient| LvqParams {
            rule: LvqRule::Glvq {
                steepness: 1.0,
                gradient,
                sigmoid: GlvqSigmoid::Constant,
            },
            alpha: Schedule::Constant(0.3),
        };
        let step = |lvq_cb: &Codebook| -> Vec<f64> { lvq_cb.prototypes().iter().zip(&w).map(|(a, b)| a - b).collect() };
        let mut plain = SupervisedLvq::new(cb.clone(), vec![0, 1], params(GlvqGradient::AsPrinted)).unwrap();
        plain.partial_fit(&x, 0).unwrap();
        let mut weighted =
            SupervisedLvq::with_relevance(cb.clone(), vec![0, 1], params(GlvqGradient::RelevanceWeighted), Frozen)
                .unwrap();
        weighted.partial_fit(&x, 0).unwrap();
        let mut printed =
            SupervisedLvq::with_relevance(cb, vec![0, 1], params(GlvqGradient::AsPrinted), Frozen).unwrap();
        printed.partial_fit(&x, 0).unwrap();
        assert_eq!(weighted.codebook().relevances(), &[1.0 / 3.0; 3]);
        let (sp, sw, sa) = (
            step(plain.codebook()),
            step(weighted.codebook()),
            step(printed.codebook()),
        );
        assert!(
            sp.iter().all(|v| v.abs() > 1e-3),
            "plain GLVQ moved every component: {sp:?}"
        );
        for l in 0..6 {
            assert!((sw[l] - sp[l]).abs() < 1e-12, "component {l}: {} vs {}", sw[l], sp[l]);
            assert!(
                (sa[l] - 3.0 * sp[l]).abs() < 1e-12,
                "component {l}: {} vs 3 × {}",
                sa[l],
                sp[l]
            );
        }
    }

    #[test]
    fn glvq_gradient_names_round_trip_and_old_files_read_as_printed() {
        for g in [GlvqGradient::AsPrinted, GlvqGradient::RelevanceWeighted] {
            assert_eq!(GlvqGradient::parse(g.name()).unwrap(), g);
            assert_eq!(serde_json::to_string(&g).unwrap(), format!("\"{}\"", g.name()));
        }
        let old: LvqRule = serde_json::from_str(r#"{"Glvq":{"steepness":1.0}}"#).unwrap();
        assert_eq!(
            old,
            LvqRule::Glvq {
                steepness: 1.0,
                gradient: GlvqGradient::AsPrinted,
                sigmoid: GlvqSigmoid::Constant,
            }
        );
        for g in GlvqSigmoid::ALL {
            assert_eq!(GlvqSigmoid::parse(g.name()).unwrap(), g);
            assert_eq!(serde_json::to_string(&g).unwrap(), format!("\"{}\"", g.name()));
        }
    }

    /// Central difference of `f` at `v` along component `l`.
    fn numerical_partial(f: &dyn Fn(&[f64]) -> f64, v: &[f64], l: usize) -> f64 {
        let h = 1e-6;
        let (mut a, mut b) = (v.to_vec(), v.to_vec());
        a[l] += h;
        b[l] -= h;
        (f(&a) - f(&b)) / (2.0 * h)
    }

    fn close(a: f64, b: f64, what: &str) {
        let scale = a.abs().max(b.abs()).max(1e-9);
        assert!((a - b).abs() <= 1e-6 * scale, "{what}: analytic {a} vs numerical {b}");
    }

    /// A relevance rule that fixes `λ` and never changes it, so the
    /// relevance-weighted step runs under a known non-uniform metric.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    struct FixedMetric;

    impl RelevanceRule for FixedMetric {
        fn name(&self, base: &str) -> String {
            format!("Fixed{base}")
        }
        fn update(&mut self, _ctx: &RelevanceContext<'_>, _lambda: &mut [f64]) -> bool {
            false
        }
    }

    /// Each GLVQ prototype step is `−α ∇E` of its own cost:
    /// `E = f(g)/4` under a constant steepness (Eq. 4.42 gives
    /// `∂g/∂d_j = 2d_k/(d_j + d_k)²` and `∂d/∂w = −2Λ(x − w)`, a factor 4
    /// that Eqs. 4.44–4.45 absorb in `α`), and `E = f_t(g)/(4t)` under the
    /// time-dependent sigmoid, whose step uses `f_t(1 − f_t)` (Eq. 4.46)
    /// where `∂f_t/∂g` is `t f_t(1 − f_t)`. Checked on random cases, with
    /// the Euclidean metric and with a fixed non-uniform `λ` under the
    /// relevance-weighted step.
    #[test]
    fn glvq_steps_are_minus_alpha_times_the_numerical_gradient_of_their_cost() {
        use rand::Rng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let dim = 3;
        for case in 0..60 {
            let sigmoid = if case % 2 == 0 {
                GlvqSigmoid::Constant
            } else {
                GlvqSigmoid::PhaseTime
            };
            let weighted = case % 3 == 0;
            let steepness = rng.random_range(0.5..3.0);
            let w: Vec<f64> = (0..2 * dim).map(|_| rng.random_range(0.0..1.0)).collect();
            let x: Vec<f64> = (0..dim).map(|_| rng.random_range(0.0..1.0)).collect();
            let lambda: Vec<f64> = if weighted {
                let raw: Vec<f64> = (0..dim).map(|_| rng.random_range(0.1..1.0)).collect();
                let s: f64 = raw.iter().sum();
                raw.iter().map(|r| r / s).collect()
            } else {
                vec![1.0; dim]
            };
            let alpha = 0.2;
            let params = LvqParams {
                rule: LvqRule::Glvq {
                    steepness,
                    gradient: GlvqGradient::RelevanceWeighted,
                    sigmoid,
                },
                alpha: Schedule::Constant(alpha),
            };
            let lattice = Lattice::new(1, 2, LatticeShape::Rectangular).unwrap();
            let mut cb = Codebook::from_prototypes(lattice, dim, w.clone()).unwrap();
            // The time-dependent sigmoid is checked at t = 7: seven samples
            // that both prototypes' classes lack leave them where they are.
            let t = if sigmoid == GlvqSigmoid::PhaseTime { 7 } else { 0 };
            let (before, after) = if weighted {
                cb.set_relevances(&lambda).unwrap();
                let mut lvq = SupervisedLvq::with_relevance(cb, vec![0, 1], params, FixedMetric).unwrap();
                lvq.codebook_mut().set_relevances(&lambda).unwrap();
                for _ in 0..t {
                    lvq.partial_fit(&x, 2).unwrap();
                }
                let before = lvq.codebook().prototypes().to_vec();
                lvq.partial_fit(&x, 0).unwrap();
                (before, lvq.codebook().prototypes().to_vec())
            } else {
                let mut lvq = SupervisedLvq::new(cb, vec![0, 1], params).unwrap();
                for _ in 0..t {
                    lvq.partial_fit(&x, 2).unwrap();
                }
                let before = lvq.codebook().prototypes().to_vec();
                lvq.partial_fit(&x, 0).unwrap();
                (before, lvq.codebook().prototypes().to_vec())
            };
            assert_eq!(before, w, "the class-2 samples moved nothing");
            let cost = |v: &[f64]| -> f64 {
                let d = |p: &[f64]| -> f64 {
                    p.iter()
                        .zip(&x)
                        .zip(&lambda)
                        .map(|((a, b), l)| l * (b - a) * (b - a))
                        .sum()
                };
                let g = glvq_mu(d(&v[..dim]), d(&v[dim..]));
                match sigmoid {
                    GlvqSigmoid::Constant => 0.25 / (1.0 + (-steepness * g).exp()),
                    _ => 0.25 / (1.0 + (-g * t as f64).exp()) / t as f64,
                }
            };
            for l in 0..2 * dim {
                let analytic = after[l] - before[l];
                let numerical = -alpha * numerical_partial(&cost, &before, l);
                close(
                    analytic,
                    numerical,
                    &format!("case {case} ({}, weighted {weighted}) component {l}", sigmoid.name()),
                );
            }
        }
    }

    /// The printed step under an adapting metric is not the gradient of the
    /// relevance-weighted cost: it differs from it by `1/λ_l` per component.
    #[test]
    fn the_printed_step_under_an_adapting_metric_is_not_a_gradient() {
        let lattice = Lattice::new(1, 2, LatticeShape::Rectangular).unwrap();
        let mut cb = Codebook::from_prototypes(lattice, 2, vec![0.1, 0.2, 0.9, 0.7]).unwrap();
        let lambda = [0.25, 0.75];
        cb.set_relevances(&lambda).unwrap();
        let step = |gradient| {
            let params = LvqParams {
                rule: LvqRule::Glvq {
                    steepness: 1.0,
                    gradient,
                    sigmoid: GlvqSigmoid::Constant,
                },
                alpha: Schedule::Constant(0.1),
            };
            let mut lvq = SupervisedLvq::with_relevance(cb.clone(), vec![0, 1], params, FixedMetric).unwrap();
            lvq.codebook_mut().set_relevances(&lambda).unwrap();
            lvq.partial_fit(&[0.3, 0.4], 0).unwrap();
            lvq.codebook().prototype(0)[0] - 0.1
        };
        let (printed, weighted) = (step(GlvqGradient::AsPrinted), step(GlvqGradient::RelevanceWeighted));
        close(printed * lambda[0], weighted, "printed × λ_0 = weighted");
    }

    /// The author's supervised reading divides by `(d_j + d_k)`: the step
    /// by hand.
    #[test]
    fn steep_10_unsquared_by_hand() {
        let params = LvqParams {
            rule: LvqRule::Glvq {
                steepness: 1.0,
                gradient: GlvqGradient::RelevanceWeighted,
                sigmoid: GlvqSigmoid::Steep10Unsquared,
            },
            alpha: Schedule::Constant(1.0),
        };
        let mut lvq = SupervisedLvq::new(two_protos(0.0, 1.0), vec![0, 1], params).unwrap();
        lvq.partial_fit(&[0.25], 0).unwrap();
        let (dj, dk): (f64, f64) = (0.0625, 0.5625);
        let f = 1.0 / (1.0 + (-10.0 * (dj - dk) / (dj + dk)).exp());
        let fp = 10.0 * f * (1.0 - f);
        close(lvq.codebook().prototype(0)[0], fp * dk / (dj + dk) * 0.25, "w^j");
        close(lvq.codebook().prototype(1)[0], 1.0 + fp * dj / (dj + dk) * 0.75, "w^k");
    }

    #[test]
    fn rejects_bad_parameters_and_samples() {
        let p = LvqParams {
            rule: LvqRule::Lvq1,
            alpha: Schedule::Constant(2.0),
        };
        let e = SupervisedLvq::new(two_protos(0.0, 1.0), vec![0, 1], p).unwrap_err();
        assert!(e.to_string().contains("alpha"));
        let p = LvqParams {
            rule: LvqRule::Lvq1,
            alpha: Schedule::Constant(0.1),
        };
        assert!(SupervisedLvq::new(two_protos(0.0, 1.0), vec![0], p.clone()).is_err());
        let mut lvq = SupervisedLvq::new(two_protos(0.0, 1.0), vec![0, 1], p).unwrap();
        assert!(lvq.partial_fit(&[0.0, 1.0], 0).is_err());
    }

    #[test]
    fn class_means_place_prototypes_in_their_class() {
        let samples = vec![vec![0.0], vec![0.1], vec![0.9], vec![1.0], vec![0.05]];
        let labels = vec![0, 0, 1, 1, 0];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let (cb, l) = class_mean_prototypes(&samples, &labels, &[1, 1], &mut rng).unwrap();
        assert_eq!(l, vec![0, 1]);
        assert!((cb.prototype(0)[0] - 0.05).abs() < 1e-12);
        assert!((cb.prototype(1)[0] - 0.95).abs() < 1e-12);
        assert!(class_mean_prototypes(&samples, &labels, &[1, 3], &mut rng).is_err());
    }

    #[test]
    fn balanced_labels_share_evenly() {
        assert_eq!(balanced_labels(5, 2), vec![0, 1, 0, 1, 0]);
    }
}
