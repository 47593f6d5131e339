//! Table-plane fit: seeded RANSAC with least-squares refinement on the
//! inliers, and removal of the inliers (thesis Alg. 6, Sec. 6.2.1.1: "the
//! dominant plane is found by RANSAC and its inliers removed").
//!
//! The normal is oriented up, +z in the table frame (notes.md, "Robot rig and
//! vision"), so its x and y components can be used as features directly.

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{PerceptionError, Result};

/// A plane `normal · p = offset`, `normal` a unit vector with `normal.z ≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal, oriented up (+z).
    pub normal: [f64; 3],
    /// Signed offset: `normal · p` of the points on the plane.
    pub offset: f64,
}

impl Plane {
    /// Signed distance of a point (positive above the plane).
    pub fn distance(&self, p: [f32; 3]) -> f64 {
        self.normal[0] * p[0] as f64 + self.normal[1] * p[1] as f64 + self.normal[2] * p[2] as f64 - self.offset
    }

    /// Angle (rad) between this plane's normal and a direction.
    pub fn angle_to(&self, dir: [f64; 3]) -> f64 {
        let n = Vector3::from(self.normal);
        let d = Vector3::from(dir);
        (n.dot(&d) / d.norm()).clamp(-1.0, 1.0).acos()
    }

    fn oriented(mut n: Vector3<f64>, offset: f64) -> Plane {
        let mut offset = offset;
        if n.z < 0.0 {
            n = -n;
            offset = -offset;
        }
        Plane {
            normal: [n.x, n.y, n.z],
            offset,
        }
    }
}

/// RANSAC settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RansacParams {
    /// Inlier distance threshold (m). PCL's default for the table is ~1 cm.
    pub threshold: f64,
    /// Number of random three-point hypotheses.
    pub iterations: usize,
    /// Seed of the hypothesis sampler (the fit is deterministic given it).
    pub seed: u64,
    /// Least-squares refinement rounds on the inliers after RANSAC.
    pub refine_rounds: usize,
}

impl Default for RansacParams {
    fn default() -> Self {
        RansacParams {
            threshold: 0.01,
            iterations: 200,
            seed: 0,
            refine_rounds: 2,
        }
    }
}

/// A fitted plane and its inliers.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneFit {
    /// The plane (normal up).
    pub plane: Plane,
    /// Indices of the inliers into the input points, ascending.
    pub inliers: Vec<usize>,
    /// RMS point-to-plane distance of the inliers (m).
    pub rms: f64,
}

/// Total-least-squares plane through points (smallest eigenvector of the
/// scatter matrix), normal oriented up. Needs ≥ 3 non-collinear points.
pub fn fit_plane_lsq(points: &[[f32; 3]]) -> Result<Plane> {
    if points.len() < 3 {
        return Err(PerceptionError::TooFewPoints {
            what: "plane",
            needed: 3,
            got: points.len(),
        });
    }
    let n = points.len() as f64;
    let mut c = Vector3::zeros();
    for p in points {
        c += Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64);
    }
    c /= n;
    let mut s = Matrix3::zeros();
    for p in points {
        let d = Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64) - c;
        s += d * d.transpose();
    }
    let eig = s.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    if eig.eigenvalues[order[1]] <= 1e-12 * eig.eigenvalues[order[2]].max(1e-300) {
        return Err(PerceptionError::FitFailed {
            what: "plane",
            reason: "points are collinear".into(),
        });
    }
    let normal: Vector3<f64> = eig.eigenvectors.column(order[0]).into_owned().normalize();
    if !normal.iter().all(|x| x.is_finite()) {
        return Err(PerceptionError::FitFailed {
            what: "plane",
            reason: "non-finite points".into(),
        });
    }
    Ok(Plane::oriented(normal, normal.dot(&c)))
}

fn inliers_of(points: &[[f32; 3]], plane: &Plane, threshold: f64) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| plane.distance(points[i]).abs() <= threshold)
        .collect()
}

/// Seeded RANSAC plane fit followed by least-squares refinement on the
/// inliers (re-selecting the inliers after each round). Returns the plane
/// with the most inliers. Non-finite points are never inliers.
pub fn ransac_plane(points: &[[f32; 3]], params: &RansacParams) -> Result<PlaneFit> {
    if points.len() < 3 {
        return Err(PerceptionError::TooFewPoints {
            what: "plane",
            needed: 3,
            got: points.len(),
        });
    }
    if !(params.threshold.is_finite() && params.threshold > 0.0) || params.iterations == 0 {
        return Err(PerceptionError::InvalidInput(format!(
            "RANSAC needs a positive threshold and ≥ 1 iteration: {params:?}"
        )));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let v = |i: usize| Vector3::new(points[i][0] as f64, points[i][1] as f64, points[i][2] as f64);
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..params.iterations {
        let (a, b, c) = (
            rng.random_range(0..points.len()),
            rng.random_range(0..points.len()),
            rng.random_range(0..points.len()),
        );
        let n = (v(b) - v(a)).cross(&(v(c) - v(a)));
        let norm = n.norm();
        if !(norm.is_finite() && norm > 1e-12) {
            continue;
        }
        let n = n / norm;
        let plane = Plane::oriented(n, n.dot(&v(a)));
        let count = points
            .iter()
            .filter(|p| plane.distance(**p).abs() <= params.threshold)
            .count();
        if best.is_none_or(|(bc, _)| count > bc) {
            best = Some((count, plane));
        }
    }
    let Some((count, mut plane)) = best else {
        return Err(PerceptionError::FitFailed {
            what: "plane",
            reason: "every sample was degenerate".into(),
        });
    };
    if count < 3 {
        return Err(PerceptionError::FitFailed {
            what: "plane",
            reason: "no plane has 3 inliers".into(),
        });
    }
    let mut inliers = inliers_of(points, &plane, params.threshold);
    for _ in 0..params.refine_rounds {
        let pts: Vec<[f32; 3]> = inliers.iter().map(|&i| points[i]).collect();
        let Ok(refined) = fit_plane_lsq(&pts) else { break };
        let next = inliers_of(points, &refined, params.threshold);
        if next.len() < 3 {
            break;
        }
        plane = refined;
        inliers = next;
    }
    let rms = (inliers.iter().map(|&i| plane.distance(points[i]).powi(2)).sum::<f64>() / inliers.len() as f64).sqrt();
    Ok(PlaneFit { plane, inliers, rms })
}

/// Indices of the points that are not plane inliers (ascending). With
/// `above_only`, points below the plane (under the table) are dropped as well.
pub fn remove_inliers(points: &[[f32; 3]], fit: &PlaneFit, above_only: bool) -> Vec<usize> {
    let mut is_in = vec![false; points.len()];
    for &i in &fit.inliers {
        is_in[i] = true;
    }
    (0..points.len())
        .filter(|&i| !is_in[i] && points[i].iter().all(|x| x.is_finite()))
        .filter(|&i| !above_only || fit.plane.distance(points[i]) > 0.0)
        .collect()
}

/// Indices (ascending) of the finite points whose height above the plane is
/// in `(min, max]` (m): the object workspace of a tabletop rig, which
/// excludes e.g. the arm hanging above the objects (PCL's
/// `DominantPlaneSegmentation` has the same object height limits).
pub fn points_in_height_band(points: &[[f32; 3]], plane: &Plane, min: f64, max: f64) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| points[i].iter().all(|x| x.is_finite()))
        .filter(|&i| {
            let h = plane.distance(points[i]);
            h > min && h <= max
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    /// Noisy tilted plane with 30 % outliers.
    fn noisy_plane(seed: u64, normal: Vector3<f64>, sigma: f64) -> (Vec<[f32; 3]>, usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = normal.normalize();
        let u = n.cross(&Vector3::new(0.3, 0.5, 0.7)).normalize();
        let w = n.cross(&u);
        let noise = Normal::new(0.0, sigma).unwrap();
        let mut pts = Vec::new();
        for _ in 0..2000 {
            let (a, b): (f64, f64) = (rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5));
            let p = u * a + w * b + n * (0.3 + noise.sample(&mut rng));
            pts.push([p.x as f32, p.y as f32, p.z as f32]);
        }
        for _ in 0..600 {
            pts.push([
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.2..0.8),
            ]);
        }
        (pts, 2000)
    }

    #[test]
    fn recovers_noisy_planes_with_outliers_within_one_degree() {
        for (seed, n) in [
            (1u64, Vector3::new(0.0, 0.0, 1.0)),
            (2, Vector3::new(0.2, -0.1, 1.0)),
            (3, Vector3::new(0.5, 0.4, -1.0)),
        ] {
            let (pts, n_in) = noisy_plane(seed, n, 0.003);
            let fit = ransac_plane(
                &pts,
                &RansacParams {
                    seed,
                    ..Default::default()
                },
            )
            .unwrap();
            let truth = if n.z < 0.0 { -n } else { n };
            let err = fit.plane.angle_to([truth.x, truth.y, truth.z]).to_degrees();
            assert!(err < 1.0, "seed {seed}: normal error {err}°");
            assert!(fit.plane.normal[2] >= 0.0);
            assert!(fit.inliers.len() >= n_in * 9 / 10, "{} inliers", fit.inliers.len());
            let rest = remove_inliers(&pts, &fit, false);
            assert_eq!(rest.len() + fit.inliers.len(), pts.len());
            // Deterministic given the seed.
            assert_eq!(
                fit,
                ransac_plane(
                    &pts,
                    &RansacParams {
                        seed,
                        ..Default::default()
                    }
                )
                .unwrap()
            );
        }
    }

    #[test]
    fn height_band_selects_points_between_limits() {
        let plane = Plane {
            normal: [0.0, 0.0, 1.0],
            offset: 0.0,
        };
        let pts = [
            [0.0, 0.0, -0.1],
            [0.0, 0.0, 0.005],
            [0.0, 0.0, 0.1],
            [0.0, 0.0, 0.6],
            [f32::NAN, 0.0, 0.1],
        ];
        assert_eq!(points_in_height_band(&pts, &plane, 0.01, 0.5), vec![2]);
    }

    #[test]
    fn failures_are_typed() {
        assert!(matches!(
            ransac_plane(&[[0.0; 3]; 2], &RansacParams::default()),
            Err(PerceptionError::TooFewPoints { what: "plane", .. })
        ));
        let line: Vec<[f32; 3]> = (0..10).map(|i| [i as f32, 0.0, 0.0]).collect();
        assert!(matches!(
            ransac_plane(&line, &RansacParams::default()),
            Err(PerceptionError::FitFailed { .. })
        ));
        assert!(fit_plane_lsq(&line).is_err());
        let bad = RansacParams {
            threshold: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            ransac_plane(&[[0.0; 3]; 5], &bad),
            Err(PerceptionError::InvalidInput(_))
        ));
    }
}
