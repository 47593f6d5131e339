//! End to end across crates: every self-supervised variant, trained online
//! on the three-class dual-view data of Sec. 7.2.1.1 with the project's
//! recommended setting (100 epochs, the switch at ⅒, output-view relevance
//! fed back every epoch), discovers k* = 3 on every fold and predicts
//! held-out samples far above chance (1/3).

use afford_experiments::split::stratified_holdout;
use afford_learner::prelude::*;

fn run(kind: LearnerKind, fold_seed: u64) -> Scores {
    let data = three_class_dual_view(fold_seed);
    let (train, test) = stratified_holdout(&data.labels, 0.1, fold_seed);
    let (tr, te) = (data.select(&train), data.select(&test));
    let epochs = 100;
    let planned = (epochs * tr.len()) as u64;
    let mut p = LearnerParams::thesis(kind, 13, 13, planned)
        .with_switch(PhaseSwitch::AtFraction { fraction: 0.1, planned })
        .with_output_relevance(tr.len() as u64);
    p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.inputs).unwrap());
    p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.outputs).unwrap());
    p.seed = fold_seed;
    let mut l = SelfSupervisedLearner::new(p).unwrap();
    for _ in 0..epochs {
        for i in 0..tr.len() {
            l.partial_fit(&tr.inputs[i], &tr.outputs[i]).unwrap();
        }
    }
    let c = l.classifier(ClassifierParams::default()).unwrap();
    score(&c, &tr.outputs, &tr.labels, &te.inputs, &te.outputs, &te.labels).unwrap()
}

#[test]
fn every_variant_discovers_three_classes_and_predicts_them() {
    for kind in LearnerKind::ALL {
        let scores: Vec<Scores> = (1..=5).map(|s| run(kind, s)).collect();
        let ks: Vec<usize> = scores.iter().map(|s| s.k_star).collect();
        let discovery = scores.iter().map(|s| s.discovery).sum::<f64>() / scores.len() as f64;
        let prediction = scores.iter().map(|s| s.prediction).sum::<f64>() / scores.len() as f64;
        println!(
            "{:<8} k* {:?} discovery {:.3} prediction {:.3}",
            kind.short_name(),
            ks,
            discovery,
            prediction
        );
        assert!(ks.iter().all(|&k| k == 3), "{kind:?}: k* = {ks:?}");
        assert!(discovery > 0.9, "{kind:?}: discovery {discovery}");
        assert!(prediction > 0.7, "{kind:?}: prediction {prediction} (chance is 1/3)");
    }
}
