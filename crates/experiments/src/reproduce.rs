//! Reproducing Tables 7.2 and 7.3 (and Figure 7.1): runs the protocol over
//! the thesis's datasets and regimes, compares every cell with the
//! thesis's figures ([`crate::reference`]), and writes the results as they
//! come in — CSV, JSON, a text table and a Markdown table in an output
//! folder, rewritten after every (regime, dataset), so an interrupted run
//! keeps what it finished.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, TABLE_DATASETS};
use crate::error::{ExperimentError, Result};
use crate::protocol::{evaluate, CellResult, LearnerKind, Protocol, Regime};
use crate::reference::{row_of, ROWS, TABLE_7_2, TABLE_7_3};
use crate::svm::{evaluate_svm, SvmGrid};
use afford_learner::lvq::{GlvqGradient, GlvqSigmoid};

/// Where a cell's mean lies relative to the thesis's band `mean ± s.d.`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Band {
    /// Within one thesis s.d. of the thesis's mean.
    Within,
    /// More than one thesis s.d. below.
    Below,
    /// More than one thesis s.d. above.
    Above,
}

impl Band {
    /// Classifies `ours` (a fraction) against the thesis's `(mean %, s.d. %)`.
    pub fn of(ours: f64, thesis: (u8, u8)) -> Band {
        let (m, s) = (thesis.0 as f64, thesis.1 as f64);
        let o = ours * 100.0;
        if o < m - s {
            Band::Below
        } else if o > m + s {
            Band::Above
        } else {
            Band::Within
        }
    }
}

/// One reproduced cell beside the thesis's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Regime id (`random-1`, …, or `svm` in Table 7.3).
    pub regime: String,
    /// Dataset name.
    pub dataset: String,
    /// Learner name.
    pub learner: String,
    /// Our mean accuracy (fraction).
    pub mean: f64,
    /// Our standard deviation over folds and trials (fraction).
    pub sd: f64,
    /// The thesis's mean (percent), when the cell is in its table.
    pub thesis_mean: Option<u8>,
    /// The thesis's s.d. (percent).
    pub thesis_sd: Option<u8>,
    /// Our mean against the thesis's band.
    pub band: Option<Band>,
    /// Trials run.
    pub trials: usize,
    /// Epochs per fold.
    pub epochs: usize,
    /// Every fold's test accuracy, trial-major.
    pub accuracies: Vec<f64>,
    /// Final relevances averaged over folds and trials.
    pub mean_relevances: Vec<f64>,
    /// [`crate::protocol::collapse_warning`] for this cell, if any.
    #[serde(default)]
    pub warning: Option<String>,
}

impl Cell {
    fn new(r: CellResult, thesis: Option<(u8, u8)>, trials: usize, epochs: usize) -> Cell {
        Cell {
            warning: crate::protocol::collapse_warning(&r),
            band: thesis.map(|t| Band::of(r.mean, t)),
            thesis_mean: thesis.map(|t| t.0),
            thesis_sd: thesis.map(|t| t.1),
            regime: r.regime,
            dataset: r.dataset,
            learner: r.learner,
            mean: r.mean,
            sd: r.sd,
            trials,
            epochs,
            accuracies: r.accuracies,
            mean_relevances: r.mean_relevances,
        }
    }
}

impl Report {
    /// The cells' collapse warnings, one per line (empty when there are none).
    pub fn warnings(&self) -> String {
        self.cells
            .iter()
            .filter_map(|c| c.warning.as_deref())
            .map(|w| format!("{w}\n"))
            .collect()
    }
}

/// What to run and where to write it.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// Master seed (also draws the SIM set).
    pub seed: u64,
    /// Overrides every regime's number of trials.
    pub trials: Option<usize>,
    /// Overrides every regime's number of epochs.
    pub epochs: Option<usize>,
    /// Datasets to run (names as [`Dataset::by_name`]); empty: all six.
    pub datasets: Vec<String>,
    /// Regime ids to run (Table 7.2 only); empty: all four.
    pub regimes: Vec<String>,
    /// Learners to run (Table 7.2 only); empty: the eight of the table.
    pub learners: Vec<LearnerKind>,
    /// The GLVQ learners' prototype step.
    pub glvq_gradient: GlvqGradient,
    /// The GLVQ learners' sigmoid.
    pub glvq_sigmoid: GlvqSigmoid,
    /// The command line, recorded in the outputs.
    pub command: String,
}

/// Everything a run wrote, also saved as `results.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    /// `7.2` or `7.3`.
    pub table: String,
    /// The command that produced it.
    pub command: String,
    /// The protocol settings.
    pub protocol: Protocol,
    /// Regimes run.
    pub regimes: Vec<Regime>,
    /// Cells finished so far.
    pub cells: Vec<Cell>,
    /// Whether every planned cell is done.
    pub complete: bool,
}

fn datasets(opts: &Options) -> Result<Vec<Dataset>> {
    let names: Vec<String> = if opts.datasets.is_empty() {
        TABLE_DATASETS.iter().map(|s| s.to_string()).collect()
    } else {
        opts.datasets.clone()
    };
    names.iter().map(|n| Dataset::by_name(n, opts.seed)).collect()
}

fn regimes(opts: &Options) -> Result<Vec<Regime>> {
    let base = if opts.regimes.is_empty() {
        Regime::table_7_2()
    } else {
        opts.regimes.iter().map(|r| Regime::by_id(r)).collect::<Result<_>>()?
    };
    Ok(base.into_iter().map(|r| override_regime(r, opts)).collect())
}

fn override_regime(mut r: Regime, opts: &Options) -> Regime {
    if let Some(t) = opts.trials {
        r.trials = t;
    }
    if let Some(e) = opts.epochs {
        r.epochs = e;
    }
    r
}

fn check_counts(opts: &Options) -> Result<()> {
    for (flag, v) in [("--trials", opts.trials), ("--epochs", opts.epochs)] {
        if v == Some(0) {
            return Err(ExperimentError::Usage(format!("{flag} 0: must be at least 1")));
        }
    }
    Ok(())
}

/// Writes `text` to `path` through a temporary file renamed into place, so a
/// reader never sees a half-written file; errors name the file.
pub(crate) fn write_file(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let err = |e: std::io::Error| ExperimentError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    std::fs::write(&tmp, text).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

fn csv_text(cells: &[Cell]) -> String {
    let mut s = String::from("regime,dataset,learner,mean,sd,thesis_mean,thesis_sd,band,trials,epochs,runs\n");
    for c in cells {
        let opt = |v: Option<u8>| v.map_or(String::new(), |v| (v as f64 / 100.0).to_string());
        let band = c.band.map_or("", |b| match b {
            Band::Within => "within",
            Band::Below => "below",
            Band::Above => "above",
        });
        let _ = writeln!(
            s,
            "{},{},{},{:.6},{:.6},{},{},{},{},{},{}",
            c.regime,
            c.dataset,
            c.learner,
            c.mean,
            c.sd,
            opt(c.thesis_mean),
            opt(c.thesis_sd),
            band,
            c.trials,
            c.epochs,
            c.accuracies.len()
        );
    }
    s
}

fn pct(mean: f64, sd: f64) -> String {
    format!("{:.0}±{:.0}", mean * 100.0, sd * 100.0)
}

fn thesis_row_name(dataset: &str) -> String {
    row_of(dataset).map_or_else(|| dataset.to_string(), |r| ROWS[r].to_string())
}

/// A regime's run as the table headers give it: `20 trial(s) × 10-fold,
/// 10 prototypes, 1 epoch(s)`.
fn run_counts(report: &Report, r: &Regime) -> String {
    format!(
        "{} trial(s) × {}-fold, {} prototypes, {} epoch(s)",
        r.trials, report.protocol.folds, report.protocol.prototypes, r.epochs
    )
}

/// Table 7.2 as text in the thesis's layout: a block per regime, a row per
/// dataset, a column per learner, each cell "ours (thesis)" in percent.
pub fn render_7_2(report: &Report) -> String {
    let mut learners: Vec<String> = Vec::new();
    for c in &report.cells {
        if !learners.contains(&c.learner) {
            learners.push(c.learner.clone());
        }
    }
    let mut s = String::new();
    let _ = write!(s, "{:<8}", "DATASET");
    for l in &learners {
        let _ = write!(s, "{l:>17}");
    }
    s.push('\n');
    for r in &report.regimes {
        let cells: Vec<&Cell> = report.cells.iter().filter(|c| c.regime == r.id).collect();
        if cells.is_empty() {
            continue;
        }
        let thesis = if report.table == "7.2" {
            format!("; thesis: {} trials", thesis_trials(&r.id))
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{} — ours: {}, {} GLVQ step, {} sigmoid{thesis}",
            r.title,
            run_counts(report, r),
            report.protocol.glvq_gradient.name(),
            report.protocol.glvq_sigmoid.name()
        );
        let mut dsets: Vec<String> = Vec::new();
        for c in &cells {
            if !dsets.contains(&c.dataset) {
                dsets.push(c.dataset.clone());
            }
        }
        for d in &dsets {
            let _ = write!(s, "{:<8}", thesis_row_name(d));
            for l in &learners {
                match cells.iter().find(|c| &c.dataset == d && &c.learner == l) {
                    Some(c) => {
                        let th = match (c.thesis_mean, c.thesis_sd) {
                            (Some(m), Some(sd)) => format!("({m}±{sd})"),
                            _ => String::new(),
                        };
                        let mark = match c.band {
                            Some(Band::Below) => "-",
                            Some(Band::Above) => "+",
                            _ => " ",
                        };
                        let _ = write!(s, "{:>17}", format!("{}{mark}{th}", pct(c.mean, c.sd)));
                    }
                    None => {
                        let _ = write!(s, "{:>17}", "");
                    }
                }
            }
            s.push('\n');
        }
    }
    let (within, below, above) = band_counts(&report.cells);
    if within + below + above > 0 {
        let _ = writeln!(
            s,
            "\ncells: {} — within one thesis s.d.: {within}, below: {below} (-), above: {above} (+)",
            report.cells.len()
        );
    }
    s
}

fn thesis_trials(regime: &str) -> usize {
    Regime::by_id(regime).map_or(0, |r| r.trials)
}

/// Counts of cells (with a thesis figure) within, below and above the band.
pub fn band_counts(cells: &[Cell]) -> (usize, usize, usize) {
    let n = |b| cells.iter().filter(|c| c.band == Some(b)).count();
    (n(Band::Within), n(Band::Below), n(Band::Above))
}

/// Table 7.2 as Markdown: one table per regime, cells "ours / thesis".
pub fn markdown_7_2(report: &Report) -> String {
    let mut s = String::new();
    for r in &report.regimes {
        let cells: Vec<&Cell> = report.cells.iter().filter(|c| c.regime == r.id).collect();
        if cells.is_empty() {
            continue;
        }
        let mut learners: Vec<String> = Vec::new();
        let mut dsets: Vec<String> = Vec::new();
        for c in &cells {
            if !learners.contains(&c.learner) {
                learners.push(c.learner.clone());
            }
            if !dsets.contains(&c.dataset) {
                dsets.push(c.dataset.clone());
            }
        }
        let _ = writeln!(
            s,
            "\n### {} (`{}`: {}, α = {}, β = {}, {} GLVQ step, {} sigmoid)\n",
            r.title,
            r.id,
            run_counts(report, r),
            r.alpha,
            r.beta,
            report.protocol.glvq_gradient.name(),
            report.protocol.glvq_sigmoid.name()
        );
        let _ = writeln!(s, "| dataset | {} |", learners.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(learners.len()));
        for d in &dsets {
            let _ = write!(s, "| {} |", thesis_row_name(d));
            for l in &learners {
                let cell = cells.iter().find(|c| &c.dataset == d && &c.learner == l);
                let text = match cell {
                    Some(c) => {
                        let th = match (c.thesis_mean, c.thesis_sd) {
                            (Some(m), Some(sd)) => format!(" / {m}±{sd}"),
                            _ => String::new(),
                        };
                        let ours = pct(c.mean, c.sd);
                        match c.band {
                            Some(Band::Below) => format!(" **{ours}**↓{th} |"),
                            Some(Band::Above) => format!(" **{ours}**↑{th} |"),
                            _ => format!(" {ours}{th} |"),
                        }
                    }
                    None => " |".into(),
                };
                s.push_str(&text);
            }
            s.push('\n');
        }
    }
    s
}

fn save(report: &Report, out: &Path, render: fn(&Report) -> String, markdown: fn(&Report) -> String) -> Result<()> {
    write_file(&out.join("results.csv"), &csv_text(&report.cells))?;
    let json = serde_json::to_string_pretty(report).map_err(|e| ExperimentError::Write {
        path: out.join("results.json").display().to_string(),
        message: e.to_string(),
    })?;
    write_file(&out.join("results.json"), &json)?;
    write_file(&out.join("table.txt"), &render(report))?;
    write_file(&out.join("table.md"), &markdown(report))
}

fn create_dir(p: &Path) -> Result<()> {
    std::fs::create_dir_all(p).map_err(|e| ExperimentError::Write {
        path: p.display().to_string(),
        message: e.to_string(),
    })
}

/// Runs Table 7.2 (all or part of it), writing into `opts.out` after every
/// (regime, dataset), and Figure 7.1's bar plots (in `opts.out/figures/`)
/// after the `random-1` regime of each dataset. `progress` is given the
/// total number of fold-epochs and advanced as they finish.
pub fn table_7_2(opts: &Options, progress: &ProgressBar) -> Result<Report> {
    check_counts(opts)?;
    let data = datasets(opts)?;
    let regimes = regimes(opts)?;
    let learners = if opts.learners.is_empty() {
        LearnerKind::TABLE_7_2.to_vec()
    } else {
        opts.learners.clone()
    };
    let protocol = Protocol {
        seed: opts.seed,
        glvq_gradient: opts.glvq_gradient,
        glvq_sigmoid: opts.glvq_sigmoid,
        ..Protocol::default()
    };
    for d in &data {
        crate::cv::check_stratifiable(d, protocol.folds)?;
    }
    create_dir(&opts.out)?;
    let total: u64 = regimes
        .iter()
        .map(|r| (r.trials * protocol.folds * r.epochs) as u64)
        .sum::<u64>()
        * data.len() as u64;
    progress.set_length(total);
    let mut report = Report {
        table: "7.2".into(),
        command: opts.command.clone(),
        protocol,
        regimes: regimes.clone(),
        cells: Vec::new(),
        complete: false,
    };
    for (ri, regime) in regimes.iter().enumerate() {
        let thesis_regime = Regime::table_7_2().iter().position(|r| r.id == regime.id).unwrap_or(ri);
        for d in &data {
            progress.set_message(format!("{} {}", regime.id, d.name));
            let results = evaluate(d, &learners, regime, &protocol, progress)?;
            for r in results {
                let li = LearnerKind::TABLE_7_2.iter().position(|k| k.name() == r.learner);
                let thesis = match (row_of(&d.name), li) {
                    (Some(row), Some(li)) => Some(TABLE_7_2[thesis_regime][row][li]),
                    _ => None,
                };
                report.cells.push(Cell::new(r, thesis, regime.trials, regime.epochs));
            }
            if regime.id == "random-1" {
                figure_7_1(&report, d, &opts.out.join("figures"))?;
            }
            save(&report, &opts.out, render_7_2, markdown_7_2)?;
        }
    }
    report.complete = true;
    save(&report, &opts.out, render_7_2, markdown_7_2)?;
    Ok(report)
}

/// Writes `figure-7.1-<dataset>.png`: the averaged final λ of every
/// learner with a relevance rule, random initialisation, one epoch.
fn figure_7_1(report: &Report, data: &Dataset, dir: &Path) -> Result<()> {
    let series: Vec<(String, Vec<f64>)> = report
        .cells
        .iter()
        .filter(|c| c.regime == "random-1" && c.dataset == data.name)
        .filter(|c| LearnerKind::parse(&c.learner).is_ok_and(|k| k.has_relevance()))
        .map(|c| (c.learner.clone(), c.mean_relevances.clone()))
        .collect();
    if series.is_empty() {
        return Ok(());
    }
    create_dir(dir)?;
    let title = format!(
        "Figure 7.1 ({}): mean final feature weights, random init, one epoch",
        thesis_row_name(&data.name)
    );
    crate::plot::relevance_bars(
        &dir.join(format!("figure-7.1-{}.png", data.name)),
        &title,
        &data.feature_names,
        &series,
    )
}

/// The settings behind a Table 7.3 report, one line: the LVQ regime, its
/// trials and epochs, the GLVQ step, and the SVM's selection.
fn protocol_line_7_3(report: &Report) -> String {
    let lvq = report.regimes.first().map_or(String::new(), |r| {
        format!(
            "FC1GLVQ, FC2GLVQ: {} ({}, α = {}, {} GLVQ step, {} sigmoid); ",
            r.id,
            run_counts(report, r),
            r.alpha,
            report.protocol.glvq_gradient.name(),
            report.protocol.glvq_sigmoid.name()
        )
    });
    format!("{lvq}SVM: RBF kernel, C and γ by an inner cross-validated grid search on each training fold")
}

/// The columns of Table 7.3.
const TABLE_7_3_COLUMNS: [&str; 3] = ["FC1GLVQ", "FC2GLVQ", "SVM"];

/// Table 7.3's rows: per dataset (in the order the cells came) its thesis
/// row name and one text per column, `cell(ours, thesis)` with the thesis's
/// `m±sd` (empty where the thesis has none); a missing cell is empty.
fn rows_7_3(report: &Report, cell: impl Fn(String, String) -> String) -> Vec<(String, Vec<String>)> {
    let mut dsets: Vec<&str> = Vec::new();
    for c in &report.cells {
        if !dsets.contains(&c.dataset.as_str()) {
            dsets.push(&c.dataset);
        }
    }
    dsets
        .into_iter()
        .map(|d| {
            let texts = TABLE_7_3_COLUMNS
                .iter()
                .map(|&l| {
                    report
                        .cells
                        .iter()
                        .find(|c| c.dataset == d && c.learner == l)
                        .map_or(String::new(), |c| {
                            let th = c
                                .thesis_mean
                                .zip(c.thesis_sd)
                                .map_or(String::new(), |(m, sd)| format!("{m}±{sd}"));
                            cell(pct(c.mean, c.sd), th)
                        })
                })
                .collect();
            (thesis_row_name(d), texts)
        })
        .collect()
}

/// Table 7.3 as text: FC1GLVQ, FC2GLVQ and SVM per dataset, "ours (thesis)",
/// under a line naming the protocol.
pub fn render_7_3(report: &Report) -> String {
    let mut s = format!("{}\n{:<12}", protocol_line_7_3(report), "DATASET");
    for l in TABLE_7_3_COLUMNS {
        let _ = write!(s, "{l:>17}");
    }
    s.push('\n');
    let cell = |ours: String, th: String| {
        if th.is_empty() {
            format!("{ours} ")
        } else {
            format!("{ours} ({th})")
        }
    };
    for (name, texts) in rows_7_3(report, cell) {
        let _ = write!(s, "{name:<12}");
        for t in texts {
            let _ = write!(s, "{t:>17}");
        }
        s.push('\n');
    }
    s
}

/// Table 7.3 as Markdown, under a line naming the protocol.
pub fn markdown_7_3(report: &Report) -> String {
    let mut s = format!(
        "{}\n\n| dataset | {} |\n|---|---|---|---|\n",
        protocol_line_7_3(report),
        TABLE_7_3_COLUMNS.join(" | ")
    );
    let cell = |ours: String, th: String| if th.is_empty() { ours } else { format!("{ours} / {th}") };
    for (name, texts) in rows_7_3(report, cell) {
        let _ = writeln!(s, "| {name} | {} |", texts.join(" | "));
    }
    s
}

/// Runs Table 7.3: FC1GLVQ and FC2GLVQ under the `means-300` regime and
/// the RBF SVM (inner grid search on the training folds), on the same
/// 10-fold × 5-trial splits; writes after every dataset.
pub fn table_7_3(opts: &Options, grid: &SvmGrid, progress: &ProgressBar) -> Result<Report> {
    check_counts(opts)?;
    let data = datasets(opts)?;
    let regime = override_regime(Regime::by_id("means-300")?, opts);
    let protocol = Protocol {
        seed: opts.seed,
        glvq_gradient: opts.glvq_gradient,
        glvq_sigmoid: opts.glvq_sigmoid,
        ..Protocol::default()
    };
    for d in &data {
        crate::cv::check_stratifiable(d, protocol.folds)?;
    }
    create_dir(&opts.out)?;
    let per_dataset = (regime.trials * protocol.folds * regime.epochs + regime.trials * protocol.folds) as u64;
    progress.set_length(per_dataset * data.len() as u64);
    let mut report = Report {
        table: "7.3".into(),
        command: opts.command.clone(),
        protocol,
        regimes: vec![regime.clone()],
        cells: Vec::new(),
        complete: false,
    };
    let learners = [LearnerKind::Fc1Glvq, LearnerKind::Fc2Glvq];
    for d in &data {
        let row = row_of(&d.name);
        progress.set_message(format!("{} LVQ", d.name));
        for (j, r) in evaluate(d, &learners, &regime, &protocol, progress)?
            .into_iter()
            .enumerate()
        {
            let thesis = row.map(|row| TABLE_7_3[row][j]);
            report.cells.push(Cell::new(r, thesis, regime.trials, regime.epochs));
        }
        progress.set_message(format!("{} SVM", d.name));
        let svm = evaluate_svm(d, regime.trials, &protocol, grid, progress)?;
        report
            .cells
            .push(Cell::new(svm, row.map(|row| TABLE_7_3[row][2]), regime.trials, 0));
        save(&report, &opts.out, render_7_3, markdown_7_3)?;
    }
    report.complete = true;
    save(&report, &opts.out, render_7_3, markdown_7_3)?;
    Ok(report)
}

/// `afford cv`: the protocol on one dataset (a user's CSV) with the given
/// learners and regimes, `folds`-fold, with `prototypes` prototypes shared
/// among the classes (10 in the thesis); writes into `opts.out` like
/// Table 7.2.
pub fn cross_validate(
    data: &Dataset,
    folds: usize,
    prototypes: usize,
    opts: &Options,
    progress: &ProgressBar,
) -> Result<Report> {
    check_counts(opts)?;
    data.validate()?;
    if prototypes < data.classes() {
        return Err(ExperimentError::BadDataset {
            dataset: data.name.clone(),
            message: format!(
                "{prototypes} prototype(s) for {} classes; every class needs at least one",
                data.classes()
            ),
        });
    }
    let regimes = regimes(opts)?;
    let protocol = Protocol {
        seed: opts.seed,
        glvq_gradient: opts.glvq_gradient,
        glvq_sigmoid: opts.glvq_sigmoid,
        folds,
        prototypes,
    };
    crate::cv::check_stratifiable(data, folds)?;
    let learners = if opts.learners.is_empty() {
        LearnerKind::TABLE_7_2.to_vec()
    } else {
        opts.learners.clone()
    };
    create_dir(&opts.out)?;
    let total: u64 = regimes.iter().map(|r| (r.trials * folds * r.epochs) as u64).sum();
    progress.set_length(total);
    let mut report = Report {
        table: "cv".into(),
        command: opts.command.clone(),
        protocol,
        regimes: regimes.clone(),
        cells: Vec::new(),
        complete: false,
    };
    for regime in &regimes {
        progress.set_message(regime.id.clone());
        for r in evaluate(data, &learners, regime, &protocol, progress)? {
            report.cells.push(Cell::new(r, None, regime.trials, regime.epochs));
        }
        save(&report, &opts.out, render_7_2, markdown_7_2)?;
    }
    report.complete = true;
    save(&report, &opts.out, render_7_2, markdown_7_2)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands() {
        assert_eq!(Band::of(0.90, (90, 8)), Band::Within);
        assert_eq!(Band::of(0.81, (90, 8)), Band::Below);
        assert_eq!(Band::of(0.99, (90, 8)), Band::Above);
        assert_eq!(Band::of(0.82, (90, 8)), Band::Within);
    }

    #[test]
    fn a_short_run_writes_everything() {
        let out = std::env::temp_dir().join(format!("afford-repro-{}", std::process::id()));
        let opts = Options {
            out: out.clone(),
            seed: 3,
            trials: Some(1),
            epochs: Some(1),
            datasets: vec!["soybean".into()],
            regimes: vec!["random-1".into(), "means-1".into()],
            learners: vec![],
            glvq_gradient: GlvqGradient::default(),
            glvq_sigmoid: GlvqSigmoid::default(),
            command: "test".into(),
        };
        let rep = table_7_2(&opts, &ProgressBar::hidden()).unwrap();
        assert_eq!(rep.cells.len(), 16);
        assert!(rep.cells.iter().all(|c| c.band.is_some() && c.accuracies.len() == 10));
        for f in [
            "results.csv",
            "results.json",
            "table.txt",
            "table.md",
            "figures/figure-7.1-soybean.png",
        ] {
            assert!(out.join(f).exists(), "{f}");
        }
        let text = render_7_2(&rep);
        assert!(text.contains("SOY") && text.contains("FC2GLVQ"), "{text}");
        let back: Report = serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
        assert!(back.complete && back.cells.len() == 16);
        std::fs::remove_dir_all(&out).ok();
    }
}
