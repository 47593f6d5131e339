//! Object tracking refinement, Alg. 7 (lines 4–5 and 14–15): a window of
//! size θ around the particle-filter estimate, colour-histogram
//! back-projection of the object model inside it (Swain & Ballard's ratio
//! histogram, the thesis's ref. 175), the back-projection convolved with the
//! object's shape (Fig. 6.11, sixth row), and the peak of the convolution,
//! found to sub-pixel precision, transformed back to the un-cropped image.

use super::codes::FrameCodes;
use super::foreground::{Blob, Rect};
use super::histogram::ColourHistogram;
use crate::error::{PerceptionError, Result};
use crate::trajectory::ImageWindow;

/// Refinement settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineParams {
    /// θ of Alg. 7, line 4: the crop window's size as a multiple of the
    /// object's bounding box in the first frame (`θ = window_scale · bbox`).
    pub window_scale: f64,
    /// Score of a pixel that background subtraction explains (`−penalty`)
    /// in the convolved back-projection; foreground pixels score their
    /// back-projection in `[0, 1]`.
    pub background_penalty: f64,
    /// The object is lost in a frame whose best convolution score is below
    /// `min_support` times the object's area (pixels).
    pub min_support: f64,
    /// The shape kernel is also tried turned by multiples of
    /// `rotation_step` (degrees) up to `max_rotation` either way, the
    /// neighbours of the last frame's turn in each frame: a pushed object
    /// that yaws turns its silhouette. `max_rotation = 0` keeps the first
    /// frame's shape.
    pub max_rotation: f64,
    /// See `max_rotation` (degrees, > 0).
    pub rotation_step: f64,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            window_scale: 1.5,
            background_penalty: 1.0,
            min_support: 0.25,
            max_rotation: 30.0,
            rotation_step: 5.0,
        }
    }
}

impl RefineParams {
    /// Checks the settings; errors name the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.window_scale.is_finite() && self.window_scale >= 1.0 && self.window_scale <= 20.0) {
            return Err(PerceptionError::InvalidInput(format!(
                "RefineParams::window_scale must be in [1, 20], got {}",
                self.window_scale
            )));
        }
        if !(self.background_penalty.is_finite() && self.background_penalty >= 0.0) {
            return Err(PerceptionError::InvalidInput(format!(
                "RefineParams::background_penalty must be finite and ≥ 0, got {}",
                self.background_penalty
            )));
        }
        let rotation_ok = (0.0..=90.0).contains(&self.max_rotation)
            && self.rotation_step.is_finite()
            && self.rotation_step > 0.0
            && self.max_rotation / self.rotation_step <= 90.0;
        if !rotation_ok {
            return Err(PerceptionError::InvalidInput(format!(
                "RefineParams::max_rotation must be in [0, 90] and rotation_step > 0 with at most 90 steps (degrees), got {} and {}",
                self.max_rotation, self.rotation_step
            )));
        }
        if !(0.0..=1.0).contains(&self.min_support) {
            return Err(PerceptionError::InvalidInput(format!(
                "RefineParams::min_support must be in [0, 1], got {}",
                self.min_support
            )));
        }
        Ok(())
    }
}

/// The object's shape from the first frame (`M` of Alg. 7, line 12, as a
/// mask), possibly turned: horizontal runs relative to a reference pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeKernel {
    /// Runs `(dy, dx_first, dx_last)` relative to the reference pixel.
    pub runs: Vec<(i32, i32, i32)>,
    /// Blob centroid minus the reference pixel (pixels).
    pub centroid_offset: [f64; 2],
    /// Half-size of the mask's bounding box (pixels).
    pub half_size: [f64; 2],
    /// Extents `[dx_min, dx_max, dy_min, dy_max]` of the runs.
    pub extent: [i32; 4],
    /// Number of pixels.
    pub area: usize,
    /// Turn of the first frame's shape (radians, image x towards y).
    pub angle: f64,
}

impl ShapeKernel {
    /// The kernel of a blob, the reference pixel its rounded centroid.
    pub fn from_blob(blob: &Blob) -> ShapeKernel {
        let r = blob.centroid.map(|c| c.round());
        let rel: Vec<[i32; 2]> = blob
            .pixels
            .iter()
            .map(|&[u, v]| [(u as f64 - r[0]) as i32, (v as f64 - r[1]) as i32])
            .collect();
        Self::from_offsets(&rel, [blob.centroid[0] - r[0], blob.centroid[1] - r[1]], 0.0)
    }

    /// The blob's shape turned by `angle` (radians) about its centroid: the
    /// pixels whose centres turned back by `angle` fall on a blob pixel.
    pub fn rotated(blob: &Blob, angle: f64) -> ShapeKernel {
        if angle == 0.0 {
            return Self::from_blob(blob);
        }
        let c = blob.centroid;
        let r = c.map(|x| x.round());
        let inside: std::collections::HashSet<[u32; 2]> = blob.pixels.iter().copied().collect();
        let reach = blob
            .pixels
            .iter()
            .map(|&[u, v]| (u as f64 - c[0]).hypot(v as f64 - c[1]))
            .fold(0.0, f64::max)
            .ceil() as i32
            + 2;
        let (sn, cs) = angle.sin_cos();
        let mut rel = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                // Pixel centre relative to the centroid, turned back.
                let (x, y) = (r[0] + dx as f64 - c[0], r[1] + dy as f64 - c[1]);
                let (bx, by) = (cs * x + sn * y + c[0], -sn * x + cs * y + c[1]);
                let (bu, bv) = (bx.round(), by.round());
                if bu >= 0.0 && bv >= 0.0 && inside.contains(&[bu as u32, bv as u32]) {
                    rel.push([dx, dy]);
                }
            }
        }
        Self::from_offsets(&rel, [c[0] - r[0], c[1] - r[1]], angle)
    }

    fn from_offsets(rel: &[[i32; 2]], centroid_offset: [f64; 2], angle: f64) -> ShapeKernel {
        let mut rows: std::collections::BTreeMap<i32, Vec<i32>> = std::collections::BTreeMap::new();
        for &[dx, dy] in rel {
            rows.entry(dy).or_default().push(dx);
        }
        let mut runs = Vec::new();
        let mut extent = [i32::MAX, i32::MIN, i32::MAX, i32::MIN];
        for (dy, mut xs) in rows {
            xs.sort_unstable();
            let mut start = xs[0];
            let mut last = xs[0];
            for &x in &xs[1..] {
                if x != last + 1 {
                    runs.push((dy, start, last));
                    start = x;
                }
                last = x;
            }
            runs.push((dy, start, last));
            extent = [
                extent[0].min(xs[0]),
                extent[1].max(last),
                extent[2].min(dy),
                extent[3].max(dy),
            ];
        }
        if runs.is_empty() {
            extent = [0, 0, 0, 0];
        }
        ShapeKernel {
            runs,
            centroid_offset,
            half_size: [
                (extent[1] - extent[0] + 1) as f64 / 2.0,
                (extent[3] - extent[2] + 1) as f64 / 2.0,
            ],
            extent,
            area: rel.len(),
            angle,
        }
    }
}

/// The first frame's shape at the turns `−max_rotation, …, 0, …,
/// +max_rotation` (in steps of `rotation_step`); the unturned one is in the
/// middle.
pub fn shape_kernels(blob: &Blob, params: &RefineParams) -> Vec<ShapeKernel> {
    let n = (params.max_rotation / params.rotation_step).floor() as i64;
    (-n..=n)
        .map(|i| ShapeKernel::rotated(blob, (i as f64 * params.rotation_step).to_radians()))
        .collect()
}

/// The refined location of the object in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refined {
    /// Refined object centre `q` (pixels, image frame; Alg. 7, line 15).
    pub centre: [f64; 2],
    /// The object's window at the refined centre.
    pub window: ImageWindow,
    /// The crop window of size θ that was searched.
    pub search: Rect,
    /// Best convolution score (pixels' worth of object).
    pub score: f64,
    /// Index of the shape kernel that scored best.
    pub kernel: usize,
}

/// Sub-pixel offset of a parabola's vertex through three samples.
fn parabola(a: f64, b: f64, c: f64) -> f64 {
    let d = a - 2.0 * b + c;
    if d < -1e-12 {
        (0.5 * (a - c) / d).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

/// Alg. 7, lines 4–5 and 14–15 for one frame: localises the object around
/// the particle-filter estimate `p` (pixels) with the shape kernel
/// `kernels[current]` (in range), then tries its neighbours in `kernels` (the
/// shape turned a step either way) around the position found. `model` holds
/// the object model's counts. Fails with [`PerceptionError::NoObject`]
/// naming `frame` if the window leaves the image or too little of the
/// object is found.
pub(crate) fn refine(
    codes: &mut FrameCodes<'_>,
    model: &ColourHistogram,
    kernels: &[ShapeKernel],
    current: usize,
    p: [f64; 2],
    params: &RefineParams,
    frame: usize,
) -> Result<Refined> {
    let (w, h) = (codes.width(), codes.height());
    let base = &kernels[kernels.len() / 2];
    let half = base.half_size.map(|s| (params.window_scale * s).max(1.0));
    let lost = |why: String| PerceptionError::NoObject {
        reason: format!("colour tracker lost the object at frame {frame}: {why}"),
    };
    let search =
        Rect::around(p, half, w, h).ok_or_else(|| lost(format!("window around {p:?} is outside the image")))?;
    let candidates: Vec<usize> = (current.saturating_sub(1)..(current + 2).min(kernels.len())).collect();
    let mut ext = [0i32; 4];
    for &j in &candidates {
        let e = kernels[j].extent;
        ext = [ext[0].min(e[0]), ext[1].max(e[1]), ext[2].min(e[2]), ext[3].max(e[3])];
    }
    let [ex0, ex1, ey0, ey1] = ext;
    let gx0 = (search.x0 as i64 + ex0 as i64).max(0);
    let gy0 = (search.y0 as i64 + ey0 as i64).max(0);
    let gx1 = (search.x0 as i64 + search.width as i64 - 1 + ex1 as i64).min(w as i64 - 1);
    let gy1 = (search.y0 as i64 + search.height as i64 - 1 + ey1 as i64).min(h as i64 - 1);
    let grid = Rect {
        x0: gx0 as u32,
        y0: gy0 as u32,
        width: (gx1 - gx0 + 1) as u32,
        height: (gy1 - gy0 + 1) as u32,
    };
    codes.fill(grid);
    let bg = codes.background_bin();
    // Alg. 7, line 14: the window's histogram and the ratio histogram.
    let mut window_hist = ColourHistogram::zeros(model.bins.len());
    for v in search.y0..search.y0 + search.height {
        for u in search.x0..search.x0 + search.width {
            let c = codes.code(u, v);
            if c != bg {
                window_hist.bins[c as usize] += 1.0;
            }
        }
    }
    let mut score_of = model.ratio(&window_hist);
    score_of[bg as usize] = -params.background_penalty;
    // Row prefix sums of the back-projection over the grid.
    let gw = grid.width as usize;
    let mut prefix = vec![0.0f64; (gw + 1) * grid.height as usize];
    for y in 0..grid.height as usize {
        let row = &mut prefix[y * (gw + 1)..(y + 1) * (gw + 1)];
        let mut acc = 0.0;
        for x in 0..gw {
            acc += score_of[codes.code(grid.x0 + x as u32, grid.y0 + y as u32) as usize];
            row[x + 1] = acc;
        }
    }
    // The convolution with an object shape at a reference pixel of the
    // window (pixels outside the image contribute nothing).
    let sw = search.width as usize;
    let sh = search.height as usize;
    let conv = |kernel: &ShapeKernel, sx: usize, sy: usize| -> f64 {
        let (cu, cv) = (search.x0 as i64 + sx as i64, search.y0 as i64 + sy as i64);
        let mut s = 0.0;
        for &(dy, a, b) in &kernel.runs {
            let y = cv + dy as i64 - gy0;
            if y < 0 || y >= grid.height as i64 {
                continue;
            }
            let xa = (cu + a as i64 - gx0).max(0);
            let xb = (cu + b as i64 - gx0 + 1).min(gw as i64);
            if xb > xa {
                let row = y as usize * (gw + 1);
                s += prefix[row + xb as usize] - prefix[row + xa as usize];
            }
        }
        s
    };
    // Coarse to fine with the current shape: every `stride`-th reference
    // pixel of the window, then every pixel around the best coarse one; the
    // turned shapes around that.
    let stride = ((base.half_size[0].min(base.half_size[1]) / 4.0).floor() as usize).clamp(1, 4);
    let local = |kernel: &ShapeKernel, (s0, cx, cy): (f64, usize, usize), r: usize| {
        let mut kb = (s0, cx, cy);
        for sy in cy.saturating_sub(r)..(cy + r + 1).min(sh) {
            for sx in cx.saturating_sub(r)..(cx + r + 1).min(sw) {
                let s = conv(kernel, sx, sy);
                if s > kb.0 {
                    kb = (s, sx, sy);
                }
            }
        }
        kb
    };
    let kernel = &kernels[current];
    let mut coarse = (f64::NEG_INFINITY, 0usize, 0usize);
    for sy in (0..sh).step_by(stride) {
        for sx in (0..sw).step_by(stride) {
            let s = conv(kernel, sx, sy);
            if s > coarse.0 {
                coarse = (s, sx, sy);
            }
        }
    }
    let (s0, x0, y0) = local(kernel, coarse, stride);
    let mut best = (s0, x0, y0, current);
    for &j in candidates.iter().filter(|&&j| j != current) {
        let kb = local(&kernels[j], (f64::NEG_INFINITY, x0, y0), stride);
        if kb.0 > best.0 {
            best = (kb.0, kb.1, kb.2, j);
        }
    }
    let (best, bx, by, j) = best;
    let kernel = &kernels[j];
    if best < params.min_support * kernel.area as f64 {
        return Err(lost(format!(
            "convolved back-projection peak {best:.1} < min_support {} × object area {}",
            params.min_support, kernel.area
        )));
    }
    let at = |x: usize, y: usize| conv(kernel, x, y);
    let dx = if bx > 0 && bx + 1 < sw {
        parabola(at(bx - 1, by), best, at(bx + 1, by))
    } else {
        0.0
    };
    let dy = if by > 0 && by + 1 < sh {
        parabola(at(bx, by - 1), best, at(bx, by + 1))
    } else {
        0.0
    };
    let centre = [
        search.x0 as f64 + bx as f64 + dx + kernel.centroid_offset[0],
        search.y0 as f64 + by as f64 + dy + kernel.centroid_offset[1],
    ];
    Ok(Refined {
        centre,
        window: ImageWindow {
            centre,
            half_size: kernel.half_size,
        },
        search,
        score: best,
        kernel: j,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_finds_the_vertex() {
        // y = −(x − 0.3)² sampled at −1, 0, 1.
        let f = |x: f64| -(x - 0.3f64).powi(2);
        assert!((parabola(f(-1.0), f(0.0), f(1.0)) - 0.3).abs() < 1e-12);
        assert_eq!(parabola(1.0, 1.0, 1.0), 0.0);
    }

    #[test]
    fn kernel_runs_follow_the_blob() {
        let mut pixels = Vec::new();
        for v in 10..13u32 {
            for u in 20..25u32 {
                if !(v == 11 && u == 22) {
                    pixels.push([u, v]);
                }
            }
        }
        let n = pixels.len() as f64;
        let cu = pixels.iter().map(|p| p[0] as f64).sum::<f64>() / n;
        let cv = pixels.iter().map(|p| p[1] as f64).sum::<f64>() / n;
        let blob = Blob {
            area: pixels.len(),
            pixels,
            centroid: [cu, cv],
            bbox: Rect {
                x0: 20,
                y0: 10,
                width: 5,
                height: 3,
            },
        };
        let k = ShapeKernel::from_blob(&blob);
        assert_eq!(k.runs, vec![(-1, -2, 2), (0, -2, -1), (0, 1, 2), (1, -2, 2)]);
        assert_eq!(k.extent, [-2, 2, -1, 1]);
        assert_eq!(k.area, 14);
        assert_eq!(k.half_size, [2.5, 1.5]);
        // A quarter turn swaps the extents and keeps the area.
        let q = ShapeKernel::rotated(&blob, std::f64::consts::FRAC_PI_2);
        assert_eq!(q.area, 14);
        assert_eq!(q.half_size, [1.5, 2.5]);
        let ks = shape_kernels(&blob, &RefineParams::default());
        assert_eq!(ks.len(), 13);
        assert_eq!(ks[6], k);
    }
}
