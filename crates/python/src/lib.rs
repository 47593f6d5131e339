//! # afford-python
//!
//! The native core of the Python package `afford`: thin PyO3 wrappers
//! around `afford-learner` and `afford-relevance`. The scikit-learn
//! estimators themselves (parameter handling, label encoding, input
//! validation) are the Python classes of `python/afford/`; this module
//! only moves arrays across and calls the Rust learners.
//!
//! - [`SelfSupervisedCore`]: the self-supervised multi-view learner of
//!   `afford learn`, trained as the command line trains it.
//! - [`SupervisedCore`]: the supervised LVQ family (LVQ1, GLVQ, RLVQ1,
//!   GRLVQ, FC1GLVQ, FC2GLVQ, …) and SRNG, as `afford cv` builds them.
//!
//! Arrays cross without a copy when they are C-contiguous `float64`; any
//! other layout or `float32` is converted once into a row-major buffer.
//! Training releases the interpreter lock. Every Rust error becomes a
//! Python `ValueError` carrying its message, and a panic is caught and
//! reported the same way instead of unwinding into the interpreter.

#![warn(missing_docs)]

mod rows;
mod self_supervised;
mod supervised;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub use self_supervised::SelfSupervisedCore;
pub use supervised::SupervisedCore;

/// A Python `ValueError` with `message`.
pub(crate) fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// Runs `f`, turning a panic into a `ValueError` that names `what`: a bug
/// in the learner must not take the interpreter down with it.
pub(crate) fn guarded<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown cause".into());
            Err(value_error(format!("{what}: internal error ({msg})")))
        }
    }
}

/// Inputs, outputs and labels of a dual-view data set.
type DualView<'py> = (
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray1<i64>>,
);

/// The three-class dual-view data of Sec. 7.2.1.1 (99 pairs of 13 + 13
/// features) generated from `seed`, as `afford learn` generates it without
/// `--data`: `(inputs, outputs, labels)`.
#[pyfunction]
fn three_class_dual_view<'py>(py: Python<'py>, seed: u64) -> PyResult<DualView<'py>> {
    let d = afford_learner::synthetic::three_class_dual_view(seed);
    let x = rows::to_array2(py, &d.inputs)?;
    let y = rows::to_array2(py, &d.outputs)?;
    let labels: Vec<i64> = d.labels.iter().map(|&l| l as i64).collect();
    Ok((x, y, numpy::PyArray1::from_vec(py, labels)))
}

/// The native module `afford._afford`.
#[pymodule]
fn _afford(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SelfSupervisedCore>()?;
    m.add_class::<SupervisedCore>()?;
    m.add_function(wrap_pyfunction!(three_class_dual_view, m)?)?;
    m.add("FORMAT", afford_learner::persist::FORMAT)?;
    m.add("FORMAT_VERSION", afford_learner::persist::FORMAT_VERSION)?;
    Ok(())
}
