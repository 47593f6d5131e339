//! Effect features of a push (thesis Sec. 6.2.2): global motion E^a (Katana,
//! 9) and E^b (KUKA, 17) from the tracked trajectory (Sec. 6.2.2.3), shape
//! change E^c (KUKA, 49, Sec. 6.2.2.4) and local appearance change E^d
//! (Katana, 3, Sec. 6.2.2.5).
//!
//! ## Trajectory conventions
//!
//! The motion features read a [`Trajectory`] in the table frame (m, s) *from
//! the arm–object contact on* (Sec. 6.2.2.2): pass `traj.since_frame(contact)`.
//! The first point is the start position. Steps are the intervals between
//! consecutive tracked points; a step's velocity is `Δp / Δt`. Means and
//! variances are over steps (or points, for distances from the start),
//! unweighted, and variances are population variances (divide by n). At
//! least two points with finite positions and strictly increasing, finite
//! times are needed; otherwise a typed error.
//!
//! ## "In motion"
//!
//! A step is *in motion* when its 3-D speed `|Δp|/Δt` exceeds
//! [`EffectParams::motion_speed`], 0.02 m/s by default: a fifth of the rigs'
//! 0.1 m/s push speed, and above the jitter of a tracked centroid (0.5 mm
//! per frame at 30 fps is 0.015 m/s). It defines E_9^b (time in motion) and
//! the frame pairs of E^d.
//!
//! ## Appearance histograms (E^d)
//!
//! Inside the tracked window of each frame ([`TrackPoint::window`], the
//! refined window of Alg. 7; pixels whose centres lie within the window,
//! clipped to the image):
//! * **colour histogram**: joint HSV histogram (Alg. 7 works in HSV) with
//!   [`HUE_BINS`] × [`SAT_BINS`] × [`VAL_BINS`] = 8 × 4 × 4 bins of equal
//!   width over H ∈ [0°, 360°), S, V ∈ [0, 1], normalised to sum 1;
//! * **edge histogram**: Sobel gradients (imageproc `horizontal_sobel` /
//!   `vertical_sobel`) of the luma (`image::imageops::grayscale`), each pixel
//!   in one of 25 bins — "flat" (magnitude < 32, i.e. weaker than an
//!   8-grey-level step) or one of [`EDGE_ORIENTATION_BINS`] = 8 unsigned
//!   orientations over [0, π) × 3 magnitude classes [32, 128), [128, 384),
//!   ≥ 384 — normalised to sum 1. Gradients are computed with the pixels
//!   just outside the window where the image has them. Orientation
//!   captures texture turning with a rolling object; the magnitude classes
//!   capture motion blur, which moves mass to weaker edges and "flat".
//! * **difference**: half the L1 distance (total variation) of two
//!   histograms, in [0, 1].
//!
//! E_1^d and E_2^d average the difference between the histograms of
//! consecutive tracked frames over the pairs in motion (the thesis: "from the
//! start of object motion until the end"); E_3^d = E_1^d · E_2^d. A pair
//! whose window has fewer than [`MIN_WINDOW_PIXELS`] pixels per side inside
//! the image (the object left the view) is skipped.

use std::borrow::Borrow;

use image::RgbImage;

use crate::error::{PerceptionError, Result};
use crate::features::FeatureVector;
use crate::features3d::{object_features_c_with, Features3dParams, N_OC};
use crate::trajectory::{ImageWindow, TrackPoint, Trajectory};

/// Number of E^a features (Sec. 6.2.2.3, Katana).
pub const N_EA: usize = 9;
/// Number of E^b features (Sec. 6.2.2.3, KUKA).
pub const N_EB: usize = 17;
/// Number of E^c features (Sec. 6.2.2.4).
pub const N_EC: usize = N_OC;
/// Number of E^d features (Sec. 6.2.2.5).
pub const N_ED: usize = 3;

/// Hue bins of the E^d colour histogram.
pub const HUE_BINS: usize = 8;
/// Saturation bins of the E^d colour histogram.
pub const SAT_BINS: usize = 4;
/// Value bins of the E^d colour histogram.
pub const VAL_BINS: usize = 4;
/// Orientation bins of the E^d edge histogram (unsigned, over [0, π)).
pub const EDGE_ORIENTATION_BINS: usize = 8;
/// Lower bounds of the edge magnitude classes (Sobel units, luma 0–255);
/// below the first a pixel is "flat".
pub const EDGE_MAGNITUDES: [f64; 3] = [32.0, 128.0, 384.0];
/// Length of the edge histogram: the flat bin and orientations × magnitude classes.
pub const EDGE_BINS: usize = 1 + EDGE_ORIENTATION_BINS * EDGE_MAGNITUDES.len();
/// Minimum window side (pixels inside the image) for a histogram.
pub const MIN_WINDOW_PIXELS: u32 = 3;

/// Settings of the effect features (Sec. 6.2.2.3, 6.2.2.5; the thesis gives no values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EffectParams {
    /// Speed (m/s) above which a step counts as in motion (E_9^b, E^d). Default 0.02.
    pub motion_speed: f64,
}

impl Default for EffectParams {
    fn default() -> Self {
        EffectParams { motion_speed: 0.02 }
    }
}

impl EffectParams {
    fn validate(&self) -> Result<()> {
        if self.motion_speed.is_finite() && self.motion_speed >= 0.0 {
            Ok(())
        } else {
            Err(PerceptionError::InvalidInput(format!(
                "motion_speed must be finite and ≥ 0, got {}",
                self.motion_speed
            )))
        }
    }
}

fn check_trajectory(traj: &Trajectory) -> Result<()> {
    if traj.len() < 2 {
        return Err(PerceptionError::TooFewPoints {
            what: "trajectory",
            needed: 2,
            got: traj.len(),
        });
    }
    for (i, p) in traj.points.iter().enumerate() {
        if !(p.t.is_finite() && p.position.iter().all(|x| x.is_finite())) {
            return Err(PerceptionError::InvalidInput(format!(
                "trajectory point {i} (frame {}) is not finite: t {}, position {:?}",
                p.frame, p.t, p.position
            )));
        }
        if i > 0 && p.t <= traj.points[i - 1].t {
            return Err(PerceptionError::InvalidInput(format!(
                "trajectory times must increase: point {i} (frame {}) at {} s after {} s",
                p.frame,
                p.t,
                traj.points[i - 1].t
            )));
        }
    }
    Ok(())
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Mean and population variance of `v` with weights `w` (both non-empty, Σw > 0).
fn weighted_mean_var(v: impl Iterator<Item = (f64, f64)> + Clone) -> (f64, f64) {
    let sw: f64 = v.clone().map(|(_, w)| w).sum();
    let m = v.clone().map(|(x, w)| w * x).sum::<f64>() / sw;
    let var = v.map(|(x, w)| w * (x - m).powi(2)).sum::<f64>() / sw;
    (m, var)
}

fn steps(traj: &Trajectory) -> impl Iterator<Item = ([f64; 3], f64)> + Clone + '_ {
    traj.points
        .windows(2)
        .map(|w| (sub(w[1].position, w[0].position), w[1].t - w[0].t))
}

/// E^a (Sec. 6.2.2.3, Katana rig), 9 named features `E1a`…`E9a` of a
/// trajectory from the contact on (table frame, m and s):
///
/// | | |
/// |---|---|
/// | `E1a`, `E2a` | total distance travelled in x, y: Σ\|Δx\|, Σ\|Δy\| |
/// | `E3a` | total Euclidean distance travelled (in the table plane): Σ √(Δx² + Δy²) |
/// | `E4a`, `E5a` | mean step velocity in x, y (m/s, signed) |
/// | `E6a`, `E7a` | variance of the step velocity in x, y (m²/s²) |
/// | `E8a`, `E9a` | final x, y |
///
/// ```
/// use afford_perception::effect::motion_features_a;
/// use afford_perception::trajectory::{TrackPoint, Trajectory};
/// // 0.1 m/s along +y for one second, 30 fps.
/// let points = (0..=30)
///     .map(|i| TrackPoint { frame: i, t: i as f64 / 30.0, position: [0.2, 0.1 * i as f64 / 30.0, 0.03], window: None })
///     .collect();
/// let ea = motion_features_a(&Trajectory { points }).unwrap();
/// assert!((ea.get("E3a").unwrap() - 0.1).abs() < 1e-12);
/// assert!((ea.get("E5a").unwrap() - 0.1).abs() < 1e-12 && ea.get("E7a").unwrap() < 1e-20);
/// ```
pub fn motion_features_a(traj: &Trajectory) -> Result<FeatureVector> {
    check_trajectory(traj)?;
    let (mut dx, mut dy, mut d2) = (0.0, 0.0, 0.0);
    for (d, _) in steps(traj) {
        dx += d[0].abs();
        dy += d[1].abs();
        d2 += d[0].hypot(d[1]);
    }
    let vel = |k: usize| steps(traj).map(move |(d, dt)| (d[k] / dt, 1.0));
    let (mx, vx) = weighted_mean_var(vel(0));
    let (my, vy) = weighted_mean_var(vel(1));
    let last = traj.points[traj.len() - 1].position;
    Ok(FeatureVector::thesis(
        "E",
        "a",
        vec![dx, dy, d2, mx, my, vx, vy, last[0], last[1]],
    ))
}

/// E^b (Sec. 6.2.2.3, KUKA rig), 17 named features `E1b`…`E17b` of a
/// trajectory from the contact on (table frame, m and s):
///
/// | | |
/// |---|---|
/// | `E1b`–`E3b` | total distance travelled in x, y, z: Σ\|Δx\|, Σ\|Δy\|, Σ\|Δz\| |
/// | `E4b` | total Euclidean distance in ℝ² (x, y) |
/// | `E5b` | total Euclidean distance in ℝ³ |
/// | `E6b`–`E8b` | final x, y, z |
/// | `E9b` | time in motion (s): Σ Δt over steps faster than [`EffectParams::motion_speed`] |
/// | `E10b` | trajectory extent volume: volume of the points' axis-aligned bounding box (m³) |
/// | `E11b`, `E12b` | volume (m³) and surface area (m²) of the points' convex hull ([`hull_volume_area`]) |
/// | `E13b` | Σ of the points' distances from the start position (m) |
/// | `E14b`, `E15b` | mean and variance of those distances |
/// | `E16b`, `E17b` | mean and variance of those distances with linear weights favouring the end: point i (0-based) has weight i + 1 |
///
/// A trajectory on the table plane has `E10b` = `E11b` = 0 (its extent in z
/// is nil); its hull area is twice the area of its planar hull.
///
/// ```
/// use afford_perception::effect::{motion_features_b, EffectParams};
/// use afford_perception::trajectory::{TrackPoint, Trajectory};
/// let points = (0..=30)
///     .map(|i| TrackPoint { frame: i, t: i as f64 / 30.0, position: [0.1 * i as f64 / 30.0, 0.0, 0.0], window: None })
///     .collect();
/// let eb = motion_features_b(&Trajectory { points }, &EffectParams::default()).unwrap();
/// assert!((eb.get("E5b").unwrap() - 0.1).abs() < 1e-12);
/// assert!((eb.get("E9b").unwrap() - 1.0).abs() < 1e-12); // in motion throughout
/// assert_eq!(eb.get("E11b"), Some(0.0)); // a straight line has no hull volume
/// ```
pub fn motion_features_b(traj: &Trajectory, params: &EffectParams) -> Result<FeatureVector> {
    check_trajectory(traj)?;
    params.validate()?;
    let (mut d1, mut d2, mut d3, mut moving) = ([0.0f64; 3], 0.0, 0.0, 0.0);
    for (d, dt) in steps(traj) {
        for k in 0..3 {
            d1[k] += d[k].abs();
        }
        d2 += d[0].hypot(d[1]);
        let l = norm(d);
        d3 += l;
        if l / dt > params.motion_speed {
            moving += dt;
        }
    }
    let pos: Vec<[f64; 3]> = traj.points.iter().map(|p| p.position).collect();
    let last = pos[pos.len() - 1];
    let mut lo = pos[0];
    let mut hi = pos[0];
    for p in &pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let extent = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    let (hull_v, hull_a) = hull_volume_area(&pos)?;
    let dist: Vec<f64> = pos.iter().map(|p| norm(sub(*p, pos[0]))).collect();
    let sum: f64 = dist.iter().sum();
    let (mean, var) = weighted_mean_var(dist.iter().map(|&d| (d, 1.0)));
    let (wmean, wvar) = weighted_mean_var(dist.iter().enumerate().map(|(i, &d)| (d, (i + 1) as f64)));
    Ok(FeatureVector::thesis(
        "E",
        "b",
        vec![
            d1[0], d1[1], d1[2], d2, d3, last[0], last[1], last[2], moving, extent, hull_v, hull_a, sum, mean, var,
            wmean, wvar,
        ],
    ))
}

/// Area of the 2-D convex hull of `pts` (Andrew's monotone chain).
fn hull_area_2d(mut pts: Vec<[f64; 2]>) -> f64 {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return 0.0;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let chain = |it: &mut dyn Iterator<Item = &[f64; 2]>| {
        let mut h: Vec<[f64; 2]> = Vec::new();
        for &p in it {
            while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
        h
    };
    let mut hull = chain(&mut pts.iter());
    hull.extend(chain(&mut pts.iter().rev()));
    let n = hull.len();
    (0..n)
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        .abs()
        / 2.0
}

/// Volume (m³) and surface area (m²) of the convex hull of 3-D points
/// (E_11^b, E_12^b; Sec. 6.2.2.3), never panicking.
///
/// Full-rank point sets go to parry3d's quickhull
/// (`parry3d::transformation::try_convex_hull`); volume and area are then
/// summed over the hull's triangles (divergence theorem). Degenerate sets
/// are decided first, from the principal spreads of the points (standard
/// deviations σ₁ ≥ σ₂ ≥ σ₃): collinear or a point (σ₂ ≤ 10⁻⁶ σ₁ + 10⁻¹² m)
/// gives (0, 0); planar (σ₃ ≤ 10⁻⁶ σ₁ + 10⁻¹² m) gives volume 0 and area
/// twice the planar hull's area — the limit of a flattened solid, so the
/// value is continuous with that of nearly planar noisy trajectories. If
/// quickhull fails numerically on a nearly degenerate set, the planar
/// formula (projection on the two main principal axes) is used. An error
/// only for non-finite points.
///
/// ```
/// use afford_perception::effect::hull_volume_area;
/// let cube: Vec<[f64; 3]> = (0..8).map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64]).collect();
/// let (v, a) = hull_volume_area(&cube).unwrap();
/// assert!((v - 1.0).abs() < 1e-6 && (a - 6.0).abs() < 1e-6);
/// let square: Vec<[f64; 3]> = cube.iter().map(|p| [p[0], p[1], 0.0]).collect();
/// assert_eq!(hull_volume_area(&square).unwrap(), (0.0, 2.0));
/// ```
pub fn hull_volume_area(points: &[[f64; 3]]) -> Result<(f64, f64)> {
    if points.iter().any(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(PerceptionError::InvalidInput("convex hull of non-finite points".into()));
    }
    if points.len() < 3 {
        return Ok((0.0, 0.0));
    }
    let n = points.len() as f64;
    let mut c = [0.0f64; 3];
    for p in points {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    let centred: Vec<[f64; 3]> = points.iter().map(|p| sub(*p, c)).collect();
    let mut s = nalgebra::Matrix3::<f64>::zeros();
    for p in &centred {
        let v = nalgebra::Vector3::from(*p);
        s += v * v.transpose() / n;
    }
    let eig = s.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let sd = |i: usize| eig.eigenvalues[order[i]].max(0.0).sqrt();
    let tol = 1e-6 * sd(0) + 1e-12;
    let planar = || {
        let axis = |i: usize| eig.eigenvectors.column(order[i]).into_owned();
        let (a0, a1) = (axis(0), axis(1));
        let proj = centred
            .iter()
            .map(|p| {
                let v = nalgebra::Vector3::from(*p);
                [v.dot(&a0), v.dot(&a1)]
            })
            .collect();
        (0.0, 2.0 * hull_area_2d(proj))
    };
    if sd(1) <= tol {
        return Ok((0.0, 0.0));
    }
    if sd(2) <= tol {
        return Ok(planar());
    }
    let pts: Vec<parry3d::math::Vector3> = centred
        .iter()
        .map(|p| parry3d::math::Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect();
    let Ok((verts, tris)) = parry3d::transformation::try_convex_hull(&pts) else {
        return Ok(planar());
    };
    let v = |i: u32| {
        let p = verts[i as usize];
        nalgebra::Vector3::new(p.x as f64, p.y as f64, p.z as f64)
    };
    let (mut vol, mut area) = (0.0f64, 0.0f64);
    for t in &tris {
        let (a, b, cc) = (v(t[0]), v(t[1]), v(t[2]));
        vol += a.dot(&b.cross(&cc)) / 6.0;
        area += (b - a).cross(&(cc - a)).norm() / 2.0;
    }
    Ok((vol.abs(), area))
}

/// E^c (Sec. 6.2.2.4), 49 named features `E1c`…`E49c`: `O^c(t_e) − O^c(t_s)`,
/// the O^c features of the object at rest after the push minus those before
/// it ([`crate::features3d::object_features_c`]). A part unavailable before
/// or after (NaN) gives NaN: its change is unknown. An error unless both
/// vectors are O^c (`O1c`…`O49c`).
///
/// ```
/// use afford_perception::effect::shape_change_features;
/// use afford_perception::features::FeatureVector;
/// let before = FeatureVector::thesis("O", "c", vec![0.0; 49]);
/// let mut v = vec![0.0; 49];
/// v[44] = -0.05; // O45c: top part centroid z after toppling
/// let ec = shape_change_features(&before, &FeatureVector::thesis("O", "c", v)).unwrap();
/// assert_eq!(ec.get("E45c"), Some(-0.05));
/// ```
pub fn shape_change_features(before: &FeatureVector, after: &FeatureVector) -> Result<FeatureVector> {
    let expected = FeatureVector::thesis("O", "c", vec![0.0; N_OC]);
    if before.names() != expected.names() || after.names() != expected.names() {
        return Err(PerceptionError::InvalidInput(
            "shape change features need O^c (O1c…O49c) before and after".into(),
        ));
    }
    after.difference(before, "E")
}

/// E^c from the segmented object clouds before and after the push
/// (table frame), with the given O^c settings (Sec. 6.2.2.4).
pub fn shape_change_from_clouds(
    before: &[[f32; 3]],
    after: &[[f32; 3]],
    params: &Features3dParams,
) -> Result<FeatureVector> {
    shape_change_features(
        &object_features_c_with(before, params)?,
        &object_features_c_with(after, params)?,
    )
}

/// The E^d window (Sec. 6.2.2.5, Alg. 7's refined window) as the pixel
/// rectangle `(x0, y0, width, height)` of the pixels whose centres lie
/// in `w`, clipped to a `width × height` image; `None` if fewer than
/// [`MIN_WINDOW_PIXELS`] per side remain or the window is not finite.
pub fn window_rect(w: &ImageWindow, width: u32, height: u32) -> Option<(u32, u32, u32, u32)> {
    let ok = w.centre.iter().chain(&w.half_size).all(|x| x.is_finite()) && w.half_size.iter().all(|h| *h >= 0.0);
    if !ok {
        return None;
    }
    let range = |c: f64, h: f64, n: u32| -> Option<(u32, u32)> {
        let a = (c - h).ceil().max(0.0);
        let b = (c + h).floor().min(n as f64 - 1.0);
        (b - a + 1.0 >= MIN_WINDOW_PIXELS as f64).then(|| (a as u32, (b - a) as u32 + 1))
    };
    let (x0, w_) = range(w.centre[0], w.half_size[0], width)?;
    let (y0, h_) = range(w.centre[1], w.half_size[1], height)?;
    Some((x0, y0, w_, h_))
}

fn rect_or_error(img: &RgbImage, w: &ImageWindow) -> Result<(u32, u32, u32, u32)> {
    window_rect(w, img.width(), img.height()).ok_or_else(|| {
        PerceptionError::InvalidInput(format!(
            "window {w:?} has fewer than {MIN_WINDOW_PIXELS} pixels per side inside the {}×{} image",
            img.width(),
            img.height()
        ))
    })
}

/// The E^d colour histogram of the window (Sec. 6.2.2.5, module docs): joint HSV,
/// 8 × 4 × 4 bins, index `(h·4 + s)·4 + v`, summing to 1. An error if the
/// window is not (enough) inside the image.
pub fn colour_histogram(img: &RgbImage, window: &ImageWindow) -> Result<Vec<f64>> {
    let (x0, y0, w, h) = rect_or_error(img, window)?;
    let mut hist = vec![0.0f64; HUE_BINS * SAT_BINS * VAL_BINS];
    let bin = |x: f64, n: usize| ((x * n as f64) as usize).min(n - 1);
    for y in y0..y0 + h {
        for x in x0..x0 + w {
            let [r, g, b] = img.get_pixel(x, y).0.map(|c| c as f64 / 255.0);
            let max = r.max(g).max(b);
            let min = r.min(g).min(b);
            let d = max - min;
            let s = if max > 0.0 { d / max } else { 0.0 };
            let hue = if d <= 0.0 {
                0.0
            } else if max == r {
                ((g - b) / d).rem_euclid(6.0) / 6.0
            } else if max == g {
                ((b - r) / d + 2.0) / 6.0
            } else {
                ((r - g) / d + 4.0) / 6.0
            };
            hist[(bin(hue, HUE_BINS) * SAT_BINS + bin(s, SAT_BINS)) * VAL_BINS + bin(max, VAL_BINS)] += 1.0;
        }
    }
    let n = (w * h) as f64;
    hist.iter_mut().for_each(|v| *v /= n);
    Ok(hist)
}

/// The E^d edge histogram of the window (Sec. 6.2.2.5, module docs): bin 0 "flat", bin
/// `1 + o·3 + m` for orientation bin o (of 8 over [0, π)) and magnitude
/// class m, summing to 1. An error if the window is not (enough) inside the image.
pub fn edge_histogram(img: &RgbImage, window: &ImageWindow) -> Result<Vec<f64>> {
    let (x0, y0, w, h) = rect_or_error(img, window)?;
    // One pixel of margin where the image has it, so the window's border
    // pixels get true gradients.
    let (mx0, my0) = (x0.saturating_sub(1), y0.saturating_sub(1));
    let mx1 = (x0 + w + 1).min(img.width());
    let my1 = (y0 + h + 1).min(img.height());
    let view = image::imageops::crop_imm(img, mx0, my0, mx1 - mx0, my1 - my0);
    let grey = image::imageops::grayscale(&*view);
    let gx = imageproc::gradients::horizontal_sobel(&grey);
    let gy = imageproc::gradients::vertical_sobel(&grey);
    let mut hist = vec![0.0f64; EDGE_BINS];
    for y in (y0 - my0)..(y0 - my0 + h) {
        for x in (x0 - mx0)..(x0 - mx0 + w) {
            let (a, b) = (gx.get_pixel(x, y).0[0] as f64, gy.get_pixel(x, y).0[0] as f64);
            let m = a.hypot(b);
            let i = if m < EDGE_MAGNITUDES[0] {
                0
            } else {
                let theta = b.atan2(a).rem_euclid(std::f64::consts::PI) / std::f64::consts::PI;
                let o = ((theta * EDGE_ORIENTATION_BINS as f64) as usize).min(EDGE_ORIENTATION_BINS - 1);
                let c = EDGE_MAGNITUDES.iter().rposition(|&t| m >= t).unwrap_or(0);
                1 + o * EDGE_MAGNITUDES.len() + c
            };
            hist[i] += 1.0;
        }
    }
    let n = (w * h) as f64;
    hist.iter_mut().for_each(|v| *v /= n);
    Ok(hist)
}

/// The E^d histogram difference (Sec. 6.2.2.5): half the L1 distance of two
/// histograms (total variation; in [0, 1] for normalised histograms). An
/// error if their lengths differ.
pub fn histogram_difference(a: &[f64], b: &[f64]) -> Result<f64> {
    if a.len() != b.len() {
        return Err(PerceptionError::InvalidInput(format!(
            "histograms of {} and {} bins",
            a.len(),
            b.len()
        )));
    }
    Ok(a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / 2.0)
}

/// E^d (Sec. 6.2.2.5, Katana rig), 3 named features `E1d`…`E3d`: the mean
/// colour-histogram difference, the mean edge-histogram difference between
/// consecutive tracked frames while the object is in motion, and their
/// product (module docs for the histograms and the motion test).
///
/// `frames[i]` is video frame `i` (RGB); each trajectory point's `frame`
/// indexes it and its `window` is the object's window. A trajectory whose
/// steps are all below the motion speed gives (0, 0, 0): no appearance
/// change while moving. Errors: a frame index out of range, no point with a
/// window, or motion but no pair with both windows inside the image.
///
/// ```
/// use afford_perception::effect::{appearance_features, EffectParams};
/// use afford_perception::trajectory::{ImageWindow, TrackPoint, Trajectory};
/// // A window over a static image while the object "moves": no change.
/// let img = image::RgbImage::from_fn(64, 48, |x, y| image::Rgb([(x * 4) as u8, (y * 5) as u8, 90]));
/// let window = Some(ImageWindow { centre: [32.0, 24.0], half_size: [10.0, 8.0] });
/// let points = (0..5)
///     .map(|i| TrackPoint { frame: i, t: i as f64 / 30.0, position: [0.01 * i as f64, 0.0, 0.0], window })
///     .collect();
/// let frames = vec![img; 5];
/// let ed = appearance_features(&frames, &Trajectory { points }, &EffectParams::default()).unwrap();
/// assert_eq!(ed.values(), [0.0, 0.0, 0.0]);
/// ```
pub fn appearance_features<F: Borrow<RgbImage>>(
    frames: &[F],
    traj: &Trajectory,
    params: &EffectParams,
) -> Result<FeatureVector> {
    check_trajectory(traj)?;
    params.validate()?;
    if let Some(p) = traj.points.iter().find(|p| p.frame >= frames.len()) {
        return Err(PerceptionError::InvalidInput(format!(
            "trajectory refers to video frame {} of {}",
            p.frame,
            frames.len()
        )));
    }
    if traj.points.iter().all(|p| p.window.is_none()) {
        return Err(PerceptionError::InvalidInput(
            "appearance change features need the tracked image windows".into(),
        ));
    }
    type Hists = Option<(Vec<f64>, Vec<f64>)>;
    let mut cache: Vec<Option<Hists>> = vec![None; traj.len()];
    let mut hists = |i: usize, p: &TrackPoint| -> Hists {
        cache[i]
            .get_or_insert_with(|| {
                let w = p.window?;
                let img: &RgbImage = frames[p.frame].borrow();
                window_rect(&w, img.width(), img.height())?;
                Some((colour_histogram(img, &w).ok()?, edge_histogram(img, &w).ok()?))
            })
            .clone()
    };
    let (mut moving, mut used, mut sc, mut se) = (0usize, 0usize, 0.0, 0.0);
    for i in 0..traj.len() - 1 {
        let (p, q) = (&traj.points[i], &traj.points[i + 1]);
        if norm(sub(q.position, p.position)) / (q.t - p.t) <= params.motion_speed {
            continue;
        }
        moving += 1;
        let (Some(a), Some(b)) = (hists(i, p), hists(i + 1, q)) else {
            continue;
        };
        sc += histogram_difference(&a.0, &b.0)?;
        se += histogram_difference(&a.1, &b.1)?;
        used += 1;
    }
    if moving == 0 {
        return Ok(FeatureVector::thesis("E", "d", vec![0.0; N_ED]));
    }
    if used == 0 {
        return Err(PerceptionError::FitFailed {
            what: "appearance change",
            reason: format!("the object moved in {moving} frame pairs but no pair has both windows inside the image"),
        });
    }
    let (c, e) = (sc / used as f64, se / used as f64);
    Ok(FeatureVector::thesis("E", "d", vec![c, e, c * e]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, speed: f64) -> Trajectory {
        Trajectory {
            points: (0..n)
                .map(|i| TrackPoint {
                    frame: i,
                    t: i as f64 * 0.1,
                    position: [speed * i as f64 * 0.1, 0.0, 0.0],
                    window: None,
                })
                .collect(),
        }
    }

    #[test]
    fn bad_trajectories_are_typed_errors() {
        assert!(matches!(
            motion_features_a(&line(1, 0.1)),
            Err(PerceptionError::TooFewPoints { .. })
        ));
        let mut t = line(5, 0.1);
        t.points[3].t = t.points[2].t;
        assert!(matches!(motion_features_a(&t), Err(PerceptionError::InvalidInput(_))));
        let mut t = line(5, 0.1);
        t.points[1].position[2] = f64::NAN;
        assert!(motion_features_b(&t, &EffectParams::default()).is_err());
        let bad = EffectParams { motion_speed: -1.0 };
        assert!(motion_features_b(&line(5, 0.1), &bad).is_err());
    }

    #[test]
    fn end_weighted_mean_favours_the_end() {
        let eb = motion_features_b(&line(11, 0.1), &EffectParams::default()).unwrap();
        // Distances 0.01·i, i = 0…10: mean 0.05; weights i + 1: 0.01·Σ(i+1)i / Σ(i+1) = 0.01·440/66.
        assert!((eb.get("E14b").unwrap() - 0.05).abs() < 1e-12);
        assert!((eb.get("E16b").unwrap() - 0.01 * 440.0 / 66.0).abs() < 1e-12);
    }

    #[test]
    fn planar_hull_area_is_twice_the_polygon() {
        let tri = [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.2, 0.2, 1.0]];
        let (v, a) = hull_volume_area(&tri).unwrap();
        assert_eq!(v, 0.0);
        assert!((a - 1.0).abs() < 1e-12);
        assert_eq!(hull_volume_area(&[[1.0, 2.0, 3.0]; 10]).unwrap(), (0.0, 0.0));
    }

    #[test]
    fn histograms_sum_to_one_and_windows_clip() {
        let img = RgbImage::from_fn(20, 10, |x, y| image::Rgb([(x * 12) as u8, (y * 25) as u8, 7]));
        let w = ImageWindow {
            centre: [18.0, 2.0],
            half_size: [5.0, 5.0],
        };
        assert_eq!(window_rect(&w, 20, 10), Some((13, 0, 7, 8)));
        for h in [colour_histogram(&img, &w).unwrap(), edge_histogram(&img, &w).unwrap()] {
            assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        let out = ImageWindow {
            centre: [40.0, 2.0],
            half_size: [5.0, 5.0],
        };
        assert!(window_rect(&out, 20, 10).is_none());
        assert!(colour_histogram(&img, &out).is_err());
        assert!(histogram_difference(&[0.5, 0.5], &[1.0]).is_err());
        assert_eq!(histogram_difference(&[1.0, 0.0], &[0.0, 1.0]).unwrap(), 1.0);
    }
}
