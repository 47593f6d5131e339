//! Tracking (Sec. 6.2.2.1, Alg. 7) and contact detection (Sec. 6.2.2.2) on
//! simulated push trials, scored against the simulator's ground truth.
//!
//! Perception gets sensor data only: the video frames, the cameras'
//! intrinsics and extrinsics, the background images and the pre-push depth
//! frame. The ground truth (object pose per physics step, the arm–object
//! contact interval) is used only to score.

use crate::common::{depth, depth_frames, intrinsics, pre_push_object, push_trial, truth_at, video_background};

use afford_perception::cloud::{DepthImage, Rigid};
use afford_perception::contact::{detect_contact, ContactParams, Reference};
use afford_perception::tracking::{
    track_cloud, track_colour, CloudTrackParams, ColourFrame, ColourTrackParams, DepthFrame, ObjectPrior, TABLE_PLANE,
};
use afford_perception::trajectory::{ImageWindow, Trajectory};
use afford_perception::PerceptionError;
use afford_sim::capture::Trial;
use afford_sim::trial::{GroundTruth, Outcome};

fn trial(scene: &str, object: &str, seed: u64) -> Trial {
    let t = push_trial(scene, object, seed, None);
    assert_eq!(t.truth.ground.outcome, Outcome::Completed, "{scene}/{object}");
    t
}

/// The first video frame at or after the true start of contact.
fn true_contact_frame(t: &Trial) -> usize {
    let (c0, _) = t.truth.ground.contact_interval.expect("contact");
    t.sensors
        .video
        .iter()
        .position(|f| f.t >= c0 - 1e-4)
        .expect("a frame after contact")
}

struct Score {
    rmse: f64,
    final_error: f64,
    max_error: f64,
}

/// 3-D centroid error over the trajectory, and at its last frame.
fn score(traj: &Trajectory, g: &GroundTruth) -> Score {
    let err = |p: &afford_perception::trajectory::TrackPoint| {
        let q = truth_at(g, p.t);
        ((p.position[0] - q[0]).powi(2) + (p.position[1] - q[1]).powi(2) + (p.position[2] - q[2]).powi(2)).sqrt()
    };
    let e: Vec<f64> = traj.points.iter().map(err).collect();
    Score {
        rmse: (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt(),
        final_error: *e.last().unwrap(),
        max_error: e.iter().cloned().fold(0.0, f64::max),
    }
}

fn colour_frames(t: &Trial) -> Vec<ColourFrame<'_>> {
    t.sensors
        .video
        .iter()
        .map(|f| ColourFrame {
            t: f.t as f64,
            image: f.colour.as_ref().expect("colour video"),
        })
        .collect()
}

fn contact_error(t: &Trial, windows: &[ImageWindow]) -> (Option<usize>, usize) {
    let imgs: Vec<&image::RgbImage> = t.sensors.video.iter().map(|f| f.colour.as_ref().unwrap()).collect();
    let d = detect_contact(&imgs, windows, Reference::PreviousFrame, &ContactParams::default()).unwrap();
    (d.contact, true_contact_frame(t))
}

fn check(label: &str, s: &Score, contact: (Option<usize>, usize), ms: f64, frames: usize) {
    let (found, truth) = contact;
    eprintln!(
        "{label}: {frames} frames, tracking {ms:.1} ms; centroid RMSE {:.2} mm, final error {:.2} mm, max {:.2} mm; contact frame {found:?} (true {truth})",
        s.rmse * 1e3,
        s.final_error * 1e3,
        s.max_error * 1e3
    );
    assert!(s.rmse <= 0.01, "{label}: RMSE {:.4} m > 1 cm", s.rmse);
    assert!(
        s.final_error <= 0.01,
        "{label}: final error {:.4} m > 1 cm",
        s.final_error
    );
    let found = found.unwrap_or_else(|| panic!("{label}: no contact detected (true frame {truth})"));
    assert!(
        found.abs_diff(truth) <= 2,
        "{label}: contact at frame {found}, true {truth}"
    );
}

fn katana(object: &str, seed: u64) {
    let t = trial("katana", object, seed);
    let prior = ObjectPrior::from_top_view_cloud(&pre_push_object(&t).points, &TABLE_PLANE).unwrap();
    let v = &t.sensors.video[0];
    let frames = colour_frames(&t);
    let bg = video_background(&t);
    let start = std::time::Instant::now();
    let r = track_colour(
        &frames,
        &bg,
        &intrinsics(v),
        &Rigid(v.camera.camera_to_world),
        &prior,
        &ColourTrackParams::default(),
    )
    .unwrap();
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let windows: Vec<ImageWindow> = r.trajectory.points.iter().map(|p| p.window.unwrap()).collect();
    check(
        &format!("katana/{object} (seed {seed})"),
        &score(&r.trajectory, &t.truth.ground),
        contact_error(&t, &windows),
        ms,
        frames.len(),
    );
}

fn kuka(object: &str, seed: u64) {
    let t = trial("kuka", object, seed);
    let model = pre_push_object(&t);
    let v = &t.sensors.video[0];
    let depths: Vec<DepthImage> = t.sensors.video.iter().map(depth).collect();
    let frames = depth_frames(&t, &depths);
    let start = std::time::Instant::now();
    let r = track_cloud(
        &frames,
        &intrinsics(v),
        &Rigid(v.camera.camera_to_world),
        &model,
        &CloudTrackParams::default(),
    )
    .unwrap();
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let windows: Vec<ImageWindow> = r.trajectory.points.iter().map(|p| p.window.unwrap()).collect();
    check(
        &format!("kuka/{object} (seed {seed})"),
        &score(&r.trajectory, &t.truth.ground),
        contact_error(&t, &windows),
        ms,
        frames.len(),
    );
}

/// A can lying on its side rolls away from the rod.
#[test]
fn katana_rolling_can() {
    katana("pepsi_can", 1);
}

/// A box slides with the rod.
#[test]
fn katana_sliding_box() {
    katana("green_tea_box", 1);
}

/// A large, flat book slides; its silhouette's centre is 1.2 cm off the
/// projection of its centroid at this viewing angle, which the start
/// position from the top-view depth removes.
#[test]
fn katana_sliding_book() {
    katana("book", 2);
}

/// A ball rolls towards the Kinect.
#[test]
fn kuka_rolling_ball() {
    kuka("handball", 1);
}

/// A box slides.
#[test]
fn kuka_sliding_box() {
    kuka("biscuit_box", 1);
}

/// Same seed, same trajectory; and the tracker fails with a typed error
/// naming the frame where the object vanishes.
#[test]
fn colour_tracker_is_reproducible_and_reports_a_lost_object() {
    let t = trial("katana", "sprite_can", 4);
    let prior = ObjectPrior::from_top_view_cloud(&pre_push_object(&t).points, &TABLE_PLANE).unwrap();
    let v = &t.sensors.video[0];
    let (k, ext) = (intrinsics(v), Rigid(v.camera.camera_to_world));
    let frames = colour_frames(&t);
    let bg = video_background(&t);
    let p = ColourTrackParams::default();
    let a = track_colour(&frames, &bg, &k, &ext, &prior, &p).unwrap();
    let b = track_colour(&frames, &bg, &k, &ext, &prior, &p).unwrap();
    assert_eq!(a, b);
    let mut q = p;
    q.particle.seed = 99;
    let c = track_colour(&frames, &bg, &k, &ext, &prior, &q).unwrap();
    let s = score(&c.trajectory, &t.truth.ground);
    eprintln!("katana/sprite_can, particle seed 99: RMSE {:.2} mm", s.rmse * 1e3);
    assert!(s.rmse <= 0.01);
    // The object disappears from frame 5 on (the background shows instead).
    let mut gone = frames[..5].to_vec();
    gone.extend((0..5).map(|i| ColourFrame {
        t: frames[5 + i].t,
        image: &bg,
    }));
    match track_colour(&gone, &bg, &k, &ext, &prior, &p) {
        Err(PerceptionError::NoObject { reason }) => {
            eprintln!("lost: {reason}");
            assert!(reason.contains("frame 5"), "{reason}");
        }
        other => panic!("expected NoObject, got {other:?}"),
    }
    // No object at all in the first frame.
    let empty = [ColourFrame { t: 0.0, image: &bg }];
    assert!(matches!(
        track_colour(&empty, &bg, &k, &ext, &prior, &p),
        Err(PerceptionError::NoObject { .. })
    ));
}

#[test]
fn cloud_tracker_reports_a_lost_object() {
    let t = trial("kuka", "coffee_box", 2);
    let model = pre_push_object(&t);
    let v = &t.sensors.video[0];
    let depths: Vec<DepthImage> = t.sensors.video.iter().map(depth).collect();
    // From frame 3 on, every depth is missing.
    let blank = DepthImage::new(depths[0].width, depths[0].height, vec![f32::NAN; depths[0].data.len()]).unwrap();
    let frames: Vec<DepthFrame> = (0..6)
        .map(|i| DepthFrame {
            t: t.sensors.video[i].t as f64,
            depth: if i < 3 { &depths[i] } else { &blank },
        })
        .collect();
    match track_cloud(
        &frames,
        &intrinsics(v),
        &Rigid(v.camera.camera_to_world),
        &model,
        &CloudTrackParams::default(),
    ) {
        Err(PerceptionError::NoObject { reason }) => {
            eprintln!("lost: {reason}");
            assert!(reason.contains("frame 3"), "{reason}");
        }
        other => panic!("expected NoObject, got {other:?}"),
    }
}

/// Robustness sweep over the whole catalogue, five seeds per Katana object
/// and three per KUKA object (70 trials, a minute or two): run with
/// `cargo test -p afford-perception --release --test it tracking::sweep -- --ignored --nocapture`.
/// Prints every trial's figures and fails at the end if any trial missed a
/// criterion. The contact test's defaults were chosen on it.
#[test]
#[ignore]
fn sweep() {
    let mut failed = Vec::new();
    let mut run = |f: &dyn Fn()| {
        if let Err(e) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
            let why = e.downcast_ref::<String>().cloned().unwrap_or_default();
            eprintln!("FAILED: {why}");
            failed.push(why);
        }
    };
    for object in [
        "book",
        "cd_box",
        "green_tea_box",
        "drink_carton",
        "cleaning_wipes",
        "pepsi_can",
        "sprite_can",
        "tennis_ball_tube",
    ] {
        for seed in 1..=5 {
            run(&|| katana(object, seed));
        }
    }
    for object in [
        "biscuit_box",
        "coffee_box",
        "cookie_packet",
        "contact_lens_box",
        "marshmallow_box",
        "kuka_book",
        "handball",
        "small_football",
        "light_plastic_ball",
        "dark_plastic_ball",
    ] {
        for seed in 1..=3 {
            run(&|| kuka(object, seed));
        }
    }
    assert!(failed.is_empty(), "{} trials failed: {failed:#?}", failed.len());
}
