//! HSV colour images and the HSV background difference of Alg. 7 (lines 1,
//! 3 and 7): `rgb2HSV` and `S = X − B`.

use image::RgbImage;

/// An image in HSV: hue in `[0, 1)` (a full turn), saturation and value in
/// `[0, 1]`, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct HsvImage {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// Row-major `[h, s, v]`.
    pub data: Vec<[f32; 3]>,
}

/// Converts one 8-bit RGB pixel to HSV (`rgb2HSV` of Alg. 7, lines 1 and 3):
/// hue in `[0, 1)`, saturation `(max − min)/max`, value `max/255`.
#[inline]
pub fn rgb_to_hsv(p: [u8; 3]) -> [f32; 3] {
    let [r, g, b] = p;
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let v = max as f32 * (1.0 / 255.0);
    if max == min {
        return [0.0, 0.0, v];
    }
    let d = (max - min) as f32;
    let s = d / max as f32;
    let (rf, gf, bf) = (r as f32, g as f32, b as f32);
    let sector = if max == r {
        (gf - bf) / d
    } else if max == g {
        (bf - rf) / d + 2.0
    } else {
        (rf - gf) / d + 4.0
    };
    let mut h = sector * (1.0 / 6.0);
    if h < 0.0 {
        h += 1.0;
    }
    if h >= 1.0 {
        h -= 1.0;
    }
    [h, s, v]
}

impl HsvImage {
    /// Converts an RGB image (Alg. 7, lines 1 and 3).
    pub fn from_rgb(img: &RgbImage) -> Self {
        HsvImage {
            width: img.width(),
            height: img.height(),
            data: img.pixels().map(|p| rgb_to_hsv(p.0)).collect(),
        }
    }

    /// The pixel at column `u`, row `v` (in range).
    #[inline]
    pub fn get(&self, u: u32, v: u32) -> [f32; 3] {
        self.data[(v * self.width + u) as usize]
    }
}

/// Channel-wise HSV difference `|X − B|` of two pixels (Alg. 7, line 7): the
/// hue difference is the circular distance scaled to `[0, 1]` (½ turn = 1)
/// and weighted by the smaller saturation, because hue is undefined for
/// grey pixels; saturation and value differences are absolute.
#[inline]
pub fn hsv_difference(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    let dh = (a[0] - b[0]).abs();
    let dh = 2.0 * dh.min(1.0 - dh) * a[1].min(b[1]);
    [dh, (a[1] - b[1]).abs(), (a[2] - b[2]).abs()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primaries_have_the_expected_hues() {
        let close = |a: [f32; 3], b: [f32; 3]| a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-5);
        assert!(close(rgb_to_hsv([255, 0, 0]), [0.0, 1.0, 1.0]));
        assert!(close(rgb_to_hsv([0, 255, 0]), [1.0 / 3.0, 1.0, 1.0]));
        assert!(close(rgb_to_hsv([0, 0, 255]), [2.0 / 3.0, 1.0, 1.0]));
        assert!(close(rgb_to_hsv([255, 0, 255]), [5.0 / 6.0, 1.0, 1.0]));
        assert!(close(rgb_to_hsv([0, 0, 0]), [0.0, 0.0, 0.0]));
        assert!(close(rgb_to_hsv([128, 128, 128]), [0.0, 0.0, 128.0 / 255.0]));
        // Between red and magenta (hue just below a full turn).
        let h = rgb_to_hsv([255, 0, 10]);
        assert!(h[0] > 0.99 && h[0] < 1.0, "{h:?}");
    }

    #[test]
    fn hue_difference_is_circular_and_saturation_weighted() {
        let d = hsv_difference([0.95, 1.0, 1.0], [0.05, 1.0, 1.0]);
        assert!((d[0] - 0.2).abs() < 1e-5, "{d:?}");
        let d = hsv_difference([0.0, 0.1, 1.0], [0.5, 1.0, 1.0]);
        assert!((d[0] - 0.1).abs() < 1e-5 && (d[1] - 0.9).abs() < 1e-5, "{d:?}");
    }
}
