//! Feature scaling of a data view into the unit range.
//!
//! The thesis normalises every dimension to `[0, 1]` before training, with
//! the range fitted on the training set (Sec. 4.1.3.1, Alg. 1 step 1). That
//! needs the data in advance, which the hard online requirement 4 of
//! Table 3.2 forbids; Sec. 4.1.3.2 suggests running Gaussian estimates
//! instead but leaves them unimplemented. Both are here: [`MinMaxScaler`]
//! (fitted) and [`OnlineScaler`] (running per-feature mean and variance,
//! usable from the first sample). Missing values (NaN) pass through as NaN
//! and take no part in fitting.

use serde::{Deserialize, Serialize};

use crate::error::{LearnerError, Result};

/// Min–max scaling fitted on a set of samples: `x' = (x − min) / (max − min)`.
///
/// A feature that is constant in the fitting data (or entirely missing) has
/// range 0; it is shifted by its minimum and not divided, so it maps to 0.
///
/// ```
/// use afford_learner::scaling::MinMaxScaler;
/// let s = MinMaxScaler::fit(&[vec![0.0, 10.0], vec![2.0, 20.0]]).unwrap();
/// assert_eq!(s.transform(&[1.0, 15.0]), vec![0.5, 0.5]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MinMaxScaler {
    min: Vec<f64>,
    max: Vec<f64>,
}

impl MinMaxScaler {
    /// Fits the per-feature range on `samples` (NaN entries are skipped).
    pub fn fit<S: AsRef<[f64]>>(samples: &[S]) -> Result<Self> {
        let first = samples
            .first()
            .ok_or_else(|| LearnerError::InsufficientData("cannot fit a min-max scaler on no samples".into()))?;
        let dim = first.as_ref().len();
        let mut min = vec![f64::INFINITY; dim];
        let mut max = vec![f64::NEG_INFINITY; dim];
        for (row, s) in samples.iter().enumerate() {
            let s = s.as_ref();
            if s.len() != dim {
                return Err(LearnerError::DimensionMismatch {
                    what: format!("sample {row} for min-max fitting"),
                    expected: dim,
                    got: s.len(),
                });
            }
            for (l, &v) in s.iter().enumerate() {
                if v.is_nan() {
                    continue;
                }
                if v.is_infinite() {
                    return Err(LearnerError::NonFinite {
                        what: format!("sample {row} for min-max fitting"),
                        index: l,
                    });
                }
                min[l] = min[l].min(v);
                max[l] = max[l].max(v);
            }
        }
        for l in 0..dim {
            if min[l] > max[l] {
                // Entirely missing feature: identity-like mapping around 0.
                min[l] = 0.0;
                max[l] = 0.0;
            }
        }
        Ok(MinMaxScaler { min, max })
    }

    /// Builds a scaler from explicit per-feature bounds.
    pub fn from_bounds(min: Vec<f64>, max: Vec<f64>) -> Result<Self> {
        if min.len() != max.len() {
            return Err(LearnerError::DimensionMismatch {
                what: "max bounds".into(),
                expected: min.len(),
                got: max.len(),
            });
        }
        for (l, (a, b)) in min.iter().zip(&max).enumerate() {
            if !a.is_finite() || !b.is_finite() || a > b {
                return Err(LearnerError::invalid(
                    "bounds",
                    format!("[{a}, {b}] at feature {l}"),
                    "finite bounds with min <= max",
                ));
            }
        }
        Ok(MinMaxScaler { min, max })
    }

    /// Number of features.
    pub fn dim(&self) -> usize {
        self.min.len()
    }

    /// The fitted minima.
    pub fn min(&self) -> &[f64] {
        &self.min
    }

    /// The fitted maxima.
    pub fn max(&self) -> &[f64] {
        &self.max
    }

    fn span(&self, l: usize) -> f64 {
        let r = self.max[l] - self.min[l];
        if r > 0.0 {
            r
        } else {
            1.0
        }
    }

    /// Scales a sample (its length must be [`Self::dim`]; see [`Scaler::transform_into`] for the checked path).
    pub fn transform(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .enumerate()
            .map(|(l, &v)| (v - self.min[l]) / self.span(l))
            .collect()
    }

    /// Maps a scaled vector back to feature units.
    pub fn inverse(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .enumerate()
            .map(|(l, &v)| v * self.span(l) + self.min[l])
            .collect()
    }
}

/// Online scaling from running per-feature Gaussian estimates (the scheme
/// Sec. 4.1.3.2 proposes): with running mean μ and standard deviation σ
/// (Welford/Knuth, as Eqs. 5.16–5.17), `x' = ½ + (x − μ) / (2·w·σ)`, so that
/// `μ ± w·σ` maps to `[0, 1]`. Until a feature has a positive σ (fewer than
/// two distinct observations) the divisor is 1.
///
/// Values outside `μ ± w·σ` are not clipped: clipping would lose information
/// and the learner's prototypes are not confined to the unit cube.
///
/// ```
/// use afford_learner::scaling::OnlineScaler;
/// let mut s = OnlineScaler::new(1, 2.0).unwrap();
/// s.observe(&[1.0]);
/// s.observe(&[3.0]);
/// // mean 2, sample σ = √2: the mean maps to ½.
/// assert_eq!(s.transform(&[2.0]), vec![0.5]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OnlineScaler {
    width: f64,
    count: Vec<u64>,
    mean: Vec<f64>,
    m2: Vec<f64>,
}

impl OnlineScaler {
    /// A scaler for `dim` features mapping `μ ± width·σ` onto `[0, 1]`.
    pub fn new(dim: usize, width: f64) -> Result<Self> {
        if !(width.is_finite() && width > 0.0) {
            return Err(LearnerError::invalid(
                "width",
                width,
                "a finite number of standard deviations > 0",
            ));
        }
        Ok(OnlineScaler {
            width,
            count: vec![0; dim],
            mean: vec![0.0; dim],
            m2: vec![0.0; dim],
        })
    }

    /// Number of features.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Updates the running estimates with one sample (NaN entries skipped).
    pub fn observe(&mut self, x: &[f64]) {
        for (l, &v) in x.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            self.count[l] += 1;
            let delta = v - self.mean[l];
            self.mean[l] += delta / self.count[l] as f64;
            self.m2[l] += delta * (v - self.mean[l]);
        }
    }

    /// Running mean of feature `l`.
    pub fn mean(&self, l: usize) -> f64 {
        self.mean[l]
    }

    /// Running (sample) standard deviation of feature `l`.
    pub fn std_dev(&self, l: usize) -> f64 {
        if self.count[l] < 2 {
            0.0
        } else {
            (self.m2[l] / (self.count[l] - 1) as f64).sqrt()
        }
    }

    fn divisor(&self, l: usize) -> f64 {
        let s = self.std_dev(l);
        if s > 0.0 {
            2.0 * self.width * s
        } else {
            1.0
        }
    }

    /// Scales a sample with the current estimates.
    pub fn transform(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .enumerate()
            .map(|(l, &v)| 0.5 + (v - self.mean[l]) / self.divisor(l))
            .collect()
    }

    /// Maps a scaled vector back to feature units with the current estimates.
    pub fn inverse(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .enumerate()
            .map(|(l, &v)| (v - 0.5) * self.divisor(l) + self.mean[l])
            .collect()
    }
}

/// How one view's raw features are brought into the learner's unit range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Scaler {
    /// Features are used as given (already normalised by the caller).
    Identity {
        /// Number of features.
        dim: usize,
    },
    /// Fitted min–max scaling (the thesis's choice).
    MinMax(MinMaxScaler),
    /// Running Gaussian estimates, updated by every training sample.
    Online(OnlineScaler),
}

impl Scaler {
    /// Number of features the scaler expects.
    pub fn dim(&self) -> usize {
        match self {
            Scaler::Identity { dim } => *dim,
            Scaler::MinMax(s) => s.dim(),
            Scaler::Online(s) => s.dim(),
        }
    }

    /// Short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Scaler::Identity { .. } => "identity",
            Scaler::MinMax(_) => "min-max",
            Scaler::Online(_) => "online",
        }
    }

    /// Lets an online scaler learn from a training sample; no-op otherwise.
    pub fn observe(&mut self, x: &[f64]) {
        if let Scaler::Online(s) = self {
            s.observe(x);
        }
    }

    /// Scales `x` into `out` (both of length [`Self::dim`]).
    pub fn transform_into(&self, x: &[f64], out: &mut [f64]) {
        match self {
            Scaler::Identity { .. } => out.copy_from_slice(x),
            Scaler::MinMax(s) => {
                for (l, (o, &v)) in out.iter_mut().zip(x).enumerate() {
                    *o = (v - s.min[l]) / s.span(l);
                }
            }
            Scaler::Online(s) => {
                for (l, (o, &v)) in out.iter_mut().zip(x).enumerate() {
                    *o = 0.5 + (v - s.mean[l]) / s.divisor(l);
                }
            }
        }
    }

    /// Scales a sample, allocating.
    pub fn transform(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        self.transform_into(x, &mut out);
        out
    }

    /// Maps a scaled vector back into feature units.
    pub fn inverse(&self, x: &[f64]) -> Vec<f64> {
        match self {
            Scaler::Identity { .. } => x.to_vec(),
            Scaler::MinMax(s) => s.inverse(x),
            Scaler::Online(s) => s.inverse(x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn min_max_maps_range_to_unit_interval() {
        let s = MinMaxScaler::fit(&[vec![1.0, -2.0], vec![3.0, 2.0], vec![2.0, f64::NAN]]).unwrap();
        assert_eq!(s.transform(&[1.0, -2.0]), vec![0.0, 0.0]);
        assert_eq!(s.transform(&[3.0, 2.0]), vec![1.0, 1.0]);
        let t = s.transform(&[2.0, f64::NAN]);
        assert_eq!(t[0], 0.5);
        assert!(t[1].is_nan());
    }

    #[test]
    fn min_max_constant_feature_does_not_divide_by_zero() {
        let s = MinMaxScaler::fit(&[vec![4.0], vec![4.0]]).unwrap();
        assert_eq!(s.transform(&[4.0]), vec![0.0]);
        assert_eq!(s.transform(&[5.0]), vec![1.0]);
    }

    #[test]
    fn min_max_rejects_ragged_and_empty_input() {
        assert!(MinMaxScaler::fit::<Vec<f64>>(&[]).is_err());
        assert!(matches!(
            MinMaxScaler::fit(&[vec![1.0, 2.0], vec![1.0]]),
            Err(LearnerError::DimensionMismatch { .. })
        ));
        assert!(MinMaxScaler::fit(&[vec![f64::INFINITY]]).is_err());
    }

    #[test]
    fn online_scaler_tracks_mean_and_sd() {
        let mut s = OnlineScaler::new(1, 2.0).unwrap();
        for v in [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0] {
            s.observe(&[v]);
        }
        assert!((s.mean(0) - 5.0).abs() < 1e-12);
        // sample variance 32/7
        assert!((s.std_dev(0) - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        let sd = s.std_dev(0);
        let t = s.transform(&[5.0 + 2.0 * sd]);
        assert!((t[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn online_scaler_first_sample_maps_to_half() {
        let mut s = Scaler::Online(OnlineScaler::new(2, 2.0).unwrap());
        s.observe(&[10.0, f64::NAN]);
        let t = s.transform(&[10.0, 3.0]);
        assert_eq!(t[0], 0.5);
        assert_eq!(t[1], 3.5);
    }

    proptest! {
        #[test]
        fn scaling_round_trips(rows in proptest::collection::vec(proptest::collection::vec(-1e3f64..1e3, 3), 2..20),
                               probe in proptest::collection::vec(-1e3f64..1e3, 3)) {
            let mm = Scaler::MinMax(MinMaxScaler::fit(&rows).unwrap());
            let mut on = OnlineScaler::new(3, 2.0).unwrap();
            for r in &rows { on.observe(r); }
            let on = Scaler::Online(on);
            for s in [&mm, &on] {
                let back = s.inverse(&s.transform(&probe));
                for (a, b) in back.iter().zip(&probe) {
                    prop_assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{} vs {}", a, b);
                }
            }
        }
    }
}
