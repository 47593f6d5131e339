//! `afford predict`: classify rows with a saved learner (Algorithm 4).

use std::io::Write;
use std::path::PathBuf;

use afford_learner::prelude::*;

use super::CliError;
use crate::data::DataArgs;

/// Arguments of `afford predict`.
#[derive(Debug, clap::Args)]
pub struct PredictArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// A learner saved by `afford learn`.
    #[arg(long, default_value = "afford-learner.json")]
    pub model: PathBuf,
    /// Output CSV (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Classify with prototype culling (PC).
    #[arg(long)]
    pub culling: bool,
    /// Seed of the generated data when no --data is given.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `afford predict`.
pub fn run(a: PredictArgs) -> Result<(), CliError> {
    let learner: SelfSupervisedLearner = SelfSupervisedLearner::load(&a.model)?;
    let data = a.data.load(a.seed, false, &learner.params().input.names)?;
    let c = learner.classifier(ClassifierParams {
        culling: a.culling,
        ..Default::default()
    })?;
    let k = c.k_star();
    let mut text = String::from("row,class,bmu,bmu_culled");
    for l in 1..=k {
        text.push_str(&format!(",p_class{l}"));
    }
    text.push('\n');
    for (i, x) in data.inputs.iter().enumerate() {
        let p = c
            .predict(x)
            .map_err(|e| CliError::Usage(format!("{}: data row {}: {e}", data.source, i + 1)))?;
        text.push_str(&format!(
            "{},{},{},{}",
            i + 1,
            p.class.map_or(String::new(), |c| (c + 1).to_string()),
            p.bmu,
            p.bmu_culled
        ));
        match &p.posteriors {
            Some(post) => post.iter().for_each(|v| text.push_str(&format!(",{v}"))),
            None => (0..k).for_each(|_| text.push(',')),
        }
        text.push('\n');
    }
    match &a.out {
        Some(path) => {
            let tmp = path.with_extension("tmp-predict");
            std::fs::write(&tmp, &text)
                .and_then(|_| std::fs::rename(&tmp, path))
                .map_err(|e| CliError::Write {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
            eprintln!(
                "wrote {} predictions ({} classes) to {}",
                data.inputs.len(),
                k,
                path.display()
            );
        }
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .map_err(|e| CliError::Write {
                path: "standard output".into(),
                message: e.to_string(),
            })?,
    }
    Ok(())
}
