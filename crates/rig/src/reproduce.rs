//! The thesis's robot experiments on a recorded campaign: leave-one-object-out
//! cross-validation (LOOOCV, Sec. 7.3.2) of self-supervised and supervised
//! learners over the campaign's dataset, with class discovery and
//! prediction curves over training and input- and output-view relevance.
//!
//! * Katana (Sec. 7.3.3): the two-epoch experiment on X^{a,b} (7.3.3.1),
//!   the follow-up study's one-epoch experiment on X^{a,b} (7.3.3.2) and on
//!   X^b (7.3.3.3), all with the output view Y^{a,d}.
//! * KUKA (Sec. 7.4.2): staged relevance — SSLVQ (FRC) for 10 epochs on
//!   X^c, Y^{c,b}; the output features kept above mean + 1 s.d. of their
//!   relevance (shape-change and motion features apart); again; then the
//!   input features too; then every learner for 50 epochs on what is left.
//!
//! Ground truth labels the classes for scoring on the training objects only:
//! each fold's classes are matched to labels on the trials of the other
//! objects, never the left-out object's own.

use std::path::Path;
use std::sync::Mutex;

use afford_experiments::online::{
    evaluate_online, write_curves_csv, DualView, GridLearner, Groups, OnlineProtocol, OnlineResult, Rates, RunResult,
    Variant,
};
use afford_experiments::plot::{line_bands, relevance_bars, Band};
use afford_learner::lvq::GlvqGradient;
use afford_learner::meta::EdgeVotes;
use afford_relevance::staged::select_above_mean_sd;
use indicatif::ProgressBar;
use serde::Serialize;

use crate::error::{Result, RigError};
use crate::log::Log;
use crate::online::select;

/// One LOOOCV experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Experiment {
    /// File-name tag, e.g. `7.3.3.2`.
    pub tag: String,
    /// What it is, for the report.
    pub title: String,
    /// Input-view features.
    pub input: String,
    /// Output-view features.
    pub output: String,
    /// Passes over the training objects' trials.
    pub epochs: usize,
    /// Learning rates and the phase switch.
    pub rates: Rates,
    /// Independent trials (orders and initial prototypes re-drawn).
    pub trials: usize,
    /// The learners, by short name.
    pub learners: Vec<String>,
}

/// The learners of the follow-up study (Sec. 7.3.3.2), plus SSGLVQ.
pub const KATANA_LEARNERS: [&str; 6] = ["SSSOM", "SSLVQ", "SSGLVQ", "GLVQ", "GRLVQ", "SRNG"];

/// The three experiments of Sec. 7.3.3, with `trials` trials each (10 in the thesis).
pub fn katana_experiments(trials: usize) -> Vec<Experiment> {
    let learners: Vec<String> = KATANA_LEARNERS.iter().map(|s| s.to_string()).collect();
    let follow_up = Rates::five_class(0.1, 0.5);
    vec![
        Experiment {
            tag: "7.3.3.1".into(),
            title: "X^{a,b} → Y^{a,d}, two epochs, the rates of Sec. 7.2.3 (Sec. 7.3.3.1)".into(),
            input: "O1a..O9a,O3b,O4b".into(),
            output: "E1a..E9a,E1d..E3d".into(),
            epochs: 2,
            rates: Rates::three_class(0.5),
            trials,
            learners: learners.clone(),
        },
        Experiment {
            tag: "7.3.3.2".into(),
            title: "X^{a,b} → Y^{a,d}, one epoch, constant α = 0.1 (Sec. 7.3.3.2)".into(),
            input: "O1a..O9a,O3b,O4b".into(),
            output: "E1a..E9a,E1d..E3d".into(),
            epochs: 1,
            rates: follow_up,
            trials,
            learners: learners.clone(),
        },
        Experiment {
            tag: "7.3.3.3".into(),
            title: "X^b → Y^{a,d}, one epoch, constant α = 0.1 (Sec. 7.3.3.3)".into(),
            input: "O1b..O36b".into(),
            output: "E1a..E9a,E1d..E3d".into(),
            epochs: 1,
            rates: follow_up,
            trials,
            learners,
        },
    ]
}

/// The campaign's perceived trials as a two-view dataset: `input` and
/// `output` select features by name, the labels are the ground truth (for
/// scoring only) and the groups the objects (for LOOOCV).
pub fn dual_view(log: &Log, input: &str, output: &str) -> Result<DualView> {
    let h = &log.header;
    let ic = select(&h.object_names, input, "input (object)")?;
    let oc = select(&h.effect_names, output, "output (effect)")?;
    let objects: Vec<String> = h.spec.objects.iter().map(|o| o.name.clone()).collect();
    let (mut inputs, mut outputs, mut labels, mut of) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in &log.trials {
        let Some(f) = &r.features else { continue };
        inputs.push(ic.iter().map(|&i| f.object[i]).collect());
        outputs.push(oc.iter().map(|&i| f.effect[i]).collect());
        labels.push(r.truth.class);
        of.push(objects.iter().position(|o| *o == r.planned.object).unwrap_or(0));
    }
    let d = DualView {
        name: format!("{}-campaign", h.spec.scene),
        inputs,
        outputs,
        labels,
        class_names: h.spec.labels.names().iter().map(|s| s.to_string()).collect(),
        input_names: ic.iter().map(|&i| h.object_names[i].clone()).collect(),
        output_names: oc.iter().map(|&i| h.effect_names[i].clone()).collect(),
        groups: Some(Groups { of, names: objects }),
    };
    d.check()?;
    Ok(d)
}

/// End-of-training scores of one learner variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EndScore {
    /// Learner and variant, e.g. `SSLVQ FRC`.
    pub name: String,
    /// Mean class discovery at the end (self-supervised only).
    pub discovery: Option<f64>,
    /// Its standard deviation.
    pub discovery_sd: Option<f64>,
    /// Mean class prediction at the end.
    pub prediction: f64,
    /// Its standard deviation.
    pub prediction_sd: f64,
    /// Mean class prediction over every checkpoint of the run (the area
    /// under the curve, divided by its length): "over that epoch".
    pub prediction_over_run: f64,
    /// Mean k* at the end (self-supervised only).
    pub k_star: Option<f64>,
    /// Mean end-of-training prediction per left-out object (Fig. 7.36).
    pub per_object: Vec<(String, f64)>,
}

/// What one experiment measured.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentResult {
    /// The experiment.
    pub experiment: Experiment,
    /// Samples in the dataset.
    pub samples: usize,
    /// End scores per learner and variant (plain and FRC).
    pub scores: Vec<EndScore>,
    /// The most relevant input features by mean FRC relevance of the
    /// self-supervised learners, most relevant first (name, λ).
    pub top_input_features: Vec<(String, f64)>,
    /// The most relevant output features by mean Sec. 5.3.2.1 relevance.
    pub top_output_features: Vec<(String, f64)>,
    /// Seconds.
    pub seconds: f64,
}

fn short(l: &GridLearner) -> String {
    l.short_name()
}

fn ranked(names: &[String], lambda: &[f64]) -> Vec<(String, f64)> {
    let mut v: Vec<(String, f64)> = names.iter().cloned().zip(lambda.iter().copied()).collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    v
}

fn mean_of(vs: &[Vec<f64>]) -> Vec<f64> {
    let n = vs.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| vs.iter().map(|v| v.get(i).copied().unwrap_or(0.0)).sum::<f64>() / vs.len().max(1) as f64)
        .collect()
}

/// Runs one experiment on `data`, writing its curves, figures and
/// `result.json` under `dir/<tag>/`.
pub fn run_experiment(
    dir: &Path,
    data: &DualView,
    e: &Experiment,
    seed: u64,
    edge_votes: EdgeVotes,
    progress: &ProgressBar,
) -> Result<(ExperimentResult, OnlineResult)> {
    let learners = e
        .learners
        .iter()
        .map(|l| GridLearner::parse(l))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    let protocol = OnlineProtocol {
        folds: 0,
        trials: e.trials,
        epochs: e.epochs,
        every: (data.len() as u64 / 8).max(1),
        rates: e.rates,
        output_relevance_every: None,
        glvq_gradient: GlvqGradient::default(),
        glvq_sigmoid: afford_learner::lvq::GlvqSigmoid::default(),
        leave_one_group_out: true,
        edge_votes,
        seed,
    };
    let runs: Mutex<Vec<RunResult>> = Mutex::new(Vec::new());
    let result = evaluate_online(data, &learners, &protocol, progress, &|r| {
        runs.lock().expect("runs").push(r.clone());
    })?;
    let runs = runs.into_inner().expect("runs");
    let out = dir.join(&e.tag);
    std::fs::create_dir_all(&out).map_err(|err| RigError::io(&out, err))?;
    write_curves_csv(&out.join("curves.csv"), &result)?;
    let groups = data.groups.as_ref().expect("LOOOCV data has groups");
    let mut scores = Vec::new();
    for l in &learners {
        let variants: &[Variant] = if l.is_self_supervised() {
            &[Variant::ALL[0], Variant::ALL[2]]
        } else {
            &[Variant::ALL[0]]
        };
        for &v in variants {
            let Some(c) = result.curve(*l, v) else { continue };
            let last = c.prediction_mean.len() - 1;
            let mine: Vec<&RunResult> = runs.iter().filter(|r| r.learner == l.notation()).collect();
            let per_object = groups
                .names
                .iter()
                .enumerate()
                .filter_map(|(g, name)| {
                    let s: Vec<f64> = mine
                        .iter()
                        .filter(|r| r.fold == g)
                        .filter_map(|r| r.scores.last().map(|s| s[v.index()].prediction))
                        .collect();
                    (!s.is_empty()).then(|| (name.clone(), s.iter().sum::<f64>() / s.len() as f64))
                })
                .collect();
            scores.push(EndScore {
                name: format!("{}{}", short(l), v.suffix()),
                discovery: c.discovery_mean.get(last).copied(),
                discovery_sd: c.discovery_std.get(last).copied(),
                prediction: c.prediction_mean[last],
                prediction_sd: c.prediction_std[last],
                prediction_over_run: c.prediction_mean.iter().sum::<f64>() / c.prediction_mean.len() as f64,
                k_star: c.k_star_mean.get(last).copied(),
                per_object,
            });
        }
    }
    let ss_frc: Vec<Vec<f64>> = result
        .relevances
        .iter()
        .filter(|(n, _, _)| learners.iter().any(|l| l.is_self_supervised() && l.notation() == *n))
        .map(|(_, _, frc)| frc.clone())
        .collect();
    let top_input_features = ranked(&data.input_names, &mean_of(&ss_frc));
    let outs: Vec<Vec<f64>> = result.output_relevances.iter().map(|(_, v)| v.clone()).collect();
    let top_output_features = ranked(&data.output_names, &mean_of(&outs));
    write_figures(&out, data, e, &result, &learners)?;
    let r = ExperimentResult {
        experiment: e.clone(),
        samples: data.len(),
        scores,
        top_input_features,
        top_output_features,
        seconds: result.seconds,
    };
    let json = serde_json::to_string_pretty(&r).map_err(|err| RigError::io(&out, err))?;
    std::fs::write(out.join("result.json"), json).map_err(|err| RigError::io(&out, err))?;
    Ok((r, result))
}

fn write_figures(
    out: &Path,
    data: &DualView,
    e: &Experiment,
    result: &OnlineResult,
    learners: &[GridLearner],
) -> Result<()> {
    for (what, file) in [
        ("class discovery", "discovery.png"),
        ("class prediction", "prediction.png"),
    ] {
        let mut bands = Vec::new();
        let names: Vec<String> = result
            .curves
            .iter()
            .filter(|c| {
                c.variant == Variant::ALL[0] || (c.variant == Variant::ALL[2] && c.learner.is_self_supervised())
            })
            .filter(|c| what == "class prediction" || c.learner.is_self_supervised())
            .map(|c| c.name.clone())
            .collect();
        for c in &result.curves {
            if !names.contains(&c.name) {
                continue;
            }
            let (m, s) = if what == "class discovery" {
                (&c.discovery_mean, &c.discovery_std)
            } else {
                (&c.prediction_mean, &c.prediction_std)
            };
            bands.push((c.name.clone(), c.steps.clone(), m.clone(), s.clone()));
        }
        let b: Vec<Band<'_>> = bands
            .iter()
            .map(|(n, x, m, s)| Band {
                name: n,
                x,
                mean: m,
                std: s,
            })
            .collect();
        if !b.is_empty() {
            line_bands(
                &out.join(file),
                &format!("LOOOCV {what}, {}", e.tag),
                "training samples",
                what,
                &b,
                Some(result.switch_at),
            )?;
        }
    }
    let series: Vec<(String, Vec<f64>)> = result
        .relevances
        .iter()
        .filter(|(n, _, _)| learners.iter().any(|l| l.notation() == *n))
        .map(|(n, training, frc)| {
            let ss = learners.iter().any(|l| l.is_self_supervised() && l.notation() == *n);
            (n.clone(), if ss { frc.clone() } else { training.clone() })
        })
        .collect();
    if !series.is_empty() && data.input_names.len() <= 60 {
        relevance_bars(
            &out.join("input-relevance.png"),
            &format!("input relevance, {}", e.tag),
            &data.input_names,
            &series,
        )?;
    }
    if !result.output_relevances.is_empty() {
        relevance_bars(
            &out.join("output-relevance.png"),
            &format!("output relevance (Sec. 5.3.2.1), {}", e.tag),
            &data.output_names,
            &result.output_relevances,
        )?;
    }
    Ok(())
}

/// The staged relevance of Sec. 7.4.2 and its final LOOOCV.
#[derive(Debug, Clone, Serialize)]
pub struct StagedResult {
    /// Output features after stage 1 (the thesis: E9c, E11c, E23c, E24c, E38c, E39c, E45c, E14b, E16b).
    pub output_after_1: Vec<String>,
    /// Input features after stage 2 (the thesis: 12 of O^c).
    pub input_after_2: Vec<String>,
    /// Output features after stage 2 (the thesis: E45c, E14b).
    pub output_after_2: Vec<String>,
    /// The final stage's experiment.
    pub last: ExperimentResult,
}

/// Keeps the features of each group (a prefix set: `c`, `b` …) above mean +
/// 1 s.d. of their relevance, thresholded apart.
fn reduce(names: &[String], lambda: &[f64], groups: &[&str]) -> Vec<String> {
    let mut keep = Vec::new();
    for g in groups {
        let idx: Vec<usize> = (0..names.len()).filter(|&i| names[i].ends_with(g)).collect();
        if idx.is_empty() {
            continue;
        }
        let l: Vec<f64> = idx.iter().map(|&i| lambda[i]).collect();
        for (k, &sel) in select_above_mean_sd(&l, 1.0).iter().enumerate() {
            if sel {
                keep.push(names[idx[k]].clone());
            }
        }
    }
    keep
}

/// Sec. 7.4.2 on a KUKA campaign: three stages of LOOOCV, writing each
/// under `dir/stage-N/`. `trials` per stage (10 in the thesis).
pub fn kuka_staged(
    dir: &Path,
    log: &Log,
    trials: usize,
    seed: u64,
    edge_votes: EdgeVotes,
    progress: &ProgressBar,
) -> Result<StagedResult> {
    let rates = Rates::five_class(0.1, 0.5);
    let stage = |tag: &str, input: String, output: String, epochs: usize, learners: Vec<String>| Experiment {
        tag: tag.into(),
        title: format!("Sec. 7.4.2 {tag}"),
        input,
        output,
        epochs,
        rates,
        trials,
        learners,
    };
    let ss = vec!["SSLVQ".to_string()];
    let e1 = stage("stage-1", "O1c..O49c".into(), "E1b..E49c".into(), 10, ss.clone());
    let d1 = dual_view(log, &e1.input, &e1.output)?;
    let (_, r1) = run_experiment(dir, &d1, &e1, seed, edge_votes, progress)?;
    let out1 = reduce(&d1.output_names, &r1.output_relevances[0].1, &["c", "b"]);
    let e2 = stage("stage-2", e1.input.clone(), out1.join(","), 10, ss);
    let d2 = dual_view(log, &e2.input, &e2.output)?;
    let (_, r2) = run_experiment(dir, &d2, &e2, seed, edge_votes, progress)?;
    let in2 = reduce(&d2.input_names, &r2.relevances[0].2, &["c"]);
    let out2 = reduce(&d2.output_names, &r2.output_relevances[0].1, &["c", "b"]);
    let all: Vec<String> = KATANA_LEARNERS.iter().map(|s| s.to_string()).collect();
    let e3 = stage("stage-3", in2.join(","), out2.join(","), 50, all);
    let d3 = dual_view(log, &e3.input, &e3.output)?;
    let (last, _) = run_experiment(dir, &d3, &e3, seed, edge_votes, progress)?;
    Ok(StagedResult {
        output_after_1: out1,
        input_after_2: in2,
        output_after_2: out2,
        last,
    })
}

/// The end-of-training table of an experiment as Markdown.
pub fn score_table(r: &ExperimentResult) -> String {
    let pct = |v: Option<f64>, sd: Option<f64>| match (v, sd) {
        (Some(v), Some(sd)) => format!("{:.1} ± {:.1}", 100.0 * v, 100.0 * sd),
        (Some(v), None) => format!("{:.1}", 100.0 * v),
        _ => "—".into(),
    };
    let mut t = String::from(
        "| learner | class discovery (%) | class prediction (%) | prediction over the run (%) | k* |\n| --- | --- | --- | --- | --- |\n",
    );
    for s in &r.scores {
        t.push_str(&format!(
            "| {} | {} | {} | {:.1} | {} |\n",
            s.name,
            pct(s.discovery, s.discovery_sd),
            pct(Some(s.prediction), Some(s.prediction_sd)),
            100.0 * s.prediction_over_run,
            s.k_star.map_or("—".into(), |k| format!("{k:.1}"))
        ));
    }
    t
}
