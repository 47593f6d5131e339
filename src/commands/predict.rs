//! `afford predict`: classify rows with a saved learner (Algorithm 4).

use std::io::Write;
use std::path::PathBuf;

use afford_learner::persist::saved_relevance;
use afford_learner::prelude::*;
use afford_learner::relevance::{NoRelevance, RelevanceRule};
use afford_relevance::any::AnyRule;

use super::{csv_field, CliError};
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
    /// How much each output prototype counts in the meta-clustering (`equal`
    /// or `wins`), as `learn --cluster-weights`; not saved with the model, so
    /// give the value `learn` was given.
    #[arg(long, default_value = "equal", value_parser = super::learn::parse_cluster_weights)]
    pub cluster_weights: afford_learner::prelude::ClusterWeights,
    /// A column copied into the output's first column to say which row
    /// each prediction is for [default: `trial` when the file has one]
    #[arg(long)]
    pub id: Option<String>,
    /// Seed of the generated data when no --data is given.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Runs `afford predict`.
pub fn run(a: PredictArgs) -> Result<(), CliError> {
    // a learner with a training-time relevance rule is saved as `AnyRule`
    if saved_relevance(&a.model)? == std::any::type_name::<AnyRule>() {
        predict_with(SelfSupervisedLearner::<AnyRule>::load(&a.model)?, &a)
    } else {
        predict_with(SelfSupervisedLearner::<NoRelevance>::load(&a.model)?, &a)
    }
}

fn predict_with<R: RelevanceRule>(learner: SelfSupervisedLearner<R>, a: &PredictArgs) -> Result<(), CliError> {
    let (input, output) = (&learner.params().input, &learner.params().output);
    let (data, ids) = a
        .data
        .load_with_ids(a.seed, &input.names, &output.names, a.id.as_deref())?;
    // the views must have the model's number of features, before anything is written
    for (flag, rows, names, view) in [
        ("--input", &data.inputs, &data.input_names, input),
        ("--output", &data.outputs, &data.output_names, output),
    ] {
        if let Some(row) = rows.first() {
            if row.len() != view.dim {
                return Err(CliError::Usage(format!(
                    "{}: {} {}-view column(s), but the model's {} view has {} feature(s){}; choose the \
                     columns with {flag}",
                    data.source,
                    row.len(),
                    &flag[2..],
                    &flag[2..],
                    view.dim,
                    if view.names.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", view.names.join(", "))
                    }
                )));
            }
            if !view.names.is_empty() && names != &view.names {
                eprintln!(
                    "warning: {flag} selects {}; the model's {} view was trained on {}",
                    names.join(", "),
                    &flag[2..],
                    view.names.join(", ")
                );
            }
        }
    }
    let c = learner.classifier(ClassifierParams {
        culling: a.culling,
        cluster_weights: a.cluster_weights,
        ..Default::default()
    })?;
    if data.labels.is_some() && data.outputs.is_empty() {
        return Err(CliError::Usage(
            "--label scores the predictions and needs --output COLUMNS as well (the model names no output \
             columns): the output view decides each row's true class (Sec. 7.2.2)"
                .into(),
        ));
    }
    if data.labels.is_none() && !data.outputs.is_empty() {
        return Err(CliError::Usage(
            "--output is read only to score the predictions against --label; give both or neither".into(),
        ));
    }
    let k = c.k_star();
    let mut text = String::new();
    if let Some((name, _)) = &ids {
        text.push_str(&csv_field(name));
        text.push(',');
    }
    text.push_str("row,class,bmu,bmu_culled");
    for l in 1..=k {
        text.push_str(&format!(",p_class{l}"));
    }
    if data.labels.is_some() {
        text.push_str(",label");
    }
    text.push('\n');
    for (i, x) in data.inputs.iter().enumerate() {
        let p = c
            .predict(x)
            .map_err(|e| CliError::Usage(format!("{}: {e}", data.at(i))))?;
        if let Some((_, values)) = &ids {
            text.push_str(&csv_field(&values[i]));
            text.push(',');
        }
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
        if let Some(l) = &data.labels {
            text.push_str(&format!(",{}", csv_field(&data.label_names[l[i]])));
        }
        text.push('\n');
    }
    match &a.out {
        Some(path) => {
            let tmp = path.with_extension("tmp-predict");
            std::fs::write(&tmp, &text)
                .and_then(|_| std::fs::rename(&tmp, path))
                .map_err(|e| {
                    let _ = std::fs::remove_file(&tmp);
                    CliError::Write {
                        path: path.display().to_string(),
                        message: e.to_string(),
                    }
                })?;
            eprintln!(
                "wrote {} predictions ({} classes) to {}",
                data.inputs.len(),
                k,
                path.display()
            );
        }
        None => match std::io::stdout().write_all(text.as_bytes()) {
            // the reader stopped listening (`afford predict | head`); the score still follows
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
            r => r.map_err(|e| CliError::Write {
                path: "standard output".into(),
                message: e.to_string(),
            })?,
        },
    }
    if let Some(l) = &data.labels {
        let s = score(&c, &data.outputs, l, &data.inputs, &data.outputs, l)?;
        eprintln!(
            "scored    class discovery {:.1}%   class prediction {:.1}%   ({} rows, k* = {}; each class \
             labelled by the most frequent --label among these rows, Sec. 7.2.2, so rows of one label \
             alone always score 100% discovery)",
            100.0 * s.discovery,
            100.0 * s.prediction,
            data.inputs.len(),
            s.k_star
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_without_features_names_its_file_line() {
        let dir = tempfile::tempdir().unwrap();
        let d = three_class_dual_view(0);
        let mut p = LearnerParams::thesis(LearnerKind::SsGlvq, 13, 13, 60);
        p.input.scaling = Scaling::Online { width: 2.0 };
        p.output.scaling = Scaling::Online { width: 2.0 };
        let mut l: SelfSupervisedLearner = SelfSupervisedLearner::new(p).unwrap();
        for i in 0..60 {
            l.partial_fit(&d.inputs[i], &d.outputs[i]).unwrap();
        }
        let model = dir.path().join("model.json");
        l.save(&model).unwrap();
        // Header on line 1, a blank line 2, data on lines 3 and 5 (line 4
        // is blank): the second data row is file line 5.
        let header: Vec<String> = (1..=13).map(|i| format!("x{i}")).collect();
        let known = vec!["0.5"; 13].join(",");
        let missing = vec!["NA"; 13].join(",");
        let csv = dir.path().join("new.csv");
        std::fs::write(&csv, format!("{}\n\n{known}\n\n{missing}\n", header.join(","))).unwrap();
        let e = run(PredictArgs {
            data: DataArgs {
                data: Some(csv.clone()),
                input: Some("x1..x13".into()),
                output: None,
                label: None,
            },
            model,
            out: Some(dir.path().join("out.csv")),
            culling: false,
            cluster_weights: afford_learner::prelude::ClusterWeights::Equal,
            id: None,
            seed: 0,
        })
        .unwrap_err()
        .to_string();
        assert!(e.starts_with(&format!("{}:5: ", csv.display())), "{e}");
        assert!(e.contains("no known feature") && !e.contains("data row"), "{e}");
    }
}
