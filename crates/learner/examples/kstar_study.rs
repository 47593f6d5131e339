//! The k* study of `docs/kstar.md` (options (a)–(c) of that note): for
//! each data set, learner kind and option, 10-fold cross-validation over
//! several seeds, reporting mean k*, the fraction of folds with the true
//! k, class discovery and class prediction (Sec. 7.2.2).
//!
//! `cargo run --release -p afford-learner --example kstar_study -- DATASET EPOCHS SEEDS [remedies]`
//!
//! DATASET: `three` (Sec. 7.2.1.1), `blobs2` or `blobs5` (the same recipe
//! with 2 or 5 classes, centres below); EPOCHS e.g. 2 or 100; SEEDS the
//! number of seeds (1..=SEEDS). With `remedies`, only the default and the
//! options (d) win-weighted meta-clustering and (e) k* by stability are
//! run (the learner-fidelity study's remaining remedies).

use afford_learner::classify::{ClusterWeights, OutputFeatures};
use afford_learner::discovery::OutputRelevanceFeedback;
use afford_learner::meta::KSelection;
use afford_learner::prelude::*;
use afford_learner::synthetic::three_class_noise_variances;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Output/input centres of the two-class set.
const TWO_OUT: [[f64; 2]; 2] = [[0.25, 0.25], [0.75, 0.75]];
const TWO_IN: [[f64; 2]; 2] = [[0.25, 0.75], [0.75, 0.25]];
/// Output/input centres of the five-class set (well separated, layouts differ).
const FIVE_OUT: [[f64; 2]; 5] = [[0.2, 0.2], [0.8, 0.2], [0.5, 0.5], [0.2, 0.8], [0.8, 0.8]];
const FIVE_IN: [[f64; 2]; 5] = [[0.5, 0.15], [0.15, 0.5], [0.85, 0.5], [0.3, 0.85], [0.7, 0.85]];

/// The recipe of Sec. 7.2.1.1 (33 pairs per class, covariance 0.0005·I in
/// the first two dimensions, 11 dimensions `x₁ + N(0, v)`) with other centres.
fn blobs(inputs: &[[f64; 2]], outputs: &[[f64; 2]], seed: u64) -> DualViewData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let core = Normal::new(0.0, 0.0005f64.sqrt()).unwrap();
    let noise: Vec<Normal<f64>> = three_class_noise_variances()
        .iter()
        .map(|v| Normal::new(0.0, v.sqrt()).unwrap())
        .collect();
    let view = |c: [f64; 2], rng: &mut ChaCha8Rng| -> Vec<f64> {
        let x1 = c[0] + core.sample(rng);
        let mut v = vec![x1, c[1] + core.sample(rng)];
        v.extend(noise.iter().map(|n| x1 + n.sample(rng)));
        v
    };
    let mut d = DualViewData {
        inputs: Vec::new(),
        outputs: Vec::new(),
        labels: Vec::new(),
    };
    for class in 0..inputs.len() {
        for _ in 0..33 {
            d.inputs.push(view(inputs[class], &mut rng));
            d.outputs.push(view(outputs[class], &mut rng));
            d.labels.push(class);
        }
    }
    d
}

/// How the output view is trained.
#[derive(Clone, Copy, PartialEq)]
enum Training {
    /// Algorithm 5 as it is.
    Plain,
    /// (b) Sec. 5.3.2.1 selection fed back every epoch, from that epoch's relevance.
    Feedback,
    /// (b) the same with the running mean of Eq. 5.13 over refreshes.
    FeedbackMean,
    /// (b) the relevance itself (not the selection) as the metric.
    Soft,
    /// (b) soft, with the running mean of Eq. 5.13.
    SoftMean,
    /// (b) soft, refreshed at every step with the running mean of Eq. 5.13
    /// (wins still counted per epoch).
    SoftStep,
}

/// One evaluated option: how the output view is trained, the classifier
/// parameters and how the meta-clustering chooses k*.
struct Opt {
    name: &'static str,
    training: Training,
    params: ClassifierParams,
    selection: KSelection,
}

#[derive(Default, Clone)]
struct Tally {
    k: Vec<usize>,
    disc: Vec<f64>,
    pred: Vec<f64>,
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let dataset = args.next().unwrap_or_else(|| "three".into());
    let epochs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(2);
    let seeds: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(3);
    let remedies = args.next().as_deref() == Some("remedies");
    let p = |cluster_on, output_features| ClassifierParams {
        culling: false,
        cluster_on,
        output_features,
        ..Default::default()
    };
    let weighted = |cluster_on, output_features| ClassifierParams {
        cluster_weights: ClusterWeights::Wins,
        ..p(cluster_on, output_features)
    };
    let stability = KSelection::Stability { resamples: 10 };
    use ClusterOn::*;
    use OutputFeatures::*;
    use Training::*;
    let opts = [
        Opt {
            name: "all prototypes, all features (Sec. 4.2.2.1)",
            training: Plain,
            params: p(All, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "winners (wins > 0), the previous default",
            training: Plain,
            params: p(Winners, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(a) winners, Sec. 5.3.2.1 features",
            training: Plain,
            params: p(Winners, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(c) wins >= mean",
            training: Plain,
            params: p(AboveMeanWins, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(a)+(c), the default",
            training: Plain,
            params: p(AboveMeanWins, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b) selection fed back per epoch, winners of last epoch",
            training: Feedback,
            params: p(Winners, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b)+(c)",
            training: Feedback,
            params: p(AboveMeanWins, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b)+(a)+(c)",
            training: Feedback,
            params: p(AboveMeanWins, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b, Eq. 5.13 mean) selection fed back, winners",
            training: FeedbackMean,
            params: p(Winners, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b, Eq. 5.13 mean)+(c)",
            training: FeedbackMean,
            params: p(AboveMeanWins, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b, Eq. 5.13 mean)+(a)+(c)",
            training: FeedbackMean,
            params: p(AboveMeanWins, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft) λ fed back, winners",
            training: Soft,
            params: p(Winners, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft)+(c)",
            training: Soft,
            params: p(AboveMeanWins, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft)+(a)+(c)",
            training: Soft,
            params: p(AboveMeanWins, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft, Eq. 5.13 mean) λ fed back, winners",
            training: SoftMean,
            params: p(Winners, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft, Eq. 5.13 mean)+(c)",
            training: SoftMean,
            params: p(AboveMeanWins, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft, Eq. 5.13 mean)+(a)+(c)",
            training: SoftMean,
            params: p(AboveMeanWins, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft, Eq. 5.13 mean, every step) winners",
            training: SoftStep,
            params: p(Winners, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft, Eq. 5.13 mean, every step)+(c)",
            training: SoftStep,
            params: p(AboveMeanWins, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(b soft, Eq. 5.13 mean, every step)+(a)+(c)",
            training: SoftStep,
            params: p(AboveMeanWins, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(d) win-weighted meta-clustering, winners, all features",
            training: Plain,
            params: weighted(All, Metric),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(d)+(a) win-weighted, Sec. 5.3.2.1 features",
            training: Plain,
            params: weighted(All, Relevant),
            selection: KSelection::Vote,
        },
        Opt {
            name: "(e) k* by stability (10 resamples), (a)+(c) otherwise",
            training: Plain,
            params: p(AboveMeanWins, Relevant),
            selection: stability,
        },
        Opt {
            name: "(e) stability, all prototypes, all features",
            training: Plain,
            params: p(All, Metric),
            selection: stability,
        },
        Opt {
            name: "(d)+(e) win-weighted, stability, Sec. 5.3.2.1 features",
            training: Plain,
            params: weighted(All, Relevant),
            selection: stability,
        },
    ];
    let opts: Vec<Opt> = if remedies {
        opts.into_iter()
            .filter(|o| {
                o.name.starts_with("(a)+(c), the default") || o.name.starts_with("(d)") || o.name.starts_with("(e)")
            })
            .collect()
    } else {
        opts.into_iter().collect()
    };
    let true_k = match dataset.as_str() {
        "three" => 3,
        "blobs2" => 2,
        "blobs5" => 5,
        other => panic!("unknown data set {other}"),
    };
    let mut tallies = vec![vec![Tally::default(); LearnerKind::ALL.len()]; opts.len()];
    for seed in 1..=seeds {
        let data = match true_k {
            3 => three_class_dual_view(seed),
            2 => blobs(&TWO_IN, &TWO_OUT, seed),
            _ => blobs(&FIVE_IN, &FIVE_OUT, seed),
        };
        let mut order: Vec<usize> = (0..data.len()).collect();
        order.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        for f in 0..10 {
            let test: Vec<usize> = order.iter().copied().skip(f).step_by(10).collect();
            let train: Vec<usize> = order.iter().copied().filter(|i| !test.contains(i)).collect();
            let (tr, te) = (data.select(&train), data.select(&test));
            for (ki, &kind) in LearnerKind::ALL.iter().enumerate() {
                for training in [Plain, Feedback, FeedbackMean, Soft, SoftMean, SoftStep] {
                    if !opts.iter().any(|o| o.training == training) {
                        continue;
                    }
                    let feedback = training != Plain;
                    let planned = (epochs * tr.len()) as u64;
                    let mut params = LearnerParams::thesis(kind, 13, 13, planned);
                    params.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.inputs)?);
                    params.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.outputs)?);
                    params.seed = seed * 100 + f as u64;
                    let mut l = SelfSupervisedLearner::new(params)?;
                    let mut fb = OutputRelevanceFeedback::new(tr.len() as u64, l.output().codebook().len())?;
                    if matches!(training, Feedback | Soft) {
                        fb = fb.without_running_mean();
                    }
                    if training == SoftStep {
                        fb = OutputRelevanceFeedback::new(1, l.output().codebook().len())?
                            .with_win_window(tr.len() as u64)?;
                    }
                    if matches!(training, Soft | SoftMean | SoftStep) {
                        fb = fb.with_soft_weights();
                    }
                    for _ in 0..epochs {
                        for i in 0..tr.len() {
                            if feedback {
                                fb.partial_fit(&mut l, &tr.inputs[i], &tr.outputs[i])?;
                            } else {
                                l.partial_fit(&tr.inputs[i], &tr.outputs[i])?;
                            }
                        }
                    }
                    for (oi, o) in opts.iter().enumerate().filter(|(_, o)| o.training == training) {
                        let meta = afford_learner::meta::MetaClusterParams {
                            selection: o.selection,
                            ..l.params().meta.clone()
                        };
                        l.set_meta_params(meta)?;
                        let c = if feedback {
                            l.classifier_with_wins(o.params, fb.window_wins())?
                        } else {
                            l.classifier(o.params)?
                        };
                        let s = score(&c, &tr.outputs, &tr.labels, &te.inputs, &te.outputs, &te.labels)?;
                        let t = &mut tallies[oi][ki];
                        t.k.push(s.k_star);
                        t.disc.push(s.discovery);
                        t.pred.push(s.prediction);
                    }
                }
            }
        }
    }
    let title = match true_k {
        3 => "Three-class set",
        2 => "2 blobs",
        _ => "5 blobs",
    };
    println!("\n### {title}, {epochs} epochs, {seeds} seeds × 10 folds (true k = {true_k})\n");
    println!("k* and discovery depend only on the output view, which every kind trains identically; prediction is per kind.\n");
    println!("| option | mean k* | k* = {true_k} | discovery | prediction SOM⇔SOM | SSSOM | SSLVQ | SSGLVQ |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    for (oi, o) in opts.iter().enumerate() {
        let t0 = &tallies[oi][0];
        let mk = t0.k.iter().sum::<usize>() as f64 / t0.k.len() as f64;
        let hit = t0.k.iter().filter(|&&k| k == true_k).count() as f64 / t0.k.len() as f64;
        let preds: Vec<String> = tallies[oi].iter().map(|t| format!("{:.3}", mean(&t.pred))).collect();
        println!(
            "| {} | {mk:.2} | {hit:.2} | {:.3} | {} |",
            o.name,
            mean(&t0.disc),
            preds.join(" | ")
        );
    }
    Ok(())
}
