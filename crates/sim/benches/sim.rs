//! Criterion benchmarks of the simulated rig (issue targets: 640×480 depth
//! frame ≤ 15 ms; KUKA push trial without video ≥ 15,000 physics steps/s
//! including IK; one trial with 30 fps video at 320×240 ≤ 1 s).
//!
//! Realistic depth models (issue #14 targets): `kinect depth 640x480` (render,
//! IR albedo, projector shadow, quantisation) ≤ 10 ms and `stereo block
//! matching 640x480` (noisy greyscale pair and the matcher, on renders made
//! beforehand) ≤ 40 ms; `kinect depth 640x480 over the static layer` is the
//! Kinect frame as the rig makes it during a trial.
//!
//! A KUKA trial on realistic sensors with 30 fps 320×240 video
//! (`realistic_trial/kuka_push_with_video_320x240`) ≤ 1 s.
//!
//! `cargo bench -p afford-sim --bench sim`

use std::path::PathBuf;

use afford_sim::camera::Camera;
use afford_sim::capture::{run_trial, CaptureOptions};
use afford_sim::kinect::{ir_albedo, ir_albedo_over, kinect_depth};
use afford_sim::physics::{Jittered, Rig};
use afford_sim::render::RenderScene;
use afford_sim::scene::{Scene, Sensors};
use afford_sim::sensor::measure_depth;
use afford_sim::stereo::{match_disparity, noisy_grey, stereo_depth, MatchParams};
use afford_sim::trial::{simulate_trial, TrialRequest};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn scene(name: &str) -> Scene {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(format!("{name}.toml"));
    Scene::load(p).expect("scene loads")
}

fn kuka_render_scene(s: &Scene) -> RenderScene {
    let mut rig = Rig::new(s).expect("rig");
    let o = s.object("handball").expect("object");
    rig.place_object(
        s,
        o,
        s.pose("flat_perpendicular").expect("pose"),
        0.0,
        Jittered::draw(s, o, 0),
    );
    RenderScene::from_rig(&rig, &s.lighting)
}

/// The matcher's parameters of a stereo camera, as `stereo_depth` makes them.
fn match_params(cam: &Camera) -> MatchParams {
    let afford_sim::scene::SensorModel::Stereo {
        baseline,
        disparity_step_px,
        min_range,
        max_range,
        block_matching,
        ..
    } = &cam.sensor
    else {
        panic!("not a stereo camera")
    };
    MatchParams {
        fb: cam.intrinsics.fx * baseline,
        step: *disparity_step_px,
        min_range: min_range.max(block_matching.search_range[0]),
        max_range: max_range.min(block_matching.search_range[1]),
        matching: block_matching.clone(),
    }
}

fn rendering(c: &mut Criterion) {
    let s = scene("kuka");
    let rs = kuka_render_scene(&s);
    let cam = Camera::from_spec(&s.cameras[0]);
    let mut g = c.benchmark_group("render");
    for (w, h) in [(640u32, 480u32), (320, 240)] {
        let cam = cam.scaled(w, h);
        g.throughput(Throughput::Elements(u64::from(w * h)));
        g.bench_function(format!("kinect_depth_{w}x{h}"), |b| {
            b.iter(|| {
                let buf = rs.render(&cam, false);
                measure_depth(&cam, &buf.depth, 1, 0)
            })
        });
    }
    for (w, h) in [(640u32, 480u32), (320, 240)] {
        let cam = cam.scaled(w, h);
        g.throughput(Throughput::Elements(u64::from(w * h)));
        g.bench_function(format!("colour_{w}x{h}"), |b| b.iter(|| rs.render(&cam, true)));
    }
    g.finish();
}

fn realistic_depth(c: &mut Criterion) {
    let mut g = c.benchmark_group("realistic");
    let s = scene("kuka");
    let rs = kuka_render_scene(&s);
    let cam = Camera::from_spec(&s.cameras[0]);
    g.throughput(Throughput::Elements(640 * 480));
    g.bench_function("kinect depth 640x480", |b| {
        b.iter(|| {
            let buf = rs.render(&cam, false);
            let a = ir_albedo(&rs, &cam, &buf);
            kinect_depth(&cam, &buf.depth, Some(&a), 1, 0)
        })
    });
    // Its parts: the depth render, the IR albedo and the Kinect model.
    let buf = rs.render(&cam, false);
    let a = ir_albedo(&rs, &cam, &buf);
    g.bench_function("kinect parts/render 640x480", |b| b.iter(|| rs.render(&cam, false)));
    g.bench_function("kinect parts/ir_albedo 640x480", |b| {
        b.iter(|| ir_albedo(&rs, &cam, &buf))
    });
    g.bench_function("kinect parts/model 640x480", |b| {
        b.iter(|| kinect_depth(&cam, &buf.depth, Some(&a), 1, 0))
    });
    // A frame as the rig makes it during a trial (`capture::StaticLayers`):
    // the arm and the object rendered over the table's static layer (depth
    // only, like the whole-frame benchmark above; the rig renders colour too
    // for the Kinect's RGB image), the layer's IR albedo reused where it
    // shows through, then the Kinect model. The layer and its albedo are
    // made once per camera, before the loop.
    let full = kuka_render_scene(&s);
    let mut fixed = kuka_render_scene(&s);
    fixed.retain(|r| r.is_static());
    let mut moving = kuka_render_scene(&s);
    if moving.shadows {
        moving.occluders = fixed.items.clone();
    }
    moving.retain(|r| !r.is_static());
    let base = fixed.render(&cam, false);
    let base_albedo = ir_albedo(&fixed, &cam, &base);
    g.bench_function("kinect depth 640x480 over the static layer", |b| {
        b.iter(|| {
            let buf = moving.render_over(&cam, false, &base);
            let a = ir_albedo_over(&full, &cam, &buf, &base, &base_albedo);
            kinect_depth(&cam, &buf.depth, Some(&a), 1, 0)
        })
    });
    let ks = scene("katana");
    let mut rig = Rig::new(&ks).expect("rig");
    let o = ks.object("pepsi_can").expect("object");
    rig.place_object(
        &ks,
        o,
        ks.pose("flat_perpendicular").expect("pose"),
        0.0,
        Jittered::draw(&ks, o, 0),
    );
    let krs = RenderScene::from_rig(&rig, &ks.lighting);
    let bb = Camera::from_spec(&ks.cameras[ks.depth_camera]);
    let partner = bb.stereo_partner().expect("stereo");
    let (l, r) = (krs.render(&bb, true), krs.render(&partner, true));
    let (l, r) = (l.rgb.expect("colour"), r.rgb.expect("colour"));
    g.bench_function("stereo block matching 640x480", |b| {
        b.iter(|| stereo_depth(&bb, &l, &r, 1, 0))
    });
    // Its parts: the noisy greyscale pair and the matcher.
    let sigma = 2.0;
    let (gl, gr) = (noisy_grey(&l, 640, sigma, 1, 0, 1), noisy_grey(&r, 640, sigma, 1, 0, 2));
    g.bench_function("stereo parts/noisy_grey pair 640x480", |b| {
        b.iter(|| (noisy_grey(&l, 640, sigma, 1, 0, 1), noisy_grey(&r, 640, sigma, 1, 0, 2)))
    });
    let crate_params = match_params(&bb);
    g.bench_function("stereo parts/matcher 640x480", |b| {
        b.iter(|| match_disparity(&gl, &gr, 640, 480, &crate_params))
    });
    g.finish();
    // A whole KUKA trial on realistic sensors with 30 fps 320×240 video
    // (issue #14 target ≤ 1 s): every video frame is the Kinect's colour
    // and realistic depth.
    let mut g = c.benchmark_group("realistic_trial");
    g.sample_size(10);
    let mut real = s.clone();
    real.sensors = Sensors::Realistic;
    let req = TrialRequest {
        object: "coffee_box".into(),
        pose: Some("flat_perpendicular".into()),
        push: Some("centre".into()),
        seed: 1,
    };
    let opts = CaptureOptions {
        video: true,
        video_size: Some((320, 240)),
        depth_before_after: false,
        background: false,
    };
    g.bench_function("kuka_push_with_video_320x240", |b| {
        b.iter(|| run_trial(&real, &req, &opts).expect("trial"))
    });
    g.finish();
}

fn trials(c: &mut Criterion) {
    let s = scene("kuka");
    let req = TrialRequest {
        object: "coffee_box".into(),
        pose: Some("flat_perpendicular".into()),
        push: Some("centre".into()),
        seed: 1,
    };
    let steps = simulate_trial(&s, &req).expect("trial").steps.len() as u64;
    let mut g = c.benchmark_group("trial");
    g.sample_size(10);
    g.throughput(Throughput::Elements(steps));
    g.bench_function("kuka_push_physics_and_ik", |b| {
        b.iter(|| simulate_trial(&s, &req).expect("trial"))
    });
    let opts = CaptureOptions {
        video: true,
        video_size: Some((320, 240)),
        depth_before_after: false,
        background: false,
    };
    g.bench_function("kuka_push_with_video_320x240", |b| {
        b.iter(|| run_trial(&s, &req, &opts).expect("trial"))
    });
    let ks = scene("katana");
    let kreq = TrialRequest {
        object: "pepsi_can".into(),
        pose: Some("flat_perpendicular".into()),
        push: Some("centre".into()),
        seed: 1,
    };
    g.bench_function("katana_push_with_video_320x240", |b| {
        b.iter(|| run_trial(&ks, &kreq, &opts).expect("trial"))
    });
    g.finish();
}

/// Per-frame cost of the colour sensor models (`colour_models/…`): the
/// colour render under ideal and realistic lighting (shadow rays and
/// highlights) with and without lens distortion, the image noise, and a
/// motion-blurred video frame.
fn colour_models(c: &mut Criterion) {
    let s = scene("kuka");
    let mut rig = Rig::new(&s).expect("rig");
    let o = s.object("coffee_box").expect("object");
    rig.place_object(
        &s,
        o,
        s.pose("flat_perpendicular").expect("pose"),
        0.0,
        Jittered::draw(&s, o, 0),
    );
    let ideal = RenderScene::from_rig(&rig, &s.lighting.for_sensors(Sensors::Ideal));
    let real = RenderScene::from_rig(&rig, &s.lighting);
    let spec = &s.cameras[s.video_camera];
    let mut g = c.benchmark_group("colour_models");
    for (w, h) in [(640u32, 480u32), (320, 240)] {
        let cam_ideal = Camera::from_spec(spec).for_sensors(Sensors::Ideal).scaled(w, h);
        let cam_real = Camera::from_spec(spec).scaled(w, h);
        g.throughput(Throughput::Elements(u64::from(w * h)));
        g.bench_function(format!("ideal_render_{w}x{h}"), |b| {
            b.iter(|| ideal.render(&cam_ideal, true))
        });
        g.bench_function(format!("shadows_specular_{w}x{h}"), |b| {
            b.iter(|| real.render(&cam_ideal, true))
        });
        g.bench_function(format!("shadows_specular_distortion_{w}x{h}"), |b| {
            b.iter(|| real.render(&cam_real, true))
        });
        let noise = cam_real.noise.expect("the kinect has a noise model");
        let img = real.render(&cam_real, true).rgb.expect("colour");
        let mut frame = 0u64;
        g.bench_function(format!("image_noise_{w}x{h}"), |b| {
            b.iter(|| {
                let mut v = img.clone();
                frame += 1;
                afford_sim::imaging::apply_noise(&mut v, w as usize, 3, &noise, 1, frame);
                v
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("colour_trial");
    g.sample_size(10);
    let req = TrialRequest {
        object: "coffee_box".into(),
        pose: Some("flat_perpendicular".into()),
        push: Some("centre".into()),
        seed: 1,
    };
    let opts = CaptureOptions {
        video: true,
        video_size: Some((320, 240)),
        depth_before_after: false,
        background: false,
    };
    let mut ideal_scene = s.clone();
    ideal_scene.sensors = Sensors::Ideal;
    g.bench_function("kuka_push_with_video_320x240_ideal", |b| {
        b.iter(|| run_trial(&ideal_scene, &req, &opts).expect("trial"))
    });
    let mut blurred = s.clone();
    for c in blurred.cameras.iter_mut() {
        if let Some(m) = c.motion_blur.as_mut() {
            m.samples = 4;
        }
    }
    g.bench_function("kuka_push_with_video_320x240_motion_blur_4", |b| {
        b.iter(|| run_trial(&blurred, &req, &opts).expect("trial"))
    });
    g.finish();
}

criterion_group!(benches, rendering, realistic_depth, trials, colour_models);
criterion_main!(benches);
