//! Two-view datasets for the online evaluation (Sec. 7.2.1): the synthetic
//! three- and five-class dual-view sets and a user's CSV with input
//! columns, output columns and a label column used only for scoring.

use std::path::Path;

use afford_learner::synthetic::{five_class_dual_view, three_class_dual_view, DualViewData};
use serde::{Deserialize, Serialize};

use crate::error::{ExperimentError, Result};
use crate::table::{ColumnSelection, Table};

/// Co-occurring input- and output-view samples with ground-truth labels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DualView {
    /// Name used in reports (`three-class`, a file name, …).
    pub name: String,
    /// Input-view (object feature) samples.
    pub inputs: Vec<Vec<f64>>,
    /// Output-view (effect) samples, row for row with `inputs`.
    pub outputs: Vec<Vec<f64>>,
    /// Ground truth, `0..class_names.len()`; for scoring only.
    pub labels: Vec<usize>,
    /// Class names.
    pub class_names: Vec<String>,
    /// Input feature names.
    pub input_names: Vec<String>,
    /// Output feature names.
    pub output_names: Vec<String>,
    /// The object (or other group) each sample came from, for
    /// leave-one-group-out cross-validation (LOOOCV, Sec. 7.3.2).
    #[serde(default)]
    pub groups: Option<Groups>,
}

/// Which group (object) each sample belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Groups {
    /// Group index of each sample, `0..names.len()`.
    pub of: Vec<usize>,
    /// Group names.
    pub names: Vec<String>,
}

fn numbered(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}{i}")).collect()
}

impl DualView {
    fn synthetic(name: &str, d: DualViewData, classes: usize) -> DualView {
        let (din, dout) = (d.inputs[0].len(), d.outputs[0].len());
        DualView {
            name: name.into(),
            inputs: d.inputs,
            outputs: d.outputs,
            labels: d.labels,
            class_names: (1..=classes).map(|c| c.to_string()).collect(),
            input_names: numbered("x", din),
            output_names: numbered("y", dout),
            groups: None,
        }
    }

    /// The three-class 13 + 13-dimensional set of Sec. 7.2.1.1 (99 pairs).
    ///
    /// ```
    /// let d = afford_experiments::online::DualView::three_class(1);
    /// assert_eq!((d.len(), d.inputs[0].len(), d.class_names.len()), (99, 13, 3));
    /// ```
    pub fn three_class(seed: u64) -> DualView {
        Self::synthetic("three-class", three_class_dual_view(seed), 3)
    }

    /// The small five-class 12 + 12-dimensional set of Sec. 7.2.1.2 (500 pairs).
    pub fn five_class_small(seed: u64) -> DualView {
        Self::synthetic("five-class-small", five_class_dual_view(100, seed), 5)
    }

    /// The large five-class set of Sec. 7.2.1.2 (50,000 pairs).
    pub fn five_class_large(seed: u64) -> DualView {
        Self::synthetic("five-class-large", five_class_dual_view(10_000, seed), 5)
    }

    /// Reads a user's two-view CSV: `input` and `output` select columns by
    /// name, 0-based index or range (`x1..x13`, `0-12`), `label` is the
    /// ground-truth column (any values; used only for scoring). Errors name
    /// the file, line and column.
    pub fn from_csv(path: &Path, input: &str, output: &str, label: &str) -> Result<DualView> {
        let table = Table::read(path)?;
        let ic = table.columns(&ColumnSelection(input.into()))?;
        let oc = table.columns(&ColumnSelection(output.into()))?;
        let lc = table.column(label)?;
        if let Some(c) = ic.iter().find(|c| oc.contains(c) || **c == lc) {
            return Err(ExperimentError::Usage(format!(
                "{}: column `{}` is in more than one of --input, --output, --label",
                path.display(),
                table.headers()[*c]
            )));
        }
        let (labels, class_names) = table.labels(lc)?;
        let d = DualView {
            name: path
                .file_stem()
                .map_or_else(|| "data".into(), |s| s.to_string_lossy().into_owned()),
            inputs: table.numeric(&ic)?,
            outputs: table.numeric(&oc)?,
            labels,
            class_names,
            input_names: table.names(&ic),
            output_names: table.names(&oc),
            groups: None,
        };
        d.check()?;
        Ok(d)
    }

    /// Number of sample pairs.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Samples per class.
    pub fn class_counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.class_names.len()];
        for &l in &self.labels {
            c[l] += 1;
        }
        c
    }

    /// Checks shapes: equal row counts, non-empty views, labels in range,
    /// at least two classes.
    pub fn check(&self) -> Result<()> {
        let bad = |m: String| {
            Err(ExperimentError::BadDataset {
                dataset: self.name.clone(),
                message: m,
            })
        };
        if self.inputs.len() != self.len() || self.outputs.len() != self.len() {
            return bad(format!(
                "{} input rows, {} output rows and {} labels",
                self.inputs.len(),
                self.outputs.len(),
                self.len()
            ));
        }
        if self.is_empty() || self.inputs[0].is_empty() || self.outputs[0].is_empty() {
            return bad("no samples or an empty view".into());
        }
        if self.class_names.len() < 2 {
            return bad("needs at least two classes to score".into());
        }
        if self.labels.iter().any(|&l| l >= self.class_names.len()) {
            return bad("a label is outside the class list".into());
        }
        if let Some(g) = &self.groups {
            if g.of.len() != self.len() {
                return bad(format!("{} group ids for {} samples", g.of.len(), self.len()));
            }
            if g.of.iter().any(|&i| i >= g.names.len()) {
                return bad("a group id is outside the group list".into());
            }
        }
        Ok(())
    }

    /// Groups the samples by the text of `column` of a CSV file (e.g. the
    /// `object` column of `afford campaign export`), for leave-one-group-out
    /// cross-validation; the rows must be those [`DualView::from_csv`] read.
    pub fn with_groups_from_csv(mut self, path: &Path, column: &str) -> Result<DualView> {
        let table = Table::read(path)?;
        let c = table.column(column)?;
        let (of, names) = table.labels(c)?;
        self.groups = Some(Groups { of, names });
        self.check()?;
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn synthetic_sets_have_the_thesis_shapes() {
        let s = DualView::five_class_small(0);
        assert_eq!((s.len(), s.inputs[0].len(), s.outputs[0].len()), (500, 12, 12));
        assert_eq!(s.class_counts(), vec![100; 5]);
        assert_eq!(s.input_names[11], "x12");
    }

    #[test]
    fn csv_views_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("pushes.csv");
        let mut f = std::fs::File::create(&p).unwrap();
        writeln!(f, "a,b,e1,e2,kind").unwrap();
        for i in 0..6 {
            writeln!(f, "{i},1,{},0.5,{}", i * 2, if i % 2 == 0 { "roll" } else { "slide" }).unwrap();
        }
        drop(f);
        let d = DualView::from_csv(&p, "a,b", "e1..e2", "kind").unwrap();
        assert_eq!((d.len(), d.inputs[0].len(), d.outputs[0].len()), (6, 2, 2));
        assert_eq!(d.class_names, vec!["roll", "slide"]);
        let e = DualView::from_csv(&p, "a,e1", "e1..e2", "kind")
            .unwrap_err()
            .to_string();
        assert!(e.contains("e1") && e.contains("more than one"), "{e}");
        let e = DualView::from_csv(&p, "a", "zz", "kind").unwrap_err().to_string();
        assert!(e.contains("zz"), "{e}");
    }
}
