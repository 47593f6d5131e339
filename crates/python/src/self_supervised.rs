//! The self-supervised multi-view learner, built and trained as
//! `afford learn` builds and trains it.

use afford_learner::classify::{ClassifierParams, CrossViewClassifier};
use afford_learner::evaluation::score;
use afford_learner::lattice::{Lattice, LatticeShape};
use afford_learner::learner::{canonical_notation, LearnerKind, LearnerParams, PhaseSwitch, SelfSupervisedLearner};
use afford_learner::meta::EdgeVotes;
use afford_learner::relevance::{NoRelevance, RelevanceRule};
use afford_learner::scaling::MinMaxScaler;
use afford_learner::view::Scaling;
use afford_learner::LearnerError;
use afford_relevance::any::AnyRule;
use afford_relevance::fc2::Fc2;
use afford_relevance::grlvq::Grlvq;
use afford_relevance::rlvq::Rlvq;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::rows::{class_indices, flat_to_array2, Matrix, Rows};
use crate::{guarded, value_error};

/// Training-time relevance of the input view (Sec. 5.3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Relevance {
    None,
    Rlvq,
    Grlvq,
    Fc2,
}

/// The self-supervised learners `afford learn` trains: short name,
/// thesis notation, base learner and training-time relevance.
const LEARNERS: [(&str, &str, LearnerKind, Relevance); 8] = [
    ("SOM⇔SOM", "SOM ⇔ SOM", LearnerKind::SomSom, Relevance::None),
    ("SSSOM", "(SOM → SOM) ⇔ SOM", LearnerKind::SsSom, Relevance::None),
    ("SSLVQ", "(SOM → LVQ1) ⇔ SOM", LearnerKind::SsLvq, Relevance::None),
    ("SSGLVQ", "(SOM → GLVQ) ⇔ SOM", LearnerKind::SsGlvq, Relevance::None),
    ("SSRLVQ1", "(SOM → RLVQ1) ⇔ SOM", LearnerKind::SsLvq, Relevance::Rlvq),
    ("SSGRLVQ", "(SOM → GRLVQ) ⇔ SOM", LearnerKind::SsGlvq, Relevance::Grlvq),
    ("SSFC2LVQ1", "(SOM → FC2LVQ1) ⇔ SOM", LearnerKind::SsLvq, Relevance::Fc2),
    (
        "SSFC2GLVQ",
        "(SOM → FC2GLVQ) ⇔ SOM",
        LearnerKind::SsGlvq,
        Relevance::Fc2,
    ),
];

/// Parses a learner's short name or notation as `afford learn --learner` does.
fn parse_learner(name: &str) -> PyResult<(LearnerKind, Relevance)> {
    if let Ok(kind) = name.parse::<LearnerKind>() {
        return Ok((kind, Relevance::None));
    }
    let t = canonical_notation(name);
    LEARNERS
        .iter()
        .find(|(short, notation, ..)| t == canonical_notation(short) || t == canonical_notation(notation))
        .map(|&(_, _, kind, rel)| (kind, rel))
        .ok_or_else(|| {
            let known: Vec<&str> = LEARNERS.iter().map(|l| l.0).collect();
            value_error(format!(
                "learner={name:?}: unknown; the self-supervised learners are {} (or the thesis's notation, \
                 e.g. \"(SOM → FC2GLVQ) ⇔ SOM\"); the supervised ones are classes of their own (afford.GLVQ, …)",
                known.join(", ")
            ))
        })
}

/// A trained learner with its relevance rule's type, as saved. One per
/// estimator, so the variants' size difference costs nothing worth a box.
#[derive(Clone)]
#[allow(clippy::large_enum_variant)]
enum Model {
    /// No training-time relevance (saved as `NoRelevance`, as the command line does).
    Plain(SelfSupervisedLearner<NoRelevance>),
    /// A training-time relevance rule.
    Any(SelfSupervisedLearner<AnyRule>),
}

macro_rules! with_model {
    ($m:expr, $l:ident => $e:expr) => {
        match $m {
            Model::Plain($l) => $e,
            Model::Any($l) => $e,
        }
    };
}

fn err(e: LearnerError) -> PyErr {
    value_error(e)
}

/// The native half of `afford.SelfSupervisedLearner`: one learner, its
/// classification-time options, and the classifier built from it (kept
/// until the learner trains again).
#[pyclass(module = "afford._afford")]
pub struct SelfSupervisedCore {
    model: Model,
    culling: bool,
    classifier: Option<CrossViewClassifier>,
}

/// Settings of a new learner (the options of `afford learn`).
struct Settings<'a> {
    learner: &'a str,
    rows: usize,
    cols: usize,
    lattice: &'a str,
    switch: f64,
    planned: u64,
    beta: Option<f64>,
    fixed_output_metric: bool,
    output_every: u64,
    scaling: &'a str,
    edge_votes: &'a str,
    seed: u64,
}

fn build(s: &Settings<'_>, x: Rows<'_>, y: Rows<'_>, names: (Vec<String>, Vec<String>)) -> PyResult<Model> {
    let (kind, relevance) = parse_learner(s.learner)?;
    match (s.beta, relevance) {
        (Some(beta), Relevance::Rlvq | Relevance::Grlvq) => Rlvq { beta }
            .check()
            .map_err(|m| value_error(format!("beta={beta}: {m}")))?,
        (Some(beta), _) => {
            return Err(value_error(format!(
                "beta={beta}: {} has no relevance learning rate (only SSRLVQ1 and SSGRLVQ do)",
                s.learner
            )))
        }
        (None, _) => {}
    }
    if !(s.switch > 0.0 && s.switch < 1.0) {
        return Err(value_error(format!(
            "switch={}: must be in (0, 1), the fraction of the run after which the input view leaves SOM",
            s.switch
        )));
    }
    let max = Lattice::MAX_NODES;
    if s.rows == 0 || s.cols == 0 || !(2..=max).contains(&s.rows.saturating_mul(s.cols)) {
        return Err(value_error(format!(
            "rows={} cols={}: a codebook holds 2 to {max} prototypes",
            s.rows, s.cols
        )));
    }
    if s.planned == 0 {
        return Err(value_error("the planned number of training samples must be at least 1"));
    }
    let shape = match s.lattice.to_ascii_lowercase().as_str() {
        "hexagonal" => LatticeShape::Hexagonal,
        "rectangular" => LatticeShape::Rectangular,
        other => {
            return Err(value_error(format!(
                "lattice={other:?}: expected \"hexagonal\" or \"rectangular\""
            )))
        }
    };
    let edge_votes = match s.edge_votes {
        "ignore" => EdgeVotes::Ignore,
        "count" => EdgeVotes::Count,
        other => {
            return Err(value_error(format!(
                "edge_votes={other:?}: expected \"ignore\" or \"count\""
            )))
        }
    };
    if x.len() != y.len() || x.len() == 0 {
        return Err(value_error(format!(
            "X and Y must have the same, non-zero number of rows (got {} and {})",
            x.len(),
            y.len()
        )));
    }
    let (nin, nout) = (x.cols(), y.cols());
    let planned = s.planned;
    let mut params = LearnerParams::thesis(kind, nin, nout, planned).with_switch(PhaseSwitch::AtFraction {
        fraction: s.switch,
        planned,
    });
    for (view, rows, names, what) in [
        (&mut params.input, x, names.0, "X"),
        (&mut params.output, y, names.1, "Y"),
    ] {
        view.rows = s.rows;
        view.cols = s.cols;
        view.shape = shape;
        if names.len() != rows.cols() {
            return Err(value_error(format!(
                "{what}: {} feature names for {} features",
                names.len(),
                rows.cols()
            )));
        }
        view.names = names;
        view.scaling = match s.scaling {
            "fitted" => {
                Scaling::MinMax(MinMaxScaler::fit(&rows.to_vecs()).map_err(|e| value_error(format!("{what}: {e}")))?)
            }
            "online" => Scaling::Online { width: 2.0 },
            other => {
                return Err(value_error(format!(
                    "scaling={other:?}: expected \"fitted\" or \"online\""
                )))
            }
        };
    }
    params.seed = s.seed;
    params.meta.edge_votes = edge_votes;
    if !s.fixed_output_metric {
        params = params.with_output_relevance(s.output_every.max(1));
    }
    let rule = match relevance {
        Relevance::None => AnyRule::None,
        Relevance::Rlvq => AnyRule::Rlvq(Rlvq {
            beta: s.beta.unwrap_or(0.1),
        }),
        Relevance::Grlvq => AnyRule::Grlvq(Grlvq {
            beta: s.beta.unwrap_or(0.1),
        }),
        Relevance::Fc2 => AnyRule::Fc2(Fc2::self_supervised(s.rows * s.cols, nin)),
    };
    Ok(match rule {
        AnyRule::None => Model::Plain(SelfSupervisedLearner::new(params).map_err(err)?),
        rule => Model::Any(SelfSupervisedLearner::with_relevance(params, rule).map_err(err)?),
    })
}

/// Trains `l` on the pairs `order` of `(x, y)`, naming the failing row.
fn train<R: RelevanceRule>(
    l: &mut SelfSupervisedLearner<R>,
    x: Rows<'_>,
    y: Rows<'_>,
    order: &[usize],
) -> PyResult<()> {
    for &i in order {
        l.partial_fit(x.row(i), y.row(i))
            .map_err(|e| value_error(format!("row {i}: {e}")))?;
    }
    Ok(())
}

fn check_pairs(x: Rows<'_>, y: Rows<'_>, nin: usize, nout: usize) -> PyResult<()> {
    if x.len() != y.len() {
        return Err(value_error(format!(
            "X and Y must have the same number of rows (got {} and {})",
            x.len(),
            y.len()
        )));
    }
    check_dim(x, nin, "X")?;
    check_dim(y, nout, "Y")
}

fn check_dim(x: Rows<'_>, dim: usize, what: &str) -> PyResult<()> {
    if x.cols() != dim {
        return Err(value_error(format!(
            "{what} has {} features per sample, but the learner was built for {dim}",
            x.cols()
        )));
    }
    Ok(())
}

impl SelfSupervisedCore {
    /// One online step per row of `(x, y)`, in order, after checking them.
    /// A single pair keeps the interpreter lock (one step is a few
    /// microseconds, shorter than releasing and retaking it); a batch
    /// releases it.
    fn step_rows(&mut self, py: Python<'_>, x: Rows<'_>, y: Rows<'_>) -> PyResult<()> {
        let (nin, nout) = self.dims();
        check_pairs(x, y, nin, nout)?;
        self.classifier = None;
        let model = &mut self.model;
        let order: Vec<usize> = (0..x.len()).collect();
        let mut step = move || guarded("partial_fit", || with_model!(model, l => train(l, x, y, &order)));
        if x.len() == 1 {
            step()
        } else {
            py.detach(step)
        }
    }

    fn dims(&self) -> (usize, usize) {
        with_model!(&self.model, l => (l.params().input.dim, l.params().output.dim))
    }

    /// The classifier of the learner as it is now (built on first use).
    fn classifier(&mut self, py: Python<'_>) -> PyResult<&CrossViewClassifier> {
        if self.classifier.is_none() {
            let params = ClassifierParams {
                culling: self.culling,
                ..Default::default()
            };
            let model = &self.model;
            let c = py.detach(|| {
                guarded(
                    "classifier",
                    || with_model!(model, l => l.classifier(params).map_err(err)),
                )
            })?;
            self.classifier = Some(c);
        }
        Ok(self.classifier.as_ref().expect("just built"))
    }
}

#[pymethods]
impl SelfSupervisedCore {
    /// A new, untrained learner; `x` and `y` give the views' widths and,
    /// with `scaling="fitted"`, the min–max ranges (Alg. 1, step 1).
    #[new]
    #[pyo3(signature = (x, y, *, learner, rows, cols, lattice, switch, planned, beta, fixed_output_metric,
                        output_every, scaling, edge_votes, seed, culling, input_names, output_names))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        learner: &str,
        rows: usize,
        cols: usize,
        lattice: &str,
        switch: f64,
        planned: u64,
        beta: Option<f64>,
        fixed_output_metric: bool,
        output_every: u64,
        scaling: &str,
        edge_votes: &str,
        seed: u64,
        culling: bool,
        input_names: Vec<String>,
        output_names: Vec<String>,
    ) -> PyResult<Self> {
        let (mx, my) = (Matrix::extract(x, "X")?, Matrix::extract(y, "Y")?);
        let settings = Settings {
            learner,
            rows,
            cols,
            lattice,
            switch,
            planned,
            beta,
            fixed_output_metric,
            output_every,
            scaling,
            edge_votes,
            seed,
        };
        let model = guarded("SelfSupervisedLearner", || {
            build(&settings, mx.rows(), my.rows(), (input_names, output_names))
        })?;
        Ok(SelfSupervisedCore {
            model,
            culling,
            classifier: None,
        })
    }

    /// One online step per row of `(x, y)`, in order (Algorithm 5).
    fn partial_fit(&mut self, py: Python<'_>, x: &Bound<'_, PyAny>, y: &Bound<'_, PyAny>) -> PyResult<()> {
        let (mx, my) = (Matrix::extract(x, "X")?, Matrix::extract(y, "Y")?);
        self.step_rows(py, mx.rows(), my.rows())
    }

    /// The fast path of the estimator's `partial_fit`: one online step per
    /// row, as [`partial_fit`](Self::partial_fit), when `x` and `y` are
    /// non-empty 2-D float64 or float32 arrays of the learner's widths;
    /// otherwise `False`, the learner untouched, and the caller validates
    /// them. The lock is handled as in every `partial_fit` (`step_rows`).
    fn partial_fit_fast(&mut self, py: Python<'_>, x: &Bound<'_, PyAny>, y: &Bound<'_, PyAny>) -> PyResult<bool> {
        let (nin, nout) = self.dims();
        let Some(mx) = Matrix::extract_if_fast(x, nin, "X")? else {
            return Ok(false);
        };
        let Some(my) = Matrix::extract_if_fast(y, nout, "Y")? else {
            return Ok(false);
        };
        self.step_rows(py, mx.rows(), my.rows())?;
        Ok(true)
    }

    /// `epochs` passes over `(x, y)`, each in a new order, shuffled as
    /// `afford learn` shuffles its training pairs (from `seed`).
    fn fit_epochs(
        &mut self,
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        epochs: usize,
        seed: u64,
    ) -> PyResult<()> {
        let (mx, my) = (Matrix::extract(x, "X")?, Matrix::extract(y, "Y")?);
        let (xr, yr) = (mx.rows(), my.rows());
        let (nin, nout) = self.dims();
        check_pairs(xr, yr, nin, nout)?;
        self.classifier = None;
        let model = &mut self.model;
        py.detach(|| {
            guarded("fit", || {
                let mut order: Vec<usize> = (0..xr.len()).collect();
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
                for _ in 0..epochs {
                    order.shuffle(&mut rng);
                    with_model!(&mut *model, l => train(l, xr, yr, &order))?;
                }
                Ok(())
            })
        })
    }

    /// Algorithm 4 for every row of `x`: the predicted class (−1 when the
    /// classifying prototype has no class) and its posteriors `P(V^l | w)`
    /// (NaN when unknown), an `n × k*` array.
    #[allow(clippy::type_complexity)]
    fn predict<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray2<f64>>)> {
        let mx = Matrix::extract(x, "X")?;
        let xr = mx.rows();
        let (nin, _) = self.dims();
        check_dim(xr, nin, "X")?;
        let c = self.classifier(py)?;
        let k = c.k_star();
        let (classes, proba) = py.detach(|| {
            guarded("predict", || {
                let mut classes = Vec::with_capacity(xr.len());
                let mut proba = Vec::with_capacity(xr.len() * k);
                for (i, row) in xr.iter().enumerate() {
                    let p = c.predict(row).map_err(|e| value_error(format!("row {i}: {e}")))?;
                    classes.push(p.class.map_or(-1, |c| c as i64));
                    match p.posteriors {
                        Some(q) if q.len() == k => proba.extend_from_slice(&q),
                        _ => proba.extend(std::iter::repeat_n(f64::NAN, k)),
                    }
                }
                Ok((classes, proba))
            })
        })?;
        Ok((PyArray1::from_vec(py, classes), flat_to_array2(py, proba, xr.len(), k)?))
    }

    /// The class (meta-cluster) of every output-view row of `y`.
    fn output_clusters<'py>(&mut self, py: Python<'py>, y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let my = Matrix::extract(y, "Y")?;
        let yr = my.rows();
        let (_, nout) = self.dims();
        check_dim(yr, nout, "Y")?;
        let c = self.classifier(py)?;
        let out = yr
            .iter()
            .enumerate()
            .map(|(i, row)| {
                c.output_cluster(row)
                    .map(|k| k as i64)
                    .map_err(|e| value_error(format!("row {i}: {e}")))
            })
            .collect::<PyResult<Vec<i64>>>()?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// Class discovery and prediction (Sec. 7.2.2) on `(x, y, labels)`,
    /// with the meta-clusters labelled from `(label_y, label_labels)`:
    /// `(k*, discovery, prediction)`.
    #[allow(clippy::too_many_arguments)]
    fn score(
        &mut self,
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        labels: &Bound<'_, PyAny>,
        label_y: &Bound<'_, PyAny>,
        label_labels: &Bound<'_, PyAny>,
        classes: usize,
    ) -> PyResult<(usize, f64, f64)> {
        let (mx, my, mly) = (
            Matrix::extract(x, "X")?,
            Matrix::extract(y, "Y")?,
            Matrix::extract(label_y, "Y of the labelled samples")?,
        );
        let (xr, yr, lyr) = (mx.rows(), my.rows(), mly.rows());
        let (nin, nout) = self.dims();
        check_pairs(xr, yr, nin, nout)?;
        check_dim(lyr, nout, "Y of the labelled samples")?;
        let truth = class_indices(labels, classes, "labels")?;
        let label_truth = class_indices(label_labels, classes, "labels of the labelled samples")?;
        if truth.len() != xr.len() || label_truth.len() != lyr.len() {
            return Err(value_error("labels must have one entry per row of X and Y"));
        }
        let c = self.classifier(py)?;
        let s = py.detach(|| {
            guarded("score", || {
                let xs: Vec<&[f64]> = xr.iter().collect();
                let ys: Vec<&[f64]> = yr.iter().collect();
                let lys: Vec<&[f64]> = lyr.iter().collect();
                score(c, &lys, &label_truth, &xs, &ys, &truth).map_err(err)
            })
        })?;
        Ok((s.k_star, s.discovery, s.prediction))
    }

    /// The number of discovered classes `k*`.
    #[getter]
    fn n_classes(&mut self, py: Python<'_>) -> PyResult<usize> {
        Ok(self.classifier(py)?.k_star())
    }

    /// The input view's metric weights `λ`.
    #[getter]
    fn input_relevances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = with_model!(&self.model, l => l.input().codebook().relevances().to_vec());
        PyArray1::from_vec(py, v)
    }

    /// The output view's metric weights `λ`.
    #[getter]
    fn output_relevances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = with_model!(&self.model, l => l.output().codebook().relevances().to_vec());
        PyArray1::from_vec(py, v)
    }

    /// The input view's prototypes (`M × n`, in the view's scaled space).
    #[getter]
    fn input_prototypes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (v, m, n) = with_model!(&self.model, l => {
            let cb = l.input().codebook();
            (cb.prototypes().to_vec(), cb.len(), cb.dim())
        });
        flat_to_array2(py, v, m, n)
    }

    /// The output view's prototypes (`M × n`, in the view's scaled space).
    #[getter]
    fn output_prototypes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (v, m, n) = with_model!(&self.model, l => {
            let cb = l.output().codebook();
            (cb.prototypes().to_vec(), cb.len(), cb.dim())
        });
        flat_to_array2(py, v, m, n)
    }

    /// The learner in the thesis's notation, e.g. `(SOM → LVQ1) ⇔ SOM`.
    #[getter]
    fn notation(&self) -> String {
        with_model!(&self.model, l => l.notation())
    }

    /// Samples seen so far.
    #[getter]
    fn step(&self) -> u64 {
        with_model!(&self.model, l => l.step())
    }

    /// Features of the input and output views.
    #[getter]
    fn dims_(&self) -> (usize, usize) {
        self.dims()
    }

    /// The views' feature names, as saved with the model.
    #[getter]
    fn names(&self) -> (Vec<String>, Vec<String>) {
        with_model!(&self.model, l => (l.params().input.names.clone(), l.params().output.names.clone()))
    }

    /// Whether classification culls prototypes (PC, Sec. 4.2.2.4).
    #[getter]
    fn get_culling(&self) -> bool {
        self.culling
    }

    /// Turns prototype culling on or off for classification.
    #[setter]
    fn set_culling(&mut self, on: bool) {
        if on != self.culling {
            self.culling = on;
            self.classifier = None;
        }
    }

    /// Whether `x` is read in place (true: C-contiguous `float64`) or
    /// copied once into a row-major `float64` buffer (false).
    #[staticmethod]
    fn reads_in_place(x: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(Matrix::extract(x, "X")?.is_borrowed())
    }

    /// The learner in the JSON model format `afford learn --save` writes.
    fn to_json(&self) -> PyResult<String> {
        let mut out = Vec::new();
        with_model!(&self.model, l => l.save_to_writer(&mut out)).map_err(err)?;
        String::from_utf8(out).map_err(value_error)
    }

    /// A learner read from the JSON model format (a file `afford learn`
    /// saved, or [`Self::to_json`]).
    #[staticmethod]
    #[pyo3(signature = (text, culling=false))]
    fn from_json(text: &str, culling: bool) -> PyResult<Self> {
        #[derive(serde::Deserialize)]
        struct Head {
            relevance: String,
        }
        let head: Head = serde_json::from_str(text).map_err(|e| value_error(format!("not a saved learner ({e})")))?;
        let model = if head.relevance == std::any::type_name::<AnyRule>() {
            Model::Any(SelfSupervisedLearner::load_from_reader(text.as_bytes()).map_err(err)?)
        } else {
            Model::Plain(SelfSupervisedLearner::load_from_reader(text.as_bytes()).map_err(err)?)
        };
        Ok(SelfSupervisedCore {
            model,
            culling,
            classifier: None,
        })
    }

    /// A copy of this learner.
    fn copy(&self) -> Self {
        SelfSupervisedCore {
            model: self.model.clone(),
            culling: self.culling,
            classifier: self.classifier.clone(),
        }
    }
}
