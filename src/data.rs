//! Two-view data for the CLI: from a user's CSV or, with no file, the
//! three-class dual-view data of Sec. 7.2.1.1 generated in-process.

use std::path::PathBuf;

use afford_experiments::{ColumnSelection, Table};
use afford_learner::synthetic::three_class_dual_view;

use crate::commands::CliError;

/// Samples of one or two views, with optional ground truth.
pub struct ViewData {
    pub inputs: Vec<Vec<f64>>,
    pub outputs: Vec<Vec<f64>>,
    pub input_names: Vec<String>,
    pub output_names: Vec<String>,
    pub labels: Option<Vec<usize>>,
    pub label_names: Vec<String>,
    pub source: String,
    /// The file line (header = line 1) of each row; empty for generated data.
    pub lines: Vec<u64>,
}

/// Where the data comes from and which columns form each view.
#[derive(Debug, Clone, clap::Args)]
pub struct DataArgs {
    /// CSV file with a header row. Without it, the three-class dual-view
    /// data of Sec. 7.2.1.1 (99 pairs, 13 + 13 features) is generated from --seed.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Input-view (object feature) columns: names, 0-based indices or
    /// ranges such as `x1..x13` or `0-12`, comma-separated (for `predict`,
    /// by default the columns the model was trained on).
    #[arg(long)]
    pub input: Option<String>,
    /// Output-view (effect) columns, as for --input (for `predict`, read
    /// only to score the predictions against --label).
    #[arg(long)]
    pub output: Option<String>,
    /// Ground-truth label column, used only for scoring, never for training
    /// (`predict` prints class discovery and prediction on the rows, with
    /// the model's output columns unless --output is given, and adds the
    /// label to its CSV).
    #[arg(long)]
    pub label: Option<String>,
}

fn generated(seed: u64) -> ViewData {
    let d = three_class_dual_view(seed);
    ViewData {
        input_names: (1..=13).map(|i| format!("x{i}")).collect(),
        output_names: (1..=13).map(|i| format!("y{i}")).collect(),
        inputs: d.inputs,
        outputs: d.outputs,
        labels: Some(d.labels),
        label_names: vec!["1".into(), "2".into(), "3".into()],
        source: format!("three-class dual-view data (Sec. 7.2.1.1), seed {seed}"),
        lines: Vec::new(),
    }
}

/// The columns of `table` named exactly as a model's `view` was trained on
/// (`names`, saved with the model); a missing one says so and how to choose
/// others.
fn model_columns(table: &Table, names: &[String], view: &str) -> Result<Vec<usize>, CliError> {
    names
        .iter()
        .map(|n| {
            table.headers().iter().position(|h| h == n).ok_or_else(|| {
                CliError::Usage(format!(
                    "{}: no column `{n}`: the model's {view} view was trained on columns {}; \
                     choose this file's columns with --{view}",
                    table.source(),
                    names.join(", ")
                ))
            })
        })
        .collect()
}

impl ViewData {
    /// Where row `i` is, for messages: `file:line` for a CSV, the pair's
    /// 1-based number for generated data.
    pub fn at(&self, i: usize) -> String {
        match self.lines.get(i) {
            Some(line) => format!("{}:{line}", self.source),
            None => format!("{}: pair {}", self.source, i + 1),
        }
    }
}

impl DataArgs {
    /// Loads the views; `need_output` is false for prediction, where the
    /// output view is read only to score against --label. `default_input`
    /// and `default_output` name the columns when --input or --output is
    /// not given (the names saved with a model; --output then only with
    /// --label). No column may be in more than one of the views and the
    /// label.
    pub fn load(
        &self,
        seed: u64,
        need_output: bool,
        default_input: &[String],
        default_output: &[String],
    ) -> Result<ViewData, CliError> {
        self.read(seed, need_output, default_input, default_output, None)
            .map(|(data, _)| data)
    }

    /// [`Self::load`] and, from the same read of the file, the id column
    /// carried through to `predict`'s CSV: `id` when given, else a column
    /// named `trial` when the file has one (a campaign export's), else none.
    /// Generated data has none.
    pub fn load_with_ids(
        &self,
        seed: u64,
        default_input: &[String],
        default_output: &[String],
        id: Option<&str>,
    ) -> Result<(ViewData, Option<Ids>), CliError> {
        self.read(seed, false, default_input, default_output, Some(id))
    }

    fn read(
        &self,
        seed: u64,
        need_output: bool,
        default_input: &[String],
        default_output: &[String],
        ids: Option<Option<&str>>,
    ) -> Result<(ViewData, Option<Ids>), CliError> {
        let Some(path) = &self.data else {
            if self.input.is_some() || self.output.is_some() || self.label.is_some() {
                return Err(CliError::Usage(
                    "--input, --output and --label select columns of --data FILE.csv".into(),
                ));
            }
            if let Some(Some(_)) = ids {
                return Err(CliError::Usage("--id selects a column of --data FILE.csv".into()));
            }
            return Ok((generated(seed), None));
        };
        let table = Table::read(path)?;
        let id_col = match ids {
            Some(Some(name)) => Some(table.column(name)?),
            Some(None) => table.headers().iter().position(|h| h == "trial"),
            None => None,
        };
        let ids = id_col.map(|c| (table.headers()[c].clone(), table.text(c)));
        let in_cols = match (&self.input, default_input.is_empty()) {
            (Some(s), _) => table.columns(&ColumnSelection(s.clone()))?,
            (None, false) => model_columns(&table, default_input, "input")?,
            (None, true) => return Err(CliError::Usage("--input COLUMNS is required with --data".into())),
        };
        let out_cols = match (&self.output, need_output) {
            (Some(s), _) => table.columns(&ColumnSelection(s.clone()))?,
            (None, true) => return Err(CliError::Usage("--output COLUMNS is required with --data".into())),
            (None, false) if self.label.is_some() && !default_output.is_empty() => {
                model_columns(&table, default_output, "output")?
            }
            (None, false) => Vec::new(),
        };
        let label_col = self.label.as_deref().map(|l| table.column(l)).transpose()?;
        let mut seen = std::collections::BTreeSet::new();
        for &c in in_cols.iter().chain(&out_cols).chain(&label_col) {
            if !seen.insert(c) {
                return Err(CliError::Usage(format!(
                    "{}: column `{}` is selected twice; a column may be in only one of --input, --output \
                     and --label, once",
                    path.display(),
                    table.headers()[c]
                )));
            }
        }
        let (labels, label_names) = match label_col {
            Some(c) => {
                let (idx, names) = table.labels(c)?;
                (Some(idx), names)
            }
            None => (None, Vec::new()),
        };
        let data = ViewData {
            inputs: table.numeric(&in_cols)?,
            outputs: if out_cols.is_empty() {
                Vec::new()
            } else {
                table.numeric(&out_cols)?
            },
            input_names: table.names(&in_cols),
            output_names: table.names(&out_cols),
            labels,
            label_names,
            source: path.display().to_string(),
            lines: table.lines().to_vec(),
        };
        Ok((data, ids))
    }
}

/// An id column: its header name and its cells, one per data row.
pub type Ids = (String, Vec<String>);

#[cfg(test)]
mod tests {
    use super::*;

    fn args(path: &std::path::Path) -> DataArgs {
        DataArgs {
            data: Some(path.to_path_buf()),
            input: Some("x".into()),
            output: None,
            label: None,
        }
    }

    fn ids(a: &DataArgs, id: Option<&str>) -> Result<Option<Ids>, CliError> {
        a.load_with_ids(0, &[], &[], id).map(|(_, ids)| ids)
    }

    #[test]
    fn ids_default_to_a_trial_column_and_name_a_missing_one() {
        let dir = tempfile::tempdir().unwrap();
        let with = dir.path().join("with.csv");
        std::fs::write(&with, "trial,x,y\n0007-book,1,2\n\"0008,can\",3,4\n").unwrap();
        let (name, ids_read) = ids(&args(&with), None).unwrap().unwrap();
        assert_eq!(
            (name.as_str(), ids_read),
            ("trial", vec!["0007-book".to_string(), "0008,can".to_string()])
        );
        let (name, ids_read) = ids(&args(&with), Some("y")).unwrap().unwrap();
        assert_eq!((name.as_str(), ids_read), ("y", vec!["2".to_string(), "4".to_string()]));
        let e = ids(&args(&with), Some("nosuch")).unwrap_err().to_string();
        assert!(e.contains("nosuch") && e.contains("with.csv"), "{e}");
        let without = dir.path().join("without.csv");
        std::fs::write(&without, "x,y\n1,2\n").unwrap();
        assert!(ids(&args(&without), None).unwrap().is_none());
        let generated = DataArgs {
            data: None,
            input: None,
            output: None,
            label: None,
        };
        assert!(ids(&generated, None).unwrap().is_none());
        assert!(ids(&generated, Some("trial")).is_err());
    }
}
