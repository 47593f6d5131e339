//! Arrays in and out: 2-D float arrays read as row-major samples without a
//! copy when their layout allows, and results handed back as NumPy arrays.

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::value_error;

/// A 2-D array of samples: borrowed from NumPy when it is C-contiguous
/// `float64`, otherwise converted once into a row-major `f64` buffer.
pub(crate) enum Matrix<'py> {
    /// The caller's own memory, read in place.
    Borrowed(PyReadonlyArray2<'py, f64>),
    /// A row-major copy (`float32`, Fortran order or strided input).
    Owned {
        /// Row-major values.
        data: Vec<f64>,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
}

/// Row-major samples: `rows × cols` values.
#[derive(Clone, Copy)]
pub(crate) struct Rows<'a> {
    data: &'a [f64],
    rows: usize,
    cols: usize,
}

impl<'a> Rows<'a> {
    /// Number of samples.
    pub(crate) fn len(&self) -> usize {
        self.rows
    }

    /// Features per sample.
    pub(crate) fn cols(&self) -> usize {
        self.cols
    }

    /// Sample `i`.
    pub(crate) fn row(&self, i: usize) -> &'a [f64] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// Every sample, in order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &'a [f64]> + 'a {
        let cols = self.cols.max(1);
        let data = if self.cols == 0 { &[][..] } else { self.data };
        data.chunks_exact(cols)
    }

    /// Every sample as its own vector (for the few calls that take `Vec` rows).
    pub(crate) fn to_vecs(self) -> Vec<Vec<f64>> {
        self.iter().map(<[f64]>::to_vec).collect()
    }
}

impl<'py> Matrix<'py> {
    /// Reads `obj`, a 2-D NumPy array of `float64` or `float32`; `what`
    /// names it in errors.
    pub(crate) fn extract(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Self> {
        if let Ok(a) = obj.cast::<PyArray2<f64>>() {
            let ro = a.try_readonly().map_err(|e| value_error(format!("{what}: {e}")))?;
            // `as_slice` also accepts Fortran order, whose memory is column-major.
            if a.is_c_contiguous() && ro.as_slice().is_ok() {
                return Ok(Matrix::Borrowed(ro));
            }
            let (rows, cols) = (ro.shape()[0], ro.shape()[1]);
            let data: Vec<f64> = ro.as_array().iter().copied().collect();
            return Ok(Matrix::Owned { data, rows, cols });
        }
        if let Ok(a) = obj.cast::<PyArray2<f32>>() {
            let ro = a.try_readonly().map_err(|e| value_error(format!("{what}: {e}")))?;
            let (rows, cols) = (ro.shape()[0], ro.shape()[1]);
            let data: Vec<f64> = ro.as_array().iter().map(|&v| f64::from(v)).collect();
            return Ok(Matrix::Owned { data, rows, cols });
        }
        Err(value_error(format!(
            "{what}: expected a 2-D NumPy array of float64 or float32, got {}",
            describe(obj)
        )))
    }

    /// `obj` read as [`Matrix::extract`] reads it when it is a non-empty 2-D
    /// NumPy array of `float64` or `float32` with `cols` columns; `None` for
    /// anything else, which the caller's validating path then converts or
    /// rejects with scikit-learn's messages. This is the estimators' fast
    /// path: it replaces the Python-side type, dtype and shape checks by
    /// two type casts here.
    pub(crate) fn extract_if_fast(obj: &Bound<'py, PyAny>, cols: usize, what: &str) -> PyResult<Option<Self>> {
        let fits = |shape: &[usize]| shape[1] == cols && shape[0] > 0;
        let fast = match obj.cast::<PyArray2<f64>>() {
            Ok(a) => fits(a.shape()),
            Err(_) => obj.cast::<PyArray2<f32>>().is_ok_and(|a| fits(a.shape())),
        };
        if fast {
            Self::extract(obj, what).map(Some)
        } else {
            Ok(None)
        }
    }

    /// The samples.
    pub(crate) fn rows(&self) -> Rows<'_> {
        match self {
            Matrix::Borrowed(a) => Rows {
                data: a.as_slice().expect("checked contiguous when borrowed"),
                rows: a.shape()[0],
                cols: a.shape()[1],
            },
            Matrix::Owned { data, rows, cols } => Rows {
                data,
                rows: *rows,
                cols: *cols,
            },
        }
    }

    /// Whether the caller's memory is read in place (no copy was made).
    pub(crate) fn is_borrowed(&self) -> bool {
        matches!(self, Matrix::Borrowed(_))
    }
}

/// Reads a 1-D `int64` array of class indices in `0..classes`.
pub(crate) fn class_indices(obj: &Bound<'_, PyAny>, classes: usize, what: &str) -> PyResult<Vec<usize>> {
    let a = obj.cast::<PyArray1<i64>>().map_err(|_| {
        value_error(format!(
            "{what}: expected a 1-D NumPy array of int64 class indices, got {}",
            describe(obj)
        ))
    })?;
    let ro: PyReadonlyArray1<'_, i64> = a.try_readonly().map_err(|e| value_error(format!("{what}: {e}")))?;
    ro.as_array()
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            usize::try_from(c)
                .ok()
                .filter(|&c| c < classes)
                .ok_or_else(|| value_error(format!("{what}[{i}] = {c}: not a class index in 0..{classes}")))
        })
        .collect()
}

/// A short description of a Python object for error messages.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    match (obj.getattr("dtype"), obj.getattr("ndim")) {
        (Ok(dtype), Ok(ndim)) => format!("{ty} of dtype {dtype} with {ndim} dimension(s)"),
        _ => ty,
    }
}

/// `rows` (all of one length `cols`) as a new `rows × cols` array.
pub(crate) fn to_array2<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let cols = rows.first().map_or(0, Vec::len);
    flat_to_array2(py, rows.iter().flatten().copied().collect(), rows.len(), cols)
}

/// Row-major `data` as a new `rows × cols` array.
pub(crate) fn flat_to_array2(
    py: Python<'_>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let a = Array2::from_shape_vec((rows, cols), data).map_err(value_error)?;
    Ok(PyArray2::from_owned_array(py, a))
}
