//! The nine 2-D shape features O^a of the Katana rig (thesis Sec. 6.2.1.2),
//! computed from a binary object mask with the definitions of scikit-image's
//! `regionprops` (the MATLAB `regionprops` the thesis used), all foreground
//! pixels forming one region:
//!
//! | name | feature | definition |
//! |---|---|---|
//! | `O1a` | area | number of pixels |
//! | `O2a` | convex area | pixel centres inside or on the convex hull of the pixels' edge midpoints (`convex_hull_image`, `include_borders=True`) |
//! | `O3a` | eccentricity | `√(1 − λ₂/λ₁)`, λ the eigenvalues of the pixel-centre covariance |
//! | `O4a` | equivalent diameter | `√(4·area/π)` |
//! | `O5a` | extent | area / bounding-box area |
//! | `O6a` | filled area | area after filling holes (background not 8-connected to the bounding-box border) |
//! | `O7a` | major axis length | `4√λ₁` |
//! | `O8a` | minor axis length | `4√λ₂` |
//! | `O9a` | perimeter | `skimage.measure.perimeter(neighborhood=4)`: 4-connected border pixels weighted by their border neighbours (1, √2 or (1+√2)/2) |
//!
//! Convex hull: Andrew's monotone chain, written here in exact integer
//! arithmetic on doubled coordinates (pixel edge midpoints are half-integers),
//! so the point-in-hull test matches skimage's `grid_points_in_poly` on the
//! hull boundary exactly — a floating-point hull crate would not guarantee that.

use crate::error::{PerceptionError, Result};

/// A binary mask, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BinaryMask {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// `width·height` values, `true` = object.
    pub data: Vec<bool>,
}

impl BinaryMask {
    /// Wraps row-major values; fails if the length is not `width·height`.
    pub fn new(width: u32, height: u32, data: Vec<bool>) -> Result<Self> {
        if data.len() != width as usize * height as usize {
            return Err(PerceptionError::InvalidInput(format!(
                "mask {width}×{height} needs {} values, got {}",
                width as usize * height as usize,
                data.len()
            )));
        }
        Ok(BinaryMask { width, height, data })
    }

    /// Foreground = pixels of a greyscale image equal to `value` (e.g. an instance id),
    /// or non-zero when `value` is `None`.
    pub fn from_gray(img: &image::GrayImage, value: Option<u8>) -> Self {
        let data = img.as_raw().iter().map(|&p| value.map_or(p != 0, |v| p == v)).collect();
        BinaryMask {
            width: img.width(),
            height: img.height(),
            data,
        }
    }

    /// Whether (row, col) is foreground; `false` outside the image.
    pub fn get(&self, r: i64, c: i64) -> bool {
        r >= 0
            && c >= 0
            && r < self.height as i64
            && c < self.width as i64
            && self.data[(r * self.width as i64 + c) as usize]
    }
}

/// Number of features in [`Shape2d`].
pub const N_SHAPE2D: usize = 9;

/// Feature names, in the order of [`Shape2d::to_array`] (thesis O_1^a … O_9^a).
pub const SHAPE2D_NAMES: [&str; N_SHAPE2D] = ["O1a", "O2a", "O3a", "O4a", "O5a", "O6a", "O7a", "O8a", "O9a"];

/// The nine 2-D shape features O^a (Sec. 6.2.1.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape2d {
    /// O_1^a: number of pixels.
    pub area: f64,
    /// O_2^a: pixels in the convex hull.
    pub convex_area: f64,
    /// O_3^a: eccentricity of the same-moments ellipse.
    pub eccentricity: f64,
    /// O_4^a: diameter of the circle of the same area.
    pub equivalent_diameter: f64,
    /// O_5^a: area / bounding-box area.
    pub extent: f64,
    /// O_6^a: area with holes filled.
    pub filled_area: f64,
    /// O_7^a: major axis length of the same-moments ellipse.
    pub major_axis_length: f64,
    /// O_8^a: minor axis length of the same-moments ellipse.
    pub minor_axis_length: f64,
    /// O_9^a: perimeter.
    pub perimeter: f64,
}

impl Shape2d {
    /// The features in thesis order (names in [`SHAPE2D_NAMES`]).
    pub fn to_array(&self) -> [f64; N_SHAPE2D] {
        [
            self.area,
            self.convex_area,
            self.eccentricity,
            self.equivalent_diameter,
            self.extent,
            self.filled_area,
            self.major_axis_length,
            self.minor_axis_length,
            self.perimeter,
        ]
    }
}

/// Computes O^a of the mask's foreground. `NoObject` if the mask is empty.
pub fn shape2d(mask: &BinaryMask) -> Result<Shape2d> {
    if mask.data.len() != mask.width as usize * mask.height as usize {
        return Err(PerceptionError::InvalidInput(
            "mask data length is not width·height".into(),
        ));
    }
    let (w, h) = (mask.width as i64, mask.height as i64);
    let (mut r0, mut r1, mut c0, mut c1) = (i64::MAX, i64::MIN, i64::MAX, i64::MIN);
    let (mut n, mut sr, mut sc) = (0u64, 0f64, 0f64);
    for r in 0..h {
        for c in 0..w {
            if mask.get(r, c) {
                n += 1;
                sr += r as f64;
                sc += c as f64;
                r0 = r0.min(r);
                r1 = r1.max(r);
                c0 = c0.min(c);
                c1 = c1.max(c);
            }
        }
    }
    if n == 0 {
        return Err(PerceptionError::NoObject {
            reason: "the mask is empty".into(),
        });
    }
    let area = n as f64;
    let (mr, mc) = (sr / area, sc / area);
    let (mut mrr, mut mcc, mut mrc) = (0f64, 0f64, 0f64);
    for r in r0..=r1 {
        for c in c0..=c1 {
            if mask.get(r, c) {
                let (dr, dc) = (r as f64 - mr, c as f64 - mc);
                mrr += dr * dr;
                mcc += dc * dc;
                mrc += dr * dc;
            }
        }
    }
    let (a, b, d) = (mrr / area, mrc / area, mcc / area);
    let tr = (a + d) / 2.0;
    let disc = (((a - d) / 2.0).powi(2) + b * b).sqrt();
    let l1 = (tr + disc).max(0.0);
    let l2 = (tr - disc).max(0.0);
    let eccentricity = if l1 == 0.0 { 0.0 } else { (1.0 - l2 / l1).sqrt() };
    let bbox = ((r1 - r0 + 1) * (c1 - c0 + 1)) as f64;
    Ok(Shape2d {
        area,
        convex_area: convex_area(mask, (r0, r1, c0, c1)) as f64,
        eccentricity,
        equivalent_diameter: (4.0 * area / std::f64::consts::PI).sqrt(),
        extent: area / bbox,
        filled_area: filled_area(mask, (r0, r1, c0, c1)) as f64,
        major_axis_length: 4.0 * l1.sqrt(),
        minor_axis_length: 4.0 * l2.sqrt(),
        perimeter: perimeter(mask, (r0, r1, c0, c1)),
    })
}

type Bbox = (i64, i64, i64, i64);

fn cross(o: (i64, i64), a: (i64, i64), b: (i64, i64)) -> i64 {
    (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
}

/// Andrew's monotone chain: the convex hull, counter-clockwise, without
/// collinear points. Fewer than 3 distinct points give them back sorted.
pub fn convex_hull(points: &[(i64, i64)]) -> Vec<(i64, i64)> {
    let mut p = points.to_vec();
    p.sort_unstable();
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<(i64, i64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(i64, i64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Pixel centres inside or on the hull of the foreground pixels' edge midpoints.
fn convex_area(mask: &BinaryMask, (r0, r1, c0, c1): Bbox) -> u64 {
    // Row extremes suffice for the hull; doubled coordinates make midpoints integer.
    let mut pts = Vec::new();
    for r in r0..=r1 {
        let row: Vec<i64> = (c0..=c1).filter(|&c| mask.get(r, c)).collect();
        if let (Some(&a), Some(&b)) = (row.first(), row.last()) {
            for c in [a, b] {
                let (y, x) = (2 * r, 2 * c);
                pts.extend([(y - 1, x), (y + 1, x), (y, x - 1), (y, x + 1)]);
            }
        }
    }
    let hull = convex_hull(&pts);
    let m = hull.len();
    let mut count = 0;
    for r in r0..=r1 {
        for c in c0..=c1 {
            let q = (2 * r, 2 * c);
            if (0..m).all(|i| cross(hull[i], hull[(i + 1) % m], q) >= 0) {
                count += 1;
            }
        }
    }
    count
}

/// Area after filling holes: background pixels of the bounding box that are
/// not 8-connected to its border become foreground (`binary_fill_holes` with
/// a 3×3 structure on the region image).
fn filled_area(mask: &BinaryMask, (r0, r1, c0, c1): Bbox) -> u64 {
    let (bh, bw) = ((r1 - r0 + 1) as usize, (c1 - c0 + 1) as usize);
    let fg = |r: usize, c: usize| mask.get(r0 + r as i64, c0 + c as i64);
    let mut outside = vec![false; bh * bw];
    let mut stack = Vec::new();
    for r in 0..bh {
        for c in 0..bw {
            if (r == 0 || c == 0 || r == bh - 1 || c == bw - 1) && !fg(r, c) {
                outside[r * bw + c] = true;
                stack.push((r, c));
            }
        }
    }
    while let Some((r, c)) = stack.pop() {
        for dr in -1i64..=1 {
            for dc in -1i64..=1 {
                let (nr, nc) = (r as i64 + dr, c as i64 + dc);
                if nr < 0 || nc < 0 || nr >= bh as i64 || nc >= bw as i64 {
                    continue;
                }
                let (nr, nc) = (nr as usize, nc as usize);
                if !fg(nr, nc) && !outside[nr * bw + nc] {
                    outside[nr * bw + nc] = true;
                    stack.push((nr, nc));
                }
            }
        }
    }
    (bh * bw) as u64 - outside.iter().filter(|&&o| o).count() as u64
}

/// `skimage.measure.perimeter(image, neighborhood=4)`.
fn perimeter(mask: &BinaryMask, (r0, r1, c0, c1): Bbox) -> f64 {
    let border = |r: i64, c: i64| -> bool {
        mask.get(r, c) && !(mask.get(r - 1, c) && mask.get(r + 1, c) && mask.get(r, c - 1) && mask.get(r, c + 1))
    };
    let s2 = std::f64::consts::SQRT_2;
    let mut total = 0.0;
    for r in r0..=r1 {
        for c in c0..=c1 {
            if !border(r, c) {
                continue; // only odd codes (border centre) carry weight
            }
            let mut code = 1;
            for (dr, dc) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
                code += 2 * border(r + dr, c + dc) as usize;
            }
            for (dr, dc) in [(-1, -1), (-1, 1), (1, -1), (1, 1)] {
                code += 10 * border(r + dr, c + dc) as usize;
            }
            total += match code {
                5 | 7 | 15 | 17 | 25 | 27 => 1.0,
                21 | 33 => s2,
                13 | 23 => (1.0 + s2) / 2.0,
                _ => 0.0,
            };
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(w: u32, h: u32, r0: u32, r1: u32, c0: u32, c1: u32) -> BinaryMask {
        let data = (0..h)
            .flat_map(|r| (0..w).map(move |c| r >= r0 && r <= r1 && c >= c0 && c <= c1))
            .collect();
        BinaryMask::new(w, h, data).unwrap()
    }

    #[test]
    fn rectangle_by_hand() {
        let s = shape2d(&rect(20, 10, 2, 5, 3, 12)).unwrap(); // 4 rows × 10 columns
        assert_eq!(s.area, 40.0);
        assert_eq!(s.convex_area, 40.0);
        assert_eq!(s.filled_area, 40.0);
        assert_eq!(s.extent, 1.0);
        // Covariance: columns var (10²−1)/12, rows (4²−1)/12.
        assert!((s.major_axis_length - 4.0 * (99.0f64 / 12.0).sqrt()).abs() < 1e-12);
        assert!((s.minor_axis_length - 4.0 * (15.0f64 / 12.0).sqrt()).abs() < 1e-12);
        // skimage.measure.perimeter of this block is 24 (its 24 border pixels weigh 1 each).
        assert_eq!(s.perimeter, 24.0);
    }

    #[test]
    fn hull_is_ccw_without_collinear_points() {
        let h = convex_hull(&[(0, 0), (2, 0), (1, 0), (2, 2), (0, 2), (1, 1)]);
        assert_eq!(h, vec![(0, 0), (2, 0), (2, 2), (0, 2)]);
        assert_eq!(convex_hull(&[(1, 1), (1, 1)]), vec![(1, 1)]);
    }

    #[test]
    fn empty_mask_is_no_object() {
        assert!(matches!(
            shape2d(&rect(5, 5, 9, 9, 9, 9)),
            Err(PerceptionError::NoObject { .. })
        ));
        assert!(BinaryMask::new(2, 2, vec![true]).is_err());
    }
}
