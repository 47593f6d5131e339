//! `afford cv`: the supervised protocol of Sec. 7.1 (repeated stratified
//! k-fold cross-validation, training-fold scaling, the regimes of
//! Sec. 7.1.3) on a user's labelled CSV.

use std::path::PathBuf;

use afford_experiments::protocol::LearnerKind;
use afford_experiments::reproduce::{self, Options};
use afford_experiments::Dataset;
use afford_learner::lvq::{GlvqGradient, GlvqSigmoid};

use super::emit;
use super::reproduce::{command_line, parse_glvq_gradient, parse_glvq_sigmoid, progress_bar, set_threads};
use super::CliError;

/// Arguments of `afford cv`.
#[derive(Debug, clap::Args)]
pub struct CvArgs {
    /// A CSV file with a header row (e.g. `afford campaign export`'s).
    #[arg(long)]
    pub data: PathBuf,
    /// The label column (header name or 0-based index).
    #[arg(long)]
    pub label: String,
    /// The feature columns by name, index or range (`O1a..O36b`) [default:
    /// every column but the label, which must then all be numeric]; the
    /// others may hold text.
    #[arg(long)]
    pub input: Option<String>,
    /// Comma-separated learners: LVQ1, RLVQ1, FC1LVQ1, FC2LVQ1, GLVQ, GRLVQ, FC1GLVQ, FC2GLVQ, SRNG.
    #[arg(long, default_value = "LVQ1,RLVQ1,FC1LVQ1,FC2LVQ1,GLVQ,GRLVQ,FC1GLVQ,FC2GLVQ")]
    pub learners: String,
    /// Comma-separated regimes (random-1, random-300, means-1, means-300).
    #[arg(long, value_delimiter = ',', default_value = "random-1,means-1")]
    pub regimes: Vec<String>,
    /// Folds of the stratified cross-validation.
    #[arg(long, default_value_t = 10)]
    pub folds: usize,
    /// Prototypes per learner, shared among the classes as evenly as
    /// possible (the thesis's 10; at least one per class).
    #[arg(long, default_value_t = 10)]
    pub prototypes: usize,
    /// Trials instead of the regimes' (20 or 5).
    #[arg(long)]
    pub trials: Option<usize>,
    /// Epochs instead of the regimes' (1 or 300).
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Master seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder for CSV and JSON.
    #[arg(long, default_value = "out/cv")]
    pub out: PathBuf,
    /// The prototype step of GRLVQ, FC1GLVQ and FC2GLVQ:
    /// `relevance-weighted` or `as-printed` (see `afford reproduce --help`).
    #[arg(long, default_value = "relevance-weighted", value_parser = parse_glvq_gradient)]
    pub glvq_gradient: GlvqGradient,
    /// The GLVQ sigmoid (Eq. 4.43): `phase-time` (f_t with t the samples
    /// seen in the training phase, as the thesis and its author's code
    /// read it), `constant` (a steepness of 1), `steep-10-unsquared` (the
    /// author's supervised GRLVQ and FC2GLVQ code) or `authors-code`
    /// (steep-10-unsquared for the supervised relevance GLVQs, phase-time
    /// for the others). docs/learner.md.
    #[arg(long, default_value = "authors-code", value_parser = parse_glvq_sigmoid)]
    pub glvq_sigmoid: GlvqSigmoid,
    /// Worker threads [default: one per core].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Do not draw a progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The most prototypes a codebook holds.
const MAX_PROTOTYPES: usize = afford_learner::lattice::Lattice::MAX_NODES;

/// Runs `afford cv`.
pub fn run(a: CvArgs) -> Result<(), CliError> {
    set_threads(a.threads)?;
    if a.folds < 2 {
        return Err(CliError::Usage(format!("--folds {}: needs at least 2", a.folds)));
    }
    if !(1..=MAX_PROTOTYPES).contains(&a.prototypes) {
        return Err(CliError::Usage(format!(
            "--prototypes {}: must be in 1..={MAX_PROTOTYPES}",
            a.prototypes
        )));
    }
    let data = Dataset::from_csv_columns(&a.data, &a.label, a.input.as_deref())?;
    if a.prototypes < data.classes() {
        return Err(CliError::Usage(format!(
            "--prototypes {}: {} has {} classes, and every class needs at least one prototype",
            a.prototypes,
            a.data.display(),
            data.classes()
        )));
    }
    let opts = Options {
        out: a.out,
        seed: a.seed,
        trials: a.trials,
        epochs: a.epochs,
        datasets: Vec::new(),
        regimes: a.regimes,
        learners: LearnerKind::parse_list(&a.learners)?,
        glvq_gradient: a.glvq_gradient,
        glvq_sigmoid: a.glvq_sigmoid,
        command: command_line(),
    };
    let pb = progress_bar(a.quiet);
    let report = reproduce::cross_validate(&data, a.folds, a.prototypes, &opts, &pb)?;
    pb.finish_and_clear();
    emit(&format!(
        "{}: {} samples × {} features, {} classes; {}-fold cross-validation, {} prototypes, \
         mean ± s.d. accuracy in percent\n{}{}wrote {}\n",
        data.name,
        data.len(),
        data.dim(),
        data.classes(),
        a.folds,
        a.prototypes,
        reproduce::render_7_2(&report),
        report.warnings(),
        opts.out.join("{results.csv,results.json,table.txt,table.md}").display()
    ))?;
    Ok(())
}
