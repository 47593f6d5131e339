//! HSV colour histograms (the object's colour model of Sec. 6.2.2.1), the
//! Bhattacharyya coefficient, and Swain & Ballard's ratio-histogram
//! back-projection (Alg. 7, line 14).
//!
//! Binning follows Pérez et al.'s colour-based particle filter (the tracker
//! family of the thesis's ref. 93): `hue × saturation` bins for pixels that are
//! saturated and bright enough for hue to mean something, plus value-only
//! bins for the grey ones — and one more *background* bin for pixels that
//! background subtraction explains, so that a region's histogram is pulled
//! away from the object model by every background pixel it contains.

use crate::error::{PerceptionError, Result};

/// Histogram layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourBins {
    /// Hue bins (of saturated, bright pixels).
    pub hue: usize,
    /// Saturation bins over `[min_saturation, 1]`.
    pub saturation: usize,
    /// Value bins of the other pixels.
    pub value: usize,
    /// A pixel with saturation below this is binned by value only.
    pub min_saturation: f32,
    /// A pixel with value below this is binned by value only.
    pub min_value: f32,
}

impl Default for ColourBins {
    fn default() -> Self {
        ColourBins {
            hue: 12,
            saturation: 4,
            value: 8,
            min_saturation: 0.15,
            min_value: 0.15,
        }
    }
}

impl ColourBins {
    /// Checks the layout.
    pub fn validate(&self) -> Result<()> {
        let n_ok =
            (1..=64).contains(&self.hue) && (1..=64).contains(&self.saturation) && (1..=64).contains(&self.value);
        let t_ok = (0.0..1.0).contains(&self.min_saturation) && (0.0..1.0).contains(&self.min_value);
        if n_ok && t_ok {
            Ok(())
        } else {
            Err(PerceptionError::InvalidInput(format!(
                "ColourBins: bin counts must be 1..=64 and thresholds in [0, 1): {self:?}"
            )))
        }
    }

    /// Number of bins, the background bin included.
    pub fn len(&self) -> usize {
        self.hue * self.saturation + self.value + 1
    }

    /// Never empty (there is always the background bin).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Index of the background bin (the last).
    pub fn background(&self) -> usize {
        self.len() - 1
    }

    /// The bin of an HSV pixel.
    #[inline]
    pub fn bin(&self, hsv: [f32; 3]) -> usize {
        let [h, s, v] = hsv;
        if s >= self.min_saturation && v >= self.min_value {
            let hb = ((h * self.hue as f32) as usize).min(self.hue - 1);
            let sf = (s - self.min_saturation) / (1.0 - self.min_saturation);
            let sb = ((sf * self.saturation as f32) as usize).min(self.saturation - 1);
            hb * self.saturation + sb
        } else {
            let vb = ((v * self.value as f32) as usize).min(self.value - 1);
            self.hue * self.saturation + vb
        }
    }
}

/// A colour histogram: non-negative bin masses (counts or normalised).
#[derive(Clone, Debug, PartialEq)]
pub struct ColourHistogram {
    /// Bin masses, `ColourBins::len()` of them.
    pub bins: Vec<f64>,
}

impl ColourHistogram {
    /// An empty histogram of `n` bins.
    pub fn zeros(n: usize) -> Self {
        ColourHistogram { bins: vec![0.0; n] }
    }

    /// Counts the given bin indices (each `< n`).
    pub fn from_bins(n: usize, bins: impl IntoIterator<Item = usize>) -> Self {
        let mut h = Self::zeros(n);
        for b in bins {
            h.bins[b] += 1.0;
        }
        h
    }

    /// Total mass.
    pub fn total(&self) -> f64 {
        self.bins.iter().sum()
    }

    /// The histogram scaled to unit mass (unchanged if empty).
    pub fn normalised(&self) -> Self {
        let t = self.total();
        if t > 0.0 {
            ColourHistogram {
                bins: self.bins.iter().map(|b| b / t).collect(),
            }
        } else {
            self.clone()
        }
    }

    /// Bhattacharyya coefficient `Σ √(p_j q_j)` of two *normalised*
    /// histograms of the same layout (1 = identical, 0 = disjoint).
    pub fn bhattacharyya(&self, other: &ColourHistogram) -> f64 {
        self.bins.iter().zip(&other.bins).map(|(p, q)| (p * q).sqrt()).sum()
    }

    /// Swain & Ballard's ratio histogram `R_j = min(M_j / I_j, 1)` of a model
    /// `self` (counts) against the counts `image` of the region searched:
    /// colours the region has more of than the object (the table, the arm)
    /// back-project weakly. Bins empty in `image` get 0.
    pub fn ratio(&self, image: &ColourHistogram) -> Vec<f64> {
        self.bins
            .iter()
            .zip(&image.bins)
            .map(|(m, i)| if *i > 0.0 { (m / i).min(1.0) } else { 0.0 })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_cover_the_layout() {
        let b = ColourBins::default();
        b.validate().unwrap();
        assert_eq!(b.len(), 12 * 4 + 8 + 1);
        assert_eq!(b.bin([0.0, 1.0, 1.0]), 3);
        assert_eq!(b.bin([0.999, 0.16, 1.0]), 11 * 4);
        assert_eq!(b.bin([0.5, 0.05, 0.99]), 48 + 7);
        assert_eq!(b.bin([0.5, 0.9, 0.05]), 48);
        assert!(ColourBins { hue: 0, ..b }.validate().is_err());
    }

    #[test]
    fn bhattacharyya_and_ratio() {
        let a = ColourHistogram::from_bins(4, [0, 0, 1, 2]).normalised();
        assert!((a.bhattacharyya(&a) - 1.0).abs() < 1e-12);
        let b = ColourHistogram::from_bins(4, [3]).normalised();
        assert_eq!(a.bhattacharyya(&b), 0.0);
        let m = ColourHistogram::from_bins(4, [0, 0, 1]);
        let i = ColourHistogram::from_bins(4, [0, 0, 1, 1, 1, 1, 3]);
        assert_eq!(m.ratio(&i), vec![1.0, 0.25, 0.0, 0.0]);
    }
}
