//! Self-supervised LVQ1 over a long run on the three-class data of Sec.
//! 7.2.1.1: counts of attracting and repelling updates (Eq. 4.48), the
//! Hellinger statistics, scores and prototypes pushed out of the data, every
//! 20 epochs. With `shrink`, the output radius keeps falling through the
//! self-supervised phase (the project's first default); without it, it
//! settles by the phase switch (the current default). See docs/kstar.md.
//!
//! `cargo run --release -p afford-learner --example sslvq_stability -- [EPOCHS] [shrink]`

use afford_learner::prelude::*;
fn main() -> Result<()> {
    let epochs: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(100);
    let data = three_class_dual_view(2);
    let n = data.len() as u64;
    let planned = epochs as u64 * n;
    let mut p = LearnerParams::thesis(LearnerKind::SsLvq, 13, 13, planned)
        .with_switch(PhaseSwitch::AtFraction { fraction: 0.1, planned })
        .with_output_relevance(n);
    if std::env::args().nth(2).as_deref() == Some("shrink") {
        p.output_radius = Schedule::linear(
            afford_learner::learner::RADIUS_START,
            afford_learner::learner::RADIUS_END,
            planned,
        );
    }
    p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs)?);
    p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs)?);
    let mut l = SelfSupervisedLearner::new(p)?;
    let (mut att, mut rep, mut none) = (0, 0, 0);
    for e in 0..epochs {
        for i in 0..data.len() {
            let r = l.partial_fit(&data.inputs[i], &data.outputs[i])?;
            if let (Some(d), Some(t)) = (r.hellinger, l.hellinger_stats().thresholds()) {
                if d < t.lower {
                    att += 1
                } else if d >= t.upper {
                    rep += 1
                } else {
                    none += 1
                }
            }
        }
        if e % 20 == 19 || e == epochs - 1 {
            let c = l.classifier(ClassifierParams::default())?;
            let s = score(
                &c,
                &data.outputs,
                &data.labels,
                &data.inputs,
                &data.outputs,
                &data.labels,
            )?;
            let st = l.hellinger_stats();
            println!(
                "epoch {e}: att {att} rep {rep} none {none} m={:.3} s={:.3} {s:?}",
                st.mean(),
                st.std_dev()
            );
            let cb = l.input().codebook();
            let far = (0..cb.len())
                .filter(|&j| cb.prototype(j).iter().any(|v| *v < -0.5 || *v > 1.5))
                .count();
            let labels: Vec<String> = (0..cb.len())
                .map(|j| c.label(j).map_or("-".into(), |x| x.to_string()))
                .collect();
            println!("   far-out prototypes {far}; labels {}", labels.join(""));
            let preds: Vec<String> = data
                .inputs
                .iter()
                .step_by(11)
                .map(|x| c.predict(x).unwrap().bmu.to_string())
                .collect();
            println!("   bmus of every 11th sample: {}", preds.join(","));
        }
    }
    Ok(())
}
