//! Segmentation of one 640×480 frame (thesis Sec. 6.2.1.1): the Katana rig's
//! full Alg. 6 on the Bumblebee intensity + stereo depth, and the KUKA rig's
//! dominant-plane path (and Alg. 6 on the Kinect's RGB) — frames rendered
//! once at setup.
//!
//! `cargo bench -p afford-perception --bench segmentation`

#[path = "../tests/it/common.rs"]
mod common;

use afford_perception::cloud::{DepthImage, Intrinsics, Rigid};
use afford_perception::graphcut::ImageRef;
use afford_perception::segment::{segment, Frame, Mode, SegmentParams};
use afford_sim::capture::render_pre_push;
use afford_sim::scene::Scene;
use afford_sim::trial::TrialRequest;
use criterion::{criterion_group, criterion_main, Criterion};

struct Owned {
    depth: DepthImage,
    k: Intrinsics,
    cam: Rigid,
    grey: Option<image::GrayImage>,
    rgb: Option<image::RgbImage>,
}

impl Owned {
    fn frame(&self) -> Frame<'_> {
        Frame {
            depth: &self.depth,
            intrinsics: &self.k,
            camera_to_table: &self.cam,
            image: match (&self.grey, &self.rgb) {
                (Some(g), _) => Some(ImageRef::Gray(g)),
                (None, Some(c)) => Some(ImageRef::Rgb(c)),
                _ => None,
            },
            field_of_view: None,
            background: None,
            background_image: None,
        }
    }
}

fn render(scene: &str, object: &str) -> Owned {
    let s = Scene::load(common::workspace().join(format!("scenes/{scene}.toml"))).expect("scene");
    let req = TrialRequest {
        object: object.into(),
        pose: None,
        push: None,
        seed: 5,
    };
    let pre = render_pre_push(&s, &req).expect("render");
    let f = pre
        .frames
        .into_iter()
        .find(|f| f.depth.is_some())
        .expect("depth camera");
    let (depth, k, cam) = common::sensor_inputs(&f);
    Owned {
        depth,
        k,
        cam,
        grey: f.intensity,
        rgb: f.colour,
    }
}

fn bench(c: &mut Criterion) {
    let katana = render("katana", "pepsi_can");
    let kuka = render("kuka", "biscuit_box");
    let mut g = c.benchmark_group("segmentation_640x480");
    g.sample_size(20);
    let p = SegmentParams::katana();
    g.bench_function("katana_alg6_graphcut", |b| {
        b.iter(|| segment(&katana.frame(), &p).expect("segment"))
    });
    let p = SegmentParams {
        mode: Mode::DominantPlane,
        ..SegmentParams::kuka()
    };
    g.bench_function("kuka_dominant_plane", |b| {
        b.iter(|| segment(&kuka.frame(), &p).expect("segment"))
    });
    let p = SegmentParams {
        mode: Mode::GraphCut,
        ..SegmentParams::kuka()
    };
    g.bench_function("kuka_alg6_graphcut_rgb", |b| {
        b.iter(|| segment(&kuka.frame(), &p).expect("segment"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
