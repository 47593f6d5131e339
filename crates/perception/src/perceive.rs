//! All perception of one recorded push trial (Sec. 6.2): from the sensor
//! data of a [`TrialFolder`] to the object features the input view learns
//! from and the effect features of the output view.
//!
//! The rig is recognised from the recorded cameras:
//!
//! * **Katana/Camera** (Sec. 6.1.1): a stereo camera with greyscale
//!   intensity and depth in `before/`, a colour video camera. Object
//!   features O^a (2-D shape of the Alg. 6 mask) and O^b (3-D shape of the
//!   segmented cloud); the colour video is tracked (Alg. 7), contact found by
//!   the explosion-of-movement test, and the effect features are E^a (motion
//!   from contact on) and E^d (appearance change).
//! * **KUKA/Kinect** (Sec. 6.1.2): an RGB-D camera with colour and depth in
//!   `before/` and `after/` and an RGB-D video. Object features O^c; the
//!   object cloud is tracked through the depth video, contact found by the
//!   explosion-of-movement test on the colour video (a depth-change test
//!   can be added, [`crate::contact::ContactParams::depth_change`]) or,
//!   when it finds none, at the tracked object's motion onset
//!   ([`crate::contact::ContactParams::motion_onset`], either rig), and
//!   the effect features are
//!   E^b (3-D motion from contact on) and E^c (O^c after − O^c before). The
//!   `after/` frame is segmented expecting the object where the tracker left
//!   it ([`PerceiveParams::after_from_tracker`]): the hand may still touch
//!   it there.

use image::{GrayImage, RgbImage};

use crate::contact::{detect_contact, detect_contact_rgbd, ContactParams, Reference};
use crate::effect::{appearance_features, motion_features_a, motion_features_b, shape_change_features, EffectParams};
use crate::error::{PerceptionError, Result};
use crate::features::FeatureVector;
use crate::features3d::{object_features_b_with, object_features_c_with, Features3dParams};
use crate::graphcut::ImageRef;
use crate::recording::{Recording, Stage, Video};
use crate::segment::{segment_expecting, Frame, SegmentParams, Segmentation};
use crate::shape2d::{shape2d, BinaryMask, SHAPE2D_NAMES};
use crate::tracking::{
    resample_image, track_cloud, track_colour, CloudTrackParams, ColourFrame, ColourTrackParams, DepthFrame,
    ObjectPrior,
};
use crate::trajectory::{ImageWindow, Trajectory};
use crate::trial_folder::{Still, TrialFolder};

/// The two rigs of the thesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rig {
    /// Katana 6M with the Bumblebee stereo and Flea colour cameras.
    Katana,
    /// KUKA LWR with the Kinect.
    Kuka,
}

/// Settings of [`perceive_trial`]; every stochastic step is seeded from here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerceiveParams {
    /// Segmentation on the Katana rig.
    pub katana_segmentation: SegmentParams,
    /// Segmentation on the KUKA rig.
    pub kuka_segmentation: SegmentParams,
    /// The colour tracker (Katana).
    pub colour_tracking: ColourTrackParams,
    /// The depth tracker (KUKA).
    pub cloud_tracking: CloudTrackParams,
    /// Contact detection.
    pub contact: ContactParams,
    /// Effect features.
    pub effect: EffectParams,
    /// The 3-D shape features O^b (Katana) and O^c (KUKA, before and after
    /// the push, so E^c too).
    pub features3d: Features3dParams,
    /// KUKA: segment the after-push frame expecting the object where the
    /// depth tracker left it ([`crate::segment::segment_expecting`] with
    /// the tracked model at the last frame's pose), so that an object the
    /// hand still touches is told from the arm. `false`: the after frame is
    /// segmented as the before frame. Default `true`.
    pub after_from_tracker: bool,
}

impl Default for PerceiveParams {
    fn default() -> Self {
        PerceiveParams {
            katana_segmentation: SegmentParams::katana(),
            kuka_segmentation: SegmentParams::kuka(),
            colour_tracking: ColourTrackParams::default(),
            cloud_tracking: CloudTrackParams::default(),
            contact: ContactParams::default(),
            effect: EffectParams::default(),
            features3d: Features3dParams::default(),
            after_from_tracker: true,
        }
    }
}

/// What perception found in one trial.
#[derive(Debug, Clone)]
pub struct TrialPerception {
    /// The rig recognised from the cameras.
    pub rig: Rig,
    /// The depth camera segmented (`bumblebee`, `kinect`, …).
    pub camera: String,
    /// The pre-push segmentation (Alg. 6).
    pub before: Segmentation,
    /// The post-push segmentation (KUKA only).
    pub after: Option<Segmentation>,
    /// The tracked trajectory over the whole video.
    pub trajectory: Trajectory,
    /// The depth tracker's orientation per tracked frame (KUKA only): the
    /// rotation since the pre-push model, a unit quaternion `[x, y, z, w]`
    /// ([`crate::tracking::Pose::orientation`]).
    pub orientations: Option<Vec<[f64; 4]>>,
    /// The video frame of the first arm–object contact.
    pub contact_frame: usize,
    /// The input-view features: O^a + O^b (Katana) or O^c (KUKA).
    pub object_features: FeatureVector,
    /// The output-view features: E^a + E^d (Katana) or E^b + E^c (KUKA).
    pub effect_features: FeatureVector,
}

fn segment_still(
    still: &Still,
    background: Option<&Still>,
    field_of_view: Option<&BinaryMask>,
    params: &SegmentParams,
    expected: &[[f32; 3]],
) -> Result<Segmentation> {
    let depth = still
        .depth
        .as_ref()
        .ok_or_else(|| PerceptionError::InvalidInput(format!("camera `{}` recorded no depth", still.camera.name)))?;
    let image = match (&still.intensity, &still.colour) {
        (Some(g), _) => Some(ImageRef::Gray(g)),
        (None, Some(c)) => Some(ImageRef::Rgb(c)),
        _ => None,
    };
    let background_image = background.and_then(|b| match (&b.intensity, &b.colour) {
        (Some(g), _) => Some(ImageRef::Gray(g)),
        (None, Some(c)) => Some(ImageRef::Rgb(c)),
        _ => None,
    });
    segment_expecting(
        &Frame {
            depth,
            intrinsics: &still.camera.intrinsics,
            camera_to_table: &still.camera.camera_to_world,
            image,
            field_of_view,
            background: background.and_then(|b| b.depth.as_ref()),
            background_image,
        },
        params,
        expected,
    )
}

/// The depth camera of `before/`: the one camera there that recorded depth.
fn depth_camera(rec: &Recording) -> Result<&Still> {
    let with_depth: Vec<&Still> = rec.before.iter().filter(|s| s.depth.is_some()).collect();
    match with_depth.as_slice() {
        [still] => Ok(still),
        [] => Err(PerceptionError::InvalidInput(format!(
            "{}: no depth image in sensors/before/",
            rec.name
        ))),
        _ => Err(PerceptionError::InvalidInput(format!(
            "{}: more than one depth camera in sensors/before/ ({})",
            rec.name,
            with_depth
                .iter()
                .map(|s| s.camera.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

fn windows_of(traj: &Trajectory, what: &str) -> Result<Vec<ImageWindow>> {
    traj.points
        .iter()
        .map(|p| {
            p.window.ok_or_else(|| PerceptionError::NoObject {
                reason: format!("{what}: frame {} has no image window", p.frame),
            })
        })
        .collect()
}

/// Runs all perception of the trial in `folder`: [`perceive_recording`] of
/// what [`TrialFolder::load`] reads.
///
/// Fails with a typed error saying what went wrong: no object found, the
/// object lost by the tracker (naming the frame), no contact detected, too
/// few points for a fit, or a malformed file (naming it).
pub fn perceive_trial(folder: &TrialFolder, params: &PerceiveParams) -> Result<TrialPerception> {
    perceive_recording(&folder.load()?, params)
}

/// Runs all perception of one trial's sensor data, held in memory.
///
/// Fails as [`perceive_trial`] does.
///
/// Images of cameras with lens distortion are first remapped to their ideal
/// pinhole ([`crate::undistort::undistort_recording`]).
pub fn perceive_recording(rec: &Recording, params: &PerceiveParams) -> Result<TrialPerception> {
    // The depth camera's field of view, from its recorded (distorted) model.
    let field_of_view = depth_camera(rec)
        .ok()
        .and_then(|s| crate::undistort::field_of_view(&s.camera));
    let undistorted;
    let rec = if crate::undistort::has_distortion(rec) {
        undistorted = crate::undistort::undistort_recording(rec);
        &undistorted
    } else {
        rec
    };
    let still = depth_camera(rec)?;
    let rig = if still.intensity.is_some() {
        Rig::Katana
    } else {
        Rig::Kuka
    };
    let seg_params = match rig {
        Rig::Katana => params.katana_segmentation,
        Rig::Kuka => params.kuka_segmentation,
    };
    // The same camera's frame of the empty scene, when the recording has it.
    let background_still = rec.still(Stage::Background, &still.camera.name).ok();
    let before = segment_still(still, background_still, field_of_view.as_ref(), &seg_params, &[])?;
    let Some(Video {
        camera: video_cam,
        frames,
    }) = &rec.video
    else {
        return Err(PerceptionError::InvalidInput(format!(
            "{}: no video (sensors/video/frames.csv) to take effect features from",
            rec.name
        )));
    };
    let colour: Vec<&RgbImage> = frames
        .iter()
        .map(|f| {
            f.colour
                .as_ref()
                .ok_or_else(|| PerceptionError::InvalidInput(format!("video frame {} has no colour image", f.index)))
        })
        .collect::<Result<_>>()?;
    let k = video_cam.intrinsics;
    let plane = before.plane;
    match rig {
        Rig::Katana => {
            let bg_name = video_cam.name.trim_start_matches("video_").to_string();
            let bg = rec.still(Stage::Background, &bg_name)?;
            let bg_img = bg.colour.as_ref().ok_or_else(|| {
                PerceptionError::InvalidInput(format!("background of camera `{bg_name}` has no colour image"))
            })?;
            let background = resample_image(bg_img, &bg.camera.intrinsics, &k)?;
            let prior = ObjectPrior::from_top_view_cloud(&before.object.points, &plane)?;
            let cf: Vec<ColourFrame<'_>> = frames
                .iter()
                .zip(&colour)
                .map(|(f, &image)| ColourFrame { t: f.t, image })
                .collect();
            let tracking = track_colour(
                &cf,
                &background,
                &k,
                &video_cam.camera_to_world,
                &prior,
                &params.colour_tracking,
            )?;
            let trajectory = tracking.trajectory;
            let windows = windows_of(&trajectory, "colour tracker")?;
            let contact_frame = detect_contact(&colour, &windows, Reference::PreviousFrame, &params.contact)?
                .or_motion_onset(&trajectory, params.contact.motion_onset)?;
            let moving = trajectory.since_frame(contact_frame);
            let mask = &before.mask;
            let oa = shape2d(mask)?;
            let oa = FeatureVector::new(
                SHAPE2D_NAMES.iter().map(|s| s.to_string()).collect(),
                oa.to_array().to_vec(),
            )?;
            let ob = object_features_b_with(&before.object.points, &params.features3d)?;
            let ea = motion_features_a(&moving)?;
            let ed = appearance_features(&colour, &moving, &params.effect)?;
            Ok(TrialPerception {
                rig,
                camera: still.camera.name.clone(),
                object_features: oa.concat(&ob)?,
                effect_features: ea.concat(&ed)?,
                before,
                after: None,
                trajectory,
                orientations: None,
                contact_frame,
            })
        }
        Rig::Kuka => {
            let depths = frames
                .iter()
                .map(|f| {
                    f.depth.as_ref().ok_or_else(|| {
                        PerceptionError::InvalidInput(format!("RGB-D video frame {} has no depth image", f.index))
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            let df: Vec<DepthFrame<'_>> = frames
                .iter()
                .zip(&depths)
                .map(|(f, &depth)| DepthFrame { t: f.t, depth })
                .collect();
            let cloud_params = CloudTrackParams {
                table: plane,
                ..params.cloud_tracking
            };
            let tracking = track_cloud(&df, &k, &video_cam.camera_to_world, &before.object, &cloud_params)?;
            // After the push the hand may still touch the object: the
            // tracked model at its last pose tells the object from the arm.
            let after_still = rec.still(Stage::After, &still.camera.name)?;
            let expected = if params.after_from_tracker {
                tracking.model_at(tracking.poses.len().saturating_sub(1))
            } else {
                Vec::new()
            };
            let after = segment_still(
                after_still,
                background_still,
                field_of_view.as_ref(),
                &seg_params,
                &expected,
            )?;
            let trajectory = tracking.trajectory;
            let orientations = tracking.poses.iter().map(|p| p.orientation).collect();
            let windows = windows_of(&trajectory, "depth tracker")?;
            let contact_frame =
                detect_contact_rgbd(&colour, &depths, &windows, Reference::PreviousFrame, &params.contact)?
                    .or_motion_onset(&trajectory, params.contact.motion_onset)?;
            let moving = trajectory.since_frame(contact_frame);
            let oc_before = object_features_c_with(&before.object.points, &params.features3d)?;
            let oc_after = object_features_c_with(&after.object.points, &params.features3d)?;
            let eb = motion_features_b(&moving, &params.effect)?;
            let ec = shape_change_features(&oc_before, &oc_after)?;
            Ok(TrialPerception {
                rig,
                camera: still.camera.name.clone(),
                object_features: oc_before,
                effect_features: eb.concat(&ec)?,
                before,
                after: Some(after),
                trajectory,
                orientations: Some(orientations),
                contact_frame,
            })
        }
    }
}

/// A mask as an 8-bit PNG image (255 = object).
pub fn mask_image(mask: &crate::shape2d::BinaryMask) -> GrayImage {
    GrayImage::from_fn(mask.width, mask.height, |c, r| {
        image::Luma([if mask.get(r as i64, c as i64) { 255 } else { 0 }])
    })
}
