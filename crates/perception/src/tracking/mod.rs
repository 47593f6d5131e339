//! Object tracking during a push (thesis Sec. 6.2.2.1, "Tracking Object
//! Motion", Alg. 7) from sensor data only.
//!
//! * Colour video (Katana/Flea rig): [`track_colour`] — a colour-histogram
//!   particle filter with background subtraction against the pre-learned
//!   background image ([`particle`]), followed by the tracking refinement of
//!   Alg. 7 ([`refine`]): a window of size θ around every particle-filter
//!   estimate, colour-histogram back-projection of the object model inside
//!   it and a convolution of the back-projection with the object's shape.
//!   Image positions become table-frame positions by intersecting the camera
//!   ray through the refined centre with the horizontal plane at the
//!   object's centroid height ([`pixel_to_table`]).
//!   With the start position from the pre-push depth segmentation
//!   ([`ObjectPrior`]) the positions are anchored there, which removes the
//!   perspective bias of a silhouette's centre.
//! * RGB-D video (KUKA/Kinect rig): [`track_cloud`] — the pre-push object
//!   point cloud registered to every frame's cloud after table removal
//!   (trimmed, Huber-weighted point-to-plane ICP over the 6-DoF pose from a
//!   constant-velocity prediction, [`cloud_tracker`]), which also gives the
//!   object's orientation per frame.
//!
//! Both give a [`Trajectory`](crate::trajectory::Trajectory) of the object's
//! centroid in the table frame (metres) with the object's image window per
//! frame, which [`crate::contact::detect_contact`] takes, and fail with
//! [`PerceptionError::NoObject`] naming the frame when the object is lost.
//! The colour tracker is stochastic and seeded
//! ([`particle::ParticleParams::seed`]; same seed, same trajectory); the
//! RGB-D tracker is deterministic.
//!
//! Measured on 70 simulated trials of all 18 catalogue objects (five seeds
//! per Katana object, three per KUKA object; `tests/it/tracking.rs`, `sweep`):
//! centroid RMSE 1.4–4.4 mm (mean 2.5 mm), final error ≤ 5.9 mm.
//!
//! ## Readings of Alg. 7
//!
//! * `S = X − B` (line 7) is the *background-subtracted image*: the pixels of
//!   `X` whose HSV difference from `B` exceeds a threshold, the others
//!   removed. The object model `M` (line 12) is the colour histogram of the
//!   largest blob of the first frame; back-projection (line 14) is Swain &
//!   Ballard's ratio-histogram back-projection (the thesis's ref. 175) over the
//!   foreground pixels of the window.
//! * Line 8 keeps the one HSV channel whose thresholded area is largest
//!   ([`foreground::ChannelRule::LargestArea`]). A two-coloured object can
//!   differ from the table in different channels — the green tea box's
//!   white label in saturation and value, its green in hue and value — and
//!   one channel then finds only part of it (1091 of its 1688 pixels, in
//!   our measurement), so the default takes a pixel that any channel finds
//!   ([`foreground::ChannelRule::Any`]); the literal rule is a setting.
//! * Line 7 on a real camera's frames: two changes that are not the
//!   object's make `X − B` foreground where Alg. 7 as printed is applied to
//!   noisy, shadowed frames (the thesis found plain background subtraction
//!   insufficient on the real rig, Sec. 6.2.2.1). The arm's cast shadow
//!   sweeping the table and the object is removed by Cucchiara et al.'s HSV
//!   shadow test ([`foreground::ShadowParams`]); and the saturation of a
//!   dark pixel (the arm, a shadowed surface), the ratio of two small noisy
//!   numbers, is compared weighted by value
//!   ([`foreground::SaturationDifference::ValueWeighted`]). Both are on by
//!   default; [`foreground::ForegroundParams::as_printed`] is Alg. 7 alone.
//! * Fig. 6.11 shows the back-projection convolved before the object is
//!   localised; the convolution kernel here is the first frame's object
//!   blob (also turned a step either way from the last frame's turn, for an
//!   object that yaws as it is pushed), and background pixels count against
//!   a position (they score `−background_penalty`), so a kernel position is
//!   pinned by the object's edges against the table rather than drawn
//!   towards an occluding arm. The peak is found to sub-pixel precision.

pub mod cloud_tracker;
mod codes;
pub mod colour;
pub mod foreground;
pub mod histogram;
pub mod hsv;
pub mod particle;
pub mod refine;

pub use cloud_tracker::{track_cloud, CloudTrackParams, CloudTracking, DepthFrame, Pose};
pub use colour::{track_colour, ColourFrame, ColourTrackParams, ColourTracking, ObjectModel};

use image::RgbImage;

use crate::cloud::{Intrinsics, Rigid};
use crate::error::{PerceptionError, Result};
use crate::plane::Plane;

/// The table plane of the table frame, `z = 0` (the rig's calibration).
pub const TABLE_PLANE: Plane = Plane {
    normal: [0.0, 0.0, 1.0],
    offset: 0.0,
};

/// The camera ray through pixel `(u, v)` intersected with the plane parallel
/// to `table` at `height` metres above it (Sec. 6.2.2.1: image positions of
/// the tracked object to the table frame). `None` if the ray is parallel to
/// the plane or meets it behind the camera.
pub fn pixel_to_table(
    pixel: [f64; 2],
    k: &Intrinsics,
    camera_to_table: &Rigid,
    table: &Plane,
    height: f64,
) -> Option<[f64; 3]> {
    let m = &camera_to_table.0;
    let d = [
        (pixel[0] - k.cx as f64) / k.fx as f64,
        (pixel[1] - k.cy as f64) / k.fy as f64,
        1.0,
    ];
    let mut dir = [0.0f64; 3];
    let mut origin = [0.0f64; 3];
    for r in 0..3 {
        dir[r] = (0..3).map(|c| m[r][c] as f64 * d[c]).sum();
        origin[r] = m[r][3] as f64;
    }
    let n = table.normal;
    let denom: f64 = (0..3).map(|i| n[i] * dir[i]).sum();
    if denom.abs() < 1e-12 {
        return None;
    }
    let lambda = (table.offset + height - (0..3).map(|i| n[i] * origin[i]).sum::<f64>()) / denom;
    (lambda > 0.0 && lambda.is_finite()).then(|| [0, 1, 2].map(|i| origin[i] + lambda * dir[i]))
}

/// Projects a table-frame point into the image (`None` behind the camera).
pub fn table_to_pixel(p: [f64; 3], k: &Intrinsics, camera_to_table: &Rigid) -> Option<[f64; 2]> {
    let q = camera_to_table.inverse().apply(p.map(|x| x as f32));
    k.project(q).map(|(u, v)| [u as f64, v as f64])
}

/// The object's centroid height above the table from its segmented pre-push
/// point cloud (table frame, e.g. the output of the Alg. 6 segmentation): half
/// the height of its top, the 95th percentile of the points' heights above
/// `table`. Exact for a box, cylinder or ball resting on the table, whose
/// centroid lies halfway up; a depth camera sees the top of such an object
/// but not its centre, so the mean height of the points would be biased up.
pub fn centroid_height(points: &[[f32; 3]], table: &Plane) -> Result<f64> {
    if points.len() < 10 {
        return Err(PerceptionError::TooFewPoints {
            what: "object centroid height",
            needed: 10,
            got: points.len(),
        });
    }
    let mut h: Vec<f64> = points
        .iter()
        .map(|p| table.distance(*p))
        .filter(|h| h.is_finite())
        .collect();
    if h.len() < 10 {
        return Err(PerceptionError::TooFewPoints {
            what: "object centroid height (finite points)",
            needed: 10,
            got: h.len(),
        });
    }
    h.sort_by(f64::total_cmp);
    let top = h[((h.len() - 1) as f64 * 0.95).round() as usize];
    if top <= 0.0 {
        return Err(PerceptionError::InvalidInput(format!(
            "the object's points are not above the table (top {top:.4} m)"
        )));
    }
    Ok(0.5 * top)
}

/// What the pre-push depth segmentation (Alg. 6) tells a tracker about the
/// object before the push, in the table frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectPrior {
    /// The object's centroid height above the table (m): the colour tracker
    /// takes image positions to the table frame on the horizontal plane at
    /// this height (Sec. 6.2.2.1).
    pub centroid_height: f64,
    /// The object's centroid `(x, y)` (m) when the video starts, if known.
    /// Given, the colour tracker reports the first frame there and later
    /// frames displaced by the motion of the ray's intersection with the
    /// plane; this removes the perspective bias of a silhouette's centre
    /// (up to 1.2 cm for a 21 cm book seen at 45° from 0.9 m, measured in
    /// `tests/it/tracking.rs`). `None`: the intersection itself is reported.
    pub start_xy: Option<[f64; 2]>,
}

impl ObjectPrior {
    /// The prior of a segmented object cloud (table frame) seen from above
    /// (the Katana rig's Bumblebee): [`centroid_height`] and the mean `(x, y)`
    /// of the points.
    pub fn from_top_view_cloud(points: &[[f32; 3]], table: &Plane) -> Result<Self> {
        let centroid_height = centroid_height(points, table)?;
        let c = crate::cloud::centroid(points).ok_or(PerceptionError::TooFewPoints {
            what: "object prior",
            needed: 1,
            got: 0,
        })?;
        Ok(ObjectPrior {
            centroid_height,
            start_xy: Some([c[0] as f64, c[1] as f64]),
        })
    }

    /// Checks the fields.
    pub fn validate(&self) -> Result<()> {
        if !(self.centroid_height.is_finite() && self.centroid_height >= 0.0) {
            return Err(PerceptionError::InvalidInput(format!(
                "ObjectPrior::centroid_height must be finite and ≥ 0, got {}",
                self.centroid_height
            )));
        }
        if self.start_xy.is_some_and(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(PerceptionError::InvalidInput(format!(
                "ObjectPrior::start_xy must be finite, got {:?}",
                self.start_xy
            )));
        }
        Ok(())
    }
}

/// Resamples an image taken with intrinsics `from` to the intrinsics `to` of
/// the same camera pose (bilinear), e.g. the pre-learned background image at
/// the video's resolution. A 2× reduction averages 2×2 blocks.
pub fn resample_image(img: &RgbImage, from: &Intrinsics, to: &Intrinsics) -> Result<RgbImage> {
    from.validate()?;
    to.validate()?;
    if img.width() != from.width || img.height() != from.height {
        return Err(PerceptionError::InvalidInput(format!(
            "image is {}×{} but its intrinsics are for {}×{}",
            img.width(),
            img.height(),
            from.width,
            from.height
        )));
    }
    let (w, h) = (img.width() as i64, img.height() as i64);
    let raw = img.as_raw();
    let mut out = RgbImage::new(to.width, to.height);
    let sx = from.fx as f64 / to.fx as f64;
    let sy = from.fy as f64 / to.fy as f64;
    for v in 0..to.height {
        let y = from.cy as f64 + (v as f64 - to.cy as f64) * sy;
        let y = y.clamp(0.0, (h - 1) as f64);
        let y0 = (y.floor() as i64).min(h - 1);
        let y1 = (y0 + 1).min(h - 1);
        let fy = y - y0 as f64;
        for u in 0..to.width {
            let x = from.cx as f64 + (u as f64 - to.cx as f64) * sx;
            let x = x.clamp(0.0, (w - 1) as f64);
            let x0 = (x.floor() as i64).min(w - 1);
            let x1 = (x0 + 1).min(w - 1);
            let fx = x - x0 as f64;
            let px = |xx: i64, yy: i64, c: usize| raw[((yy * w + xx) * 3) as usize + c] as f64;
            let mut p = [0u8; 3];
            for (c, o) in p.iter_mut().enumerate() {
                let top = px(x0, y0, c) * (1.0 - fx) + px(x1, y0, c) * fx;
                let bot = px(x0, y1, c) * (1.0 - fx) + px(x1, y1, c) * fx;
                *o = (top * (1.0 - fy) + bot * fy).round().clamp(0.0, 255.0) as u8;
            }
            out.put_pixel(u, v, image::Rgb(p));
        }
    }
    Ok(out)
}

/// Standard normal deviate by Box–Muller from a seeded generator.
pub(crate) fn normal(rng: &mut impl rand::Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics {
            width: 64,
            height: 48,
            fx: 50.0,
            fy: 50.0,
            cx: 31.5,
            cy: 23.5,
        }
    }

    /// Camera 1 m above the table looking straight down.
    fn down() -> Rigid {
        Rigid([
            [1.0, 0.0, 0.0, 0.2],
            [0.0, -1.0, 0.0, 0.1],
            [0.0, 0.0, -1.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
        ])
    }

    #[test]
    fn pixel_ray_meets_the_plane_and_projects_back() {
        let p = pixel_to_table([41.5, 23.5], &k(), &down(), &TABLE_PLANE, 0.2).unwrap();
        assert!(
            (p[0] - 0.36).abs() < 1e-6 && (p[1] - 0.1).abs() < 1e-6 && (p[2] - 0.2).abs() < 1e-6,
            "{p:?}"
        );
        let q = table_to_pixel(p, &k(), &down()).unwrap();
        assert!((q[0] - 41.5).abs() < 1e-3 && (q[1] - 23.5).abs() < 1e-3);
        assert!(pixel_to_table([41.5, 23.5], &k(), &down(), &TABLE_PLANE, 2.0).is_none());
    }

    #[test]
    fn centroid_height_is_half_the_top() {
        let pts: Vec<[f32; 3]> = (0..100).map(|i| [0.0, 0.0, if i < 80 { 0.06 } else { 0.03 }]).collect();
        assert!((centroid_height(&pts, &TABLE_PLANE).unwrap() - 0.03).abs() < 1e-6);
        assert!(centroid_height(&pts[..3], &TABLE_PLANE).is_err());
    }

    #[test]
    fn halving_resample_averages_blocks() {
        let big = Intrinsics {
            width: 4,
            height: 2,
            fx: 10.0,
            fy: 10.0,
            cx: 1.5,
            cy: 0.5,
        };
        let small = Intrinsics {
            width: 2,
            height: 1,
            fx: 5.0,
            fy: 5.0,
            cx: 0.5,
            cy: 0.0,
        };
        let img = RgbImage::from_fn(4, 2, |x, y| image::Rgb([(x * 10 + y * 100) as u8, 0, 0]));
        let r = resample_image(&img, &big, &small).unwrap();
        assert_eq!(r.get_pixel(0, 0).0[0], 55);
        assert_eq!(r.get_pixel(1, 0).0[0], 75);
        assert!(resample_image(&img, &small, &big).is_err());
    }
}
