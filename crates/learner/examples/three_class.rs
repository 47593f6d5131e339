//! Trains every self-supervised variant on the three-class dual-view data
//! of Sec. 7.2.1.1 with 10-fold cross-validation and prints the number of
//! discovered classes, class discovery and class prediction per fold.
//!
//! `cargo run --release -p afford-learner --example three_class -- [EPOCHS] [SEED]`

use afford_learner::prelude::*;
use rand::seq::SliceRandom;
use rand::SeedableRng;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let epochs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(2);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let data = three_class_dual_view(seed);
    let mut order: Vec<usize> = (0..data.len()).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    let folds = 10;
    for kind in LearnerKind::ALL {
        for culling in [false, true] {
            let mut ks = Vec::new();
            let (mut disc, mut pred) = (0.0, 0.0);
            for f in 0..folds {
                let test: Vec<usize> = order.iter().copied().skip(f).step_by(folds).collect();
                let train: Vec<usize> = order.iter().copied().filter(|i| !test.contains(i)).collect();
                let (tr, te) = (data.select(&train), data.select(&test));
                let planned = (epochs * tr.len()) as u64;
                let mut p = LearnerParams::thesis(kind, 13, 13, planned);
                p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.inputs)?);
                p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.outputs)?);
                p.seed = seed * 100 + f as u64;
                let mut l = SelfSupervisedLearner::new(p)?;
                for _ in 0..epochs {
                    for i in 0..tr.len() {
                        l.partial_fit(&tr.inputs[i], &tr.outputs[i])?;
                    }
                }
                let c = l.classifier(ClassifierParams {
                    culling,
                    ..Default::default()
                })?;
                let s = score(&c, &tr.outputs, &tr.labels, &te.inputs, &te.outputs, &te.labels)?;
                ks.push(s.k_star);
                disc += s.discovery / folds as f64;
                pred += s.prediction / folds as f64;
            }
            println!(
                "{:<8} PC={:<5} k*={:?} discovery={:.3} prediction={:.3}",
                kind.short_name(),
                culling,
                ks,
                disc,
                pred
            );
        }
    }
    Ok(())
}
