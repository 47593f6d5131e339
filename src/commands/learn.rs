//! `afford learn`: online self-supervised training from two data views.

use std::path::PathBuf;

use afford_experiments::online::{GridLearner, SsRelevance};
use afford_experiments::split::{holdout, stratified_holdout};
use afford_learner::classify::CrossViewClassifier;
use afford_learner::lattice::LatticeShape;
use afford_learner::meta::ValidityIndex;
use afford_learner::prelude::*;
use afford_learner::relevance::RelevanceRule;
use afford_relevance::any::AnyRule;
use afford_relevance::rlvq::Rlvq;
use indicatif::{ProgressBar, ProgressStyle};
use rand::seq::SliceRandom;
use rand::SeedableRng;

use super::CliError;
use crate::data::{DataArgs, ViewData};

/// Lattice arrangement on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum LatticeArg {
    /// Hexagonal sheet (the thesis's).
    Hexagonal,
    /// Rectangular sheet.
    Rectangular,
}

/// How features are scaled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ScalingArg {
    /// Min–max range fitted on the training split (the thesis's choice).
    Fitted,
    /// Running mean and s.d. from the first sample on (no look-ahead).
    Online,
}

/// Arguments of `afford learn`.
#[derive(Debug, clap::Args)]
pub struct LearnArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// The learner: SOM⇔SOM, SSSOM, SSLVQ, SSGLVQ, with training-time
    /// relevance (Sec. 5.3.1) SSRLVQ1, SSGRLVQ, SSFC2LVQ1, SSFC2GLVQ, or the
    /// thesis's notation such as "(SOM → FC2GLVQ) ⇔ SOM" (ASCII "->" and
    /// "<=>" work too).
    #[arg(long, default_value = "SSLVQ")]
    pub learner: String,
    /// Relevance learning rate β of SSRLVQ1 and SSGRLVQ (Eqs. 5.1–5.3), in
    /// (0, 1) [default: 0.1, Sec. 7.2.3.1]; the other learners take none.
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<f64>,
    /// Passes over the training split [default: the thesis's long regime
    /// (Sec. 7.2.3.1) as a number of samples, 100 epochs of about 90
    /// training pairs: 100 epochs for up to 90 training pairs, fewer for
    /// more, at least 1].
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Fraction of the run, in (0, 1), after which the input view switches
    /// from SOM to its second phase (⅒ for the thesis's 100-epoch runs, ½
    /// for 2 epochs).
    #[arg(long, default_value_t = 0.1)]
    pub switch: f64,
    /// Keep the output metric fixed instead of refreshing it every epoch
    /// from output-view relevance (Sec. 5.3.2.1; see docs/kstar.md).
    #[arg(long)]
    pub fixed_output_metric: bool,
    /// Feature scaling.
    #[arg(long, value_enum, default_value = "fitted")]
    pub scaling: ScalingArg,
    /// Fraction of the pairs held out for scoring (needs --label, or the generated data).
    #[arg(long, default_value_t = 0.1)]
    pub test_fraction: f64,
    /// Codebook lattice rows (both views).
    #[arg(long, default_value_t = 7)]
    pub rows: usize,
    /// Codebook lattice columns (both views).
    #[arg(long, default_value_t = 7)]
    pub cols: usize,
    /// Codebook lattice arrangement.
    #[arg(long, value_enum, default_value = "hexagonal")]
    pub lattice: LatticeArg,
    /// Classify with prototype culling (PC, Sec. 4.2.2.4).
    #[arg(long)]
    pub culling: bool,
    /// Seed of every random draw (initialisation, sample order, split, generated data).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Whether the meta-clustering counts a validity index's vote for the top
    /// of its k range (`count`, Eq. 4.32 as printed) or drops it (`ignore`,
    /// the default; docs/kstar.md).
    #[arg(long, default_value = "ignore", value_parser = super::reproduce::parse_edge_votes)]
    pub edge_votes: afford_learner::meta::EdgeVotes,
    /// How the meta-clustering chooses k*: `vote` (Eq. 4.32, the default) or
    /// `stability` / `stability:N`, the k whose k-means partitions agree most
    /// over N random 80 % subsets of the prototypes (default 10; not in the
    /// thesis; docs/kstar.md). Saved with the model.
    #[arg(long, default_value = "vote", value_parser = parse_k_selection)]
    pub k_selection: afford_learner::meta::KSelection,
    /// How much each output prototype counts in the meta-clustering: `equal`
    /// (Sec. 4.2.2.1, the default) or `wins`, once per training sample it won
    /// (not in the thesis; docs/kstar.md). Like `--culling` it is a choice of
    /// the classifier, not saved with the model: give `predict` the same.
    #[arg(long, default_value = "equal", value_parser = parse_cluster_weights)]
    pub cluster_weights: ClusterWeights,
    /// Where to save the trained learner (rewritten after every epoch).
    #[arg(long, default_value = "afford-learner.json")]
    pub save: PathBuf,
}

/// Samples seen in the thesis's long regime (Sec. 7.2.3.1): 100 epochs of
/// the about 90 training pairs of each fold of its 10-fold cross-validation
/// of the 99-pair three-class set.
const LONG_REGIME_SAMPLES: usize = 100 * 90;

/// The default number of epochs for `train` training pairs: the thesis's
/// long regime as a number of samples, at most its 100 epochs. Measured in
/// epochs alone, a larger data set would be trained for many more samples,
/// and self-supervised LVQ with a constant rate is not stationary over
/// long runs (docs/kstar.md): on 1,782 training pairs, 100 epochs put
/// every input prototype out of the data.
pub fn default_epochs(train: usize) -> usize {
    LONG_REGIME_SAMPLES.div_ceil(train.max(1)).clamp(1, 100)
}

/// How far outside the training data (in units of its largest scaled
/// feature range) an input prototype must be to count as having left it.
const FAR_OUT_MARGIN: f64 = 0.5;

/// The self-supervised learner `--learner` names and its training-time
/// relevance (Sec. 5.3.1), with `--beta` checked against it.
fn parse_learner(a: &LearnArgs) -> Result<(LearnerKind, SsRelevance), CliError> {
    let parsed = GridLearner::parse(&a.learner).map_err(|_| {
        let known: Vec<String> = GridLearner::SELF_SUPERVISED.iter().map(|l| l.short_name()).collect();
        CliError::Usage(format!(
            "--learner {}: unknown; `learn` trains {} (or the thesis's notation, e.g. `(SOM → FC2GLVQ) ⇔ SOM`)",
            a.learner.trim(),
            known.join(", ")
        ))
    })?;
    let (kind, relevance) = match parsed {
        GridLearner::SelfSupervised { kind, relevance } => (kind, relevance),
        GridLearner::Supervised(k) => {
            return Err(CliError::Usage(format!(
                "--learner {}: a fully-supervised learner; `learn` trains the self-supervised ones \
                 (`afford cv` and `afford evaluate` run supervised learners)",
                k.name()
            )))
        }
    };
    match (a.beta, relevance.takes_beta()) {
        (Some(beta), false) => {
            return Err(CliError::Usage(format!(
                "--beta {beta}: {} has no relevance learning rate (only SSRLVQ1 and SSGRLVQ do)",
                a.learner
            )))
        }
        (Some(beta), true) => Rlvq { beta }
            .check()
            .map_err(|m| CliError::Usage(format!("--beta {beta}: {m}")))?,
        (None, _) => {}
    }
    Ok((kind, relevance))
}

/// Checks every argument before any data is read or trained on.
fn check_args(a: &LearnArgs) -> Result<(LearnerKind, SsRelevance), CliError> {
    let learner = parse_learner(a)?;
    if a.save.is_dir() {
        return Err(CliError::Usage(format!(
            "--save {}: is a folder; give a file name such as model.json",
            a.save.display()
        )));
    }
    if a.epochs == Some(0) {
        return Err(CliError::Usage("--epochs 0: must be at least 1".into()));
    }
    super::check_switch(a.switch)?;
    for (flag, v) in [("--rows", a.rows), ("--cols", a.cols)] {
        if v == 0 {
            return Err(CliError::Usage(format!("{flag} 0: must be at least 1")));
        }
    }
    let max = afford_learner::lattice::Lattice::MAX_NODES;
    if !(2..=max).contains(&a.rows.saturating_mul(a.cols)) {
        return Err(CliError::Usage(format!(
            "--rows {} --cols {}: a codebook holds 2 to {max} prototypes",
            a.rows, a.cols
        )));
    }
    if !(0.0..1.0).contains(&a.test_fraction) {
        return Err(CliError::Usage(format!(
            "--test-fraction {} must be in [0, 1)",
            a.test_fraction
        )));
    }
    Ok(learner)
}

/// Runs `afford learn`.
pub fn run(a: LearnArgs) -> Result<(), CliError> {
    let (kind, relevance) = check_args(&a)?;
    let data = a.data.load(a.seed, true, &[], &[])?;
    if data.inputs.len() != data.outputs.len() || data.inputs.is_empty() {
        return Err(CliError::Usage(
            "the input and output views must have the same, non-zero number of rows".into(),
        ));
    }
    let n = data.inputs.len();
    let (train, test) = match &data.labels {
        Some(l) if a.test_fraction > 0.0 => stratified_holdout(l, a.test_fraction, a.seed),
        _ => holdout(n, 0.0, a.seed),
    };
    if train.len() < 2 {
        return Err(CliError::Usage(format!(
            "{}: {} training pair(s); the learner needs at least 2{}",
            data.source,
            train.len(),
            if test.is_empty() {
                ""
            } else {
                " (lower --test-fraction?)"
            }
        )));
    }
    if let (Some(l), true, true) = (&data.labels, test.is_empty(), a.test_fraction > 0.0) {
        let classes = l.iter().max().map_or(0, |m| m + 1);
        eprintln!(
            "warning: nothing held out for scoring: no class of --label has two rows \
             ({classes} classes in {n} rows); no score is printed"
        );
    }
    let epochs = a.epochs.unwrap_or_else(|| default_epochs(train.len()));
    let planned = epochs
        .checked_mul(train.len())
        .and_then(|p| u64::try_from(p).ok())
        .ok_or_else(|| CliError::Usage(format!("--epochs {epochs}: too many samples to count")))?;
    let (nin, nout) = (data.inputs[0].len(), data.outputs[0].len());
    let mut params = LearnerParams::thesis(kind, nin, nout, planned).with_switch(PhaseSwitch::AtFraction {
        fraction: a.switch,
        planned,
    });
    let shape = match a.lattice {
        LatticeArg::Hexagonal => LatticeShape::Hexagonal,
        LatticeArg::Rectangular => LatticeShape::Rectangular,
    };
    for (view, rows, names) in [
        (
            &mut params.input,
            train.iter().map(|&i| &data.inputs[i]).collect::<Vec<_>>(),
            &data.input_names,
        ),
        (
            &mut params.output,
            train.iter().map(|&i| &data.outputs[i]).collect::<Vec<_>>(),
            &data.output_names,
        ),
    ] {
        view.rows = a.rows;
        view.cols = a.cols;
        view.shape = shape;
        view.names = names.clone();
        view.scaling = match a.scaling {
            ScalingArg::Fitted => Scaling::MinMax(MinMaxScaler::fit(&rows)?),
            ScalingArg::Online => Scaling::Online { width: 2.0 },
        };
    }
    params.seed = a.seed;
    params.meta.edge_votes = a.edge_votes;
    params.meta.selection = a.k_selection;
    if !a.fixed_output_metric {
        params = params.with_output_relevance(train.len().max(1) as u64);
    }
    let rule = relevance.rule(a.beta.unwrap_or(0.1), a.rows * a.cols, nin);
    // Without a rule the learner is saved as `NoRelevance`, as every model
    // without one was before the relevance learners came to `learn`.
    match rule {
        AnyRule::None => train_and_report(SelfSupervisedLearner::new(params)?, &a, &data, &train, &test, epochs),
        rule => train_and_report(
            SelfSupervisedLearner::with_relevance(params, rule)?,
            &a,
            &data,
            &train,
            &test,
            epochs,
        ),
    }
}

/// Trains `learner` for `epochs` over the training pairs, saving it after
/// every epoch, then reports what it discovered.
fn train_and_report<R: RelevanceRule>(
    mut learner: SelfSupervisedLearner<R>,
    a: &LearnArgs,
    data: &ViewData,
    train: &[usize],
    test: &[usize],
    epochs: usize,
) -> Result<(), CliError> {
    let bar = ProgressBar::new((epochs * train.len()) as u64); // checked against overflow by `run`
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} samples ({per_sec}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(learner.notation());
    if let Some(w) = few_pairs_warning(train.len(), a.rows, a.cols) {
        eprintln!("{w}");
    }
    let mut order = train.to_vec();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed ^ 0x5eed);
    for _ in 0..epochs {
        order.shuffle(&mut rng);
        for &i in &order {
            learner
                .partial_fit(&data.inputs[i], &data.outputs[i])
                .map_err(|e| CliError::Usage(format!("{}: {e}", data.at(i))))?;
            bar.inc(1);
        }
        learner.save(&a.save)?;
    }
    bar.finish_and_clear();

    let classifier = learner.classifier(ClassifierParams {
        culling: a.culling,
        cluster_weights: a.cluster_weights,
        ..Default::default()
    })?;
    report(&learner, &classifier, data, train, test, epochs)?;
    outln!("saved     {}", a.save.display())?;
    warn_if_far_out(&learner, data, train)?;
    Ok(())
}

fn index_name(i: ValidityIndex) -> &'static str {
    match i {
        ValidityIndex::DaviesBouldin => "DB",
        ValidityIndex::Dunn => "Dunn",
        ValidityIndex::CalinskiHarabasz => "CH",
        ValidityIndex::KrzanowskiLai => "KL",
        ValidityIndex::Silhouette => "silhouette",
    }
}

/// Warns when input prototypes have left the training data (the drift of
/// self-supervised LVQ over long runs, docs/kstar.md).
fn warn_if_far_out<R: RelevanceRule>(
    learner: &SelfSupervisedLearner<R>,
    data: &ViewData,
    train: &[usize],
) -> Result<(), CliError> {
    let view = learner.input();
    let scaled = train
        .iter()
        .map(|&i| view.scale(&data.inputs[i], "input sample"))
        .collect::<Result<Vec<_>, _>>()?;
    let far = view.codebook().outside_of(&scaled, FAR_OUT_MARGIN);
    if !far.is_empty() {
        eprintln!(
            "warning: {} of {} input prototypes have left the training data (by more than half its range): \
             self-supervised LVQ with a constant rate drifts over long runs (docs/kstar.md); \
             if prediction suffers, try fewer --epochs or --learner SSSOM",
            far.len(),
            view.codebook().len()
        );
    }
    Ok(())
}

/// A warning when the sheet has more prototypes than there are training
/// pairs: most prototypes then never win a sample, and the meta-clustering
/// and the Hebbian map see mostly untrained nodes.
pub(crate) fn few_pairs_warning(pairs: usize, rows: usize, cols: usize) -> Option<String> {
    let m = rows * cols;
    (pairs < m).then(|| {
        let side = ((pairs as f64 / 2.0).sqrt().floor() as usize).max(2);
        format!(
            "warning: {pairs} training pairs for {m} prototypes per view ({rows}×{cols}): most prototypes will \
             never win a sample; try a smaller sheet, e.g. --rows {side} --cols {side}"
        )
    })
}

fn report<R: RelevanceRule>(
    learner: &SelfSupervisedLearner<R>,
    c: &CrossViewClassifier,
    data: &ViewData,
    train: &[usize],
    test: &[usize],
    epochs: usize,
) -> Result<(), CliError> {
    let p = learner.params();
    outln!(
        "learner   {}   {}×{} {} codebooks, {} input and {} output features",
        learner.notation(),
        p.input.rows,
        p.input.cols,
        p.input.shape,
        p.input.dim,
        p.output.dim
    )?;
    outln!(
        "data      {}: {} training and {} held-out pairs, {} epoch{} ({} samples)",
        data.source,
        train.len(),
        test.len(),
        epochs,
        if epochs == 1 { "" } else { "s" },
        learner.step()
    )?;
    let votes: Vec<String> = c
        .meta_clustering()
        .votes
        .iter()
        .map(|(i, k)| format!("{} {k}", index_name(*i)))
        .collect();
    outln!("classes   k* = {} (votes: {})", c.k_star(), votes.join(", "))?;
    let stability = &c.meta_clustering().stability;
    if !stability.is_empty() {
        let s: Vec<String> = stability.iter().map(|(k, s)| format!("{k} {s:.3}")).collect();
        outln!(
            "          chosen by stability (k: mean adjusted Rand index): {}",
            s.join(", ")
        )?;
    }
    let k = c.k_star();
    let mut samples = vec![0usize; k];
    for &i in train {
        samples[c.output_cluster(&data.outputs[i])?] += 1;
    }
    let mut protos = vec![0usize; k];
    for i in 0..c.input_codebook().len() {
        if let (Some(l), false) = (c.label(i), c.culled()[i]) {
            protos[l] += 1;
        }
    }
    let truth = match &data.labels {
        Some(l) => {
            let train_out: Vec<&Vec<f64>> = train.iter().map(|&i| &data.outputs[i]).collect();
            let train_lab: Vec<usize> = train.iter().map(|&i| l[i]).collect();
            Some(afford_learner::evaluation::label_clusters(c, &train_out, &train_lab)?)
        }
        None => None,
    };
    outln!(
        "  class   training samples   labelled input prototypes (not culled){}",
        if truth.is_some() {
            "   majority ground truth"
        } else {
            ""
        }
    )?;
    for l in 0..k {
        let gt = truth
            .as_ref()
            .map(|t| t[l].map_or("—".to_string(), |g| data.label_names[g].clone()))
            .unwrap_or_default();
        outln!("  {:<7} {:<18} {:<39} {}", l + 1, samples[l], protos[l], gt)?;
    }
    for l in (0..k).filter(|&l| protos[l] == 0) {
        outln!(
            "  note: class {} has no labelled input prototype: it was discovered in the output view, but no \
             input prototype predicts it, so it is never predicted from the input features",
            l + 1
        )?;
    }
    if let (Some(l), false) = (&data.labels, test.is_empty()) {
        let pick = |rows: &[usize], v: &Vec<Vec<f64>>| rows.iter().map(|&i| v[i].clone()).collect::<Vec<_>>();
        let s = score(
            c,
            &pick(train, &data.outputs),
            &train.iter().map(|&i| l[i]).collect::<Vec<_>>(),
            &pick(test, &data.inputs),
            &pick(test, &data.outputs),
            &test.iter().map(|&i| l[i]).collect::<Vec<_>>(),
        )?;
        outln!(
            "held-out  class discovery {:.1}%   class prediction {:.1}%   ({} pairs, Sec. 7.2.2)",
            100.0 * s.discovery,
            100.0 * s.prediction,
            test.len()
        )?;
    }
    Ok(())
}

/// `--k-selection`'s parser: `vote`, `stability` or `stability:N`.
pub fn parse_k_selection(s: &str) -> Result<afford_learner::meta::KSelection, String> {
    use afford_learner::meta::KSelection;
    let resamples = match s {
        "vote" => return Ok(KSelection::Vote),
        "stability" => 10,
        other => match other.strip_prefix("stability:").map(str::parse::<usize>) {
            Some(Ok(n)) if (2..=100).contains(&n) => n,
            Some(_) => {
                return Err(format!(
                    "`{other}`: the resample count N of stability:N is an integer in 2..=100"
                ))
            }
            None => return Err(format!("`{other}`: expected vote, stability or stability:N")),
        },
    };
    Ok(KSelection::Stability { resamples })
}

/// `--cluster-weights`'s parser.
pub fn parse_cluster_weights(s: &str) -> Result<ClusterWeights, String> {
    match s {
        "equal" => Ok(ClusterWeights::Equal),
        "wins" => Ok(ClusterWeights::Wins),
        other => Err(format!("`{other}`: expected equal or wins")),
    }
}

#[cfg(test)]
mod tests {
    use super::{default_epochs, few_pairs_warning, parse_cluster_weights, parse_k_selection};
    use afford_learner::meta::KSelection;
    use afford_learner::prelude::ClusterWeights;

    #[test]
    fn k_selection_and_cluster_weights_parse_or_say_what_they_take() {
        assert_eq!(parse_k_selection("vote"), Ok(KSelection::Vote));
        assert_eq!(
            parse_k_selection("stability"),
            Ok(KSelection::Stability { resamples: 10 })
        );
        assert_eq!(
            parse_k_selection("stability:25"),
            Ok(KSelection::Stability { resamples: 25 })
        );
        for bad in ["stability:1", "stability:101", "stability:x"] {
            assert!(parse_k_selection(bad).unwrap_err().contains("2..=100"), "{bad}");
        }
        assert!(parse_k_selection("votes")
            .unwrap_err()
            .contains("vote, stability or stability:N"));
        assert_eq!(parse_cluster_weights("wins"), Ok(ClusterWeights::Wins));
        assert!(parse_cluster_weights("win").unwrap_err().contains("equal or wins"));
    }

    #[test]
    fn few_pairs_warn_and_suggest_a_smaller_sheet() {
        let w = few_pairs_warning(24, 7, 7).unwrap();
        assert!(
            w.contains("24 training pairs for 49 prototypes") && w.contains("--rows 3 --cols 3"),
            "{w}"
        );
        assert!(few_pairs_warning(128, 7, 7).is_none());
        assert!(few_pairs_warning(3, 7, 7).unwrap().contains("--rows 2 --cols 2"));
    }

    #[test]
    fn default_epochs_are_the_long_regime_in_samples() {
        // a training fold of the thesis's 99 pairs and fewer: its 100 epochs
        assert_eq!(default_epochs(89), 100);
        assert_eq!(default_epochs(90), 100);
        assert_eq!(default_epochs(0), 100);
        // more: about 9,000 samples, rounded up to whole epochs
        assert_eq!(default_epochs(91), 99);
        assert_eq!(default_epochs(100), 90);
        assert_eq!(default_epochs(810), 12);
        assert_eq!(default_epochs(9_000), 1);
        assert_eq!(default_epochs(1_000_000), 1);
    }
}
