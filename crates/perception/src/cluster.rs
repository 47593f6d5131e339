//! Mean-shift clustering of the points left after table removal, keeping the
//! largest cluster as the object (thesis Sec. 6.2.1.1: "mean-shift clustering
//! with a large bandwidth … the largest cluster is taken as the object").
//!
//! Implementation: seeds are the weighted centroids of a voxel grid of cell
//! `bandwidth·seed_fraction` (scikit-learn's `bin_seeding`); every seed climbs
//! by mean shift over those weighted voxel centroids, neighbour queries going
//! through a uniform hash grid of cell = kernel radius (exact for a radius
//! query, so no k-d tree crate is needed); converged modes closer than one
//! bandwidth are merged, stronger mode first; each point takes the label of
//! its nearest mode. No randomness: the result depends only on the input
//! order-independent voxel contents, so it is deterministic.

use std::collections::{BTreeMap, HashMap};

/// The point grids' map: looked up only (never iterated), so any hasher
/// gives the same results; foldhash's fixed one hashes these small
/// integer keys in fewer instructions than the default SipHash.
type Grid<V> = HashMap<Cell, V, foldhash::fast::FixedState>;

use crate::error::{PerceptionError, Result};

/// Mean-shift kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Uniform weight within one bandwidth.
    Flat,
    /// `exp(−d²/(2h²))`, truncated at 3h.
    Gaussian,
}

/// Mean-shift settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanShiftParams {
    /// Bandwidth h (m). The thesis uses a large one so that an object is one cluster.
    pub bandwidth: f64,
    /// Kernel.
    pub kernel: Kernel,
    /// Seed voxel size as a fraction of the bandwidth (0 < f ≤ 1).
    pub seed_fraction: f64,
    /// Iteration cap per seed.
    pub max_iter: usize,
}

impl Default for MeanShiftParams {
    fn default() -> Self {
        MeanShiftParams {
            bandwidth: 0.05,
            kernel: Kernel::Flat,
            seed_fraction: 0.25,
            max_iter: 100,
        }
    }
}

/// Result of [`mean_shift`].
#[derive(Clone, Debug, PartialEq)]
pub struct Clustering {
    /// Label of every input point; label 0 is the largest cluster, then by size.
    pub labels: Vec<usize>,
    /// Mode of each label.
    pub modes: Vec<[f64; 3]>,
    /// Number of points with each label.
    pub sizes: Vec<usize>,
}

type Cell = (i64, i64, i64);

fn cell_of(p: [f64; 3], size: f64) -> Cell {
    (
        (p[0] / size).floor() as i64,
        (p[1] / size).floor() as i64,
        (p[2] / size).floor() as i64,
    )
}

fn d2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Mean-shift clustering of 3-D points. Non-finite points are errors.
pub fn mean_shift(points: &[[f32; 3]], params: &MeanShiftParams) -> Result<Clustering> {
    let h = params.bandwidth;
    if !(h.is_finite() && h > 0.0 && params.seed_fraction > 0.0 && params.seed_fraction <= 1.0) {
        return Err(PerceptionError::InvalidInput(format!(
            "mean shift needs bandwidth > 0 and 0 < seed_fraction ≤ 1: {params:?}"
        )));
    }
    if points.is_empty() {
        return Err(PerceptionError::NoObject {
            reason: "no points to cluster".into(),
        });
    }
    if points.iter().any(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(PerceptionError::InvalidInput(
            "mean shift got a non-finite point".into(),
        ));
    }
    let pts: Vec<[f64; 3]> = points.iter().map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]).collect();
    // Weighted voxel centroids (ordered map → deterministic order).
    let vs = h * params.seed_fraction;
    let mut vox: BTreeMap<Cell, ([f64; 3], f64)> = BTreeMap::new();
    for p in &pts {
        let e = vox.entry(cell_of(*p, vs)).or_insert(([0.0; 3], 0.0));
        for (acc, x) in e.0.iter_mut().zip(p) {
            *acc += x;
        }
        e.1 += 1.0;
    }
    let centres: Vec<([f64; 3], f64)> = vox
        .values()
        .map(|(s, w)| ([s[0] / w, s[1] / w, s[2] / w], *w))
        .collect();
    let radius = match params.kernel {
        Kernel::Flat => h,
        Kernel::Gaussian => 3.0 * h,
    };
    let mut grid: Grid<Vec<usize>> = Grid::default();
    for (i, (c, _)) in centres.iter().enumerate() {
        grid.entry(cell_of(*c, radius)).or_default().push(i);
    }
    // Weighted kernel mean around x; also returns the flat-kernel support.
    let shift = |x: [f64; 3]| -> ([f64; 3], f64) {
        let (cx, cy, cz) = cell_of(x, radius);
        let mut s = [0.0; 3];
        let mut wsum = 0.0;
        let mut support = 0.0;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(ids) = grid.get(&(cx + dx, cy + dy, cz + dz)) else {
                        continue;
                    };
                    for &i in ids {
                        let (c, w) = centres[i];
                        let dd = d2(c, x);
                        if dd > radius * radius {
                            continue;
                        }
                        if dd <= h * h {
                            support += w;
                        }
                        let k = match params.kernel {
                            Kernel::Flat => w,
                            Kernel::Gaussian => w * (-dd / (2.0 * h * h)).exp(),
                        };
                        for a in 0..3 {
                            s[a] += k * c[a];
                        }
                        wsum += k;
                    }
                }
            }
        }
        if wsum > 0.0 {
            ([s[0] / wsum, s[1] / wsum, s[2] / wsum], support)
        } else {
            (x, support)
        }
    };
    let tol2 = (1e-4 * h).powi(2);
    let mut modes: Vec<([f64; 3], f64)> = centres
        .iter()
        .map(|(c, _)| {
            let mut x = *c;
            let mut support = 0.0;
            for _ in 0..params.max_iter {
                let (y, s) = shift(x);
                support = s;
                let done = d2(x, y) <= tol2;
                x = y;
                if done {
                    break;
                }
            }
            (x, support)
        })
        .collect();
    // Strongest modes first (ties by position) and greedy merging within h.
    modes.sort_by(|a, b| {
        b.1.total_cmp(&a.1)
            .then(a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal))
    });
    let mut kept: Vec<[f64; 3]> = Vec::new();
    for (m, _) in modes {
        if kept.iter().all(|k| d2(*k, m) > h * h) {
            kept.push(m);
        }
    }
    // Nearest mode per point.
    let mut labels: Vec<usize> = pts
        .iter()
        .map(|p| {
            let mut best = (f64::INFINITY, 0);
            for (j, m) in kept.iter().enumerate() {
                let dd = d2(*p, *m);
                if dd < best.0 {
                    best = (dd, j);
                }
            }
            best.1
        })
        .collect();
    let mut sizes = vec![0usize; kept.len()];
    for &l in &labels {
        sizes[l] += 1;
    }
    // Relabel by size (descending), ties by the earlier (stronger) mode.
    let mut order: Vec<usize> = (0..kept.len()).filter(|&j| sizes[j] > 0).collect();
    order.sort_by(|&a, &b| sizes[b].cmp(&sizes[a]).then(a.cmp(&b)));
    let mut new_of = vec![usize::MAX; kept.len()];
    for (n, &o) in order.iter().enumerate() {
        new_of[o] = n;
    }
    for l in &mut labels {
        *l = new_of[*l];
    }
    Ok(Clustering {
        labels,
        modes: order.iter().map(|&o| kept[o]).collect(),
        sizes: order.iter().map(|&o| sizes[o]).collect(),
    })
}

/// Indices (ascending) of the points in the largest mean-shift cluster — the
/// object hypothesis of Alg. 6. `NoObject` if there are no points.
pub fn largest_cluster(points: &[[f32; 3]], params: &MeanShiftParams) -> Result<Vec<usize>> {
    let c = mean_shift(points, params)?;
    Ok((0..points.len()).filter(|&i| c.labels[i] == 0).collect())
}

/// Euclidean cluster extraction (PCL's `EuclideanClusterExtraction`): the
/// connected components of the graph linking points closer than `radius`
/// (m), by breadth-first search over a uniform hash grid of cell `radius`.
/// Returns one label per point, label 0 the largest component, then by size
/// (ties by the smallest point index), and the component sizes.
pub fn euclidean_components(points: &[[f32; 3]], radius: f64) -> (Vec<usize>, Vec<usize>) {
    let n = points.len();
    if n == 0 || !(radius.is_finite() && radius > 0.0) {
        return (vec![0; n], if n == 0 { vec![] } else { vec![n] });
    }
    let p64: Vec<[f64; 3]> = points.iter().map(|p| p.map(f64::from)).collect();
    let mut grid: Grid<Vec<usize>> = Grid::default();
    for (i, &p) in p64.iter().enumerate() {
        grid.entry(cell_of(p, radius)).or_default().push(i);
    }
    let r2 = radius * radius;
    let mut comp = vec![usize::MAX; n];
    let mut sizes = Vec::new();
    let mut queue = Vec::new();
    for start in 0..n {
        if comp[start] != usize::MAX {
            continue;
        }
        let c = sizes.len();
        comp[start] = c;
        queue.clear();
        queue.push(start);
        let mut size = 0;
        while let Some(i) = queue.pop() {
            size += 1;
            let (cx, cy, cz) = cell_of(p64[i], radius);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(bucket) = grid.get(&(cx + dx, cy + dy, cz + dz)) else {
                            continue;
                        };
                        for &j in bucket {
                            if comp[j] == usize::MAX && d2(p64[i], p64[j]) <= r2 {
                                comp[j] = c;
                                queue.push(j);
                            }
                        }
                    }
                }
            }
        }
        sizes.push(size);
    }
    // Relabel by size, largest first (components are numbered in order of
    // their smallest point, so a stable sort breaks ties by it).
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by(|&a, &b| sizes[b].cmp(&sizes[a]));
    let mut rank = vec![0; sizes.len()];
    for (r, &o) in order.iter().enumerate() {
        rank[o] = r;
    }
    (
        comp.iter().map(|&c| rank[c]).collect(),
        order.iter().map(|&o| sizes[o]).collect(),
    )
}

/// Whether each of `points` lies within `radius` (m) of some point of
/// `reference`, through a uniform hash grid of cell `radius` over the
/// reference. Non-finite points are never near; an empty reference or a
/// radius that is not finite and positive makes every answer `false`.
pub fn near_points(points: &[[f32; 3]], reference: &[[f32; 3]], radius: f64) -> Vec<bool> {
    if reference.is_empty() || !(radius.is_finite() && radius > 0.0) {
        return vec![false; points.len()];
    }
    let mut grid: Grid<Vec<[f64; 3]>> = Grid::default();
    for p in reference.iter().filter(|p| p.iter().all(|x| x.is_finite())) {
        let p = p.map(f64::from);
        grid.entry(cell_of(p, radius)).or_default().push(p);
    }
    let r2 = radius * radius;
    points
        .iter()
        .map(|p| {
            if !p.iter().all(|x| x.is_finite()) {
                return false;
            }
            let p = p.map(f64::from);
            let (cx, cy, cz) = cell_of(p, radius);
            (-1..=1).any(|dx| {
                (-1..=1).any(|dy| {
                    (-1..=1).any(|dz| {
                        grid.get(&(cx + dx, cy + dy, cz + dz))
                            .is_some_and(|b| b.iter().any(|&q| d2(p, q) <= r2))
                    })
                })
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn euclidean_components_split_at_the_radius_and_sort_by_size() {
        // A 10 × 10 grid at 1 cm spacing, a 3-point line 5 cm above it, and
        // a lone point: linked below 1.5 cm, three components.
        let mut pts = Vec::new();
        for i in 0..10 {
            for j in 0..10 {
                pts.push([i as f32 * 0.01, j as f32 * 0.01, 0.0]);
            }
        }
        pts.insert(0, [0.5, 0.5, 0.5]);
        for k in 0..3 {
            pts.push([k as f32 * 0.01, 0.0, 0.05]);
        }
        let (labels, sizes) = euclidean_components(&pts, 0.015);
        assert_eq!(sizes, vec![100, 3, 1]);
        assert_eq!(labels[0], 2);
        assert!(labels[1..101].iter().all(|&l| l == 0));
        assert!(labels[101..].iter().all(|&l| l == 1));
        // At 6 cm the line joins the grid; the lone point stays apart.
        assert_eq!(euclidean_components(&pts, 0.06).1, vec![103, 1]);
        assert_eq!(euclidean_components(&[], 0.01), (vec![], vec![]));
    }

    fn blobs(seed: u64) -> Vec<[f32; 3]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut pts = Vec::new();
        // Object: a 10 cm box of 600 points at (0.6, 0, 0.05).
        for _ in 0..600 {
            pts.push([
                0.6 + rng.random_range(-0.05..0.05),
                rng.random_range(-0.05..0.05),
                rng.random_range(0.0..0.1),
            ]);
        }
        // A smaller blob 40 cm away and scattered noise.
        for _ in 0..200 {
            pts.push([
                0.2 + rng.random_range(-0.03..0.03),
                0.3 + rng.random_range(-0.03..0.03),
                rng.random_range(0.0..0.06),
            ]);
        }
        for _ in 0..20 {
            pts.push([
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(0.2..1.0),
            ]);
        }
        pts
    }

    #[test]
    fn largest_cluster_is_the_object_for_both_kernels() {
        let pts = blobs(5);
        for kernel in [Kernel::Flat, Kernel::Gaussian] {
            let p = MeanShiftParams {
                bandwidth: 0.08,
                kernel,
                ..Default::default()
            };
            let c = mean_shift(&pts, &p).unwrap();
            assert!(c.sizes.windows(2).all(|w| w[0] >= w[1]));
            let big = largest_cluster(&pts, &p).unwrap();
            assert_eq!(big, (0..600).collect::<Vec<_>>(), "{kernel:?}");
            assert!((c.modes[0][0] - 0.6).abs() < 0.02, "{kernel:?} mode {:?}", c.modes[0]);
            // Deterministic, and independent of the input order.
            assert_eq!(c, mean_shift(&pts, &p).unwrap());
            let mut rev = pts.clone();
            rev.reverse();
            let cr = mean_shift(&rev, &p).unwrap();
            assert_eq!(cr.sizes, c.sizes);
        }
    }

    #[test]
    fn failures_are_typed() {
        let p = MeanShiftParams::default();
        assert!(matches!(mean_shift(&[], &p), Err(PerceptionError::NoObject { .. })));
        assert!(matches!(
            mean_shift(&[[0.0; 3]], &MeanShiftParams { bandwidth: 0.0, ..p }),
            Err(PerceptionError::InvalidInput(_))
        ));
        assert!(mean_shift(&[[f32::NAN, 0.0, 0.0]], &p).is_err());
        assert_eq!(largest_cluster(&[[1.0, 2.0, 3.0]], &p).unwrap(), vec![0]);
    }

    #[test]
    fn near_points_is_within_the_radius_of_the_reference() {
        let reference = [[0.0f32, 0.0, 0.0], [0.1, 0.0, 0.0]];
        let points = [
            [0.0f32, 0.0, 0.0099],  // 9.9 mm from the first
            [0.0, 0.0101, 0.0],     // 10.1 mm from it
            [0.105, 0.004, 0.0],    // 6.4 mm from the second
            [0.05, 0.0, 0.0],       // between them, 5 cm from both
            [f32::NAN, 0.0, 0.0],   // not a point
            [-0.0095, -0.001, 0.0], // across a cell boundary, 9.6 mm
        ];
        assert_eq!(
            near_points(&points, &reference, 0.01),
            [true, false, true, false, false, true]
        );
        assert_eq!(near_points(&points, &[], 0.01), [false; 6]);
        assert_eq!(near_points(&points, &reference, 0.0), [false; 6]);
    }
}
