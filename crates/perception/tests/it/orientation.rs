//! The 6-DoF depth tracker on toppling KUKA trials (issue #14): the final
//! orientation tracked through the Kinect video against the simulator's
//! last quaternion (`truth/trajectory.csv`), both relative to the pre-push
//! pose. Perception gets sensor data only; the truth is used to score.
//!
//! The tracker's settings were chosen on the **tuning seeds 0–9**
//! ([`tuning_sweep`]) and are scored on the **test seeds 100–109**
//! ([`sweep`]), at either video size (`ORIENT_VIDEO=640x480`, default
//! 320×240) and with either sensor model (`ORIENT_SENSORS=realistic`,
//! default ideal). Realistic frames are undistorted (perception's
//! [`undistort_still`]) before segmentation and tracking, as
//! `perceive_recording` does.

use crate::common::{depth, depth_frames, intrinsics, pre_push_object, truth_at, truth_orientation_at, workspace};

use afford_perception::cloud::{DepthImage, Intrinsics, Rigid};
use afford_perception::tracking::{track_cloud, CloudTrackParams};
use afford_perception::trial_folder::{Camera, Still};
use afford_perception::undistort::{undistort_still, Distortion};
use afford_sim::capture::{run_trial, CaptureOptions, Trial};
use afford_sim::scene::{Scene, Sensors};
use afford_sim::sensor::Frames;
use afford_sim::trial::{Outcome, TrialRequest};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// A standing box pushed high (`pushes.high`, tool 12 cm above the table)
/// topples forward in these poses.
pub const TOPPLING: [(&str, &str); 3] = [
    ("biscuit_box", "upright_perpendicular"),
    ("contact_lens_box", "upright_perpendicular"),
    ("biscuit_box", "upright_parallel"),
];

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
}

/// Remaps a frame's depth image to its camera's ideal pinhole (a no-op
/// without lens distortion), as perception does before it segments and
/// tracks.
fn undistort_frame(f: &mut Frames) {
    let info = &f.camera;
    if info.distortion.0.iter().all(|&c| c == 0.0) {
        return;
    }
    let Some(d) = f.depth.as_ref() else { return };
    let k = &info.intrinsics;
    let still = Still {
        camera: Camera {
            name: info.name.clone(),
            intrinsics: Intrinsics {
                width: k.width,
                height: k.height,
                fx: k.fx,
                fy: k.fy,
                cx: k.cx,
                cy: k.cy,
            },
            camera_to_world: Rigid(info.camera_to_world),
            world_to_camera: Rigid(info.world_to_camera),
            distortion: Distortion(info.distortion.0),
        },
        colour: None,
        intensity: None,
        depth: Some(DepthImage::new(d.width, d.height, d.data.clone()).expect("depth")),
    };
    let z = undistort_still(&still).depth.expect("depth");
    f.depth.as_mut().expect("depth").data = z.data;
    f.camera.distortion = Default::default();
}

/// A KUKA push of `object` in `pose` with `pushes.high`, its video at
/// `size`, under `sensors` (undistorted if the lens distorts).
pub fn toppling_trial(object: &str, pose: &str, seed: u64, size: (u32, u32), sensors: Sensors) -> Trial {
    let mut s = Scene::load(workspace().join("scenes/kuka.toml")).expect("scene");
    s.sensors = sensors;
    let req = TrialRequest {
        object: object.into(),
        pose: Some(pose.into()),
        push: Some("high".into()),
        seed,
    };
    let opts = CaptureOptions {
        video: true,
        video_size: Some(size),
        depth_before_after: true,
        background: true,
    };
    let mut t = run_trial(&s, &req, &opts).expect("trial");
    let ts = &mut t.sensors;
    for f in ts
        .video
        .iter_mut()
        .chain(&mut ts.before)
        .chain(&mut ts.after)
        .chain(&mut ts.background)
    {
        undistort_frame(f);
    }
    t
}

/// One toppling trial's score.
#[derive(Clone, Copy, Debug)]
pub struct Topple {
    /// True rotation since the first video frame (°).
    pub turned: f64,
    /// Angle between the tracked and the true final orientation (°), NaN if
    /// the tracker lost the object.
    pub error: f64,
    /// Distance of the tracked final centroid from the truth (m), NaN if lost.
    pub position_error: f64,
    /// Mean distance of the model placed at the tracked final pose
    /// (`CloudTracking::model_at`) from the same points moved by the true
    /// motion (m), NaN if lost.
    pub model_error: f64,
    /// Time `track_cloud` took (s).
    pub seconds: f64,
}

/// Tracks one trial; `None` if the object did not topple (turned ≤ 45°).
pub fn toppling_score(object: &str, pose: &str, seed: u64, size: (u32, u32), sensors: Sensors) -> Option<Topple> {
    let t = toppling_trial(object, pose, seed, size, sensors);
    let g = &t.truth.ground;
    assert_eq!(g.outcome, Outcome::Completed, "{object}/{pose} seed {seed}");
    let v = &t.sensors.video[0];
    let depths: Vec<DepthImage> = t.sensors.video.iter().map(depth).collect();
    let model = pre_push_object(&t);
    let clock = std::time::Instant::now();
    let r = track_cloud(
        &depth_frames(&t, &depths),
        &intrinsics(v),
        &Rigid(v.camera.camera_to_world),
        &model,
        &CloudTrackParams::default(),
    );
    let seconds = clock.elapsed().as_secs_f64();
    let (t0, t1) = (t.sensors.video[0].t as f64, t.sensors.video.last().unwrap().t as f64);
    let truth_rel = quat(truth_orientation_at(g, t1)) * quat(truth_orientation_at(g, t0)).inverse();
    let turned = truth_rel.angle().to_degrees();
    let tag = format!(
        "kuka/{object}/{pose} push high seed {seed} {}x{} {sensors:?}",
        size.0, size.1
    );
    let r = match r {
        Ok(r) => r,
        Err(e) => {
            // A lost object counts as a failure (NaN errors).
            eprintln!("{tag}: turned {turned:.1}°, LOST: {e}");
            return (turned > 45.0).then_some(Topple {
                turned,
                error: f64::NAN,
                position_error: f64::NAN,
                model_error: f64::NAN,
                seconds,
            });
        }
    };
    let tracked = quat(r.poses.last().unwrap().orientation);
    let err = (tracked.inverse() * truth_rel).angle().to_degrees();
    let p = r.poses.last().unwrap().position;
    let q = truth_at(g, t1);
    let pos_err = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
    let c0 = Vector3::from(truth_at(g, t0));
    let placed = r.model_at(r.poses.len() - 1);
    let model_error = r
        .model
        .iter()
        .zip(&placed)
        .map(|(m, p)| {
            let truth = truth_rel * (Vector3::from(*m) - c0) + Vector3::from(q);
            (truth - Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)).norm()
        })
        .sum::<f64>()
        / placed.len() as f64;
    eprintln!(
        "{tag}: turned {turned:.1}°, tracked final orientation error {err:.2}°, final position error {:.1} mm, placed model {:.1} mm off, tracker {:.2} s, {} global searches",
        pos_err * 1e3,
        model_error * 1e3,
        seconds,
        r.global_searches.len()
    );
    (turned > 45.0).then_some(Topple {
        turned,
        error: err,
        position_error: pos_err,
        model_error,
        seconds,
    })
}

/// Acceptance: a toppling trial's final orientation within 10° of the
/// truth, and its final centroid within 1.5 cm (the box registered on the
/// table, not a face too high or on the arm). Tuning seed 1; the test seeds
/// are [`sweep`]'s.
#[test]
fn toppled_box_final_orientation_within_10_degrees() {
    let s = toppling_score(TOPPLING[0].0, TOPPLING[0].1, 1, (320, 240), Sensors::Ideal).expect("the box topples");
    assert!(s.turned > 60.0, "turned {}°", s.turned);
    assert!(s.error < 10.0, "final orientation error {}°", s.error);
    assert!(s.position_error < 0.015, "final position error {} m", s.position_error);
    // The model placed at the final pose, which tells the after-push frame's
    // object from the arm, lies where the true motion puts it.
    assert!(s.model_error < 0.015, "placed model {} m from the truth", s.model_error);
}

/// The video size and sensor model of a sweep: `ORIENT_VIDEO=640x480`
/// (default 320×240), `ORIENT_SENSORS=realistic` (default ideal).
fn sweep_setting() -> ((u32, u32), Sensors) {
    let size = match std::env::var("ORIENT_VIDEO").as_deref() {
        Ok("640x480") => (640, 480),
        Ok("320x240") | Err(_) => (320, 240),
        Ok(other) => panic!("ORIENT_VIDEO={other}: 320x240 or 640x480"),
    };
    let sensors = match std::env::var("ORIENT_SENSORS").as_deref() {
        Ok("realistic") => Sensors::Realistic,
        Ok("ideal") | Err(_) => Sensors::Ideal,
        Ok(other) => panic!("ORIENT_SENSORS={other}: ideal or realistic"),
    };
    (size, sensors)
}

/// Every toppling pose over `seeds`; prints the summary line.
fn sweep_over(seeds: std::ops::Range<u64>, what: &str) {
    let (size, sensors) = sweep_setting();
    let mut all = Vec::new();
    for (object, pose) in TOPPLING {
        for seed in seeds.clone() {
            if let Some(s) = toppling_score(object, pose, seed, size, sensors) {
                all.push(s);
            }
        }
    }
    let n = all.len();
    assert!(n > 0, "no trial toppled");
    let mut errs: Vec<f64> = all
        .iter()
        .map(|s| if s.error.is_nan() { f64::INFINITY } else { s.error })
        .collect();
    errs.sort_by(f64::total_cmp);
    let mut pos: Vec<f64> = all
        .iter()
        .map(|s| s.position_error * 1e3)
        .filter(|p| !p.is_nan())
        .collect();
    pos.sort_by(f64::total_cmp);
    let mut secs: Vec<f64> = all.iter().map(|s| s.seconds).collect();
    secs.sort_by(f64::total_cmp);
    let within = errs.iter().filter(|e| **e < 10.0).count();
    let lost = all.iter().filter(|s| s.error.is_nan()).count();
    eprintln!(
        "{what} seeds {seeds:?}, {}x{} video, {sensors:?} sensors: {n} toppling trials, {within}/{n} within 10°, \
         orientation error median {:.2}° (lost counted as beyond), {lost} lost; final position error median {:.1} mm \
         (tracked trials); tracker median {:.2} s, max {:.2} s per trial",
        size.0,
        size.1,
        errs[n / 2],
        pos.get(pos.len() / 2).copied().unwrap_or(f64::NAN),
        secs[n / 2],
        secs[n - 1],
    );
}

/// Every toppling pose over the tuning seeds 0–9 (where the tracker's
/// settings are chosen):
/// `cargo test --release -p afford-perception --test it orientation::tuning_sweep -- --ignored --nocapture`.
#[test]
#[ignore]
fn tuning_sweep() {
    sweep_over(0..10, "tuning");
}

/// Every toppling pose over the test seeds 100–109 (never used to choose
/// settings):
/// `cargo test --release -p afford-perception --test it orientation::sweep -- --ignored --nocapture`.
#[test]
#[ignore]
fn sweep() {
    sweep_over(100..110, "test");
}

/// Per-frame diagnostics of one toppling trial
/// (`ORIENT_DEBUG=object,pose,seed`, with [`sweep_setting`]'s variables).
#[test]
#[ignore]
fn debug_one() {
    let spec = std::env::var("ORIENT_DEBUG").unwrap_or_else(|_| "biscuit_box,upright_perpendicular,1".into());
    let f: Vec<&str> = spec.split(',').collect();
    let (size, sensors) = sweep_setting();
    let t = toppling_trial(f[0], f[1], f[2].parse().unwrap(), size, sensors);
    let g = &t.truth.ground;
    let v = &t.sensors.video[0];
    let depths: Vec<DepthImage> = t.sensors.video.iter().map(depth).collect();
    let frames = depth_frames(&t, &depths);
    let t0 = t.sensors.video[0].t as f64;
    let q0 = quat(truth_orientation_at(g, t0));
    let params = CloudTrackParams::default();
    let model = pre_push_object(&t);
    let track = |n: usize| {
        track_cloud(
            &frames[..n],
            &intrinsics(v),
            &Rigid(v.camera.camera_to_world),
            &model,
            &params,
        )
    };
    // The tracker is causal: the whole video's poses are every prefix's.
    let r = match track(frames.len()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{e}");
            let n = (1..=frames.len()).take_while(|&n| track(n).is_ok()).last().unwrap_or(0);
            if n == 0 {
                return;
            }
            track(n).unwrap()
        }
    };
    for (i, p) in r.poses.iter().enumerate() {
        let tt = frames[i].t;
        let truth = quat(truth_orientation_at(g, tt)) * q0.inverse();
        let q = quat(p.orientation);
        let tp = truth_at(g, tt);
        eprintln!(
            "frame {i}: true turn {:.1}° tracked {:.1}° err {:.1}°, pos {:?} true {:?}, inliers {} resid {:.4} it {} quality {:.3}{}",
            truth.angle().to_degrees(),
            q.angle().to_degrees(),
            (q.inverse() * truth).angle().to_degrees(),
            p.position.map(|x| (x * 1e3).round() / 1e3),
            tp.map(|x| (x * 1e3).round() / 1e3),
            r.inliers[i],
            r.residuals[i],
            r.iterations[i],
            r.quality[i],
            if r.global_searches.contains(&i) { " (global search)" } else { "" }
        );
    }
}
