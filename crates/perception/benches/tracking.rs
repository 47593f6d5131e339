//! Tracking (thesis Sec. 6.2.2.1, Alg. 7) and contact detection (Sec.
//! 6.2.2.2) on simulated trials rendered once at setup:
//!
//! * `colour_150x320x240`: the Katana colour tracker (particle filter +
//!   Alg. 7 refinement) on the first 150 frames of a 320×240 Flea video of
//!   a can pushed at 4 cm/s (slower than the scene's 10 cm/s, for a video
//!   that long);
//! * `contact_150x320x240`: the contact test on the same frames and windows;
//! * `cloud_kinect_320x240`: the KUKA RGB-D tracker on a pushed ball's
//!   Kinect depth video (all its frames).
//!
//! `cargo bench -p afford-perception --bench tracking`

#[path = "../tests/it/common.rs"]
mod common;

use afford_perception::cloud::{DepthImage, Rigid};
use afford_perception::contact::{detect_contact, ContactParams, Reference};
use afford_perception::tracking::{
    track_cloud, track_colour, CloudTrackParams, ColourFrame, ColourTrackParams, ObjectPrior, TABLE_PLANE,
};
use afford_perception::trajectory::ImageWindow;
use common::{depth, depth_frames, intrinsics, pre_push_object, push_trial, video_background};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    // Katana: 150 colour frames of a slow (4 cm/s) push.
    let kt = push_trial("katana", "pepsi_can", 1, Some(0.04));
    let v = &kt.sensors.video[0];
    let (k, ext) = (intrinsics(v), Rigid(v.camera.camera_to_world));
    let bg = video_background(&kt);
    let prior = ObjectPrior::from_top_view_cloud(&pre_push_object(&kt).points, &TABLE_PLANE).expect("prior");
    let mut frames: Vec<ColourFrame> = kt
        .sensors
        .video
        .iter()
        .map(|f| ColourFrame {
            t: f.t as f64,
            image: f.colour.as_ref().expect("colour"),
        })
        .collect();
    assert!(frames.len() >= 150, "only {} frames", frames.len());
    frames.truncate(150);
    let params = ColourTrackParams::default();
    let tracked = track_colour(&frames, &bg, &k, &ext, &prior, &params).expect("track");
    let windows: Vec<ImageWindow> = tracked
        .trajectory
        .points
        .iter()
        .map(|p| p.window.expect("window"))
        .collect();
    let images: Vec<&image::RgbImage> = frames.iter().map(|f| f.image).collect();
    let mut g = c.benchmark_group("tracking");
    g.sample_size(10);
    g.bench_function("colour_150x320x240", |b| {
        b.iter(|| track_colour(&frames, &bg, &k, &ext, &prior, &params).expect("track"))
    });
    g.bench_function("contact_150x320x240", |b| {
        b.iter(|| {
            detect_contact(&images, &windows, Reference::PreviousFrame, &ContactParams::default()).expect("contact")
        })
    });
    // KUKA: the Kinect's depth video.
    let ku = push_trial("kuka", "handball", 1, None);
    let v = &ku.sensors.video[0];
    let (k, ext) = (intrinsics(v), Rigid(v.camera.camera_to_world));
    let model = pre_push_object(&ku);
    let depths: Vec<DepthImage> = ku.sensors.video.iter().map(depth).collect();
    let dframes = depth_frames(&ku, &depths);
    let cp = CloudTrackParams::default();
    g.bench_function(format!("cloud_kinect_320x240_{}frames", dframes.len()), |b| {
        b.iter(|| track_cloud(&dframes, &k, &ext, &model, &cp).expect("track"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
