//! SOM neighbourhood functions on the lattice (Eqs. 4.8–4.10).

use serde::{Deserialize, Serialize};

/// The neighbourhood kernel `h^{w^c}(w^j)` around the winning node `c`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Neighbourhood {
    /// Eq. 4.8 with the squared lattice distance (notes.md):
    /// `exp(−|r^c − r^j|² / (2σ²))`.
    Gaussian,
    /// Eq. 4.9: 1 inside the closed ball of radius σ around `r^c`, else 0.
    /// Its support is the neighbourhood set of Eq. 4.10.
    Ball,
}

impl Neighbourhood {
    /// `h` for a node at squared lattice distance `sq_dist` from the winner.
    #[inline]
    pub fn strength(self, sq_dist: f64, sigma: f64) -> f64 {
        match self {
            Neighbourhood::Gaussian => {
                if sigma > 0.0 {
                    (-sq_dist / (2.0 * sigma * sigma)).exp()
                } else if sq_dist == 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            Neighbourhood::Ball => {
                if sq_dist <= sigma * sigma + 1e-12 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// Fills `out[j] = h(c, j)` for every node from the winner's squared
    /// lattice distances.
    pub fn fill(self, sq_dists: &[f64], sigma: f64, out: &mut [f64]) {
        for (o, &d) in out.iter_mut().zip(sq_dists) {
            *o = self.strength(d, sigma);
        }
    }
}

impl std::fmt::Display for Neighbourhood {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Neighbourhood::Gaussian => "gaussian",
            Neighbourhood::Ball => "ball",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_by_hand() {
        // σ = 1, |Δr|² = 2: exp(-1)
        assert!((Neighbourhood::Gaussian.strength(2.0, 1.0) - (-1.0f64).exp()).abs() < 1e-15);
        assert_eq!(Neighbourhood::Gaussian.strength(0.0, 0.7), 1.0);
        assert_eq!(Neighbourhood::Gaussian.strength(1.0, 0.0), 0.0);
    }

    #[test]
    fn ball_is_closed() {
        assert_eq!(Neighbourhood::Ball.strength(1.0, 1.0), 1.0);
        assert_eq!(Neighbourhood::Ball.strength(1.01, 1.0), 0.0);
        assert_eq!(Neighbourhood::Ball.strength(0.0, 0.0), 1.0);
    }
}
