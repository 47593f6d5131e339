//! The relevance rules of `afford-relevance` plugged into the learners of
//! `afford-learner` (Table 7.2's supervised family and the self-supervised
//! learner of Sec. 5.3.1): on data where only features 1–2 carry the class
//! and features 3–10 are noise, every rule moves most weight onto 1–2.

use afford_learner::codebook::Codebook;
use afford_learner::lattice::{Lattice, LatticeShape};
use afford_learner::learner::{LearnerKind, LearnerParams, SelfSupervisedLearner};
use afford_learner::lvq::{balanced_labels, GlvqGradient, LvqParams, LvqRule, SupervisedLvq};
use afford_learner::scaling::MinMaxScaler;
use afford_learner::schedule::Schedule;
use afford_learner::synthetic::three_class_dual_view;
use afford_learner::view::Scaling;
use afford_relevance::any::AnyRule;
use afford_relevance::fc1::{fc1_relevances, Fc1};
use afford_relevance::fc2::Fc2;
use afford_relevance::grlvq::Grlvq;
use afford_relevance::rlvq::Rlvq;
use afford_relevance::seam::RelevanceRule;
use afford_relevance::srng::{Srng, SrngParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DIM: usize = 10;

/// Two classes: features 0–1 are Gaussian blobs at 0.3 and 0.7 (s.d.
/// 0.07), features 2–9 uniform noise in [0, 1].
fn data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<usize>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = move |rng: &mut ChaCha8Rng| {
        let u: f64 = rng.random::<f64>().max(1e-300);
        let v: f64 = rng.random();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for i in 0..n {
        let c = i % 2;
        let x: Vec<f64> = (0..DIM)
            .map(|l| {
                if l < 2 {
                    0.3 + 0.4 * c as f64 + 0.07 * normal(&mut rng)
                } else {
                    rng.random()
                }
            })
            .collect();
        xs.push(x);
        ys.push(c);
    }
    (xs, ys)
}

/// 10 prototypes, classes alternating, each at a training sample of its class.
fn initial(xs: &[Vec<f64>], ys: &[usize]) -> (Codebook, Vec<usize>) {
    let labels = balanced_labels(10, 2);
    let mut w = Vec::new();
    for (k, &c) in labels.iter().enumerate() {
        let i = (0..xs.len()).filter(|&i| ys[i] == c).nth(k).unwrap();
        w.extend_from_slice(&xs[i]);
    }
    let lattice = Lattice::new(1, 10, LatticeShape::Rectangular).unwrap();
    (Codebook::from_prototypes(lattice, DIM, w).unwrap(), labels)
}

fn train<R: RelevanceRule>(rule: LvqRule, relevance: R, epochs: usize) -> SupervisedLvq<R> {
    let (xs, ys) = data(200, 1);
    let (cb, labels) = initial(&xs, &ys);
    let params = LvqParams {
        rule,
        alpha: Schedule::Constant(0.1),
    };
    let mut lvq = SupervisedLvq::with_relevance(cb, labels, params, relevance).unwrap();
    for _ in 0..epochs {
        for (x, &y) in xs.iter().zip(&ys) {
            lvq.partial_fit(x, y).unwrap();
        }
    }
    lvq
}

fn informative_share(lambda: &[f64]) -> f64 {
    assert!(lambda.iter().all(|v| v.is_finite() && *v >= 0.0), "{lambda:?}");
    assert!((lambda.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{lambda:?}");
    lambda[0] + lambda[1]
}

fn accuracy(predict: impl Fn(&[f64]) -> usize) -> f64 {
    let (xs, ys) = data(400, 99);
    xs.iter().zip(&ys).filter(|(x, &y)| predict(x) == y).count() as f64 / xs.len() as f64
}

#[test]
fn every_rule_finds_the_two_informative_features_in_supervised_lvq() {
    let lvq1 = LvqRule::Lvq1;
    let glvq = LvqRule::glvq();
    let labels = balanced_labels(10, 2);
    let cases: Vec<(LvqRule, AnyRule, &str, f64)> = vec![
        (lvq1, Rlvq { beta: 0.01 }.into(), "RLVQ1", 0.5),
        (glvq, Grlvq { beta: 0.01 }.into(), "GRLVQ", 0.5),
        (lvq1, Fc1::new(labels.clone()).into(), "FC1LVQ1", 0.5),
        (glvq, Fc1::new(labels.clone()).into(), "FC1GLVQ", 0.5),
        (lvq1, Fc2::supervised(labels.clone()).into(), "FC2LVQ1", 0.5),
        (glvq, Fc2::supervised(labels.clone()).into(), "FC2GLVQ", 0.5),
    ];
    for (rule, relevance, name, share) in cases {
        let lvq = train(rule, relevance, 5);
        assert_eq!(lvq.name(), name);
        let lambda = lvq.codebook().relevances();
        let s = informative_share(lambda);
        assert!(s > share, "{name}: features 1–2 have {s:.3} of the weight: {lambda:?}");
        let acc = accuracy(|x| lvq.predict(x).unwrap());
        assert!(acc > 0.9, "{name}: accuracy {acc}");
    }
}

#[test]
fn rules_beat_the_uniform_metric_in_one_short_epoch() {
    // one epoch (Sec. 7.1.3's short regime): the adapted metric is at least
    // as accurate as plain LVQ1 on the noisy features
    let plain = train(LvqRule::Lvq1, afford_relevance::seam::NoRelevance, 1);
    let plain_acc = accuracy(|x| plain.predict(x).unwrap());
    let fc2 = train(LvqRule::Lvq1, Fc2::supervised(balanced_labels(10, 2)), 1);
    let fc2_acc = accuracy(|x| fc2.predict(x).unwrap());
    assert!(fc2_acc + 0.02 >= plain_acc, "FC2LVQ1 {fc2_acc} vs LVQ1 {plain_acc}");
    assert!(informative_share(fc2.codebook().relevances()) > 0.5);
}

#[test]
fn fc1_at_classification_time_over_a_trained_lvq() {
    // FRC (Sec. 5.3.2): FC1 over the labelled, non-culled prototypes with
    // p^i from the learner's correct-win counts
    let lvq = train(LvqRule::Lvq1, afford_relevance::seam::NoRelevance, 3);
    let wins = lvq.correct_wins();
    let classes: Vec<Option<usize>> = lvq
        .labels()
        .iter()
        .zip(wins)
        .map(|(&c, &w)| (w > 0).then_some(c))
        .collect();
    let cb = lvq.codebook();
    let lambda = fc1_relevances(cb.prototypes(), cb.dim(), &classes, wins);
    assert!(informative_share(&lambda) > 0.5, "{lambda:?}");
}

#[test]
fn srng_finds_the_two_informative_features() {
    let (xs, ys) = data(200, 1);
    let (cb, labels) = initial(&xs, &ys);
    let params = SrngParams::annealed(5, 5 * xs.len() as u64);
    let mut s = Srng::new(cb.prototypes().to_vec(), DIM, labels, params).unwrap();
    for _ in 0..5 {
        for (x, &y) in xs.iter().zip(&ys) {
            s.partial_fit(x, y).unwrap();
        }
    }
    let share = informative_share(s.relevances());
    assert!(share > 0.5, "{:?}", s.relevances());
    assert!(accuracy(|x| s.predict(x).unwrap()) > 0.9);
}

#[test]
fn fc2_in_the_self_supervised_learner() {
    // Sec. 5.3.1: FC2 without labels, w_J and w_K from the φ thresholds;
    // on the three-class set of Sec. 7.2.1.1 features 1–2 carry the class
    // and features 3–13 are increasingly noisy copies of feature 1.
    let data = three_class_dual_view(3);
    for kind in [LearnerKind::SsLvq, LearnerKind::SsGlvq] {
        let epochs = 10;
        let mut p = LearnerParams::thesis(kind, 13, 13, (epochs * data.len()) as u64);
        p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
        p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
        let m = p.input.rows * p.input.cols;
        let mut l = SelfSupervisedLearner::with_relevance(p, Fc2::self_supervised(m, 13)).unwrap();
        for _ in 0..epochs {
            for i in 0..data.len() {
                l.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
            }
        }
        let lambda = l.input().codebook().relevances();
        assert!(lambda.iter().all(|v| v.is_finite() && *v >= 0.0), "{lambda:?}");
        assert!(l.relevance().updates() > 0, "{kind:?}: FC2 never scored");
        // the noisy copies of feature 1 (features 3–13) carry some class
        // information too, decreasingly; feature 1 itself is the most relevant
        assert!(lambda[0] + lambda[1] > 0.3, "{kind:?}: {lambda:?}");
        assert!(lambda[2..].iter().all(|&v| v < lambda[0]), "{kind:?}: {lambda:?}");
    }
}

#[test]
fn the_glvq_gradient_choice_matters_only_under_an_adapting_metric() {
    // Self-supervised GLVQ (Eqs. 4.51–4.52): with the Euclidean metric the
    // two readings of the prototype step are one update (bit-identical
    // learners); with FC2 adapting the input metric they differ.
    let data = three_class_dual_view(5);
    let epochs = 4;
    let train = |gradient: GlvqGradient, fc2: bool| {
        let mut p = LearnerParams::thesis(LearnerKind::SsGlvq, 13, 13, (epochs * data.len()) as u64);
        p.glvq_gradient = gradient;
        // A constant steepness keeps the GLVQ steps large enough over four
        // epochs for the two readings to part.
        p.glvq_sigmoid = afford_learner::lvq::GlvqSigmoid::Constant;
        p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
        p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
        let m = p.input.rows * p.input.cols;
        let rule = if fc2 {
            AnyRule::Fc2(Fc2::self_supervised(m, 13))
        } else {
            AnyRule::None
        };
        let mut l = SelfSupervisedLearner::with_relevance(p, rule).unwrap();
        for _ in 0..epochs {
            for i in 0..data.len() {
                l.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
            }
        }
        l.input().codebook().prototypes().to_vec()
    };
    assert_eq!(
        train(GlvqGradient::AsPrinted, false),
        train(GlvqGradient::RelevanceWeighted, false)
    );
    let (printed, weighted) = (
        train(GlvqGradient::AsPrinted, true),
        train(GlvqGradient::RelevanceWeighted, true),
    );
    assert!(weighted.iter().all(|v| v.is_finite()));
    let moved: f64 = printed.iter().zip(&weighted).map(|(a, b)| (a - b).abs()).sum();
    assert!(
        moved > 1e-3,
        "the readings gave the same prototypes under FC2 ({moved})"
    );
}

#[test]
fn trained_rules_survive_a_json_round_trip() {
    let labels = balanced_labels(10, 2);
    for rule in [
        AnyRule::Rlvq(Rlvq { beta: 0.1 }),
        AnyRule::Grlvq(Grlvq { beta: 0.1 }),
        AnyRule::Fc1(Fc1::new(labels.clone())),
        AnyRule::Fc2(Fc2::supervised(labels.clone())),
    ] {
        let base = if matches!(rule, AnyRule::Grlvq(_)) {
            LvqRule::glvq()
        } else {
            LvqRule::Lvq1
        };
        let lvq = train(base, rule, 1);
        let json = serde_json::to_string(lvq.relevance()).unwrap();
        let back: AnyRule = serde_json::from_str(&json).unwrap();
        assert_eq!(&back, lvq.relevance());
    }
    let srng = Srng::new(vec![0.0, 1.0], 1, vec![0, 1], SrngParams::default()).unwrap();
    let back: Srng = serde_json::from_str(&serde_json::to_string(&srng).unwrap()).unwrap();
    assert_eq!(back, srng);
}
