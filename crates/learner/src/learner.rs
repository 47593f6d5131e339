//! The self-supervised multi-view learner: Algorithm 5 (with Algorithm 2 as
//! its SOM-only special case), trained online one co-occurring pair of
//! samples at a time.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::codebook::Codebook;
use crate::error::{LearnerError, Result};
use crate::hebbian::{HebbianMap, HebbianRule};
use crate::lvq::{gradient_before_the_default, sigmoid_before_the_option, GlvqGradient, GlvqSigmoid};
use crate::meta::MetaClusterParams;
use crate::relevance::{apply_update, Judge, LvqEvent, NoRelevance, RelevanceContext, RelevanceRule};
use crate::schedule::Schedule;
use crate::self_supervised::{ss_glvq_factors, RunningStats, SsGlvqFactor, Thresholds};
use crate::som::som_update_with_kernel;
use crate::view::{Response, View, ViewParams};

/// The input-view update rule of a learning phase (Alg. 5 steps 10–23).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InputRule {
    /// Unsupervised SOM update, Eq. 4.7 (step 12).
    Som,
    /// Self-supervised LVQ1, Eq. 4.48 with ε = running mean and δ =
    /// running s.d. of the BMU's Hellinger distance (steps 15–16).
    Lvq1,
    /// Self-supervised GLVQ, Eqs. 4.49–4.53 with Appendix A (steps 18–22).
    Glvq,
}

impl InputRule {
    /// The base algorithm's name in the thesis's notation.
    pub fn name(self) -> &'static str {
        match self {
            InputRule::Som => "SOM",
            InputRule::Lvq1 => "LVQ1",
            InputRule::Glvq => "GLVQ",
        }
    }
}

/// A learning phase of the input view: its rule, learning rate `α^W_t` and
/// kernel width `σ_t`, both counted from the phase's first sample. In LVQ
/// phases `σ_t` still shapes the input activations of Eq. 4.13 that feed
/// the Hebbian map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    /// Update rule.
    pub rule: InputRule,
    /// Learning rate.
    pub alpha: Schedule,
    /// Neighbourhood radius.
    pub radius: Schedule,
}

/// When the input view moves from its first phase to its second.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PhaseSwitch {
    /// After this many training samples.
    AtSample(u64),
    /// After `fraction` of a planned run of `planned` samples (rounded).
    AtFraction {
        /// Fraction in `[0, 1]` (½ for the thesis's 2-epoch runs, ⅒ for 100).
        fraction: f64,
        /// Planned number of training samples.
        planned: u64,
    },
}

impl PhaseSwitch {
    /// The sample count at which the second phase begins.
    pub fn at(&self) -> u64 {
        match *self {
            PhaseSwitch::AtSample(n) => n,
            PhaseSwitch::AtFraction { fraction, planned } => (fraction * planned as f64).round() as u64,
        }
    }
}

/// Output-view relevance fed back into training: every `every` samples the
/// output features are scored by the histogram-partition Fisher criterion
/// of Sec. 5.3.2.1 over the output prototypes (weighted by their wins in
/// the last two windows), and the scores become the output view's metric
/// weights `λ` (Eq. 4.3). The thesis applies Sec. 5.3.2.1 at clustering
/// time only; feeding it back lets the output SOM organise on the features
/// that carry cluster structure, which is what makes class discovery
/// recover the three classes of Sec. 7.2.1.1 (measured in `docs/kstar.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputRelevanceSchedule {
    /// Samples between refreshes (one epoch in the measurements).
    pub every: u64,
}

/// The named learners of Sec. 7.2.3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LearnerKind {
    /// `SOM ⇔ SOM`: unsupervised, one phase with constant rates (Fig. 7.5, left).
    SomSom,
    /// `(SOM → SOM) ⇔ SOM`, SSSOM.
    SsSom,
    /// `(SOM → LVQ1) ⇔ SOM`, SSLVQ.
    SsLvq,
    /// `(SOM → GLVQ) ⇔ SOM`, SSGLVQ.
    SsGlvq,
}

impl LearnerKind {
    /// All kinds.
    pub const ALL: [LearnerKind; 4] = [
        LearnerKind::SomSom,
        LearnerKind::SsSom,
        LearnerKind::SsLvq,
        LearnerKind::SsGlvq,
    ];

    /// The short name: `SOM⇔SOM`, `SSSOM`, `SSLVQ`, `SSGLVQ`.
    pub fn short_name(self) -> &'static str {
        match self {
            LearnerKind::SomSom => "SOM⇔SOM",
            LearnerKind::SsSom => "SSSOM",
            LearnerKind::SsLvq => "SSLVQ",
            LearnerKind::SsGlvq => "SSGLVQ",
        }
    }
}

/// A learner's name in the thesis's notation reduced to one spelling:
/// upper case, ASCII arrows (`->`, `<=>`) as Unicode (`→`, `⇔`), no spaces.
/// `(som->lvq1) <=> som` becomes `(SOM→LVQ1)⇔SOM`.
pub fn canonical_notation(s: &str) -> String {
    s.to_uppercase()
        .replace("<=>", "⇔")
        .replace("->", "→")
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect()
}

impl std::str::FromStr for LearnerKind {
    type Err = LearnerError;

    /// Parses a short name (`SSLVQ`) or the thesis's notation in Unicode or
    /// ASCII (`(SOM → LVQ1) ⇔ SOM`, `(SOM->LVQ1)<=>SOM`), ignoring case and
    /// spaces ([`canonical_notation`]).
    fn from_str(s: &str) -> Result<Self> {
        let t = canonical_notation(s);
        Ok(match t.as_str() {
            "SOM⇔SOM" | "SOMSOM" => LearnerKind::SomSom,
            "SSSOM" | "(SOM→SOM)⇔SOM" => LearnerKind::SsSom,
            "SSLVQ" | "SSLVQ1" | "(SOM→LVQ1)⇔SOM" | "(SOM→LVQ)⇔SOM" => LearnerKind::SsLvq,
            "SSGLVQ" | "(SOM→GLVQ)⇔SOM" => LearnerKind::SsGlvq,
            _ => return Err(LearnerError::invalid(
                "learner",
                s,
                "one of SOM⇔SOM, SSSOM, SSLVQ, SSGLVQ (or (SOM → SOM) ⇔ SOM, (SOM → LVQ1) ⇔ SOM, (SOM → GLVQ) ⇔ SOM)",
            )),
        })
    }
}

/// Everything that defines a learner before it sees data. Build one with
/// [`LearnerParams::thesis`] and adjust fields; [`LearnerParams::check`]
/// (called by [`SelfSupervisedLearner::new`]) rejects invalid settings with
/// the field's name and allowed range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnerParams {
    /// The input (classifying, object-feature) view `W`.
    pub input: ViewParams,
    /// The output (driving, effect) view `V`.
    pub output: ViewParams,
    /// The input view's first phase (SOM in every learner of the thesis).
    pub first_phase: Phase,
    /// The switch and the second phase, if any.
    pub second_phase: Option<(PhaseSwitch, Phase)>,
    /// Output-view SOM learning rate `α^V_t` over the whole run.
    pub output_alpha: Schedule,
    /// Output-view neighbourhood radius over the whole run.
    pub output_radius: Schedule,
    /// The Hebbian co-occurrence update.
    pub hebbian: HebbianRule,
    /// Steepness `ξ` of the GLVQ sigmoid under [`GlvqSigmoid::Constant`].
    pub glvq_steepness: f64,
    /// The sigmoid of Eqs. 4.53 and A.1 ([`GlvqSigmoid`]; by default
    /// [`GlvqSigmoid::AuthorsCode`], which for this learner is the
    /// time-dependent `f_t`, `t` the samples seen since the GLVQ phase
    /// began). Files saved without it were trained with
    /// [`GlvqSigmoid::Constant`].
    #[serde(default = "sigmoid_before_the_option")]
    pub glvq_sigmoid: GlvqSigmoid,
    /// How the self-supervised GLVQ steps (Eqs. 4.51–4.52) use the input
    /// metric's relevances when a relevance rule adapts them
    /// ([`GlvqGradient`]; relevance-weighted by default, and the same
    /// update under the Euclidean metric). Files saved without it were
    /// trained as printed.
    #[serde(default = "gradient_before_the_default")]
    pub glvq_gradient: GlvqGradient,
    /// The distance factors of Eqs. 4.51–4.52 ([`SsGlvqFactor`]; by default
    /// the gradient of Appendix A's cost in both cases). Files saved
    /// without it were trained as printed.
    #[serde(default = "factor_before_the_option")]
    pub ss_glvq_factor: SsGlvqFactor,
    /// Meta-clustering of the output codebook at classification time.
    pub meta: MetaClusterParams,
    /// Output-view relevance fed back into training (`None`: the thesis's
    /// learner, with a fixed output metric).
    #[serde(default)]
    pub output_relevance: Option<OutputRelevanceSchedule>,
    /// Seed of every random draw the learner makes.
    pub seed: u64,
}

fn factor_before_the_option() -> SsGlvqFactor {
    SsGlvqFactor::AsPrinted
}

/// Radius at the start of an unsupervised phase (in lattice units).
pub const RADIUS_START: f64 = 2.0;
/// Radius at the end of an unsupervised phase and during LVQ phases.
pub const RADIUS_END: f64 = 0.5;

impl LearnerParams {
    /// The settings of Sec. 7.2.3.1 for `kind`, for a run of `planned`
    /// training samples: 7×7 hexagonal codebooks, Gaussian neighbourhoods;
    /// first input phase SOM with α linear 0.2 → 0; the switch half-way;
    /// second phase SOM with constant α = 0.2 (SSSOM) or the self-supervised
    /// rule with constant α = 0.1; output SOM with α linear 0.2 → 0 over the
    /// run. `SOM ⇔ SOM` uses constant α = 0.1 (input) and 0.2 (output), as
    /// in Sec. 7.2.4.2. The thesis gives no radii: σ falls linearly from
    /// [`RADIUS_START`] to [`RADIUS_END`] over the first phase in both views
    /// (over the whole run for `SOM ⇔ SOM`) and stays at [`RADIUS_END`]
    /// after it. Settling the output radius before the self-supervised
    /// phase keeps the output activations' shape, and so the Hellinger
    /// distances that set the thresholds of Eq. 4.48, stationary; a radius
    /// still shrinking during that phase drives self-supervised LVQ1 to
    /// divergence (measured in `docs/kstar.md`).
    pub fn thesis(kind: LearnerKind, input_dim: usize, output_dim: usize, planned: u64) -> Self {
        let planned = planned.max(2);
        let switch = PhaseSwitch::AtFraction { fraction: 0.5, planned };
        let first_len = switch.at().max(1);
        let som_first = Phase {
            rule: InputRule::Som,
            alpha: Schedule::linear(0.2, 0.0, first_len),
            radius: Schedule::linear(RADIUS_START, RADIUS_END, first_len),
        };
        let late = |rule, alpha| Phase {
            rule,
            alpha: Schedule::Constant(alpha),
            radius: Schedule::Constant(RADIUS_END),
        };
        let (first_phase, second_phase, output_alpha) = match kind {
            LearnerKind::SomSom => (
                Phase {
                    rule: InputRule::Som,
                    alpha: Schedule::Constant(0.1),
                    radius: Schedule::linear(RADIUS_START, RADIUS_END, planned),
                },
                None,
                Schedule::Constant(0.2),
            ),
            LearnerKind::SsSom => (
                som_first,
                Some((switch, late(InputRule::Som, 0.2))),
                Schedule::linear(0.2, 0.0, planned),
            ),
            LearnerKind::SsLvq => (
                som_first,
                Some((switch, late(InputRule::Lvq1, 0.1))),
                Schedule::linear(0.2, 0.0, planned),
            ),
            LearnerKind::SsGlvq => (
                som_first,
                Some((switch, late(InputRule::Glvq, 0.1))),
                Schedule::linear(0.2, 0.0, planned),
            ),
        };
        LearnerParams {
            input: ViewParams::thesis(input_dim),
            output: ViewParams::thesis(output_dim),
            first_phase,
            second_phase,
            output_alpha,
            output_radius: match kind {
                LearnerKind::SomSom => Schedule::linear(RADIUS_START, RADIUS_END, planned),
                _ => Schedule::linear(RADIUS_START, RADIUS_END, first_len),
            },
            hebbian: HebbianRule::default(),
            glvq_steepness: 1.0,
            glvq_sigmoid: GlvqSigmoid::AuthorsCode,
            glvq_gradient: GlvqGradient::RelevanceWeighted,
            ss_glvq_factor: SsGlvqFactor::Gradient,
            meta: MetaClusterParams::default(),
            output_relevance: None,
            seed: 0,
        }
    }

    /// Feeds Sec. 5.3.2.1 output-view relevance back into training every
    /// `every` samples ([`OutputRelevanceSchedule`]).
    pub fn with_output_relevance(mut self, every: u64) -> Self {
        self.output_relevance = Some(OutputRelevanceSchedule { every });
        self
    }

    /// Sets the phase switch, keeping the first phase's linear schedules and
    /// a linear output radius ending at the switch.
    pub fn with_switch(mut self, switch: PhaseSwitch) -> Self {
        let len = switch.at().max(1);
        let relen = |s: Schedule| match s {
            Schedule::Linear { start, end, .. } => Schedule::linear(start, end, len),
            c => c,
        };
        if let Some((sw, _)) = self.second_phase.as_mut() {
            *sw = switch;
            self.first_phase.alpha = relen(self.first_phase.alpha);
            self.first_phase.radius = relen(self.first_phase.radius);
            self.output_radius = relen(self.output_radius);
        }
        self
    }

    /// Validates every field, naming the first invalid one.
    pub fn check(&self) -> Result<()> {
        self.input.check("input")?;
        self.output.check("output")?;
        let check_phase = |p: &Phase, name: &str| -> Result<()> {
            p.alpha.check(&format!("{name}.alpha"), 0.0, 1.0)?;
            p.radius.check(&format!("{name}.radius"), 0.0, 1e6)
        };
        check_phase(&self.first_phase, "first_phase")?;
        if let Some((switch, p)) = &self.second_phase {
            check_phase(p, "second_phase")?;
            if let PhaseSwitch::AtFraction { fraction, .. } = switch {
                if !(fraction.is_finite() && (0.0..=1.0).contains(fraction)) {
                    return Err(LearnerError::invalid(
                        "second_phase.switch.fraction",
                        fraction,
                        "a fraction in [0, 1]",
                    ));
                }
            }
        }
        self.output_alpha.check("output_alpha", 0.0, 1.0)?;
        self.output_radius.check("output_radius", 0.0, 1e6)?;
        self.hebbian.check()?;
        if !(self.glvq_steepness.is_finite() && self.glvq_steepness > 0.0) {
            return Err(LearnerError::invalid(
                "glvq_steepness",
                self.glvq_steepness,
                "a finite number > 0",
            ));
        }
        self.meta.check()?;
        if let Some(o) = self.output_relevance {
            if o.every == 0 {
                return Err(LearnerError::invalid(
                    "output_relevance.every",
                    o.every,
                    "a number of samples >= 1",
                ));
            }
        }
        Ok(())
    }
}

/// What one training step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Samples seen before this one.
    pub step: u64,
    /// Input-view BMU `w^c`.
    pub input_bmu: usize,
    /// Output-view BMU `v^c`.
    pub output_bmu: usize,
    /// The input-view rule that was applied.
    pub rule: InputRule,
    /// Normalised Hellinger distance `d` between the Hebbian projection of
    /// `w^c` and the output activation distribution, in LVQ phases.
    pub hellinger: Option<f64>,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    input: Response,
    output: Response,
    sqrt_q: Vec<f64>,
    order: Vec<usize>,
    lambda: Vec<f64>,
}

/// The self-supervised multi-view learner `(A → B) ⇔ SOM` of Sec. 4.3.4:
/// an input view `W`, an output view `V` and the Hebbian map `H(W, V)`,
/// trained online by [`Self::partial_fit`] (Algorithm 5) and queried by
/// [`Self::classifier`] (Algorithm 4) and [`Self::regress`] (Algorithm 3).
/// It keeps no samples, only model state. `R` is the relevance rule
/// applied to the input view's metric in LVQ phases.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SelfSupervisedLearner<R = NoRelevance> {
    params: LearnerParams,
    input: View,
    output: View,
    hebbian: HebbianMap,
    relevance: R,
    stats: RunningStats,
    step: u64,
    /// Output-view wins in the running refresh window and the last complete
    /// one (used with [`OutputRelevanceSchedule`]).
    #[serde(default)]
    out_window: Vec<u64>,
    #[serde(default)]
    out_previous: Vec<u64>,
    #[serde(skip)]
    scratch: Scratch,
}

impl SelfSupervisedLearner<NoRelevance> {
    /// Builds a learner with uniformly initialised codebooks drawn from
    /// `params.seed`.
    pub fn new(params: LearnerParams) -> Result<Self> {
        Self::with_relevance(params, NoRelevance)
    }
}

impl<R: RelevanceRule> SelfSupervisedLearner<R> {
    /// Builds a learner whose input metric is adapted by `relevance`.
    pub fn with_relevance(params: LearnerParams, relevance: R) -> Result<Self> {
        params.check()?;
        relevance
            .check()
            .map_err(|m| LearnerError::invalid("relevance", relevance.name("LVQ"), m))?;
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let mut input = View::build(&params.input, "input", &mut rng)?;
        let output = View::build(&params.output, "output", &mut rng)?;
        if relevance.adapts() {
            input.codebook_mut().use_normalised_relevances();
        }
        let hebbian = HebbianMap::new(input.codebook().len(), output.codebook().len());
        let mv = output.codebook().len();
        Ok(SelfSupervisedLearner {
            params,
            input,
            output,
            hebbian,
            relevance,
            stats: RunningStats::default(),
            step: 0,
            out_window: vec![0; mv],
            out_previous: vec![0; mv],
            scratch: Scratch::default(),
        })
    }

    /// Replaces the initial codebooks (e.g. prototypes drawn from samples,
    /// [`Codebook::from_random_samples`]); shapes must match the parameters.
    /// Only allowed before training.
    pub fn with_codebooks(mut self, input: Codebook, output: Codebook) -> Result<Self> {
        if self.step > 0 {
            return Err(LearnerError::invalid(
                "codebooks",
                "replaced after training",
                "replacement before the first sample",
            ));
        }
        self.input.replace_codebook(input, "input")?;
        if self.relevance.adapts() {
            self.input.codebook_mut().use_normalised_relevances();
        }
        self.output.replace_codebook(output, "output")?;
        Ok(self)
    }

    /// The parameters the learner was built with.
    pub fn params(&self) -> &LearnerParams {
        &self.params
    }

    /// The input view `W`.
    pub fn input(&self) -> &View {
        &self.input
    }

    /// The output view `V`.
    pub fn output(&self) -> &View {
        &self.output
    }

    /// The Hebbian co-occurrence map `H(W, V)`.
    pub fn hebbian(&self) -> &HebbianMap {
        &self.hebbian
    }

    /// The relevance rule and its state.
    pub fn relevance(&self) -> &R {
        &self.relevance
    }

    /// Running mean and s.d. of the BMU's Hellinger distance in LVQ phases.
    pub fn hellinger_stats(&self) -> &RunningStats {
        &self.stats
    }

    /// Number of training samples seen.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// The sample count at which the second phase starts, if there is one.
    pub fn switch_at(&self) -> Option<u64> {
        self.params.second_phase.map(|(s, _)| s.at())
    }

    /// The phase in force at step `t` and the step counted from its start.
    pub fn phase_at(&self, t: u64) -> (Phase, u64) {
        match self.params.second_phase {
            Some((switch, p)) if t >= switch.at() => (p, t - switch.at()),
            _ => (self.params.first_phase, t),
        }
    }

    /// The learner's name in the thesis's notation, e.g.
    /// `(SOM → LVQ1) ⇔ SOM` or, with FC2 relevance, `(SOM → FC2LVQ1) ⇔ SOM`.
    pub fn notation(&self) -> String {
        let name = |r: InputRule| match r {
            InputRule::Som => "SOM".to_string(),
            r => self.relevance.name(r.name()),
        };
        match self.params.second_phase {
            Some((_, p)) => format!("({} → {}) ⇔ SOM", name(self.params.first_phase.rule), name(p.rule)),
            None => format!("{} ⇔ SOM", name(self.params.first_phase.rule)),
        }
    }

    /// One online update with the co-occurring raw samples `x` (input view)
    /// and `y` (output view), in the order of Algorithm 5 (notes.md):
    /// output BMU, activations and SOM update (steps 1–5); input BMU and
    /// activations (6–9); `φ` and its running statistics; the input update
    /// of the current phase (10–23); the Hebbian update (24–28).
    ///
    /// NaN features are missing; a sample of the wrong length, with an
    /// infinite value or with no known feature is an error and leaves the
    /// learner unchanged.
    pub fn partial_fit(&mut self, x: &[f64], y: &[f64]) -> Result<StepReport> {
        crate::codebook::check_sample(x, self.input.dim(), "input-view sample")?;
        crate::codebook::check_sample(y, self.output.dim(), "output-view sample")?;
        let t = self.step;
        let mut s = std::mem::take(&mut self.scratch);

        // Steps 1–5: output view.
        let sigma_v = self.params.output_radius.at(t);
        self.output
            .respond(y, "output-view sample", true, sigma_v, &mut s.output)?;
        let out_bmu = s.output.bmu;
        self.output.codebook_mut().record_win(out_bmu);
        if let Some(w) = self.out_window.get_mut(out_bmu) {
            *w += 1;
        }
        som_update_with_kernel(
            self.output.codebook_mut(),
            &s.output.scaled,
            self.params.output_alpha.at(t),
            &s.output.kernel,
        );

        // Steps 6–9: input view.
        let (phase, tp) = self.phase_at(t);
        let sigma_w = phase.radius.at(tp);
        self.input
            .respond(x, "input-view sample", true, sigma_w, &mut s.input)?;
        let in_bmu = s.input.bmu;
        self.input.codebook_mut().record_win(in_bmu);
        let alpha = phase.alpha.at(tp);

        // Steps 10–23.
        let mut hellinger = None;
        match phase.rule {
            InputRule::Som => {
                som_update_with_kernel(self.input.codebook_mut(), &s.input.scaled, alpha, &s.input.kernel);
            }
            InputRule::Lvq1 | InputRule::Glvq => {
                s.sqrt_q.clear();
                s.sqrt_q.extend(s.output.activations.iter().map(|a| a.sqrt()));
                hellinger = self.hebbian.hellinger(in_bmu, &s.sqrt_q);
                if let Some(d) = hellinger {
                    self.stats.push(d);
                }
                let th = self.stats.thresholds();
                if phase.rule == InputRule::Lvq1 {
                    if let (Some(d), Some(th)) = (hellinger, th) {
                        // Eq. 4.48 with ε = m, δ = s (notes.md).
                        let correct = if d < th.lower {
                            Some(true)
                        } else if d >= th.upper {
                            Some(false)
                        } else {
                            None
                        };
                        if let Some(correct) = correct {
                            let event = LvqEvent::Winner {
                                winner: in_bmu,
                                correct,
                            };
                            if self.adapt_relevance(&mut s, event, th) {
                                self.input.codebook_mut().set_relevances_unchecked(&s.lambda);
                            }
                            self.input.codebook_mut().move_towards(
                                in_bmu,
                                &s.input.scaled,
                                if correct { alpha } else { -alpha },
                            );
                        }
                    }
                } else if let Some(th) = th {
                    self.glvq_step(&mut s, th, alpha, tp);
                }
            }
        }

        // Steps 24–28.
        match self.params.hebbian {
            HebbianRule::Activations { rate } => {
                self.hebbian
                    .add_outer(&s.input.activations, &s.output.activations, rate.at(t))
            }
            HebbianRule::BmuCount => self.hebbian.add_count(in_bmu, out_bmu),
        }
        self.step += 1;
        self.scratch = s;
        if let Some(o) = self.params.output_relevance {
            if self.step % o.every == 0 {
                self.refresh_output_relevance();
            }
        }
        Ok(StepReport {
            step: t,
            input_bmu: in_bmu,
            output_bmu: out_bmu,
            rule: phase.rule,
            hellinger,
        })
    }

    /// [`OutputRelevanceSchedule`]: score the output features, install the
    /// scores as the output metric, start a new win window.
    fn refresh_output_relevance(&mut self) {
        let lambda = crate::discovery::window_relevance(self.output.codebook(), &self.out_window, &self.out_previous);
        // The scores are non-negative with a positive sum whenever any
        // feature varies; otherwise (`Err`) the metric is left as it is.
        let _kept_when_degenerate = self.output.codebook_mut().set_relevances(&lambda);
        let fresh = vec![0; self.out_window.len()];
        self.out_previous = std::mem::replace(&mut self.out_window, fresh);
    }

    /// Output-view wins of the running refresh window, or of the last
    /// complete one when the running window is empty; the codebook's
    /// cumulative wins when no [`OutputRelevanceSchedule`] is set.
    pub fn output_window_wins(&self) -> &[u64] {
        if self.params.output_relevance.is_none() {
            self.output.codebook().wins()
        } else if self.out_window.iter().any(|&c| c > 0) {
            &self.out_window
        } else {
            &self.out_previous
        }
    }

    /// Steps 18–22: `φ` for every input prototype, `w^J` and `w^K`
    /// (Eqs. 4.49–4.50 with the thresholds of notes.md), Eqs. 4.51–4.52
    /// with the signs of Appendix A; `tp` is the number of samples seen in
    /// the GLVQ phase before this one (the `t` of Eq. A.1).
    fn glvq_step(&mut self, s: &mut Scratch, th: Thresholds, alpha: f64, tp: u64) {
        // w^J and w^K are the *nearest* prototypes past each threshold, so
        // visit prototypes by increasing distance (ties by index) and compute
        // φ only until both are found: the same choice as scanning all M.
        let m = self.input.codebook().len();
        let dist = &s.input.distances;
        s.order.clear();
        s.order.extend(0..m);
        s.order
            .sort_unstable_by(|&a, &b| dist[a].total_cmp(&dist[b]).then(a.cmp(&b)));
        let mut j: Option<(usize, f64)> = None;
        let mut k: Option<(usize, f64)> = None;
        for &i in &s.order {
            let Some(d) = self.hebbian.hellinger(i, &s.sqrt_q) else {
                continue;
            };
            if d < th.lower {
                j = j.or(Some((i, d)));
            } else if d > th.upper {
                k = k.or(Some((i, d)));
            }
            if j.is_some() && k.is_some() {
                break;
            }
        }
        let (Some((j, hj)), Some((k, hk))) = (j, k) else { return };
        let (dj, dk) = (s.input.distances[j], s.input.distances[k]);
        if dj + dk <= 0.0 {
            return;
        }
        // φ(w^J) = 1 − d(w^J), φ(w^K) = d(w^K) (notes.md).
        let (phi_j, phi_k) = (1.0 - hj, hk);
        let g = ss_glvq_factors::g(dj, dk, phi_j, phi_k);
        let sigmoid = self.params.glvq_sigmoid.resolve(false);
        let dfdg = sigmoid.derivative(g, self.params.glvq_steepness, tp);
        let event = LvqEvent::Pair {
            correct: j,
            incorrect: k,
            d_correct: dj,
            d_incorrect: dk,
            dfdg,
        };
        // The new λ (if any) waits in `s.lambda` until both prototypes have
        // moved: the weighted step uses the λ the distances were taken with,
        // as the supervised learner does.
        let new_lambda = self.adapt_relevance(s, event, th);
        let (mut fj, mut fk) = self.params.ss_glvq_factor.rates(dj, dk, phi_j, phi_k);
        if sigmoid == GlvqSigmoid::Steep10Unsquared {
            // Its factors divide by (d_j + d_k), not (d_j + d_k)².
            fj *= dj + dk;
            fk *= dj + dk;
        }
        let (to_j, to_k) = (alpha * dfdg * fj, -alpha * dfdg * fk);
        let cb = self.input.codebook_mut();
        // Under the Euclidean metric (no adapting rule, λ = 1) the weighted
        // step is the plain one.
        if self.params.glvq_gradient == GlvqGradient::RelevanceWeighted && self.relevance.adapts() {
            cb.move_towards_weighted(j, &s.input.scaled, to_j);
            cb.move_towards_weighted(k, &s.input.scaled, to_k);
        } else {
            cb.move_towards(j, &s.input.scaled, to_j);
            cb.move_towards(k, &s.input.scaled, to_k);
        }
        if new_lambda {
            cb.set_relevances_unchecked(&s.lambda);
        }
    }

    /// Runs the relevance rule on this step's event; returns whether new
    /// weights are waiting in `s.lambda` (the caller installs them).
    fn adapt_relevance(&mut self, s: &mut Scratch, event: LvqEvent, th: Thresholds) -> bool {
        let judge = PhiJudge {
            hebbian: &self.hebbian,
            sqrt_q: &s.sqrt_q,
            th,
        };
        let ctx = RelevanceContext {
            step: self.step,
            sample: &s.input.scaled,
            prototypes: self.input.codebook().prototypes(),
            dim: self.input.codebook().dim(),
            relevances: self.input.codebook().relevances(),
            distances: &s.input.distances,
            event,
            judge: &judge,
        };
        apply_update(&mut self.relevance, &ctx, &mut s.lambda)
    }

    /// Checks that a deserialised learner is consistent with its parameters.
    pub(crate) fn validate(&self) -> Result<()> {
        self.params
            .check()
            .map_err(|e| LearnerError::Load(format!("invalid parameters: {e}")))?;
        for (view, p, name) in [
            (&self.input, &self.params.input, "input"),
            (&self.output, &self.params.output, "output"),
        ] {
            let cb = view.codebook();
            cb.validate(name)?;
            if cb.dim() != p.dim
                || cb.lattice().rows() != p.rows
                || cb.lattice().cols() != p.cols
                || view.scaler().dim() != p.dim
            {
                return Err(LearnerError::Load(format!("{name} view does not match its parameters")));
            }
        }
        let mv = self.output.codebook().len();
        if self.out_window.len() != mv || self.out_previous.len() != mv {
            return Err(LearnerError::Load(
                "output win windows do not match the output codebook".into(),
            ));
        }
        self.hebbian
            .check_shape(self.input.codebook().len(), self.output.codebook().len())
            .map_err(|e| LearnerError::Load(format!("Hebbian map: {e}")))
    }

    /// Replaces the input view's metric weights `λ` (e.g. relevances found
    /// by a rule at classification time).
    pub fn set_input_relevances(&mut self, lambda: &[f64]) -> Result<()> {
        self.input.codebook_mut().set_relevances(lambda)
    }

    /// Replaces the output view's metric weights `λ`.
    pub fn set_output_relevances(&mut self, lambda: &[f64]) -> Result<()> {
        self.output.codebook_mut().set_relevances(lambda)
    }

    /// Replaces the meta-clustering's parameters (Sec. 4.2.2.1), which only
    /// classification reads: a trained model can be classified again with,
    /// say, another [`crate::meta::KSelection`]. The parameters are checked
    /// first ([`MetaClusterParams::check`]) and left unchanged on an error.
    pub fn set_meta_params(&mut self, meta: MetaClusterParams) -> Result<()> {
        meta.check()?;
        self.params.meta = meta;
        Ok(())
    }

    /// The seed of the meta-clustering run for the current model state:
    /// derived from the learner's seed and its step, so classifying never
    /// changes the learner and the same model always clusters the same way.
    pub(crate) fn meta_seed(&self) -> u64 {
        self.params.seed ^ self.step.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17)
    }
}

/// Correctness of input prototypes from their `φ` (Sec. 5.3.1).
struct PhiJudge<'a> {
    hebbian: &'a HebbianMap,
    sqrt_q: &'a [f64],
    th: Thresholds,
}

impl Judge for PhiJudge<'_> {
    fn verdict(&self, i: usize) -> Option<bool> {
        let d = self.hebbian.hellinger(i, self.sqrt_q)?;
        if d < self.th.lower {
            Some(true)
        } else if d > self.th.upper {
            Some(false)
        } else {
            None
        }
    }
}

impl<R: RelevanceRule> std::fmt::Display for SelfSupervisedLearner<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.notation())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classify::ClassifierParams;
    use crate::scaling::MinMaxScaler;
    use crate::synthetic::three_class_dual_view;
    use crate::view::Scaling;

    fn trained(kind: LearnerKind, seed: u64, epochs: usize) -> SelfSupervisedLearner {
        let data = three_class_dual_view(3);
        let mut p = LearnerParams::thesis(kind, 13, 13, (epochs * data.len()) as u64);
        p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
        p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
        p.seed = seed;
        let mut l = SelfSupervisedLearner::new(p).unwrap();
        for _ in 0..epochs {
            for i in 0..data.len() {
                l.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
            }
        }
        l
    }

    #[test]
    fn notation_follows_the_thesis() {
        let n = |k| {
            SelfSupervisedLearner::new(LearnerParams::thesis(k, 2, 2, 10))
                .unwrap()
                .to_string()
        };
        assert_eq!(n(LearnerKind::SomSom), "SOM ⇔ SOM");
        assert_eq!(n(LearnerKind::SsSom), "(SOM → SOM) ⇔ SOM");
        assert_eq!(n(LearnerKind::SsLvq), "(SOM → LVQ1) ⇔ SOM");
        assert_eq!(n(LearnerKind::SsGlvq), "(SOM → GLVQ) ⇔ SOM");
    }

    #[test]
    fn kinds_parse_from_names_and_notation() {
        for (s, k) in [
            ("SSLVQ", LearnerKind::SsLvq),
            ("(SOM → LVQ1) ⇔ SOM", LearnerKind::SsLvq),
            ("(som->glvq)<=>som", LearnerKind::SsGlvq),
            ("SOM<=>SOM", LearnerKind::SomSom),
            ("sssom", LearnerKind::SsSom),
        ] {
            assert_eq!(s.parse::<LearnerKind>().unwrap(), k, "{s}");
        }
        let e = "LVQ9".parse::<LearnerKind>().unwrap_err().to_string();
        assert!(e.contains("SSLVQ"), "{e}");
    }

    #[test]
    fn invalid_parameters_are_named() {
        let base = LearnerParams::thesis(LearnerKind::SsLvq, 3, 2, 100);
        type Mutation = Box<dyn Fn(&mut LearnerParams)>;
        let cases: Vec<(Mutation, &str)> = vec![
            (Box::new(|p| p.output.rows = 0), "output.rows"),
            (Box::new(|p| p.input.dim = 0), "input.dim"),
            (
                Box::new(|p| p.first_phase.alpha = Schedule::Constant(1.5)),
                "first_phase.alpha",
            ),
            (
                Box::new(|p| p.second_phase.as_mut().unwrap().1.radius = Schedule::Constant(-1.0)),
                "second_phase.radius",
            ),
            (
                Box::new(|p| p.output_alpha = Schedule::linear(0.2, 0.0, 0)),
                "output_alpha",
            ),
            (Box::new(|p| p.glvq_steepness = 0.0), "glvq_steepness"),
            (Box::new(|p| p.meta.max_k = 1), "max_k"),
            (Box::new(|p| p.input.init_high = p.input.init_low), "input.init_low"),
            (
                Box::new(|p| p.output.scaling = Scaling::Online { width: 0.0 }),
                "output.scaling",
            ),
            (
                Box::new(|p| {
                    p.second_phase.as_mut().unwrap().0 = PhaseSwitch::AtFraction {
                        fraction: 1.5,
                        planned: 10,
                    }
                }),
                "second_phase.switch.fraction",
            ),
        ];
        for (mutate, name) in cases {
            let mut p = base.clone();
            mutate(&mut p);
            let e = SelfSupervisedLearner::new(p).unwrap_err();
            assert!(matches!(&e, LearnerError::InvalidParameter { .. }), "{e}");
            assert!(e.to_string().contains(name), "{e} should name {name}");
        }
    }

    #[test]
    fn bad_samples_are_errors_and_change_nothing() {
        let mut l = SelfSupervisedLearner::new(LearnerParams::thesis(LearnerKind::SsLvq, 3, 2, 100)).unwrap();
        let before = serde_json::to_string(&l).unwrap();
        assert!(matches!(
            l.partial_fit(&[0.1, 0.2], &[0.1, 0.2]),
            Err(LearnerError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            l.partial_fit(&[0.1, 0.2, 0.3], &[0.1]),
            Err(LearnerError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            l.partial_fit(&[f64::NAN; 3], &[0.1, 0.2]),
            Err(LearnerError::AllMissing { .. })
        ));
        assert!(matches!(
            l.partial_fit(&[0.1, f64::INFINITY, 0.3], &[0.1, 0.2]),
            Err(LearnerError::NonFinite { .. })
        ));
        assert_eq!(before, serde_json::to_string(&l).unwrap());
        assert_eq!(l.step(), 0);
    }

    #[test]
    fn same_seed_same_model_bit_for_bit() {
        for kind in LearnerKind::ALL {
            let a = serde_json::to_string(&trained(kind, 5, 2)).unwrap();
            let b = serde_json::to_string(&trained(kind, 5, 2)).unwrap();
            assert_eq!(a, b, "{kind:?}");
            let c = serde_json::to_string(&trained(kind, 6, 2)).unwrap();
            assert_ne!(a, c, "{kind:?}: another seed gives another model");
        }
    }

    #[test]
    fn phases_switch_where_planned() {
        let mut p = LearnerParams::thesis(LearnerKind::SsGlvq, 2, 2, 40);
        p = p.with_switch(PhaseSwitch::AtSample(10));
        let mut l = SelfSupervisedLearner::new(p).unwrap();
        let mut rules = Vec::new();
        for i in 0..20 {
            let v = (i % 4) as f64 / 4.0;
            rules.push(l.partial_fit(&[v, 1.0 - v], &[v, v]).unwrap().rule);
        }
        assert!(rules[..10].iter().all(|&r| r == InputRule::Som));
        assert!(rules[10..].iter().all(|&r| r == InputRule::Glvq));
        assert_eq!(l.switch_at(), Some(10));
        assert_eq!(l.params().first_phase.alpha, Schedule::linear(0.2, 0.0, 10));
    }

    #[test]
    fn lvq_phase_computes_hellinger_and_moves_prototypes() {
        let l = trained(LearnerKind::SsLvq, 1, 2);
        assert!(l.hellinger_stats().count() > 50, "{:?}", l.hellinger_stats());
        let m = l.hellinger_stats().mean();
        assert!((0.0..=1.0).contains(&m));
        // the SOM-only learner never computes φ
        assert_eq!(trained(LearnerKind::SsSom, 1, 2).hellinger_stats().count(), 0);

        // One more epoch in the LVQ1 phase, step by step: each step moves
        // the input BMU alone, by exactly ±α(x − w) (Eq. 4.48), attracting
        // it when d < m − s and repelling it when d ≥ m + s.
        let data = three_class_dual_view(3);
        let mut l = l;
        let scaler = MinMaxScaler::fit(&data.inputs).unwrap();
        let (mut attracted, mut repelled, mut still) = (0, 0, 0);
        for i in 0..data.len() {
            let before = l.input().codebook().prototypes().to_vec();
            let th = l.hellinger_stats().thresholds();
            let (phase, tp) = l.phase_at(l.step());
            assert_eq!(phase.rule, InputRule::Lvq1);
            let alpha = phase.alpha.at(tp);
            let r = l.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
            let after = l.input().codebook().prototypes();
            let xs = scaler.transform(&data.inputs[i]);
            let dim = xs.len();
            for j in 0..after.len() / dim {
                if j != r.input_bmu {
                    assert_eq!(&after[j * dim..(j + 1) * dim], &before[j * dim..(j + 1) * dim]);
                }
            }
            let b = r.input_bmu;
            let moved: Vec<f64> = (0..dim).map(|c| after[b * dim + c] - before[b * dim + c]).collect();
            let toward: Vec<f64> = (0..dim).map(|c| alpha * (xs[c] - before[b * dim + c])).collect();
            // The thresholds in force are those after this step's d is pushed.
            let d = r.hellinger.unwrap();
            let th_now = l.hellinger_stats().thresholds().or(th).unwrap();
            let sign = if d < th_now.lower {
                attracted += 1;
                1.0
            } else if d >= th_now.upper {
                repelled += 1;
                -1.0
            } else {
                still += 1;
                0.0
            };
            for c in 0..dim {
                assert!((moved[c] - sign * toward[c]).abs() < 1e-12, "sample {i}, component {c}");
            }
        }
        assert!(
            attracted > 0 && repelled > 0 && still > 0,
            "{attracted} / {repelled} / {still}"
        );
    }

    #[test]
    fn missing_features_never_reach_the_prototypes() {
        let data = three_class_dual_view(2);
        let mut p = LearnerParams::thesis(LearnerKind::SsGlvq, 13, 13, 198);
        p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
        p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
        let mut l = SelfSupervisedLearner::new(p).unwrap();
        let column = |v: &[f64], c: usize| -> Vec<f64> { v.iter().skip(c).step_by(13).copied().collect() };
        let mut moved_known = 0;
        for e in 0..2 {
            for i in 0..data.len() {
                let mut x = data.inputs[i].clone();
                let (mx, my) = ((i + e) % 13, i % 13);
                x[mx] = f64::NAN;
                let mut y = data.outputs[i].clone();
                y[my] = f64::NAN;
                let (wi, wo) = (
                    l.input().codebook().prototypes().to_vec(),
                    l.output().codebook().prototypes().to_vec(),
                );
                l.partial_fit(&x, &y).unwrap();
                let (ai, ao) = (l.input().codebook().prototypes(), l.output().codebook().prototypes());
                assert_eq!(column(ai, mx), column(&wi, mx), "input component {mx} at sample {i}");
                assert_eq!(column(ao, my), column(&wo, my), "output component {my} at sample {i}");
                let other = (mx + 1) % 13;
                moved_known += usize::from(column(ai, other) != column(&wi, other));
            }
        }
        assert!(moved_known > 100, "known components moved in only {moved_known} steps");
        assert!(l.input().codebook().prototypes().iter().all(|v| v.is_finite()));
        assert!(l.output().codebook().prototypes().iter().all(|v| v.is_finite()));
        let c = l.classifier(ClassifierParams::default()).unwrap();
        let mut x = data.inputs[0].clone();
        x[0] = f64::NAN;
        assert!(c.predict(&x).is_ok());
    }

    #[test]
    fn bmu_count_hebbian_variant_counts() {
        let mut p = LearnerParams::thesis(LearnerKind::SsSom, 2, 2, 10);
        p.hebbian = HebbianRule::BmuCount;
        let mut l = SelfSupervisedLearner::new(p).unwrap();
        for _ in 0..5 {
            l.partial_fit(&[0.1, 0.1], &[0.9, 0.9]).unwrap();
        }
        let total: f64 = (0..l.hebbian().rows()).map(|i| l.hebbian().row_sum(i)).sum();
        assert_eq!(total, 5.0);
    }

    #[test]
    fn regression_answers_in_output_units() {
        let data = three_class_dual_view(4);
        let l = trained(LearnerKind::SsSom, 2, 2);
        let y = l.regress(&data.inputs[40]).unwrap().expect("trained BMU");
        assert_eq!(y.len(), 13);
        // class 1's output centre is (0.25, 0.25) in feature units
        assert!((y[0] - 0.25).abs() < 0.2 && (y[1] - 0.25).abs() < 0.2, "{:?}", &y[..2]);
    }
}
