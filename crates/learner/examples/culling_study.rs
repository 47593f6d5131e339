//! How many input prototypes Eq. 4.37 culls, and what culling does to class
//! prediction, on the three-class dual-view data of Sec. 7.2.1.1 after a
//! long run: 10-fold cross-validation per seed, each learner of the thesis's
//! long regime (SOM, then its second phase after a tenth of the run, output
//! relevance fed back every epoch), under both culling thresholds.
//!
//! `cargo run --release -p afford-learner --example culling_study -- [EPOCHS] [SEEDS]`

use afford_learner::classify::CullThreshold;
use afford_learner::prelude::*;
use rand::seq::SliceRandom;
use rand::SeedableRng;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let epochs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(100);
    let seeds: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(3);
    let folds = 10;
    println!("three-class set, {epochs} epochs, seeds 1..={seeds} × {folds} folds");
    println!("learner                 threshold           folds culling ≥ 1   culled / trained (mean)   k* = 3   prediction plain → PC");
    for kind in LearnerKind::ALL {
        for threshold in [CullThreshold::PopulationMargin, CullThreshold::OwnMean] {
            let (mut runs, mut culling_some, mut culled, mut trained, mut three) = (0, 0, 0usize, 0usize, 0);
            let (mut plain, mut pc) = (0.0, 0.0);
            for seed in 1..=seeds {
                let data = three_class_dual_view(seed);
                let mut order: Vec<usize> = (0..data.len()).collect();
                order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
                for f in 0..folds {
                    let test: Vec<usize> = order.iter().copied().skip(f).step_by(folds).collect();
                    let train: Vec<usize> = order.iter().copied().filter(|i| !test.contains(i)).collect();
                    let (tr, te) = (data.select(&train), data.select(&test));
                    let planned = (epochs * tr.len()) as u64;
                    let mut p = LearnerParams::thesis(kind, 13, 13, planned)
                        .with_switch(PhaseSwitch::AtFraction { fraction: 0.1, planned })
                        .with_output_relevance(tr.len() as u64);
                    p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.inputs)?);
                    p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.outputs)?);
                    p.seed = seed * 100 + f as u64;
                    let mut l = SelfSupervisedLearner::new(p)?;
                    for _ in 0..epochs {
                        for i in 0..tr.len() {
                            l.partial_fit(&tr.inputs[i], &tr.outputs[i])?;
                        }
                    }
                    let params = ClassifierParams {
                        cull_threshold: threshold,
                        ..Default::default()
                    };
                    let mut c = l.classifier(params)?;
                    let have: Vec<usize> = (0..c.input_codebook().len())
                        .filter(|&i| c.posteriors(i).is_some())
                        .collect();
                    let n = have.iter().filter(|&&i| c.culled()[i]).count();
                    runs += 1;
                    culling_some += usize::from(n > 0);
                    culled += n;
                    trained += have.len();
                    three += usize::from(c.k_star() == 3);
                    let s = |c: &CrossViewClassifier| {
                        score(c, &tr.outputs, &tr.labels, &te.inputs, &te.outputs, &te.labels).map(|s| s.prediction)
                    };
                    plain += s(&c)?;
                    c.set_culling(true);
                    pc += s(&c)?;
                }
            }
            println!(
                "{:<23} {:<19} {:>3} / {:<13} {:>6.1} / {:<16.1} {:>3} / {:<3} {:.3} → {:.3}",
                kind.short_name(),
                threshold.name(),
                culling_some,
                runs,
                culled as f64 / runs as f64,
                trained as f64 / runs as f64,
                three,
                runs,
                plain / runs as f64,
                pc / runs as f64
            );
        }
    }
    Ok(())
}
