//! The supervised learners, built as `afford cv` builds them
//! (`afford_experiments::protocol::LearnerKind::build`): LVQ1 and GLVQ with
//! or without a relevance rule, and SRNG.

use afford_learner::codebook::{weighted_sq_distance, Codebook};
use afford_learner::lattice::{Lattice, LatticeShape};
use afford_learner::lvq::{class_mean_prototypes, GlvqGradient, GlvqSigmoid, LvqParams, LvqRule, SupervisedLvq};
use afford_learner::schedule::Schedule;
use afford_relevance::any::AnyRule;
use afford_relevance::fc1::Fc1;
use afford_relevance::fc2::Fc2;
use afford_relevance::fisher::normalise;
use afford_relevance::grlvq::Grlvq;
use afford_relevance::rlvq::Rlvq;
use afford_relevance::srng::{Srng, SrngParams};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::rows::{class_indices, flat_to_array2, Matrix, Rows};
use crate::{guarded, value_error};

/// The learners this core builds, by their thesis names.
const KINDS: [&str; 9] = [
    "LVQ1", "GLVQ", "RLVQ1", "GRLVQ", "FC1LVQ1", "FC2LVQ1", "FC1GLVQ", "FC2GLVQ", "SRNG",
];

/// A supervised learner and its state. One per estimator, so the variants'
/// size difference costs nothing worth a box.
#[derive(Clone, Serialize, Deserialize)]
#[allow(clippy::large_enum_variant)]
enum Model {
    /// LVQ1 or GLVQ, with the relevance rule of its name.
    Lvq(SupervisedLvq<AnyRule>),
    /// Supervised relevance neural gas.
    Srng(Srng),
}

/// What a saved supervised learner holds.
#[derive(Serialize, Deserialize)]
struct Saved {
    format: String,
    kind: String,
    classes: usize,
    model: Model,
}

/// Prototypes (`M × n`) and their class indices.
type Prototypes<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<i64>>);

/// The `format` field of a saved supervised learner.
const FORMAT: &str = "afford-supervised";

/// The native half of afford's supervised scikit-learn classifiers: a
/// learner over `classes` classes whose prototypes carry fixed labels.
#[pyclass(module = "afford._afford")]
pub struct SupervisedCore {
    kind: String,
    classes: usize,
    model: Model,
}

impl Model {
    fn dim(&self) -> usize {
        match self {
            Model::Lvq(l) => l.codebook().dim(),
            Model::Srng(s) => s.dim(),
        }
    }

    fn labels(&self) -> &[usize] {
        match self {
            Model::Lvq(l) => l.labels(),
            Model::Srng(s) => s.labels(),
        }
    }

    fn partial_fit(&mut self, x: &[f64], y: usize) -> Result<(), String> {
        match self {
            Model::Lvq(l) => l.partial_fit(x, y).map_err(|e| e.to_string()),
            Model::Srng(s) => s.partial_fit(x, y).map_err(|e| e.to_string()),
        }
    }

    fn predict(&self, x: &[f64]) -> Result<usize, String> {
        match self {
            Model::Lvq(l) => l.predict(x).map_err(|e| e.to_string()),
            Model::Srng(s) => s.predict(x).map_err(|e| e.to_string()),
        }
    }

    /// The squared distances (in the learner's metric) from `x` to every prototype.
    fn distances(&self, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        match self {
            Model::Lvq(l) => {
                let cb = l.codebook();
                out.resize(cb.len(), 0.0);
                cb.distances_into(x, out);
            }
            Model::Srng(s) => {
                let lambda = s.relevances();
                out.extend(
                    s.prototypes()
                        .chunks_exact(s.dim())
                        .map(|w| weighted_sq_distance(x, w, lambda)),
                );
            }
        }
    }
}

fn check_dim(x: Rows<'_>, dim: usize) -> PyResult<()> {
    if x.cols() != dim {
        return Err(value_error(format!(
            "X has {} features per sample, but the classifier was fitted with {dim}",
            x.cols()
        )));
    }
    Ok(())
}

fn check_sample(x: &[f64], i: usize) -> PyResult<()> {
    afford_learner::codebook::check_sample(x, x.len(), "sample").map_err(|e| value_error(format!("row {i}: {e}")))
}

#[pymethods]
impl SupervisedCore {
    /// A learner `kind` (a thesis name: LVQ1, GLVQ, RLVQ1, GRLVQ, FC1LVQ1,
    /// FC2LVQ1, FC1GLVQ, FC2GLVQ, SRNG) with the initial `prototypes`
    /// (`M × n`) and their class indices `labels`, the learning rates
    /// `alpha` (prototypes) and `beta` (relevances of RLVQ1, GRLVQ, SRNG),
    /// `steps` planned samples (SRNG anneals over them), and the GLVQ
    /// `gradient` and `sigmoid` readings.
    #[new]
    #[pyo3(signature = (kind, prototypes, labels, classes, *, alpha, beta, steps, gradient, sigmoid))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        kind: &str,
        prototypes: &Bound<'_, PyAny>,
        labels: &Bound<'_, PyAny>,
        classes: usize,
        alpha: f64,
        beta: f64,
        steps: u64,
        gradient: &str,
        sigmoid: &str,
    ) -> PyResult<Self> {
        let kind = kind.trim().to_ascii_uppercase();
        if !KINDS.contains(&kind.as_str()) {
            return Err(value_error(format!(
                "unknown learner `{kind}`; known: {}",
                KINDS.join(", ")
            )));
        }
        if classes < 1 {
            return Err(value_error("at least one class is needed"));
        }
        let mp = Matrix::extract(prototypes, "prototypes")?;
        let p = mp.rows();
        let labels = class_indices(labels, classes, "prototype labels")?;
        if labels.len() != p.len() || p.len() == 0 || p.cols() == 0 {
            return Err(value_error(format!(
                "{} prototypes of {} features with {} labels: need at least one prototype, one label each",
                p.len(),
                p.cols(),
                labels.len()
            )));
        }
        let gradient = GlvqGradient::parse(gradient).map_err(value_error)?;
        let sigmoid = GlvqSigmoid::parse(sigmoid).map_err(value_error)?;
        let model = guarded("classifier", || {
            let weights: Vec<f64> = p.iter().flatten().copied().collect();
            if kind == "SRNG" {
                let per_class = labels.len().div_ceil(classes);
                let params = SrngParams {
                    alpha_plus: alpha,
                    alpha_minus: alpha / 2.0,
                    beta,
                    ..SrngParams::annealed(per_class, steps)
                };
                return Srng::new(weights, p.cols(), labels.clone(), params)
                    .map(Model::Srng)
                    .map_err(|e| value_error(format!("SRNG: {e}")));
            }
            let lattice = Lattice::new(1, p.len(), LatticeShape::Rectangular).map_err(value_error)?;
            let codebook = Codebook::from_prototypes(lattice, p.cols(), weights).map_err(value_error)?;
            let lvq1 = LvqParams {
                rule: LvqRule::Lvq1,
                alpha: Schedule::Constant(alpha),
            };
            let glvq = LvqParams {
                rule: LvqRule::Glvq {
                    steepness: 1.0,
                    gradient,
                    sigmoid,
                },
                alpha: Schedule::Constant(alpha),
            };
            let (params, rule) = match kind.as_str() {
                "LVQ1" => (lvq1, AnyRule::None),
                "GLVQ" => (glvq, AnyRule::None),
                "RLVQ1" => (lvq1, AnyRule::Rlvq(Rlvq { beta })),
                "GRLVQ" => (glvq, AnyRule::Grlvq(Grlvq { beta })),
                "FC1LVQ1" => (lvq1, AnyRule::Fc1(Fc1::new(labels.clone()))),
                "FC2LVQ1" => (lvq1, AnyRule::Fc2(Fc2::supervised(labels.clone()))),
                "FC1GLVQ" => (glvq, AnyRule::Fc1(Fc1::new(labels.clone()))),
                _ => (glvq, AnyRule::Fc2(Fc2::supervised(labels.clone()))),
            };
            SupervisedLvq::with_relevance(codebook, labels.clone(), params, rule)
                .map(Model::Lvq)
                .map_err(value_error)
        })?;
        Ok(SupervisedCore { kind, classes, model })
    }

    /// Initial prototypes for `(x, y)`: `per_class` per class, at
    /// class-cluster means (`init="class_means"`, k-means within each
    /// class, Sec. 7.1.2) or drawn uniformly within the training data's
    /// range (`init="random"`). Returns `(prototypes, labels)`, grouped by class.
    #[staticmethod]
    fn initial_prototypes<'py>(
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
        classes: usize,
        per_class: usize,
        init: &str,
        seed: u64,
    ) -> PyResult<Prototypes<'py>> {
        let mx = Matrix::extract(x, "X")?;
        let xr = mx.rows();
        let labels = class_indices(y, classes, "y")?;
        if labels.len() != xr.len() || xr.len() == 0 {
            return Err(value_error(format!(
                "X has {} rows and y {} labels: need the same, non-zero number",
                xr.len(),
                labels.len()
            )));
        }
        if per_class == 0 {
            return Err(value_error("prototypes_per_class must be at least 1"));
        }
        for (i, row) in xr.iter().enumerate() {
            check_sample(row, i)?;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let dim = xr.cols();
        let (weights, protolabels) = guarded("initial prototypes", || match init {
            "class_means" => {
                let samples: Vec<&[f64]> = xr.iter().collect();
                let (cb, l) = class_mean_prototypes(&samples, &labels, &vec![per_class; classes], &mut rng)
                    .map_err(|e| value_error(format!("init=\"class_means\": {e}")))?;
                Ok((cb.prototypes().to_vec(), l))
            }
            "random" => {
                let (mut lo, mut hi) = (vec![f64::INFINITY; dim], vec![f64::NEG_INFINITY; dim]);
                for row in xr.iter() {
                    for (l, &v) in row.iter().enumerate() {
                        if !v.is_nan() {
                            lo[l] = lo[l].min(v);
                            hi[l] = hi[l].max(v);
                        }
                    }
                }
                for l in 0..dim {
                    if lo[l] > hi[l] {
                        // A feature missing in every sample: the unit range.
                        (lo[l], hi[l]) = (0.0, 1.0);
                    }
                }
                let mut w = Vec::with_capacity(classes * per_class * dim);
                let mut l = Vec::with_capacity(classes * per_class);
                for c in 0..classes {
                    for _ in 0..per_class {
                        w.extend((0..dim).map(|f| lo[f] + (hi[f] - lo[f]) * rng.random::<f64>()));
                        l.push(c);
                    }
                }
                Ok((w, l))
            }
            other => Err(value_error(format!(
                "init={other:?}: expected \"class_means\" or \"random\""
            ))),
        })?;
        let m = protolabels.len();
        Ok((
            flat_to_array2(py, weights, m, dim)?,
            PyArray1::from_vec(py, protolabels.into_iter().map(|c| c as i64).collect()),
        ))
    }

    /// One online update per row of `(x, y)`, in order; `y` holds class indices.
    fn partial_fit(&mut self, py: Python<'_>, x: &Bound<'_, PyAny>, y: &Bound<'_, PyAny>) -> PyResult<()> {
        let mx = Matrix::extract(x, "X")?;
        let xr = mx.rows();
        let labels = class_indices(y, self.classes, "y")?;
        self.train(py, xr, &labels, 1, None)
    }

    /// One online update with the single sample `x` of class index `y`: the
    /// fast path of the estimators' one-sample `partial_fit`. Returns
    /// `False`, the learner untouched, when `x` is not a one-row float64 or
    /// float32 array of the fitted width (the caller then validates it);
    /// raises `ValueError` for a bad class index or sample. The interpreter
    /// lock is kept, as for every single update (`train`).
    fn partial_fit_one(&mut self, py: Python<'_>, x: &Bound<'_, PyAny>, y: usize) -> PyResult<bool> {
        let Some(mx) = Matrix::extract_if_fast(x, self.model.dim(), "X")? else {
            return Ok(false);
        };
        let xr = mx.rows();
        if xr.len() != 1 {
            return Ok(false);
        }
        if y >= self.classes {
            return Err(value_error(format!(
                "y = {y}: not a class index in 0..{}",
                self.classes
            )));
        }
        self.train(py, xr, &[y], 1, None)?;
        Ok(true)
    }

    /// `epochs` passes over `(x, y)`, the rows shuffled anew before every
    /// pass from `seed` (as `afford cv` orders its training samples).
    fn fit_epochs(
        &mut self,
        py: Python<'_>,
        x: &Bound<'_, PyAny>,
        y: &Bound<'_, PyAny>,
        epochs: usize,
        seed: u64,
    ) -> PyResult<()> {
        let mx = Matrix::extract(x, "X")?;
        let xr = mx.rows();
        let labels = class_indices(y, self.classes, "y")?;
        self.train(py, xr, &labels, epochs, Some(seed))
    }

    /// The predicted class index of every row of `x`.
    fn predict<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let mx = Matrix::extract(x, "X")?;
        let xr = mx.rows();
        check_dim(xr, self.model.dim())?;
        let model = &self.model;
        let out = py.detach(|| {
            guarded("predict", || {
                xr.iter()
                    .enumerate()
                    .map(|(i, row)| {
                        check_sample(row, i)?;
                        model
                            .predict(row)
                            .map(|c| c as i64)
                            .map_err(|e| value_error(format!("row {i}: {e}")))
                    })
                    .collect::<PyResult<Vec<i64>>>()
            })
        })?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// For every row of `x` and every class, minus the squared distance (in
    /// the learner's metric) to the class's nearest prototype (−inf for a
    /// class without prototypes): `n × classes`, largest for the predicted class.
    fn decision<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mx = Matrix::extract(x, "X")?;
        let xr = mx.rows();
        check_dim(xr, self.model.dim())?;
        let (model, k) = (&self.model, self.classes);
        let out = py.detach(|| {
            guarded("decision_function", || {
                let labels = model.labels();
                let mut out = Vec::with_capacity(xr.len() * k);
                let mut d = Vec::new();
                let mut best = vec![f64::NEG_INFINITY; k];
                for (i, row) in xr.iter().enumerate() {
                    check_sample(row, i)?;
                    model.distances(row, &mut d);
                    best.fill(f64::NEG_INFINITY);
                    for (j, &dj) in d.iter().enumerate() {
                        let c = labels[j];
                        if !dj.is_nan() && -dj > best[c] {
                            best[c] = -dj;
                        }
                    }
                    out.extend_from_slice(&best);
                }
                Ok(out)
            })
        })?;
        flat_to_array2(py, out, xr.len(), k)
    }

    /// The prototypes, `M × n`.
    #[getter]
    fn prototypes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (w, n) = match &self.model {
            Model::Lvq(l) => (l.codebook().prototypes().to_vec(), l.codebook().dim()),
            Model::Srng(s) => (s.prototypes().to_vec(), s.dim()),
        };
        let m = w.len() / n;
        flat_to_array2(py, w, m, n)
    }

    /// The prototypes' class indices.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, self.model.labels().iter().map(|&c| c as i64).collect())
    }

    /// The metric's relevance weights, normalised to sum 1 (uniform for
    /// LVQ1 and GLVQ, whose metric is Euclidean).
    #[getter]
    fn relevances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = match &self.model {
            Model::Lvq(l) => normalise(l.codebook().relevances()),
            Model::Srng(s) => s.relevances().to_vec(),
        };
        PyArray1::from_vec(py, v)
    }

    /// Samples trained on so far.
    #[getter]
    fn step(&self) -> u64 {
        match &self.model {
            Model::Lvq(l) => l.step(),
            Model::Srng(s) => s.step(),
        }
    }

    /// Features per sample.
    #[getter]
    fn dim(&self) -> usize {
        self.model.dim()
    }

    /// The learner's name, e.g. `FC2GLVQ`.
    #[getter]
    fn kind(&self) -> String {
        self.kind.clone()
    }

    /// The learner and its state as JSON (floats round-trip exactly).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string(&Saved {
            format: FORMAT.into(),
            kind: self.kind.clone(),
            classes: self.classes,
            model: self.model.clone(),
        })
        .map_err(value_error)
    }

    /// A learner read from [`Self::to_json`]'s text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let s: Saved = serde_json::from_str(text).map_err(|e| value_error(format!("not a saved classifier ({e})")))?;
        if s.format != FORMAT {
            return Err(value_error(format!("format is `{}`, expected `{FORMAT}`", s.format)));
        }
        if s.model.labels().iter().any(|&c| c >= s.classes) {
            return Err(value_error("a prototype label is not one of the saved classes"));
        }
        Ok(SupervisedCore {
            kind: s.kind,
            classes: s.classes,
            model: s.model,
        })
    }
}

impl SupervisedCore {
    /// `epochs` passes over `(x, labels)`: in the given order without a
    /// seed, shuffled before every pass with one. Every row is checked
    /// before the first update, so a bad row leaves the learner untouched.
    /// A single update keeps the interpreter lock (it is shorter than
    /// releasing and retaking it); more release it.
    fn train(
        &mut self,
        py: Python<'_>,
        x: Rows<'_>,
        labels: &[usize],
        epochs: usize,
        seed: Option<u64>,
    ) -> PyResult<()> {
        check_dim(x, self.model.dim())?;
        if labels.len() != x.len() {
            return Err(value_error(format!(
                "X has {} rows but y has {} labels",
                x.len(),
                labels.len()
            )));
        }
        for (i, row) in x.iter().enumerate() {
            check_sample(row, i)?;
        }
        let model = &mut self.model;
        let mut run = move || {
            guarded("fit", || {
                let mut order: Vec<usize> = (0..x.len()).collect();
                let mut rng = seed.map(ChaCha8Rng::seed_from_u64);
                for _ in 0..epochs {
                    if let Some(rng) = rng.as_mut() {
                        order.shuffle(rng);
                    }
                    for &i in &order {
                        model
                            .partial_fit(x.row(i), labels[i])
                            .map_err(|e| value_error(format!("row {i}: {e}")))?;
                    }
                }
                Ok(())
            })
        };
        if x.len() * epochs == 1 {
            run()
        } else {
            py.detach(run)
        }
    }
}
