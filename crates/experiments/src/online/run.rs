//! The experiments of Sec. 7.2.3 as presets, and a runner that writes every
//! result to disk as it is measured.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use afford_learner::lvq::{GlvqGradient, GlvqSigmoid};
use indicatif::ProgressBar;

use super::figures::{write_figures, FigureSet};
use super::grid::{GridLearner, Rates};
use super::{evaluate_online, write_curves_csv, DualView, OnlineProtocol, OnlineResult, RunResult};
use crate::error::{ExperimentError, Result};
use crate::reproduce::write_file;

/// An experiment of Sec. 7.2.3: a dataset, its protocol and its learners.
#[derive(Debug, Clone)]
pub struct Preset {
    /// Tag used in file names (`3class-2ep`, `5class-large`).
    pub tag: String,
    /// The data.
    pub data: DualView,
    /// The protocol.
    pub protocol: OnlineProtocol,
    /// The learners.
    pub learners: Vec<GridLearner>,
    /// The thesis's figures it is drawn in.
    pub figures: FigureSet,
}

/// Training samples per fold of `k`-fold cross-validation on `n` samples (rounded down).
fn train_len(n: usize, k: usize) -> u64 {
    (n - n.div_ceil(k)) as u64
}

impl Preset {
    /// Sec. 7.2.3.1: the three-class set, 10 × 10-fold CV, every learner of
    /// the grid, over `epochs` (2 or 100). The switch is half-way for runs
    /// of up to 2 epochs and at one tenth otherwise; evaluations about 45
    /// times per run for 2 epochs, once per epoch for longer runs; the
    /// output-view relevance is refreshed once per epoch.
    pub fn three_class(epochs: usize, seed: u64) -> Preset {
        let data = DualView::three_class(seed);
        let folds = 10;
        let per_epoch = train_len(data.len(), folds);
        let planned = per_epoch * epochs as u64;
        let every = if epochs <= 2 { (planned / 45).max(1) } else { per_epoch };
        let switch = if epochs <= 2 { 0.5 } else { 0.1 };
        Preset {
            tag: format!("3class-{epochs}ep"),
            protocol: OnlineProtocol {
                folds,
                trials: 10,
                epochs,
                every,
                rates: Rates::three_class(switch),
                output_relevance_every: Some(per_epoch),
                glvq_gradient: GlvqGradient::default(),
                glvq_sigmoid: GlvqSigmoid::default(),
                leave_one_group_out: false,
                edge_votes: afford_learner::meta::EdgeVotes::Ignore,
                seed,
            },
            learners: GridLearner::SELF_SUPERVISED
                .iter()
                .chain(&GridLearner::SUPERVISED)
                .copied()
                .collect(),
            data,
            figures: FigureSet::ThreeClass,
        }
    }

    /// The learners of Sec. 7.2.3.2.
    pub fn five_class_learners() -> Vec<GridLearner> {
        GridLearner::parse_list("SSSOM,SSLVQ,SSGLVQ,GLVQ,GRLVQ,FC1GLVQ,SRNG").expect("known names")
    }

    /// Sec. 7.2.3.2, small set: 500 samples, 10 × 10-fold CV, one pass,
    /// constant α = 0.2, switch at one fifth; 50 evaluations per run; the
    /// output-view relevance refreshed every tenth of the run.
    pub fn five_class_small(seed: u64) -> Preset {
        Self::five_class("5class-small", DualView::five_class_small(seed), 10, 10, 50, 0.2, seed)
    }

    /// Sec. 7.2.3.2, large set: 50,000 samples, one trial of 5-fold CV (the
    /// folds of Fig. 7.13), one pass, constant α = 0.1, switch at one tenth;
    /// 40 evaluations per run; the output-view relevance refreshed every
    /// tenth of the run.
    pub fn five_class_large(seed: u64) -> Preset {
        Self::five_class("5class-large", DualView::five_class_large(seed), 5, 1, 40, 0.1, seed)
    }

    /// A one-pass five-class run with constant `α` and the phase switch at
    /// the fraction `α` of the run (both 0.2 or both 0.1 in Sec. 7.2.3.2).
    fn five_class(
        tag: &str,
        data: DualView,
        folds: usize,
        trials: usize,
        evaluations: u64,
        alpha: f64,
        seed: u64,
    ) -> Preset {
        let planned = train_len(data.len(), folds);
        Preset {
            tag: tag.into(),
            protocol: OnlineProtocol {
                folds,
                trials,
                epochs: 1,
                every: (planned / evaluations).max(1),
                rates: Rates::five_class(alpha, alpha),
                output_relevance_every: Some((planned / 10).max(1)),
                glvq_gradient: GlvqGradient::default(),
                glvq_sigmoid: GlvqSigmoid::default(),
                leave_one_group_out: false,
                edge_votes: afford_learner::meta::EdgeVotes::Ignore,
                seed,
            },
            learners: Self::five_class_learners(),
            figures: FigureSet::FiveClass,
            data,
        }
    }
}

/// What [`run_and_write`] produced.
pub struct Written {
    /// The aggregated result.
    pub result: OnlineResult,
    /// Every file written.
    pub files: Vec<PathBuf>,
}

fn create(path: &Path) -> Result<File> {
    File::create(path).map_err(|e| ExperimentError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Runs `learners` on `data` under `protocol` and writes into `dir`:
/// `runs-{tag}.jsonl` (one line per learner × trial × fold, appended as
/// each run finishes, so an interrupted run keeps what it measured),
/// `curves-{tag}.csv`, `result-{tag}.json` and the figures in the layout
/// `figures`.
pub fn run_and_write(
    dir: &Path,
    tag: &str,
    data: &DualView,
    learners: &[GridLearner],
    protocol: &OnlineProtocol,
    figures: FigureSet,
    progress: &ProgressBar,
) -> Result<Written> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::Write {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let runs_path = dir.join(format!("runs-{tag}.jsonl"));
    let runs = Mutex::new(create(&runs_path)?);
    let failed = Mutex::new(None::<String>);
    let on_run = |r: &RunResult| {
        let line = serde_json::to_string(r).expect("run results serialise");
        let mut f = runs.lock().expect("runs file");
        if let Err(e) = writeln!(f, "{line}").and_then(|_| f.flush()) {
            *failed.lock().expect("error slot") = Some(e.to_string());
        }
    };
    let result = evaluate_online(data, learners, protocol, progress, &on_run)?;
    if let Some(e) = failed.into_inner().expect("error slot") {
        return Err(ExperimentError::Write {
            path: runs_path.display().to_string(),
            message: e,
        });
    }
    let mut files = vec![runs_path];
    let csv = dir.join(format!("curves-{tag}.csv"));
    write_curves_csv(&csv, &result)?;
    files.push(csv);
    let json = dir.join(format!("result-{tag}.json"));
    write_file(
        &json,
        &serde_json::to_string_pretty(&result).expect("results serialise"),
    )?;
    files.push(json);
    files.extend(write_figures(dir, tag, &result, figures)?);
    Ok(Written { result, files })
}

/// Appends `line` to `path` (creating it), naming the file on failure.
pub fn append_line(path: &Path, line: &str) -> Result<()> {
    let mut f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| ExperimentError::Write {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    writeln!(f, "{line}").map_err(|e| ExperimentError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// A Markdown table of every curve's end-of-training values.
pub fn end_table(result: &OnlineResult) -> String {
    let mut s = String::from("| learner | discovery (end) | prediction (end) | prediction, mean over the run | k* (end) |\n|---|---|---|---|---|\n");
    for c in &result.curves {
        let last = c.steps.len() - 1;
        let d = c
            .discovery_mean
            .get(last)
            .map_or("—".into(), |d| format!("{d:.3} ± {:.3}", c.discovery_std[last]));
        let k = c.k_star_mean.get(last).map_or("—".into(), |k| format!("{k:.2}"));
        let mean = c.prediction_mean.iter().sum::<f64>() / c.prediction_mean.len() as f64;
        s.push_str(&format!(
            "| {} | {d} | {:.3} ± {:.3} | {mean:.3} | {k} |\n",
            c.name, c.prediction_mean[last], c.prediction_std[last]
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_follow_section_7_2_3() {
        let p = Preset::three_class(100, 1);
        assert_eq!((p.protocol.folds, p.protocol.trials, p.protocol.every), (10, 10, 89));
        assert_eq!(p.protocol.rates.switch, 0.1);
        assert_eq!(p.learners.len(), 16);
        let p = Preset::three_class(2, 1);
        assert_eq!((p.protocol.rates.switch, p.protocol.every), (0.5, 3));
        let p = Preset::five_class_large(1);
        assert_eq!((p.data.len(), p.protocol.folds, p.protocol.every), (50_000, 5, 1000));
        assert_eq!(p.protocol.rates.constant, Some(0.1));
        assert_eq!(Preset::five_class_small(1).protocol.rates.switch, 0.2);
    }

    #[test]
    fn runner_writes_runs_curves_result_and_figures() {
        let dir = tempfile::tempdir().unwrap();
        let data = DualView::three_class(3);
        let protocol = OnlineProtocol {
            folds: 3,
            trials: 1,
            epochs: 1,
            every: 22,
            rates: Rates::three_class(0.5),
            output_relevance_every: Some(66),
            glvq_gradient: GlvqGradient::default(),
            glvq_sigmoid: GlvqSigmoid::default(),
            leave_one_group_out: false,
            edge_votes: afford_learner::meta::EdgeVotes::Ignore,
            seed: 2,
        };
        let learners = GridLearner::parse_list("SOM<=>SOM,SSSOM,LVQ1").unwrap();
        let mut data = data;
        // the layout is the caller's choice, whatever the data are called
        data.name = "five-class-lookalike".into();
        let w = run_and_write(
            dir.path(),
            "t",
            &data,
            &learners,
            &protocol,
            FigureSet::ThreeClass,
            &ProgressBar::hidden(),
        )
        .unwrap();
        let runs = std::fs::read_to_string(dir.path().join("runs-t.jsonl")).unwrap();
        assert_eq!(runs.lines().count(), 9);
        let csv = std::fs::read_to_string(dir.path().join("curves-t.csv")).unwrap();
        assert!(csv.starts_with("learner,variant,step"));
        assert!(dir.path().join("fig7.5-sssom-t.png").exists());
        assert!(dir.path().join("fig7.4-discovery-t.png").exists());
        assert!(!dir.path().join("fig7.12-discovery-t.png").exists());
        assert!(w.files.len() > 5);
        assert!(end_table(&w.result).contains("(SOM → SOM) ⇔ SOM PC+FRC"));
    }
}
