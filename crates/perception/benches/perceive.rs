//! All perception of one trial (`perceive::perceive_trial`): segmentation,
//! object features, tracking, contact detection and effect features, read
//! from a trial folder on disk (PNG decoding included), for one simulated
//! push on each rig with a 320×240 video. Target: ≤ 300 ms per trial.
//! `cargo bench -p afford-perception --bench perceive`.

#[path = "../tests/it/common.rs"]
mod common;

use afford_perception::perceive::{perceive_trial, PerceiveParams};
use afford_perception::trial_folder::TrialFolder;
use afford_sim::output::write_trial;
use common::push_trial;
use criterion::{criterion_group, criterion_main, Criterion};

fn record(scene: &str, object: &str, dir: &std::path::Path) -> TrialFolder {
    let out = dir.join(scene);
    write_trial(&out, &push_trial(scene, object, 1, None)).expect("write");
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
