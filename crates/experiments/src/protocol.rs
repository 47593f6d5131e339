//! The supervised relevance-determination protocol of Sec. 7.1: the
//! learners of Table 7.2 behind one small trait, the four training regimes
//! of Sec. 7.1.3, and repeated stratified 10-fold cross-validation run in
//! parallel.
//!
//! ## Choices the thesis leaves open
//!
//! - **Prototypes per class.** 10 prototypes are shared among the classes
//!   as evenly as possible ([`balanced_labels`]): with `C` classes, each
//!   class gets `⌊10/C⌋` and the first `10 mod C` classes (in sorted order
//!   of their names) one more — 4/3/3 for three classes, 5/5 for two,
//!   3/3/2/2 for four.
//! - **Random initialisation** draws every prototype component uniformly in
//!   `[0, 1)`, the range of the scaled training data ("random values for
//!   each prototype dimension scaled within the data range", Sec. 7.1.2).
//! - **Class-cluster-mean initialisation** runs k-means within each class's
//!   training samples with that class's number of prototypes
//!   ([`class_mean_prototypes`]).
//! - **Learning rates** are constant over training (α, and β for RLVQ and
//!   GRLVQ), as Sec. 7.1.3 states them; GLVQ's sigmoid steepness is 1.
//! - **Sample order.** The training samples are shuffled anew before every
//!   epoch. Every learner sees the same initial prototypes and the same
//!   sample orders in a given (trial, fold), so the columns of a row are
//!   paired comparisons.
//! - **Scaling.** Min–max, fitted on the training folds only.
//! - **Scores.** The accuracy on the test fold; a cell's mean and sample
//!   standard deviation are over all folds of all trials.

use afford_learner::codebook::Codebook;
use afford_learner::lattice::{Lattice, LatticeShape};
use afford_learner::lvq::{
    balanced_labels, class_mean_prototypes, GlvqGradient, GlvqSigmoid, LvqParams, LvqRule, SupervisedLvq,
};
use afford_learner::relevance::RelevanceRule;
use afford_learner::schedule::Schedule;
use afford_relevance::fc1::Fc1;
use afford_relevance::fc2::Fc2;
use afford_relevance::grlvq::Grlvq;
use afford_relevance::rlvq::Rlvq;
use afford_relevance::srng::{Srng, SrngParams};
use indicatif::ProgressBar;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cv::{check_stratifiable, complement, derive_seed, stratified_kfold, ScaledFold};
use crate::dataset::Dataset;
use crate::error::{ExperimentError, Result};

/// A classifier trained online, one labelled sample at a time, whose
/// metric may carry feature-relevance weights.
pub trait OnlineClassifier: Send {
    /// One online update with the labelled sample `(x, y)`.
    fn partial_fit(&mut self, x: &[f64], y: usize) -> Result<()>;
    /// The predicted class of `x`.
    fn predict(&self, x: &[f64]) -> Result<usize>;
    /// The current feature-relevance weights (uniform for learners without
    /// relevance determination).
    fn relevances(&self) -> Vec<f64>;
    /// How many prototypes lie outside the range of `train` by more than
    /// half of it in some feature ([`afford_learner::codebook::Codebook::outside_of`]):
    /// the sign of prototypes pushed out of the data.
    fn prototypes_outside(&self, train: &[Vec<f64>]) -> usize;
}

impl<R: RelevanceRule> OnlineClassifier for SupervisedLvq<R> {
    fn partial_fit(&mut self, x: &[f64], y: usize) -> Result<()> {
        Ok(SupervisedLvq::partial_fit(self, x, y)?)
    }

    fn predict(&self, x: &[f64]) -> Result<usize> {
        Ok(SupervisedLvq::predict(self, x)?)
    }

    /// The metric's weights normalised to sum 1 (a learner without a
    /// relevance rule uses the plain Euclidean `λ_l = 1`: uniform weights).
    fn relevances(&self) -> Vec<f64> {
        afford_relevance::fisher::normalise(self.codebook().relevances())
    }

    fn prototypes_outside(&self, train: &[Vec<f64>]) -> usize {
        self.codebook().outside_of(train, 0.5).len()
    }
}

impl OnlineClassifier for Srng {
    fn partial_fit(&mut self, x: &[f64], y: usize) -> Result<()> {
        Srng::partial_fit(self, x, y).map_err(|e| ExperimentError::Usage(format!("SRNG: {e}")))
    }

    fn predict(&self, x: &[f64]) -> Result<usize> {
        Srng::predict(self, x).map_err(|e| ExperimentError::Usage(format!("SRNG: {e}")))
    }

    fn relevances(&self) -> Vec<f64> {
        Srng::relevances(self).to_vec()
    }

    fn prototypes_outside(&self, train: &[Vec<f64>]) -> usize {
        let m = self.labels().len();
        Lattice::new(1, m, LatticeShape::Rectangular)
            .and_then(|l| Codebook::from_prototypes(l, self.dim(), self.prototypes().to_vec()))
            .map_or(0, |cb| cb.outside_of(train, 0.5).len())
    }
}

/// The supervised learners of Table 7.2, by their thesis names, and SRNG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum LearnerKind {
    /// LVQ1 (Eq. 4.41).
    Lvq1,
    /// LVQ1 with RLVQ relevances (Eq. 5.1).
    Rlvq1,
    /// LVQ1 with FC1 relevances (Sec. 5.2.1).
    Fc1Lvq1,
    /// LVQ1 with FC2 relevances (Sec. 5.2.2).
    Fc2Lvq1,
    /// GLVQ (Eqs. 4.42–4.46).
    Glvq,
    /// GLVQ with GRLVQ relevances (Eqs. 5.2–5.3).
    Grlvq,
    /// GLVQ with FC1 relevances.
    Fc1Glvq,
    /// GLVQ with FC2 relevances.
    Fc2Glvq,
    /// Supervised relevance neural gas (Hammer, Strickert & Villmann,
    /// 2005), the thesis's relevance baseline of Secs. 7.2–7.3; not a
    /// column of Table 7.2, available to `afford cv`.
    Srng,
}

impl LearnerKind {
    /// The eight columns of Table 7.2, in the thesis's order.
    pub const TABLE_7_2: [LearnerKind; 8] = [
        LearnerKind::Lvq1,
        LearnerKind::Rlvq1,
        LearnerKind::Fc1Lvq1,
        LearnerKind::Fc2Lvq1,
        LearnerKind::Glvq,
        LearnerKind::Grlvq,
        LearnerKind::Fc1Glvq,
        LearnerKind::Fc2Glvq,
    ];

    /// Every learner: Table 7.2's eight and SRNG.
    pub const ALL: [LearnerKind; 9] = [
        LearnerKind::Lvq1,
        LearnerKind::Rlvq1,
        LearnerKind::Fc1Lvq1,
        LearnerKind::Fc2Lvq1,
        LearnerKind::Glvq,
        LearnerKind::Grlvq,
        LearnerKind::Fc1Glvq,
        LearnerKind::Fc2Glvq,
        LearnerKind::Srng,
    ];

    /// The thesis's name, e.g. `FC2GLVQ`.
    pub fn name(&self) -> &'static str {
        match self {
            LearnerKind::Lvq1 => "LVQ1",
            LearnerKind::Rlvq1 => "RLVQ1",
            LearnerKind::Fc1Lvq1 => "FC1LVQ1",
            LearnerKind::Fc2Lvq1 => "FC2LVQ1",
            LearnerKind::Glvq => "GLVQ",
            LearnerKind::Grlvq => "GRLVQ",
            LearnerKind::Fc1Glvq => "FC1GLVQ",
            LearnerKind::Fc2Glvq => "FC2GLVQ",
            LearnerKind::Srng => "SRNG",
        }
    }

    /// Parses a thesis name (case-insensitive).
    pub fn parse(name: &str) -> Result<LearnerKind> {
        let n = name.trim().to_ascii_uppercase();
        Self::ALL.into_iter().find(|k| k.name() == n).ok_or_else(|| {
            ExperimentError::Usage(format!(
                "unknown learner `{}`; known: {}",
                name.trim(),
                Self::ALL.map(|k| k.name()).join(", ")
            ))
        })
    }

    /// Parses a comma-separated list of thesis names.
    pub fn parse_list(list: &str) -> Result<Vec<LearnerKind>> {
        let v: Vec<LearnerKind> = list
            .split(',')
            .filter(|s| !s.trim().is_empty())
            .map(Self::parse)
            .collect::<Result<_>>()?;
        if v.is_empty() {
            return Err(ExperimentError::Usage("no learner given".into()));
        }
        Ok(v)
    }

    /// Whether the learner has a relevance rule (so its final `λ` is worth plotting).
    pub fn has_relevance(&self) -> bool {
        !matches!(self, LearnerKind::Lvq1 | LearnerKind::Glvq)
    }

    /// The learner with the given initial prototypes, their labels, and
    /// learning rates `alpha` (prototypes) and `beta` (RLVQ/GRLVQ/SRNG
    /// weights). `steps` is the planned number of training samples (SRNG
    /// anneals its neighbourhood range over them: `α⁺ = alpha`,
    /// `α⁻ = alpha/2`, `γ` from half the prototypes per class to 0.01,
    /// [`SrngParams::annealed`]). `glvq` is the GLVQ learners' prototype
    /// step ([`GlvqGradient`]; the same for plain GLVQ) and sigmoid
    /// ([`GlvqSigmoid`]).
    pub fn build(
        &self,
        codebook: Codebook,
        labels: Vec<usize>,
        alpha: f64,
        beta: f64,
        steps: u64,
        (gradient, sigmoid): (GlvqGradient, GlvqSigmoid),
    ) -> Result<Box<dyn OnlineClassifier>> {
        let lvq1 = LvqParams {
            rule: LvqRule::Lvq1,
            alpha: Schedule::Constant(alpha),
        };
        let glvq = LvqParams {
            rule: LvqRule::Glvq {
                steepness: 1.0,
                gradient,
                sigmoid,
            },
            alpha: Schedule::Constant(alpha),
        };
        Ok(match self {
            LearnerKind::Lvq1 => Box::new(SupervisedLvq::new(codebook, labels, lvq1)?),
            LearnerKind::Glvq => Box::new(SupervisedLvq::new(codebook, labels, glvq)?),
            LearnerKind::Rlvq1 => Box::new(SupervisedLvq::with_relevance(codebook, labels, lvq1, Rlvq { beta })?),
            LearnerKind::Grlvq => Box::new(SupervisedLvq::with_relevance(codebook, labels, glvq, Grlvq { beta })?),
            LearnerKind::Fc1Lvq1 => {
                let rule = Fc1::new(labels.clone());
                Box::new(SupervisedLvq::with_relevance(codebook, labels, lvq1, rule)?)
            }
            LearnerKind::Fc2Lvq1 => {
                let rule = Fc2::supervised(labels.clone());
                Box::new(SupervisedLvq::with_relevance(codebook, labels, lvq1, rule)?)
            }
            LearnerKind::Fc1Glvq => {
                let rule = Fc1::new(labels.clone());
                Box::new(SupervisedLvq::with_relevance(codebook, labels, glvq, rule)?)
            }
            LearnerKind::Fc2Glvq => {
                let rule = Fc2::supervised(labels.clone());
                Box::new(SupervisedLvq::with_relevance(codebook, labels, glvq, rule)?)
            }
            LearnerKind::Srng => {
                let classes = labels.iter().max().map_or(1, |c| c + 1);
                let per_class = labels.len().div_ceil(classes);
                let params = SrngParams {
                    alpha_plus: alpha,
                    alpha_minus: alpha / 2.0,
                    beta,
                    ..SrngParams::annealed(per_class, steps)
                };
                let dim = codebook.dim();
                let srng = Srng::new(codebook.prototypes().to_vec(), dim, labels, params)
                    .map_err(|e| ExperimentError::Usage(format!("SRNG: {e}")))?;
                Box::new(srng)
            }
        })
    }
}

/// How prototypes are initialised (Sec. 7.1.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Init {
    /// Uniformly at random within the (scaled) data range.
    Random,
    /// At class-cluster means (k-means within each class).
    ClassMeans,
}

/// A training regime of Sec. 7.1.3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Regime {
    /// Short identifier, e.g. `random-1`.
    pub id: String,
    /// The heading of its block in Table 7.2.
    pub title: String,
    /// Prototype initialisation.
    pub init: Init,
    /// Passes over the training folds.
    pub epochs: usize,
    /// Prototype learning rate α.
    pub alpha: f64,
    /// Relevance learning rate β (RLVQ, GRLVQ).
    pub beta: f64,
    /// Trials of k-fold cross-validation.
    pub trials: usize,
}

impl Regime {
    /// The four regimes of Table 7.2, in its order.
    pub fn table_7_2() -> Vec<Regime> {
        let r = |id: &str, title: &str, init, epochs, alpha, beta, trials| Regime {
            id: id.into(),
            title: title.into(),
            init,
            epochs,
            alpha,
            beta,
            trials,
        };
        vec![
            r(
                "random-1",
                "RANDOM INITIALIZATION, ONE EPOCH OF TRAINING",
                Init::Random,
                1,
                0.3,
                0.1,
                20,
            ),
            r(
                "random-300",
                "RANDOM INITIALIZATION, 300 EPOCHS OF TRAINING",
                Init::Random,
                300,
                0.1,
                0.01,
                5,
            ),
            r(
                "means-1",
                "CLASS CLUSTER MEAN INITIALIZATION, ONE EPOCH OF TRAINING",
                Init::ClassMeans,
                1,
                0.3,
                0.1,
                20,
            ),
            r(
                "means-300",
                "CLASS CLUSTER MEAN INITIALIZATION, 300 EPOCHS OF TRAINING",
                Init::ClassMeans,
                300,
                0.1,
                0.01,
                5,
            ),
        ]
    }

    /// Looks a regime of Table 7.2 up by its id.
    pub fn by_id(id: &str) -> Result<Regime> {
        Self::table_7_2().into_iter().find(|r| r.id == id).ok_or_else(|| {
            ExperimentError::Usage(format!(
                "unknown regime `{id}`; known: {}",
                Self::table_7_2()
                    .iter()
                    .map(|r| r.id.clone())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
    }
}

/// Settings shared by every cell of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Protocol {
    /// `k` of k-fold cross-validation (10 in the thesis).
    pub folds: usize,
    /// Number of prototypes (10 in the thesis).
    pub prototypes: usize,
    /// Master seed; every trial and fold derives its own.
    pub seed: u64,
    /// The prototype step of the GLVQ learners with an adaptive metric
    /// (GRLVQ, FC1GLVQ, FC2GLVQ); relevance-weighted by default.
    #[serde(default)]
    pub glvq_gradient: GlvqGradient,
    /// The GLVQ learners' sigmoid; the time-dependent `f_t` by default.
    #[serde(default)]
    pub glvq_sigmoid: GlvqSigmoid,
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol {
            folds: 10,
            prototypes: 10,
            seed: 1,
            glvq_gradient: GlvqGradient::default(),
            glvq_sigmoid: GlvqSigmoid::default(),
        }
    }
}

/// One learner's scores on one dataset under one regime.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// Learner name (thesis notation).
    pub learner: String,
    /// Dataset name.
    pub dataset: String,
    /// Regime id.
    pub regime: String,
    /// Test accuracy of every fold of every trial, trial-major.
    pub accuracies: Vec<f64>,
    /// Mean of `accuracies`.
    pub mean: f64,
    /// Sample standard deviation of `accuracies`.
    pub sd: f64,
    /// Final relevance weights averaged over all folds and trials.
    pub mean_relevances: Vec<f64>,
    /// Folds in which the learner predicted one class for every test
    /// sample although the test fold holds several (a collapsed learner;
    /// [`collapse_warning`]).
    #[serde(default)]
    pub one_class_folds: usize,
    /// Prototypes outside the training data (by more than half its range
    /// in some feature) at the end of training, averaged over the folds.
    #[serde(default)]
    pub mean_prototypes_outside: f64,
}

/// A warning for a cell whose learner collapsed: in at least half of its
/// folds it predicted one class for every test sample. Names the learner,
/// dataset and regime, the number of such folds, the accuracy against the
/// majority rate, and how many prototypes ended outside the data. `None`
/// when the cell is healthy.
///
/// ```
/// use afford_experiments::protocol::{collapse_warning, CellResult};
/// let mut cell = CellResult {
///     learner: "LVQ1".into(), dataset: "six".into(), regime: "random-300".into(),
///     accuracies: vec![0.05; 10], mean: 0.05, sd: 0.0, mean_relevances: vec![],
///     one_class_folds: 10, mean_prototypes_outside: 9.0,
/// };
/// assert!(collapse_warning(&cell).unwrap().contains("10 of 10 folds"));
/// cell.one_class_folds = 2;
/// assert!(collapse_warning(&cell).is_none());
/// ```
pub fn collapse_warning(cell: &CellResult) -> Option<String> {
    let folds = cell.accuracies.len();
    if folds == 0 || 2 * cell.one_class_folds < folds {
        return None;
    }
    Some(format!(
        "warning: {} on {}, {}: in {} of {folds} folds it predicted one class for every test sample \
         (mean accuracy {:.1}%); {:.1} of its prototypes ended outside the training data on average. \
         LVQ1's repulsions with a constant rate can push prototypes out of the data over long runs \
         (docs/results/table-7.2.md, \"Collapsed learners\"); the thesis's rates are kept, so this is reported, not hidden",
        cell.learner,
        cell.dataset,
        cell.regime,
        cell.one_class_folds,
        100.0 * cell.mean,
        cell.mean_prototypes_outside
    ))
}

/// Mean and sample standard deviation (0 for fewer than two values).
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// The fold assignment of every trial: `trials × k` test folds.
pub fn trial_folds(data: &Dataset, protocol: &Protocol, trials: usize) -> Result<Vec<Vec<Vec<usize>>>> {
    check_stratifiable(data, protocol.folds)?;
    (0..trials)
        .map(|t| {
            stratified_kfold(
                &data.labels,
                &data.class_names,
                protocol.folds,
                derive_seed(protocol.seed, &[t as u64]),
            )
        })
        .collect()
}

/// Initial prototypes and labels for one fold.
fn initial_codebook(
    fold: &ScaledFold,
    data: &Dataset,
    m: usize,
    init: Init,
    rng: &mut ChaCha8Rng,
) -> Result<(Codebook, Vec<usize>)> {
    let classes = data.classes();
    let labels = balanced_labels(m, classes);
    match init {
        Init::Random => {
            let lattice = Lattice::new(1, m, LatticeShape::Rectangular)?;
            let dim = fold.train_x[0].len();
            Ok((Codebook::random_uniform(lattice, dim, 0.0, 1.0, rng)?, labels))
        }
        Init::ClassMeans => {
            let mut per_class = vec![0; classes];
            for &l in &labels {
                per_class[l] += 1;
            }
            for (c, &k) in per_class.iter().enumerate() {
                let n = fold.train_y.iter().filter(|&&y| y == c).count();
                if n < k {
                    return Err(ExperimentError::BadDataset {
                        dataset: data.name.clone(),
                        message: format!(
                            "class `{}` has {n} sample(s) in a training fold, fewer than its {k} prototype(s) \
                             for class-cluster-mean initialisation (the {m} prototypes are shared among \
                             {classes} classes); use fewer --prototypes or --folds, or only random-initialisation regimes",
                            data.class_names.get(c).map_or("?", String::as_str)
                        ),
                    });
                }
            }
            Ok(class_mean_prototypes(&fold.train_x, &fold.train_y, &per_class, rng)?)
        }
    }
}

/// One learner's result on one (trial, fold).
struct FoldOutcome {
    accuracy: f64,
    relevances: Vec<f64>,
    one_class: bool,
    outside: usize,
}

/// Trains and tests every learner on one (trial, fold); returns, per
/// learner, the test accuracy, the final relevances and the collapse
/// diagnostics.
fn run_fold(
    data: &Dataset,
    learners: &[LearnerKind],
    regime: &Regime,
    protocol: &Protocol,
    trial: usize,
    test: &[usize],
    fold_index: usize,
) -> Result<Vec<FoldOutcome>> {
    let train = complement(data.len(), test);
    let fold = ScaledFold::new(data, &train, test)?;
    let base = derive_seed(protocol.seed, &[trial as u64, fold_index as u64]);
    let mut init_rng = ChaCha8Rng::seed_from_u64(derive_seed(base, &[1]));
    let (codebook, labels) = initial_codebook(&fold, data, protocol.prototypes, regime.init, &mut init_rng)?;
    let mut out = Vec::with_capacity(learners.len());
    for kind in learners {
        let steps = (regime.epochs * fold.train_x.len()) as u64;
        let mut learner = kind.build(
            codebook.clone(),
            labels.clone(),
            regime.alpha,
            regime.beta,
            steps,
            (protocol.glvq_gradient, protocol.glvq_sigmoid),
        )?;
        let mut order_rng = ChaCha8Rng::seed_from_u64(derive_seed(base, &[2]));
        let mut order: Vec<usize> = (0..fold.train_x.len()).collect();
        for _ in 0..regime.epochs {
            order.shuffle(&mut order_rng);
            for &i in &order {
                learner.partial_fit(&fold.train_x[i], fold.train_y[i])?;
            }
        }
        let mut correct = 0usize;
        let mut predicted = std::collections::BTreeSet::new();
        for (x, &y) in fold.test_x.iter().zip(&fold.test_y) {
            let p = learner.predict(x)?;
            predicted.insert(p);
            if p == y {
                correct += 1;
            }
        }
        let classes_in_test = fold.test_y.iter().collect::<std::collections::BTreeSet<_>>().len();
        out.push(FoldOutcome {
            accuracy: correct as f64 / fold.test_x.len() as f64,
            relevances: learner.relevances(),
            one_class: predicted.len() == 1 && classes_in_test > 1,
            outside: learner.prototypes_outside(&fold.train_x),
        });
    }
    Ok(out)
}

/// Runs `learners` on `data` under `regime`: `regime.trials` trials of
/// stratified `protocol.folds`-fold cross-validation, the (trial, fold)
/// jobs in parallel on rayon's pool. Results do not depend on the number
/// of threads. `progress` advances by `regime.epochs` per finished fold
/// (so that its length can be the total number of epochs to run).
pub fn evaluate(
    data: &Dataset,
    learners: &[LearnerKind],
    regime: &Regime,
    protocol: &Protocol,
    progress: &ProgressBar,
) -> Result<Vec<CellResult>> {
    data.validate()?;
    if regime.trials == 0 || regime.epochs == 0 {
        return Err(ExperimentError::Usage("trials and epochs must be at least 1".into()));
    }
    let folds = trial_folds(data, protocol, regime.trials)?;
    let jobs: Vec<(usize, usize)> = (0..regime.trials)
        .flat_map(|t| (0..protocol.folds).map(move |f| (t, f)))
        .collect();
    let results: Vec<Vec<FoldOutcome>> = jobs
        .par_iter()
        .map(|&(t, f)| {
            let r = run_fold(data, learners, regime, protocol, t, &folds[t][f], f);
            progress.inc(regime.epochs as u64);
            r
        })
        .collect::<Result<_>>()?;
    Ok(learners
        .iter()
        .enumerate()
        .map(|(j, kind)| {
            let accuracies: Vec<f64> = results.iter().map(|r| r[j].accuracy).collect();
            let (mean, sd) = mean_sd(&accuracies);
            let dim = data.dim();
            let mut lambda = vec![0.0; dim];
            for r in &results {
                for (a, b) in lambda.iter_mut().zip(&r[j].relevances) {
                    *a += b / results.len() as f64;
                }
            }
            CellResult {
                learner: kind.name().into(),
                dataset: data.name.clone(),
                regime: regime.id.clone(),
                accuracies,
                mean,
                sd,
                mean_relevances: lambda,
                one_class_folds: results.iter().filter(|r| r[j].one_class).count(),
                mean_prototypes_outside: results.iter().map(|r| r[j].outside as f64).sum::<f64>()
                    / results.len() as f64,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quick(id: &str, trials: usize) -> Regime {
        Regime {
            trials,
            ..Regime::by_id(id).unwrap()
        }
    }

    #[test]
    fn lvq1_and_glvq_learn_iris_from_class_means() {
        let data = Dataset::iris();
        let r = evaluate(
            &data,
            &[LearnerKind::Lvq1, LearnerKind::Glvq],
            &quick("means-1", 1),
            &Protocol::default(),
            &ProgressBar::hidden(),
        )
        .unwrap();
        assert_eq!(r.len(), 2);
        for c in &r {
            assert_eq!(c.accuracies.len(), 10);
            assert!(c.mean > 0.85, "{}: {}", c.learner, c.mean);
            assert!((c.mean_relevances.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        }
    }

    /// Six classes drawn around one centre, none a majority anywhere: every
    /// LVQ1 prototype wins more samples of other classes than of its own,
    /// so its expected step points away from the data, and the farther it
    /// goes the larger its steps (`α(x − w)`): all prototypes escape and the
    /// learner predicts one class for everything. The cell says so; iris,
    /// whose classes each hold a region, does not warn.
    #[test]
    fn collapsed_lvq1_is_reported_and_a_healthy_one_is_not() {
        use rand::Rng;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let sizes = [70, 76, 17, 13, 10, 29];
        let (mut features, mut labels) = (Vec::new(), Vec::new());
        for (c, &n) in sizes.iter().enumerate() {
            for _ in 0..n {
                features.push((0..9).map(|_| 0.5 + rng.random_range(-0.2..0.2)).collect());
                labels.push(c);
            }
        }
        let data = Dataset {
            name: "overlap".into(),
            features,
            labels,
            class_names: (0..6).map(|c| format!("c{c}")).collect(),
            feature_names: (0..9).map(|l| format!("f{l}")).collect(),
        };
        let regime = Regime {
            trials: 1,
            epochs: 30,
            ..Regime::by_id("random-300").unwrap()
        };
        let cells = evaluate(
            &data,
            &[LearnerKind::Lvq1],
            &regime,
            &Protocol::default(),
            &ProgressBar::hidden(),
        )
        .unwrap();
        let cell = &cells[0];
        assert!(2 * cell.one_class_folds >= cell.accuracies.len(), "{cell:?}");
        assert!(cell.mean_prototypes_outside > 5.0, "{cell:?}");
        let w = collapse_warning(cell).expect("a warning");
        assert!(w.contains("LVQ1 on overlap, random-300") && w.contains("folds"), "{w}");
        let iris = evaluate(
            &Dataset::iris(),
            &[LearnerKind::Lvq1],
            &regime,
            &Protocol::default(),
            &ProgressBar::hidden(),
        )
        .unwrap();
        assert_eq!(iris[0].one_class_folds, 0);
        assert!(collapse_warning(&iris[0]).is_none());
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let data = Dataset::sim(2);
        let learners = [LearnerKind::Lvq1, LearnerKind::Rlvq1, LearnerKind::Grlvq];
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                evaluate(
                    &data,
                    &learners,
                    &quick("random-1", 2),
                    &Protocol::default(),
                    &ProgressBar::hidden(),
                )
                .unwrap()
            })
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn names_parse_and_unknown_ones_are_listed() {
        assert_eq!(
            LearnerKind::parse_list("lvq1, FC2GLVQ").unwrap(),
            vec![LearnerKind::Lvq1, LearnerKind::Fc2Glvq]
        );
        let e = LearnerKind::parse("SVMX").unwrap_err().to_string();
        assert!(e.contains("SVMX") && e.contains("GRLVQ"), "{e}");
        assert!(Regime::by_id("random-2").is_err());
        assert_eq!(LearnerKind::parse("srng").unwrap(), LearnerKind::Srng);
        assert_eq!(Regime::table_7_2().len(), 4);
    }

    #[test]
    fn too_few_samples_per_class_is_an_error() {
        let mut data = Dataset::iris();
        data.features.truncate(105); // class 2 keeps 5 samples
        data.labels.truncate(105);
        let e = evaluate(
            &data,
            &[LearnerKind::Lvq1],
            &quick("random-1", 1),
            &Protocol::default(),
            &ProgressBar::hidden(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("has 5 sample") && e.contains("10-fold"), "{e}");
    }

    #[test]
    fn srng_runs_in_the_protocol() {
        let r = evaluate(
            &Dataset::iris(),
            &[LearnerKind::Srng],
            &quick("means-1", 1),
            &Protocol::default(),
            &ProgressBar::hidden(),
        )
        .unwrap();
        assert!(r[0].mean > 0.8, "{}", r[0].mean);
        assert!((r[0].mean_relevances.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn mean_sd_by_hand() {
        let (m, s) = mean_sd(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12 && (s - 1.0).abs() < 1e-12);
    }
}
