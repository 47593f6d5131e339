//! Scoring a self-supervised learner against ground truth (Sec. 7.2.2 with
//! notes.md): class discovery in the output view and class prediction
//! from the input view. Ground truth is used here only, never in training.

use serde::{Deserialize, Serialize};

use crate::classify::CrossViewClassifier;
use crate::error::{LearnerError, Result};

/// Class discovery and prediction rates on a test set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// Number of discovered classes `k*`.
    pub k_star: usize,
    /// Fraction of test samples whose output-view sample falls in a
    /// meta-cluster labelled with the sample's ground truth.
    pub discovery: f64,
    /// Fraction of test samples for which the cluster predicted from the
    /// input view equals the cluster of the output sample *and* that
    /// cluster's label equals the ground truth.
    pub prediction: f64,
}

/// Labels every meta-cluster with the ground-truth class most frequent
/// among the training samples whose output-view BMU lies in it (ties go to
/// the smaller class index); a cluster that no training sample reaches is
/// unlabelled (`None`) and never counts as correct.
pub fn label_clusters<Y: AsRef<[f64]>>(
    classifier: &CrossViewClassifier,
    outputs: &[Y],
    labels: &[usize],
) -> Result<Vec<Option<usize>>> {
    if outputs.len() != labels.len() {
        return Err(LearnerError::DimensionMismatch {
            what: "training labels".into(),
            expected: outputs.len(),
            got: labels.len(),
        });
    }
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let mut counts = vec![vec![0usize; classes]; classifier.k_star()];
    for (y, &l) in outputs.iter().zip(labels) {
        counts[classifier.output_cluster(y.as_ref())?][l] += 1;
    }
    Ok(counts
        .iter()
        .map(|c| {
            let mut best: Option<(usize, usize)> = None;
            for (l, &n) in c.iter().enumerate() {
                if n > 0 && best.is_none_or(|(_, b)| n > b) {
                    best = Some((l, n));
                }
            }
            best.map(|b| b.0)
        })
        .collect())
}

/// Scores a classifier: clusters are labelled from the training outputs,
/// then class discovery and class prediction are measured on the test set.
pub fn score<X: AsRef<[f64]>, Y: AsRef<[f64]>, Z: AsRef<[f64]>>(
    classifier: &CrossViewClassifier,
    train_outputs: &[Z],
    train_labels: &[usize],
    test_inputs: &[X],
    test_outputs: &[Y],
    test_labels: &[usize],
) -> Result<Scores> {
    if test_inputs.len() != test_outputs.len() || test_inputs.len() != test_labels.len() {
        return Err(LearnerError::DimensionMismatch {
            what: "test set (inputs, outputs, labels)".into(),
            expected: test_inputs.len(),
            got: test_outputs.len().min(test_labels.len()),
        });
    }
    if test_inputs.is_empty() {
        return Err(LearnerError::InsufficientData(
            "cannot score on an empty test set".into(),
        ));
    }
    let cluster_label = label_clusters(classifier, train_outputs, train_labels)?;
    let (mut found, mut predicted) = (0usize, 0usize);
    for ((x, y), &truth) in test_inputs.iter().zip(test_outputs).zip(test_labels) {
        let actual = classifier.output_cluster(y.as_ref())?;
        let labelled_right = cluster_label[actual] == Some(truth);
        if labelled_right {
            found += 1;
            if classifier.predict(x.as_ref())?.class == Some(actual) {
                predicted += 1;
            }
        }
    }
    let n = test_inputs.len() as f64;
    Ok(Scores {
        k_star: classifier.k_star(),
        discovery: found as f64 / n,
        prediction: predicted as f64 / n,
    })
}
