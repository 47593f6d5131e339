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

/// Parameters of the HSV background subtraction (Alg. 7, lines 7–9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForegroundParams {
    /// Thresholds on the hue (saturation-weighted, ½ turn = 1), saturation
    /// and value differences, each in `(0, 1]`.
    pub thresholds: [f32; 3],
    /// How the channels combine.
    pub rule: ChannelRule,
}

impl Default for ForegroundParams {
    fn default() -> Self {
        ForegroundParams {
            thresholds: [0.12, 0.15, 0.12],
            rule: ChannelRule::Any,
        }
    }
}

impl ForegroundParams {
    /// Checks the thresholds.
    pub fn validate(&self) -> Result<()> {
        if self.thresholds.iter().all(|t| t.is_finite() && *t > 0.0 && *t <= 1.0) {
            Ok(())
        } else {
            Err(PerceptionError::InvalidInput(format!(
                "ForegroundParams::thresholds must lie in (0, 1], got {:?}",
                self.thresholds
            )))
        }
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
    let t = params.thresholds;
    let n = rect.area();
    let mut channel = [vec![false; n], vec![false; n], vec![false; n]];
    let mut any = vec![false; n];
    let mut count = [0usize; 3];
    for y in 0..rect.height {
        let row = ((rect.y0 + y) * frame.width + rect.x0) as usize;
        for x in 0..rect.width as usize {
            let d = hsv_difference(frame.data[row + x], background.data[row + x]);
            let i = y as usize * rect.width as usize + x;
            for c in 0..3 {
                if d[c] > t[c] {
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
    let t = params.thresholds;
    let (fr, rr) = (frame.as_raw(), reference.as_raw());
    let w = frame.width() as usize;
    let mut data = Vec::with_capacity(rect.area());
    for v in rect.y0 as usize..(rect.y0 + rect.height) as usize {
        for u in rect.x0 as usize..(rect.x0 + rect.width) as usize {
            let i = 3 * (v * w + u);
            let (a, b) = ([fr[i], fr[i + 1], fr[i + 2]], [rr[i], rr[i + 1], rr[i + 2]]);
            // Identical pixels differ in no channel.
            let on = a != b && {
                let d = hsv_difference(super::hsv::rgb_to_hsv(a), super::hsv::rgb_to_hsv(b));
                d[0] > t[0] || d[1] > t[1] || d[2] > t[2]
            };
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

    fn hsv(width: u32, height: u32, f: impl Fn(u32, u32) -> [f32; 3]) -> HsvImage {
        let mut data = Vec::new();
        for v in 0..height {
            for u in 0..width {
                data.push(f(u, v));
            }
        }
        HsvImage { width, height, data }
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
