//! A whole small campaign (simulation, rendering, perception and online
//! learning of every trial) and its stages: `cargo bench -p afford-rig`.

use afford_perception::perceive::PerceiveParams;
use afford_rig::observe::{observe, ObserveOptions};
use afford_rig::plan::{CampaignSpec, Overrides};
use afford_rig::truth::LabelScheme;
use afford_sim::scene::Scene;
use criterion::{criterion_group, criterion_main, Criterion};

fn scene(name: &str) -> Scene {
    Scene::load(format!("{}/../../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))).expect("scene")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("campaign");
    g.sample_size(10);
    for (name, object, labels) in [
        ("katana", "pepsi_can", LabelScheme::RollingNonRolling),
        ("kuka", "coffee_box", LabelScheme::RollingTranslatingToppling),
    ] {
        let s = scene(name);
        let spec = CampaignSpec::from_scene(
            &s,
            &Overrides {
                objects: Some(vec![object.into()]),
                trials_per_object: Some(1),
                ..Default::default()
            },
        )
        .expect("spec");
        let t = spec.trials().remove(0);
        let opts = ObserveOptions {
            video_size: spec.video_size.map(|[w, h]| (w, h)),
            perception: PerceiveParams::default(),
            labels,
            keep_frames: None,
            examples: Default::default(),
        };
        g.bench_function(format!("observe_one_trial/{name}"), |b| {
            b.iter(|| observe(&s, &t, &opts).expect("trial"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
