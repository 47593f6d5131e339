//! The 2-D sheet lattice on which a codebook's prototypes sit (Sec. 4.1.1.2).

use serde::{Deserialize, Serialize};

use crate::error::{LearnerError, Result};

/// Arrangement of lattice nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LatticeShape {
    /// Nodes on a square grid, neighbours at distance 1 along rows and columns.
    Rectangular,
    /// Hexagonal sheet: odd rows shifted by ½, row spacing √3/2, so all six
    /// neighbours of a node lie at distance 1 (the SOM Toolbox convention).
    Hexagonal,
}

impl std::fmt::Display for LatticeShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LatticeShape::Rectangular => "rectangular",
            LatticeShape::Hexagonal => "hexagonal",
        })
    }
}

/// Serialized form of a [`Lattice`]: only its shape parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct LatticeSpec {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Node arrangement.
    pub shape: LatticeShape,
}

/// A `rows × cols` sheet lattice with node locations `r^j ∈ ℝ²` and the
/// precomputed squared lattice distances `|r^c − r^j|²` used by the
/// neighbourhood functions (Eqs. 4.8–4.10, 4.13).
///
/// Node `j` is at row `j / cols`, column `j % cols`.
///
/// ```
/// use afford_learner::lattice::{Lattice, LatticeShape};
/// let hex = Lattice::new(7, 7, LatticeShape::Hexagonal).unwrap();
/// assert_eq!(hex.len(), 49);
/// // node 8 (row 1, col 1) neighbours node 1 (row 0, col 1) at distance 1
/// assert!((hex.squared_distance(8, 1) - 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LatticeSpec", into = "LatticeSpec")]
pub struct Lattice {
    spec: LatticeSpec,
    positions: Vec<[f64; 2]>,
    squared: Vec<f64>,
    levels: Vec<f64>,
    level_of: Vec<u32>,
}

impl TryFrom<LatticeSpec> for Lattice {
    type Error = LearnerError;

    /// As [`Lattice::new`], so a model file cannot ask for a lattice that
    /// [`Lattice::new`] refuses.
    fn try_from(spec: LatticeSpec) -> Result<Self> {
        Lattice::new(spec.rows, spec.cols, spec.shape)
    }
}

impl From<Lattice> for LatticeSpec {
    fn from(l: Lattice) -> Self {
        l.spec
    }
}

impl Lattice {
    /// The most nodes a lattice holds. The lattice keeps the squared
    /// distances between all pairs of nodes (`8·M²` bytes and as much again
    /// for their levels: about 200 MB at this bound); the thesis's
    /// codebooks have 49 and 10.
    pub const MAX_NODES: usize = 4096;

    /// A lattice of `rows × cols` nodes; both must be at least 1 and the
    /// lattice must hold at least 2 and at most [`Self::MAX_NODES`] nodes.
    pub fn new(rows: usize, cols: usize, shape: LatticeShape) -> Result<Self> {
        if rows == 0 {
            return Err(LearnerError::invalid("rows", rows, "at least 1"));
        }
        if cols == 0 {
            return Err(LearnerError::invalid("cols", cols, "at least 1"));
        }
        let nodes = rows.saturating_mul(cols);
        if nodes < 2 {
            return Err(LearnerError::invalid("rows × cols", nodes, "at least 2 nodes"));
        }
        if nodes > Self::MAX_NODES {
            return Err(LearnerError::invalid(
                "rows × cols",
                format!("{rows} × {cols}"),
                format!("at most {} nodes", Self::MAX_NODES),
            ));
        }
        Ok(Self::build(LatticeSpec { rows, cols, shape }))
    }

    fn build(spec: LatticeSpec) -> Self {
        let m = spec.rows * spec.cols;
        let positions: Vec<[f64; 2]> = (0..m)
            .map(|j| {
                let (r, c) = ((j / spec.cols) as f64, (j % spec.cols) as f64);
                match spec.shape {
                    LatticeShape::Rectangular => [c, r],
                    LatticeShape::Hexagonal => {
                        let shift = if (j / spec.cols) % 2 == 1 { 0.5 } else { 0.0 };
                        [c + shift, r * 3f64.sqrt() / 2.0]
                    }
                }
            })
            .collect();
        let mut squared = vec![0.0; m * m];
        for a in 0..m {
            for b in 0..m {
                let dx = positions[a][0] - positions[b][0];
                let dy = positions[a][1] - positions[b][1];
                squared[a * m + b] = dx * dx + dy * dy;
            }
        }
        // The distinct squared distances ("levels"): a kernel that depends
        // only on the lattice distance needs one evaluation per level.
        let mut levels: Vec<f64> = Vec::new();
        let mut sorted = squared.clone();
        sorted.sort_by(f64::total_cmp);
        for d in sorted {
            if levels.last().is_none_or(|&l| d - l > 1e-9) {
                levels.push(d);
            }
        }
        let level_of = squared
            .iter()
            .map(|&d| levels.partition_point(|&l| l < d - 1e-9) as u32)
            .collect();
        Lattice {
            spec,
            positions,
            squared,
            levels,
            level_of,
        }
    }

    /// The distinct squared lattice distances, ascending.
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// For every node, the index into [`Self::levels`] of its squared
    /// distance from node `c`.
    pub fn levels_from(&self, c: usize) -> &[u32] {
        let m = self.len();
        &self.level_of[c * m..(c + 1) * m]
    }

    /// Number of nodes `M`.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Always false: a lattice holds at least two nodes.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Rows of the sheet.
    pub fn rows(&self) -> usize {
        self.spec.rows
    }

    /// Columns of the sheet.
    pub fn cols(&self) -> usize {
        self.spec.cols
    }

    /// Node arrangement.
    pub fn shape(&self) -> LatticeShape {
        self.spec.shape
    }

    /// Location `r^j` of node `j`.
    pub fn position(&self, j: usize) -> [f64; 2] {
        self.positions[j]
    }

    /// `|r^a − r^b|²`.
    pub fn squared_distance(&self, a: usize, b: usize) -> f64 {
        self.squared[a * self.len() + b]
    }

    /// Squared lattice distances from node `c` to every node.
    pub fn squared_distances_from(&self, c: usize) -> &[f64] {
        let m = self.len();
        &self.squared[c * m..(c + 1) * m]
    }
}

impl std::fmt::Display for Lattice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}×{} {}", self.spec.rows, self.spec.cols, self.spec.shape)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangular_distances() {
        let l = Lattice::new(2, 3, LatticeShape::Rectangular).unwrap();
        assert_eq!(l.squared_distance(0, 1), 1.0);
        assert_eq!(l.squared_distance(0, 3), 1.0);
        assert_eq!(l.squared_distance(0, 5), 5.0);
    }

    #[test]
    fn hexagonal_has_six_unit_neighbours_inside() {
        let l = Lattice::new(5, 5, LatticeShape::Hexagonal).unwrap();
        let centre = 2 * 5 + 2;
        let n = l
            .squared_distances_from(centre)
            .iter()
            .filter(|&&d| (d - 1.0).abs() < 1e-9)
            .count();
        assert_eq!(n, 6);
    }

    #[test]
    fn levels_cover_every_distance() {
        let l = Lattice::new(7, 7, LatticeShape::Hexagonal).unwrap();
        assert_eq!(l.levels().len(), 24);
        for c in 0..l.len() {
            for (j, &k) in l.levels_from(c).iter().enumerate() {
                assert!((l.levels()[k as usize] - l.squared_distance(c, j)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn rejects_degenerate_sizes() {
        assert!(Lattice::new(0, 3, LatticeShape::Hexagonal).is_err());
        assert!(Lattice::new(1, 1, LatticeShape::Rectangular).is_err());
        assert!(Lattice::new(64, 64, LatticeShape::Rectangular).is_ok());
        let e = Lattice::new(65, 64, LatticeShape::Rectangular).unwrap_err().to_string();
        assert!(e.contains("65 × 64") && e.contains("4096"), "{e}");
        assert!(Lattice::new(usize::MAX, 2, LatticeShape::Rectangular).is_err());
    }

    #[test]
    fn serde_keeps_only_the_spec() {
        let l = Lattice::new(3, 4, LatticeShape::Hexagonal).unwrap();
        let s = serde_json::to_string(&l).unwrap();
        assert!(s.contains("\"rows\":3"));
        let back: Lattice = serde_json::from_str(&s).unwrap();
        assert_eq!(back, l);
        // a file cannot ask for what Lattice::new refuses
        let huge = r#"{"rows":100000,"cols":100000,"shape":"Hexagonal"}"#;
        let e = serde_json::from_str::<Lattice>(huge).unwrap_err().to_string();
        assert!(e.contains("at most 4096 nodes"), "{e}");
    }
}
