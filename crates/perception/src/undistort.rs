//! Lens distortion: what perception does with a camera's `distortion`
//! coefficients before it turns pixels into rays.
//!
//! The model is Brown–Conrady with OpenCV's five coefficients
//! `[k1, k2, p1, p2, k3]` (as in `cv::undistort`, ROS `plumb_bob`): an ideal
//! normalised point `(x, y)`, `r² = x² + y²`, is imaged at
//!
//! `x' = x(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²)`,
//! `y' = y(1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y²) + 2 p2 x y`,
//!
//! then through the pinhole intrinsics. [`undistort_recording`] remaps every
//! image of a recording to the ideal pinhole camera with the *same*
//! intrinsics — colour and intensity bilinearly, depth by the nearest pixel
//! (depths are not blended across object edges) — so the rest of
//! perception, which back-projects `X = (u − cx)·z/fx`, sees pinhole images.
//! [`crate::perceive::perceive_recording`] does this first, so a trial read
//! from disk and the same trial handed over in memory are treated alike.
//! Ideal pixels whose distorted position falls outside the recorded image
//! are black (NaN depth).

use image::{GrayImage, RgbImage};

use crate::cloud::{DepthImage, Intrinsics};
use crate::recording::{RecordedFrame, Recording, Video};
use crate::shape2d::BinaryMask;
use crate::trial_folder::{Camera, Still};

/// OpenCV's five distortion coefficients `[k1, k2, p1, p2, k3]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Distortion(pub [f32; 5]);

impl Distortion {
    /// Whether every coefficient is zero (an ideal pinhole).
    pub fn is_zero(&self) -> bool {
        self.0.iter().all(|c| *c == 0.0)
    }

    /// Distorts a normalised image point (the imaging direction).
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.0.map(f64::from);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        (
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// Inverts [`Self::distort`] (Newton's method on its 2×2 Jacobian).
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        if self.is_zero() {
            return (xd, yd);
        }
        let [k1, k2, p1, p2, k3] = self.0.map(f64::from);
        let (mut x, mut y) = (xd, yd);
        for _ in 0..20 {
            let (fx, fy) = self.distort(x, y);
            let (ex, ey) = (fx - xd, fy - yd);
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let dr = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2);
            let a = radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x;
            let b = 2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y;
            let d = radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x;
            let det = a * d - b * b;
            if det.abs() < 1e-12 {
                break;
            }
            let (dx, dy) = ((d * ex - b * ey) / det, (a * ey - b * ex) / det);
            x -= dx;
            y -= dy;
            if dx.abs() + dy.abs() < 1e-13 {
                break;
            }
        }
        (x, y)
    }

    /// The ideal (pinhole) pixel of the ray a recorded pixel `(u, v)` sees.
    pub fn undistort_pixel(&self, k: &Intrinsics, u: f64, v: f64) -> (f64, f64) {
        let (fx, fy, cx, cy) = (k.fx as f64, k.fy as f64, k.cx as f64, k.cy as f64);
        let (x, y) = self.undistort((u - cx) / fx, (v - cy) / fy);
        (x * fx + cx, y * fy + cy)
    }

    /// The recorded pixel at which the ray of ideal pixel `(u, v)` is imaged.
    pub fn distort_pixel(&self, k: &Intrinsics, u: f64, v: f64) -> (f64, f64) {
        let (fx, fy, cx, cy) = (k.fx as f64, k.fy as f64, k.cx as f64, k.cy as f64);
        let (x, y) = self.distort((u - cx) / fx, (v - cy) / fy);
        (x * fx + cx, y * fy + cy)
    }
}

/// For every ideal pixel (row major), where to read it in the recorded
/// image: its bilinear taps for colour and intensity and its nearest pixel
/// for depth (made once per camera, used for every image of it).
struct Remap {
    width: u32,
    height: u32,
    /// The taps in a compact form for [`Self::channels`], one per pixel.
    cells: Vec<Cell>,
    /// The plain taps, for images too wide for [`Cell`] (`cells` empty then).
    taps: Vec<Option<Taps>>,
    /// The recorded pixel nearest each ideal pixel's source position
    /// (`u32::MAX`: outside the image), for [`Self::depth`].
    nearest: Vec<u32>,
}

/// The four recorded pixels around a source position and their bilinear weights.
#[derive(Clone, Copy)]
struct Taps {
    idx: [u32; 4],
    wt: [f32; 4],
}

/// [`Taps`] in 16 bytes: the top-left pixel, the steps to its right and
/// lower neighbours (0 at the last column or row, where [`taps`] clamps),
/// and the fractions the weights are made from. `base == u32::MAX`: no taps.
#[derive(Clone, Copy)]
struct Cell {
    base: u32,
    right: u16,
    down: u16,
    tx: f32,
    ty: f32,
}

impl Cell {
    const NONE: Cell = Cell {
        base: u32::MAX,
        right: 0,
        down: 0,
        tx: 0.0,
        ty: 0.0,
    };

    /// The plain taps this cell holds.
    fn taps(&self) -> Option<Taps> {
        (self.base != u32::MAX).then(|| {
            let (r, d) = (u32::from(self.right), u32::from(self.down));
            Taps {
                idx: [self.base, self.base + r, self.base + d, self.base + d + r],
                wt: self.weights(),
            }
        })
    }

    /// The weights of [`taps`], by the same arithmetic.
    #[inline]
    fn weights(&self) -> [f32; 4] {
        let (tx, ty) = (self.tx, self.ty);
        [(1.0 - tx) * (1.0 - ty), tx * (1.0 - ty), (1.0 - tx) * ty, tx * ty]
    }
}

impl Remap {
    fn new(k: &Intrinsics, d: &Distortion) -> Remap {
        let src = sources(k, d);
        let taps: Vec<Option<Taps>> = src.iter().map(|&(x, y)| taps(k.width, k.height, x, y)).collect();
        let (w, h) = (i64::from(k.width), i64::from(k.height));
        let nearest = src
            .iter()
            .map(|&(x, y)| {
                let (xi, yi) = (x.round() as i64, y.round() as i64);
                if x.is_finite() && y.is_finite() && xi >= 0 && yi >= 0 && xi < w && yi < h {
                    (yi * w + xi) as u32
                } else {
                    u32::MAX
                }
            })
            .collect();
        // The compact form needs the row step to fit 16 bits; wider images
        // keep the plain taps.
        if k.width > u32::from(u16::MAX) {
            return Remap {
                width: k.width,
                height: k.height,
                cells: Vec::new(),
                taps,
                nearest,
            };
        }
        let cells = src
            .iter()
            .zip(&taps)
            .map(|(&(x, y), t)| match t {
                Some(t) => Cell {
                    base: t.idx[0],
                    right: (t.idx[1] - t.idx[0]) as u16,
                    down: (t.idx[2] - t.idx[0]) as u16,
                    tx: x - x.floor(),
                    ty: y - y.floor(),
                },
                None => Cell::NONE,
            })
            .collect();
        Remap {
            width: k.width,
            height: k.height,
            cells,
            taps: Vec::new(),
            nearest,
        }
    }

    /// The remap of camera `(k, d)`, made on first use and kept for the
    /// process (the last [`Self::KEPT`] cameras): a campaign's trials
    /// undistort the same few cameras' images again and again. Found by
    /// the bits of the intrinsics and coefficients, so it is the remap
    /// [`Self::new`] would make.
    fn shared(k: &Intrinsics, d: &Distortion) -> std::sync::Arc<Remap> {
        type Key = ([u32; 6], [u32; 5]);
        static KEPT_REMAPS: std::sync::Mutex<Vec<(Key, std::sync::Arc<Remap>)>> = std::sync::Mutex::new(Vec::new());
        let key: Key = (
            [
                k.width,
                k.height,
                k.fx.to_bits(),
                k.fy.to_bits(),
                k.cx.to_bits(),
                k.cy.to_bits(),
            ],
            d.0.map(f32::to_bits),
        );
        let lock = || KEPT_REMAPS.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, m)) = lock().iter().find(|(key2, _)| *key2 == key) {
            return m.clone();
        }
        let m = std::sync::Arc::new(Remap::new(k, d));
        let mut kept = lock();
        if !kept.iter().any(|(key2, _)| *key2 == key) {
            if kept.len() == Self::KEPT {
                kept.remove(0);
            }
            kept.push((key, m.clone()));
        }
        m
    }

    /// How many cameras' remaps [`Self::shared`] keeps (a 640×480 remap
    /// holds about 6 MB).
    const KEPT: usize = 8;

    /// Whether each ideal pixel's source position lies in the recorded image.
    fn sees(&self) -> Vec<bool> {
        if self.cells.is_empty() {
            self.taps.iter().map(Option::is_some).collect()
        } else {
            self.cells.iter().map(|c| c.base != u32::MAX).collect()
        }
    }

    fn channels(&self, data: &[u8], ch: usize) -> Vec<u8> {
        match ch {
            1 if !self.cells.is_empty() => self.channels_of::<1>(data),
            3 if !self.cells.is_empty() => self.channels_of::<3>(data),
            _ => self.channels_by_taps(data, ch),
        }
    }

    /// [`Self::channels`] for `C` channels from the compact cells: the same
    /// taps, weights and order of the sums, so the same bytes.
    fn channels_of<const C: usize>(&self, data: &[u8]) -> Vec<u8> {
        let mut out = vec![0u8; self.cells.len() * C];
        for (o, cell) in out.chunks_exact_mut(C).zip(&self.cells) {
            if cell.base == u32::MAX {
                continue;
            }
            let wt = cell.weights();
            let i0 = cell.base as usize * C;
            let i1 = i0 + usize::from(cell.right) * C;
            let i2 = i0 + usize::from(cell.down) * C;
            let i3 = i2 + usize::from(cell.right) * C;
            // The channels as lanes of four (the rest zero), so the compiler
            // can do a pixel's channels at once; each lane is the scalar sum.
            let px = |i: usize| -> [f32; 4] {
                let mut a = [0.0; 4];
                for (a, &b) in a.iter_mut().zip(&data[i..i + C]) {
                    *a = f32::from(b);
                }
                a
            };
            let (p0, p1, p2, p3) = (px(i0), px(i1), px(i2), px(i3));
            let mut v = [0.0f32; 4];
            for l in 0..4 {
                // Summed in the order of the taps.
                v[l] = wt[0] * p0[l] + wt[1] * p1[l] + wt[2] * p2[l] + wt[3] * p3[l];
            }
            for (o, v) in o.iter_mut().zip(v) {
                // `as u8` saturates (NaN to 0): what clamping to [0, 255] first gives.
                *o = (v + 0.5) as u8;
            }
        }
        out
    }

    /// [`Self::channels`] from the plain taps, any channel count (those of
    /// the cells where the plain ones are not kept).
    fn channels_by_taps(&self, data: &[u8], ch: usize) -> Vec<u8> {
        if self.taps.is_empty() {
            let taps: Vec<Option<Taps>> = self.cells.iter().map(Cell::taps).collect();
            return by_taps(&taps, data, ch);
        }
        by_taps(&self.taps, data, ch)
    }

    fn rgb(&self, img: &RgbImage) -> RgbImage {
        RgbImage::from_raw(self.width, self.height, self.channels(img.as_raw(), 3)).unwrap_or_else(|| img.clone())
    }

    fn gray(&self, img: &GrayImage) -> GrayImage {
        GrayImage::from_raw(self.width, self.height, self.channels(img.as_raw(), 1)).unwrap_or_else(|| img.clone())
    }

    fn depth(&self, d: &DepthImage) -> DepthImage {
        let data = self
            .nearest
            .iter()
            .map(|&i| if i == u32::MAX { f32::NAN } else { d.data[i as usize] })
            .collect();
        DepthImage {
            width: d.width,
            height: d.height,
            data,
        }
    }
}

/// Where each ideal pixel of camera `(k, d)` (row major) is imaged in the
/// recorded image.
fn sources(k: &Intrinsics, d: &Distortion) -> Vec<(f32, f32)> {
    let mut src = Vec::with_capacity((k.width * k.height) as usize);
    for v in 0..k.height {
        for u in 0..k.width {
            let (x, y) = d.distort_pixel(k, u as f64, v as f64);
            src.push((x as f32, y as f32));
        }
    }
    src
}

/// `data` (`ch` interleaved channels) remapped by the bilinear `taps` of
/// every output pixel (black where `None`).
fn by_taps(taps: &[Option<Taps>], data: &[u8], ch: usize) -> Vec<u8> {
    let mut out = vec![0u8; taps.len() * ch];
    for (o, t) in out.chunks_exact_mut(ch).zip(taps) {
        let Some(Taps { idx, wt }) = t else { continue };
        let idx = idx.map(|i| i as usize * ch);
        for (c, o) in o.iter_mut().enumerate() {
            // Summed in the order of the taps.
            let v = wt[0] * f32::from(data[idx[0] + c])
                + wt[1] * f32::from(data[idx[1] + c])
                + wt[2] * f32::from(data[idx[2] + c])
                + wt[3] * f32::from(data[idx[3] + c]);
            *o = (v + 0.5).clamp(0.0, 255.0) as u8;
        }
    }
    out
}

/// Bilinear taps of source position `(x, y)` in a `w`×`h` image, `None`
/// outside it.
fn taps(w: u32, h: u32, x: f32, y: f32) -> Option<Taps> {
    let (w, h) = (i64::from(w), i64::from(h));
    if !(x >= 0.0 && y >= 0.0 && x <= (w - 1) as f32 && y <= (h - 1) as f32) {
        return None;
    }
    let (x0, y0) = (x.floor() as i64, y.floor() as i64);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = (x - x0 as f32, y - y0 as f32);
    let i = |xx: i64, yy: i64| (yy * w + xx) as u32;
    Some(Taps {
        idx: [i(x0, y0), i(x1, y0), i(x0, y1), i(x1, y1)],
        wt: [(1.0 - tx) * (1.0 - ty), tx * (1.0 - ty), (1.0 - tx) * ty, tx * ty],
    })
}

/// Remaps the images of a still to the ideal pinhole camera with the same
/// intrinsics; the returned still's camera has no distortion. Unchanged
/// (a copy) without distortion or if an image's size differs from the
/// camera's.
pub fn undistort_still(still: &Still) -> Still {
    let k = &still.camera.intrinsics;
    let d = still.camera.distortion;
    if d.is_zero() {
        return still.clone();
    }
    let map = Remap::shared(k, &d);
    let fits = |w: u32, h: u32| (w, h) == (k.width, k.height);
    Still {
        camera: Camera {
            distortion: Distortion::default(),
            ..still.camera.clone()
        },
        colour: still.colour.as_ref().map(|c| {
            if fits(c.width(), c.height()) {
                map.rgb(c)
            } else {
                c.clone()
            }
        }),
        intensity: still.intensity.as_ref().map(|g| {
            if fits(g.width(), g.height()) {
                map.gray(g)
            } else {
                g.clone()
            }
        }),
        depth: still.depth.as_ref().map(|z| {
            if fits(z.width, z.height) {
                map.depth(z)
            } else {
                z.clone()
            }
        }),
    }
}

/// The pixels of the ideal (undistorted) image that the distorted camera
/// saw: those whose source position in the recorded image lies inside it.
/// The others are blank after [`undistort_still`] (depth NaN, colour black)
/// and are not scene; a segmentation that rejects what reaches the image
/// border must count them as border ([`crate::segment::Frame::field_of_view`]).
/// `None` without distortion.
pub fn field_of_view(camera: &Camera) -> Option<BinaryMask> {
    let d = camera.distortion;
    if d.is_zero() {
        return None;
    }
    let map = Remap::shared(&camera.intrinsics, &d);
    Some(BinaryMask {
        width: map.width,
        height: map.height,
        data: map.sees(),
    })
}

/// Whether any camera of the recording has lens distortion.
pub fn has_distortion(rec: &Recording) -> bool {
    rec.background
        .iter()
        .chain(&rec.before)
        .chain(&rec.after)
        .any(|s| !s.camera.distortion.is_zero())
        || rec.video.as_ref().is_some_and(|v| !v.camera.distortion.is_zero())
}

/// The recording with every image remapped to its camera's ideal pinhole
/// ([`undistort_still`]; the video frames with one remap of the video camera).
pub fn undistort_recording(rec: &Recording) -> Recording {
    let stills = |v: &[Still]| v.iter().map(undistort_still).collect::<Vec<_>>();
    let video = rec.video.as_ref().map(|v| {
        let k = &v.camera.intrinsics;
        let d = v.camera.distortion;
        if d.is_zero() {
            return v.clone();
        }
        let map = Remap::shared(k, &d);
        let fits = |w: u32, h: u32| (w, h) == (k.width, k.height);
        Video {
            camera: Camera {
                distortion: Distortion::default(),
                ..v.camera.clone()
            },
            frames: v
                .frames
                .iter()
                .map(|f| RecordedFrame {
                    index: f.index,
                    t: f.t,
                    colour: f.colour.as_ref().map(|c| {
                        if fits(c.width(), c.height()) {
                            map.rgb(c)
                        } else {
                            c.clone()
                        }
                    }),
                    depth: f.depth.as_ref().map(|z| {
                        if fits(z.width, z.height) {
                            map.depth(z)
                        } else {
                            z.clone()
                        }
                    }),
                })
                .collect(),
        }
    });
    Recording {
        name: rec.name.clone(),
        background: stills(&rec.background),
        before: stills(&rec.before),
        after: stills(&rec.after),
        video,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
        }
    }

    /// Bytes 0, 1, …, 255, 0, … of length `n`.
    fn data_of(n: u32) -> Vec<u8> {
        (0..n).map(|i| (i % 256) as u8).collect()
    }

    /// The compact cells, the plain taps and the nearest pixels kept by a
    /// remap give the bytes and depths worked out from the source positions.
    #[test]
    fn the_compact_cells_give_the_taps_bytes() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut saw_outside = false;
        for (w, h) in [(64u32, 48u32), (33, 17)] {
            let k = Intrinsics {
                width: w,
                height: h,
                fx: w as f32 * 0.9,
                fy: w as f32 * 0.9,
                cx: (w as f32 - 1.0) / 2.0,
                cy: (h as f32 - 1.0) / 2.0,
            };
            for d in [
                Distortion([-0.12, 0.08, 0.0, 0.0, 0.0]),
                Distortion([0.2, -0.05, 0.004, -0.003, 0.01]),
                Distortion([-0.4, 0.2, 0.0, 0.0, 0.0]),
            ] {
                let map = Remap::new(&k, &d);
                // The plain taps and nearest pixels straight from the source
                // positions, as the remap worked them out per image before.
                let src = sources(&k, &d);
                let plain: Vec<Option<Taps>> = src.iter().map(|&(x, y)| taps(w, h, x, y)).collect();
                assert_eq!(map.cells.len(), plain.len());
                saw_outside |= plain.iter().any(Option::is_none);
                assert_eq!(map.sees(), plain.iter().map(Option::is_some).collect::<Vec<_>>());
                for ch in [1, 3] {
                    let data: Vec<u8> = (0..(w * h) as usize * ch).map(|_| rng.random()).collect();
                    let want = by_taps(&plain, &data, ch);
                    assert_eq!(map.channels(&data, ch), want, "{w}x{h} {d:?} {ch}");
                    assert_eq!(map.channels_by_taps(&data, ch), want, "{w}x{h} {d:?} {ch}, by taps");
                }
                let depth = DepthImage {
                    width: w,
                    height: h,
                    data: (0..w * h).map(|_| rng.random_range(0.5f32..4.0)).collect(),
                };
                let nearest: Vec<u32> = src
                    .iter()
                    .map(|&(x, y)| {
                        let (xi, yi) = (x.round() as i64, y.round() as i64);
                        let inside = xi >= 0 && yi >= 0 && xi < i64::from(w) && yi < i64::from(h);
                        let z = if inside {
                            depth.data[(yi * i64::from(w) + xi) as usize]
                        } else {
                            f32::NAN
                        };
                        z.to_bits()
                    })
                    .collect();
                let got: Vec<u32> = map.depth(&depth).data.iter().map(|z| z.to_bits()).collect();
                assert_eq!(got, nearest, "{w}x{h} {d:?} depth");
                // The kept remap is the one made afresh.
                let kept = Remap::shared(&k, &d);
                assert_eq!(
                    kept.channels(&data_of(w * h * 3), 3),
                    map.channels(&data_of(w * h * 3), 3)
                );
            }
        }
        assert!(saw_outside, "a case with pixels seen from outside the image");
    }

    #[test]
    fn distortion_round_trips_over_the_image() {
        for d in [
            Distortion([-0.12, 0.08, 0.0, 0.0, 0.0]),
            Distortion([0.12, -0.25, 0.0, 0.0, 0.0]),
            Distortion([0.2, -0.5, 0.002, -0.0015, 0.3]),
        ] {
            let k = k();
            let mut worst = 0.0f64;
            for v in (0..480).step_by(8) {
                for u in (0..640).step_by(8) {
                    let (x, y) = d.undistort_pixel(&k, u as f64, v as f64);
                    let (u2, v2) = d.distort_pixel(&k, x, y);
                    worst = worst.max((u2 - u as f64).hypot(v2 - v as f64));
                }
            }
            assert!(worst < 1e-3, "{d:?}: round trip error {worst} px");
        }
    }

    #[test]
    fn undistortion_straightens_a_distorted_line() {
        // A straight line of the ideal image, imaged through barrel
        // distortion, bends; the undistorted points lie on the line again.
        let d = Distortion([-0.12, 0.08, 0.0, 0.0, 0.0]);
        let k = k();
        let ideal: Vec<(f64, f64)> = (0..=20)
            .map(|i| (20.0 + 30.0 * i as f64, 60.0 + 5.0 * i as f64))
            .collect();
        let imaged: Vec<(f64, f64)> = ideal.iter().map(|&(u, v)| d.distort_pixel(&k, u, v)).collect();
        let off_line = |pts: &[(f64, f64)]| {
            let (a, b) = (pts[0], pts[pts.len() - 1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let n = dx.hypot(dy);
            pts.iter()
                .map(|p| ((p.0 - a.0) * dy - (p.1 - a.1) * dx).abs() / n)
                .fold(0.0, f64::max)
        };
        assert!(off_line(&imaged) > 3.0, "the imaged line bends {}", off_line(&imaged));
        let back: Vec<(f64, f64)> = imaged.iter().map(|&(u, v)| d.undistort_pixel(&k, u, v)).collect();
        assert!(off_line(&back) < 1e-3, "undistorted: {}", off_line(&back));
        for (p, q) in back.iter().zip(&ideal) {
            assert!((p.0 - q.0).abs() < 1e-3 && (p.1 - q.1).abs() < 1e-3);
        }
    }

    #[test]
    fn remapping_moves_a_point_to_its_ideal_pixel() {
        // A bright dot drawn at the distorted position of ideal pixel (100, 80)
        // appears at (100, 80) after undistortion; depth follows alike.
        let d = Distortion([-0.12, 0.08, 0.0, 0.0, 0.0]);
        let k = k();
        let (ud, vd) = d.distort_pixel(&k, 100.0, 80.0);
        let (ui, vi) = (ud.round() as u32, vd.round() as u32);
        let mut img = RgbImage::new(640, 480);
        let mut depth = DepthImage {
            width: 640,
            height: 480,
            data: vec![1.0; 640 * 480],
        };
        for (du, dv) in [
            (0i32, 0i32),
            (1, 0),
            (0, 1),
            (1, 1),
            (-1, 0),
            (0, -1),
            (-1, -1),
            (1, -1),
            (-1, 1),
        ] {
            let (x, y) = ((ui as i32 + du) as u32, (vi as i32 + dv) as u32);
            img.put_pixel(x, y, image::Rgb([255, 255, 255]));
            depth.data[(y * 640 + x) as usize] = 0.5;
        }
        let cam = Camera {
            name: "c".into(),
            intrinsics: k,
            camera_to_world: crate::cloud::Rigid::IDENTITY,
            world_to_camera: crate::cloud::Rigid::IDENTITY,
            distortion: d,
        };
        let s = undistort_still(&Still {
            camera: cam,
            colour: Some(img),
            intensity: None,
            depth: Some(depth),
        });
        assert!(s.camera.distortion.is_zero());
        let c = s.colour.unwrap();
        assert!(c.get_pixel(100, 80)[0] > 200, "{:?}", c.get_pixel(100, 80));
        assert_eq!(s.depth.unwrap().data[80 * 640 + 100], 0.5);
    }
}
