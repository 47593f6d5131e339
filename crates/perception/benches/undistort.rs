//! Undistortion of a push video (`undistort::undistort_recording`): the
//! Flea's Brown–Conrady coefficients of `scenes/katana.toml` removed from 30
//! colour frames at the campaign's 320×240 video size, the remap made once
//! for the video. `cargo bench -p afford-perception --bench undistort`.

use afford_perception::cloud::{Intrinsics, Rigid};
use afford_perception::recording::{RecordedFrame, Recording, Video};
use afford_perception::trial_folder::Camera;
use afford_perception::undistort::{undistort_recording, Distortion};
use criterion::{criterion_group, criterion_main, Criterion};
use image::RgbImage;

fn video(width: u32, height: u32, frames: usize) -> Recording {
    let f = width as f32 / (2.0 * (25.0f32).to_radians().tan());
    let camera = Camera {
        name: "video_flea".into(),
        intrinsics: Intrinsics {
            width,
            height,
            fx: f,
            fy: f,
            cx: (width as f32 - 1.0) / 2.0,
            cy: (height as f32 - 1.0) / 2.0,
        },
        camera_to_world: Rigid::IDENTITY,
        world_to_camera: Rigid::IDENTITY,
        distortion: Distortion([-0.12, 0.08, 0.0, 0.0, 0.0]),
    };
    // A deterministic texture (a hash of the pixel and the frame).
    let frames = (0..frames)
        .map(|i| RecordedFrame {
            index: i,
            t: i as f64 / 30.0,
            colour: Some(RgbImage::from_fn(width, height, |u, v| {
                let h = (u.wrapping_mul(73_856_093) ^ v.wrapping_mul(19_349_663) ^ (i as u32).wrapping_mul(83_492_791))
                    .wrapping_mul(2_654_435_761);
                image::Rgb([(h >> 8) as u8, (h >> 16) as u8, (h >> 24) as u8])
            })),
            depth: None,
        })
        .collect();
    Recording {
        name: "bench".into(),
        background: Vec::new(),
        before: Vec::new(),
        after: Vec::new(),
        video: Some(Video { camera, frames }),
    }
}

fn bench(c: &mut Criterion) {
    let rec = video(320, 240, 30);
    let mut g = c.benchmark_group("undistort");
    g.bench_function("video 30 frames 320x240", |b| b.iter(|| undistort_recording(&rec)));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
