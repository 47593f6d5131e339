//! The three-class synthetic dual-view data of Sec. 7.2.1.1, generated
//! from a seed (recipe in notes.md).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Co-occurring samples in two views with ground-truth labels (for
/// scoring only: the self-supervised learner never sees them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DualViewData {
    /// Input-view (object feature) samples.
    pub inputs: Vec<Vec<f64>>,
    /// Output-view (effect) samples, row for row co-occurring with `inputs`.
    pub outputs: Vec<Vec<f64>>,
    /// Ground-truth class of each pair, `0..classes`.
    pub labels: Vec<usize>,
}

impl DualViewData {
    /// Number of sample pairs.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// A subset by row indices, in the given order.
    pub fn select(&self, rows: &[usize]) -> DualViewData {
        DualViewData {
            inputs: rows.iter().map(|&r| self.inputs[r].clone()).collect(),
            outputs: rows.iter().map(|&r| self.outputs[r].clone()).collect(),
            labels: rows.iter().map(|&r| self.labels[r]).collect(),
        }
    }
}

/// Input-view cluster centres of the three classes (notes.md).
pub const THREE_CLASS_INPUT_CENTRES: [[f64; 2]; 3] = [[0.50, 0.25], [0.25, 0.75], [0.75, 0.75]];
/// Output-view cluster centres of the three classes (notes.md).
pub const THREE_CLASS_OUTPUT_CENTRES: [[f64; 2]; 3] = [[0.50, 0.75], [0.25, 0.25], [0.75, 0.75]];
/// Variances of the 11 noise dimensions, `x₁ + N(0, v)`: 0.05, 0.145, …, 1.0.
pub fn three_class_noise_variances() -> [f64; 11] {
    std::array::from_fn(|i| 0.05 + 0.095 * i as f64)
}

/// The three-class 13-dimensional dual-view set: 99 pairs, 33 per class,
/// classes in blocks (0, 0, …, 1, …, 2). In each view the first two
/// dimensions are Gaussian clusters with covariance 0.0005·I around the
/// class centre; dimensions 3–13 are the first dimension plus
/// `N(0, v)` noise with the variances of [`three_class_noise_variances`].
///
/// ```
/// let data = afford_learner::synthetic::three_class_dual_view(7);
/// assert_eq!(data.len(), 99);
/// assert_eq!(data.inputs[0].len(), 13);
/// assert_eq!(data.labels.iter().filter(|&&l| l == 2).count(), 33);
/// ```
pub fn three_class_dual_view(seed: u64) -> DualViewData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let core = Normal::new(0.0, 0.0005f64.sqrt()).expect("valid σ");
    let noise: Vec<Normal<f64>> = three_class_noise_variances()
        .iter()
        .map(|v| Normal::new(0.0, v.sqrt()).expect("valid σ"))
        .collect();
    let view = |centre: [f64; 2], rng: &mut ChaCha8Rng| -> Vec<f64> {
        let x1 = centre[0] + core.sample(rng);
        let x2 = centre[1] + core.sample(rng);
        let mut v = vec![x1, x2];
        v.extend(noise.iter().map(|n| x1 + n.sample(rng)));
        v
    };
    let mut data = DualViewData {
        inputs: Vec::new(),
        outputs: Vec::new(),
        labels: Vec::new(),
    };
    for class in 0..3 {
        for _ in 0..33 {
            let x = view(THREE_CLASS_INPUT_CENTRES[class], &mut rng);
            let y = view(THREE_CLASS_OUTPUT_CENTRES[class], &mut rng);
            data.inputs.push(x);
            data.outputs.push(y);
            data.labels.push(class);
        }
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variances_are_evenly_spaced() {
        let v = three_class_noise_variances();
        assert!((v[0] - 0.05).abs() < 1e-12 && (v[10] - 1.0).abs() < 1e-12 && (v[1] - 0.145).abs() < 1e-12);
    }

    #[test]
    fn clusters_sit_at_their_centres() {
        let d = three_class_dual_view(1);
        for (c, centre) in THREE_CLASS_INPUT_CENTRES.iter().enumerate() {
            let rows: Vec<&Vec<f64>> = d
                .inputs
                .iter()
                .zip(&d.labels)
                .filter(|(_, &l)| l == c)
                .map(|(r, _)| r)
                .collect();
            let mx = rows.iter().map(|r| r[0]).sum::<f64>() / rows.len() as f64;
            assert!((mx - centre[0]).abs() < 0.02);
        }
        assert_eq!(three_class_dual_view(1), d, "seeded");
        assert_ne!(three_class_dual_view(2), d);
    }
}
