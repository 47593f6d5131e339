//! Background subtraction, thresholding and blob detection of Alg. 7
//! (lines 7–11), shared by the colour tracker and the contact test of
//! Sec. 6.2.2.2.

use super::hsv::{hsv_difference, HsvImage};
use crate::error::{PerceptionError, Result};

/// An axis-aligned pixel rectangle `[x0, x0 + width) × [y0, y0 + height)`
/// inside an image (the crop of Alg. 7, lines 4–5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// Width (pixels, ≥ 1).
    pub width: u32,
    /// Height (pixels, ≥ 1).
    pub height: u32,
}

impl Rect {
    /// The whole `width × height` image.
    pub fn full(width: u32, height: u32) -> Rect {
        Rect {
            x0: 0,
            y0: 0,
            width,
            height,
        }
    }

    /// `crop(X, p, θ)` of Alg. 7, line 4: the window of half-size
    /// `half` (pixels) centred on `centre`, clipped to a `width × height`
    /// image; `None` if nothing of it is inside the image.
    pub fn around(centre: [f64; 2], half: [f64; 2], width: u32, height: u32) -> Option<Rect> {
        if !(centre.iter().chain(&half).all(|x| x.is_finite())) {
            return None;
        }
        let x0 = (centre[0] - half[0]).round().max(0.0);
        let y0 = (centre[1] - half[1]).round().max(0.0);
        let x1 = (centre[0] + half[0]).round().min(width as f64 - 1.0);
        let y1 = (centre[1] + half[1]).round().min(height as f64 - 1.0);
        (x1 >= x0 && y1 >= y0).then(|| Rect {
            x0: x0 as u32,
            y0: y0 as u32,
            width: (x1 - x0) as u32 + 1,
            height: (y1 - y0) as u32 + 1,
        })
    }

    /// Number of pixels.
    pub fn area(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

/// How the per-channel thresholded HSV differences make the foreground mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelRule {
    /// Alg. 7, lines 8–9: the mask of the one channel whose thresholded area
    /// is largest.
    LargestArea,
    /// A pixel is foreground if any channel exceeds its threshold.
    Any,
}

/// How the saturation difference is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SaturationDifference {
    /// `|S_X − S_B|`, as Alg. 7 writes it.
    Absolute,
    /// `|S_X − S_B| · min(1, max(V_X, V_B) / ½)`: saturation `(max − min)/max`
    /// of a dark pixel is the ratio of two small, noisy numbers (a pixel of
    /// 20 DN with 4 DN of noise swings its saturation by 0.3), so below half
    /// of full scale the difference is weighted by value, as the hue
    /// difference is weighted by saturation; at or above it (where 4 DN move
    /// the saturation by less than 0.03) it is the absolute difference.
    ValueWeighted,
}

/// The value below which [`SaturationDifference::ValueWeighted`] weights.
const DARK_VALUE: f32 = 0.5;

/// Cast-shadow suppression in HSV (Cucchiara, Grana, Piccardi and Prati,
/// "Detecting moving objects, ghosts, and shadows in video streams", IEEE
/// TPAMI 25(10), 2003, Eq. 5): a pixel that changed is a shadow, not
/// foreground, when it got darker (or lighter) by a bounded ratio with
/// little change of saturation and hue —
///
/// `α ≤ min(V_X, V_B) / max(V_X, V_B) ≤ β`, `|S_X − S_B| ≤ τ_S`,
/// `|H_X − H_B| ≤ τ_H` (the hue difference of [`hsv_difference`]).
///
/// The ratio is taken both ways round because the reference may be the
/// previous frame, where a shadow can arrive or leave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowParams {
    /// `α`: the darkest a shadow makes a surface (ratio of values).
    pub min_ratio: f32,
    /// `β`: the least a shadow darkens (below 1, so that noise is not a shadow).
    pub max_ratio: f32,
    /// `τ_S`: the largest saturation change of a shadow.
    pub saturation: f32,
    /// `τ_H`: the largest (saturation-weighted) hue change of a shadow.
    pub hue: f32,
}

impl Default for ShadowParams {
    fn default() -> Self {
        ShadowParams {
            min_ratio: 0.35,
            max_ratio: 0.95,
            saturation: 0.15,
            hue: 0.04,
        }
    }
}

impl ShadowParams {
    /// Whether the change from `b` to `a` (HSV pixels) is a cast shadow.
    #[inline]
    pub fn is_shadow(&self, a: [f32; 3], b: [f32; 3]) -> bool {
        let (lo, hi) = if a[2] < b[2] { (a[2], b[2]) } else { (b[2], a[2]) };
        if hi <= 0.0 {
            return false;
        }
        let ratio = lo / hi;
        let d = hsv_difference(a, b);
        ratio >= self.min_ratio && ratio <= self.max_ratio && d[1] <= self.saturation && d[0] <= self.hue
    }

    fn validate(&self) -> Result<()> {
        let ok = |x: f32| x.is_finite() && (0.0..=1.0).contains(&x);
        if ok(self.min_ratio)
            && ok(self.max_ratio)
            && self.min_ratio <= self.max_ratio
            && ok(self.saturation)
            && ok(self.hue)
        {
            Ok(())
        } else {
            Err(PerceptionError::InvalidInput(format!(
                "ShadowParams: min_ratio ≤ max_ratio, saturation and hue must lie in [0, 1], got {self:?}"
            )))
        }
    }
}

/// Parameters of the HSV background subtraction (Alg. 7, lines 7–9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForegroundParams {
    /// Thresholds on the hue (saturation-weighted, ½ turn = 1), saturation
    /// and value differences, each in `(0, 1]`.
    pub thresholds: [f32; 3],
    /// How the channels combine.
    pub rule: ChannelRule,
    /// How the saturation difference is measured.
    pub saturation: SaturationDifference,
    /// Cast-shadow suppression (`None`: every change above a threshold is
    /// foreground, as Alg. 7 writes it).
    pub shadows: Option<ShadowParams>,
}

impl Default for ForegroundParams {
    fn default() -> Self {
        ForegroundParams {
            thresholds: [0.12, 0.15, 0.12],
            rule: ChannelRule::Any,
            saturation: SaturationDifference::ValueWeighted,
            shadows: Some(ShadowParams::default()),
        }
    }
}

impl ForegroundParams {
    /// Alg. 7's thresholds and nothing else: absolute saturation difference,
    /// no shadow suppression.
    pub fn as_printed() -> Self {
        ForegroundParams {
            saturation: SaturationDifference::Absolute,
            shadows: None,
            ..Default::default()
        }
    }

    /// Checks the thresholds.
    pub fn validate(&self) -> Result<()> {
        if let Some(s) = &self.shadows {
            s.validate()?;
        }
        if self.thresholds.iter().all(|t| t.is_finite() && *t > 0.0 && *t <= 1.0) {
            Ok(())
        } else {
            Err(PerceptionError::InvalidInput(format!(
                "ForegroundParams::thresholds must lie in (0, 1], got {:?}",
                self.thresholds
            )))
        }
    }

    /// Which of the hue, saturation and value differences of frame pixel
    /// `a` against reference pixel `b` (HSV) exceed their thresholds; none
    /// where the change is a cast shadow ([`ShadowParams`]).
    #[inline]
    pub fn exceeded(&self, a: [f32; 3], b: [f32; 3]) -> [bool; 3] {
        let mut d = hsv_difference(a, b);
        if self.saturation == SaturationDifference::ValueWeighted {
            d[1] *= (a[2].max(b[2]) / DARK_VALUE).min(1.0);
        }
        let t = self.thresholds;
        let e = [d[0] > t[0], d[1] > t[1], d[2] > t[2]];
        if e.iter().any(|&x| x) && self.shadows.is_some_and(|s| s.is_shadow(a, b)) {
            return [false; 3];
        }
        e
    }

    /// Whether any channel of [`exceeded`](Self::exceeded) does.
    #[inline]
    pub fn is_foreground(&self, a: [f32; 3], b: [f32; 3]) -> bool {
        self.exceeded(a, b).iter().any(|&x| x)
    }
}

/// A binary mask over a [`Rect`] of an image, row-major within the rect.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowMask {
    /// The window.
    pub rect: Rect,
    /// `rect.width · rect.height` flags.
    pub data: Vec<bool>,
}

/// Background subtraction and thresholding inside `rect` (Alg. 7, lines
/// 7–9): `S = X − B` channel-wise in HSV, thresholded, channels combined by
/// `params.rule`. `frame` and `background` must have the same size and
/// `rect` must lie inside them.
pub fn foreground(
    frame: &HsvImage,
    background: &HsvImage,
    rect: Rect,
    params: &ForegroundParams,
) -> Result<WindowMask> {
    params.validate()?;
    if frame.width != background.width || frame.height != background.height {
        return Err(PerceptionError::InvalidInput(format!(
            "background is {}×{}, frame is {}×{}",
            background.width, background.height, frame.width, frame.height
        )));
    }
    if rect.width == 0 || rect.height == 0 || rect.x0 + rect.width > frame.width || rect.y0 + rect.height > frame.height
    {
        return Err(PerceptionError::InvalidInput(format!(
            "window {rect:?} is not inside the {}×{} frame",
            frame.width, frame.height
        )));
    }
    let n = rect.area();
    let mut channel = [vec![false; n], vec![false; n], vec![false; n]];
    let mut any = vec![false; n];
    let mut count = [0usize; 3];
    for y in 0..rect.height {
        let row = ((rect.y0 + y) * frame.width + rect.x0) as usize;
        for x in 0..rect.width as usize {
            let e = params.exceeded(frame.data[row + x], background.data[row + x]);
            let i = y as usize * rect.width as usize + x;
            for c in 0..3 {
                if e[c] {
                    channel[c][i] = true;
                    count[c] += 1;
                    any[i] = true;
                }
            }
        }
    }
    let data = match params.rule {
        ChannelRule::Any => any,
        ChannelRule::LargestArea => {
            let k = (0..3).max_by_key(|&c| (count[c], std::cmp::Reverse(c))).unwrap_or(0);
            std::mem::take(&mut channel[k])
        }
    };
    Ok(WindowMask { rect, data })
}

/// [`foreground`] on RGB images, converting to HSV only inside `rect`
/// (Alg. 7, lines 3–9 on a crop): what a per-frame test needs when it looks
/// at a small window of every frame.
pub fn foreground_rgb(
    frame: &image::RgbImage,
    reference: &image::RgbImage,
    rect: Rect,
    params: &ForegroundParams,
) -> Result<WindowMask> {
    params.validate()?;
    if params.rule != ChannelRule::Any {
        // The largest-area rule needs the whole window's channel masks.
        let crop = |img: &image::RgbImage| HsvImage {
            width: rect.width,
            height: rect.height,
            data: (rect.y0..rect.y0 + rect.height)
                .flat_map(|v| (rect.x0..rect.x0 + rect.width).map(move |u| (u, v)))
                .map(|(u, v)| super::hsv::rgb_to_hsv(img.get_pixel(u, v).0))
                .collect(),
        };
        check_window(frame, reference, rect)?;
        let m = foreground(
            &crop(frame),
            &crop(reference),
            Rect::full(rect.width, rect.height),
            params,
        )?;
        return Ok(WindowMask { rect, data: m.data });
    }
    check_window(frame, reference, rect)?;
    let (fr, rr) = (frame.as_raw(), reference.as_raw());
    let w = frame.width() as usize;
    let mut data = Vec::with_capacity(rect.area());
    for v in rect.y0 as usize..(rect.y0 + rect.height) as usize {
        for u in rect.x0 as usize..(rect.x0 + rect.width) as usize {
            let i = 3 * (v * w + u);
            let (a, b) = ([fr[i], fr[i + 1], fr[i + 2]], [rr[i], rr[i + 1], rr[i + 2]]);
            // Identical pixels differ in no channel.
            let on = a != b && params.is_foreground(super::hsv::rgb_to_hsv(a), super::hsv::rgb_to_hsv(b));
            data.push(on);
        }
    }
    Ok(WindowMask { rect, data })
}

fn check_window(frame: &image::RgbImage, reference: &image::RgbImage, rect: Rect) -> Result<()> {
    if frame.dimensions() != reference.dimensions() {
        return Err(PerceptionError::InvalidInput(format!(
            "reference image is {:?}, frame is {:?}",
            reference.dimensions(),
            frame.dimensions()
        )));
    }
    if rect.width == 0
        || rect.height == 0
        || rect.x0 + rect.width > frame.width()
        || rect.y0 + rect.height > frame.height()
    {
        return Err(PerceptionError::InvalidInput(format!(
            "window {rect:?} is not inside the {:?} frame",
            frame.dimensions()
        )));
    }
    Ok(())
}

/// A connected component of a [`WindowMask`] (8-connectivity).
#[derive(Clone, Debug, PartialEq)]
pub struct Blob {
    /// Number of pixels.
    pub area: usize,
    /// Image coordinates `(u, v)` of its pixels.
    pub pixels: Vec<[u32; 2]>,
    /// Centroid `(u, v)` in image coordinates.
    pub centroid: [f64; 2],
    /// Bounding box in image coordinates.
    pub bbox: Rect,
}

/// `detectBlobs` and `argmax area` of Alg. 7, lines 10–11: the largest
/// 8-connected component of the mask, `None` if the mask is empty. Ties go
/// to the component met first in row-major order.
pub fn largest_blob(mask: &WindowMask) -> Option<Blob> {
    let (w, h) = (mask.rect.width as usize, mask.rect.height as usize);
    let mut label = vec![0u32; w * h];
    let mut stack = Vec::new();
    let mut best: Option<(usize, u32)> = None;
    let mut next = 0u32;
    for start in 0..w * h {
        if !mask.data[start] || label[start] != 0 {
            continue;
        }
        next += 1;
        label[start] = next;
        stack.push(start);
        let mut area = 0usize;
        while let Some(i) = stack.pop() {
            area += 1;
            let (x, y) = (i % w, i / w);
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if mask.data[j] && label[j] == 0 {
                        label[j] = next;
                        stack.push(j);
                    }
                }
            }
        }
        if best.is_none_or(|(a, _)| area > a) {
            best = Some((area, next));
        }
    }
    let (area, id) = best?;
    let mut pixels = Vec::with_capacity(area);
    let (mut su, mut sv) = (0.0f64, 0.0f64);
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0u32, 0u32);
    for (i, &l) in label.iter().enumerate() {
        if l == id {
            let u = mask.rect.x0 + (i % w) as u32;
            let v = mask.rect.y0 + (i / w) as u32;
            pixels.push([u, v]);
            su += u as f64;
            sv += v as f64;
            x0 = x0.min(u);
            y0 = y0.min(v);
            x1 = x1.max(u);
            y1 = y1.max(v);
        }
    }
    Some(Blob {
        area,
        centroid: [su / area as f64, sv / area as f64],
        pixels,
        bbox: Rect {
            x0,
            y0,
            width: x1 - x0 + 1,
            height: y1 - y0 + 1,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::hsv::rgb_to_hsv;

    fn hsv(width: u32, height: u32, f: impl Fn(u32, u32) -> [f32; 3]) -> HsvImage {
        let mut data = Vec::new();
        for v in 0..height {
            for u in 0..width {
                data.push(f(u, v));
            }
        }
        HsvImage { width, height, data }
    }

    /// A surface darkened by a cast shadow (same hue and saturation, half
    /// the value) is not foreground with suppression and is without it; a
    /// dark arm over a bright table is foreground either way.
    #[test]
    fn cast_shadows_are_suppressed_and_the_arm_is_not() {
        let wood = rgb_to_hsv([190, 140, 90]);
        let shadowed = rgb_to_hsv([95, 70, 45]);
        let arm = rgb_to_hsv([30, 32, 36]);
        let p = ForegroundParams::default();
        let printed = ForegroundParams::as_printed();
        assert!(!p.is_foreground(shadowed, wood));
        assert!(!p.is_foreground(wood, shadowed), "a shadow that leaves");
        assert!(printed.is_foreground(shadowed, wood));
        assert!(p.is_foreground(arm, wood) && printed.is_foreground(arm, wood));
        // A change of colour at the same brightness is no shadow.
        let green = rgb_to_hsv([90, 190, 90]);
        assert!(p.is_foreground(green, wood));
        // Darker than the shadow's least ratio: foreground.
        let black = rgb_to_hsv([40, 30, 19]);
        assert!(p.is_foreground(black, wood));
    }

    /// The saturation of a dark pixel swings with a few levels of noise; the
    /// value-weighted difference ignores it, the absolute one does not.
    #[test]
    fn noisy_dark_pixels_are_not_foreground() {
        let a = rgb_to_hsv([20, 16, 14]);
        let b = rgb_to_hsv([18, 18, 17]);
        assert!(hsv_difference(a, b)[1] > 0.15, "{a:?} {b:?}");
        assert!(ForegroundParams::as_printed().is_foreground(a, b));
        assert!(!ForegroundParams::default().is_foreground(a, b));
        // A bright saturated change still is.
        assert!(ForegroundParams::default().is_foreground(rgb_to_hsv([200, 60, 60]), rgb_to_hsv([200, 170, 160])));
    }

    #[test]
    fn bad_shadow_settings_are_errors_naming_them() {
        let p = ForegroundParams {
            shadows: Some(ShadowParams {
                min_ratio: 0.9,
                max_ratio: 0.5,
                ..Default::default()
            }),
            ..Default::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("ShadowParams"), "{e}");
    }

    #[test]
    fn finds_the_largest_changed_blob() {
        let bg = hsv(20, 10, |_, _| [0.1, 0.6, 0.5]);
        let fr = hsv(20, 10, |u, v| {
            if (2..5).contains(&u) && (2..4).contains(&v) || (10..16).contains(&u) && (3..8).contains(&v) {
                [0.6, 0.8, 0.7]
            } else {
                [0.1, 0.6, 0.5]
            }
        });
        let m = foreground(&fr, &bg, Rect::full(20, 10), &ForegroundParams::default()).unwrap();
        let b = largest_blob(&m).unwrap();
        assert_eq!(b.area, 30);
        assert_eq!(
            b.bbox,
            Rect {
                x0: 10,
                y0: 3,
                width: 6,
                height: 5
            }
        );
        assert!((b.centroid[0] - 12.5).abs() < 1e-9 && (b.centroid[1] - 5.0).abs() < 1e-9);
        let r = Rect::around([1.0, 1.0], [3.0, 3.0], 20, 10).unwrap();
        assert_eq!(
            r,
            Rect {
                x0: 0,
                y0: 0,
                width: 5,
                height: 5
            }
        );
        assert!(Rect::around([-10.0, 1.0], [3.0, 3.0], 20, 10).is_none());
        let bad = ForegroundParams {
            thresholds: [0.0, 0.1, 0.1],
            ..Default::default()
        };
        assert!(foreground(&fr, &bg, Rect::full(20, 10), &bad).is_err());
        assert!(
            largest_blob(&foreground(&bg, &bg, Rect::full(20, 10), &ForegroundParams::default()).unwrap()).is_none()
        );
    }

    #[test]
    fn rgb_foreground_matches_the_hsv_one() {
        let a = image::RgbImage::from_fn(16, 12, |x, y| {
            image::Rgb([(x * 16) as u8, (y * 20) as u8, ((x * y) % 256) as u8])
        });
        let b = image::RgbImage::from_fn(16, 12, |x, y| image::Rgb([(x * 15) as u8, (y * 21) as u8, 90]));
        let rect = Rect {
            x0: 3,
            y0: 2,
            width: 9,
            height: 7,
        };
        for rule in [ChannelRule::Any, ChannelRule::LargestArea] {
            let p = ForegroundParams {
                rule,
                ..Default::default()
            };
            let m = foreground_rgb(&a, &b, rect, &p).unwrap();
            let full = foreground(&HsvImage::from_rgb(&a), &HsvImage::from_rgb(&b), rect, &p).unwrap();
            assert_eq!(m, full, "{rule:?}");
        }
        assert!(foreground_rgb(
            &a,
            &b,
            Rect {
                x0: 10,
                y0: 0,
                width: 9,
                height: 2
            },
            &ForegroundParams::default()
        )
        .is_err());
    }
}
