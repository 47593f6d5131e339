//! Feature extraction cost per trial (target: all perception of one trial
//! ≤ 300 ms on the 2-core machine): object features O^a (from a mask), O^b
//! and O^c (one object cloud of a few thousand points), and the effect
//! features E^a, E^b (150-point trajectory), E^c (two O^c) and E^d (150
//! frames of 320×240 video).
//!
//! `cargo bench -p afford-perception --bench features`

use std::hint::black_box;

use afford_perception::effect::{
    appearance_features, motion_features_a, motion_features_b, shape_change_from_clouds, EffectParams,
};
use afford_perception::features3d::{object_features_b, object_features_c, Features3dParams};
use afford_perception::shape2d::{shape2d, BinaryMask};
use afford_perception::trajectory::{ImageWindow, TrackPoint, Trajectory};
use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The upper half of a lying can (R = 3.3 cm, 11.6 cm) seen from above, 0.5 mm noise: ~3000 points.
fn can_cloud() -> Vec<[f32; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let r = 0.033f64;
    let mut pts = Vec::new();
    for i in 0..58 {
        for j in 0..52 {
            let x = 0.152 + i as f64 * 0.002;
            let dy = -0.95 * r + j as f64 * (1.9 * r / 51.0);
            let z = r + (r * r - dy * dy).sqrt() + rng.random_range(-5e-4..5e-4);
            pts.push([x as f32, (0.065 + dy) as f32, z as f32]);
        }
    }
    pts
}

/// A 640×480 mask with a 110×70 px elliptical object.
fn mask() -> BinaryMask {
    let (w, h) = (640u32, 480u32);
    let data = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64 - 320.0, (i / w) as f64 - 240.0);
            (x / 55.0).powi(2) + (y / 35.0).powi(2) <= 1.0
        })
        .collect();
    BinaryMask::new(w, h, data).unwrap()
}

/// 150 frames at 30 fps: pushed at 0.1 m/s, then rolling to rest (0.1 mm
/// tracking jitter in x and z, so the hull is 3-D), with the
/// window moving across a 320×240 image.
fn trajectory() -> Trajectory {
    Trajectory {
        points: (0..150)
            .map(|i| {
                let t = i as f64 / 30.0;
                let s = 0.1 * t.min(2.0) + 0.05 * (1.0 - (-(t - 2.0).max(0.0)).exp());
                TrackPoint {
                    frame: i,
                    t,
                    position: [
                        0.21 + 1e-4 * (i as f64).sin(),
                        0.065 + s,
                        0.033 + 1e-4 * (i as f64).cos(),
                    ],
                    window: Some(ImageWindow {
                        centre: [80.0 + 600.0 * s, 120.0],
                        half_size: [25.0, 20.0],
                    }),
                }
            })
            .collect(),
    }
}

fn frames() -> Vec<image::RgbImage> {
    (0..150u32)
        .map(|k| {
            image::RgbImage::from_fn(320, 240, |x, y| {
                let s = (x + 3 * k + y / 7) % 24;
                image::Rgb([(s * 10) as u8, (255 - s * 9) as u8, ((x ^ y) & 0xff) as u8])
            })
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let cloud = can_cloud();
    let m = mask();
    let traj = trajectory();
    let video = frames();
    let p = EffectParams::default();
    let moved: Vec<[f32; 3]> = cloud.iter().map(|q| [q[0], q[1] + 0.1, q[2]]).collect();
    eprintln!(
        "object cloud: {} points; video: {} frames 320×240",
        cloud.len(),
        video.len()
    );

    let mut g = c.benchmark_group("object");
    g.bench_function("O^a shape2d 640x480 mask", |b| {
        b.iter(|| shape2d(black_box(&m)).unwrap())
    });
    g.bench_function("O^b 3k-point cloud", |b| {
        b.iter(|| object_features_b(black_box(&cloud)).unwrap())
    });
    g.bench_function("O^c 3k-point cloud", |b| {
        b.iter(|| object_features_c(black_box(&cloud)).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("effect");
    g.bench_function("E^a 150 points", |b| {
        b.iter(|| motion_features_a(black_box(&traj)).unwrap())
    });
    g.bench_function("E^b 150 points", |b| {
        b.iter(|| motion_features_b(black_box(&traj), &p).unwrap())
    });
    g.bench_function("E^c two 3k-point clouds", |b| {
        b.iter(|| shape_change_from_clouds(black_box(&cloud), black_box(&moved), &Features3dParams::default()).unwrap())
    });
    g.sample_size(20);
    g.bench_function("E^d 150 frames 320x240", |b| {
        b.iter(|| appearance_features(black_box(&video), black_box(&traj), &p).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("trial");
    g.sample_size(20);
    g.bench_function("Katana features O^a+O^b+E^a+E^d", |b| {
        b.iter(|| {
            (
                shape2d(&m).unwrap(),
                object_features_b(&cloud).unwrap(),
                motion_features_a(&traj).unwrap(),
                appearance_features(&video, &traj, &p).unwrap(),
            )
        })
    });
    g.bench_function("KUKA features O^c+E^b+E^c", |b| {
        b.iter(|| {
            (
                object_features_c(&cloud).unwrap(),
                motion_features_b(&traj, &p).unwrap(),
                shape_change_from_clouds(&cloud, &moved, &Features3dParams::default()).unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
