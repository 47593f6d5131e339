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

/// Fits Eq. 6.1 to points (table frame). Needs ≥ 6 finite points that are
/// not degenerate in X–Y (e.g. all on a line); otherwise a typed failure.
pub fn fit_quadric(points: &[[f32; 3]]) -> Result<QuadricFit> {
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
    let mut ata = Matrix6::<f64>::zeros();
    let mut atb = Vector6::<f64>::zeros();
    for p in points {
        let (r, z) = row(p);
        ata += r * r.transpose();
        atb += r * z;
    }
    let svd = ata.svd(true, true);
    let smax = svd.singular_values.max();
    if svd.singular_values.min() <= 1e-10 * smax {
        return Err(PerceptionError::FitFailed {
            what: "quadric",
            reason: "points are degenerate in X–Y (collinear or too few distinct)".into(),
        });
    }
    let q = svd.solve(&atb, 0.0).map_err(|e| PerceptionError::FitFailed {
        what: "quadric",
        reason: e.to_string(),
    })?;
    let rms = (points
        .iter()
        .map(|p| {
            let (r, z) = row(p);
            (r.dot(&q) - z).powi(2)
        })
        .sum::<f64>()
        / n)
        .sqrt()
        * s;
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
