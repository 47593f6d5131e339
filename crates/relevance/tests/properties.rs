//! Property tests: whatever the codebook, samples and events, every rule's
//! weights (after the learner's clamping and normalisation, `apply_update`)
//! stay finite, non-negative and sum to 1; FC1 at classification time and
//! SRNG likewise. Because the seam alone would guarantee that, each rule's
//! raw update (before the seam) is also checked against its own equation.

use afford_relevance::any::AnyRule;
use afford_relevance::fc1::{fc1_relevances, Fc1};
use afford_relevance::fc2::Fc2;
use afford_relevance::grlvq::Grlvq;
use afford_relevance::rlvq::Rlvq;
use afford_relevance::seam::{apply_update, LabelJudge, LvqEvent, RelevanceContext, RelevanceRule};
use afford_relevance::srng::{Srng, SrngParams};
use proptest::prelude::*;

fn valid(lambda: &[f64]) -> bool {
    lambda.iter().all(|v| v.is_finite() && *v >= 0.0) && (lambda.iter().sum::<f64>() - 1.0).abs() < 1e-9
}

fn distances(x: &[f64], protos: &[f64], lambda: &[f64]) -> Vec<f64> {
    protos
        .chunks_exact(x.len())
        .map(|w| {
            x.iter()
                .zip(w)
                .zip(lambda)
                .map(|((a, b), l)| l * (a - b) * (a - b))
                .filter(|v| !v.is_nan())
                .sum()
        })
        .collect()
}

fn argmin(d: &[f64], keep: impl Fn(usize) -> bool) -> Option<usize> {
    (0..d.len()).filter(|&i| keep(i)).min_by(|&a, &b| d[a].total_cmp(&d[b]))
}

/// Drives `rule` through `samples` with fixed prototypes, LVQ1- or
/// GLVQ-type events, checking λ after every update.
fn drive(mut rule: AnyRule, protos: &[f64], labels: &[usize], dim: usize, samples: &[(Vec<f64>, usize)], glvq: bool) {
    let mut lambda = vec![1.0 / dim as f64; dim];
    let mut buf = Vec::new();
    for (step, (x, y)) in samples.iter().enumerate() {
        let d = distances(x, protos, &lambda);
        let event = if glvq {
            let (Some(j), Some(k)) = (argmin(&d, |i| labels[i] == *y), argmin(&d, |i| labels[i] != *y)) else {
                continue;
            };
            let (dj, dk) = (d[j], d[k]);
            let g = if dj + dk > 0.0 { (dj - dk) / (dj + dk) } else { 0.0 };
            let f = 1.0 / (1.0 + (-g).exp());
            LvqEvent::Pair {
                correct: j,
                incorrect: k,
                d_correct: dj,
                d_incorrect: dk,
                dfdg: f * (1.0 - f),
            }
        } else {
            let w = argmin(&d, |_| true).unwrap();
            LvqEvent::Winner {
                winner: w,
                correct: labels[w] == *y,
            }
        };
        let judge = LabelJudge { labels, class: *y };
        let ctx = RelevanceContext {
            step: step as u64,
            sample: x,
            prototypes: protos,
            dim,
            relevances: &lambda,
            distances: &d,
            event,
            judge: &judge,
        };
        if apply_update(&mut rule, &ctx, &mut buf) {
            lambda.clone_from(&buf);
        }
        prop_assert_valid(&lambda);
    }
}

fn prop_assert_valid(lambda: &[f64]) {
    assert!(valid(lambda), "{lambda:?}");
}

/// `(dim, prototypes, labels, labelled samples)`.
type Case = (usize, Vec<f64>, Vec<usize>, Vec<(Vec<f64>, usize)>);

fn setup() -> impl Strategy<Value = Case> {
    (1usize..5, 2usize..7).prop_flat_map(|(dim, m)| {
        let value = prop_oneof![8 => -2.0f64..2.0, 1 => Just(0.5), 1 => Just(f64::NAN)];
        (
            Just(dim),
            prop::collection::vec(-2.0f64..2.0, m * dim),
            prop::collection::vec(0usize..3, m),
            prop::collection::vec((prop::collection::vec(value, dim), 0usize..3), 1..40),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn every_rule_keeps_weights_a_distribution((dim, protos, labels, samples) in setup(), glvq: bool) {
        let m = labels.len();
        for rule in [
            AnyRule::Rlvq(Rlvq { beta: 0.5 }),
            AnyRule::Grlvq(Grlvq { beta: 0.5 }),
            AnyRule::Fc1(Fc1::new(labels.clone())),
            AnyRule::Fc2(Fc2::supervised(labels.clone())),
            AnyRule::Fc2(Fc2::self_supervised(m, dim)),
        ] {
            drive(rule, &protos, &labels, dim, &samples, glvq);
        }
    }

    #[test]
    fn fc1_at_classification_time_is_a_distribution(
        (dim, protos, labels, _s) in setup(),
        wins in prop::collection::vec(0u64..5, 6),
        culled in prop::collection::vec(any::<bool>(), 6),
    ) {
        let classes: Vec<Option<usize>> = labels.iter().zip(&culled).map(|(&c, &x)| (!x).then_some(c)).collect();
        let l = fc1_relevances(&protos, dim, &classes, &wins);
        prop_assert!(valid(&l), "{:?}", l);
    }

    #[test]
    fn srng_keeps_weights_a_distribution((dim, protos, labels, samples) in setup()) {
        let classes: std::collections::BTreeSet<usize> = labels.iter().copied().collect();
        prop_assume!(classes.len() >= 2);
        let params = SrngParams { beta: 0.5, ..SrngParams::annealed(2, 20) };
        let mut s = Srng::new(protos, dim, labels.clone(), params).unwrap();
        for (x, y) in &samples {
            let r = s.partial_fit(x, *y);
            if labels.contains(y) && !x.iter().all(|v| v.is_nan()) {
                prop_assert!(r.is_ok());
            } else {
                prop_assert!(r.is_err());
            }
            prop_assert!(valid(s.relevances()), "{:?}", s.relevances());
            prop_assert!(s.prototypes().iter().all(|v| v.is_finite()));
        }
    }

    /// The raw updates, before the seam: RLVQ (Eq. 5.1) and GRLVQ (Eqs.
    /// 5.2–5.3) change every known dimension by exactly their formula and
    /// leave missing ones alone; FC1 and FC2 average normalised scores, so
    /// their raw weights are already a distribution.
    #[test]
    fn raw_updates_follow_their_equations((dim, protos, labels, samples) in setup(), glvq: bool) {
        let lambda = vec![1.0 / dim as f64; dim];
        for (step, (x, y)) in samples.iter().enumerate() {
            let d = distances(x, &protos, &lambda);
            let pair = match (argmin(&d, |i| labels[i] == *y), argmin(&d, |i| labels[i] != *y)) {
                (Some(j), Some(k)) if d[j] + d[k] > 0.0 => Some((j, k, d[j], d[k])),
                _ => None,
            };
            let event = match (glvq, pair) {
                (true, Some((j, k, dj, dk))) => {
                    let g = (dj - dk) / (dj + dk);
                    let f = 1.0 / (1.0 + (-g).exp());
                    LvqEvent::Pair { correct: j, incorrect: k, d_correct: dj, d_incorrect: dk, dfdg: f * (1.0 - f) }
                }
                _ => {
                    let w = argmin(&d, |_| true).unwrap();
                    LvqEvent::Winner { winner: w, correct: labels[w] == *y }
                }
            };
            let judge = LabelJudge { labels: &labels, class: *y };
            let ctx = RelevanceContext {
                step: step as u64,
                sample: x,
                prototypes: &protos,
                dim,
                relevances: &lambda,
                distances: &d,
                event,
                judge: &judge,
            };
            let row = |i: usize| &protos[i * dim..(i + 1) * dim];
            let beta = 0.5;
            let mut raw = lambda.clone();
            Rlvq { beta }.update(&ctx, &mut raw);
            if let LvqEvent::Winner { winner, correct } = event {
                for l in 0..dim {
                    let expected = if x[l].is_nan() {
                        lambda[l]
                    } else {
                        let s = beta * (x[l] - row(winner)[l]).powi(2);
                        if correct { lambda[l] - s } else { lambda[l] + s }
                    };
                    prop_assert!((raw[l] - expected).abs() <= 1e-12 * expected.abs().max(1.0), "RLVQ λ_{}: {} vs {}", l, raw[l], expected);
                }
            }
            let mut raw = lambda.clone();
            let changed = Grlvq { beta }.update(&ctx, &mut raw);
            match event {
                LvqEvent::Pair { correct: j, incorrect: k, d_correct: dj, d_incorrect: dk, dfdg } => {
                    let s2 = (dj + dk) * (dj + dk);
                    for l in 0..dim {
                        let expected = if x[l].is_nan() {
                            lambda[l]
                        } else {
                            lambda[l] - beta * dfdg * (dk / s2 * (x[l] - row(j)[l]).powi(2) - dj / s2 * (x[l] - row(k)[l]).powi(2))
                        };
                        prop_assert!((raw[l] - expected).abs() <= 1e-12 * expected.abs().max(1.0), "GRLVQ λ_{}: {} vs {}", l, raw[l], expected);
                    }
                }
                LvqEvent::Winner { .. } => prop_assert!(!changed && raw == lambda, "GRLVQ ignores LVQ1 events"),
            }
            for rule in [AnyRule::Fc1(Fc1::new(labels.clone())), AnyRule::Fc2(Fc2::supervised(labels.clone()))] {
                let mut rule = rule;
                let mut raw = lambda.clone();
                if rule.update(&ctx, &mut raw) {
                    prop_assert!(valid(&raw), "{}: raw {:?}", rule.name("LVQ"), raw);
                }
            }
        }
    }
}
