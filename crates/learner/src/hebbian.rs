//! The Hebbian co-occurrence map between two codebooks (Eqs. 4.20–4.21),
//! Hebbian projections (Eqs. 4.22–4.23) and the normalised Hellinger
//! distance used to compare a projection with an activation distribution
//! (Eq. 4.55).

use serde::{Deserialize, Serialize};

use crate::error::{LearnerError, Result};
use crate::schedule::Schedule;

/// How the co-occurrence weights grow at each training step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum HebbianRule {
    /// Eq. 4.21: `γ^{w^i v^j} += α^H_t a(w^i) a(v^j)` over all pairs, with
    /// `a` the activation distributions (Eq. 4.14) of both views.
    Activations {
        /// The map's own learning rate `α^H_t`.
        rate: Schedule,
    },
    /// The plain count variant (Coen): `γ^{w^c v^c} += 1` for the two BMUs.
    BmuCount,
}

impl HebbianRule {
    /// Validates the rule's parameters.
    pub fn check(&self) -> Result<()> {
        match self {
            HebbianRule::Activations { rate } => rate.check("hebbian.rate", 0.0, f64::MAX),
            HebbianRule::BmuCount => Ok(()),
        }
    }
}

impl Default for HebbianRule {
    fn default() -> Self {
        HebbianRule::Activations {
            rate: Schedule::Constant(1.0),
        }
    }
}

/// `H(W, V)` (Eq. 4.20): a weight `γ^{w^i v^j} ≥ 0` for every pair of an
/// input-view prototype `i` and an output-view prototype `j`, with the row
/// sums kept alongside so projections cost `O(M_V)`.
///
/// ```
/// use afford_learner::hebbian::HebbianMap;
/// let mut h = HebbianMap::new(2, 2);
/// h.add_outer(&[1.0, 0.0], &[0.25, 0.75], 1.0);
/// let mut p = [0.0; 2];
/// assert!(h.projection_into(0, &mut p));
/// assert_eq!(p, [0.25, 0.75]);
/// assert!(!h.projection_into(1, &mut p)); // row 1 never co-occurred
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HebbianMap {
    rows: usize,
    cols: usize,
    weights: Vec<f64>,
    row_sums: Vec<f64>,
}

impl HebbianMap {
    /// An all-zero map from a codebook of `rows` prototypes to one of `cols`.
    pub fn new(rows: usize, cols: usize) -> Self {
        HebbianMap {
            rows,
            cols,
            weights: vec![0.0; rows * cols],
            row_sums: vec![0.0; rows],
        }
    }

    /// `M_W`, the number of source prototypes.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// `M_V`, the number of target prototypes.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// `γ^{w^i v^j}`.
    pub fn weight(&self, i: usize, j: usize) -> f64 {
        self.weights[i * self.cols + j]
    }

    /// Row `i` of the map.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.weights[i * self.cols..(i + 1) * self.cols]
    }

    /// `Σ_j γ^{w^i v^j}`.
    pub fn row_sum(&self, i: usize) -> f64 {
        self.row_sums[i]
    }

    /// Eq. 4.21: `γ^{ij} += rate · a_w[i] · a_v[j]`.
    pub fn add_outer(&mut self, a_w: &[f64], a_v: &[f64], rate: f64) {
        debug_assert_eq!(a_w.len(), self.rows);
        debug_assert_eq!(a_v.len(), self.cols);
        if rate == 0.0 {
            return;
        }
        let sum_v: f64 = a_v.iter().sum();
        for (i, &ai) in a_w.iter().enumerate() {
            let s = rate * ai;
            if s == 0.0 {
                continue;
            }
            let row = &mut self.weights[i * self.cols..(i + 1) * self.cols];
            for (g, &aj) in row.iter_mut().zip(a_v) {
                *g += s * aj;
            }
            self.row_sums[i] += s * sum_v;
        }
    }

    /// The count variant: `γ^{ij} += 1`.
    pub fn add_count(&mut self, i: usize, j: usize) {
        self.weights[i * self.cols + j] += 1.0;
        self.row_sums[i] += 1.0;
    }

    /// Eqs. 4.22–4.23: the Hebbian projection `H⃗(w^i)`, the distribution
    /// `P(v^j | w^i) = γ^{ij} / Σ_j γ^{ij}`, into `out`. Returns `false`
    /// (and leaves `out` untouched) when the row sums to zero: a prototype
    /// that never co-occurred has no projection (notes.md).
    pub fn projection_into(&self, i: usize, out: &mut [f64]) -> bool {
        let s = self.row_sums[i];
        if s <= 0.0 {
            return false;
        }
        for (o, &g) in out.iter_mut().zip(self.row(i)) {
            *o = g / s;
        }
        true
    }

    /// The projection as a new vector, or `None` for an untrained row.
    pub fn projection(&self, i: usize) -> Option<Vec<f64>> {
        let mut out = vec![0.0; self.cols];
        self.projection_into(i, &mut out).then_some(out)
    }

    /// The Hellinger distance (Eq. 4.55) between the projection of row `i`
    /// and the distribution `q`, divided by √2 so it lies in `[0, 1]`
    /// (notes.md). `sqrt_q[j] = √q_j` is passed in so the square roots are
    /// taken once per step. `None` for an untrained row.
    ///
    /// Computed as `√(1 − BC)` with the Bhattacharyya coefficient
    /// `BC = Σ_j √(p_j q_j)`, which equals `d_H/√2` for two distributions.
    pub fn hellinger(&self, i: usize, sqrt_q: &[f64]) -> Option<f64> {
        let s = self.row_sums[i];
        if s <= 0.0 {
            return None;
        }
        // Four interleaved partial sums: a fixed order (deterministic) that
        // avoids the latency chain of a serial reduction.
        let row = self.row(i);
        let mut acc = [0.0f64; 4];
        let (gc, qc) = (row.chunks_exact(4), sqrt_q.chunks_exact(4));
        let (gr, qr) = (gc.remainder(), qc.remainder());
        for (g, q) in gc.zip(qc) {
            for k in 0..4 {
                acc[k] += g[k].sqrt() * q[k];
            }
        }
        for (k, (g, q)) in gr.iter().zip(qr).enumerate() {
            acc[k] += g.sqrt() * q;
        }
        let bc = ((acc[0] + acc[1]) + (acc[2] + acc[3])) / s.sqrt();
        Some((1.0 - bc).max(0.0).sqrt())
    }

    /// Checks the map's shape against two codebooks.
    pub fn check_shape(&self, rows: usize, cols: usize) -> Result<()> {
        if self.rows != rows || self.cols != cols || self.weights.len() != rows * cols || self.row_sums.len() != rows {
            return Err(LearnerError::DimensionMismatch {
                what: format!("Hebbian map {}×{}", self.rows, self.cols),
                expected: rows * cols,
                got: self.weights.len(),
            });
        }
        Ok(())
    }
}

/// Hellinger distance of Eq. 4.55 between two discrete distributions,
/// divided by √2 into `[0, 1]`, computed directly from the definition.
pub fn hellinger_distance(p: &[f64], q: &[f64]) -> f64 {
    let s: f64 = p.iter().zip(q).map(|(&a, &b)| (a.sqrt() - b.sqrt()).powi(2)).sum();
    (s / 2.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hellinger_by_hand() {
        assert_eq!(hellinger_distance(&[1.0, 0.0], &[0.0, 1.0]), 1.0);
        assert_eq!(hellinger_distance(&[0.5, 0.5], &[0.5, 0.5]), 0.0);
        // (√.5 − 1)² + .5 = 2 − √2, over 2
        let want = ((2.0 - 2f64.sqrt()) / 2.0).sqrt();
        assert!((hellinger_distance(&[0.5, 0.5], &[1.0, 0.0]) - want).abs() < 1e-15);
    }

    #[test]
    fn map_hellinger_matches_definition() {
        let mut h = HebbianMap::new(1, 3);
        h.add_outer(&[1.0], &[0.2, 0.3, 0.5], 2.0);
        let q = [0.6, 0.3, 0.1];
        let sq: Vec<f64> = q.iter().map(|v: &f64| v.sqrt()).collect();
        let p = h.projection(0).unwrap();
        assert!((h.hellinger(0, &sq).unwrap() - hellinger_distance(&p, &q)).abs() < 1e-12);
    }

    #[test]
    fn count_variant() {
        let mut h = HebbianMap::new(2, 2);
        h.add_count(0, 1);
        h.add_count(0, 1);
        h.add_count(0, 0);
        let p = h.projection(0).unwrap();
        assert!((p[1] - 2.0 / 3.0).abs() < 1e-15);
        assert!(h.projection(1).is_none());
        assert!(h.hellinger(1, &[1.0, 0.0]).is_none());
    }

    proptest! {
        #[test]
        fn projections_are_distributions(a in proptest::collection::vec(0.0f64..1.0, 4), b in proptest::collection::vec(0.0f64..1.0, 5),
                                         rate in 0.01f64..2.0) {
            let norm = |v: &[f64]| { let s: f64 = v.iter().sum(); v.iter().map(|x| x / s.max(1e-300)).collect::<Vec<_>>() };
            let (a, b) = (norm(&a), norm(&b));
            let mut h = HebbianMap::new(4, 5);
            h.add_outer(&a, &b, rate);
            for i in 0..4 {
                if let Some(p) = h.projection(i) {
                    prop_assert!(p.iter().all(|&x| x >= 0.0));
                    prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
                }
            }
        }
    }
}
