//! Prints the output features selected at each refresh of
//! `OutputRelevanceFeedback` (one line per change) and the final k*.
//! `cargo run --release -p afford-learner --example debug_feedback -- EPOCHS SEED`
use afford_learner::discovery::OutputRelevanceFeedback;
use afford_learner::prelude::*;
use rand::seq::SliceRandom;
use rand::SeedableRng;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let epochs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(100);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let five = args.next().is_some();
    let data = if five {
        five_blobs(seed)
    } else {
        three_class_dual_view(seed)
    };
    let mut order: Vec<usize> = (0..data.len()).collect();
    order.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    let n = data.len() * 9 / 10;
    let tr = data.select(&order[..n]);
    let planned = (epochs * tr.len()) as u64;
    let mut p = LearnerParams::thesis(LearnerKind::SsLvq, 13, 13, planned);
    p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.inputs)?);
    p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&tr.outputs)?);
    p.seed = seed;
    let mut l = SelfSupervisedLearner::new(p)?;
    let mut fb = OutputRelevanceFeedback::new(tr.len() as u64, 49)?;
    let mut last = String::new();
    for e in 0..epochs {
        for i in 0..tr.len() {
            fb.partial_fit(&mut l, &tr.inputs[i], &tr.outputs[i])?;
        }
        let sel: Vec<usize> = l
            .output()
            .codebook()
            .relevances()
            .iter()
            .enumerate()
            .filter(|(_, &v)| v > 0.0)
            .map(|(i, _)| i)
            .collect();
        let s = format!("{sel:?}");
        if s != last {
            let c = l.classifier_with_wins(ClassifierParams::default(), fb.window_wins())?;
            println!("epoch {e}: {s} k*={}", c.k_star());
            last = s;
        }
    }
    for cluster_on in [ClusterOn::Winners, ClusterOn::AboveMeanWins] {
        let c = l.classifier_with_wins(
            ClassifierParams {
                cluster_on,
                ..Default::default()
            },
            fb.window_wins(),
        )?;
        println!(
            "{cluster_on:?}: k*={} votes {:?}",
            c.k_star(),
            c.meta_clustering().votes
        );
    }
    Ok(())
}

/// The five-class set of `kstar_study`.
fn five_blobs(seed: u64) -> DualViewData {
    use rand_distr::{Distribution, Normal};
    const OUT: [[f64; 2]; 5] = [[0.2, 0.2], [0.8, 0.2], [0.5, 0.5], [0.2, 0.8], [0.8, 0.8]];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let core = Normal::new(0.0, 0.0005f64.sqrt()).unwrap();
    let noise: Vec<Normal<f64>> = afford_learner::synthetic::three_class_noise_variances()
        .iter()
        .map(|v| Normal::new(0.0, v.sqrt()).unwrap())
        .collect();
    let mut d = DualViewData {
        inputs: Vec::new(),
        outputs: Vec::new(),
        labels: Vec::new(),
    };
    for (class, c) in OUT.iter().enumerate() {
        for _ in 0..33 {
            let mut view = || {
                let x1 = c[0] + core.sample(&mut rng);
                let mut v = vec![x1, c[1] + core.sample(&mut rng)];
                v.extend(noise.iter().map(|n| x1 + n.sample(&mut rng)));
                v
            };
            let (x, y) = (view(), view());
            d.inputs.push(x);
            d.outputs.push(y);
            d.labels.push(class);
        }
    }
    d
}
