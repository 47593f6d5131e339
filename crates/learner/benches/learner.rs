//! Criterion benchmarks of the learner's hot paths (see docs/performance.md).
//!
//! `cargo bench -p afford-learner --bench learner`

use afford_learner::codebook::Codebook;
use afford_learner::lattice::{Lattice, LatticeShape};
use afford_learner::meta::{meta_cluster, MetaClusterParams};
use afford_learner::neighbourhood::Neighbourhood;
use afford_learner::prelude::*;
use afford_learner::som::som_update;
use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Samples in `[0, 1]` with a little cluster structure.
fn samples(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let c = (i % 3) as f64 / 3.0;
            (0..dim).map(|_| (c + 0.2 * rng.random::<f64>()).min(1.0)).collect()
        })
        .collect()
}

/// A learner of `kind` with 7×7 hexagonal codebooks warmed up past its
/// phase switch, so that each benchmarked step runs the second phase.
fn warmed(kind: LearnerKind, nin: usize, nout: usize) -> (SelfSupervisedLearner, Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (xs, ys) = (samples(300, nin, 1), samples(300, nout, 2));
    let params = LearnerParams::thesis(kind, nin, nout, 1_000_000).with_switch(PhaseSwitch::AtSample(300));
    let mut l = SelfSupervisedLearner::new(params).unwrap();
    for _ in 0..2 {
        for (x, y) in xs.iter().zip(&ys) {
            l.partial_fit(x, y).unwrap();
        }
    }
    (l, xs, ys)
}

fn bench_step(c: &mut Criterion, name: &str, kind: LearnerKind, nin: usize, nout: usize) {
    let (mut l, xs, ys) = warmed(kind, nin, nout);
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            black_box(l.partial_fit(&xs[i], &ys[i]).unwrap());
        })
    });
}

fn steps(c: &mut Criterion) {
    bench_step(c, "alg5_step/lvq1/13x12", LearnerKind::SsLvq, 13, 12);
    bench_step(c, "alg5_step/glvq/13x12", LearnerKind::SsGlvq, 13, 12);
    bench_step(c, "alg5_step/som/13x12", LearnerKind::SsSom, 13, 12);
    bench_step(c, "alg5_step/lvq1/13x66", LearnerKind::SsLvq, 13, 66);
    bench_step(c, "alg5_step/glvq/13x66", LearnerKind::SsGlvq, 13, 66);
}

fn single_view_som(c: &mut Criterion) {
    let lattice = Lattice::new(7, 7, LatticeShape::Hexagonal).unwrap();
    let mut cb = Codebook::random_uniform(lattice, 13, 0.0, 1.0, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    let xs = samples(256, 13, 4);
    let mut i = 0;
    c.bench_function("som_update/7x7hex/13d", |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            let (bmu, _) = cb.bmu(&xs[i]);
            som_update(&mut cb, &xs[i], bmu, 0.05, 1.0, Neighbourhood::Gaussian);
        })
    });
}

fn meta(c: &mut Criterion) {
    let (l, _, _) = warmed(LearnerKind::SsLvq, 13, 12);
    let points = l.output().codebook().prototypes().to_vec();
    let params = MetaClusterParams {
        max_k: 10,
        ..Default::default()
    };
    c.bench_function("meta_cluster/49x12/k2..10", |b| {
        b.iter(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            black_box(meta_cluster(&points, 12, &params, &mut rng).unwrap())
        })
    });
}

fn predict(c: &mut Criterion) {
    let (l, xs, _) = warmed(LearnerKind::SsLvq, 13, 12);
    let classifier = l.classifier(ClassifierParams::default()).unwrap();
    let mut i = 0;
    c.bench_function("predict/cached/13d", |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            black_box(classifier.predict(&xs[i]).unwrap())
        })
    });
}

/// A rule that keeps the `Σλ = 1` metric without changing it, so that the
/// benchmark measures the GLVQ prototype step alone.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct KeepMetric;

impl afford_learner::relevance::RelevanceRule for KeepMetric {
    fn name(&self, base: &str) -> String {
        base.into()
    }
    fn update(&mut self, _: &afford_learner::relevance::RelevanceContext<'_>, _: &mut [f64]) -> bool {
        false
    }
}

/// One supervised GLVQ update, 10 prototypes × 30 features (WBC's size):
/// Euclidean metric, and `Σλ = 1` with each `GlvqGradient`.
fn supervised_glvq(c: &mut Criterion) {
    use afford_learner::lvq::{balanced_labels, GlvqGradient, LvqParams, LvqRule, SupervisedLvq};
    let xs = samples(300, 30, 5);
    let lattice = Lattice::new(1, 10, LatticeShape::Rectangular).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let cb = Codebook::random_uniform(lattice, 30, 0.0, 1.0, &mut rng).unwrap();
    let labels = balanced_labels(10, 3);
    let params = |gradient| LvqParams {
        rule: LvqRule::Glvq {
            steepness: 1.0,
            gradient,
            sigmoid: afford_learner::lvq::GlvqSigmoid::Constant,
        },
        alpha: Schedule::Constant(0.01),
    };
    let mut run = |name: &str, lvq: &mut dyn FnMut(&[f64], usize)| {
        let mut i = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % xs.len();
                lvq(black_box(&xs[i]), i % 3);
            })
        });
    };
    let mut plain = SupervisedLvq::new(cb.clone(), labels.clone(), params(GlvqGradient::RelevanceWeighted)).unwrap();
    run("supervised_glvq_step/euclidean/10x30", &mut |x, y| {
        plain.partial_fit(x, y).unwrap()
    });
    for g in [GlvqGradient::AsPrinted, GlvqGradient::RelevanceWeighted] {
        let mut l = SupervisedLvq::with_relevance(cb.clone(), labels.clone(), params(g), KeepMetric).unwrap();
        run(&format!("supervised_glvq_step/{}/10x30", g.name()), &mut |x, y| {
            l.partial_fit(x, y).unwrap()
        });
    }
}

criterion_group!(benches, steps, single_view_som, meta, predict, supervised_glvq);
criterion_main!(benches);
