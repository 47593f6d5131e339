//! The self-organizing map update (Eq. 4.7).

use crate::codebook::Codebook;
use crate::neighbourhood::Neighbourhood;

/// Eq. 4.7: `w^j ← w^j + α h^{w^c}(w^j) (x − w^j)` for every prototype,
/// with `h` the neighbourhood kernel around the BMU `c` (Eq. 4.8 or 4.9).
///
/// ```
/// use afford_learner::{codebook::Codebook, lattice::{Lattice, LatticeShape}};
/// use afford_learner::{neighbourhood::Neighbourhood, som::som_update};
/// let l = Lattice::new(1, 2, LatticeShape::Rectangular).unwrap();
/// let mut cb = Codebook::from_prototypes(l, 1, vec![0.0, 1.0]).unwrap();
/// som_update(&mut cb, &[0.5], 0, 0.5, 0.0, Neighbourhood::Ball);
/// assert_eq!(cb.prototypes(), &[0.25, 1.0]); // σ = 0: only the BMU moves
/// ```
pub fn som_update(codebook: &mut Codebook, x: &[f64], bmu: usize, alpha: f64, sigma: f64, nb: Neighbourhood) {
    if alpha == 0.0 {
        return;
    }
    // The kernel depends on the lattice distance only: one evaluation per
    // distinct distance ("level", 24 on a 7×7 hexagonal sheet).
    let levels = codebook.lattice().levels();
    let mut stack = [0.0f64; 64];
    let mut heap = Vec::new();
    let table: &mut [f64] = if levels.len() <= stack.len() {
        &mut stack[..levels.len()]
    } else {
        heap.resize(levels.len(), 0.0);
        &mut heap
    };
    for (t, &d) in table.iter_mut().zip(levels) {
        *t = nb.strength(d, sigma);
    }
    for j in 0..codebook.len() {
        let k = codebook.lattice().levels_from(bmu)[j] as usize;
        let rate = alpha * table[k];
        if rate != 0.0 {
            codebook.move_towards(j, x, rate);
        }
    }
}

/// Eq. 4.7 with the kernel values `h[j] = h^{w^c}(w^j)` already computed
/// (the learner computes them once per step, for both the update and the
/// activations of Eq. 4.13).
pub fn som_update_with_kernel(codebook: &mut Codebook, x: &[f64], alpha: f64, h: &[f64]) {
    if alpha == 0.0 {
        return;
    }
    for (j, &hj) in h.iter().enumerate().take(codebook.len()) {
        let rate = alpha * hj;
        if rate != 0.0 {
            codebook.move_towards(j, x, rate);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::{Lattice, LatticeShape};

    #[test]
    fn gaussian_update_by_hand() {
        let l = Lattice::new(1, 3, LatticeShape::Rectangular).unwrap();
        let mut cb = Codebook::from_prototypes(l, 1, vec![0.0, 0.0, 0.0]).unwrap();
        som_update(&mut cb, &[1.0], 0, 0.5, 1.0, Neighbourhood::Gaussian);
        let p = cb.prototypes();
        assert!((p[0] - 0.5).abs() < 1e-15);
        assert!((p[1] - 0.5 * (-0.5f64).exp()).abs() < 1e-15);
        assert!((p[2] - 0.5 * (-2.0f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn ball_update_moves_only_the_neighbourhood_set() {
        let l = Lattice::new(1, 3, LatticeShape::Rectangular).unwrap();
        let mut cb = Codebook::from_prototypes(l, 1, vec![0.0, 0.0, 0.0]).unwrap();
        som_update(&mut cb, &[1.0], 0, 0.5, 1.0, Neighbourhood::Ball);
        assert_eq!(cb.prototypes(), &[0.5, 0.5, 0.0]);
    }
}
