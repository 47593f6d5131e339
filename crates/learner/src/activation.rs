//! Codebook activations (Eqs. 4.11–4.13) and activation distributions
//! (Eqs. 4.14–4.15).

use serde::{Deserialize, Serialize};

/// How strongly each prototype responds to a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Activation {
    /// Eq. 4.11 (Miikkulainen): `1 − (d − d_min)/(d_max − d_min)` inside the
    /// neighbourhood set `N_t` (Eq. 4.10), 0 outside; `d` is the distance
    /// `√d²` of Eq. 4.3. When all distances in `N_t` are equal every member
    /// gets 1.
    Miikkulainen,
    /// Eq. 4.12: `1 / (1 + d)`.
    InverseDistance,
    /// Eq. 4.13: the neighbourhood kernel itself, `h^{w^c}(w^j)`.
    Neighbourhood,
}

impl std::fmt::Display for Activation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Activation::Miikkulainen => "miikkulainen",
            Activation::InverseDistance => "inverse-distance",
            Activation::Neighbourhood => "neighbourhood",
        })
    }
}

impl Activation {
    /// The activation distribution `A(x)` of Eqs. 4.14–4.15 into `out`.
    ///
    /// `sq_distances` are the metric distances `d²(x, w^j)` of Eq. 4.3 and
    /// `kernel[j] = h^{w^c}(w^j)` the neighbourhood kernel around the BMU
    /// (Eqs. 4.8–4.9; its support is the set `N_t` of Eq. 4.10). The result
    /// is non-negative and sums to 1.
    pub fn distribution(self, sq_distances: &[f64], kernel: &[f64], out: &mut [f64]) {
        match self {
            Activation::Neighbourhood => out.copy_from_slice(kernel),
            Activation::InverseDistance => {
                for (o, &d2) in out.iter_mut().zip(sq_distances) {
                    *o = 1.0 / (1.0 + d2.sqrt());
                }
            }
            Activation::Miikkulainen => {
                let (mut dmin, mut dmax) = (f64::INFINITY, f64::NEG_INFINITY);
                for (&d2, &h) in sq_distances.iter().zip(kernel) {
                    if h != 0.0 {
                        let d = d2.sqrt();
                        dmin = dmin.min(d);
                        dmax = dmax.max(d);
                    }
                }
                let span = dmax - dmin;
                for ((o, &d2), &h) in out.iter_mut().zip(sq_distances).zip(kernel) {
                    *o = if h == 0.0 {
                        0.0
                    } else if span > 0.0 {
                        1.0 - (d2.sqrt() - dmin) / span
                    } else {
                        1.0
                    };
                }
                // The farthest member of N_t gets 0; keep the BMU positive even
                // when it is the only one at d_min == d_max.
            }
        }
        let sum: f64 = out.iter().sum();
        if sum > 0.0 {
            for o in out.iter_mut() {
                *o /= sum;
            }
        } else {
            // Cannot happen for a BMU-containing neighbourhood, but never
            // return a non-distribution: fall back to uniform.
            let u = 1.0 / out.len() as f64;
            out.iter_mut().for_each(|o| *o = u);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbourhood::Neighbourhood;
    use proptest::prelude::*;

    #[test]
    fn miikkulainen_by_hand() {
        // distances 0, 1, 2 (squared 0, 1, 4); all in the ball of radius 5
        let mut out = [0.0; 3];
        let mut h = [0.0; 3];
        Neighbourhood::Ball.fill(&[0.0, 1.0, 4.0], 5.0, &mut h);
        Activation::Miikkulainen.distribution(&[0.0, 1.0, 4.0], &h, &mut out);
        // raw 1, 0.5, 0 → normalised 2/3, 1/3, 0
        assert!((out[0] - 2.0 / 3.0).abs() < 1e-15);
        assert!((out[1] - 1.0 / 3.0).abs() < 1e-15);
        assert_eq!(out[2], 0.0);
    }

    #[test]
    fn inverse_distance_by_hand() {
        let mut out = [0.0; 2];
        Activation::InverseDistance.distribution(&[0.0, 1.0], &[1.0, 0.6], &mut out);
        // raw 1, 1/2 → 2/3, 1/3
        assert!((out[0] - 2.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn neighbourhood_activation_by_hand() {
        let mut out = [0.0; 2];
        let mut h = [0.0; 2];
        Neighbourhood::Gaussian.fill(&[0.0, 2.0], 1.0, &mut h);
        Activation::Neighbourhood.distribution(&[9.0, 9.0], &h, &mut out);
        let e = (-1.0f64).exp();
        assert!((out[0] - 1.0 / (1.0 + e)).abs() < 1e-15);
    }

    proptest! {
        #[test]
        fn activations_are_distributions(d in proptest::collection::vec(0.0f64..10.0, 2..30), sigma in 0.0f64..4.0,
                                         kind in 0usize..3, ball in proptest::bool::ANY) {
            let n = d.len();
            let mut lat: Vec<f64> = (0..n).map(|j| (j * j) as f64).collect();
            lat[0] = 0.0;
            let kind = [Activation::Miikkulainen, Activation::InverseDistance, Activation::Neighbourhood][kind];
            let nb = if ball { Neighbourhood::Ball } else { Neighbourhood::Gaussian };
            let mut out = vec![0.0; n];
            let mut h = vec![0.0; n];
            nb.fill(&lat, sigma, &mut h);
            kind.distribution(&d, &h, &mut out);
            prop_assert!(out.iter().all(|&p| p >= 0.0 && p.is_finite()));
            prop_assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
}
