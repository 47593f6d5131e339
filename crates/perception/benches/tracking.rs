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

#[path = "../tests/common/mod.rs"]
mod common;

use afford_perception::cloud::{depth_to_table_cloud, DepthImage, PointCloud, Rigid};
use afford_perception::contact::{detect_contact, ContactParams, Reference};
use afford_perception::tracking::{
    resample_image, track_cloud, track_colour, CloudTrackParams, ColourFrame, ColourTrackParams, DepthFrame,
    ObjectPrior, TABLE_PLANE,
};
use afford_perception::trajectory::ImageWindow;
use afford_sim::capture::{run_trial, CaptureOptions, Trial};
use afford_sim::scene::Scene;
use afford_sim::trial::TrialRequest;
use common::{depth, intrinsics};
use criterion::{criterion_group, criterion_main, Criterion};

/// A trial of the scene's default pose and push; `speed` (m/s) overrides
/// the push speed (a slower push makes a longer video).
fn trial(scene: &str, object: &str, speed: Option<f32>) -> Trial {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut s = Scene::load(root.join(format!("scenes/{scene}.toml"))).expect("scene");
    if let Some(v) = speed {
        let push = s.default_push.clone();
        s.pushes.get_mut(&push).expect("default push").speed = v;
    }
    let req = TrialRequest {
        object: object.into(),
        pose: None,
        push: None,
        seed: 1,
    };
    let opts = CaptureOptions {
        video: true,
        video_size: Some((320, 240)),
        depth_before_after: true,
        background: true,
    };
    run_trial(&s, &req, &opts).expect("trial")
}

/// The pre-push object cloud (the caller's segmentation, sensor data
/// only): depth background subtraction (4 mm), points 5 mm above the table
/// and more, and the largest 4-connected image region of them whose
/// neighbouring depths differ by less than 2 cm.
fn pre_push_object(t: &Trial) -> PointCloud {
    let before = t
        .sensors
        .before
        .iter()
        .find(|f| f.depth.is_some())
        .expect("depth camera");
    let bg = t
        .sensors
        .background
        .iter()
        .find(|f| f.camera.name == before.camera.name)
        .expect("background");
    let fg = depth(before).subtract_background(&depth(bg), 0.004).expect("sizes");
    let k = intrinsics(before);
    let cloud = depth_to_table_cloud(&fg, &k, &Rigid(before.camera.camera_to_world), None).expect("cloud");
    let (w, h) = (k.width as usize, k.height as usize);
    let mut at = vec![usize::MAX; w * h];
    for (i, p) in cloud.points.iter().enumerate() {
        if (0.005..0.6).contains(&p[2]) {
            let [u, v] = cloud.pixels[i];
            at[v as usize * w + u as usize] = i;
        }
    }
    let mut seen = vec![false; w * h];
    let mut best: Vec<usize> = vec![];
    for s in 0..w * h {
        if at[s] == usize::MAX || seen[s] {
            continue;
        }
        seen[s] = true;
        let (mut stack, mut comp) = (vec![s], vec![]);
        while let Some(j) = stack.pop() {
            comp.push(at[j]);
            let (x, y) = (j % w, j / w);
            let near = [
                (x > 0).then(|| j - 1),
                (x + 1 < w).then(|| j + 1),
                (y > 0).then(|| j - w),
                (y + 1 < h).then(|| j + w),
            ];
            for n in near.into_iter().flatten() {
                if at[n] != usize::MAX && !seen[n] && (fg.data[n] - fg.data[j]).abs() < 0.02 {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
        if comp.len() > best.len() {
            best = comp;
        }
    }
    cloud.select(&best)
}

fn bench(c: &mut Criterion) {
    // Katana: 150 colour frames of a slow (4 cm/s) push.
    let kt = trial("katana", "pepsi_can", Some(0.04));
    let v = &kt.sensors.video[0];
    let (k, ext) = (intrinsics(v), Rigid(v.camera.camera_to_world));
    let bgf = kt
        .sensors
        .background
        .iter()
        .find(|f| f.camera.name == v.camera.name)
        .expect("background");
    let bg = resample_image(bgf.colour.as_ref().expect("colour"), &intrinsics(bgf), &k).expect("resample");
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
    let ku = trial("kuka", "handball", None);
    let v = &ku.sensors.video[0];
    let (k, ext) = (intrinsics(v), Rigid(v.camera.camera_to_world));
    let model = pre_push_object(&ku);
    let depths: Vec<DepthImage> = ku.sensors.video.iter().map(depth).collect();
    let dframes: Vec<DepthFrame> = ku
        .sensors
        .video
        .iter()
        .zip(&depths)
        .map(|(f, d)| DepthFrame {
            t: f.t as f64,
            depth: d,
        })
        .collect();
    let cp = CloudTrackParams::default();
    g.bench_function(format!("cloud_kinect_320x240_{}frames", dframes.len()), |b| {
        b.iter(|| track_cloud(&dframes, &k, &ext, &model, &cp).expect("track"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
