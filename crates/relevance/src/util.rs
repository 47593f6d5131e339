//! Small shared helpers.

/// Index of the smallest entry among those `keep` accepts (the first one
/// on ties, so results never depend on anything but the order of `d`).
/// NaN entries are never chosen.
pub(crate) fn argmin_by(d: &[f64], keep: impl Fn(usize) -> bool) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &v) in d.iter().enumerate() {
        if !v.is_nan() && keep(i) && best.is_none_or(|(_, b)| v < b) {
            best = Some((i, v));
        }
    }
    best.map(|(i, _)| i)
}

/// Row `i` of a row-major matrix with `dim` columns, if it exists.
pub(crate) fn row<T>(matrix: &[T], i: usize, dim: usize) -> Option<&[T]> {
    let start = i.checked_mul(dim)?;
    matrix.get(start..start.checked_add(dim)?)
}
