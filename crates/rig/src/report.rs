//! What a person reads after a campaign: the summary numbers, per-trial
//! CSV, the predict-before-push accuracy over the campaign, the label
//! counts per object (Table 7.4's layout), the object trajectories from
//! above coloured by ground truth (Fig. 7.32), and `report.md` tying them
//! together. Everything is computed from the campaign log alone.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use afford_experiments::plot::{font_ready, line_bands, Band};
use plotters::prelude::*;
use serde::Serialize;

use crate::error::{Result, RigError};
use crate::log::Log;

/// The trials the headline accuracy is taken over at the end of a campaign
/// (the last 80 of the Katana campaign's 160, its self-supervised half).
pub const LAST_TRIALS: usize = 80;
/// Width of the moving window of the accuracy curve (trials).
pub const WINDOW: usize = 20;

/// The numbers of a campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The scene.
    pub scene: String,
    /// The learner.
    pub learner: String,
    /// Trials logged.
    pub trials: usize,
    /// Trials perception could not perceive.
    pub failures: usize,
    /// Trials predicted before the push.
    pub predicted: usize,
    /// Of those, matched to the true label (Sec. 7.2.2 class matching on earlier trials).
    pub correct: usize,
    /// `correct / predicted`.
    pub accuracy: Option<f64>,
    /// Accuracy over the predicted trials among the last [`LAST_TRIALS`] (or all, if fewer).
    pub accuracy_last: Option<f64>,
    /// How many trials `accuracy_last` is over.
    pub last_predicted: usize,
    /// Sec. 7.2.2's strict form over the same last trials: also the effect fell into the predicted class.
    pub strict_accuracy_last: Option<f64>,
    /// The learner's number of classes at the last prediction.
    pub k_star_last: Option<usize>,
    /// Per object: trials of each label (in the scheme's order), and failures.
    pub labels_per_object: Vec<(String, Vec<usize>, usize)>,
    /// The label names.
    pub label_names: Vec<String>,
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

/// Computes the summary of a campaign log.
pub fn summarise(log: &Log) -> Summary {
    let spec = &log.header.spec;
    let names: Vec<String> = spec.labels.names().iter().map(|s| s.to_string()).collect();
    let predicted: Vec<_> = log.trials.iter().filter_map(|r| r.prediction.as_ref()).collect();
    let skip = log.trials.len().saturating_sub(LAST_TRIALS);
    let last: Vec<_> = log.trials[skip..]
        .iter()
        .filter_map(|r| r.prediction.as_ref())
        .collect();
    let mut per: BTreeMap<&str, (Vec<usize>, usize)> = BTreeMap::new();
    for o in &spec.objects {
        per.insert(&o.name, (vec![0; names.len()], 0));
    }
    for r in &log.trials {
        let e = per
            .entry(&r.planned.object)
            .or_insert_with(|| (vec![0; names.len()], 0));
        if r.failure.is_some() {
            e.1 += 1;
        }
        if let Some(c) = e.0.get_mut(r.truth.class) {
            *c += 1;
        }
    }
    let order: Vec<&str> = spec.objects.iter().map(|o| o.name.as_str()).collect();
    Summary {
        scene: spec.scene.clone(),
        learner: format!("{}{}", spec.learner, if spec.frc { " (FRC)" } else { "" }),
        trials: log.trials.len(),
        failures: log.trials.iter().filter(|r| r.failure.is_some()).count(),
        predicted: predicted.len(),
        correct: predicted.iter().filter(|p| p.correct).count(),
        accuracy: ratio(predicted.iter().filter(|p| p.correct).count(), predicted.len()),
        accuracy_last: ratio(last.iter().filter(|p| p.correct).count(), last.len()),
        last_predicted: last.len(),
        strict_accuracy_last: ratio(last.iter().filter(|p| p.correct_strict).count(), last.len()),
        k_star_last: predicted.last().map(|p| p.k_star),
        labels_per_object: order
            .iter()
            .map(|o| {
                let (c, f) = per.get(o).cloned().unwrap_or_default();
                (o.to_string(), c, f)
            })
            .collect(),
        label_names: names,
    }
}

/// The summary as a plain-text table for the terminal.
pub fn summary_table(s: &Summary) -> String {
    let pct = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{:.1}%", 100.0 * v));
    let mut t = String::new();
    let _ = writeln!(t, "campaign  {} scene, {}", s.scene, s.learner);
    let _ = writeln!(
        t,
        "trials    {} logged, {} perception failures, {} predicted before the push",
        s.trials, s.failures, s.predicted
    );
    let _ = writeln!(
        t,
        "predict-before-push accuracy   all {}   last {} predicted {}   (strict {})   k* {}",
        pct(s.accuracy),
        s.last_predicted,
        pct(s.accuracy_last),
        pct(s.strict_accuracy_last),
        s.k_star_last.map_or("—".into(), |k| k.to_string())
    );
    let _ = write!(t, "  {:<22}", "object");
    for n in &s.label_names {
        let _ = write!(t, " {n:>12}");
    }
    let _ = writeln!(t, " {:>9}", "failures");
    for (o, c, f) in &s.labels_per_object {
        let _ = write!(t, "  {o:<22}");
        for n in c {
            let _ = write!(t, " {n:>12}");
        }
        let _ = writeln!(t, " {f:>9}");
    }
    t
}

/// The predict-before-push accuracy over the campaign: per trial with a
/// prediction, the cumulative accuracy and that of the last [`WINDOW`]
/// predictions.
pub fn accuracy_curve(log: &Log) -> Vec<(usize, f64, f64)> {
    let mut out = Vec::new();
    let mut hits: Vec<bool> = Vec::new();
    for r in &log.trials {
        if let Some(p) = &r.prediction {
            hits.push(p.correct);
            let n = hits.len();
            let cum = hits.iter().filter(|&&h| h).count() as f64 / n as f64;
            let w = &hits[n.saturating_sub(WINDOW)..];
            let win = w.iter().filter(|&&h| h).count() as f64 / w.len() as f64;
            out.push((r.planned.trial + 1, cum, win));
        }
    }
    out
}

const LABEL_COLOURS: [RGBColor; 3] = [RGBColor(214, 39, 40), RGBColor(31, 119, 180), RGBColor(44, 160, 44)];

fn plot_err(path: &Path, e: impl std::fmt::Display) -> RigError {
    RigError::io(path, e)
}

/// Draws every trial's true path on the table from above, coloured by its
/// ground-truth label (red rolling, blue translating / non-rolling, green
/// toppling; Fig. 7.32's colours).
pub fn trajectories_plot(log: &Log, path: &Path) -> Result<()> {
    let names = log.header.spec.labels.names();
    let pts: Vec<[f64; 2]> = log
        .trials
        .iter()
        .flat_map(|r| r.truth.motion.path.iter().copied())
        .collect();
    if pts.is_empty() {
        return Err(RigError::Usage("no trajectory to draw".into()));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    let pad = 0.02;
    let text = font_ready();
    let root = BitMapBackend::new(path, (760, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    let mut b = ChartBuilder::on(&root);
    b.margin(14);
    if text {
        b.caption("Object paths from above, by ground truth", ("sans-serif", 20))
            .x_label_area_size(40)
            .y_label_area_size(56);
    }
    let mut chart = b
        .build_cartesian_2d((y0 - pad)..(y1 + pad), (x0 - pad)..(x1 + pad))
        .map_err(|e| plot_err(path, e))?;
    if text {
        chart
            .configure_mesh()
            .x_desc("world y (m), the push direction")
            .y_desc("world x (m)")
            .draw()
            .map_err(|e| plot_err(path, e))?;
    }
    let mut labelled = [false; 3];
    for r in &log.trials {
        let c = LABEL_COLOURS[r.truth.class.min(2)];
        let s = chart
            .draw_series(LineSeries::new(
                r.truth.motion.path.iter().map(|p| (p[1], p[0])),
                c.mix(0.7).stroke_width(1),
            ))
            .map_err(|e| plot_err(path, e))?;
        let k = r.truth.class.min(2);
        if text && !labelled[k] {
            labelled[k] = true;
            s.label(names.get(k).copied().unwrap_or("?"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        }
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| plot_err(path, e))?;
    }
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}

/// A perception failure's reason without its figures: the first clause,
/// cut before the first number ("no arm–object contact detected in 64
/// frames (…)" → "no arm–object contact detected").
fn reason_kind(reason: &str) -> &str {
    let head = reason.split(':').next().unwrap_or(reason);
    let head = &head[..head.find(|c: char| c.is_ascii_digit()).unwrap_or(head.len())];
    head.trim().trim_end_matches(" in").trim()
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| RigError::io(path, e))
}

/// Writes `dir/report/`: `report.md`, `summary.json`, `predictions.csv`,
/// `accuracy.csv`, `accuracy.png`, `trajectories.png` (and keeps the
/// example frames the campaign wrote in `frames/`). Returns `report.md`'s path.
pub fn write_report(dir: &Path, log: &Log) -> Result<PathBuf> {
    let out = dir.join("report");
    std::fs::create_dir_all(&out).map_err(|e| RigError::io(&out, e))?;
    let s = summarise(log);
    write(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&s).map_err(|e| RigError::io(&out, e))?,
    )?;
    let mut csv = String::from(
        "trial,object,pose,truth,predicted_class,matched_label,correct,correct_strict,k_star,effect_class,failure\n",
    );
    for r in &log.trials {
        let p = r.prediction.as_ref();
        let opt = |v: Option<usize>| v.map_or(String::new(), |v| v.to_string());
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            r.planned.trial,
            r.planned.object,
            r.planned.pose,
            r.truth.label,
            opt(p.and_then(|p| p.class)),
            p.and_then(|p| p.matched_label.clone()).unwrap_or_default(),
            p.map_or(String::new(), |p| p.correct.to_string()),
            p.map_or(String::new(), |p| p.correct_strict.to_string()),
            opt(p.map(|p| p.k_star)),
            opt(p.and_then(|p| p.effect_class)),
            r.failure.as_deref().unwrap_or("").replace([',', '\n'], ";"),
        );
    }
    write(&out.join("predictions.csv"), &csv)?;
    let curve = accuracy_curve(log);
    let mut acsv = String::from("trial,cumulative_accuracy,window_accuracy\n");
    for (t, c, w) in &curve {
        let _ = writeln!(acsv, "{t},{c:.6},{w:.6}");
    }
    write(&out.join("accuracy.csv"), &acsv)?;
    let mut images = Vec::new();
    if !curve.is_empty() {
        let x: Vec<f64> = curve.iter().map(|c| c.0 as f64).collect();
        let cum: Vec<f64> = curve.iter().map(|c| c.1).collect();
        let win: Vec<f64> = curve.iter().map(|c| c.2).collect();
        let zeros = vec![0.0; x.len()];
        let window = format!("last {WINDOW} predictions");
        let switch = (log.header.spec.switch * log.header.spec.len() as f64).round();
        line_bands(
            &out.join("accuracy.png"),
            "Predict-before-push accuracy",
            "trial",
            "accuracy",
            &[
                Band {
                    name: "cumulative",
                    x: &x,
                    mean: &cum,
                    std: &zeros,
                },
                Band {
                    name: &window,
                    x: &x,
                    mean: &win,
                    std: &zeros,
                },
            ],
            Some(switch),
        )?;
        images.push((
            "Predict-before-push accuracy (dashed: the switch to self-supervised learning)",
            "accuracy.png",
        ));
    }
    if log.trials.iter().any(|r| !r.truth.motion.path.is_empty()) {
        trajectories_plot(log, &out.join("trajectories.png"))?;
        images.push((
            "Object paths from above, coloured by ground truth (Fig. 7.32)",
            "trajectories.png",
        ));
    }
    let pct = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{:.1}%", 100.0 * v));
    let spec = &log.header.spec;
    let mut md = String::new();
    let _ = writeln!(md, "# Push campaign: {} scene\n", spec.scene);
    let _ = writeln!(
        md,
        "{} trials, learner {}, input view `{}`, output view `{}`, α = {}, phase switch at {} of the campaign, seed {}.\n",
        s.trials, s.learner, spec.input, spec.output, spec.alpha, spec.switch, spec.seed
    );
    let _ = writeln!(md, "| measure | value |\n| --- | --- |");
    let _ = writeln!(md, "| trials logged | {} |", s.trials);
    let _ = writeln!(md, "| perception failures | {} |", s.failures);
    let _ = writeln!(md, "| predicted before the push | {} |", s.predicted);
    let _ = writeln!(md, "| predict-before-push accuracy, all | {} |", pct(s.accuracy));
    let _ = writeln!(
        md,
        "| … over the last {} trials ({} predicted) | {} |",
        LAST_TRIALS.min(s.trials),
        s.last_predicted,
        pct(s.accuracy_last)
    );
    let _ = writeln!(
        md,
        "| … strict (effect also in the predicted class) | {} |",
        pct(s.strict_accuracy_last)
    );
    let _ = writeln!(
        md,
        "| classes k* at the last prediction | {} |\n",
        s.k_star_last.map_or("—".into(), |k| k.to_string())
    );
    let _ = writeln!(
        md,
        "Accuracy: the class predicted from the object features before the push, matched to the \
         ground-truth label most frequent among the earlier trials whose effect fell into that class \
         (Sec. 7.2.2). Ground truth comes from the simulator's true motion (`crates/rig/src/truth.rs`) \
         and is used for scoring only.\n"
    );
    let _ = writeln!(md, "## Ground-truth labels per object\n");
    let _ = write!(md, "| object |");
    for n in &s.label_names {
        let _ = write!(md, " {n} |");
    }
    let _ = writeln!(md, " perception failures |");
    let _ = writeln!(md, "|{}", " --- |".repeat(s.label_names.len() + 2));
    for (o, c, f) in &s.labels_per_object {
        let _ = write!(md, "| {o} |");
        for n in c {
            let _ = write!(md, " {n} |");
        }
        let _ = writeln!(md, " {f} |");
    }
    let _ = writeln!(md);
    if s.failures > 0 {
        let _ = writeln!(md, "## Perception failures\n");
        let mut by_pose: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
        let mut by_reason: BTreeMap<&str, usize> = BTreeMap::new();
        for r in &log.trials {
            let e = by_pose.entry(&r.planned.pose).or_default();
            e.0 += 1;
            if let Some(f) = &r.failure {
                e.1 += 1;
                *by_reason.entry(reason_kind(f)).or_default() += 1;
            }
        }
        let _ = writeln!(md, "| pose | trials | failures |\n| --- | --- | --- |");
        for (pose, (n, f)) in &by_pose {
            let _ = writeln!(md, "| {pose} | {n} | {f} |");
        }
        let _ = writeln!(md, "\n| reason | trials |\n| --- | --- |");
        for (reason, n) in &by_reason {
            let _ = writeln!(md, "| {reason} | {n} |");
        }
        let _ = writeln!(md, "\nEvery failure's full reason is in `predictions.csv`.\n");
    }
    for (caption, file) in &images {
        let _ = writeln!(md, "![{caption}]({file})\n\n*{caption}.*\n");
    }
    let frames = out.join("frames");
    if let Ok(rd) = std::fs::read_dir(&frames) {
        let mut files: Vec<String> = rd
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
            .filter(|f| f.ends_with(".png"))
            .collect();
        files.sort();
        if !files.is_empty() {
            let _ = writeln!(
                md,
                "## Example frames\n\nThe first trial of each object: the first video frame with the \
                 tracked path (red), the pre-push object mask, and the pre-push depth in false colour \
                 (near = warm, missing = black).\n"
            );
            for f in files {
                let _ = writeln!(md, "![{f}](frames/{f})");
            }
            let _ = writeln!(md);
        }
    }
    let _ = writeln!(
        md,
        "Files: `summary.json` (these numbers), `predictions.csv` (every trial), `accuracy.csv` (the curve), \
         `../campaign.jsonl` (the log: features, predictions, ground truth), `../model.json` (the learner)."
    );
    let p = out.join("report.md");
    write(&p, &md)?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::reason_kind;

    #[test]
    fn failure_reasons_are_grouped_without_their_figures() {
        assert_eq!(
            reason_kind("no arm–object contact detected in 64 frames (largest jump 47 pixels)"),
            "no arm–object contact detected"
        );
        assert_eq!(
            reason_kind("quadric fit failed: the object surface is near-vertical (plane normal z 0.1 < 0.3)"),
            "quadric fit failed"
        );
        assert_eq!(
            reason_kind("no object found: cloud tracker lost the object at frame 12"),
            "no object found"
        );
    }
}
