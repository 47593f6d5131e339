//! Feature relevance at classification time (FRC, Sec. 5.3.2): FC1
//! (Eqs. 5.9–5.12) over the labelled, non-culled input prototypes of a
//! trained learner, without the running average of Eq. 5.13 (notes.md).

use afford_relevance::fisher::{fisher_scores, normalise, WeightedPrototypes};

use crate::classify::CrossViewClassifier;

/// The FC1 relevance weights of the input view for `classifier`: each
/// labelled prototype that is not culled (Eq. 4.37) belongs to the class
/// its label gives (Eq. 4.36), with weight `p^i` proportional to the
/// number of training samples it won; class priors `N^c/N` are the classes'
/// shares of those wins. A prototype that never won gets no weight. The
/// weights are non-negative and sum to 1; install them with
/// [`CrossViewClassifier::set_input_relevances`].
///
/// ```
/// use afford_learner::prelude::*;
/// use afford_learner::frc::frc_relevances;
/// let data = three_class_dual_view(2);
/// let mut p = LearnerParams::thesis(LearnerKind::SsSom, 13, 13, 198);
/// p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
/// p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
/// let mut l = SelfSupervisedLearner::new(p).unwrap();
/// for _ in 0..2 {
///     for i in 0..data.len() {
///         l.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
///     }
/// }
/// let mut c = l.classifier(ClassifierParams::default()).unwrap();
/// let lambda = frc_relevances(&c);
/// assert!((lambda.iter().sum::<f64>() - 1.0).abs() < 1e-9);
/// c.set_input_relevances(&lambda).unwrap();
/// ```
pub fn frc_relevances(classifier: &CrossViewClassifier) -> Vec<f64> {
    let cb = classifier.input_codebook();
    let m = cb.len();
    let classes: Vec<Option<usize>> = (0..m)
        .map(|i| {
            if classifier.culled()[i] {
                None
            } else {
                classifier.label(i)
            }
        })
        .collect();
    let weights: Vec<f64> = cb.wins().iter().map(|&w| w as f64).collect();
    let mut priors = vec![0.0; classifier.k_star()];
    for (c, w) in classes.iter().zip(&weights) {
        if let Some(c) = c {
            priors[*c] += w;
        }
    }
    let scores = fisher_scores(&WeightedPrototypes {
        prototypes: cb.prototypes(),
        dim: cb.dim(),
        classes: &classes,
        weights: &weights,
        priors: &priors,
    });
    normalise(&scores)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prelude::*;

    #[test]
    fn frc_favours_the_informative_input_dimensions() {
        // Dims 1–2 of the input view carry the class; dims 3–13 add noise of
        // growing variance to dim 1 (Sec. 7.2.1.1), so FC1 should rank dim 2
        // (pure signal) far above the noisiest dimensions.
        let data = three_class_dual_view(5);
        let mut p = LearnerParams::thesis(LearnerKind::SsSom, 13, 13, 990);
        p.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
        p.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
        let mut l = SelfSupervisedLearner::new(p).unwrap();
        for _ in 0..10 {
            for i in 0..data.len() {
                l.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
            }
        }
        let c = l.classifier(ClassifierParams::default()).unwrap();
        let lambda = frc_relevances(&c);
        assert!(lambda.iter().all(|v| v.is_finite() && *v >= 0.0));
        assert!((lambda.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let noisy_mean = lambda[8..].iter().sum::<f64>() / 5.0;
        assert!(lambda[1] > 2.0 * noisy_mean, "{lambda:?}");
    }
}
