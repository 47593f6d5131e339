//! The colour-video tracker of the Katana/Flea rig (Sec. 6.2.2.1): the
//! object found by background subtraction in the first frame (Alg. 7,
//! lines 6–12), followed by the particle filter ([`super::particle`]) and
//! refined in every frame (Alg. 7, lines 4–5 and 14–15, [`super::refine`]);
//! the refined image centres are taken to the table frame on the
//! horizontal plane at the object's centroid height.

use image::RgbImage;

use super::codes::FrameCodes;
use super::foreground::{foreground, largest_blob, Blob, ChannelRule, ForegroundParams, Rect};
use super::histogram::{ColourBins, ColourHistogram};
use super::hsv::HsvImage;
use super::particle::{Ellipse, ParticleEstimate, ParticleFilter, ParticleParams};
use super::refine::{refine, shape_kernels, RefineParams, ShapeKernel};
use super::{pixel_to_table, ObjectPrior, TABLE_PLANE};
use crate::cloud::{Intrinsics, Rigid};
use crate::error::{PerceptionError, Result};
use crate::plane::Plane;
use crate::trajectory::{TrackPoint, Trajectory};

/// One colour video frame.
#[derive(Clone, Copy, Debug)]
pub struct ColourFrame<'a> {
    /// Time of the frame (s since the trial started).
    pub t: f64,
    /// The 8-bit RGB image.
    pub image: &'a RgbImage,
}

/// Settings of [`track_colour`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourTrackParams {
    /// Background subtraction (Alg. 7, lines 7–9). `rule` applies to the
    /// first frame's object detection (see the module notes on line 8);
    /// later frames use [`ChannelRule::Any`] per pixel.
    pub foreground: ForegroundParams,
    /// Colour histogram layout.
    pub bins: ColourBins,
    /// The particle filter (its `seed` makes the tracker reproducible).
    pub particle: ParticleParams,
    /// The refinement of Alg. 7.
    pub refine: RefineParams,
    /// The first frame's largest blob must have at least this many pixels.
    pub min_object_area: usize,
    /// The table plane in the table frame.
    pub table: Plane,
}

impl Default for ColourTrackParams {
    fn default() -> Self {
        ColourTrackParams {
            foreground: ForegroundParams::default(),
            bins: ColourBins::default(),
            particle: ParticleParams::default(),
            refine: RefineParams::default(),
            min_object_area: 30,
            table: TABLE_PLANE,
        }
    }
}

/// The object model of Alg. 7, line 12.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectModel {
    /// The first frame's largest foreground blob.
    pub blob: Blob,
    /// Its colour histogram (counts; Alg. 7's `M`).
    pub histogram: ColourHistogram,
    /// Its shape, the convolution kernels of the refinement: the blob
    /// turned by `−max_rotation … +max_rotation`, unturned in the middle.
    pub kernels: Vec<ShapeKernel>,
}

/// What [`track_colour`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct ColourTracking {
    /// The refined trajectory `T'` of Alg. 7 in the table frame, with the
    /// refined image windows.
    pub trajectory: Trajectory,
    /// The particle filter's trajectory `T` (Alg. 7's input), one per frame.
    pub particle_trajectory: Vec<ParticleEstimate>,
    /// The object model from the first frame.
    pub model: ObjectModel,
}

/// Tracks the object through a colour video (Sec. 6.2.2.1, Alg. 7).
///
/// * `background`: the pre-learned background image (empty table, arm at
///   the push start) at the video's resolution (see
///   [`super::resample_image`]);
/// * `k`, `camera_to_table`: the video camera's intrinsics and extrinsics;
/// * `prior`: the object's centroid height above the table (m) and, if
///   known, its start position, from the pre-push depth segmentation
///   ([`ObjectPrior::from_top_view_cloud`]); the image positions are taken
///   to the table frame on the horizontal plane at that height (and
///   anchored at the start position, see [`ObjectPrior::start_xy`]).
///
/// The first frame must show the object at rest with the arm where the
/// background has it. Fails with [`PerceptionError::NoObject`] naming the
/// frame when the object is not found or is lost, and with
/// [`PerceptionError::InvalidInput`] naming the argument for bad input.
pub fn track_colour(
    frames: &[ColourFrame<'_>],
    background: &RgbImage,
    k: &Intrinsics,
    camera_to_table: &Rigid,
    prior: &ObjectPrior,
    params: &ColourTrackParams,
) -> Result<ColourTracking> {
    params.foreground.validate()?;
    params.bins.validate()?;
    params.particle.validate()?;
    params.refine.validate()?;
    k.validate()?;
    if params.bins.len() >= 255 {
        return Err(PerceptionError::InvalidInput(format!(
            "ColourTrackParams::bins has {} bins; at most 254 are supported",
            params.bins.len()
        )));
    }
    prior.validate()?;
    let centroid_height = prior.centroid_height;
    let Some(first) = frames.first() else {
        return Err(PerceptionError::InvalidInput("frames: the video has no frames".into()));
    };
    let (w, h) = (k.width, k.height);
    if background.width() != w || background.height() != h {
        return Err(PerceptionError::InvalidInput(format!(
            "background is {}×{} but the intrinsics are for {w}×{h}",
            background.width(),
            background.height()
        )));
    }
    for (i, f) in frames.iter().enumerate() {
        if f.image.width() != w || f.image.height() != h {
            return Err(PerceptionError::InvalidInput(format!(
                "frames[{i}] is {}×{} but the intrinsics are for {w}×{h}",
                f.image.width(),
                f.image.height()
            )));
        }
        if !f.t.is_finite() || (i > 0 && f.t < frames[i - 1].t) {
            return Err(PerceptionError::InvalidInput(format!(
                "frames[{i}].t = {} is not finite and non-decreasing",
                f.t
            )));
        }
    }
    // Alg. 7, line 1.
    let bg = HsvImage::from_rgb(background);
    // Alg. 7, lines 6–12: the object model from the first frame.
    let model = {
        let x0 = HsvImage::from_rgb(first.image);
        let mask = foreground(&x0, &bg, Rect::full(w, h), &params.foreground)?;
        let blob = largest_blob(&mask).ok_or_else(|| PerceptionError::NoObject {
            reason: "colour tracker: no foreground in frame 0 (background subtraction)".into(),
        })?;
        if blob.area < params.min_object_area {
            return Err(PerceptionError::NoObject {
                reason: format!(
                    "colour tracker: the largest foreground blob of frame 0 has {} pixels < min_object_area {}",
                    blob.area, params.min_object_area
                ),
            });
        }
        let bins = params.bins;
        let histogram =
            ColourHistogram::from_bins(bins.len(), blob.pixels.iter().map(|&[u, v]| bins.bin(x0.get(u, v))));
        let kernels = shape_kernels(&blob, &params.refine);
        ObjectModel {
            blob,
            histogram,
            kernels,
        }
    };
    let model_norm = model.histogram.normalised();
    // The moment-equivalent axis-aligned ellipse of the blob.
    let half_axes = {
        let b = &model.blob;
        let n = b.area as f64;
        let (mut su, mut sv) = (0.0, 0.0);
        for &[u, v] in &b.pixels {
            su += (u as f64 - b.centroid[0]).powi(2);
            sv += (v as f64 - b.centroid[1]).powi(2);
        }
        [2.0 * (su / n).sqrt(), 2.0 * (sv / n).sqrt()]
    };
    let mut pf = ParticleFilter::new(
        model.blob.centroid,
        Ellipse::new(half_axes, params.particle.max_samples),
        params.bins.len(),
        params.particle,
    );
    let fg = ForegroundParams {
        rule: ChannelRule::Any,
        ..params.foreground
    };
    let mut codes = FrameCodes::new(first.image, &bg, params.bins, &fg);
    let mut points = Vec::with_capacity(frames.len());
    let mut particle = Vec::with_capacity(frames.len());
    let mut origin: Option<[f64; 2]> = None;
    let mut turn = model.kernels.len() / 2;
    for (i, f) in frames.iter().enumerate() {
        codes.reset(f.image);
        let est = pf.step(&mut codes, &model_norm, i)?;
        // The last frame's turn of the shape (and its neighbours).
        let r = refine(
            &mut codes,
            &model.histogram,
            &model.kernels,
            turn,
            est.position,
            &params.refine,
            i,
        )?;
        turn = r.kernel;
        let position = pixel_to_table(r.centre, k, camera_to_table, &params.table, centroid_height).ok_or_else(|| {
            PerceptionError::NoObject {
                reason: format!(
                    "colour tracker: the camera ray through {:?} at frame {i} does not meet the plane {centroid_height} m above the table",
                    r.centre
                ),
            }
        })?;
        let position = match prior.start_xy {
            None => position,
            Some(xy) => {
                let o = *origin.get_or_insert([position[0] - xy[0], position[1] - xy[1]]);
                [position[0] - o[0], position[1] - o[1], position[2]]
            }
        };
        points.push(TrackPoint {
            frame: i,
            t: f.t,
            position,
            window: Some(r.window),
        });
        particle.push(est);
    }
    Ok(ColourTracking {
        trajectory: Trajectory { points },
        particle_trajectory: particle,
        model,
    })
}
