//! Quadric surface fit of thesis Eq. 6.1 (Sec. 6.2.1.3):
//! `Z = aX² + bXY + cY² + dX + eY + f`, least squares over the points of an
//! object or object part, in a frame centred on the part's centroid with the
//! table frame's axes (z up; notes.md "Robot rig and vision"). The two
//! curvature features are the eigenvalues of `[[a, b], [b, c]]`, exactly as
//! the thesis defines them.
//!
//! Note on scale: for `Z = aX² + cY²` the eigenvalues are `a` and `c`, half
//! the surface's principal curvatures at the apex; a convex-up (cap-like)
//! surface such as the top of a can lying on the table gives a negative
//! eigenvalue of about `−1/(2R)` across its axis. [`QuadricFit::principal_curvatures`]
//! gives the geometric curvatures `2λ` for comparison.
//!
//! ## Fitting: least squares (the thesis) or a robust biweight
//!
//! The thesis fits Eq. 6.1 by least squares ([`QuadricFitting::LeastSquares`],
//! the default). Where a few points lie far off the surface — depth
//! smeared across an occlusion edge, a stray match — least squares bends
//! the quadric towards them and a flat face gets a curvature.
//! [`QuadricFitting::Biweight`] is the textbook robust alternative, with no
//! constant chosen on our data: iteratively reweighted least squares with
//! Tukey's biweight, `w = (1 − (r/cσ̂)²)²` for `|r| < cσ̂`, `c = 4.685`
//! (95 % efficiency at Gaussian residuals) and σ̂ = MAD / 0.6745, the MAD
//! taken about the residuals' median (the bisquare defaults of MATLAB's
//! `robustfit` and of statsmodels' `TukeyBiweight`), started from the least
//! squares fit. On the simulated Katana rig's block-matched stereo it does
//! not help: what spreads the curvature features there is a fifth of a
//! cloud's points, not a few (`crates/perception/README.md`, "The curvature
//! fit on block-matched stereo").

use nalgebra::{Matrix2, Matrix6, Vector6};

use crate::error::{PerceptionError, Result};

/// A fitted quadric (Eq. 6.1) in the centroid frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadricFit {
    /// `[a, b, c, d, e, f]` of Eq. 6.1 (coordinates in metres, relative to `centroid`).
    pub coefficients: [f64; 6],
    /// Centroid of the points (table frame), the origin of the fit.
    pub centroid: [f64; 3],
    /// Eigenvalues of `[[a, b], [b, c]]`, descending: the thesis's two curvature features.
    pub eigenvalues: [f64; 2],
    /// Unit eigenvectors (X, Y) of `eigenvalues`.
    pub directions: [[f64; 2]; 2],
    /// RMS residual of Z (m).
    pub rms: f64,
}

impl QuadricFit {
    /// Geometric principal curvatures at the centroid's foot, `2λ` (1/m), descending.
    pub fn principal_curvatures(&self) -> [f64; 2] {
        [2.0 * self.eigenvalues[0], 2.0 * self.eigenvalues[1]]
    }
}

/// How the coefficients of Eq. 6.1 are estimated from the points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum QuadricFitting {
    /// Ordinary least squares over every point, as the thesis fits Eq. 6.1.
    #[default]
    LeastSquares,
    /// Tukey's biweight by iteratively reweighted least squares (module
    /// docs): points far from the surface, such as stereo depth smeared
    /// across an occlusion edge, get no weight.
    Biweight,
}

impl QuadricFitting {
    /// Every setting with its name, as the CLI spells it.
    pub const ALL: [(&'static str, QuadricFitting); 2] = [
        ("least-squares", QuadricFitting::LeastSquares),
        ("biweight", QuadricFitting::Biweight),
    ];

    /// The setting named `s` (`least-squares` or `biweight`); `None` for
    /// any other name.
    pub fn parse(s: &str) -> Option<QuadricFitting> {
        Self::ALL.iter().find(|(n, _)| *n == s).map(|(_, f)| *f)
    }
}

/// Tukey's biweight tuning constant, in units of the residuals' robust
/// scale: 95 % asymptotic efficiency at Gaussian residuals.
const BIWEIGHT_C: f64 = 4.685;
/// σ̂ = `MAD_TO_SIGMA` · median |r − median r| estimates a Gaussian σ (1 / 0.6745).
const MAD_TO_SIGMA: f64 = 1.4826;
/// At most this many reweighting steps of [`QuadricFitting::Biweight`].
const BIWEIGHT_MAX_STEPS: usize = 50;

/// Fits Eq. 6.1 to points (table frame) by least squares. Needs ≥ 6 finite
/// points that are not degenerate in X–Y (e.g. all on a line); otherwise a
/// typed failure.
pub fn fit_quadric(points: &[[f32; 3]]) -> Result<QuadricFit> {
    fit_quadric_with(points, QuadricFitting::LeastSquares)
}

/// [`fit_quadric`] with the estimator chosen: with
/// [`QuadricFitting::Biweight`] the least-squares fit is reweighted until
/// the coefficients settle; the weighted fit must leave at least six points
/// with weight and be non-degenerate, or the result is a typed failure.
/// `rms` is the RMS residual over every point either way.
///
/// ```
/// use afford_perception::quadric::{fit_quadric_with, QuadricFitting};
///
/// // A flat 10 cm face at 5 cm height, and 5 % of its points smeared
/// // 3 cm down, as stereo depth does at an occlusion edge.
/// let mut pts = Vec::new();
/// for i in 0..40 {
///     for j in 0..40 {
///         let (x, y) = (0.5 + i as f32 * 0.0025, j as f32 * 0.0025);
///         let smeared = i == 0 || i == 39;
///         pts.push([x, y, if smeared { 0.02 } else { 0.05 }]);
///     }
/// }
/// let ls = fit_quadric_with(&pts, QuadricFitting::LeastSquares).unwrap();
/// let bw = fit_quadric_with(&pts, QuadricFitting::Biweight).unwrap();
/// assert!(ls.eigenvalues[1] < -1.0); // bent towards the smeared points
/// assert!(bw.eigenvalues.iter().all(|k| k.abs() < 1e-6)); // the face
/// ```
pub fn fit_quadric_with(points: &[[f32; 3]], fitting: QuadricFitting) -> Result<QuadricFit> {
    if points.len() < 6 {
        return Err(PerceptionError::TooFewPoints {
            what: "quadric",
            needed: 6,
            got: points.len(),
        });
    }
    if points.iter().any(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(PerceptionError::InvalidInput(
            "quadric fit got a non-finite point".into(),
        ));
    }
    let n = points.len() as f64;
    let mut c = [0.0f64; 3];
    for p in points {
        for (acc, x) in c.iter_mut().zip(p) {
            *acc += *x as f64;
        }
    }
    c.iter_mut().for_each(|x| *x /= n);
    // Scale X, Y, Z by the RMS horizontal radius for conditioning.
    let s = (points
        .iter()
        .map(|p| (p[0] as f64 - c[0]).powi(2) + (p[1] as f64 - c[1]).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    if s.is_nan() || s <= 1e-12 {
        return Err(PerceptionError::FitFailed {
            what: "quadric",
            reason: "points have no horizontal extent".into(),
        });
    }
    let row = |p: &[f32; 3]| -> (Vector6<f64>, f64) {
        let (x, y) = ((p[0] as f64 - c[0]) / s, (p[1] as f64 - c[1]) / s);
        (Vector6::new(x * x, x * y, y * y, x, y, 1.0), (p[2] as f64 - c[2]) / s)
    };
    let rows: Vec<(Vector6<f64>, f64)> = points.iter().map(row).collect();
    let mut q = weighted_solve(&rows, None)?;
    if fitting == QuadricFitting::Biweight {
        q = biweight(&rows, q)?;
    }
    let rms = (rows.iter().map(|(r, z)| (r.dot(&q) - z).powi(2)).sum::<f64>() / n).sqrt() * s;
    let coefficients = [q[0] / s, q[1] / s, q[2] / s, q[3], q[4], q[5] * s];
    let (a, b, cc) = (coefficients[0], coefficients[1], coefficients[2]);
    let eig = Matrix2::new(a, b, b, cc).symmetric_eigen();
    let (i0, i1) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    let dir = |i: usize| [eig.eigenvectors[(0, i)], eig.eigenvectors[(1, i)]];
    Ok(QuadricFit {
        coefficients,
        centroid: c,
        eigenvalues: [eig.eigenvalues[i0], eig.eigenvalues[i1]],
        directions: [dir(i0), dir(i1)],
        rms,
    })
}

/// The (weighted) least-squares solution of the design rows `(r, z)`; a
/// typed failure when the system is degenerate.
fn weighted_solve(rows: &[(Vector6<f64>, f64)], weights: Option<&[f64]>) -> Result<Vector6<f64>> {
    let mut ata = Matrix6::<f64>::zeros();
    let mut atb = Vector6::<f64>::zeros();
    for (i, (r, z)) in rows.iter().enumerate() {
        let w = weights.map_or(1.0, |w| w[i]);
        if w > 0.0 {
            ata += (r * r.transpose()) * w;
            atb += r * (z * w);
        }
    }
    let svd = ata.svd(true, true);
    let smax = svd.singular_values.max();
    if svd.singular_values.min() <= 1e-10 * smax {
        return Err(PerceptionError::FitFailed {
            what: "quadric",
            reason: "points are degenerate in X–Y (collinear or too few distinct)".into(),
        });
    }
    svd.solve(&atb, 0.0).map_err(|e| PerceptionError::FitFailed {
        what: "quadric",
        reason: e.to_string(),
    })
}

/// The median of `v` (reordered in place); `v` is not empty.
fn median(v: &mut [f64]) -> f64 {
    let m = v.len() / 2;
    let (_, hi, _) = v.select_nth_unstable_by(m, f64::total_cmp);
    let hi = *hi;
    if v.len() % 2 == 1 {
        hi
    } else {
        let lo = v[..m].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }
}

/// Tukey-biweight IRLS from the least-squares solution `q` (module docs).
fn biweight(rows: &[(Vector6<f64>, f64)], mut q: Vector6<f64>) -> Result<Vector6<f64>> {
    let mut res = vec![0.0f64; rows.len()];
    let mut dev = vec![0.0f64; rows.len()];
    let mut weights = vec![0.0f64; rows.len()];
    for _ in 0..BIWEIGHT_MAX_STEPS {
        for (e, (r, z)) in res.iter_mut().zip(rows) {
            *e = r.dot(&q) - z;
        }
        dev.copy_from_slice(&res);
        let centre = median(&mut dev);
        dev.iter_mut().for_each(|d| *d = (*d - centre).abs());
        let sigma = MAD_TO_SIGMA * median(&mut dev);
        // Half the points (or more) on the surface exactly: nothing to reweight.
        if sigma <= 1e-12 {
            break;
        }
        let cut = BIWEIGHT_C * sigma;
        let mut kept = 0usize;
        for (w, e) in weights.iter_mut().zip(&res) {
            let u = e / cut;
            *w = if u.abs() < 1.0 { (1.0 - u * u).powi(2) } else { 0.0 };
            kept += usize::from(*w > 0.0);
        }
        if kept < 6 {
            return Err(PerceptionError::FitFailed {
                what: "quadric",
                reason: format!("the biweight left {kept} of {} points with weight", rows.len()),
            });
        }
        let next = weighted_solve(rows, Some(&weights))?;
        let step = (next - q).amax();
        q = next;
        if step <= 1e-10 * (1.0 + q.amax()) {
            break;
        }
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn grid(f: impl Fn(f64, f64) -> Option<f64>, half: f64, noise: f64, seed: u64) -> Vec<[f32; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nz = Normal::new(0.0, noise.max(1e-300)).unwrap();
        let mut pts = Vec::new();
        for _ in 0..3000 {
            let (x, y) = (rng.random_range(-half..half), rng.random_range(-half..half));
            if let Some(z) = f(x, y) {
                let e = if noise > 0.0 { nz.sample(&mut rng) } else { 0.0 };
                pts.push([(x + 0.6) as f32, (y - 0.1) as f32, (z + e) as f32]);
            }
        }
        pts
    }

    #[test]
    fn paraboloid_recovers_its_coefficients() {
        // Z = 3X² + 2XY − 5Y² (offset to a non-zero centroid): eigenvalues of [[3, 2], [2, −5]].
        let pts = grid(|x, y| Some(0.2 + 3.0 * x * x + 2.0 * x * y - 5.0 * y * y), 0.05, 0.0, 1);
        let f = fit_quadric(&pts).unwrap();
        let m = Matrix2::<f64>::new(3.0, 2.0, 2.0, -5.0).symmetric_eigen();
        let (hi, lo): (f64, f64) = (m.eigenvalues.max(), m.eigenvalues.min());
        assert!((f.eigenvalues[0] - hi).abs() < 0.01 * hi.abs(), "{:?}", f.eigenvalues);
        assert!((f.eigenvalues[1] - lo).abs() < 0.01 * lo.abs(), "{:?}", f.eigenvalues);
        // Noisy: 0.5 mm noise.
        let pts = grid(|x, y| Some(4.0 * x * x + 1.0 * y * y), 0.05, 5e-4, 2);
        let f = fit_quadric(&pts).unwrap();
        assert!(
            (f.eigenvalues[0] - 4.0).abs() < 0.2 && (f.eigenvalues[1] - 1.0).abs() < 0.2,
            "{:?}",
            f.eigenvalues
        );
    }

    #[test]
    fn cylinder_top_gives_minus_half_inverse_radius_across_and_zero_along() {
        // A can (R = 3.3 cm) lying with its axis along Y: visible top z = √(R² − X²).
        // A parabola fitted over an arc overestimates the curvature (quartic term):
        // about 1 % over ±0.3 R, 6 % over ±0.5 R.
        let r = 0.033;
        for (half_width, tol) in [(0.3, 0.03), (0.5, 0.1)] {
            let pts = grid(
                |x, _| (x.abs() < half_width * r).then(|| (r * r - x * x).sqrt()),
                0.05,
                0.0,
                3,
            );
            let f = fit_quadric(&pts).unwrap();
            let k = f.principal_curvatures();
            assert!(k[0].abs() < 0.5, "along the axis {k:?}");
            assert!(
                (k[1] + 1.0 / r).abs() < tol / r,
                "±{half_width} R: across {k:?} vs {}",
                -1.0 / r
            );
            // The flat direction is the axis (Y).
            assert!(f.directions[0][1].abs() > 0.99, "{:?}", f.directions);
        }
    }

    #[test]
    fn plane_gives_zero_curvature() {
        let pts = grid(|x, y| Some(0.3 * x - 0.2 * y + 0.1), 0.05, 1e-3, 4);
        let f = fit_quadric(&pts).unwrap();
        assert!(f.eigenvalues.iter().all(|l| l.abs() < 0.5), "{:?}", f.eigenvalues);
        assert!((f.coefficients[3] - 0.3).abs() < 0.01 && (f.coefficients[4] + 0.2).abs() < 0.01);
    }

    /// `pts` with the points of the outer `share` of the X range on each
    /// side dropped `drop` metres, as block-matched stereo smears a face's
    /// depth towards the table across an occlusion edge.
    fn smeared(mut pts: Vec<[f32; 3]>, share: f32, drop: f32) -> Vec<[f32; 3]> {
        let (lo, hi) = pts
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p[0]), b.max(p[0])));
        let band = share * (hi - lo);
        for p in &mut pts {
            if p[0] < lo + band || p[0] > hi - band {
                p[2] -= drop;
            }
        }
        pts
    }

    #[test]
    fn the_biweight_ignores_smeared_edges_that_bend_the_least_squares_fit() {
        // A box top (flat, 0.3 mm noise) with 4 % of its width on each side
        // smeared 2 cm down.
        let face = grid(|_, _| Some(0.05), 0.05, 3e-4, 5);
        let pts = smeared(face.clone(), 0.04, 0.02);
        let ls = fit_quadric_with(&pts, QuadricFitting::LeastSquares).unwrap();
        let bw = fit_quadric_with(&pts, QuadricFitting::Biweight).unwrap();
        assert!(ls.eigenvalues[1] < -2.0, "least squares bends: {:?}", ls.eigenvalues);
        assert!(
            bw.eigenvalues.iter().all(|k| k.abs() < 0.2),
            "biweight: {:?}",
            bw.eigenvalues
        );
        // A can's top (R = 3.3 cm, axis along Y) with its two flanks smeared:
        // the biweight keeps −1/(2R) across the axis within 10 %.
        let r = 0.033;
        let can = grid(
            |x, _| (x.abs() < 0.5 * r).then(|| (r * r - x * x).sqrt()),
            0.05,
            3e-4,
            6,
        );
        let bw = fit_quadric_with(&smeared(can, 0.05, 0.02), QuadricFitting::Biweight).unwrap();
        let across = bw.eigenvalues[1];
        assert!(
            (across + 0.5 / r).abs() < 0.1 * 0.5 / r,
            "can: {:?} vs {}",
            bw.eigenvalues,
            -0.5 / r
        );
    }

    #[test]
    fn the_biweight_agrees_with_least_squares_on_clean_points() {
        for (seed, noise) in [(7, 0.0), (8, 5e-4)] {
            let pts = grid(
                |x, y| Some(4.0 * x * x - 1.5 * x * y + 1.0 * y * y + 0.1 * x),
                0.05,
                noise,
                seed,
            );
            let ls = fit_quadric_with(&pts, QuadricFitting::LeastSquares).unwrap();
            let bw = fit_quadric_with(&pts, QuadricFitting::Biweight).unwrap();
            for (a, b) in ls.eigenvalues.iter().zip(&bw.eigenvalues) {
                assert!(
                    (a - b).abs() < 0.05 * a.abs().max(1.0),
                    "{:?} vs {:?}",
                    ls.eigenvalues,
                    bw.eigenvalues
                );
            }
        }
    }

    #[test]
    fn fitting_names_parse_and_others_do_not() {
        for (name, f) in QuadricFitting::ALL {
            assert_eq!(QuadricFitting::parse(name), Some(f));
        }
        assert_eq!(QuadricFitting::parse("ransac"), None);
        assert_eq!(QuadricFitting::default(), QuadricFitting::LeastSquares);
    }

    #[test]
    fn failures_are_typed() {
        assert!(matches!(
            fit_quadric(&[[0.0; 3]; 5]),
            Err(PerceptionError::TooFewPoints { what: "quadric", .. })
        ));
        let line: Vec<[f32; 3]> = (0..20).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        assert!(matches!(fit_quadric(&line), Err(PerceptionError::FitFailed { .. })));
        assert!(fit_quadric(&[[0.0; 3]; 8]).is_err());
    }
}
