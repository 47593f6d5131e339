//! Per-update cost of each relevance rule (criterion), in the Table 7.2
//! setting (10 prototypes, 10 features) and the self-supervised one
//! (49 prototypes, 13 features). Each iteration is one `apply_update`
//! (the rule plus the learner's clamping and normalisation) with the
//! distances already computed, as inside a learner's `partial_fit`.
//!
//! `cargo bench -p afford-relevance --bench rules`

use afford_relevance::fc1::{fc1_relevances, Fc1};
use afford_relevance::fc2::Fc2;
use afford_relevance::grlvq::Grlvq;
use afford_relevance::rlvq::Rlvq;
use afford_relevance::seam::{apply_update, LabelJudge, LvqEvent, RelevanceContext, RelevanceRule};
use afford_relevance::srng::{Srng, SrngParams};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// SplitMix64 in [0, 1).
struct Gen(u64);
impl Gen {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

struct Setup {
    m: usize,
    dim: usize,
    classes: usize,
    protos: Vec<f64>,
    labels: Vec<usize>,
    samples: Vec<(Vec<f64>, usize)>,
}

/// Three classes whose first two features are informative.
fn setup(m: usize, dim: usize) -> Setup {
    let classes = 3;
    let mut g = Gen(7);
    let point = |c: usize, g: &mut Gen| -> Vec<f64> {
        (0..dim)
            .map(|l| {
                if l < 2 {
                    (c as f64 + 0.5 * g.next()) / classes as f64
                } else {
                    g.next()
                }
            })
            .collect()
    };
    let labels: Vec<usize> = (0..m).map(|i| i % classes).collect();
    let protos = labels.iter().flat_map(|&c| point(c, &mut g)).collect();
    let samples = (0..256).map(|i| (point(i % classes, &mut g), i % classes)).collect();
    Setup {
        m,
        dim,
        classes,
        protos,
        labels,
        samples,
    }
}

fn distances(x: &[f64], protos: &[f64], lambda: &[f64], out: &mut [f64]) {
    for (o, w) in out.iter_mut().zip(protos.chunks_exact(x.len())) {
        *o = x
            .iter()
            .zip(w)
            .zip(lambda)
            .map(|((a, b), l)| l * (a - b) * (a - b))
            .sum();
    }
}

fn argmin(d: &[f64], keep: impl Fn(usize) -> bool) -> usize {
    (0..d.len())
        .filter(|&i| keep(i))
        .min_by(|&a, &b| d[a].total_cmp(&d[b]))
        .unwrap()
}

/// One update of `rule` with sample `k` of the pool (LVQ1- or GLVQ-type).
fn step<R: RelevanceRule>(
    s: &Setup,
    rule: &mut R,
    lambda: &mut Vec<f64>,
    d: &mut [f64],
    buf: &mut Vec<f64>,
    k: usize,
    glvq: bool,
) {
    let (x, y) = &s.samples[k % s.samples.len()];
    distances(x, &s.protos, lambda, d);
    let event = if glvq {
        let j = argmin(d, |i| s.labels[i] == *y);
        let kk = argmin(d, |i| s.labels[i] != *y);
        let g = (d[j] - d[kk]) / (d[j] + d[kk]);
        let f = 1.0 / (1.0 + (-g).exp());
        LvqEvent::Pair {
            correct: j,
            incorrect: kk,
            d_correct: d[j],
            d_incorrect: d[kk],
            dfdg: f * (1.0 - f),
        }
    } else {
        let w = argmin(d, |_| true);
        LvqEvent::Winner {
            winner: w,
            correct: s.labels[w] == *y,
        }
    };
    let judge = LabelJudge {
        labels: &s.labels,
        class: *y,
    };
    let ctx = RelevanceContext {
        step: k as u64,
        sample: x,
        prototypes: &s.protos,
        dim: s.dim,
        relevances: lambda,
        distances: d,
        event,
        judge: &judge,
    };
    if apply_update(rule, &ctx, buf) {
        lambda.clone_from(buf);
    }
}

fn bench_rule<R: RelevanceRule>(c: &mut Criterion, s: &Setup, name: &str, mut rule: R, glvq: bool) {
    let mut lambda = vec![1.0 / s.dim as f64; s.dim];
    let mut d = vec![0.0; s.m];
    let mut buf = Vec::new();
    // warm up the rule's state (FC2's kernels become ready)
    for k in 0..512 {
        step(s, &mut rule, &mut lambda, &mut d, &mut buf, k, glvq);
    }
    let id = format!("{name}/M{}xn{}", s.m, s.dim);
    let mut k = 0usize;
    c.bench_function(&id, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            step(s, &mut rule, &mut lambda, &mut d, &mut buf, black_box(k), glvq);
        })
    });
}

fn rules(c: &mut Criterion) {
    for (m, dim) in [(10, 10), (49, 13)] {
        let s = setup(m, dim);
        // the cost of an update's bookkeeping alone (distances, event, judge)
        bench_rule(c, &s, "none-LVQ1", afford_relevance::seam::NoRelevance, false);
        bench_rule(c, &s, "RLVQ1", Rlvq { beta: 0.01 }, false);
        bench_rule(c, &s, "GRLVQ", Grlvq { beta: 0.01 }, true);
        bench_rule(c, &s, "FC1LVQ1", Fc1::new(s.labels.clone()), false);
        bench_rule(c, &s, "FC1GLVQ", Fc1::new(s.labels.clone()), true);
        bench_rule(c, &s, "FC2LVQ1", Fc2::supervised(s.labels.clone()), false);
        bench_rule(c, &s, "FC2GLVQ", Fc2::supervised(s.labels.clone()), true);
        bench_rule(c, &s, "FC2LVQ1-selfsup", Fc2::self_supervised(s.m, s.dim), false);

        let wins: Vec<u64> = (0..s.m as u64).map(|i| 1 + i % 4).collect();
        let classes: Vec<Option<usize>> = s.labels.iter().map(|&c| Some(c)).collect();
        c.bench_function(&format!("FC1-classification-time/M{}xn{}", s.m, s.dim), |b| {
            b.iter(|| fc1_relevances(black_box(&s.protos), s.dim, &classes, &wins))
        });

        let per_class = s.m.div_ceil(s.classes);
        let mut srng = Srng::new(
            s.protos.clone(),
            s.dim,
            s.labels.clone(),
            SrngParams::annealed(per_class, 1000),
        )
        .unwrap();
        let mut k = 0usize;
        c.bench_function(&format!("SRNG-partial_fit/M{}xn{}", s.m, s.dim), |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                let (x, y) = &s.samples[k % s.samples.len()];
                srng.partial_fit(black_box(x), *y).unwrap();
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_millis(800));
    targets = rules
}
criterion_main!(benches);
