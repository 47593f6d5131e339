//! Per-pixel colour codes of one video frame, computed lazily: the HSV bin
//! of a foreground pixel, or the background bin where background
//! subtraction (Alg. 7, line 7) explains the pixel.

use image::RgbImage;

use super::foreground::{ForegroundParams, Rect};
use super::histogram::ColourBins;
use super::hsv::{rgb_to_hsv, HsvImage};

const UNSET: u8 = u8::MAX;

/// Lazily coded frame (codes are bins of [`ColourBins`], `< 255`).
pub(crate) struct FrameCodes<'a> {
    frame: &'a RgbImage,
    background: &'a HsvImage,
    bins: ColourBins,
    foreground: ForegroundParams,
    background_bin: u8,
    codes: Vec<u8>,
}

impl<'a> FrameCodes<'a> {
    /// `frame` and `background` have the same size; `bins.len() < 255`.
    pub(crate) fn new(frame: &'a RgbImage, background: &'a HsvImage, bins: ColourBins, fg: &ForegroundParams) -> Self {
        FrameCodes {
            frame,
            background,
            bins,
            foreground: *fg,
            background_bin: bins.background() as u8,
            codes: vec![UNSET; frame.width() as usize * frame.height() as usize],
        }
    }

    /// Starts over on another frame of the same size.
    pub(crate) fn reset(&mut self, frame: &'a RgbImage) {
        self.frame = frame;
        self.codes.fill(UNSET);
    }

    pub(crate) fn width(&self) -> u32 {
        self.frame.width()
    }

    pub(crate) fn height(&self) -> u32 {
        self.frame.height()
    }

    pub(crate) fn background_bin(&self) -> u8 {
        self.background_bin
    }

    /// The code of pixel `(u, v)`, inside the image.
    #[inline]
    pub(crate) fn code(&mut self, u: u32, v: u32) -> u8 {
        let i = (v * self.frame.width() + u) as usize;
        let c = self.codes[i];
        if c != UNSET {
            return c;
        }
        let raw = self.frame.as_raw();
        let hsv = rgb_to_hsv([raw[3 * i], raw[3 * i + 1], raw[3 * i + 2]]);
        let c = if self.foreground.is_foreground(hsv, self.background.data[i]) {
            self.bins.bin(hsv) as u8
        } else {
            self.background_bin
        };
        self.codes[i] = c;
        c
    }

    /// The code at signed coordinates; `None` outside the image.
    #[inline]
    pub(crate) fn code_at(&mut self, u: i64, v: i64) -> Option<u8> {
        (u >= 0 && v >= 0 && u < self.width() as i64 && v < self.height() as i64).then(|| self.code(u as u32, v as u32))
    }

    /// Codes every pixel of `rect` (inside the image) row by row.
    pub(crate) fn fill(&mut self, rect: Rect) {
        for v in rect.y0..rect.y0 + rect.height {
            for u in rect.x0..rect.x0 + rect.width {
                self.code(u, v);
            }
        }
    }
}
