//! The figures of Sec. 7.2 drawn from an [`OnlineResult`] (curves of
//! Figs. 7.4–7.13, relevance bars of Figs. 7.9 and 7.14) and the thesis's
//! findings checked against measured figures.

use std::path::{Path, PathBuf};

use afford_learner::learner::LearnerKind as SsKind;
use serde::{Deserialize, Serialize};

use super::grid::{GridLearner, SsRelevance, Variant};
use super::{Curve, OnlineResult};
use crate::error::Result;
use crate::plot::{line_bands, relevance_bars, Band};
use crate::protocol::LearnerKind as SupKind;

#[derive(Clone, Copy, PartialEq)]
enum Metric {
    Discovery,
    Prediction,
}

struct Panel {
    file: &'static str,
    title: &'static str,
    metric: Metric,
    members: Vec<(GridLearner, Variant)>,
}

const PLAIN: Variant = Variant { pc: false, frc: false };
const FRC: Variant = Variant { pc: false, frc: true };

fn ss(kind: SsKind, relevance: SsRelevance) -> GridLearner {
    GridLearner::SelfSupervised { kind, relevance }
}

fn all4(l: GridLearner) -> impl Iterator<Item = (GridLearner, Variant)> {
    Variant::ALL.into_iter().map(move |v| (l, v))
}

fn pair(sup: SupKind, s: GridLearner) -> Vec<(GridLearner, Variant)> {
    all4(GridLearner::Supervised(sup)).chain(all4(s)).collect()
}

/// The panels of the three-class figures (7.4–7.8, 7.10/7.11).
fn three_class_panels() -> Vec<Panel> {
    use SsKind::*;
    use SsRelevance as R;
    let ss_all = GridLearner::SELF_SUPERVISED;
    let mut p = vec![
        Panel {
            file: "fig7.4-discovery",
            title: "Class discovery (Fig. 7.4)",
            metric: Metric::Discovery,
            members: ss_all.iter().map(|&l| (l, PLAIN)).collect(),
        },
        Panel {
            file: "fig7.5-somsom",
            title: "SOM ⇔ SOM with PC / FRC (Fig. 7.5)",
            metric: Metric::Prediction,
            members: all4(ss(SomSom, R::None)).collect(),
        },
        Panel {
            file: "fig7.5-sssom",
            title: "(SOM → SOM) ⇔ SOM with PC / FRC (Fig. 7.5)",
            metric: Metric::Prediction,
            members: all4(ss(SsSom, R::None)).collect(),
        },
        Panel {
            file: "fig7.6-lvq1",
            title: "LVQ1 vs (SOM → LVQ1) ⇔ SOM (Fig. 7.6)",
            metric: Metric::Prediction,
            members: pair(SupKind::Lvq1, ss(SsLvq, R::None)),
        },
        Panel {
            file: "fig7.6-glvq",
            title: "GLVQ vs (SOM → GLVQ) ⇔ SOM (Fig. 7.6)",
            metric: Metric::Prediction,
            members: pair(SupKind::Glvq, ss(SsGlvq, R::None)),
        },
        Panel {
            file: "fig7.7-rlvq1",
            title: "RLVQ1 vs (SOM → RLVQ1) ⇔ SOM (Fig. 7.7)",
            metric: Metric::Prediction,
            members: pair(SupKind::Rlvq1, ss(SsLvq, R::Rlvq)),
        },
        Panel {
            file: "fig7.7-grlvq",
            title: "GRLVQ vs (SOM → GRLVQ) ⇔ SOM (Fig. 7.7)",
            metric: Metric::Prediction,
            members: pair(SupKind::Grlvq, ss(SsGlvq, R::Grlvq)),
        },
        Panel {
            file: "fig7.8-fc2lvq1",
            title: "FC2LVQ1 vs (SOM → FC2LVQ1) ⇔ SOM (Fig. 7.8)",
            metric: Metric::Prediction,
            members: pair(SupKind::Fc2Lvq1, ss(SsLvq, R::Fc2)),
        },
        Panel {
            file: "fig7.8-fc2glvq",
            title: "FC2GLVQ vs (SOM → FC2GLVQ) ⇔ SOM (Fig. 7.8)",
            metric: Metric::Prediction,
            members: pair(SupKind::Fc2Glvq, ss(SsGlvq, R::Fc2)),
        },
    ];
    for (file, title, v) in [
        (
            "fig7.10-plain",
            "Self-supervised learners (Figs. 7.10/7.11)",
            Variant::ALL[0],
        ),
        (
            "fig7.10-pc",
            "Self-supervised learners, PC (Figs. 7.10/7.11)",
            Variant::ALL[1],
        ),
        (
            "fig7.10-frc",
            "Self-supervised learners, FRC (Figs. 7.10/7.11)",
            Variant::ALL[2],
        ),
        (
            "fig7.10-pc-frc",
            "Self-supervised learners, PC+FRC (Figs. 7.10/7.11)",
            Variant::ALL[3],
        ),
    ] {
        p.push(Panel {
            file,
            title,
            metric: Metric::Prediction,
            members: ss_all.iter().map(|&l| (l, v)).collect(),
        });
    }
    p
}

/// The panels of the five-class figures (7.12, 7.13).
fn five_class_panels() -> Vec<Panel> {
    use SsKind::*;
    let sss = [SsSom, SsLvq, SsGlvq].map(|k| ss(k, SsRelevance::None));
    let mut pred: Vec<(GridLearner, Variant)> = sss.iter().flat_map(|&l| [(l, PLAIN), (l, FRC)]).collect();
    for k in [SupKind::Glvq, SupKind::Grlvq, SupKind::Fc1Glvq, SupKind::Srng] {
        pred.push((GridLearner::Supervised(k), PLAIN));
    }
    vec![
        Panel {
            file: "fig7.12-discovery",
            title: "Class discovery (Fig. 7.12)",
            metric: Metric::Discovery,
            members: sss.iter().map(|&l| (l, PLAIN)).collect(),
        },
        Panel {
            file: "fig7.13-prediction",
            title: "Class prediction (Fig. 7.13)",
            metric: Metric::Prediction,
            members: pred,
        },
    ]
}

fn draw(dir: &Path, tag: &str, r: &OnlineResult, panels: &[Panel]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for p in panels {
        let curves: Vec<&Curve> = p
            .members
            .iter()
            .filter_map(|&(l, v)| r.curve(l, v))
            .filter(|c| p.metric == Metric::Prediction || !c.discovery_mean.is_empty())
            .collect();
        if curves.is_empty() {
            continue;
        }
        let lines: Vec<Band<'_>> = curves
            .iter()
            .map(|c| {
                let (mean, std) = match p.metric {
                    Metric::Discovery => (&c.discovery_mean, &c.discovery_std),
                    Metric::Prediction => (&c.prediction_mean, &c.prediction_std),
                };
                Band {
                    name: &c.name,
                    x: &c.steps,
                    mean,
                    std,
                }
            })
            .collect();
        let path = dir.join(format!("{}-{tag}.png", p.file));
        let y = match p.metric {
            Metric::Discovery => "class discovery",
            Metric::Prediction => "class prediction",
        };
        let title = format!("{} — {}, {} epoch(s)", p.title, r.dataset, r.protocol.epochs);
        line_bands(&path, &title, "training samples", y, &lines, Some(r.switch_at))?;
        written.push(path);
    }
    Ok(written)
}

/// Which of the thesis's figure layouts a run is drawn in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureSet {
    /// Figs. 7.4–7.11 and the relevance bars of Fig. 7.9: the three-class
    /// set of Sec. 7.2.4, and the layout for a user's own two-view data.
    ThreeClass,
    /// Figs. 7.12–7.13 and the relevance bars of Fig. 7.14: the five-class
    /// sets of Sec. 7.2.5.
    FiveClass,
}

/// Draws every figure of `result` into `dir` in the layout `set`, file
/// names ending in `-{tag}` (e.g. `fig7.6-lvq1-2ep.png`), and the relevance
/// bar plots (Fig. 7.9 or 7.14). Panels whose learners were not run are
/// skipped. Returns the files written.
pub fn write_figures(dir: &Path, tag: &str, result: &OnlineResult, set: FigureSet) -> Result<Vec<PathBuf>> {
    let five = set == FigureSet::FiveClass;
    let panels = if five {
        five_class_panels()
    } else {
        three_class_panels()
    };
    let mut written = draw(dir, tag, result, &panels)?;
    let training: Vec<(String, Vec<f64>)> = result
        .relevances
        .iter()
        .filter(|(n, _, _)| GridLearner::parse(n).is_ok_and(has_training_relevance))
        .map(|(n, t, _)| (n.clone(), t.clone()))
        .collect();
    let frc: Vec<(String, Vec<f64>)> = result
        .relevances
        .iter()
        .filter(|(n, _, _)| GridLearner::parse(n).is_ok_and(|l| l.is_self_supervised() || !five))
        .map(|(n, _, f)| (format!("{n} FRC"), f.clone()))
        .collect();
    let fig = if five { "fig7.14" } else { "fig7.9" };
    for (kind, series) in [("training", training), ("frc", frc)] {
        for (i, chunk) in series.chunks(8).enumerate() {
            let path = dir.join(format!(
                "{fig}-relevance-{kind}-{}{tag}.png",
                if i > 0 { format!("{i}-") } else { String::new() }
            ));
            let title = format!(
                "Mean final relevances ({kind}) — {}, {} epoch(s)",
                result.dataset, result.protocol.epochs
            );
            relevance_bars(&path, &title, &result.input_names, chunk)?;
            written.push(path);
        }
    }
    Ok(written)
}

fn has_training_relevance(l: GridLearner) -> bool {
    match l {
        GridLearner::SelfSupervised { relevance, .. } => relevance != SsRelevance::None,
        GridLearner::Supervised(k) => k.has_relevance(),
    }
}

/// One of the thesis's findings (issue acceptance), checked on measurements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// Short identifier (`fig7.4`, …).
    pub id: String,
    /// The thesis's claim as a measurable check.
    pub claim: String,
    /// Whether the measurement bears it out.
    pub reproduced: bool,
    /// The figures behind the verdict.
    pub figures: String,
}

fn end(c: &Curve, metric: Metric) -> f64 {
    match metric {
        Metric::Discovery => *c.discovery_mean.last().unwrap_or(&f64::NAN),
        Metric::Prediction => *c.prediction_mean.last().unwrap_or(&f64::NAN),
    }
}

/// Spearman rank correlation of `v` with its index (no ties expected).
fn spearman_with_index(v: &[f64]) -> f64 {
    let n = v.len();
    if n < 2 {
        return f64::NAN;
    }
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut rank = vec![0.0; n];
    for (r, &i) in idx.iter().enumerate() {
        rank[i] = r as f64;
    }
    let d2: f64 = rank.iter().enumerate().map(|(i, &r)| (i as f64 - r).powi(2)).sum();
    1.0 - 6.0 * d2 / (n as f64 * (n as f64 * n as f64 - 1.0))
}

/// Checks the five findings of Sec. 7.2 that the issue names on whichever
/// results are given: `three2`/`three100` the three-class runs over 2 and
/// 100 epochs, `five_large` the large five-class run. A finding whose
/// result or learners are missing is left out.
pub fn check_findings(
    three2: Option<&OnlineResult>,
    three100: Option<&OnlineResult>,
    five_large: Option<&OnlineResult>,
) -> Vec<Finding> {
    use SsKind::*;
    let mut out = Vec::new();
    let somsom = ss(SomSom, SsRelevance::None);
    let sssom = ss(SsSom, SsRelevance::None);
    if let Some(r) = three2 {
        // 1. Fig. 7.4.
        let half = r.mean_run_length / 2.0;
        let mut parts = Vec::new();
        let mut ok = true;
        for l in [somsom, sssom] {
            if let Some(c) = r.curve(l, PLAIN) {
                let best = c
                    .steps
                    .iter()
                    .zip(&c.discovery_mean)
                    .filter(|(s, _)| **s <= half + 1e-9)
                    .map(|(_, d)| *d)
                    .fold(0.0f64, f64::max);
                let first = c
                    .steps
                    .iter()
                    .zip(&c.discovery_mean)
                    .find(|(_, d)| **d >= 0.95)
                    .map(|(s, _)| *s);
                ok &= best >= 0.95;
                parts.push(format!(
                    "{}: best in first half {:.3}, end {:.3}, first ≥ 0.95 at {}",
                    l.notation(),
                    best,
                    end(c, Metric::Discovery),
                    first.map_or("never".into(), |s| format!("sample {s:.0} of {:.0}", r.mean_run_length))
                ));
            }
        }
        if !parts.is_empty() {
            out.push(Finding {
                id: "fig7.4".into(),
                claim: "Class discovery on the three-class set reaches ≥ 95% within the first half of the 2-epoch run"
                    .into(),
                reproduced: ok,
                figures: parts.join("; "),
            });
        }
    }
    // 2. Fig. 7.5.
    for (r, tag) in [(three2, "2 epochs"), (three100, "100 epochs")] {
        let Some(r) = r else { continue };
        let mut parts = Vec::new();
        let mut ok = true;
        for l in [somsom, sssom] {
            if let (Some(p), Some(b)) = (r.curve(l, PLAIN), r.curve(l, Variant::ALL[3])) {
                let (e0, e1) = (end(p, Metric::Prediction), end(b, Metric::Prediction));
                ok &= e1 > e0;
                parts.push(format!("{}: plain {e0:.3} → PC+FRC {e1:.3}", l.notation()));
            }
        }
        if !parts.is_empty() {
            out.push(Finding {
                id: format!("fig7.5 ({tag})"),
                claim: format!(
                    "PC with FRC improves the end-of-training class prediction of SOM ⇔ SOM and (SOM → SOM) ⇔ SOM ({tag})"
                ),
                reproduced: ok,
                figures: parts.join("; "),
            });
        }
    }
    // 3. Fig. 7.6.
    if let Some(r) = three2 {
        let mut parts = Vec::new();
        let mut ok = true;
        for (s, sup) in [
            (ss(SsLvq, SsRelevance::None), SupKind::Lvq1),
            (ss(SsGlvq, SsRelevance::None), SupKind::Glvq),
        ] {
            if let (Some(a), Some(b)) = (r.curve(s, PLAIN), r.curve(GridLearner::Supervised(sup), PLAIN)) {
                let mean = |c: &Curve| c.prediction_mean.iter().sum::<f64>() / c.prediction_mean.len() as f64;
                let (ea, eb) = (end(a, Metric::Prediction), end(b, Metric::Prediction));
                ok &= ea > eb;
                parts.push(format!(
                    "{} {ea:.3} vs {} {eb:.3} at the end (curve means {:.3} vs {:.3})",
                    s.notation(),
                    sup.name(),
                    mean(a),
                    mean(b)
                ));
            }
        }
        if !parts.is_empty() {
            out.push(Finding {
                id: "fig7.6".into(),
                claim: "With random initialisation over 2 epochs, (SOM → LVQ1) ⇔ SOM predicts better than LVQ1 and \
                        (SOM → GLVQ) ⇔ SOM better than GLVQ"
                    .into(),
                reproduced: ok,
                figures: parts.join("; "),
            });
        }
    }
    if let Some(r) = five_large {
        // 4. Fig. 7.13, right.
        let g = ss(SsGlvq, SsRelevance::None);
        if let (Some(a), Some(b)) = (r.curve(g, FRC), r.curve(sssom, FRC)) {
            let (ea, eb) = (end(a, Metric::Prediction), end(b, Metric::Prediction));
            out.push(Finding {
                id: "fig7.13".into(),
                claim: "On the large five-class set, SSGLVQ (FRC) ends above SSSOM (FRC)".into(),
                reproduced: ea > eb,
                figures: format!("SSGLVQ (FRC) {ea:.3} vs SSSOM (FRC) {eb:.3} at the end"),
            });
        }
        // 5. Fig. 7.14.
        if let Some((_, _, w)) = r.relevances.iter().find(|(n, _, _)| *n == g.notation()) {
            if w.len() >= 4 {
                let mut order: Vec<usize> = (0..w.len()).collect();
                order.sort_by(|&a, &b| w[b].total_cmp(&w[a]));
                let rank2 = order.iter().position(|&i| i == 1).unwrap_or(0) + 1;
                let rho = spearman_with_index(&w[2..]);
                let ok = order[0] == 0 && rank2 + 3 > w.len() && rho <= -0.7;
                out.push(Finding {
                    id: "fig7.14".into(),
                    claim: "FRC on SSGLVQ gives input dimension 1 the largest weight, dimension 2 one of the \
                            smallest (among the three smallest), and weights generally falling from dimension 3 \
                            on (Spearman ρ ≤ −0.7 against the dimension index)"
                        .into(),
                    reproduced: ok,
                    figures: format!(
                        "largest: dimension {}; dimension 2 ranks {rank2} of {}; ρ(dims 3–{}) = {rho:.2}; weights {}",
                        order[0] + 1,
                        w.len(),
                        w.len(),
                        w.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(" ")
                    ),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_sequences() {
        assert!((spearman_with_index(&[5.0, 4.0, 3.0, 1.0]) + 1.0).abs() < 1e-12);
        assert!((spearman_with_index(&[1.0, 2.0, 3.0]) - 1.0).abs() < 1e-12);
    }
}
