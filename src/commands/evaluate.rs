//! `afford evaluate` (the online curves of Sec. 7.2.2 on a user's two-view
//! CSV) and `afford reproduce synthetic | synthetic-5class` (Figs. 7.4–7.14
//! and the findings of Sec. 7.2).

use std::path::{Path, PathBuf};

use afford_experiments::online::{
    append_line, check_findings, end_table, run_and_write, DualView, FigureSet, Finding, GridLearner, OnlineProtocol,
    OnlineResult, Preset, Rates,
};
use afford_experiments::ExperimentError;

use super::emit;
use super::reproduce::{
    command_line, parse_glvq_gradient, parse_glvq_sigmoid, progress_bar, set_threads, ReproduceArgs, Which,
};
use super::CliError;
use afford_learner::lvq::{GlvqGradient, GlvqSigmoid};

/// Arguments of `afford evaluate`.
#[derive(Debug, clap::Args)]
pub struct EvaluateArgs {
    /// Two-view CSV file with a header row.
    #[arg(long)]
    pub data: PathBuf,
    /// Input-view (object feature) columns: names, 0-based indices or ranges (`x1..x13`, `0-12`).
    #[arg(long)]
    pub input: String,
    /// Output-view (effect) columns, as for --input.
    #[arg(long)]
    pub output: String,
    /// Ground-truth label column: used only for scoring, never given to the
    /// self-supervised learners (fully-supervised ones train on it).
    #[arg(long)]
    pub label: String,
    /// Comma-separated learners by short name (SSSOM, SSLVQ, SSGLVQ, SSFC2GLVQ, GLVQ, …),
    /// by the thesis's notation (`(SOM -> LVQ1) <=> SOM`), or `self-supervised`,
    /// `supervised`, `all`.
    #[arg(long, default_value = "SSSOM,SSLVQ,SSGLVQ")]
    pub learners: String,
    /// Passes over the training folds.
    #[arg(long, default_value_t = 10)]
    pub epochs: usize,
    /// Evaluate every N training samples [default: about 50 points per run].
    #[arg(long)]
    pub every: Option<u64>,
    /// Cross-validation folds.
    #[arg(long, default_value_t = 10)]
    pub folds: usize,
    /// Independent trials of the cross-validation.
    #[arg(long, default_value_t = 1)]
    pub trials: usize,
    /// Phase switch of the self-supervised learners, as a fraction of the run.
    #[arg(long, default_value_t = 0.1)]
    pub switch: f64,
    /// Constant learning rate for every SOM and LVQ update (Sec. 7.2.3.2);
    /// without it, the schedules of Sec. 7.2.3.1.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Keep the output view's metric fixed (the thesis's learner) instead of
    /// feeding the Sec. 5.3.2.1 output relevance back once per epoch.
    #[arg(long)]
    pub fixed_output_metric: bool,
    /// The prototype step of the GLVQ learners under an adapting metric
    /// (GRLVQ, FC1GLVQ, FC2GLVQ, and SSGLVQ with GRLVQ or FC2):
    /// `relevance-weighted` or `as-printed` (see `afford reproduce --help`).
    #[arg(long, default_value = "relevance-weighted", value_parser = parse_glvq_gradient)]
    pub glvq_gradient: GlvqGradient,
    /// The GLVQ sigmoid (Eq. 4.43) of the supervised GLVQs and SSGLVQ:
    /// `phase-time`, `constant`, `steep-10-unsquared` or `authors-code` (see `afford
    /// reproduce --help`).
    #[arg(long, default_value = "authors-code", value_parser = parse_glvq_sigmoid)]
    pub glvq_sigmoid: GlvqSigmoid,
    /// Whether the meta-clustering counts a validity index's vote for the top
    /// of its k range (`count`, Eq. 4.32 as printed) or drops it (`ignore`,
    /// the default; docs/kstar.md).
    #[arg(long, default_value = "ignore", value_parser = super::reproduce::parse_edge_votes)]
    pub edge_votes: afford_learner::meta::EdgeVotes,
    /// Output folder.
    #[arg(long, default_value = "out/evaluate")]
    pub out: PathBuf,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads [default: one per core].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Do not draw a progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// One run's end-of-training table under a line naming its protocol.
fn report(tag: &str, w: &OnlineResult) -> String {
    format!(
        "{} — {} learner(s) × {} trial(s) × {} folds, {} epoch(s), {:.1} s\n\n{}",
        tag,
        w.relevances.len(),
        w.protocol.trials,
        w.protocol.folds,
        w.protocol.epochs,
        w.seconds,
        end_table(w),
    )
}

/// The line saying where a run's files went.
fn wrote(files: usize, dir: &Path) -> String {
    format!("wrote {files} files to {}\n\n", dir.display())
}

/// Runs `afford evaluate`.
pub fn evaluate(a: EvaluateArgs) -> Result<(), CliError> {
    set_threads(a.threads)?;
    let data = DualView::from_csv(&a.data, &a.input, &a.output, &a.label)?;
    let learners = GridLearner::parse_list(&a.learners)?;
    if a.folds < 2 {
        return Err(CliError::Usage(format!("--folds {}: needs at least 2", a.folds)));
    }
    for (flag, v) in [
        ("--trials", a.trials as u64),
        ("--epochs", a.epochs as u64),
        ("--every", a.every.unwrap_or(1)),
    ] {
        if v == 0 {
            return Err(CliError::Usage(format!("{flag} 0: must be at least 1")));
        }
    }
    let per_epoch = (data.len() - data.len().div_ceil(a.folds)) as u64;
    let planned = per_epoch * a.epochs as u64;
    let protocol = OnlineProtocol {
        folds: a.folds,
        trials: a.trials,
        epochs: a.epochs,
        every: a.every.unwrap_or((planned / 50).max(1)),
        rates: match a.alpha {
            Some(alpha) => Rates::five_class(alpha, a.switch),
            None => Rates::three_class(a.switch),
        },
        output_relevance_every: (!a.fixed_output_metric).then_some(if a.epochs > 1 {
            per_epoch
        } else {
            (planned / 10).max(1)
        }),
        glvq_gradient: a.glvq_gradient,
        glvq_sigmoid: a.glvq_sigmoid,
        leave_one_group_out: false,
        edge_votes: a.edge_votes,
        seed: a.seed,
    };
    protocol.rates.check().map_err(|e| match e {
        ExperimentError::BadRate {
            field: field @ ("switch" | "alpha"),
            value,
            range,
        } => CliError::Usage(format!("--{field} {value}: must be {range}")),
        e => e.into(),
    })?;
    let pb = progress_bar(a.quiet);
    let w = run_and_write(
        &a.out,
        &data.name,
        &data,
        &learners,
        &protocol,
        FigureSet::ThreeClass,
        &pb,
    )?;
    pb.finish_and_clear();
    append_line(&a.out.join("commands.txt"), &command_line())?;
    emit(&format!(
        "{}{}",
        report(&data.name, &w.result),
        wrote(w.files.len(), &a.out)
    ))?;
    Ok(())
}

fn findings_markdown(findings: &[Finding]) -> String {
    if findings.is_empty() {
        return "No finding of the thesis compares only the learners run here (each needs its own pair or group \
                of learners; run without --learners for all of them).\n"
            .into();
    }
    let mut s = String::from("| finding | claim | reproduced | figures |\n|---|---|---|---|\n");
    for f in findings {
        s.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            f.id,
            f.claim,
            if f.reproduced { "yes" } else { "**no**" },
            f.figures
        ));
    }
    s
}

/// Runs `afford reproduce synthetic` or `synthetic-5class`.
pub fn reproduce_synthetic(a: ReproduceArgs) -> Result<(), CliError> {
    set_threads(a.threads)?;
    if !a.regimes.is_empty() {
        return Err(CliError::Usage("--regimes applies to table-7.2 only".into()));
    }
    for (flag, v) in [("--trials", a.trials), ("--epochs", a.epochs)] {
        if v == Some(0) {
            return Err(CliError::Usage(format!("{flag} 0: must be at least 1")));
        }
    }
    let five = a.which == Which::Synthetic5;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(if five { "out/synthetic-5class" } else { "out/synthetic" }));
    let mut presets = Vec::new();
    if five {
        let sizes = if a.datasets.is_empty() {
            vec!["small".to_string(), "large".to_string()]
        } else {
            a.datasets.clone()
        };
        for s in sizes {
            presets.push(match s.trim().to_ascii_lowercase().as_str() {
                "small" => Preset::five_class_small(a.seed),
                "large" => Preset::five_class_large(a.seed),
                other => {
                    return Err(CliError::Usage(format!(
                        "--datasets: unknown five-class set `{other}`; known: small, large"
                    )))
                }
            });
        }
    } else {
        if !a.datasets.is_empty() {
            return Err(CliError::Usage(
                "--datasets applies to table-7.2 and synthetic-5class".into(),
            ));
        }
        let epochs = match a.epochs {
            Some(e) => vec![e],
            None => vec![2, 100],
        };
        for e in epochs {
            presets.push(Preset::three_class(e, a.seed));
        }
    }
    let learners = match &a.learners {
        Some(l) => Some(GridLearner::parse_list(l)?),
        None => None,
    };
    let mut results: Vec<(String, OnlineResult)> = Vec::new();
    let mut text = String::new();
    for mut p in presets {
        p.protocol.glvq_gradient = a.glvq_gradient;
        p.protocol.glvq_sigmoid = a.glvq_sigmoid;
        p.protocol.edge_votes = a.edge_votes;
        if let Some(t) = a.trials {
            p.protocol.trials = t;
        }
        if five {
            if let Some(e) = a.epochs {
                p.protocol.epochs = e;
            }
        }
        if let Some(l) = &learners {
            p.learners = l.clone();
        }
        let pb = progress_bar(a.quiet);
        pb.set_message(p.tag.clone());
        let w = run_and_write(&out, &p.tag, &p.data, &p.learners, &p.protocol, p.figures, &pb)?;
        pb.finish_and_clear();
        let part = report(&p.tag, &w.result);
        emit(&format!("{part}{}", wrote(w.files.len(), &out)))?;
        text.push_str(&format!("## {}\n\n{part}\n", p.tag));
        results.push((p.tag, w.result));
    }
    let find = |tag: &str| results.iter().find(|(t, _)| t == tag).map(|(_, r)| r);
    let findings = check_findings(find("3class-2ep"), find("3class-100ep"), find("5class-large"));
    let md = findings_markdown(&findings);
    let write = |name: &str, s: &str| -> Result<(), CliError> {
        let path = out.join(name);
        std::fs::write(&path, s).map_err(|e| CliError::Write {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    };
    write(
        "findings.json",
        &serde_json::to_string_pretty(&findings).expect("findings serialise"),
    )?;
    write(
        "summary.md",
        &format!(
            "Command: `{}`\n\nGLVQ prototype step under an adapting metric: {}; GLVQ sigmoid: {}\n\n# Findings\n\n{md}\n# End of training\n\n{text}",
            command_line(),
            a.glvq_gradient.name(),
            a.glvq_sigmoid.name()
        ),
    )?;
    emit(&format!(
        "Findings of Sec. 7.2\n{md}wrote {}\n",
        out.join("summary.md").display()
    ))?;
    Ok(())
}
