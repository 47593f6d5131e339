//! The online evaluation's cost (Sec. 7.2.2): one whole (trial, fold) run of
//! a self-supervised learner on the three-class set over 2 epochs with all
//! its checkpoints, and of the supervised GLVQ for comparison.
//! `cargo bench -p afford-experiments --bench online`.

use afford_experiments::online::{evaluate_online, DualView, GridLearner, OnlineProtocol, Rates};
use criterion::{criterion_group, criterion_main, Criterion};
use indicatif::ProgressBar;

fn bench(c: &mut Criterion) {
    let data = DualView::three_class(1);
    // Ten (trial, fold) runs of one learner on one thread, 59 checkpoints each.
    let protocol = OnlineProtocol {
        folds: 10,
        trials: 1,
        epochs: 2,
        every: 3,
        rates: Rates::three_class(0.5),
        output_relevance_every: Some(89),
        glvq_gradient: afford_learner::lvq::GlvqGradient::AsPrinted,
        glvq_sigmoid: afford_learner::lvq::GlvqSigmoid::Constant,
        leave_one_group_out: false,
        edge_votes: afford_learner::meta::EdgeVotes::Ignore,
        seed: 1,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut g = c.benchmark_group("online_3class_2ep_10folds");
    g.sample_size(10);
    for name in ["SSSOM", "SSGLVQ", "GLVQ"] {
        let l = [GridLearner::parse(name).unwrap()];
        g.bench_function(name, |b| {
            b.iter(|| pool.install(|| evaluate_online(&data, &l, &protocol, &ProgressBar::hidden(), &|_| {}).unwrap()))
        });
    }
    g.finish();
}

// This crate's plotters build draws text with fonts registered at run time
// (ab_glyph), which criterion's own plots do not do: keep its reports textual.
criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
