//! The learner grid of Sec. 7.2.3 in the thesis's notation: the
//! self-supervised learners `(SOM → X) ⇔ SOM` with and without training-time
//! relevance, and the fully-supervised learners trained on the input view
//! with ground-truth labels.
//!
//! Every learner is scored in four [`Variant`]s: as trained, with prototype
//! culling (PC), with FC1 relevance at classification (FRC), and with both.
//! PC and FRC act only at classification time, so one trained model gives
//! all four.

use afford_learner::codebook::{weighted_sq_distance, Codebook};
use afford_learner::lattice::{Lattice, LatticeShape};
use afford_learner::learner::{
    canonical_notation, LearnerKind as SsKind, LearnerParams, PhaseSwitch, SelfSupervisedLearner,
};
use afford_learner::lvq::{balanced_labels, GlvqGradient, GlvqSigmoid, LvqParams, LvqRule, SupervisedLvq};
use afford_learner::scaling::MinMaxScaler;
use afford_learner::schedule::Schedule;
use afford_learner::view::Scaling;
use afford_relevance::any::AnyRule;
use afford_relevance::fc1::Fc1;
use afford_relevance::fc2::Fc2;
use afford_relevance::fisher::{fisher_scores, normalise, WeightedPrototypes};
use afford_relevance::grlvq::Grlvq;
use afford_relevance::rlvq::Rlvq;
use afford_relevance::srng::{Srng, SrngParams};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{ExperimentError, Result};
use crate::protocol::LearnerKind as SupKind;

/// Training-time relevance of a self-supervised learner's input view
/// (Sec. 5.3.1): the rule adapts `λ` during the self-supervised phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SsRelevance {
    /// `λ` stays Euclidean.
    None,
    /// RLVQ (Eq. 5.1) on `(SOM → LVQ1) ⇔ SOM`: `(SOM → RLVQ1) ⇔ SOM`.
    Rlvq,
    /// GRLVQ (Eqs. 5.2–5.3) on `(SOM → GLVQ) ⇔ SOM`: `(SOM → GRLVQ) ⇔ SOM`.
    Grlvq,
    /// Self-supervised FC2 (Sec. 5.3.1): `(SOM → FC2LVQ1) ⇔ SOM`, `(SOM → FC2GLVQ) ⇔ SOM`.
    Fc2,
}

impl SsRelevance {
    /// The rule for an input view of `prototypes` prototypes and `dim`
    /// features: RLVQ and GRLVQ with the learning rate `beta`, FC2 (which
    /// takes none), or [`AnyRule::None`].
    pub fn rule(self, beta: f64, prototypes: usize, dim: usize) -> AnyRule {
        match self {
            SsRelevance::None => AnyRule::None,
            SsRelevance::Rlvq => AnyRule::Rlvq(Rlvq { beta }),
            SsRelevance::Grlvq => AnyRule::Grlvq(Grlvq { beta }),
            SsRelevance::Fc2 => AnyRule::Fc2(Fc2::self_supervised(prototypes, dim)),
        }
    }

    /// Whether the rule has a learning rate β (RLVQ, GRLVQ).
    pub fn takes_beta(self) -> bool {
        matches!(self, SsRelevance::Rlvq | SsRelevance::Grlvq)
    }
}

/// One learner of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GridLearner {
    /// A self-supervised (or unsupervised multi-view) learner: the input
    /// view never sees a label.
    SelfSupervised {
        /// The base learner.
        kind: SsKind,
        /// Training-time relevance of the input view.
        relevance: SsRelevance,
    },
    /// A fully-supervised learner on the input view (labels in training).
    Supervised(SupKind),
}

impl GridLearner {
    /// The self-supervised learners of Sec. 7.2.3.1, in the thesis's order.
    pub const SELF_SUPERVISED: [GridLearner; 8] = [
        GridLearner::ss(SsKind::SomSom, SsRelevance::None),
        GridLearner::ss(SsKind::SsSom, SsRelevance::None),
        GridLearner::ss(SsKind::SsLvq, SsRelevance::None),
        GridLearner::ss(SsKind::SsGlvq, SsRelevance::None),
        GridLearner::ss(SsKind::SsLvq, SsRelevance::Rlvq),
        GridLearner::ss(SsKind::SsGlvq, SsRelevance::Grlvq),
        GridLearner::ss(SsKind::SsLvq, SsRelevance::Fc2),
        GridLearner::ss(SsKind::SsGlvq, SsRelevance::Fc2),
    ];

    /// The fully-supervised learners of Sec. 7.2.3.
    pub const SUPERVISED: [GridLearner; 8] = [
        GridLearner::Supervised(SupKind::Lvq1),
        GridLearner::Supervised(SupKind::Glvq),
        GridLearner::Supervised(SupKind::Rlvq1),
        GridLearner::Supervised(SupKind::Grlvq),
        GridLearner::Supervised(SupKind::Fc2Lvq1),
        GridLearner::Supervised(SupKind::Fc2Glvq),
        GridLearner::Supervised(SupKind::Fc1Glvq),
        GridLearner::Supervised(SupKind::Srng),
    ];

    const fn ss(kind: SsKind, relevance: SsRelevance) -> GridLearner {
        GridLearner::SelfSupervised { kind, relevance }
    }

    /// Checks that the relevance rule fits the base learner (RLVQ on LVQ1,
    /// GRLVQ on GLVQ, FC2 on either, none on the SOM-only learners).
    pub fn check(&self) -> Result<()> {
        if let GridLearner::SelfSupervised { kind, relevance } = *self {
            let ok = match relevance {
                SsRelevance::None => true,
                SsRelevance::Rlvq => kind == SsKind::SsLvq,
                SsRelevance::Grlvq => kind == SsKind::SsGlvq,
                SsRelevance::Fc2 => matches!(kind, SsKind::SsLvq | SsKind::SsGlvq),
            };
            if !ok {
                return Err(ExperimentError::Usage(format!(
                    "relevance {relevance:?} does not apply to {}",
                    kind.short_name()
                )));
            }
        }
        Ok(())
    }

    /// Whether the learner is self-supervised (scored for class discovery too).
    pub fn is_self_supervised(&self) -> bool {
        matches!(self, GridLearner::SelfSupervised { .. })
    }

    /// The input view's second-phase rule name (`LVQ1`, `RLVQ1`, `FC2GLVQ`, …).
    fn second_phase(kind: SsKind, relevance: SsRelevance) -> &'static str {
        match (kind, relevance) {
            (SsKind::SomSom, _) => "SOM",
            (SsKind::SsSom, _) => "SOM",
            (SsKind::SsLvq, SsRelevance::Rlvq) => "RLVQ1",
            (SsKind::SsLvq, SsRelevance::Fc2) => "FC2LVQ1",
            (SsKind::SsLvq, _) => "LVQ1",
            (SsKind::SsGlvq, SsRelevance::Grlvq) => "GRLVQ",
            (SsKind::SsGlvq, SsRelevance::Fc2) => "FC2GLVQ",
            (SsKind::SsGlvq, _) => "GLVQ",
        }
    }

    /// The thesis's notation: `(SOM → FC2GLVQ) ⇔ SOM`, `SOM ⇔ SOM`, `GRLVQ`.
    pub fn notation(&self) -> String {
        match *self {
            GridLearner::SelfSupervised {
                kind: SsKind::SomSom, ..
            } => "SOM ⇔ SOM".into(),
            GridLearner::SelfSupervised { kind, relevance } => {
                format!("(SOM → {}) ⇔ SOM", Self::second_phase(kind, relevance))
            }
            GridLearner::Supervised(k) => k.name().into(),
        }
    }

    /// The short name: `SOM⇔SOM`, `SSSOM`, `SSLVQ`, `SSGLVQ`, `SSRLVQ1`,
    /// `SSGRLVQ`, `SSFC2LVQ1`, `SSFC2GLVQ`, or the supervised learner's name.
    /// ASCII except for `SOM⇔SOM`; file names use [`Self::slug`].
    pub fn short_name(&self) -> String {
        match *self {
            GridLearner::SelfSupervised {
                kind,
                relevance: SsRelevance::None,
            } => kind.short_name().into(),
            GridLearner::SelfSupervised { kind, relevance } => format!("SS{}", Self::second_phase(kind, relevance)),
            GridLearner::Supervised(k) => k.name().into(),
        }
    }

    /// A lower-case ASCII name for files: `somsom`, `sslvq`, `fc2glvq`.
    pub fn slug(&self) -> String {
        self.short_name().replace('⇔', "").to_ascii_lowercase()
    }

    /// Parses a short name or the thesis's notation (Unicode or ASCII
    /// arrows, any case and spacing): `SSGLVQ`, `(SOM->FC2GLVQ)<=>SOM`,
    /// `SOM ⇔ SOM`, `GRLVQ`.
    pub fn parse(name: &str) -> Result<GridLearner> {
        if let Ok(kind) = name.parse::<SsKind>() {
            return Ok(GridLearner::ss(kind, SsRelevance::None));
        }
        let t = canonical_notation(name);
        for l in Self::SELF_SUPERVISED {
            if t == canonical_notation(&l.notation()) || t == l.short_name() {
                return Ok(l);
            }
        }
        if let Ok(k) = SupKind::parse(name) {
            return Ok(GridLearner::Supervised(k));
        }
        let known: Vec<String> = Self::SELF_SUPERVISED
            .iter()
            .chain(&Self::SUPERVISED)
            .map(|l| l.short_name())
            .collect();
        Err(ExperimentError::Usage(format!(
            "unknown learner `{}`; known: {} (or the thesis's notation, e.g. `(SOM → LVQ1) ⇔ SOM`)",
            name.trim(),
            known.join(", ")
        )))
    }

    /// Parses a comma-separated list; `self-supervised`, `supervised` and
    /// `all` expand to the grid's groups.
    pub fn parse_list(list: &str) -> Result<Vec<GridLearner>> {
        let mut out = Vec::new();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item.to_ascii_lowercase().as_str() {
                "self-supervised" => out.extend(Self::SELF_SUPERVISED),
                "supervised" => out.extend(Self::SUPERVISED),
                "all" => {
                    out.extend(Self::SELF_SUPERVISED);
                    out.extend(Self::SUPERVISED);
                }
                _ => out.push(Self::parse(item)?),
            }
        }
        if out.is_empty() {
            return Err(ExperimentError::Usage("no learner given".into()));
        }
        let mut seen = Vec::new();
        out.retain(|l| {
            let new = !seen.contains(l);
            seen.push(*l);
            new
        });
        Ok(out)
    }
}

impl std::fmt::Display for GridLearner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.notation())
    }
}

/// A classification-time option set: prototype culling (PC, Sec. 4.2.2.4)
/// and FC1 relevance at classification (FRC, Sec. 5.3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Variant {
    /// Prototype culling.
    pub pc: bool,
    /// FC1 at classification time.
    pub frc: bool,
}

impl Variant {
    /// The four variants in the order of the thesis's legends.
    pub const ALL: [Variant; 4] = [
        Variant { pc: false, frc: false },
        Variant { pc: true, frc: false },
        Variant { pc: false, frc: true },
        Variant { pc: true, frc: true },
    ];

    /// ``, ` PC`, ` FRC`, ` PC+FRC` — appended to a learner's name.
    pub fn suffix(&self) -> &'static str {
        match (self.pc, self.frc) {
            (false, false) => "",
            (true, false) => " PC",
            (false, true) => " FRC",
            (true, true) => " PC+FRC",
        }
    }

    /// Position in [`Variant::ALL`].
    pub fn index(&self) -> usize {
        self.pc as usize + 2 * self.frc as usize
    }
}

/// Learning rates and the phase switch of one experiment (Secs. 7.2.3.1–7.2.3.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rates {
    /// Phase switch of the self-supervised learners, as a fraction of the run.
    pub switch: f64,
    /// `None`: the schedules of Sec. 7.2.3.1 ([`LearnerParams::thesis`]).
    /// `Some(α)`: Sec. 7.2.3.2 — constant `α` for the SOM updates of both
    /// views and for the self-supervised update.
    pub constant: Option<f64>,
    /// Constant learning rate of the fully-supervised learners (0.1).
    pub supervised_alpha: f64,
    /// RLVQ / GRLVQ / SRNG relevance learning rate `β` (0.1).
    pub beta: f64,
}

impl Rates {
    /// Sec. 7.2.3.1 with the switch at `switch` of the run.
    pub fn three_class(switch: f64) -> Rates {
        Rates {
            switch,
            constant: None,
            supervised_alpha: 0.1,
            beta: 0.1,
        }
    }

    /// Sec. 7.2.3.2: constant `alpha` everywhere, switch at `switch`.
    pub fn five_class(alpha: f64, switch: f64) -> Rates {
        Rates {
            switch,
            constant: Some(alpha),
            supervised_alpha: alpha,
            beta: 0.1,
        }
    }

    /// Rejects rates outside their domains, naming the field.
    pub fn check(&self) -> Result<()> {
        let bad = |field, value, range| Err(ExperimentError::BadRate { field, value, range });
        if !(self.switch > 0.0 && self.switch < 1.0) {
            return bad("switch", self.switch, "in (0, 1)");
        }
        if let Some(a) = self.constant {
            if !(a > 0.0 && a <= 1.0) {
                return bad("alpha", a, "in (0, 1]");
            }
        }
        if !(self.supervised_alpha > 0.0 && self.supervised_alpha <= 1.0) {
            return bad("supervised alpha", self.supervised_alpha, "in (0, 1]");
        }
        if !(self.beta > 0.0 && self.beta.is_finite()) {
            return bad("beta", self.beta, "positive");
        }
        Ok(())
    }
}

/// What a learner is built from in one (trial, fold).
pub(crate) struct BuildSpec<'a> {
    pub rates: Rates,
    pub planned: u64,
    pub seed: u64,
    pub classes: usize,
    pub train_inputs: &'a [Vec<f64>],
    pub train_outputs: &'a [Vec<f64>],
    pub output_relevance_every: Option<u64>,
    pub glvq_gradient: GlvqGradient,
    pub glvq_sigmoid: GlvqSigmoid,
    pub edge_votes: afford_learner::meta::EdgeVotes,
}

/// A trained model of the grid.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Model {
    SelfSupervised(SelfSupervisedLearner<AnyRule>),
    Lvq {
        lvq: SupervisedLvq<AnyRule>,
        scaler: MinMaxScaler,
    },
    Srng {
        srng: Srng,
        scaler: MinMaxScaler,
        correct_wins: Vec<u64>,
    },
}

/// The thesis's 7×7 hexagonal sheet.
fn thesis_lattice() -> Result<Lattice> {
    Ok(Lattice::new(7, 7, LatticeShape::Hexagonal)?)
}

impl GridLearner {
    pub(crate) fn build(&self, spec: &BuildSpec<'_>) -> Result<Model> {
        self.check()?;
        let din = spec.train_inputs.first().map_or(0, Vec::len);
        let dout = spec.train_outputs.first().map_or(0, Vec::len);
        let input_scaler = MinMaxScaler::fit(spec.train_inputs)?;
        match *self {
            GridLearner::SelfSupervised { kind, relevance } => {
                let mut p = LearnerParams::thesis(kind, din, dout, spec.planned);
                if kind != SsKind::SomSom {
                    p = p.with_switch(PhaseSwitch::AtFraction {
                        fraction: spec.rates.switch,
                        planned: spec.planned,
                    });
                }
                if let Some(a) = spec.rates.constant {
                    p.first_phase.alpha = Schedule::Constant(a);
                    if let Some((_, second)) = p.second_phase.as_mut() {
                        second.alpha = Schedule::Constant(a);
                    }
                    p.output_alpha = Schedule::Constant(a);
                }
                if let Some(every) = spec.output_relevance_every {
                    p = p.with_output_relevance(every);
                }
                p.input.scaling = Scaling::MinMax(input_scaler);
                p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(spec.train_outputs)?);
                p.seed = spec.seed;
                p.glvq_gradient = spec.glvq_gradient;
                p.glvq_sigmoid = spec.glvq_sigmoid;
                p.meta.edge_votes = spec.edge_votes;
                let m = p.input.rows * p.input.cols;
                let rule = relevance.rule(spec.rates.beta, m, din);
                Ok(Model::SelfSupervised(SelfSupervisedLearner::with_relevance(p, rule)?))
            }
            GridLearner::Supervised(k) => {
                let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
                let codebook = Codebook::random_uniform(thesis_lattice()?, din, 0.0, 1.0, &mut rng)?;
                let labels = balanced_labels(codebook.len(), spec.classes);
                let alpha = Schedule::Constant(spec.rates.supervised_alpha);
                let lvq1 = LvqParams {
                    rule: LvqRule::Lvq1,
                    alpha,
                };
                let glvq = LvqParams {
                    rule: LvqRule::Glvq {
                        steepness: 1.0,
                        gradient: spec.glvq_gradient,
                        sigmoid: spec.glvq_sigmoid,
                    },
                    alpha,
                };
                let beta = spec.rates.beta;
                let (params, rule) = match k {
                    SupKind::Lvq1 => (lvq1, AnyRule::None),
                    SupKind::Rlvq1 => (lvq1, AnyRule::Rlvq(Rlvq { beta })),
                    SupKind::Fc1Lvq1 => (lvq1, AnyRule::Fc1(Fc1::new(labels.clone()))),
                    SupKind::Fc2Lvq1 => (lvq1, AnyRule::Fc2(Fc2::supervised(labels.clone()))),
                    SupKind::Glvq => (glvq, AnyRule::None),
                    SupKind::Grlvq => (glvq, AnyRule::Grlvq(Grlvq { beta })),
                    SupKind::Fc1Glvq => (glvq, AnyRule::Fc1(Fc1::new(labels.clone()))),
                    SupKind::Fc2Glvq => (glvq, AnyRule::Fc2(Fc2::supervised(labels.clone()))),
                    SupKind::Srng => {
                        let per_class = labels.len().div_ceil(spec.classes.max(1));
                        let params = SrngParams {
                            alpha_plus: spec.rates.supervised_alpha,
                            alpha_minus: spec.rates.supervised_alpha / 2.0,
                            beta,
                            ..SrngParams::annealed(per_class, spec.planned)
                        };
                        let srng = Srng::new(codebook.prototypes().to_vec(), din, labels, params)
                            .map_err(|e| ExperimentError::Usage(format!("SRNG: {e}")))?;
                        let m = srng.labels().len();
                        return Ok(Model::Srng {
                            srng,
                            scaler: input_scaler,
                            correct_wins: vec![0; m],
                        });
                    }
                };
                Ok(Model::Lvq {
                    lvq: SupervisedLvq::with_relevance(codebook, labels, params, rule)?,
                    scaler: input_scaler,
                })
            }
        }
    }
}

/// One classification-time score of a model on a test fold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Class discovery (self-supervised learners only).
    pub discovery: Option<f64>,
    /// Class prediction (Sec. 7.2.2 with notes.md for self-supervised
    /// learners; accuracy on the input view for supervised ones).
    pub prediction: f64,
    /// Number of discovered classes (self-supervised learners only).
    pub k_star: Option<usize>,
}

/// A test fold and the training outputs and labels that label the clusters.
pub(crate) struct TestSet<'a> {
    pub train_outputs: &'a [Vec<f64>],
    pub train_labels: &'a [usize],
    pub inputs: &'a [Vec<f64>],
    pub outputs: &'a [Vec<f64>],
    pub labels: &'a [usize],
}

/// FC1 over labelled prototypes weighted by their correct wins (Sec. 5.3.2
/// with notes.md): the FRC of a fully-supervised learner. Prototypes that
/// never won a sample of their class are left out (they are the ones PC culls).
fn supervised_frc(prototypes: &[f64], dim: usize, labels: &[usize], wins: &[u64], classes: usize) -> Vec<f64> {
    let cls: Vec<Option<usize>> = labels.iter().zip(wins).map(|(&l, &w)| (w > 0).then_some(l)).collect();
    let weights: Vec<f64> = wins.iter().map(|&w| w as f64).collect();
    let mut priors = vec![0.0; classes];
    for (c, w) in cls.iter().zip(&weights) {
        if let Some(c) = c {
            priors[*c] += w;
        }
    }
    normalise(&fisher_scores(&WeightedPrototypes {
        prototypes,
        dim,
        classes: &cls,
        weights: &weights,
        priors: &priors,
    }))
}

fn nearest(prototypes: &[f64], dim: usize, lambda: &[f64], x: &[f64], keep: impl Fn(usize) -> bool) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for i in 0..prototypes.len() / dim {
        if keep(i) {
            let d = weighted_sq_distance(x, &prototypes[i * dim..(i + 1) * dim], lambda);
            if best.is_none_or(|(_, b)| d < b) {
                best = Some((i, d));
            }
        }
    }
    best.map(|b| b.0)
}

impl Model {
    /// One online update; `y` is the output-view sample and `label` the
    /// ground truth, given only to fully-supervised learners.
    pub(crate) fn partial_fit(&mut self, x: &[f64], y: &[f64], label: usize) -> Result<()> {
        match self {
            Model::SelfSupervised(l) => {
                l.partial_fit(x, y)?;
            }
            Model::Lvq { lvq, scaler } => lvq.partial_fit(&scaler.transform(x), label)?,
            Model::Srng {
                srng,
                scaler,
                correct_wins,
            } => {
                let xs = scaler.transform(x);
                let labels = srng.labels();
                if let Some(j) = nearest(srng.prototypes(), srng.dim(), srng.relevances(), &xs, |i| {
                    labels[i] == label
                }) {
                    let overall = nearest(srng.prototypes(), srng.dim(), srng.relevances(), &xs, |_| true);
                    if overall == Some(j) {
                        correct_wins[j] += 1;
                    }
                }
                srng.partial_fit(&xs, label)
                    .map_err(|e| ExperimentError::Usage(format!("SRNG: {e}")))?;
            }
        }
        Ok(())
    }

    /// The input view's training-time relevances, normalised to sum 1
    /// (uniform for learners without a rule).
    pub(crate) fn training_relevances(&self) -> Vec<f64> {
        match self {
            Model::SelfSupervised(l) => normalise(l.input().codebook().relevances()),
            Model::Lvq { lvq, .. } => normalise(lvq.codebook().relevances()),
            Model::Srng { srng, .. } => normalise(srng.relevances()),
        }
    }

    /// The output view's Sec. 5.3.2.1 relevance (prototypes weighted by
    /// their wins), for self-supervised learners; empty for the others.
    pub(crate) fn output_relevances(&self) -> Vec<f64> {
        match self {
            Model::SelfSupervised(l) => {
                let cb = l.output().codebook();
                let w: Vec<f64> = cb.wins().iter().map(|&w| w as f64).collect();
                let w = if w.iter().sum::<f64>() > 0.0 {
                    w
                } else {
                    vec![1.0; cb.len()]
                };
                afford_relevance::output_view::histogram_relevance(
                    cb.prototypes(),
                    cb.dim(),
                    &w,
                    &afford_relevance::output_view::THESIS_BINS,
                )
            }
            _ => Vec::new(),
        }
    }

    /// Scores the four [`Variant`]s on a test fold, and returns the FRC weights.
    pub(crate) fn score(&self, test: &TestSet<'_>, classes: usize) -> Result<([Score; 4], Vec<f64>)> {
        match self {
            Model::SelfSupervised(l) => {
                let base = l.classifier(afford_learner::classify::ClassifierParams::default())?;
                let lambda = afford_learner::frc::frc_relevances(&base);
                let mut out = [Score {
                    discovery: None,
                    prediction: 0.0,
                    k_star: None,
                }; 4];
                for v in Variant::ALL {
                    let mut c = base.clone();
                    c.set_culling(v.pc);
                    if v.frc {
                        c.set_input_relevances(&lambda)?;
                    }
                    let s = afford_learner::evaluation::score(
                        &c,
                        test.train_outputs,
                        test.train_labels,
                        test.inputs,
                        test.outputs,
                        test.labels,
                    )?;
                    out[v.index()] = Score {
                        discovery: Some(s.discovery),
                        prediction: s.prediction,
                        k_star: Some(s.k_star),
                    };
                }
                Ok((out, lambda))
            }
            Model::Lvq { lvq, scaler } => {
                let cb = lvq.codebook();
                let model = Labelled {
                    prototypes: cb.prototypes(),
                    dim: cb.dim(),
                    labels: lvq.labels(),
                    relevances: cb.relevances(),
                    correct_wins: lvq.correct_wins(),
                };
                Ok(model.score(scaler, test, classes))
            }
            Model::Srng {
                srng,
                scaler,
                correct_wins,
            } => {
                let model = Labelled {
                    prototypes: srng.prototypes(),
                    dim: srng.dim(),
                    labels: srng.labels(),
                    relevances: srng.relevances(),
                    correct_wins,
                };
                Ok(model.score(scaler, test, classes))
            }
        }
    }
}

/// A fully-supervised learner's prototypes, labels, metric and correct-win
/// counts: all that PC and FRC need.
struct Labelled<'a> {
    prototypes: &'a [f64],
    dim: usize,
    labels: &'a [usize],
    relevances: &'a [f64],
    correct_wins: &'a [u64],
}

impl Labelled<'_> {
    /// Accuracy on the test fold in the four [`Variant`]s, and the FRC weights.
    fn score(&self, scaler: &MinMaxScaler, test: &TestSet<'_>, classes: usize) -> ([Score; 4], Vec<f64>) {
        let lambda = supervised_frc(self.prototypes, self.dim, self.labels, self.correct_wins, classes);
        let any_won = self.correct_wins.iter().any(|&w| w > 0);
        let scaled: Vec<Vec<f64>> = test.inputs.iter().map(|x| scaler.transform(x)).collect();
        let out = Variant::ALL.map(|v| {
            let metric: &[f64] = if v.frc { &lambda } else { self.relevances };
            let correct = scaled
                .iter()
                .zip(test.labels)
                .filter(|(xs, &t)| {
                    let keep = |i: usize| !v.pc || !any_won || self.correct_wins[i] > 0;
                    nearest(self.prototypes, self.dim, metric, xs, keep).map(|j| self.labels[j]) == Some(t)
                })
                .count();
            Score {
                discovery: None,
                prediction: correct as f64 / test.inputs.len().max(1) as f64,
                k_star: None,
            }
        });
        (out, lambda)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_the_parser() {
        for l in GridLearner::SELF_SUPERVISED.iter().chain(&GridLearner::SUPERVISED) {
            assert_eq!(GridLearner::parse(&l.notation()).unwrap(), *l, "{}", l.notation());
            assert_eq!(GridLearner::parse(&l.short_name()).unwrap(), *l, "{}", l.short_name());
        }
        assert_eq!(
            GridLearner::parse("(som->fc2glvq)<=>som").unwrap(),
            GridLearner::ss(SsKind::SsGlvq, SsRelevance::Fc2)
        );
        assert_eq!(GridLearner::SELF_SUPERVISED[5].notation(), "(SOM → GRLVQ) ⇔ SOM");
        assert_eq!(GridLearner::SELF_SUPERVISED[0].slug(), "somsom");
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let e = GridLearner::parse("SSXYZ").unwrap_err().to_string();
        assert!(
            e.contains("SSXYZ") && e.contains("SSFC2GLVQ") && e.contains("SRNG"),
            "{e}"
        );
        assert_eq!(GridLearner::parse_list("self-supervised, LVQ1").unwrap().len(), 9);
        assert!(GridLearner::parse_list(" , ").is_err());
    }

    #[test]
    fn mismatched_relevance_is_rejected() {
        let bad = GridLearner::ss(SsKind::SsSom, SsRelevance::Rlvq);
        assert!(bad.check().is_err());
        assert!(GridLearner::ss(SsKind::SsGlvq, SsRelevance::Rlvq).check().is_err());
    }

    #[test]
    fn variants_index_in_order() {
        for (i, v) in Variant::ALL.iter().enumerate() {
            assert_eq!(v.index(), i);
        }
        assert_eq!(Variant::ALL[3].suffix(), " PC+FRC");
    }

    #[test]
    fn rates_are_checked() {
        assert!(Rates::three_class(0.5).check().is_ok());
        assert!(Rates::three_class(1.0)
            .check()
            .unwrap_err()
            .to_string()
            .contains("switch"));
        assert!(Rates::five_class(0.0, 0.1)
            .check()
            .unwrap_err()
            .to_string()
            .contains("alpha"));
    }
}
