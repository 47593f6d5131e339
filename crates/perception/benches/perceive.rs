//! All perception of one trial (`perceive::perceive_trial`): segmentation,
//! object features, tracking, contact detection and effect features, read
//! from a trial folder on disk (PNG decoding included), for one simulated
//! push on each rig with a 320×240 video. Target: ≤ 300 ms per trial.
//! `cargo bench -p afford-perception --bench perceive`.

use afford_perception::perceive::{perceive_trial, PerceiveParams};
use afford_perception::trial_folder::TrialFolder;
use afford_sim::capture::{run_trial, CaptureOptions};
use afford_sim::output::write_trial;
use afford_sim::scene::Scene;
use afford_sim::trial::TrialRequest;
use criterion::{criterion_group, criterion_main, Criterion};

fn record(scene: &str, object: &str, dir: &std::path::Path) -> TrialFolder {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s = Scene::load(root.join(format!("scenes/{scene}.toml"))).expect("scene");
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
    let out = dir.join(scene);
    write_trial(&out, &run_trial(&s, &req, &opts).expect("trial")).expect("write");
    TrialFolder::open(out).expect("folder")
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let katana = record("katana", "pepsi_can", dir.path());
    let kuka = record("kuka", "biscuit_box", dir.path());
    let params = PerceiveParams::default();
    let mut g = c.benchmark_group("perceive_trial");
    g.sample_size(10);
    g.bench_function("katana_pepsi_can", |b| {
        b.iter(|| perceive_trial(&katana, &params).unwrap())
    });
    g.bench_function("kuka_biscuit_box", |b| {
        b.iter(|| perceive_trial(&kuka, &params).unwrap())
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
