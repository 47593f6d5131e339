//! The Fisher criterion score estimated over weighted class prototypes
//! (FC1, Sec. 5.2.1, Eqs. 5.9–5.12 with the square of Eq. 5.11 restored,
//! notes.md).

/// Prototypes grouped into classes for a Fisher score: prototype `i` has
/// class `classes[i]` (or `None`: not taken into account) and weight
/// `p[i] ≥ 0`. Within each class the weights are normalised to sum 1
/// (the `p^i` of Eq. 5.7); a class whose weights sum to zero gets uniform
/// weights. The class priors `N^c/N` are `priors[c]` (normalised to sum 1).
#[derive(Debug, Clone, Copy)]
pub struct WeightedPrototypes<'a> {
    /// Row-major `M × dim` prototype matrix.
    pub prototypes: &'a [f64],
    /// Number of features.
    pub dim: usize,
    /// Class of each prototype (`None` skips it, e.g. a culled prototype).
    pub classes: &'a [Option<usize>],
    /// Weight of each prototype within its class.
    pub weights: &'a [f64],
    /// Class priors `N^c/N`, indexed by class; classes beyond its length
    /// or with no prototype are ignored.
    pub priors: &'a [f64],
}

/// Eqs. 5.9–5.12: `F̂(l) = Ŝ_B(l) / Ŝ_W(l)` for every dimension `l`, with
///
/// - `ŵ^c_l = Σ_{i∈c} p^i w^i_l` (Eq. 5.12) and `ŵ_l = Σ_c (N^c/N) ŵ^c_l`,
/// - `Ŝ_B(l) = Σ_c (N^c/N)(ŵ^c_l − ŵ_l)²` (Eq. 5.10),
/// - `Ŝ_W(l) = Σ_c (N^c/N) Σ_{i∈c} p^i (w^i_l − ŵ^c_l)²` (Eq. 5.11).
///
/// Degenerate dimensions follow notes.md: `0/0` scores 0; a positive
/// between-class variance over a zero within-class variance gets the
/// largest finite score of the other dimensions (1 if there is none).
///
/// ```
/// use afford_relevance::fisher::{fisher_scores, WeightedPrototypes};
/// // two classes of one prototype each, at 0 and 1 in x, equal in y
/// let w = [0.0, 5.0, 1.0, 5.0, 0.2, 5.0];
/// let wp = WeightedPrototypes { prototypes: &w, dim: 2, classes: &[Some(0), Some(1), Some(0)],
///                               weights: &[1.0, 1.0, 1.0], priors: &[0.5, 0.5] };
/// let f = fisher_scores(&wp);
/// assert!(f[0] > 0.0);
/// assert_eq!(f[1], 0.0);
/// ```
pub fn fisher_scores(wp: &WeightedPrototypes<'_>) -> Vec<f64> {
    let mut out = Vec::new();
    fisher_scores_into(wp, &mut FisherScratch::default(), &mut out);
    out
}

/// Reusable buffers for [`fisher_scores_into`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FisherScratch {
    wsum: Vec<f64>,
    count: Vec<usize>,
    prior: Vec<f64>,
    q: Vec<f64>,
    p: Vec<f64>,
    reference: Vec<f64>,
    class_mean: Vec<f64>,
    sb: Vec<f64>,
    sw: Vec<f64>,
}

/// [`fisher_scores`] into `out` (resized to `dim`), allocation-free once
/// `scratch` has grown: the form used at every update by FC1.
pub fn fisher_scores_into(wp: &WeightedPrototypes<'_>, scratch: &mut FisherScratch, out: &mut Vec<f64>) {
    let dim = wp.dim;
    out.clear();
    if dim == 0 {
        return;
    }
    // Mismatched lengths are not a panic: only the prototypes described by
    // all three slices take part.
    let m = wp.classes.len().min(wp.weights.len()).min(wp.prototypes.len() / dim);
    let nclass = wp.classes[..m]
        .iter()
        .flatten()
        .map(|c| c.saturating_add(1))
        .max()
        .unwrap_or(0)
        .min(wp.priors.len());
    let s = scratch;
    let class_of = |i: usize| wp.classes[i].filter(|&c| c < nclass);
    s.wsum.clear();
    s.wsum.resize(nclass, 0.0);
    s.count.clear();
    s.count.resize(nclass, 0);
    for i in 0..m {
        if let Some(c) = class_of(i) {
            s.wsum[c] += wp.weights[i].max(0.0);
            s.count[c] += 1;
        }
    }
    let prior_sum: f64 = (0..nclass)
        .filter(|&c| s.count[c] > 0)
        .map(|c| wp.priors[c].max(0.0))
        .sum();
    let present = s.count.iter().filter(|&&n| n > 0).count();
    s.prior.clear();
    s.prior.extend((0..nclass).map(|c| {
        if s.count[c] == 0 {
            0.0
        } else if prior_sum > 0.0 {
            wp.priors[c].max(0.0) / prior_sum
        } else {
            1.0 / present as f64
        }
    }));
    // p^i within the class (uniform when the class's weights sum to 0) and
    // q^i = (N^c/N) p^i.
    s.p.clear();
    s.q.clear();
    for i in 0..m {
        let (p, q) = match class_of(i) {
            Some(c) => {
                let p = if s.wsum[c] > 0.0 {
                    wp.weights[i].max(0.0) / s.wsum[c]
                } else {
                    1.0 / s.count[c] as f64
                };
                (p, s.prior[c] * p)
            }
            None => (0.0, 0.0),
        };
        s.p.push(p);
        s.q.push(q);
    }
    // Values are taken relative to the first included prototype: the score
    // is shift-invariant, and a constant dimension then has exactly zero
    // variances instead of rounding noise whose ratio could be anything.
    s.reference.clear();
    match (0..m).find(|&i| class_of(i).is_some()) {
        Some(i) => s.reference.extend_from_slice(&wp.prototypes[i * dim..(i + 1) * dim]),
        None => s.reference.resize(dim, 0.0),
    }
    s.class_mean.clear();
    s.class_mean.resize(nclass * dim, 0.0);
    for i in 0..m {
        if let Some(c) = class_of(i) {
            let row = &wp.prototypes[i * dim..(i + 1) * dim];
            let mean = &mut s.class_mean[c * dim..(c + 1) * dim];
            for l in 0..dim {
                mean[l] += s.p[i] * (row[l] - s.reference[l]);
            }
        }
    }
    s.sb.clear();
    s.sw.clear();
    s.sw.resize(dim, 0.0);
    for l in 0..dim {
        let overall: f64 = (0..nclass).map(|c| s.prior[c] * s.class_mean[c * dim + l]).sum();
        s.sb.push(
            (0..nclass)
                .filter(|&c| s.count[c] > 0)
                .map(|c| s.prior[c] * (s.class_mean[c * dim + l] - overall).powi(2))
                .sum(),
        );
    }
    for i in 0..m {
        if let Some(c) = class_of(i) {
            let row = &wp.prototypes[i * dim..(i + 1) * dim];
            let mean = &s.class_mean[c * dim..(c + 1) * dim];
            for l in 0..dim {
                s.sw[l] += s.q[i] * (row[l] - s.reference[l] - mean[l]).powi(2);
            }
        }
    }
    ratio_scores_into(&s.sb, &s.sw, out);
}

impl FisherScratch {
    /// `(S_B, S_W)` per dimension of the last [`fisher_scores_into`] call.
    pub(crate) fn between_within(&self) -> (&[f64], &[f64]) {
        (&self.sb, &self.sw)
    }
}

/// The per-dimension ratio `S_B(l) / S_W(l)` (Eqs. 5.9, 5.20) with the
/// degenerate-dimension rules of notes.md: `0/0` (or anything non-finite)
/// scores 0; a positive between-class variance over a zero within-class
/// variance gets the largest finite score of the other dimensions (1 if
/// there is none). The result is always finite and non-negative.
///
/// ```
/// use afford_relevance::fisher::ratio_scores;
/// assert_eq!(ratio_scores(&[4.0, 0.0, 2.0], &[2.0, 0.0, 0.0]), vec![2.0, 0.0, 2.0]);
/// ```
pub fn ratio_scores(sb: &[f64], sw: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    ratio_scores_into(sb, sw, &mut out);
    out
}

/// [`ratio_scores`] into `out`.
pub fn ratio_scores_into(sb: &[f64], sw: &[f64], out: &mut Vec<f64>) {
    let tiny = 1e-300;
    let n = sb.len().min(sw.len());
    out.clear();
    // pass 1: finite ratios, with NaN marking "positive over zero"
    for l in 0..n {
        let (b, w) = (sb[l], sw[l]);
        out.push(if !(b.is_finite() && w.is_finite()) || b <= tiny {
            0.0
        } else if w > tiny && (b / w).is_finite() {
            b / w
        } else {
            f64::NAN
        });
    }
    let largest = out.iter().cloned().filter(|v| !v.is_nan()).fold(0.0, f64::max);
    for v in out.iter_mut() {
        if v.is_nan() {
            *v = if largest > 0.0 { largest } else { 1.0 };
        }
    }
}

/// Normalises `scores` in place (as [`normalise`]).
pub fn normalise_in_place(scores: &mut [f64]) {
    let sum: f64 = scores.iter().filter(|v| v.is_finite() && **v > 0.0).sum();
    if sum > 0.0 {
        for v in scores.iter_mut() {
            *v = if v.is_finite() && *v > 0.0 { *v / sum } else { 0.0 };
        }
    } else {
        let u = 1.0 / scores.len().max(1) as f64;
        scores.iter_mut().for_each(|v| *v = u);
    }
}

/// Normalises scores into relevance weights `λ` summing to 1 (the
/// normalisation inside Eq. 5.13); all-zero scores give uniform weights.
pub fn normalise(scores: &[f64]) -> Vec<f64> {
    let sum: f64 = scores.iter().filter(|v| v.is_finite() && **v > 0.0).sum();
    if sum > 0.0 {
        scores
            .iter()
            .map(|&v| if v.is_finite() && v > 0.0 { v / sum } else { 0.0 })
            .collect()
    } else {
        vec![1.0 / scores.len().max(1) as f64; scores.len()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_one_d_classes_have_the_closed_form_score() {
        // class 0 at {0, 2}, class 1 at {4, 6}; equal weights and priors.
        // class means 1 and 5, overall 3: S_B = ½·4 + ½·4 = 4;
        // S_W = ½(½·1 + ½·1) + ½(½·1 + ½·1) = 1; F = 4.
        let w = [0.0, 2.0, 4.0, 6.0];
        let wp = WeightedPrototypes {
            prototypes: &w,
            dim: 1,
            classes: &[Some(0), Some(0), Some(1), Some(1)],
            weights: &[1.0; 4],
            priors: &[1.0, 1.0],
        };
        assert!((fisher_scores(&wp)[0] - 4.0).abs() < 1e-12);
    }

    #[test]
    fn constant_dimension_scores_zero_without_nan() {
        let w = [0.0, 3.0, 1.0, 3.0, 0.5, 3.0, 1.5, 3.0];
        let wp = WeightedPrototypes {
            prototypes: &w,
            dim: 2,
            classes: &[Some(0), Some(1), Some(0), Some(1)],
            weights: &[1.0; 4],
            priors: &[1.0, 1.0],
        };
        let f = fisher_scores(&wp);
        assert_eq!(f[1], 0.0);
        let l = normalise(&f);
        assert!(l.iter().all(|v| v.is_finite() && *v >= 0.0));
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn zero_within_class_variance_gets_the_largest_finite_score() {
        // dim 0: classes perfectly separated and tight (S_W = 0);
        // dim 1: finite score.
        let w = [0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 1.0, 4.0];
        let wp = WeightedPrototypes {
            prototypes: &w,
            dim: 2,
            classes: &[Some(0), Some(0), Some(1), Some(1)],
            weights: &[1.0; 4],
            priors: &[1.0, 1.0],
        };
        let f = fisher_scores(&wp);
        assert!(f[1].is_finite() && f[1] > 0.0);
        assert_eq!(f[0], f[1]);
    }

    #[test]
    fn weights_shift_class_means() {
        let w = [0.0, 10.0, 20.0];
        let wp = WeightedPrototypes {
            prototypes: &w,
            dim: 1,
            classes: &[Some(0), Some(0), Some(1)],
            weights: &[3.0, 1.0, 1.0],
            priors: &[1.0, 1.0],
        };
        // class 0 mean 2.5 (weights ¾, ¼), class 1 mean 20, overall 11.25:
        // S_B = ½·8.75² + ½·8.75² = 76.5625; S_W = ½(¾·6.25 + ¼·56.25) = 9.375
        assert!((fisher_scores(&wp)[0] - 76.5625 / 9.375).abs() < 1e-12);
    }
}
