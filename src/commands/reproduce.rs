//! `afford reproduce table-7.2|table-7.3`: the supervised relevance
//! experiments of Sec. 7.1 on the embedded UCI data and the SIM set.

use std::path::PathBuf;

use afford_experiments::protocol::LearnerKind;
use afford_experiments::reproduce::{self, Options};
use afford_experiments::svm::SvmGrid;
use afford_learner::lvq::GlvqGradient;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::{emit, CliError};

/// Which experiment of the thesis to reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Table 7.2 (8 learners × 6 datasets × 4 regimes) and Figure 7.1.
    #[value(name = "table-7.2")]
    Table72,
    /// Table 7.3 (FC1GLVQ & FC2GLVQ versus an RBF SVM).
    #[value(name = "table-7.3")]
    Table73,
    /// Sec. 7.2 on the three-class dual-view set: the learner grid over 2 and
    /// 100 epochs, Figs. 7.4–7.11 and the findings.
    #[value(name = "synthetic")]
    Synthetic,
    /// Sec. 7.2.5 on the five-class dual-view sets (small and large):
    /// Figs. 7.12–7.14 and the findings.
    #[value(name = "synthetic-5class")]
    Synthetic5,
}

/// Arguments of `afford reproduce`.
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// The experiment.
    #[arg(value_enum)]
    pub which: Which,
    /// Output folder for CSV, JSON, tables and figures [default: out/ and
    /// the experiment's name: out/table-7.2, out/table-7.3, out/synthetic,
    /// out/synthetic-5class].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Master seed: the same seed gives the same results on any number of threads.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Trials per regime instead of the thesis's (20 for one epoch, 5 for 300);
    /// for synthetic, trials of the cross-validation (10; 1 for the large
    /// five-class set).
    #[arg(long)]
    pub trials: Option<usize>,
    /// Epochs per fold instead of the thesis's (1 or 300), for every regime;
    /// for synthetic, one run of this many epochs instead of the 2- and
    /// 100-epoch runs.
    #[arg(long)]
    pub epochs: Option<usize>,
    /// Comma-separated datasets (SIM, iris, ionosphere, wine, soybean, wdbc) [default: all];
    /// for synthetic-5class: small, large.
    #[arg(long, value_delimiter = ',')]
    pub datasets: Vec<String>,
    /// Comma-separated regimes of Table 7.2 (random-1, random-300, means-1, means-300) [default: all].
    #[arg(long, value_delimiter = ',')]
    pub regimes: Vec<String>,
    /// Comma-separated learners of Table 7.2 [default: all eight]; for
    /// synthetic, learners of the grid by short name or notation.
    #[arg(long)]
    pub learners: Option<String>,
    /// The prototype step of GRLVQ, FC1GLVQ and FC2GLVQ: `as-printed`
    /// (Eqs. 4.44–4.45 as the thesis prints them) or `relevance-weighted`
    /// (Λ(x − w), as in Hammer & Villmann's GRLVQ, the thesis's [69]).
    /// Plain GLVQ is the same under both. For synthetic, also SSGLVQ with
    /// GRLVQ or FC2.
    #[arg(long, default_value = "as-printed", value_parser = parse_glvq_gradient)]
    pub glvq_gradient: GlvqGradient,
    /// Worker threads [default: one per core].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Do not draw a progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// `--glvq-gradient`'s parser.
pub fn parse_glvq_gradient(s: &str) -> Result<GlvqGradient, String> {
    GlvqGradient::parse(s).map_err(|e| e.to_string())
}

/// A progress bar on stderr (hidden when `quiet` or stderr is not a terminal).
pub fn progress_bar(quiet: bool) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(
        Some(0),
        if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    if let Ok(style) = ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {percent:>3}% eta {eta} {msg}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// Sets the size of rayon's global pool once.
pub fn set_threads(threads: Option<usize>) -> Result<(), CliError> {
    if let Some(n) = threads {
        if n == 0 {
            return Err(CliError::Usage("--threads must be at least 1".into()));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| CliError::Usage(format!("--threads: {e}")))?;
    }
    Ok(())
}

/// The command line as typed, for the record: arguments a POSIX shell
/// would split or expand are single-quoted, so it can be pasted back.
pub fn command_line() -> String {
    let mut args: Vec<String> = std::env::args().map(|a| shell_word(&a)).collect();
    if let Some(first) = args.first_mut() {
        *first = "afford".into();
    }
    args.join(" ")
}

/// `word` as one POSIX shell word: unchanged when it holds only
/// characters no shell treats specially, single-quoted otherwise.
fn shell_word(word: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_.,/:=+@%".contains(c) || !c.is_ascii();
    if !word.is_empty() && word.chars().all(|c| plain(c) && !c.is_whitespace()) {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// Runs `afford reproduce`.
pub fn run(a: ReproduceArgs) -> Result<(), CliError> {
    if matches!(a.which, Which::Synthetic | Which::Synthetic5) {
        return super::evaluate::reproduce_synthetic(a);
    }
    set_threads(a.threads)?;
    let learners = match &a.learners {
        Some(l) => LearnerKind::parse_list(l)?,
        None => Vec::new(),
    };
    let table_7_2 = a.which == Which::Table72;
    let default_out = if table_7_2 { "out/table-7.2" } else { "out/table-7.3" };
    let opts = Options {
        out: a.out.unwrap_or_else(|| PathBuf::from(default_out)),
        seed: a.seed,
        trials: a.trials,
        epochs: a.epochs,
        datasets: a.datasets,
        regimes: a.regimes,
        learners,
        glvq_gradient: a.glvq_gradient,
        command: command_line(),
    };
    let pb = progress_bar(a.quiet);
    let start = std::time::Instant::now();
    let text = if table_7_2 {
        let report = reproduce::table_7_2(&opts, &pb)?;
        pb.finish_and_clear();
        format!(
            "Table 7.2 — this project's mean ± s.d. (thesis's in parentheses), percent; \
             - below, + above the thesis's band\n{}",
            reproduce::render_7_2(&report)
        )
    } else {
        if !opts.regimes.is_empty() || !opts.learners.is_empty() {
            return Err(CliError::Usage(
                "table-7.3 runs FC1GLVQ, FC2GLVQ and the SVM under means-300; --regimes and --learners do not apply"
                    .into(),
            ));
        }
        let report = reproduce::table_7_3(&opts, &SvmGrid::default(), &pb)?;
        pb.finish_and_clear();
        format!(
            "Table 7.3 — this project's mean ± s.d. (thesis's in parentheses), percent\n{}",
            reproduce::render_7_3(&report)
        )
    };
    emit(&text)?;
    emit(&format!(
        "wrote {} in {:.1} s\n",
        opts.out
            .join(
                if table_7_2 && (opts.regimes.is_empty() || opts.regimes.iter().any(|r| r == "random-1")) {
                    "{results.csv,results.json,table.txt,table.md,figures/}"
                } else {
                    "{results.csv,results.json,table.txt,table.md}"
                }
            )
            .display(),
        start.elapsed().as_secs_f64()
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::shell_word;

    #[test]
    fn shell_words_paste_back() {
        assert_eq!(shell_word("--learners"), "--learners");
        assert_eq!(shell_word("SSSOM,GLVQ"), "SSSOM,GLVQ");
        assert_eq!(shell_word("x1..x13"), "x1..x13");
        assert_eq!(shell_word("(SOM -> FC2GLVQ) <=> SOM"), "'(SOM -> FC2GLVQ) <=> SOM'");
        assert_eq!(shell_word("(SOM → GLVQ) ⇔ SOM"), "'(SOM → GLVQ) ⇔ SOM'");
        assert_eq!(shell_word("it's"), "'it'\\''s'");
        assert_eq!(shell_word(""), "''");
    }
}
