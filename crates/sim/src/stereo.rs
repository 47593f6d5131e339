//! Bumblebee 2 stereo depth by block matching on the rendered image pair
//! (thesis Sec. 6.1.1.2; the realistic model of a `stereo` camera).
//!
//! The left (reference) and right cameras are rectified pinholes with the same
//! intrinsics and a horizontal baseline b ([`Camera::stereo_partner`]), so a
//! surface at depth z seen at left column u appears in the right image at
//! `u − d` on the same row, `d = f·b/z`. Both colour renders are turned into
//! 8-bit greyscale with seeded per-pixel Gaussian noise (σ =
//! [`BlockMatching::intensity_noise_sigma`] grey levels), and the disparity of
//! every left pixel is found from the images alone:
//!
//! 1. cost = sum of absolute differences (SAD) over a `block_size²` window,
//!    for every integer disparity between `f·b/far` and `f·b/near`
//!    ([`BlockMatching::search_range`] within the camera's range),
//!    aggregated with running column sums (one window row in, one out) and
//!    a running sum along the row (one column in, one out), so a pixel's
//!    cost per disparity does not grow with the window;
//! 2. winner-take-all; no match when the window's intensity standard
//!    deviation is below [`BlockMatching::texture_threshold`] (textureless
//!    patches), when a disparity more than one step from the best costs less
//!    than `(1 + uniqueness_ratio)` times the best (ambiguous matches), or when
//!    the best lies at an end of the search range;
//! 3. left–right consistency: the right image's own winner-take-all disparity
//!    at `u − d` must agree within [`BlockMatching::lr_max_diff_px`], so
//!    pixels occluded in the right image (beside objects, and the left border
//!    strip) drop out;
//! 4. sub-pixel refinement by a parabola through the costs at d − 1, d, d + 1,
//!    then quantisation to the camera's `disparity_step_px`;
//! 5. `z = f·b/d`, kept if within `[min_range, max_range]`.
//!
//! Rows are processed in bands of [`BAND_ROWS`] in parallel; every band starts
//! its column sums afresh and all costs are integers, so the result does not
//! depend on the number of threads. The image noise is drawn from a ChaCha8
//! stream per row seeded from `(seed, frame, row)` and the image (left/right).

use std::borrow::Cow;
use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Deserialize;

use crate::camera::Camera;
use crate::error::{Result, SimError};
use crate::sensor::{row_seed, DepthImage};

/// Parameters of the block matcher (a `[cameras.block_matching]` table).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockMatching {
    /// Side of the square matching window (odd, 3–15 pixels).
    pub block_size: u32,
    /// Standard deviation of the per-pixel Gaussian intensity noise added to
    /// both 8-bit images before matching (grey levels).
    pub intensity_noise_sigma: f32,
    /// A match is rejected when a disparity more than one pixel from the best
    /// has a cost below `(1 + uniqueness_ratio)·best` (0 disables).
    pub uniqueness_ratio: f32,
    /// A match is rejected when the left window's intensity standard deviation
    /// is below this (grey levels; 0 disables).
    pub texture_threshold: f32,
    /// Largest difference (pixels) between the left and right winner-take-all
    /// disparities of a correspondence.
    pub lr_max_diff_px: u32,
    /// Nearest and farthest depth searched (m): disparities `f·b/far` to
    /// `f·b/near`; depth is reported within this range and the camera's
    /// `min_range`/`max_range` (which the ideal model uses alone).
    pub search_range: [f32; 2],
    /// What the matching cost compares ([`Prefilter`]). Default
    /// [`Prefilter::XSobel`], OpenCV `StereoBM`'s default.
    #[serde(default)]
    pub prefilter: Prefilter,
    /// The x-Sobel response is clamped to `±prefilter_cap` (1–63). Default 31,
    /// OpenCV `StereoBM`'s default `preFilterCap`.
    #[serde(default = "default_prefilter_cap")]
    pub prefilter_cap: u8,
}

fn default_prefilter_cap() -> u8 {
    31
}

/// What the block matcher's SAD compares (a `prefilter` key).
///
/// A real matcher does not compare raw intensities: the two cameras see a
/// view-dependent highlight, a vignette or a gain differently, and a smooth
/// brightness difference between the windows biases a raw SAD towards the
/// wrong disparity on a faintly textured surface. OpenCV's `StereoBM`
/// prefilters both images with a clamped horizontal Sobel (its default,
/// `PREFILTER_XSOBEL`, cap 31); Point Grey's Triclops library, the
/// Bumblebee's own, correlates edge images (a Laplacian of Gaussian) by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Prefilter {
    /// SAD of the clamped x-Sobel responses: `clamp(2(I(u+1,v) − I(u−1,v)) +
    /// I(u+1,v−1) − I(u−1,v−1) + I(u+1,v+1) − I(u−1,v+1), ±cap) + cap`, as
    /// OpenCV's `prefilterXSobel` (the first and last column and row: `cap`).
    #[default]
    XSobel,
    /// SAD of the raw noisy intensities (the matcher before the prefilter).
    None,
}

/// The images the matching cost compares: `left` and `right` themselves
/// ([`Prefilter::None`]) or their clamped x-Sobel responses.
pub fn prefiltered<'a>(image: &'a [u8], width: usize, height: usize, bm: &BlockMatching) -> Cow<'a, [u8]> {
    match bm.prefilter {
        Prefilter::None => Cow::Borrowed(image),
        Prefilter::XSobel => {
            let cap = i32::from(bm.prefilter_cap);
            let mut out = vec![cap as u8; image.len()];
            if width < 3 || height < 3 {
                return Cow::Owned(out);
            }
            out.par_chunks_mut(width).enumerate().for_each(|(v, row)| {
                if v == 0 || v + 1 >= height {
                    return;
                }
                let at = |vv: usize, u: usize| i32::from(image[vv * width + u]);
                for (u, o) in row.iter_mut().enumerate().take(width - 1).skip(1) {
                    let d = 2 * (at(v, u + 1) - at(v, u - 1)) + at(v - 1, u + 1) - at(v - 1, u - 1) + at(v + 1, u + 1)
                        - at(v + 1, u - 1);
                    *o = (d.clamp(-cap, cap) + cap) as u8;
                }
            });
            Cow::Owned(out)
        }
    }
}

impl BlockMatching {
    /// Checks the ranges; errors name `<prefix>.<field>`.
    pub fn validate(&self, path: &Path, prefix: &str) -> Result<()> {
        let f = |k: &str| format!("{prefix}.{k}");
        if !(3..=15).contains(&self.block_size) || self.block_size % 2 == 0 {
            return Err(SimError::field(
                path,
                f("block_size"),
                format!("must be odd and in 3..=15, got {}", self.block_size),
            ));
        }
        for (k, v, max) in [
            ("intensity_noise_sigma", self.intensity_noise_sigma, 50.0),
            ("uniqueness_ratio", self.uniqueness_ratio, 10.0),
            ("texture_threshold", self.texture_threshold, 128.0),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(SimError::field(path, f(k), format!("must be in [0, {max}], got {v}")));
            }
        }
        let [near, far] = self.search_range;
        if !(near.is_finite() && far.is_finite() && near > 0.0 && near < far && far <= 100.0) {
            return Err(SimError::field(
                path,
                f("search_range"),
                format!(
                    "must be [near, far] with 0 < near < far <= 100 m, got {:?}",
                    self.search_range
                ),
            ));
        }
        if !(1..=63).contains(&self.prefilter_cap) {
            return Err(SimError::field(
                path,
                f("prefilter_cap"),
                format!("must be in 1..=63, got {}", self.prefilter_cap),
            ));
        }
        if self.lr_max_diff_px > 16 {
            return Err(SimError::field(
                path,
                f("lr_max_diff_px"),
                format!("must be in 0..=16, got {}", self.lr_max_diff_px),
            ));
        }
        Ok(())
    }
}

/// Rows per parallel band of the matcher.
pub const BAND_ROWS: usize = 24;

/// What the matcher needs besides the images.
#[derive(Clone, Debug)]
pub struct MatchParams {
    /// f·b (pixels·metres): `z = fb/d`.
    pub fb: f32,
    /// Disparity quantisation step (pixels; 0 = none).
    pub step: f32,
    /// Nearest depth searched and reported (m).
    pub min_range: f32,
    /// Farthest depth searched and reported (m).
    pub max_range: f32,
    /// Matcher settings.
    pub matching: BlockMatching,
}

impl MatchParams {
    /// The integer disparity search range `[dmin, dmax]` for an image `width`
    /// wide (empty if `dmin > dmax`).
    pub fn disparity_range(&self, width: usize) -> (usize, usize) {
        let dmin = (self.fb / self.max_range).floor().max(0.0) as usize;
        let dmax = ((self.fb / self.min_range).ceil() as usize).min(width.saturating_sub(1));
        (dmin, dmax)
    }
}

/// Greyscale (Rec. 709 luma) of sRGB bytes plus seeded Gaussian noise of σ
/// grey levels, rounded and clamped to 8 bits. `stream` separates the noise
/// of the two cameras.
pub fn noisy_grey(rgb: &[u8], width: usize, sigma: f32, seed: u64, frame: u64, stream: u64) -> Vec<u8> {
    let mut out = vec![0u8; rgb.len() / 3];
    out.par_chunks_mut(width.max(1))
        .enumerate()
        .for_each_init(Vec::new, |e, (v, row)| {
            // The row's normals in stream order, as `StandardNormal` draws them.
            e.clear();
            if sigma > 0.0 {
                e.resize(row.len(), 0.0);
                let rng = ChaCha8Rng::seed_from_u64(row_seed(seed ^ stream, frame, v as u64));
                crate::normals::fill_standard_normal(rng, e);
            }
            for (u, o) in row.iter_mut().enumerate() {
                let p = &rgb[3 * (v * width + u)..3 * (v * width + u) + 3];
                let y = 0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32;
                let n = if sigma > 0.0 { sigma * e[u] } else { 0.0 };
                *o = crate::imaging::round_to_u8(y + n);
            }
        });
    out
}

/// Disparity (pixels, sub-pixel and quantised) of every left pixel by block
/// matching `left` against `right` (row-major 8-bit, `width × height`);
/// `NaN` where no match is accepted.
pub fn match_disparity(left: &[u8], right: &[u8], width: usize, height: usize, p: &MatchParams) -> Vec<f32> {
    match_disparity_with(left, right, width, height, p, true)
}

/// [`match_disparity`], with the AVX2 kernels if `simd` and the CPU has
/// them, else the plain ones.
fn match_disparity_with(
    left: &[u8],
    right: &[u8],
    width: usize,
    height: usize,
    p: &MatchParams,
    simd: bool,
) -> Vec<f32> {
    let (w, h) = (width, height);
    let mut out = vec![f32::NAN; w * h];
    let bm = &p.matching;
    let r = (bm.block_size / 2) as usize;
    let (dmin, dmax) = p.disparity_range(w);
    if w < 2 * r + 1 || h < 2 * r + 1 || dmin > dmax || dmin + 2 * r >= w {
        return out;
    }
    let nd = dmax - dmin + 1;
    // Window standard deviation from integral images of I and I².
    let iw = w + 1;
    let mut s1 = vec![0u64; iw * (h + 1)];
    let mut s2 = vec![0u64; iw * (h + 1)];
    for v in 0..h {
        let (mut a, mut b) = (0u64, 0u64);
        for u in 0..w {
            let x = left[v * w + u] as u64;
            a += x;
            b += x * x;
            s1[(v + 1) * iw + u + 1] = s1[v * iw + u + 1] + a;
            s2[(v + 1) * iw + u + 1] = s2[v * iw + u + 1] + b;
        }
    }
    // The cost compares the prefiltered images; the texture check above
    // looks at the left intensities themselves.
    let (lp, rp) = rayon::join(|| prefiltered(left, w, h, bm), || prefiltered(right, w, h, bm));
    let ctx = Ctx {
        left: &lp,
        right: &rp,
        w,
        r,
        dmin,
        nd,
        bm,
        step: p.step,
        s1: &s1,
        s2: &s2,
        iw,
        n_win: ((2 * r + 1) * (2 * r + 1)) as f64,
        tex2: (bm.texture_threshold as f64).powi(2),
    };
    let rows: Vec<usize> = (r..h - r).collect();
    let bands: Vec<&[usize]> = rows.chunks(BAND_ROWS).collect();
    let results: Vec<Vec<f32>> = bands
        .par_iter()
        .map(|band| {
            if simd {
                match_band(&ctx, band)
            } else {
                match_band_impl::<false>(&ctx, band)
            }
        })
        .collect();
    for (band, res) in bands.iter().zip(results) {
        let v0 = band[0];
        out[v0 * w..(v0 + band.len()) * w].copy_from_slice(&res);
    }
    out
}

/// Inputs of one band of the matcher.
struct Ctx<'a> {
    left: &'a [u8],
    right: &'a [u8],
    w: usize,
    r: usize,
    dmin: usize,
    nd: usize,
    bm: &'a BlockMatching,
    step: f32,
    s1: &'a [u64],
    s2: &'a [u64],
    iw: usize,
    n_win: f64,
    tex2: f64,
}

impl Ctx<'_> {
    /// Whether the left window at (u, v) has at least the texture threshold's
    /// intensity standard deviation (from the integral images).
    fn textured(&self, u: usize, v: usize) -> bool {
        let (r, iw) = (self.r, self.iw);
        let (u0, v0, u1, v1) = (u - r, v - r, u + r + 1, v + r + 1);
        let sum = |s: &[u64]| (s[v1 * iw + u1] + s[v0 * iw + u0] - s[v0 * iw + u1] - s[v1 * iw + u0]) as f64;
        let (m, q) = (sum(self.s1) / self.n_win, sum(self.s2) / self.n_win);
        q - m * m >= self.tex2
    }
}

/// One band of rows, with AVX2 kernels where the CPU has them (integer
/// operations on the same values, so the result is the same).
fn match_band(c: &Ctx<'_>, band: &[usize]) -> Vec<f32> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { match_band_avx2(c, band) };
        }
    }
    match_band_impl::<false>(c, band)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn match_band_avx2(c: &Ctx<'_>, band: &[usize]) -> Vec<f32> {
    match_band_impl::<true>(c, band)
}

/// Lanes of the matcher's kernels (16 × u16: one AVX2 register).
const LANES: usize = 16;

/// The matcher over one band of rows.
///
/// Column sums are kept per column for all disparities side by side
/// (`colsum[x·ndp + di]`, `ndp` = the disparity count rounded up to
/// [`LANES`]): the SAD of column x over the window's rows between left x and
/// right x − d. The sweep along a row updates column x's sums for the new
/// window row and keeps the running horizontal window sum of every
/// disparity (add column x, subtract column x − 2r − 1), so the cost of each
/// pixel and disparity costs two additions, whatever the window size. Entries
/// with x < d (the right pixel outside the image) are computed from zero
/// padding and never read as costs: they are added to and subtracted from
/// the running sums alike, and all sums are exact in wrapping u16 arithmetic
/// (a cost is at most 15²·255 < 2¹⁶). The right image's winner-take-all is
/// kept per right column along the sweep; the checks and the sub-pixel fit
/// follow once the row is done.
#[inline(always)]
fn match_band_impl<const SIMD: bool>(c: &Ctx<'_>, band: &[usize]) -> Vec<f32> {
    let Ctx {
        left,
        right,
        w,
        r,
        dmin,
        nd,
        bm,
        step,
        ..
    } = *c;
    let ndp = nd.div_ceil(LANES) * LANES;
    let mut res = vec![f32::NAN; band.len() * w];
    let mut colsum = vec![0u16; w * ndp];
    // The running window costs of the sweep, one per disparity.
    let mut cost = vec![0u16; ndp];
    // The right image's winner-take-all, indexed by `w − 1 − k` for right
    // column k, so that one left column's disparities are contiguous.
    let mut rbest = vec![u16::MAX; w + ndp];
    let mut rbestd = vec![0u16; w + ndp];
    // Per left column of the row: best cost, its disparity index, the best
    // cost more than one step away, and the costs beside the best.
    let mut best = vec![u16::MAX; w];
    let mut bestd = vec![0u16; w];
    let mut second = vec![u16::MAX; w];
    let mut beside = vec![(u16::MAX, u16::MAX); w];
    // Right rows reversed and zero-padded: right(x − dmin − di) =
    // rev[w − 1 − x + dmin + di].
    let mut rev_add = vec![0u8; w + ndp];
    let mut rev_sub = vec![0u8; w + ndp];
    let reverse = |dst: &mut [u8], row: usize| {
        for (o, &x) in dst.iter_mut().zip(right[row * w..(row + 1) * w].iter().rev()) {
            *o = x;
        }
    };
    let unique = bm.uniqueness_ratio > 0.0;
    let v0 = band[0];
    // Column sums of the band's first window but its last row (which the
    // first row's sweep adds).
    for vv in v0 - r..v0 + r {
        reverse(&mut rev_add, vv);
        let la = &left[vv * w..(vv + 1) * w];
        for x in dmin..w {
            let s0 = w - 1 - x + dmin;
            let cs = &mut colsum[x * ndp..(x + 1) * ndp];
            for (cs, &q) in cs.iter_mut().zip(&rev_add[s0..s0 + ndp]) {
                *cs = cs.wrapping_add(u16::from(la[x].abs_diff(q)));
            }
        }
    }
    for (bi, &v) in band.iter().enumerate() {
        let (add, sub) = (v + r, (bi > 0).then(|| v - r - 1));
        reverse(&mut rev_add, add);
        if let Some(s) = sub {
            reverse(&mut rev_sub, s);
        }
        let la = &left[add * w..(add + 1) * w];
        let ls = sub.map(|s| &left[s * w..(s + 1) * w]);
        rbest.fill(u16::MAX);
        cost.fill(0);
        for x in dmin..w {
            let s0 = w - 1 - x + dmin;
            let (head, tail) = colsum.split_at_mut(x * ndp);
            let cs = &mut tail[..ndp];
            // Column x − 2r − 1 leaves the window (if it ever entered it).
            let out = (x > 2 * r + dmin).then(|| {
                let xo = x - 2 * r - 1;
                &head[xo * ndp..(xo + 1) * ndp]
            });
            let ra = &rev_add[s0..s0 + ndp];
            let sub_row = ls.map(|ls| (ls[x], &rev_sub[s0..s0 + ndp]));
            if SIMD {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: SIMD is only set by `match_band_avx2`, called after
                // the AVX2 check; all slices are `ndp` long.
                unsafe {
                    avx2::update(cs, &mut cost, la[x], ra, sub_row, out)
                };
            } else {
                scalar::update(cs, &mut cost, la[x], ra, sub_row, out);
            }
            // The window of column u = x − r is complete; no disparity's
            // window fits inside both images left of dmin + r.
            if x < dmin + 2 * r {
                continue;
            }
            let u = x - r;
            // Disparities whose window lies inside both images: u − r ≥ d.
            let nv = (u - r + 1 - dmin).min(nd);
            // Right image: its pixel k = u − d, stored at w − 1 − k.
            let j = w - 1 - u + dmin;
            let (rb, rbd) = (&mut rbest[j..j + ndp], &mut rbestd[j..j + ndp]);
            let (b, bd, sec) = if SIMD {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: as above.
                unsafe {
                    let (b, bd) = avx2::argmin_and_right_best(&cost, nv, rb, rbd);
                    (b, bd, if unique { avx2::second(&cost, nv, bd) } else { u16::MAX })
                }
                #[cfg(not(target_arch = "x86_64"))]
                unreachable!()
            } else {
                let (b, bd) = scalar::argmin_and_right_best(&cost, nv, rb, rbd);
                (
                    b,
                    bd,
                    if unique {
                        scalar::second(&cost, nv, bd)
                    } else {
                        u16::MAX
                    },
                )
            };
            best[u] = b;
            bestd[u] = bd as u16;
            second[u] = sec;
            beside[u] = (
                if bd >= 1 { cost[bd - 1] } else { u16::MAX },
                if bd + 1 < nv { cost[bd + 1] } else { u16::MAX },
            );
        }
        let row = &mut res[bi * w..(bi + 1) * w];
        for u in dmin + r..w - r {
            let b = best[u];
            let bd = bestd[u] as usize;
            if bd == 0 || bd + 1 >= nd {
                continue;
            }
            if unique && second[u] != u16::MAX && (second[u] as f32) < b as f32 * (1.0 + bm.uniqueness_ratio) {
                continue;
            }
            let d = dmin + bd;
            let j = w - 1 - (u - d);
            if rbest[j] == u16::MAX || (rbestd[j] as i64 - bd as i64).unsigned_abs() > bm.lr_max_diff_px as u64 {
                continue;
            }
            if bm.texture_threshold > 0.0 && !c.textured(u, v) {
                continue;
            }
            let (c0, c2) = beside[u];
            if c0 == u16::MAX || c2 == u16::MAX {
                continue;
            }
            let (c0, c1, c2) = (c0 as f32, b as f32, c2 as f32);
            let den = c0 - 2.0 * c1 + c2;
            let delta = if den > 0.0 {
                ((c0 - c2) / (2.0 * den)).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            let mut df = d as f32 + delta;
            if step > 0.0 {
                df = (df / step).round() * step;
            }
            row[u] = df;
        }
    }
    res
}

/// The matcher's kernels in plain Rust (the reference for [`avx2`]).
mod scalar {
    /// Column x's sums take the new window row (`l` against the reversed
    /// right row `ra`) and lose the old one (`sub`); the running costs add
    /// the new column sums and subtract those of the column leaving the
    /// window (`out`).
    pub(super) fn update(
        cs: &mut [u16],
        cost: &mut [u16],
        l: u8,
        ra: &[u8],
        sub: Option<(u8, &[u8])>,
        out: Option<&[u16]>,
    ) {
        for i in 0..cs.len() {
            let mut s = cs[i].wrapping_add(u16::from(l.abs_diff(ra[i])));
            if let Some((l2, rs)) = sub {
                s = s.wrapping_sub(u16::from(l2.abs_diff(rs[i])));
            }
            cs[i] = s;
            cost[i] = cost[i].wrapping_add(s);
            if let Some(o) = out {
                cost[i] = cost[i].wrapping_sub(o[i]);
            }
        }
    }

    /// The least of `cost[..nv]` and its first index; `rbest[i]`/`rbestd[i]`
    /// take `cost[i]` and `i` where it is strictly less (the first of equal
    /// costs wins, as in a scan by ascending disparity).
    pub(super) fn argmin_and_right_best(
        cost: &[u16],
        nv: usize,
        rbest: &mut [u16],
        rbestd: &mut [u16],
    ) -> (u16, usize) {
        let (mut b, mut bi) = (u16::MAX, 0);
        for i in 0..nv {
            let x = cost[i];
            if x < b {
                b = x;
                bi = i;
            }
            if x < rbest[i] {
                rbest[i] = x;
                rbestd[i] = i as u16;
            }
        }
        (b, bi)
    }

    /// The least of `cost[..nv]` more than one index from `bd`.
    pub(super) fn second(cost: &[u16], nv: usize, bd: usize) -> u16 {
        let mut m = u16::MAX;
        for (i, &x) in cost[..nv].iter().enumerate() {
            if i.abs_diff(bd) > 1 {
                m = m.min(x);
            }
        }
        m
    }
}

/// AVX2 versions of [`scalar`]'s kernels, the same integer operations 16
/// lanes at a time.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// [`super::scalar::update`]; all slices are a multiple of 16 long.
    #[target_feature(enable = "avx2")]
    pub(super) fn update(
        cs: &mut [u16],
        cost: &mut [u16],
        l: u8,
        ra: &[u8],
        sub: Option<(u8, &[u8])>,
        out: Option<&[u16]>,
    ) {
        let n = cs.len();
        assert!(n % 16 == 0 && cost.len() >= n && ra.len() >= n);
        assert!(sub.is_none_or(|s| s.1.len() >= n) && out.is_none_or(|o| o.len() >= n));
        let absdiff =
            |a: __m128i, b: __m128i| _mm256_cvtepu8_epi16(_mm_or_si128(_mm_subs_epu8(a, b), _mm_subs_epu8(b, a)));
        let lv = _mm_set1_epi8(l as i8);
        let l2v = _mm_set1_epi8(sub.map_or(0, |s| s.0) as i8);
        for i in (0..n).step_by(16) {
            // SAFETY: i + 16 ≤ n and every slice is at least n long (asserted).
            unsafe {
                let q = _mm_loadu_si128(ra.as_ptr().add(i).cast());
                let mut s = _mm256_loadu_si256(cs.as_ptr().add(i).cast());
                s = _mm256_add_epi16(s, absdiff(lv, q));
                if let Some((_, rs)) = sub {
                    let q2 = _mm_loadu_si128(rs.as_ptr().add(i).cast());
                    s = _mm256_sub_epi16(s, absdiff(l2v, q2));
                }
                _mm256_storeu_si256(cs.as_mut_ptr().add(i).cast(), s);
                let mut c = _mm256_add_epi16(_mm256_loadu_si256(cost.as_ptr().add(i).cast()), s);
                if let Some(o) = out {
                    c = _mm256_sub_epi16(c, _mm256_loadu_si256(o.as_ptr().add(i).cast()));
                }
                _mm256_storeu_si256(cost.as_mut_ptr().add(i).cast(), c);
            }
        }
    }

    /// Lanes `nv..` of the 16 from `i` set to u16::MAX.
    #[target_feature(enable = "avx2")]
    fn masked(x: __m256i, idx: __m256i, nv: __m256i) -> __m256i {
        // idx and nv are below 2¹⁵, so the signed comparison is exact.
        _mm256_or_si256(x, _mm256_cmpgt_epi16(_mm256_add_epi16(idx, _mm256_set1_epi16(1)), nv))
    }

    /// The least of 16 u16 lanes.
    #[target_feature(enable = "avx2")]
    fn hmin(x: __m256i) -> u16 {
        let m = _mm_min_epu16(_mm256_castsi256_si128(x), _mm256_extracti128_si256::<1>(x));
        _mm_extract_epi16::<0>(_mm_minpos_epu16(m)) as u16
    }

    /// [`super::scalar::argmin_and_right_best`]; `cost`, `rbest` and
    /// `rbestd` are at least `nv` rounded up to 16 long.
    #[target_feature(enable = "avx2")]
    pub(super) fn argmin_and_right_best(
        cost: &[u16],
        nv: usize,
        rbest: &mut [u16],
        rbestd: &mut [u16],
    ) -> (u16, usize) {
        let n = nv.div_ceil(16) * 16;
        assert!(cost.len() >= n && rbest.len() >= n && rbestd.len() >= n && n < 1 << 15);
        let nvv = _mm256_set1_epi16(nv as i16);
        let mut idx = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let sixteen = _mm256_set1_epi16(16);
        let mut mv = _mm256_set1_epi16(-1);
        let mut mi = _mm256_setzero_si256();
        for i in (0..n).step_by(16) {
            // SAFETY: i + 16 ≤ n ≤ every slice's length (asserted).
            unsafe {
                let x = masked(_mm256_loadu_si256(cost.as_ptr().add(i).cast()), idx, nvv);
                // x ≥ m ⇔ max(x, m) = x: keep the earlier lane value.
                let ge = _mm256_cmpeq_epi16(_mm256_max_epu16(x, mv), x);
                mi = _mm256_blendv_epi8(idx, mi, ge);
                mv = _mm256_min_epu16(x, mv);
                let rb = _mm256_loadu_si256(rbest.as_ptr().add(i).cast());
                let rbd = _mm256_loadu_si256(rbestd.as_ptr().add(i).cast());
                let rge = _mm256_cmpeq_epi16(_mm256_max_epu16(x, rb), x);
                _mm256_storeu_si256(rbest.as_mut_ptr().add(i).cast(), _mm256_min_epu16(x, rb));
                _mm256_storeu_si256(rbestd.as_mut_ptr().add(i).cast(), _mm256_blendv_epi8(idx, rbd, rge));
            }
            idx = _mm256_add_epi16(idx, sixteen);
        }
        // The least value; among the lanes holding it, the least index (each
        // lane holds the first index of its least value).
        let b = hmin(mv);
        let other = _mm256_xor_si256(
            _mm256_cmpeq_epi16(mv, _mm256_set1_epi16(b as i16)),
            _mm256_set1_epi16(-1),
        );
        let bi = hmin(_mm256_or_si256(mi, other));
        (b, bi as usize)
    }

    /// [`super::scalar::second`]; `cost` is at least `nv` rounded up to 16 long.
    #[target_feature(enable = "avx2")]
    pub(super) fn second(cost: &[u16], nv: usize, bd: usize) -> u16 {
        let n = nv.div_ceil(16) * 16;
        assert!(cost.len() >= n && n < 1 << 15);
        let nvv = _mm256_set1_epi16(nv as i16);
        // Excluded: bd − 1 ≤ i ≤ bd + 1, i.e. lo < i < hi.
        let lo = _mm256_set1_epi16(bd as i16 - 2);
        let hi = _mm256_set1_epi16(bd as i16 + 2);
        let mut idx = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
        let sixteen = _mm256_set1_epi16(16);
        let mut m = _mm256_set1_epi16(-1);
        for i in (0..n).step_by(16) {
            // SAFETY: i + 16 ≤ n ≤ cost.len() (asserted).
            let x = masked(unsafe { _mm256_loadu_si256(cost.as_ptr().add(i).cast()) }, idx, nvv);
            let near = _mm256_and_si256(_mm256_cmpgt_epi16(idx, lo), _mm256_cmpgt_epi16(hi, idx));
            m = _mm256_min_epu16(m, _mm256_or_si256(x, near));
            idx = _mm256_add_epi16(idx, sixteen);
        }
        hmin(m)
    }
}

/// The realistic Bumblebee model: noisy greyscale images of the left
/// (`left_rgb`, this camera) and right (`right_rgb`, its
/// [`Camera::stereo_partner`]) renders, block matching, depth `z = f·b/d`
/// registered to the left camera. Returns the noisy left intensity image (what
/// the camera reports with the depth) and the depth; `None` if the camera is
/// not a stereo camera.
pub fn stereo_depth(
    camera: &Camera,
    left_rgb: &[u8],
    right_rgb: &[u8],
    seed: u64,
    frame: u64,
) -> Option<(Vec<u8>, DepthImage)> {
    let crate::scene::SensorModel::Stereo {
        baseline,
        disparity_step_px,
        min_range,
        max_range,
        block_matching,
        ..
    } = &camera.sensor
    else {
        return None;
    };
    let k = &camera.intrinsics;
    let (w, h) = (k.width as usize, k.height as usize);
    let sigma = block_matching.intensity_noise_sigma;
    let (l, r) = rayon::join(
        || noisy_grey(left_rgb, w, sigma, seed, frame, LEFT_STREAM),
        || noisy_grey(right_rgb, w, sigma, seed, frame, RIGHT_STREAM),
    );
    let p = MatchParams {
        fb: k.fx * baseline,
        step: *disparity_step_px,
        min_range: min_range.max(block_matching.search_range[0]),
        max_range: max_range.min(block_matching.search_range[1]),
        matching: block_matching.clone(),
    };
    let disp = match_disparity(&l, &r, w, h, &p);
    let data = disp
        .iter()
        .map(|&d| {
            let z = p.fb / d;
            if d > 0.0 && (p.min_range..=p.max_range).contains(&z) {
                z
            } else {
                f32::NAN
            }
        })
        .collect();
    Some((
        l,
        DepthImage {
            width: w as u32,
            height: h as u32,
            data,
        },
    ))
}

/// Noise-stream tags of the two images.
const LEFT_STREAM: u64 = 0x5354_4552_454f_4c00;
const RIGHT_STREAM: u64 = 0x5354_4552_454f_5200;

/// The matcher as first written (disparity-major cost planes, shifted row
/// sums), kept to check that the faster one gives the same bits.
#[cfg(test)]
mod reference {
    #![allow(clippy::needless_range_loop, clippy::too_many_arguments)]
    use rayon::prelude::*;

    use super::{BlockMatching, MatchParams, BAND_ROWS};

    /// Disparity (pixels, sub-pixel and quantised) of every left pixel by block
    /// matching `left` against `right` (row-major 8-bit, `width × height`);
    /// `NaN` where no match is accepted.
    pub(super) fn match_disparity(left: &[u8], right: &[u8], width: usize, height: usize, p: &MatchParams) -> Vec<f32> {
        let (w, h) = (width, height);
        let mut out = vec![f32::NAN; w * h];
        let bm = &p.matching;
        let r = (bm.block_size / 2) as usize;
        let (dmin, dmax) = p.disparity_range(w);
        if w < 2 * r + 1 || h < 2 * r + 1 || dmin > dmax || dmin + 2 * r >= w {
            return out;
        }
        let nd = dmax - dmin + 1;
        // Window standard deviation from integral images of I and I².
        let iw = w + 1;
        let mut s1 = vec![0u64; iw * (h + 1)];
        let mut s2 = vec![0u64; iw * (h + 1)];
        for v in 0..h {
            let (mut a, mut b) = (0u64, 0u64);
            for u in 0..w {
                let x = left[v * w + u] as u64;
                a += x;
                b += x * x;
                s1[(v + 1) * iw + u + 1] = s1[v * iw + u + 1] + a;
                s2[(v + 1) * iw + u + 1] = s2[v * iw + u + 1] + b;
            }
        }
        let (lp, rp) = (super::prefiltered(left, w, h, bm), super::prefiltered(right, w, h, bm));
        let ctx = Ctx {
            left: &lp,
            right: &rp,
            w,
            r,
            dmin,
            nd,
            bm,
            step: p.step,
            s1: &s1,
            s2: &s2,
            iw,
            n_win: ((2 * r + 1) * (2 * r + 1)) as f64,
            tex2: (bm.texture_threshold as f64).powi(2),
        };
        let rows: Vec<usize> = (r..h - r).collect();
        let bands: Vec<&[usize]> = rows.chunks(BAND_ROWS).collect();
        let results: Vec<Vec<f32>> = bands.par_iter().map(|band| match_band(&ctx, band)).collect();
        for (band, res) in bands.iter().zip(results) {
            let v0 = band[0];
            out[v0 * w..(v0 + band.len()) * w].copy_from_slice(&res);
        }
        out
    }

    /// Inputs of one band of the matcher.
    struct Ctx<'a> {
        left: &'a [u8],
        right: &'a [u8],
        w: usize,
        r: usize,
        dmin: usize,
        nd: usize,
        bm: &'a BlockMatching,
        step: f32,
        s1: &'a [u64],
        s2: &'a [u64],
        iw: usize,
        n_win: f64,
        tex2: f64,
    }

    impl Ctx<'_> {
        /// Whether the left window at (u, v) has at least the texture threshold's
        /// intensity standard deviation (from the integral images).
        fn textured(&self, u: usize, v: usize) -> bool {
            let (r, iw) = (self.r, self.iw);
            let (u0, v0, u1, v1) = (u - r, v - r, u + r + 1, v + r + 1);
            let sum = |s: &[u64]| (s[v1 * iw + u1] + s[v0 * iw + u0] - s[v0 * iw + u1] - s[v1 * iw + u0]) as f64;
            let (m, q) = (sum(self.s1) / self.n_win, sum(self.s2) / self.n_win);
            q - m * m >= self.tex2
        }
    }

    /// One band of rows, with AVX2 code generation where the CPU has it (the
    /// integer and floating-point operations are the same, so is the result).
    fn match_band(c: &Ctx<'_>, band: &[usize]) -> Vec<f32> {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above).
                return unsafe { match_band_avx2(c, band) };
            }
        }
        match_band_impl(c, band)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn match_band_avx2(c: &Ctx<'_>, band: &[usize]) -> Vec<f32> {
        match_band_impl(c, band)
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // columns index several per-column arrays at once
    fn match_band_impl(c: &Ctx<'_>, band: &[usize]) -> Vec<f32> {
        let Ctx {
            left,
            right,
            w,
            r,
            dmin,
            nd,
            bm,
            step,
            ..
        } = *c;
        let mut res = vec![f32::NAN; band.len() * w];
        let mut colsum = vec![0u16; nd * w];
        let mut cost = vec![u16::MAX; nd * w];
        let mut best = vec![u16::MAX; w];
        let mut bestd = vec![0u16; w];
        let mut rbest = vec![u16::MAX; w];
        let mut rbestd = vec![0u16; w];
        let mut second = vec![u16::MAX; w];
        // Column sums for the band's first row.
        let v0 = band[0];
        for vv in v0 - r..=v0 + r {
            add_row(&mut colsum, left, right, w, vv, dmin, nd, None);
        }
        for (bi, &v) in band.iter().enumerate() {
            if bi > 0 {
                add_row(&mut colsum, left, right, w, v + r, dmin, nd, Some(v - r - 1));
            }
            best.fill(u16::MAX);
            rbest.fill(u16::MAX);
            second.fill(u16::MAX);
            for di in 0..nd {
                let d = dmin + di;
                let lo = d + r;
                let hi = w - r;
                let cs = &colsum[di * w..(di + 1) * w];
                let c = &mut cost[di * w..(di + 1) * w];
                if lo >= hi {
                    c.fill(u16::MAX);
                    continue;
                }
                c[..lo].fill(u16::MAX);
                c[hi..].fill(u16::MAX);
                let out = &mut c[lo..hi];
                out.copy_from_slice(&cs[lo - r..hi - r]);
                for k in 1..=2 * r {
                    for (o, x) in out.iter_mut().zip(&cs[lo - r + k..hi - r + k]) {
                        *o += *x;
                    }
                }
                let dd = di as u16;
                for ((b, bd), &x) in best[lo..hi].iter_mut().zip(&mut bestd[lo..hi]).zip(out.iter()) {
                    let better = x < *b;
                    *b = if better { x } else { *b };
                    *bd = if better { dd } else { *bd };
                }
                // Right image: its pixel k = u − d.
                for ((b, bd), &x) in rbest[lo - d..hi - d]
                    .iter_mut()
                    .zip(&mut rbestd[lo - d..hi - d])
                    .zip(out.iter())
                {
                    let better = x < *b;
                    *b = if better { x } else { *b };
                    *bd = if better { dd } else { *bd };
                }
            }
            if bm.uniqueness_ratio > 0.0 {
                for di in 0..nd {
                    let c = &cost[di * w..(di + 1) * w];
                    let dd = di as u16;
                    for ((s, &bd), &x) in second.iter_mut().zip(&bestd).zip(c) {
                        let far = bd.abs_diff(dd) > 1;
                        *s = if far && x < *s { x } else { *s };
                    }
                }
            }
            let row = &mut res[bi * w..(bi + 1) * w];
            for u in dmin + r..w - r {
                let b = best[u];
                if b == u16::MAX {
                    continue;
                }
                let bd = bestd[u] as usize;
                if bd == 0 || bd + 1 >= nd {
                    continue;
                }
                if bm.uniqueness_ratio > 0.0
                    && second[u] != u16::MAX
                    && (second[u] as f32) < b as f32 * (1.0 + bm.uniqueness_ratio)
                {
                    continue;
                }
                let d = dmin + bd;
                let k = u - d;
                if rbest[k] == u16::MAX || (rbestd[k] as i64 - bd as i64).unsigned_abs() > bm.lr_max_diff_px as u64 {
                    continue;
                }
                if bm.texture_threshold > 0.0 && !c.textured(u, v) {
                    continue;
                }
                let (c0, c2) = (cost[(bd - 1) * w + u], cost[(bd + 1) * w + u]);
                if c0 == u16::MAX || c2 == u16::MAX {
                    continue;
                }
                let (c0, c1, c2) = (c0 as f32, b as f32, c2 as f32);
                let den = c0 - 2.0 * c1 + c2;
                let delta = if den > 0.0 {
                    ((c0 - c2) / (2.0 * den)).clamp(-0.5, 0.5)
                } else {
                    0.0
                };
                let mut df = d as f32 + delta;
                if step > 0.0 {
                    df = (df / step).round() * step;
                }
                row[u] = df;
            }
        }
        res
    }

    /// Adds the absolute differences of row `add` to every disparity's column
    /// sums and, if given, subtracts those of row `sub`. Column `u` of disparity
    /// `dmin + di` compares left `u` with right `u − d` (columns `u < d` stay 0).
    #[allow(clippy::too_many_arguments)]
    fn add_row(
        colsum: &mut [u16],
        left: &[u8],
        right: &[u8],
        w: usize,
        add: usize,
        dmin: usize,
        nd: usize,
        sub: Option<usize>,
    ) {
        let la = &left[add * w..(add + 1) * w];
        let ra = &right[add * w..(add + 1) * w];
        for di in 0..nd {
            let d = dmin + di;
            if d >= w {
                break;
            }
            let cs = &mut colsum[di * w + d..(di + 1) * w];
            match sub {
                None => {
                    for ((c, &l), &r) in cs.iter_mut().zip(&la[d..]).zip(&ra[..w - d]) {
                        *c += l.abs_diff(r) as u16;
                    }
                }
                Some(s) => {
                    let ls = &left[s * w + d..(s + 1) * w];
                    let rs = &right[s * w..(s + 1) * w - d];
                    for ((((c, &l), &r), &l2), &r2) in cs.iter_mut().zip(&la[d..]).zip(&ra[..w - d]).zip(ls).zip(rs) {
                        *c = (*c + l.abs_diff(r) as u16) - l2.abs_diff(r2) as u16;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(fb: f32, min_range: f32, max_range: f32) -> MatchParams {
        MatchParams {
            fb,
            step: 0.125,
            min_range,
            max_range,
            matching: BlockMatching {
                block_size: 7,
                intensity_noise_sigma: 2.0,
                uniqueness_ratio: 0.1,
                texture_threshold: 4.0,
                lr_max_diff_px: 1,
                search_range: [min_range, max_range],
                prefilter: Prefilter::XSobel,
                prefilter_cap: 31,
            },
        }
    }

    #[test]
    fn x_sobel_prefilter_is_opencvs_clamped_response() {
        // A ramp of 3 grey levels per column: x-Sobel 2·6 + 6 + 6 = 24 inside,
        // `cap` (zero response) on the border rows and columns; a step of
        // 100 saturates at ±cap.
        let (w, h) = (6usize, 4usize);
        let ramp: Vec<u8> = (0..w * h).map(|i| (3 * (i % w)) as u8).collect();
        let bm = params(100.0, 1.0, 10.0).matching;
        let p = prefiltered(&ramp, w, h, &bm);
        for v in 0..h {
            for u in 0..w {
                let inside = (1..w - 1).contains(&u) && (1..h - 1).contains(&v);
                assert_eq!(p[v * w + u], if inside { 31 + 24 } else { 31 }, "({u},{v})");
            }
        }
        let step: Vec<u8> = (0..w * h).map(|i| if i % w >= 3 { 100 } else { 0 }).collect();
        let p = prefiltered(&step, w, h, &bm);
        assert_eq!(&p[w..2 * w], &[31, 31, 62, 62, 31, 31]);
        let falling: Vec<u8> = step.iter().map(|&x| 100 - x).collect();
        assert_eq!(&prefiltered(&falling, w, h, &bm)[w..2 * w], &[31, 31, 0, 0, 31, 31]);
        // `none` is the image itself, not a copy.
        let raw = BlockMatching {
            prefilter: Prefilter::None,
            ..bm
        };
        assert!(matches!(prefiltered(&ramp, w, h, &raw), Cow::Borrowed(_)));
    }

    /// A band-limited random texture: value noise with 3-pixel cells.
    fn texture(x: f32, y: f32) -> f32 {
        let h = |i: i32, j: i32| {
            let mut k = (i as u32).wrapping_mul(0x8da6_b343) ^ (j as u32).wrapping_mul(0xd816_3841);
            k ^= k >> 13;
            k = k.wrapping_mul(0x85eb_ca6b);
            k ^= k >> 16;
            (k & 0xff) as f32
        };
        let (xf, yf) = (x / 3.0, y / 3.0);
        let (i, j) = (xf.floor() as i32, yf.floor() as i32);
        let (tx, ty) = (xf - xf.floor(), yf - yf.floor());
        let a = h(i, j) + (h(i + 1, j) - h(i, j)) * tx;
        let b = h(i, j + 1) + (h(i + 1, j + 1) - h(i, j + 1)) * tx;
        a + (b - a) * ty
    }

    /// Grey images of a scene given the true disparity of each left pixel and
    /// the texture coordinate of the surface there: right(u − d) = left(u).
    fn pair(w: usize, h: usize, scene: impl Fn(f32, usize) -> (f32, f32)) -> (Vec<u8>, Vec<u8>) {
        let mut l = vec![0u8; w * h];
        let mut r = vec![0u8; w * h];
        for v in 0..h {
            for u in 0..w {
                l[v * w + u] = scene(u as f32, v).1.round() as u8;
            }
            // Right pixel x sees the surface that the left sees at u with u − d(u) = x;
            // search the left row (surfaces here are fronto-parallel patches).
            for x in 0..w {
                let mut val = None;
                let mut best_d = f32::MIN;
                for u in 0..w {
                    let (d, _) = scene(u as f32, v);
                    // Sub-pixel: the left column whose surface lands on x.
                    let uf = x as f32 + d;
                    if (uf - u as f32).abs() < 0.5 && d > best_d {
                        best_d = d;
                        val = Some(scene(uf, v).1);
                    }
                }
                r[v * w + x] = val.unwrap_or(60.0).round() as u8;
            }
        }
        (l, r)
    }

    fn noisy(img: &[u8], w: usize, seed: u64) -> Vec<u8> {
        let rgb: Vec<u8> = img.iter().flat_map(|&g| [g, g, g]).collect();
        noisy_grey(&rgb, w, 2.0, seed, 0, 0)
    }

    #[test]
    fn textured_fronto_parallel_plane_depth_is_recovered() {
        let (w, h) = (320, 60);
        let fb = 82.3f32; // Bumblebee at 640 px: f = 686 px, b = 0.12 m
        let z = 0.62f32;
        let d = fb / z;
        let (l, r) = pair(w, h, |u, v| (d, texture(u, v as f32) * 0.7 + 40.0));
        let p = params(fb, 0.4, 1.0);
        let disp = match_disparity(&noisy(&l, w, 1), &noisy(&r, w, 2), w, h, &p);
        let (dmin, _) = p.disparity_range(w);
        let mut errs = Vec::new();
        let mut valid = 0;
        let mut candidates = 0;
        for v in 4..h - 4 {
            for u in (dmin + 8).max(d as usize + 8)..w - 4 {
                candidates += 1;
                let dm = disp[v * w + u];
                if dm.is_finite() {
                    valid += 1;
                    errs.push((p.fb / dm - z).abs());
                    // Quantised to 1/8 px.
                    assert!(((dm * 8.0) - (dm * 8.0).round()).abs() < 1e-3, "{dm}");
                }
            }
        }
        assert!(valid * 10 > candidates * 9, "{valid} of {candidates} matched");
        errs.sort_by(f32::total_cmp);
        let median = errs[errs.len() / 2];
        let p95 = errs[errs.len() * 95 / 100];
        // One disparity step at d = 133 px is 0.6 mm of depth; sub-pixel error
        // of ~0.2 px is ~1 mm.
        assert!(median < 0.002 && p95 < 0.005, "median {median} m, 95% {p95} m");
    }

    #[test]
    fn textureless_region_gives_no_depth() {
        let (w, h) = (320, 60);
        let fb = 82.3f32;
        let d = fb / 0.62;
        // Texture on the left three quarters of the image, uniform grey on the rest.
        let (l, r) = pair(w, h, |u, v| {
            let c = if u < 240.0 {
                texture(u, v as f32) * 0.7 + 40.0
            } else {
                128.0
            };
            (d, c)
        });
        let disp = match_disparity(&noisy(&l, w, 3), &noisy(&r, w, 4), w, h, &params(fb, 0.4, 1.0));
        let flat = (4..h - 4)
            .flat_map(|v| (248..w - 4).map(move |u| (u, v)))
            .filter(|&(u, v)| disp[v * w + u].is_finite())
            .count();
        assert_eq!(flat, 0, "{flat} textureless pixels matched");
        let textured = (4..h - 4)
            .flat_map(|v| (d as usize + 10..230).map(move |u| (u, v)))
            .filter(|&(u, v)| disp[v * w + u].is_finite())
            .count();
        assert!(textured > 1000, "{textured}");
    }

    #[test]
    fn occluded_pixels_beside_a_near_patch_are_dropped() {
        // A near textured patch (d = 40) in front of a far textured plane (d = 20):
        // the background just left of the patch is hidden from the right camera
        // (its right image column is covered by the patch), about 20 px wide.
        let (w, h) = (200, 40);
        let (d_far, d_near) = (20.0f32, 40.0f32);
        let (p0, p1) = (120.0f32, 170.0f32);
        let scene = |u: f32, v: usize| {
            let vf = v as f32;
            if u >= p0 && u < p1 {
                (d_near, texture(u + 500.0, vf) * 0.7 + 40.0)
            } else {
                (d_far, texture(u, vf) * 0.7 + 40.0)
            }
        };
        let (l, r) = pair(w, h, scene);
        let p = MatchParams {
            min_range: 1.0,
            max_range: 10.0,
            ..params(100.0, 1.0, 10.0)
        };
        // Range: d in [10, 100]. Raw intensities keep under 5 % of the
        // occluded strip, the x-Sobel prefilter (whose responses beside the
        // patch's edge are shared by both views) under 10 %.
        for (prefilter, kept_per_20) in [(Prefilter::None, 12), (Prefilter::XSobel, 24)] {
            let mut pn = p.clone();
            pn.matching.lr_max_diff_px = 1;
            pn.matching.prefilter = prefilter;
            occlusion_case(&noisy(&l, w, 5), &noisy(&r, w, 6), w, h, &pn, d_near, kept_per_20);
        }
    }

    fn occlusion_case(l: &[u8], r: &[u8], w: usize, h: usize, pn: &MatchParams, d_near: f32, kept_per_20: usize) {
        let disp = match_disparity(l, r, w, h, pn);
        let rows = 6..h - 6;
        let count = |u0: usize, u1: usize| {
            rows.clone()
                .flat_map(|v| (u0..u1).map(move |u| (u, v)))
                .filter(|&(u, v)| disp[v * w + u].is_finite())
                .count()
        };
        let n_rows = rows.len();
        // Occluded background: left columns 100+4 .. 120-4 (seen in the right image at
        // 80..100, where the patch (right columns 80..130) covers them).
        let occluded = count(104, 116);
        assert!(
            occluded * 20 < kept_per_20 * n_rows,
            "{:?}: {occluded} occluded pixels kept",
            pn.matching.prefilter
        );
        // Visible background and patch keep their depth.
        assert!(count(50, 90) > 40 * n_rows * 9 / 10, "background");
        assert!(count(128, 162) > 34 * n_rows * 9 / 10, "patch");
        for v in rows.clone() {
            for u in 128..162 {
                let dm = disp[v * w + u];
                assert!(dm.is_nan() || (dm - d_near).abs() < 0.5, "({u},{v}) {dm}");
            }
        }
    }

    /// The matcher gives exactly the bits of the reference implementation
    /// over window sizes, checks switched on and off, search ranges reaching
    /// past the image, and scenes with depth steps and textureless patches.
    #[test]
    fn matcher_gives_the_reference_matchers_bits() {
        let bits = |d: &[f32]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        // (w, h, block, uniqueness, texture, lr, step, fb, near, far)
        let cases = [
            (120, 50, 7, 0.1, 4.0, 1, 0.125, 100.0, 1.0, 10.0),
            (97, 31, 3, 0.0, 0.0, 0, 0.0, 100.0, 2.0, 8.0),
            (131, 40, 11, 0.03, 2.5, 1, 0.125, 100.0, 1.0, 10.0),
            (150, 45, 15, 0.5, 1.0, 3, 0.25, 100.0, 1.0, 50.0),
            (64, 30, 9, 0.05, 0.0, 16, 0.0, 300.0, 4.0, 100.0),
            (40, 20, 5, 0.1, 2.0, 1, 0.125, 100.0, 1.0, 3.0),
            (30, 30, 13, 0.1, 2.0, 1, 0.125, 100.0, 1.0, 3.0),
        ];
        for (n, &(w, h, bs, uniq, tex, lr, step, fb, near, far)) in cases.iter().enumerate() {
            let scene = |u: f32, v: usize| {
                let vf = v as f32;
                let d = if (w as f32 * 0.55..w as f32 * 0.8).contains(&u) && v > h / 3 {
                    fb / near * 0.6 + vf * 0.05
                } else {
                    fb / far * 1.5 + u * 0.02
                };
                let c = if u < w as f32 * 0.2 && v < h / 2 {
                    128.0
                } else {
                    texture(u + 37.0 * n as f32, vf) * 0.7 + 40.0
                };
                (d, c)
            };
            let (l, r) = pair(w, h, scene);
            let (l, r) = (noisy(&l, w, 11 + n as u64), noisy(&r, w, 50 + n as u64));
            let p = MatchParams {
                fb,
                step,
                min_range: near,
                max_range: far,
                matching: BlockMatching {
                    block_size: bs,
                    intensity_noise_sigma: 2.0,
                    uniqueness_ratio: uniq,
                    texture_threshold: tex,
                    lr_max_diff_px: lr,
                    search_range: [near, far],
                    prefilter: if n % 2 == 0 { Prefilter::XSobel } else { Prefilter::None },
                    prefilter_cap: 31,
                },
            };
            let got = match_disparity(&l, &r, w, h, &p);
            let want = reference::match_disparity(&l, &r, w, h, &p);
            assert_eq!(bits(&got), bits(&want), "case {n}");
            let plain = match_disparity_with(&l, &r, w, h, &p, false);
            assert_eq!(bits(&plain), bits(&want), "case {n}, plain kernels");
            if n < 4 {
                assert!(got.iter().any(|d| d.is_finite()), "case {n} matches somewhere");
            }
        }
    }

    #[test]
    fn matching_does_not_depend_on_thread_count() {
        let (w, h) = (120, 80);
        let (l, r) = pair(w, h, |u, v| (20.0 + v as f32 * 0.1, texture(u, v as f32) * 0.7 + 40.0));
        let p = params(100.0, 1.0, 10.0);
        let (l, r) = (noisy(&l, w, 7), noisy(&r, w, 8));
        let a = match_disparity(&l, &r, w, h, &p);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let b = pool.install(|| match_disparity(&l, &r, w, h, &p));
        let bits = |d: &[f32]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert!(a.iter().filter(|d| d.is_finite()).count() > w * h / 3);
    }
}

#[cfg(test)]
mod scene_tests {
    use crate::capture::render_pre_push;
    use crate::physics::instance_id;
    use crate::physics::Role;
    use crate::scene::tests::scene_path;
    use crate::scene::{Scene, Sensors};
    use crate::trial::TrialRequest;

    /// Katana pre-push capture, realistic: block matching recovers the table
    /// and the object's depth where it matches, and fails elsewhere.
    #[test]
    fn realistic_bumblebee_matches_the_rendered_scene() {
        let mut s = Scene::load(scene_path("katana")).unwrap();
        s.sensors = Sensors::Realistic;
        let req = TrialRequest {
            object: "tennis_ball_tube".into(),
            pose: None,
            push: None,
            seed: 7,
        };
        let mut ideal_scene = s.clone();
        ideal_scene.sensors = Sensors::Ideal;
        let pre = render_pre_push(&s, &req).unwrap();
        let ideal = render_pre_push(&ideal_scene, &req).unwrap();
        let (d, di) = (
            pre.frames[0].depth.as_ref().unwrap(),
            ideal.frames[0].depth.as_ref().unwrap(),
        );
        let mask = &pre.truth.masks[0].data;
        let stats = |id: u8| {
            let (mut n, mut valid, mut errs) = (0usize, 0usize, Vec::new());
            for ((&m, &z), &zi) in mask.iter().zip(&d.data).zip(&di.data) {
                if m == id && zi.is_finite() {
                    n += 1;
                    if z.is_finite() {
                        valid += 1;
                        errs.push((z - zi).abs());
                    }
                }
            }
            errs.sort_by(f32::total_cmp);
            (n, valid, errs.get(errs.len() / 2).copied().unwrap_or(f32::NAN))
        };
        let (nt, vt, mt) = stats(instance_id(Role::Table));
        let (no, vo, mo) = stats(instance_id(Role::Object(0)));
        eprintln!("table {vt}/{nt} median err {mt}; object {vo}/{no} median err {mo}");
        // The laminate's grain is faint at 0.9 mm per pixel: 72% of the table
        // matched (median error 1–2 mm) on the flat-shaded renders the matcher
        // was written on; with the realistic colour models beside it (shadows,
        // highlights, the EMVA noise) 52% match, median error 5.2 mm — the
        // rest fails the uniqueness test.
        // With the x-Sobel prefilter and uniqueness 0.10 (2026-12-23): 34 %
        // match, median error 1.3 mm (the highlight no longer biases it).
        assert!(vt * 10 > nt * 3, "table: {vt} of {nt} pixels matched");
        assert!(mt < 0.003, "table median error {mt} m");
        // The tube's uniform label areas do not match (50% measured).
        assert!(vo * 10 > no * 4, "object: {vo} of {no} pixels matched");
        assert!(mo < 0.005, "object median error {mo} m");
        // Not the ideal depth plus noise: it misses pixels the ideal model keeps.
        assert!(vt + vo < nt + no);
        // The reported intensity is the noisy left image, not the clean one.
        assert_ne!(pre.frames[0].intensity, ideal.frames[0].intensity);
    }

    /// On a rendered Bumblebee pair at full resolution (the benchmark's
    /// scene), the matcher gives exactly the reference implementation's bits.
    #[test]
    fn matcher_gives_the_reference_bits_on_a_rendered_pair() {
        use crate::camera::Camera;
        use crate::physics::{Jittered, Rig};
        use crate::render::RenderScene;
        let s = Scene::load(scene_path("katana")).unwrap();
        let mut rig = Rig::new(&s).unwrap();
        let o = s.object("pepsi_can").unwrap();
        rig.place_object(
            &s,
            o,
            s.pose("flat_perpendicular").unwrap(),
            0.0,
            Jittered::draw(&s, o, 0),
        );
        let rs = RenderScene::from_rig(&rig, &s.lighting);
        let cam = Camera::from_spec(&s.cameras[s.depth_camera]);
        let partner = cam.stereo_partner().unwrap();
        let (l, r) = (
            rs.render(&cam, true).rgb.unwrap(),
            rs.render(&partner, true).rgb.unwrap(),
        );
        let crate::scene::SensorModel::Stereo {
            baseline,
            disparity_step_px,
            min_range,
            max_range,
            block_matching,
            ..
        } = &cam.sensor
        else {
            panic!("stereo")
        };
        let (w, h) = (cam.intrinsics.width as usize, cam.intrinsics.height as usize);
        let gl = super::noisy_grey(&l, w, block_matching.intensity_noise_sigma, 1, 0, 1);
        let gr = super::noisy_grey(&r, w, block_matching.intensity_noise_sigma, 1, 0, 2);
        let p = super::MatchParams {
            fb: cam.intrinsics.fx * baseline,
            step: *disparity_step_px,
            min_range: min_range.max(block_matching.search_range[0]),
            max_range: max_range.min(block_matching.search_range[1]),
            matching: block_matching.clone(),
        };
        let got = super::match_disparity(&gl, &gr, w, h, &p);
        let want = super::reference::match_disparity(&gl, &gr, w, h, &p);
        let bits = |d: &[f32]| d.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got), bits(&want));
        assert!(got.iter().filter(|d| d.is_finite()).count() > w * h / 4);
    }

    #[test]
    fn matcher_settings_are_validated_and_named() {
        let path = scene_path("katana");
        let base = std::fs::read_to_string(&path).unwrap();
        for (from, to, expect) in [
            (
                "block_size = 11 ",
                "block_size = 8 ",
                "cameras[1].block_matching.block_size",
            ),
            (
                "uniqueness_ratio = 0.10",
                "uniqueness_ratio = -1.0",
                "cameras[1].block_matching.uniqueness_ratio",
            ),
            (
                "prefilter_cap = 31",
                "prefilter_cap = 0",
                "cameras[1].block_matching.prefilter_cap",
            ),
            ("prefilter = \"x-sobel\"", "prefilter = \"log\"", "prefilter"),
            (
                "search_range = [0.3, 1.0]",
                "search_range = [1.0, 0.3]",
                "cameras[1].block_matching.search_range",
            ),
            (
                "[cameras.block_matching]",
                "[cameras.block_matching]\nwindow = 3",
                "window",
            ),
        ] {
            assert!(base.contains(from), "{from}");
            let e = Scene::parse(&base.replacen(from, to, 1), &path)
                .unwrap_err()
                .to_string();
            assert!(e.contains(expect), "`{to}`: {e}");
        }
        let kuka = scene_path("kuka");
        let base = std::fs::read_to_string(&kuka).unwrap();
        for (from, to, expect) in [
            (
                "projector_offset = 0.075",
                "projector_offset = 0.0",
                "cameras[0].kinect.projector_offset",
            ),
            (
                "ir_min_return = 0.02",
                "ir_min_return = 2.0",
                "cameras[0].kinect.ir_min_return",
            ),
        ] {
            assert!(base.contains(from), "{from}");
            let e = Scene::parse(&base.replacen(from, to, 1), &kuka)
                .unwrap_err()
                .to_string();
            assert!(e.contains(expect), "`{to}`: {e}");
        }
        let no_table = base.replace("[cameras.kinect]", "[unused]");
        assert!(Scene::parse(&no_table, &kuka).is_err());
    }
}
