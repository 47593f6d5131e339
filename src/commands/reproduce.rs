//! `afford reproduce table-7.2|table-7.3`: the supervised relevance
//! experiments of Sec. 7.1 on the embedded UCI data and the SIM set.

use std::path::PathBuf;

use afford_experiments::protocol::LearnerKind;
use afford_experiments::reproduce::{self, Options};
use afford_experiments::svm::SvmGrid;
use afford_learner::lvq::{GlvqGradient, GlvqSigmoid};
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
    /// Sec. 7.3.3 on a Katana push campaign (run first if --campaign has
    /// none): LOOOCV of the self-supervised and supervised learners over
    /// the experiments of Secs. 7.3.3.1–7.3.3.3.
    #[value(name = "katana")]
    Katana,
    /// Sec. 7.4 on a KUKA push campaign (run first if --campaign has none):
    /// the staged relevance of Sec. 7.4.2, then LOOOCV of every learner
    /// over 50 epochs.
    #[value(name = "kuka")]
    Kuka,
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
    /// The prototype step of GRLVQ, FC1GLVQ and FC2GLVQ:
    /// `relevance-weighted` (Λ(x − w), as in Hammer & Villmann's GRLVQ, the
    /// thesis's ref. 69, and the author's code) or `as-printed` (Eqs.
    /// 4.44–4.45 as the thesis prints them). Plain GLVQ is the same under
    /// both. For synthetic, also SSGLVQ with GRLVQ or FC2.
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
    /// For katana and kuka: the campaign folder to evaluate [default:
    /// OUT/campaign (OUT is --out), where the scene's default campaign is run first if
    /// it holds none].
    #[arg(long)]
    pub campaign: Option<PathBuf>,
    /// For synthetic, synthetic-5class, katana and kuka: whether the
    /// meta-clustering counts a validity index's vote for the top of its k
    /// range (`count`, Eq. 4.32 as printed) or drops it (`ignore`, the
    /// default; docs/kstar.md).
    #[arg(long, default_value = "ignore", value_parser = parse_edge_votes)]
    pub edge_votes: afford_learner::meta::EdgeVotes,
}

/// `--edge-votes`'s parser.
pub fn parse_edge_votes(s: &str) -> Result<afford_learner::meta::EdgeVotes, String> {
    match s {
        "count" => Ok(afford_learner::meta::EdgeVotes::Count),
        "ignore" => Ok(afford_learner::meta::EdgeVotes::Ignore),
        other => Err(format!("`{other}`: expected count or ignore")),
    }
}

/// `--glvq-sigmoid`'s parser.
pub fn parse_glvq_sigmoid(s: &str) -> Result<GlvqSigmoid, String> {
    GlvqSigmoid::parse(s).map_err(|e| e.to_string())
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
    if matches!(a.which, Which::Katana | Which::Kuka) {
        return robot(a);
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
        glvq_sigmoid: a.glvq_sigmoid,
        command: command_line(),
    };
    let pb = progress_bar(a.quiet);
    let start = std::time::Instant::now();
    let text = if table_7_2 {
        let report = reproduce::table_7_2(&opts, &pb)?;
        pb.finish_and_clear();
        format!(
            "Table 7.2 — this project's mean ± s.d. (thesis's in parentheses), percent; \
             - below, + above the thesis's band\n{}{}",
            reproduce::render_7_2(&report),
            report.warnings()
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
            "Table 7.3 — this project's mean ± s.d. (thesis's in parentheses), percent\n{}{}",
            reproduce::render_7_3(&report),
            report.warnings()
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

/// `afford reproduce katana|kuka`: the campaign (recorded, or run now),
/// then the LOOOCV experiments of Sec. 7.3.3 or 7.4.2 on it.
fn robot(a: ReproduceArgs) -> Result<(), CliError> {
    use afford_rig::campaign::{run as run_campaign, RunOptions, LOG_FILE};
    use afford_rig::log::read_log;
    use afford_rig::plan::{CampaignSpec, Overrides};
    use afford_rig::reproduce::{dual_view, katana_experiments, kuka_staged, run_experiment, score_table};
    let usage = |e: afford_rig::RigError| CliError::Usage(e.to_string());
    set_threads(a.threads)?;
    let kuka = a.which == Which::Kuka;
    let name = if kuka { "kuka" } else { "katana" };
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("out/{name}")));
    let campaign = a.campaign.clone().unwrap_or_else(|| out.join("campaign"));
    let log_path = campaign.join(LOG_FILE);
    let scene_path = {
        let local = PathBuf::from(format!("scenes/{name}.toml"));
        if local.exists() {
            local
        } else {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes")).join(format!("{name}.toml"))
        }
    };
    let scene = afford_sim::scene::Scene::load(&scene_path)?;
    let spec = CampaignSpec::from_scene(&scene, &Overrides::default()).map_err(usage)?;
    let log = if log_path.exists() {
        let log = read_log(&log_path, false).map_err(usage)?;
        if log.trials.len() < log.header.spec.len() {
            emit(&format!(
                "{}: {} of {} trials; continuing the campaign first\n",
                log_path.display(),
                log.trials.len(),
                log.header.spec.len()
            ))?;
            let opts = RunOptions {
                resume: true,
                ..RunOptions::default()
            };
            run_campaign(&campaign, &scene_path, None, &opts, &mut |_, _| {}).map_err(usage)?
        } else {
            log
        }
    } else {
        emit(&format!(
            "no campaign in {}: running the {name} scene's default campaign ({} trials) first\n",
            campaign.display(),
            spec.len()
        ))?;
        let pb = progress_bar(a.quiet);
        pb.set_length(spec.len() as u64);
        let log = run_campaign(
            &campaign,
            &scene_path,
            Some(&spec),
            &RunOptions::default(),
            &mut |_, p| pb.set_position(p.done as u64),
        )
        .map_err(usage)?;
        pb.finish_and_clear();
        afford_rig::report::write_report(&campaign, &log).map_err(usage)?;
        log
    };
    let trials = a.trials.unwrap_or(10);
    let pb = progress_bar(a.quiet);
    let start = std::time::Instant::now();
    let mut md = format!(
        "# reproduce {name}\n\n`{}`\n\nCampaign: {} ({} trials, {} perceived). LOOOCV, {trials} trials per experiment, seed {}.\n\n",
        command_line(),
        log_path.display(),
        log.trials.len(),
        log.trials.iter().filter(|r| r.features.is_some()).count(),
        a.seed
    );
    if kuka {
        let s = kuka_staged(&out, &log, trials, a.seed, a.edge_votes, &pb).map_err(usage)?;
        md.push_str(&format!(
            "Output features after stage 1: {}\n\nInput features after stage 2: {}\n\nOutput features after stage 2: {}\n\n## Stage 3 (50 epochs)\n\n{}\n",
            s.output_after_1.join(", "),
            s.input_after_2.join(", "),
            s.output_after_2.join(", "),
            score_table(&s.last)
        ));
    } else {
        for e in katana_experiments(trials) {
            let data = dual_view(&log, &e.input, &e.output).map_err(usage)?;
            let (r, _) = run_experiment(&out, &data, &e, a.seed, a.edge_votes, &pb).map_err(usage)?;
            let top: Vec<String> = r
                .top_input_features
                .iter()
                .take(5)
                .map(|(n, l)| format!("{n} {l:.3}"))
                .collect();
            md.push_str(&format!(
                "## {}\n\n{}\nMost relevant input features (mean FRC of the self-supervised learners): {}\n\n",
                e.title,
                score_table(&r),
                top.join(", ")
            ));
        }
    }
    pb.finish_and_clear();
    std::fs::create_dir_all(&out).map_err(|e| CliError::Write {
        path: out.display().to_string(),
        message: e.to_string(),
    })?;
    let summary = out.join("summary.md");
    std::fs::write(&summary, &md).map_err(|e| CliError::Write {
        path: summary.display().to_string(),
        message: e.to_string(),
    })?;
    emit(&md)?;
    emit(&format!(
        "wrote {} in {:.1} s\n",
        out.display(),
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
