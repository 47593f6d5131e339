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
    clustered_dual_view(
        &THREE_CLASS_INPUT_CENTRES,
        &THREE_CLASS_OUTPUT_CENTRES,
        33,
        &three_class_noise_variances(),
        seed,
    )
}

/// Input-view cluster centres of the five classes. The thesis shows them
/// only in a figure (Fig. 7.3) but says of this view that its second
/// feature "is uninformative for class discrimination" (Sec. 7.2.5.3):
/// the five centres are well separated (0.2 apart, about nine standard
/// deviations) along the first dimension and share the second.
pub const FIVE_CLASS_INPUT_CENTRES: [[f64; 2]; 5] = [[0.1, 0.5], [0.3, 0.5], [0.5, 0.5], [0.7, 0.5], [0.9, 0.5]];
/// Output-view cluster centres of the five classes: a different layout
/// (a pentagon around (0.5, 0.5)), with the classes in another order, so
/// that no view is a copy of the other.
pub const FIVE_CLASS_OUTPUT_CENTRES: [[f64; 2]; 5] =
    [[0.5, 0.85], [0.17, 0.61], [0.29, 0.22], [0.71, 0.22], [0.83, 0.61]];
/// Variances of the 10 noise dimensions of the five-class sets: evenly
/// spaced from 0.05 to 1.0 (the thesis lists their square roots, notes.md).
pub fn five_class_noise_variances() -> [f64; 10] {
    std::array::from_fn(|i| 0.05 + 0.95 * i as f64 / 9.0)
}

/// A five-class 12-dimensional dual-view set (Sec. 7.2.1.2) with
/// `per_class` pairs per class (100 for the small set of 500, 10,000 for
/// the large set of 50,000), classes in blocks. In each view the first two
/// dimensions are Gaussian clusters with covariance 0.0005·I around
/// [`FIVE_CLASS_INPUT_CENTRES`] / [`FIVE_CLASS_OUTPUT_CENTRES`]; dimensions
/// 3–12 are the first dimension plus noise with the variances of
/// [`five_class_noise_variances`].
///
/// ```
/// let small = afford_learner::synthetic::five_class_dual_view(100, 3);
/// assert_eq!((small.len(), small.inputs[0].len(), small.outputs[0].len()), (500, 12, 12));
/// ```
pub fn five_class_dual_view(per_class: usize, seed: u64) -> DualViewData {
    clustered_dual_view(
        &FIVE_CLASS_INPUT_CENTRES,
        &FIVE_CLASS_OUTPUT_CENTRES,
        per_class,
        &five_class_noise_variances(),
        seed,
    )
}

/// The recipe shared by the synthetic sets: per class, `per_class` pairs;
/// each view's first two dimensions `N(centre, 0.0005·I)`, then one
/// dimension `x₁ + N(0, v)` per noise variance `v`.
fn clustered_dual_view(
    input_centres: &[[f64; 2]],
    output_centres: &[[f64; 2]],
    per_class: usize,
    noise_variances: &[f64],
    seed: u64,
) -> DualViewData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let core = Normal::new(0.0, 0.0005f64.sqrt()).expect("valid σ");
    let noise: Vec<Normal<f64>> = noise_variances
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
    for (class, (&ci, &co)) in input_centres.iter().zip(output_centres).enumerate() {
        for _ in 0..per_class {
            data.inputs.push(view(ci, &mut rng));
            data.outputs.push(view(co, &mut rng));
            data.labels.push(class);
        }
    }
    data
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_class_data_is_unchanged_by_the_shared_recipe() {
        // First input values of seed 1, as generated before the recipe was
        // shared with the five-class sets (the same draws, in the same order).
        let d = three_class_dual_view(1);
        assert_eq!(d.inputs.len(), 99);
        assert_eq!(d.inputs[0][0], 0.4947486601275309);
        assert_eq!(d.outputs[98][12], 1.1296415005944302);
        assert_eq!(d.inputs[50][5], 0.6222545786621533);
    }

    #[test]
    fn five_class_sets_have_the_thesis_shape() {
        let v = five_class_noise_variances();
        assert!((v[0] - 0.05).abs() < 1e-12 && (v[9] - 1.0).abs() < 1e-12);
        let d = five_class_dual_view(100, 2);
        assert_eq!(d.len(), 500);
        for (c, centre) in FIVE_CLASS_OUTPUT_CENTRES.iter().enumerate() {
            let rows: Vec<&Vec<f64>> = d
                .outputs
                .iter()
                .zip(&d.labels)
                .filter(|(_, &l)| l == c)
                .map(|(r, _)| r)
                .collect();
            assert_eq!(rows.len(), 100);
            let my = rows.iter().map(|r| r[1]).sum::<f64>() / 100.0;
            assert!((my - centre[1]).abs() < 0.01, "class {c}: {my}");
        }
        assert_eq!(five_class_dual_view(10_000, 1).len(), 50_000);
    }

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
