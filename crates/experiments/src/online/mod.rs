//! The online evaluation of self-supervised learners on dual-view data
//! (Sec. 7.2.2): k-fold cross-validation over several trials, and at
//! regular intervals during training, on the held-out fold,
//!
//! - **class discovery**: the share of test samples whose output-view
//!   sample falls in an output meta-cluster labelled with its ground truth
//!   (each cluster takes the label most frequent among the training samples
//!   it holds), and
//! - **class prediction**: the share predicted right by Algorithm 4 from the
//!   input view, counted only when the predicted cluster is the output
//!   sample's cluster *and* carries its ground truth (notes.md). For a
//!   fully-supervised learner it is the plain accuracy of its input-view
//!   prediction.
//!
//! Ground truth is never given to a self-supervised learner in training;
//! fully-supervised learners get the labels of the input view only.
//!
//! ## Choices the thesis leaves open
//!
//! - **Folds** are stratified; the training samples are shuffled anew every
//!   epoch. In a given (trial, fold) every learner sees the same sample order
//!   and draws its random prototypes from the same seed, so curves are paired.
//! - **Scaling**: min–max, fitted on the training folds only.
//! - **Initialisation**: uniform in `[0, 1)` of the scaled space ("random
//!   initialisation", Sec. 7.2.4.2); supervised codebooks are the same 7×7
//!   sheet with labels dealt in turn ([`afford_learner::lvq::balanced_labels`]).
//! - **Checkpoints**: every [`OnlineProtocol::every`] samples up to the
//!   shortest fold's run, and at the end of each run (folds may differ by a
//!   sample, so the last point is "end of training").
//! - **Classification**: [`afford_learner::classify::ClassifierParams::default`]
//!   for the self-supervised learners (meta-clustering the output prototypes
//!   that hold at least an average share of the data, on the Sec. 5.3.2.1
//!   relevant features; `docs/kstar.md`), with and without PC and FRC.
//! - **Output-view relevance feedback** ([`OnlineProtocol::output_relevance_every`])
//!   is on by default, as in `afford learn`; `None` gives the thesis's
//!   fixed output metric.

mod data;
mod figures;
mod grid;
mod run;

pub use data::{DualView, Groups};
pub use figures::{check_findings, write_figures, FigureSet, Finding};
pub use grid::{GridLearner, Rates, Score, SsRelevance, Variant};
pub use run::{append_line, end_table, run_and_write, Preset, Written};

use std::sync::Mutex;

use afford_learner::lvq::{GlvqGradient, GlvqSigmoid};
use indicatif::ProgressBar;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cv::{complement, derive_seed, stratified_kfold};
use crate::error::{ExperimentError, Result};
use crate::reproduce::write_file;
use grid::{BuildSpec, TestSet};

/// How a learner grid is evaluated online.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnlineProtocol {
    /// Cross-validation folds (10 in Sec. 7.2.2).
    pub folds: usize,
    /// Independent trials (re-drawn folds, orders and initial prototypes).
    pub trials: usize,
    /// Passes over the training folds.
    pub epochs: usize,
    /// Samples between two evaluations.
    pub every: u64,
    /// Learning rates and the phase switch.
    pub rates: Rates,
    /// Samples between refreshes of the output-view relevance fed back into
    /// training (`LearnerParams::with_output_relevance`); `None` keeps the
    /// thesis's fixed output metric.
    pub output_relevance_every: Option<u64>,
    /// The prototype step of the GLVQ learners under an adapting metric
    /// (supervised GRLVQ, FC1GLVQ, FC2GLVQ; self-supervised GLVQ with GRLVQ
    /// or FC2).
    #[serde(default)]
    pub glvq_gradient: GlvqGradient,
    /// The GLVQ sigmoid of the supervised GLVQs and the self-supervised
    /// GLVQ ([`GlvqSigmoid`]).
    #[serde(default)]
    pub glvq_sigmoid: GlvqSigmoid,
    /// Leave-one-group-out instead of stratified k-fold: each fold tests on
    /// all samples of one group of [`DualView::groups`] (one object: the
    /// LOOOCV of Sec. 7.3.2) and trains on the others; `folds` is then unused.
    #[serde(default)]
    pub leave_one_group_out: bool,
    /// Whether the meta-clustering counts validity-index votes for the top
    /// of its range (`afford_learner::meta::EdgeVotes`; default: ignore them).
    #[serde(default = "edge_votes_default")]
    pub edge_votes: afford_learner::meta::EdgeVotes,
    /// Seed of every random draw.
    pub seed: u64,
}

fn edge_votes_default() -> afford_learner::meta::EdgeVotes {
    afford_learner::meta::MetaClusterParams::default().edge_votes
}

impl OnlineProtocol {
    /// Rejects settings out of their domains, naming the option.
    pub fn check(&self, data: &DualView) -> Result<()> {
        data.check()?;
        self.rates.check()?;
        if self.leave_one_group_out {
            match &data.groups {
                Some(g) if g.names.len() >= 2 => {}
                _ => {
                    return Err(ExperimentError::Usage(format!(
                        "{}: leave-one-group-out needs samples of at least two groups (objects)",
                        data.name
                    )))
                }
            }
        } else if self.folds < 2 {
            return Err(ExperimentError::Usage(format!(
                "folds = {}: needs at least 2",
                self.folds
            )));
        }
        for (name, v) in [
            ("trials", self.trials as u64),
            ("epochs", self.epochs as u64),
            ("every", self.every),
        ] {
            if v == 0 {
                return Err(ExperimentError::Usage(format!("{name} = 0: must be at least 1")));
            }
        }
        if self.output_relevance_every == Some(0) {
            return Err(ExperimentError::Usage(
                "output relevance refresh interval must be at least 1".into(),
            ));
        }
        for (c, &n) in data.class_counts().iter().enumerate() {
            if !self.leave_one_group_out && n < self.folds {
                return Err(ExperimentError::TooFewSamples {
                    class: data.class_names[c].clone(),
                    count: n,
                    folds: self.folds,
                });
            }
        }
        Ok(())
    }
}

/// The scores of one learner in one (trial, fold) at every checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The learner's notation.
    pub learner: String,
    /// Trial index.
    pub trial: usize,
    /// Fold index.
    pub fold: usize,
    /// Samples seen at each checkpoint.
    pub steps: Vec<u64>,
    /// Scores per checkpoint, indexed by [`Variant::index`].
    pub scores: Vec<[Score; 4]>,
    /// Input-view training-time relevances at the end (sum 1).
    pub training_relevances: Vec<f64>,
    /// FRC weights at the end (sum 1).
    pub frc_relevances: Vec<f64>,
    /// Output-view relevance at the end (Sec. 5.3.2.1, sum 1; empty for
    /// fully-supervised learners).
    #[serde(default)]
    pub output_relevances: Vec<f64>,
}

/// Mean and sample standard deviation over runs at each checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Learner notation plus the variant suffix, e.g. `(SOM → GLVQ) ⇔ SOM PC+FRC`.
    pub name: String,
    /// The learner.
    pub learner: GridLearner,
    /// The variant.
    pub variant: Variant,
    /// Mean samples seen at each checkpoint.
    pub steps: Vec<f64>,
    /// Mean class discovery (empty for supervised learners).
    pub discovery_mean: Vec<f64>,
    /// Standard deviation of class discovery.
    pub discovery_std: Vec<f64>,
    /// Mean class prediction.
    pub prediction_mean: Vec<f64>,
    /// Standard deviation of class prediction.
    pub prediction_std: Vec<f64>,
    /// Mean `k*` (empty for supervised learners).
    pub k_star_mean: Vec<f64>,
}

/// Everything an online evaluation measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnlineResult {
    /// The dataset's name.
    pub dataset: String,
    /// The protocol.
    pub protocol: OnlineProtocol,
    /// Input feature names.
    pub input_names: Vec<String>,
    /// Mean training samples per run (the x-axis's end).
    pub mean_run_length: f64,
    /// Mean sample at which the self-supervised learners switch phase.
    pub switch_at: f64,
    /// One curve per learner and variant.
    pub curves: Vec<Curve>,
    /// Mean end-of-training relevances per learner: (notation, training λ, FRC λ).
    pub relevances: Vec<(String, Vec<f64>, Vec<f64>)>,
    /// Output feature names.
    #[serde(default)]
    pub output_names: Vec<String>,
    /// Mean end-of-training output-view relevance (Sec. 5.3.2.1) per
    /// self-supervised learner: (notation, λ).
    #[serde(default)]
    pub output_relevances: Vec<(String, Vec<f64>)>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl OnlineResult {
    /// The curve of `learner` in `variant`.
    pub fn curve(&self, learner: GridLearner, variant: Variant) -> Option<&Curve> {
        self.curves
            .iter()
            .find(|c| c.learner == learner && c.variant == variant)
    }
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, s)
}

struct Fold {
    train: Vec<usize>,
    test: Vec<usize>,
}

/// One learner in one (trial, fold).
fn run_one(
    data: &DualView,
    learner: GridLearner,
    protocol: &OnlineProtocol,
    trial: usize,
    fold_index: usize,
    fold: &Fold,
    checkpoints: &[u64],
) -> Result<RunResult> {
    let pick = |idx: &[usize], v: &[Vec<f64>]| idx.iter().map(|&i| v[i].clone()).collect::<Vec<_>>();
    let train_inputs = pick(&fold.train, &data.inputs);
    let train_outputs = pick(&fold.train, &data.outputs);
    let train_labels: Vec<usize> = fold.train.iter().map(|&i| data.labels[i]).collect();
    let test_inputs = pick(&fold.test, &data.inputs);
    let test_outputs = pick(&fold.test, &data.outputs);
    let test_labels: Vec<usize> = fold.test.iter().map(|&i| data.labels[i]).collect();
    let n = fold.train.len();
    let planned = (n * protocol.epochs) as u64;
    let classes = data.class_names.len();
    let path = [trial as u64, fold_index as u64];
    let mut model = learner.build(&BuildSpec {
        rates: protocol.rates,
        planned,
        seed: derive_seed(protocol.seed, &[path[0], path[1], 1]),
        classes,
        train_inputs: &train_inputs,
        train_outputs: &train_outputs,
        output_relevance_every: protocol.output_relevance_every,
        glvq_gradient: protocol.glvq_gradient,
        glvq_sigmoid: protocol.glvq_sigmoid,
        edge_votes: protocol.edge_votes,
    })?;
    let test = TestSet {
        train_outputs: &train_outputs,
        train_labels: &train_labels,
        inputs: &test_inputs,
        outputs: &test_outputs,
        labels: &test_labels,
    };
    let mut steps = Vec::new();
    let mut scores = Vec::new();
    let mut frc = Vec::new();
    let mut next = checkpoints.iter().copied().filter(|&c| c < planned).peekable();
    let mut order: Vec<usize> = (0..n).collect();
    let mut t = 0u64;
    for epoch in 0..protocol.epochs {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(protocol.seed, &[path[0], path[1], 2, epoch as u64]));
        order.shuffle(&mut rng);
        for &i in &order {
            model.partial_fit(&train_inputs[i], &train_outputs[i], train_labels[i])?;
            t += 1;
            if next.peek() == Some(&t) || t == planned {
                next.next();
                let (s, lambda) = model.score(&test, classes)?;
                steps.push(t);
                scores.push(s);
                frc = lambda;
            }
        }
    }
    Ok(RunResult {
        learner: learner.notation(),
        trial,
        fold: fold_index,
        steps,
        scores,
        training_relevances: model.training_relevances(),
        frc_relevances: frc,
        output_relevances: model.output_relevances(),
    })
}

/// Runs every learner of `learners` over `protocol.trials` × `protocol.folds`
/// runs in parallel (rayon) and aggregates the curves. `on_run` is called as
/// each run finishes (from worker threads, in completion order), so a caller
/// can write results as they arrive; the returned aggregate is the same for
/// any thread count.
///
/// ```
/// use afford_experiments::online::{evaluate_online, DualView, GridLearner, OnlineProtocol, Rates, Variant};
/// let data = DualView::three_class(0);
/// let protocol = OnlineProtocol { folds: 3, trials: 1, epochs: 2, every: 22, rates: Rates::three_class(0.5),
///                                 output_relevance_every: Some(66),
///                                 glvq_gradient: afford_learner::lvq::GlvqGradient::RelevanceWeighted,
///                                 glvq_sigmoid: afford_learner::lvq::GlvqSigmoid::PhaseTime,
///                                 leave_one_group_out: false,
///                                 edge_votes: afford_learner::meta::EdgeVotes::Ignore, seed: 1 };
/// let learners = [GridLearner::parse("SSSOM").unwrap(), GridLearner::parse("LVQ1").unwrap()];
/// let r = evaluate_online(&data, &learners, &protocol, &indicatif::ProgressBar::hidden(), &|_| {}).unwrap();
/// let c = r.curve(learners[0], Variant::ALL[0]).unwrap();
/// assert_eq!(c.steps.len(), c.prediction_mean.len());
/// assert!(c.discovery_mean.last().unwrap() > &0.5);
/// ```
pub fn evaluate_online(
    data: &DualView,
    learners: &[GridLearner],
    protocol: &OnlineProtocol,
    progress: &ProgressBar,
    on_run: &(dyn Fn(&RunResult) + Sync),
) -> Result<OnlineResult> {
    protocol.check(data)?;
    for l in learners {
        l.check()?;
    }
    if learners.is_empty() {
        return Err(ExperimentError::Usage("no learner given".into()));
    }
    let start = std::time::Instant::now();
    let mut folds = Vec::new();
    for trial in 0..protocol.trials {
        let tests = match (&data.groups, protocol.leave_one_group_out) {
            (Some(g), true) => (0..g.names.len())
                .map(|k| (0..data.len()).filter(|&i| g.of[i] == k).collect::<Vec<_>>())
                .filter(|t| !t.is_empty())
                .collect(),
            _ => stratified_kfold(
                &data.labels,
                &data.class_names,
                protocol.folds,
                derive_seed(protocol.seed, &[trial as u64, 0]),
            )?,
        };
        for (f, test) in tests.into_iter().enumerate() {
            folds.push((
                trial,
                f,
                Fold {
                    train: complement(data.len(), &test),
                    test,
                },
            ));
        }
    }
    let shortest = folds.iter().map(|(_, _, f)| f.train.len()).min().unwrap_or(0) as u64 * protocol.epochs as u64;
    let checkpoints: Vec<u64> = (1..)
        .map(|i| i * protocol.every)
        .take_while(|&c| c < shortest)
        .collect();
    let jobs: Vec<(usize, usize)> = (0..folds.len())
        .flat_map(|f| (0..learners.len()).map(move |l| (f, l)))
        .collect();
    progress.set_length(jobs.len() as u64);
    let on_run = Mutex::new(on_run);
    let results: Vec<RunResult> = jobs
        .par_iter()
        .map(|&(f, l)| {
            let (trial, fi, fold) = &folds[f];
            let r = run_one(data, learners[l], protocol, *trial, *fi, fold, &checkpoints)?;
            (on_run.lock().expect("result writer"))(&r);
            progress.inc(1);
            Ok(r)
        })
        .collect::<Result<_>>()?;

    let points = checkpoints.len() + 1;
    let mut curves = Vec::new();
    let mut relevances = Vec::new();
    let mut output_relevances = Vec::new();
    for (li, &learner) in learners.iter().enumerate() {
        let runs: Vec<&RunResult> = results.iter().skip(li).step_by(learners.len()).collect();
        for v in Variant::ALL {
            let mut c = Curve {
                name: format!("{}{}", learner.notation(), v.suffix()),
                learner,
                variant: v,
                steps: Vec::new(),
                discovery_mean: Vec::new(),
                discovery_std: Vec::new(),
                prediction_mean: Vec::new(),
                prediction_std: Vec::new(),
                k_star_mean: Vec::new(),
            };
            for p in 0..points {
                // The last point of every run is its end of training.
                let at = |r: &RunResult| if p + 1 == points { r.scores.len() - 1 } else { p };
                let steps: Vec<f64> = runs.iter().map(|r| r.steps[at(r)] as f64).collect();
                let s: Vec<Score> = runs.iter().map(|r| r.scores[at(r)][v.index()]).collect();
                c.steps.push(mean_std(&steps).0);
                let (m, sd) = mean_std(&s.iter().map(|s| s.prediction).collect::<Vec<_>>());
                c.prediction_mean.push(m);
                c.prediction_std.push(sd);
                if learner.is_self_supervised() {
                    let d: Vec<f64> = s.iter().filter_map(|s| s.discovery).collect();
                    let (m, sd) = mean_std(&d);
                    c.discovery_mean.push(m);
                    c.discovery_std.push(sd);
                    let k: Vec<f64> = s.iter().filter_map(|s| s.k_star.map(|k| k as f64)).collect();
                    c.k_star_mean.push(mean_std(&k).0);
                }
            }
            curves.push(c);
        }
        let dim = runs[0].training_relevances.len();
        let avg = |f: &dyn Fn(&RunResult) -> &Vec<f64>| -> Vec<f64> {
            (0..dim)
                .map(|l| runs.iter().map(|r| f(r).get(l).copied().unwrap_or(0.0)).sum::<f64>() / runs.len() as f64)
                .collect()
        };
        relevances.push((
            learner.notation(),
            avg(&|r| &r.training_relevances),
            avg(&|r| &r.frc_relevances),
        ));
        if learner.is_self_supervised() {
            let dout = data.output_names.len();
            let out: Vec<f64> = (0..dout)
                .map(|l| {
                    runs.iter()
                        .map(|r| r.output_relevances.get(l).copied().unwrap_or(0.0))
                        .sum::<f64>()
                        / runs.len() as f64
                })
                .collect();
            output_relevances.push((learner.notation(), out));
        }
    }
    let mean_len =
        folds.iter().map(|(_, _, f)| f.train.len() as f64).sum::<f64>() / folds.len() as f64 * protocol.epochs as f64;
    Ok(OnlineResult {
        dataset: data.name.clone(),
        protocol: protocol.clone(),
        input_names: data.input_names.clone(),
        mean_run_length: mean_len,
        switch_at: mean_len * protocol.rates.switch,
        curves,
        relevances,
        output_names: data.output_names.clone(),
        output_relevances,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Writes the curves as CSV: one row per (curve, checkpoint) with
/// `learner,variant,step,discovery_mean,discovery_std,prediction_mean,prediction_std,k_star_mean`
/// (discovery and `k*` empty for supervised learners).
pub fn write_curves_csv(path: &std::path::Path, result: &OnlineResult) -> Result<()> {
    use std::fmt::Write as _;
    let mut s =
        String::from("learner,variant,step,discovery_mean,discovery_std,prediction_mean,prediction_std,k_star_mean\n");
    for c in &result.curves {
        let variant = match c.variant.suffix().trim() {
            "" => "plain",
            v => v,
        };
        for p in 0..c.steps.len() {
            let opt = |v: &Vec<f64>| v.get(p).map_or(String::new(), |x| format!("{x:.6}"));
            let _ = writeln!(
                s,
                "\"{}\",{},{:.1},{},{},{:.6},{:.6},{}",
                c.learner.notation(),
                variant,
                c.steps[p],
                opt(&c.discovery_mean),
                opt(&c.discovery_std),
                c.prediction_mean[p],
                c.prediction_std[p],
                opt(&c.k_star_mean)
            );
        }
    }
    write_file(path, &s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_protocol() -> OnlineProtocol {
        OnlineProtocol {
            folds: 3,
            trials: 1,
            epochs: 2,
            every: 20,
            rates: Rates::three_class(0.5),
            output_relevance_every: Some(66),
            glvq_gradient: GlvqGradient::default(),
            glvq_sigmoid: GlvqSigmoid::default(),
            leave_one_group_out: false,
            edge_votes: afford_learner::meta::EdgeVotes::Ignore,
            seed: 4,
        }
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let data = DualView::three_class(2);
        let learners = GridLearner::parse_list("SSLVQ,GLVQ,SRNG").unwrap();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                evaluate_online(&data, &learners, &small_protocol(), &ProgressBar::hidden(), &|_| {}).unwrap()
            })
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.curves, b.curves);
        assert_eq!(a.relevances, b.relevances);
    }

    #[test]
    fn curves_have_one_point_per_checkpoint_and_supervised_learners_no_discovery() {
        let data = DualView::three_class(2);
        let learners = GridLearner::parse_list("SSSOM,LVQ1").unwrap();
        let seen = std::sync::atomic::AtomicUsize::new(0);
        let r = evaluate_online(&data, &learners, &small_protocol(), &ProgressBar::hidden(), &|_| {
            seen.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(seen.into_inner(), 6, "one callback per learner and fold");
        assert_eq!(r.curves.len(), 8);
        // 66 training samples × 2 epochs: checkpoints 20, 40, …, 120 and the end.
        let c = r.curve(learners[0], Variant::ALL[0]).unwrap();
        assert_eq!(c.steps, vec![20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 132.0]);
        let sup = r.curve(learners[1], Variant::ALL[3]).unwrap();
        assert!(sup.discovery_mean.is_empty() && sup.k_star_mean.is_empty());
        assert_eq!(sup.prediction_mean.len(), 7);
        for c in &r.curves {
            assert!(c.prediction_mean.iter().all(|p| (0.0..=1.0).contains(p)), "{}", c.name);
        }
        let (_, train, frc) = &r.relevances[0];
        assert!((train.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!((frc.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn bad_protocols_are_rejected_by_name() {
        let data = DualView::three_class(2);
        let l = [GridLearner::parse("SSSOM").unwrap()];
        let mut p = small_protocol();
        p.folds = 40;
        let e = evaluate_online(&data, &l, &p, &ProgressBar::hidden(), &|_| {}).unwrap_err();
        assert!(e.to_string().contains("40-fold"), "{e}");
        p.folds = 3;
        p.every = 0;
        assert!(evaluate_online(&data, &l, &p, &ProgressBar::hidden(), &|_| {}).is_err());
    }
}
