//! Class discovery on the three-class set under different output-relevance
//! refresh intervals: `cargo run --release -p afford-experiments --example
//! online_knobs -- EPOCHS TRIALS REFRESH...` (REFRESH in samples, `none` for
//! the thesis's fixed output metric). Prints end-of-training discovery,
//! the best discovery in the first half, and the mean k* at the end for
//! (SOM → SOM) ⇔ SOM. Used for docs/results/synthetic.md.

use afford_experiments::online::{evaluate_online, GridLearner, Preset, Variant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let epochs: usize = args.first().map_or(Ok(2), |s| s.parse())?;
    let trials: usize = args.get(1).map_or(Ok(3), |s| s.parse())?;
    let learner = GridLearner::parse("SSSOM")?;
    for refresh in args.iter().skip(2) {
        let mut p = Preset::three_class(epochs, 1);
        p.protocol.trials = trials;
        p.protocol.output_relevance_every = if refresh == "none" {
            None
        } else {
            Some(refresh.parse()?)
        };
        let r = evaluate_online(
            &p.data,
            &[learner],
            &p.protocol,
            &indicatif::ProgressBar::hidden(),
            &|_| {},
        )?;
        let c = r.curve(learner, Variant::ALL[0]).expect("curve");
        let half = r.mean_run_length / 2.0;
        let best = c
            .steps
            .iter()
            .zip(&c.discovery_mean)
            .filter(|(s, _)| **s <= half)
            .map(|(_, d)| *d)
            .fold(0.0f64, f64::max);
        println!(
            "refresh {refresh:>5}: discovery end {:.3}, best in first half {best:.3}, k* end {:.2}",
            c.discovery_mean.last().unwrap(),
            c.k_star_mean.last().unwrap()
        );
    }
    Ok(())
}
