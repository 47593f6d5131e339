//! Labelled datasets: the five UCI sets of Sec. 7.1.1 (embedded in the
//! binary from `assets/datasets/uci/`), the Bojer et al. (2001)
//! ten-dimensional simulated set "SIM", and any labelled CSV a user has.

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::{ExperimentError, Result};
use crate::table::{DataError, Table};

/// A labelled dataset: one row of features per sample and a class index
/// per sample, indexing `class_names`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    /// Short name, e.g. `iris` or `SIM`.
    pub name: String,
    /// `N × n` features; NaN marks a missing value.
    pub features: Vec<Vec<f64>>,
    /// Class index of each sample, `< class_names.len()`.
    pub labels: Vec<usize>,
    /// Name of each class.
    pub class_names: Vec<String>,
    /// Name of each feature.
    pub feature_names: Vec<String>,
}

/// The datasets of Table 7.2, in the thesis's row order.
pub const TABLE_DATASETS: [&str; 6] = ["SIM", "iris", "ionosphere", "wine", "soybean", "wdbc"];

const IRIS: &str = include_str!("../../../assets/datasets/uci/iris.data");
const WINE: &str = include_str!("../../../assets/datasets/uci/wine.data");
const WDBC: &str = include_str!("../../../assets/datasets/uci/wdbc.data");
const IONOSPHERE: &str = include_str!("../../../assets/datasets/uci/ionosphere.data");
const SOYBEAN: &str = include_str!("../../../assets/datasets/uci/soybean-small.data");

const WINE_FEATURES: [&str; 13] = [
    "alcohol",
    "malic acid",
    "ash",
    "alcalinity of ash",
    "magnesium",
    "total phenols",
    "flavanoids",
    "nonflavanoid phenols",
    "proanthocyanins",
    "colour intensity",
    "hue",
    "OD280/OD315",
    "proline",
];

const WDBC_BASE: [&str; 10] = [
    "radius",
    "texture",
    "perimeter",
    "area",
    "smoothness",
    "compactness",
    "concavity",
    "concave points",
    "symmetry",
    "fractal dimension",
];

const SOYBEAN_FEATURES: [&str; 35] = [
    "date",
    "plant-stand",
    "precip",
    "temp",
    "hail",
    "crop-hist",
    "area-damaged",
    "severity",
    "seed-tmt",
    "germination",
    "plant-growth",
    "leaves",
    "leafspots-halo",
    "leafspots-marg",
    "leafspot-size",
    "leaf-shread",
    "leaf-malf",
    "leaf-mild",
    "stem",
    "lodging",
    "stem-cankers",
    "canker-lesion",
    "fruiting-bodies",
    "external-decay",
    "mycelium",
    "int-discolor",
    "sclerotia",
    "fruit-pods",
    "fruit-spots",
    "seed",
    "mold-growth",
    "seed-discolor",
    "seed-size",
    "shriveling",
    "roots",
];

impl Dataset {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.features.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.features.is_empty()
    }

    /// Number of features.
    pub fn dim(&self) -> usize {
        self.feature_names.len()
    }

    /// Number of classes.
    pub fn classes(&self) -> usize {
        self.class_names.len()
    }

    /// How many samples each class has.
    pub fn class_counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.classes()];
        for &l in &self.labels {
            c[l] += 1;
        }
        c
    }

    /// Checks shapes and labels: at least one sample and two classes,
    /// every row of `dim()` values, every label a class index, no
    /// infinite value, no sample with every feature missing.
    pub fn validate(&self) -> Result<()> {
        let bad = |message: String| ExperimentError::BadDataset {
            dataset: self.name.clone(),
            message,
        };
        if self.is_empty() {
            return Err(bad("no samples".into()));
        }
        if self.dim() == 0 {
            return Err(bad("no features".into()));
        }
        if self.labels.len() != self.len() {
            return Err(bad(format!("{} labels for {} samples", self.labels.len(), self.len())));
        }
        if self.classes() < 2 {
            return Err(bad(format!(
                "{} class(es); classification needs at least 2",
                self.classes()
            )));
        }
        for (i, row) in self.features.iter().enumerate() {
            if row.len() != self.dim() {
                return Err(bad(format!(
                    "sample {i} has {} features, expected {}",
                    row.len(),
                    self.dim()
                )));
            }
            if row.iter().any(|v| v.is_infinite()) {
                return Err(bad(format!("sample {i} has an infinite value")));
            }
            if row.iter().all(|v| v.is_nan()) {
                return Err(bad(format!("sample {i} has every feature missing")));
            }
        }
        if let Some(i) = self.labels.iter().position(|&l| l >= self.classes()) {
            return Err(bad(format!(
                "sample {i} has label {} of {} classes",
                self.labels[i],
                self.classes()
            )));
        }
        Ok(())
    }

    /// Loads a dataset by name: `iris`, `wine`, `wdbc` (alias `wbc`),
    /// `ionosphere` (`iono`), `soybean` (`soy`, `soybean-small`) or `SIM`
    /// (`sim`, the simulated set drawn with `seed`). Case-insensitive.
    pub fn by_name(name: &str, seed: u64) -> Result<Dataset> {
        match name.to_ascii_lowercase().as_str() {
            "iris" => Ok(Self::iris()),
            "wine" => Ok(Self::wine()),
            "wdbc" | "wbc" => Ok(Self::wdbc()),
            "ionosphere" | "iono" => Ok(Self::ionosphere()),
            "soybean" | "soy" | "soybean-small" => Ok(Self::soybean()),
            "sim" | "simulated" => Ok(Self::sim(seed)),
            _ => Err(ExperimentError::Usage(format!(
                "unknown dataset `{name}`; known: {}",
                TABLE_DATASETS.join(", ")
            ))),
        }
    }

    /// Fisher's iris data: 150 × 4, 3 classes.
    pub fn iris() -> Dataset {
        let names = ["sepal length", "sepal width", "petal length", "petal width"];
        embedded("iris", IRIS, 4, &[], &names.map(String::from))
    }

    /// The wine data: 178 × 13, 3 classes (the class is the first column).
    pub fn wine() -> Dataset {
        embedded("wine", WINE, 0, &[], &WINE_FEATURES.map(String::from))
    }

    /// The Wisconsin diagnostic breast cancer data (WBC in the thesis):
    /// 569 × 30, 2 classes (column 0, the ID, is dropped; column 1 is the class).
    pub fn wdbc() -> Dataset {
        let names: Vec<String> = ["mean", "se", "worst"]
            .iter()
            .flat_map(|s| WDBC_BASE.iter().map(move |b| format!("{b} ({s})")))
            .collect();
        embedded("wdbc", WDBC, 1, &[0], &names)
    }

    /// The ionosphere data: 351 × 34, 2 classes (`b`, `g`).
    pub fn ionosphere() -> Dataset {
        let names: Vec<String> = (1..=34).map(|i| format!("a{i}")).collect();
        embedded("ionosphere", IONOSPHERE, 34, &[], &names)
    }

    /// The small soybean data: 47 × 35, 4 classes (D1–D4).
    pub fn soybean() -> Dataset {
        embedded("soybean", SOYBEAN, 35, &[], &SOYBEAN_FEATURES.map(String::from))
    }

    /// The ten-dimensional simulated set of Bojer et al. (2001), Sec. 7.1.1,
    /// following the recipe in notes.md: six 2-D clusters of 15 points each
    /// (90 × 10, 3 classes, two clusters per class); each point uniform in a
    /// box of the given centre and full widths (centre ± width/2), clipped to
    /// `[0, 1]`. Dimensions 3–6 are `x₁ + N(0, v)` with variances
    /// v = 0.05, 0.1, 0.2, 0.5; dimensions 7–10 are pure noise
    /// U(−0.5, 0.5), U(−0.2, 0.2), N(0, 0.5), N(0, 0.2) (variances).
    /// Samples are ordered cluster by cluster; the same `seed` gives the
    /// same set.
    pub fn sim(seed: u64) -> Dataset {
        /// (centre, full widths, class 1-based)
        type Cluster = ((f64, f64), (f64, f64), usize);
        const CLUSTERS: [Cluster; 6] = [
            ((0.28, 0.15), (0.2, 0.2), 1),
            ((0.65, 0.075), (0.1, 0.1), 2),
            ((0.1, 0.65), (0.2, 0.15), 2),
            ((0.55, 0.95), (0.2, 0.15), 3),
            ((0.75, 0.6), (0.15, 0.075), 1),
            ((0.85, 0.65), (0.15, 0.06), 3),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let normal = |var: f64| Normal::new(0.0, var.sqrt()).expect("positive variance");
        let n3_6 = [0.05, 0.1, 0.2, 0.5].map(normal);
        let (n9, n10) = (normal(0.5), normal(0.2));
        let mut features = Vec::with_capacity(90);
        let mut labels = Vec::with_capacity(90);
        for &((cx, cy), (wx, wy), class) in &CLUSTERS {
            for _ in 0..15 {
                let x1 = (cx + wx * (rng.random::<f64>() - 0.5)).clamp(0.0, 1.0);
                let x2 = (cy + wy * (rng.random::<f64>() - 0.5)).clamp(0.0, 1.0);
                let mut row = vec![x1, x2];
                for n in &n3_6 {
                    row.push(x1 + n.sample(&mut rng));
                }
                row.push(rng.random::<f64>() - 0.5);
                row.push(0.4 * (rng.random::<f64>() - 0.5));
                row.push(n9.sample(&mut rng));
                row.push(n10.sample(&mut rng));
                features.push(row);
                labels.push(class - 1);
            }
        }
        Dataset {
            name: "SIM".into(),
            features,
            labels,
            class_names: vec!["1".into(), "2".into(), "3".into()],
            feature_names: (1..=10).map(|i| format!("x{i}")).collect(),
        }
    }

    /// Any labelled CSV file with a header row: `label_column` (a header
    /// name or a 0-based index) holds the class (any text); every other
    /// column must be numeric (missing values as [`Table::numeric`] reads
    /// them: empty, `?`, `NA` or `NaN` in any case). Classes are numbered in sorted order of their names.
    pub fn from_csv(path: impl AsRef<Path>, label_column: &str) -> Result<Dataset> {
        let path = path.as_ref();
        let table = Table::read(path)?;
        Self::from_table(&table, label_column)
    }

    /// As [`Dataset::from_csv`], with the feature columns chosen by
    /// `input` (names, indices and ranges as [`Table::columns`] reads them;
    /// `None`: every column but the label). Columns not chosen may hold
    /// text, such as a campaign export's `trial` and `object`.
    pub fn from_csv_columns(path: impl AsRef<Path>, label_column: &str, input: Option<&str>) -> Result<Dataset> {
        let table = Table::read(path.as_ref())?;
        Self::from_table_columns(&table, label_column, input)
    }

    /// As [`Dataset::from_csv`], from a table already read.
    pub fn from_table(table: &Table, label_column: &str) -> Result<Dataset> {
        Self::from_table_columns(table, label_column, None)
    }

    /// As [`Dataset::from_csv_columns`], from a table already read.
    pub fn from_table_columns(table: &Table, label_column: &str, input: Option<&str>) -> Result<Dataset> {
        let label = table.column(label_column)?;
        let columns: Vec<usize> = match input {
            None => (0..table.headers().len()).filter(|&c| c != label).collect(),
            Some(sel) => {
                let c = table.columns(&crate::table::ColumnSelection(sel.to_string()))?;
                if c.contains(&label) {
                    return Err(DataError::Malformed {
                        path: table.source().to_string(),
                        message: format!("the label column `{label_column}` is also among the --input features"),
                    }
                    .into());
                }
                c
            }
        };
        if columns.is_empty() {
            return Err(DataError::Malformed {
                path: table.source().to_string(),
                message: format!("no feature columns besides the label column `{label_column}`"),
            }
            .into());
        }
        let features = table.numeric(&columns)?;
        if let Some(i) = features.iter().position(|row| row.iter().all(|v| v.is_nan())) {
            return Err(DataError::AtLine {
                path: table.source().to_string(),
                line: table.lines().get(i).copied().unwrap_or(0),
                message: "every feature of this row is missing".into(),
            }
            .into());
        }
        let (labels, class_names) = table.labels(label)?;
        let name = Path::new(table.source())
            .file_stem()
            .map_or_else(|| table.source().to_string(), |s| s.to_string_lossy().into_owned());
        let ds = Dataset {
            name,
            features,
            labels,
            class_names,
            feature_names: table.names(&columns),
        };
        ds.validate()?;
        Ok(ds)
    }
}

/// Parses an embedded header-less UCI file: comma-separated, the class in
/// column `label`, columns in `drop` ignored, the rest numeric (`?` missing).
fn embedded(name: &str, text: &str, label: usize, drop: &[usize], feature_names: &[String]) -> Dataset {
    let mut features = Vec::new();
    let mut raw_labels = Vec::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let row: Vec<f64> = cells
            .iter()
            .enumerate()
            .filter(|(c, _)| *c != label && !drop.contains(c))
            .map(|(_, v)| {
                if *v == "?" {
                    f64::NAN
                } else {
                    v.parse().expect("embedded data are numeric")
                }
            })
            .collect();
        features.push(row);
        raw_labels.push(cells[label].to_string());
    }
    let mut class_names = raw_labels.clone();
    class_names.sort();
    class_names.dedup();
    let labels = raw_labels
        .iter()
        .map(|l| class_names.binary_search(l).expect("label is listed"))
        .collect();
    Dataset {
        name: name.into(),
        features,
        labels,
        class_names,
        feature_names: feature_names.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(d: &Dataset) -> (usize, usize, usize) {
        d.validate().unwrap();
        assert!(d.features.iter().all(|r| r.len() == d.dim()));
        (d.len(), d.dim(), d.classes())
    }

    #[test]
    fn loaders_give_the_published_shapes() {
        assert_eq!(shape(&Dataset::iris()), (150, 4, 3));
        assert_eq!(shape(&Dataset::wine()), (178, 13, 3));
        assert_eq!(shape(&Dataset::wdbc()), (569, 30, 2));
        assert_eq!(shape(&Dataset::ionosphere()), (351, 34, 2));
        assert_eq!(shape(&Dataset::soybean()), (47, 35, 4));
        assert_eq!(shape(&Dataset::sim(1)), (90, 10, 3));
        assert_eq!(Dataset::iris().class_counts(), vec![50, 50, 50]);
        assert_eq!(Dataset::wine().class_counts(), vec![59, 71, 48]);
        assert_eq!(Dataset::wdbc().class_counts(), vec![357, 212]);
        assert_eq!(Dataset::ionosphere().class_counts(), vec![126, 225]);
        assert_eq!(Dataset::soybean().class_counts(), vec![10, 10, 10, 17]);
        assert_eq!(Dataset::sim(1).class_counts(), vec![30, 30, 30]);
        assert_eq!(Dataset::wdbc().class_names, vec!["B", "M"]);
    }

    #[test]
    fn sim_is_seeded_and_in_range() {
        let (a, b) = (Dataset::sim(3), Dataset::sim(3));
        assert_eq!(a, b);
        assert_ne!(a, Dataset::sim(4));
        for r in &a.features {
            assert!((0.0..=1.0).contains(&r[0]) && (0.0..=1.0).contains(&r[1]));
            assert!(r[6].abs() <= 0.5 && r[7].abs() <= 0.2);
        }
    }

    #[test]
    fn by_name_knows_aliases_and_rejects_others() {
        assert_eq!(Dataset::by_name("WBC", 0).unwrap().name, "wdbc");
        assert_eq!(Dataset::by_name("sim", 0).unwrap().name, "SIM");
        let e = Dataset::by_name("mnist", 0).unwrap_err().to_string();
        assert!(e.contains("mnist") && e.contains("iris"), "{e}");
    }

    fn csv(text: &str, label: &str) -> Result<Dataset> {
        let t = Table::from_reader(text.as_bytes(), "user.csv")?;
        Dataset::from_table(&t, label)
    }

    #[test]
    fn csv_with_a_label_column() {
        let d = csv("a,kind,b\n1,x,2\n3,y,4\n5,x,6\n", "kind").unwrap();
        assert_eq!(d.features, vec![vec![1.0, 2.0], vec![3.0, 4.0], vec![5.0, 6.0]]);
        assert_eq!(d.labels, vec![0, 1, 0]);
        assert_eq!(d.feature_names, vec!["a", "b"]);
        assert_eq!(d.name, "user");
        assert_eq!(csv("a,kind,b\n1,x,2\n3,y,4\n", "1").unwrap().labels, vec![0, 1]);
    }

    #[test]
    fn csv_errors_are_clear() {
        let e = csv("a,kind\n1,x\nfoo,y\n", "kind").unwrap_err().to_string();
        assert!(
            e.contains("user.csv:3") && e.contains("`a`") && e.contains("foo"),
            "{e}"
        );
        let e = csv("a,kind\n1,x\n2,y\n", "class").unwrap_err().to_string();
        assert!(e.contains("no column `class`") && e.contains("a, kind"), "{e}");
        let e = csv("a,kind\n1,x\n2,x\n", "kind").unwrap_err().to_string();
        assert!(e.contains("1 class"), "{e}");
        assert!(csv("kind\nx\ny\n", "kind").is_err());
        let e = csv("a,b,kind\n1,2,x\n\nNA,?,y\n", "kind").unwrap_err().to_string();
        assert!(e.starts_with("user.csv:4: every feature"), "{e}");
    }

    #[test]
    fn chosen_columns_leave_text_columns_out() {
        let text = "trial,object,O1,O2,label\nt0,can,1,2,rolling\nt1,book,3,4,non-rolling\n";
        let table = Table::from_reader(text.as_bytes(), "export.csv").unwrap();
        let d = Dataset::from_table_columns(&table, "label", Some("O1..O2")).unwrap();
        assert_eq!(d.feature_names, vec!["O1", "O2"]);
        assert_eq!(d.features[1], vec![3.0, 4.0]);
        // without a selection the text columns are features, and an error
        let e = Dataset::from_table(&table, "label").unwrap_err().to_string();
        assert!(e.contains("`trial`") && e.contains("t0"), "{e}");
        let e = Dataset::from_table_columns(&table, "label", Some("O1,label"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("label column"), "{e}");
    }
}
