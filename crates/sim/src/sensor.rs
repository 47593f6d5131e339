//! Sensor models and sensor output: what the real drivers gave.
//!
//! * Bumblebee 2 stereo (thesis Sec. 6.1.1.2): greyscale intensity registered
//!   to depth. Depth comes from disparity `d = f·b/z`; the matcher's disparity
//!   has Gaussian noise σ_d and is quantised to steps of `q` pixels, so
//!   `z' = f·b/(q·round((d + σ_d·ε)/q))` and the depth error has standard
//!   deviation `σ_z ≈ z²/(f·b)·√(σ_d² + q²/12)` — growing with z². Pixels
//!   the second camera cannot see (occluded there, or outside its image) have
//!   no depth, as a block matcher finds no match for them.
//! * Kinect (Sec. 6.1.2): axial noise `σ_z = k·z²` with k = 1.425·10⁻³ m⁻¹
//!   (Khoshelham & Elberink 2012), no depth where the true depth jumps by more
//!   than a threshold to a 4-neighbour (depth edges, where the projector's
//!   pattern is shadowed) or outside the working range.
//!
//! These are the models under [`Sensors::Ideal`]. Under
//! [`Sensors::Realistic`] (the default) [`sensor_frames`] hands the stereo
//! camera to [`crate::stereo`] (block matching on the rendered image pair)
//! and the Kinect to [`crate::kinect`] (projector shadow, low IR return,
//! 1/8-pixel disparity quantisation on top of the noise above).
//!
//! Missing depth is `NaN` in metres and 0 in 16-bit millimetres (the ROS
//! conventions for `32FC1` and `16UC1` depth images).
//!
//! Noise is drawn from a ChaCha8 stream per image row seeded from
//! `(seed, frame, row)`, so the result does not depend on thread count.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::camera::{Camera, CameraInfo, Intrinsics};
use crate::render::RenderBuffers;
use crate::scene::{SensorModel, Sensors};

/// A depth image in metres along the optical axis; `NaN` = no measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthImage {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Row-major depths (m).
    pub data: Vec<f32>,
}

/// A depth (m) as 16-bit millimetres: `z·1000` rounded half away from
/// zero, 0 where `z` is missing, not positive, rounds below 1 mm or beyond
/// 65 535 mm. Without branches, so that a frame's conversion vectorises:
/// where the depth is kept, `z·1000 + 0.5` lies in [1, 65 536) and its
/// truncation is the rounded value; elsewhere 0 is converted and discarded.
#[inline]
fn millimetres(z: f32) -> u16 {
    let x = z * 1000.0;
    let keep = z.is_finite() & (z > 0.0) & (0.5..65535.5).contains(&x);
    let y = if keep { x } else { 0.0 };
    // SAFETY: y + 0.5 lies in [0.5, 65 536): its truncation is an i32.
    let mm = unsafe { (y + 0.5).to_int_unchecked::<i32>() } as u16;
    if keep {
        mm
    } else {
        0
    }
}

impl DepthImage {
    /// Depth at (u, v).
    pub fn get(&self, u: u32, v: u32) -> f32 {
        self.data[(v * self.width + u) as usize]
    }

    /// 16-bit millimetres (ROS `16UC1`), 0 where missing or beyond 65.535 m.
    pub fn to_millimetres(&self) -> Vec<u16> {
        self.data.iter().map(|&z| millimetres(z)).collect()
    }

    /// Back-projects valid pixels to points in the camera's optical frame.
    pub fn to_points(&self, k: &Intrinsics) -> Vec<[f32; 3]> {
        let mut pts = Vec::new();
        for v in 0..self.height {
            for u in 0..self.width {
                let z = self.get(u, v);
                if z.is_finite() && z > 0.0 {
                    pts.push([(u as f32 - k.cx) * z / k.fx, (v as f32 - k.cy) * z / k.fy, z]);
                }
            }
        }
        pts
    }
}

/// Sensor output of one camera at one instant — all a perception module gets.
#[derive(Clone, Debug)]
pub struct Frames {
    /// Intrinsics and extrinsics.
    pub camera: CameraInfo,
    /// Time since the trial started (s).
    pub t: f32,
    /// 8-bit RGB (colour and RGB-D cameras).
    pub colour: Option<image::RgbImage>,
    /// 8-bit greyscale intensity registered to depth (stereo cameras).
    pub intensity: Option<image::GrayImage>,
    /// Depth (stereo and RGB-D cameras).
    pub depth: Option<DepthImage>,
}

/// Seed of the noise stream of one image row.
pub(crate) fn row_seed(seed: u64, frame: u64, row: u64) -> u64 {
    // SplitMix64 finaliser over a combination of the three.
    let mut z = seed ^ frame.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ row.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Predicted standard deviation of the depth error at depth z (m) for a model.
pub fn depth_sigma(model: &SensorModel, fx: f32, z: f32) -> f32 {
    match model {
        SensorModel::Colour => 0.0,
        SensorModel::Stereo {
            baseline,
            disparity_sigma_px,
            disparity_step_px,
            ..
        } => z * z / (fx * baseline) * (disparity_sigma_px.powi(2) + disparity_step_px.powi(2) / 12.0).sqrt(),
        SensorModel::Rgbd { axial_sigma_coeff, .. } => axial_sigma_coeff * z * z,
    }
}

/// Applies a camera's depth model to true depths (`INFINITY` = no surface).
/// Returns `None` for colour-only cameras.
pub fn measure_depth(camera: &Camera, truth: &[f32], seed: u64, frame: u64) -> Option<DepthImage> {
    let w = camera.intrinsics.width as usize;
    let h = camera.intrinsics.height as usize;
    let fx = camera.intrinsics.fx;
    let mut out = vec![f32::NAN; w * h];
    match &camera.sensor {
        SensorModel::Colour => return None,
        SensorModel::Stereo {
            baseline,
            disparity_sigma_px,
            disparity_step_px,
            min_range,
            max_range,
            ..
        } => {
            let fb = fx * baseline;
            out.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
                let mut e = vec![0.0f32; row.len()];
                crate::normals::fill_standard_normal(
                    ChaCha8Rng::seed_from_u64(row_seed(seed, frame, v as u64)),
                    &mut e,
                );
                for (u, (o, &e)) in row.iter_mut().zip(&e).enumerate() {
                    let z = truth[v * w + u];
                    if !z.is_finite() || z <= 0.0 {
                        continue;
                    }
                    let mut d = fb / z + disparity_sigma_px * e;
                    if *disparity_step_px > 0.0 {
                        d = (d / disparity_step_px).round() * disparity_step_px;
                    }
                    if d <= 0.0 {
                        continue;
                    }
                    let zm = fb / d;
                    if zm >= *min_range && zm <= *max_range {
                        *o = zm;
                    }
                }
            });
        }
        SensorModel::Rgbd {
            axial_sigma_coeff,
            min_range,
            max_range,
            edge_jump,
            ..
        } => {
            out.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
                let mut e = vec![0.0f32; row.len()];
                crate::normals::fill_standard_normal(
                    ChaCha8Rng::seed_from_u64(row_seed(seed, frame, v as u64)),
                    &mut e,
                );
                for (u, (o, &e)) in row.iter_mut().zip(&e).enumerate() {
                    let z = truth[v * w + u];
                    if !z.is_finite() || z < *min_range || z > *max_range {
                        continue;
                    }
                    let mut edge = false;
                    for (du, dv) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                        let (nu, nv) = (u as i64 + du, v as i64 + dv);
                        if nu < 0 || nv < 0 || nu >= w as i64 || nv >= h as i64 {
                            continue;
                        }
                        let zn = truth[nv as usize * w + nu as usize];
                        if !zn.is_finite() || (zn - z).abs() > *edge_jump {
                            edge = true;
                            break;
                        }
                    }
                    if !edge {
                        *o = z + axial_sigma_coeff * z * z * e;
                    }
                }
            });
        }
    }
    Some(DepthImage {
        width: w as u32,
        height: h as u32,
        data: out,
    })
}

/// Stereo occlusion: removes depth where the second camera of the stereo pair
/// cannot see the surface the reference camera sees (it lies outside the
/// second image, or something nearer hides it there), as a block matcher
/// finds no correspondence there. `partner_depth` is the true depth image of
/// [`Camera::stereo_partner`].
pub fn remove_stereo_occlusions(
    camera: &Camera,
    truth: &[f32],
    partner: &Camera,
    partner_depth: &[f32],
    depth: &mut DepthImage,
) {
    let k = camera.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    let c2w = camera.camera_to_world;
    depth.data.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
        for (u, out) in row.iter_mut().enumerate() {
            let z = truth[v * w + u];
            if !z.is_finite() || out.is_nan() {
                continue;
            }
            let p = c2w.transform_point(camera.pixel_dir_camera(u as f32, v as f32) * z);
            let visible = partner.project(p).is_some_and(|(pu, pv, pz)| {
                let (iu, iv) = (pu.round(), pv.round());
                if iu < 0.0 || iv < 0.0 || iu >= w as f32 || iv >= h as f32 {
                    return false;
                }
                let seen = partner_depth[iv as usize * w + iu as usize];
                // Hidden if the partner sees something clearly nearer along that ray.
                seen >= pz - (0.005 + 0.01 * pz)
            });
            if !visible {
                *out = f32::NAN;
            }
        }
    });
}

/// What the depth models need besides the camera's own render.
#[derive(Clone, Copy, Debug, Default)]
pub struct DepthInputs<'a> {
    /// Ideal or realistic models.
    pub sensors: Sensors,
    /// The render of [`Camera::stereo_partner`] (stereo cameras): its depth
    /// for the ideal model's occlusion test, its colour for block matching.
    pub partner: Option<&'a RenderBuffers>,
    /// Per-pixel IR albedo ([`crate::kinect::ir_albedo`]) for the realistic
    /// Kinect; `None` = every surface returns fully.
    pub ir_albedo: Option<&'a [f32]>,
}

/// Turns noise-free render buffers into what the camera's driver reports:
/// colour for colour and RGB-D cameras, intensity plus depth for stereo,
/// depth for RGB-D.
///
/// * [`Sensors::Ideal`]: [`measure_depth`], and for stereo
///   [`remove_stereo_occlusions`] when the partner's render is given.
/// * [`Sensors::Realistic`]: stereo depth by block matching on the noisy
///   left/right images ([`crate::stereo::stereo_depth`]; the reported
///   intensity is the noisy left image) — when the partner's render has no
///   colour, or this one has none, the ideal model is used; Kinect depth by
///   [`crate::kinect::kinect_depth`].
pub fn sensor_frames(
    camera: &Camera,
    buffers: &RenderBuffers,
    inputs: &DepthInputs<'_>,
    t: f32,
    seed: u64,
    frame: u64,
) -> Frames {
    let (w, h) = (buffers.width, buffers.height);
    let rgb = buffers
        .rgb
        .as_ref()
        .and_then(|c| image::RgbImage::from_raw(w, h, c.clone()));
    let realistic = inputs.sensors == Sensors::Realistic;
    let matched = match (
        &camera.sensor,
        realistic,
        buffers.rgb.as_ref(),
        inputs.partner.and_then(|p| p.rgb.as_ref()),
    ) {
        (SensorModel::Stereo { .. }, true, Some(l), Some(r)) => crate::stereo::stereo_depth(camera, l, r, seed, frame),
        _ => None,
    };
    let (depth, matched_intensity) = match matched {
        Some((i, d)) => (Some(d), image::GrayImage::from_raw(w, h, i)),
        None if realistic && matches!(camera.sensor, SensorModel::Rgbd { .. }) => (
            crate::kinect::kinect_depth(camera, &buffers.depth, inputs.ir_albedo, seed, frame),
            None,
        ),
        None => {
            let mut depth = measure_depth(camera, &buffers.depth, seed, frame);
            if let (Some(d), Some(pb), Some(partner)) = (depth.as_mut(), inputs.partner, camera.stereo_partner()) {
                remove_stereo_occlusions(camera, &buffers.depth, &partner, &pb.depth, d);
            }
            (depth, None)
        }
    };
    let from_matcher = matched_intensity.is_some();
    let (mut colour, mut intensity) = match camera.sensor {
        SensorModel::Stereo { .. } => (
            None,
            matched_intensity.or_else(|| rgb.map(|c| image::DynamicImage::ImageRgb8(c).into_luma8())),
        ),
        _ => (rgb, None),
    };
    // Realistic sensors: shot and read noise, exposure and white-balance jitter.
    // The block matcher's left image already carries its own intensity noise
    // (`[cameras.block_matching] intensity_noise_sigma`), so it gets none twice.
    if let Some(n) = &camera.noise {
        if let Some(c) = colour.as_mut() {
            crate::imaging::apply_noise(c, w as usize, 3, n, seed, frame);
        }
        if let Some(g) = intensity.as_mut().filter(|_| !from_matcher) {
            crate::imaging::apply_noise(g, w as usize, 1, n, seed, frame);
        }
    }
    Frames {
        camera: camera.info(),
        t,
        colour,
        intensity,
        depth,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::{Rig, Role};
    use crate::render::RenderScene;
    use crate::scene::tests::scene_path;
    use crate::scene::Scene;

    #[test]
    fn millimetres_are_the_rounded_depths() {
        let old = |z: f32| -> u16 {
            if z.is_finite() && z > 0.0 && z * 1000.0 < 65535.5 {
                crate::imaging::round_from_half(z * 1000.0).map_or(0, |mm| mm as u16)
            } else {
                0
            }
        };
        let mut zs = vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.0,
            -0.0,
            -1.0,
            f32::MAX,
            f32::MIN_POSITIVE,
            1e-40,
        ];
        for k in 0..=131_080u32 {
            // Every half millimetre up to past the top, and its neighbours.
            let z = k as f32 / 2000.0;
            zs.extend([z, z.next_up(), z.next_down()]);
        }
        for z in zs {
            assert_eq!(millimetres(z), old(z), "{z}");
        }
    }

    #[test]
    fn millimetres_round_half_away_from_zero_and_zero_where_missing() {
        let reference = |z: f32| {
            if z.is_finite() && z > 0.0 && z * 1000.0 < 65535.5 {
                (z * 1000.0).round() as u16
            } else {
                0
            }
        };
        // Every float from 0 to 70 m in steps of 1009 bit patterns, and the
        // specials.
        let mut data: Vec<f32> = (0..=70.0f32.to_bits()).step_by(1009).map(f32::from_bits).collect();
        data.extend([
            f32::NAN,
            f32::INFINITY,
            -1.0,
            -0.0,
            0.0005,
            0.0004999,
            65.5355,
            65.5354,
            65.536,
        ]);
        let img = DepthImage {
            width: data.len() as u32,
            height: 1,
            data: data.clone(),
        };
        let want: Vec<u16> = data.iter().map(|&z| reference(z)).collect();
        assert_eq!(img.to_millimetres(), want);
    }

    fn noise_ratio(scene: &str) -> (f64, usize) {
        let s = Scene::load(scene_path(scene)).unwrap();
        let rig = Rig::new(&s).unwrap();
        let mut rs = RenderScene::from_rig(&rig, &s.lighting);
        rs.retain(|r| r == Role::Table);
        let cam = Camera::from_spec(&s.cameras[s.depth_camera]);
        let truth = rs.render(&cam, false);
        let m = measure_depth(&cam, &truth.depth, 42, 0).unwrap();
        let (mut sum2, mut n) = (0.0f64, 0usize);
        for (z, zm) in truth.depth.iter().zip(&m.data) {
            if z.is_finite() && zm.is_finite() {
                let sigma = depth_sigma(&cam.sensor, cam.intrinsics.fx, *z) as f64;
                let e = (*zm - *z) as f64 / sigma;
                sum2 += e * e;
                n += 1;
            }
        }
        ((sum2 / n as f64).sqrt(), n)
    }

    #[test]
    fn kinect_noise_matches_its_sigma() {
        let (r, n) = noise_ratio("kuka");
        assert!(n > 100_000, "{n}");
        assert!((r - 1.0).abs() < 0.1, "measured/model sigma = {r}");
    }

    #[test]
    fn stereo_noise_matches_its_sigma() {
        let (r, n) = noise_ratio("katana");
        assert!(n > 100_000, "{n}");
        assert!((r - 1.0).abs() < 0.1, "measured/model sigma = {r}");
    }

    #[test]
    fn noise_is_seeded_and_thread_count_independent() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let rig = Rig::new(&s).unwrap();
        let cam = Camera::from_spec(&s.cameras[0]).scaled(80, 60);
        let truth = RenderScene::from_rig(&rig, &s.lighting).render(&cam, false);
        let a = measure_depth(&cam, &truth.depth, 1, 0).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let b = pool.install(|| measure_depth(&cam, &truth.depth, 1, 0).unwrap());
        let bits = |d: &DepthImage| d.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        let c = measure_depth(&cam, &truth.depth, 2, 0).unwrap();
        assert_ne!(bits(&a), bits(&c));
    }

    #[test]
    fn stereo_occlusion_removes_depth_beside_objects_only() {
        let s = Scene::load(scene_path("katana")).unwrap();
        let cam = Camera::from_spec(&s.cameras[s.depth_camera]).scaled(320, 240);
        let partner = cam.stereo_partner().unwrap();
        let missing = |with_object: bool| {
            let mut rig = Rig::new(&s).unwrap();
            if with_object {
                let o = s.object("tennis_ball_tube").unwrap();
                rig.place_object(
                    &s,
                    o,
                    s.pose("upright_parallel").unwrap(),
                    0.0,
                    crate::physics::Jittered::draw(&s, o, 0),
                );
            }
            let mut rs = RenderScene::from_rig(&rig, &s.lighting);
            rs.retain(|r| matches!(r, Role::Table | Role::Object(_)));
            let b = rs.render(&cam, false);
            let pb = rs.render(&partner, false);
            let inputs = DepthInputs {
                sensors: Sensors::Ideal,
                partner: Some(&pb),
                ir_albedo: None,
            };
            let f = sensor_frames(&cam, &b, &inputs, 0.0, 1, 0);
            f.depth.unwrap().data.iter().filter(|z| z.is_nan()).count()
        };
        let bare = missing(false);
        let with_tube = missing(true);
        // On the bare table only the border strip the partner does not see is
        // lost: about the disparity (f·b/z ≈ 66 px of 320 at 0.62 m) wide.
        let strip = (cam.intrinsics.fx * 0.12 / 0.62) as usize * 240;
        assert!(bare > strip / 2 && bare < strip * 3 / 2, "{bare} vs strip {strip}");
        assert!(
            with_tube > bare + 100,
            "occlusion shadow of an upright tube: {with_tube} vs {bare}"
        );
    }

    #[test]
    fn kinect_drops_depth_edges_and_far_pixels() {
        let s = Scene::load(scene_path("kuka")).unwrap();
        let cam = Camera::from_spec(&s.cameras[0]).scaled(4, 1);
        // A 10 cm jump between pixels 1 and 2, and one pixel beyond range.
        let truth = [1.0, 1.0, 1.1, 9.0];
        let m = measure_depth(&cam, &truth, 0, 0).unwrap();
        assert!(m.data[0].is_finite());
        assert!(m.data[1].is_nan() && m.data[2].is_nan() && m.data[3].is_nan());
        let mm = m.to_millimetres();
        assert_eq!(mm[1], 0);
        assert!((mm[0] as i32 - 1000).abs() < 20);
    }
}

#[cfg(test)]
mod ideal_fingerprint {
    use crate::capture::render_pre_push;
    use crate::scene::tests::scene_path;
    use crate::scene::{Scene, Sensors};
    use crate::trial::TrialRequest;

    /// FNV-1a over the depth bits and intensity bytes of every frame.
    pub(crate) fn fingerprint(scene: &str, object: &str) -> u64 {
        let mut s = Scene::load(scene_path(scene)).unwrap();
        s.sensors = Sensors::Ideal;
        let req = TrialRequest {
            object: object.into(),
            pose: None,
            push: None,
            seed: 7,
        };
        let pre = render_pre_push(&s, &req).unwrap();
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |b: u8| {
            h ^= b as u64;
            h = h.wrapping_mul(0x100_0000_01b3);
        };
        for f in &pre.frames {
            if let Some(d) = &f.depth {
                for z in &d.data {
                    z.to_bits().to_le_bytes().into_iter().for_each(&mut eat);
                }
            }
            if let Some(i) = &f.intensity {
                i.as_raw().iter().for_each(|&b| eat(b));
            }
        }
        h
    }

    /// The pre-push depth (and stereo intensity) under `sensors = "ideal"`
    /// is bit for bit what it was before the realistic models existed: the
    /// fingerprints were recorded with commit a9bf2a0's code and scenes;
    /// the KUKA one again when the renderer's convex hull stopped dropping
    /// points (2026-12-24: rail pixels had been missing from its frames).
    #[test]
    fn ideal_sensors_are_bit_identical_to_before() {
        assert_eq!(fingerprint("katana", "tennis_ball_tube"), 0x4ff4_3ef8_8330_e8e0);
        assert_eq!(fingerprint("kuka", "coffee_box"), 0x4d23_59d5_6857_d7c9);
    }
}
