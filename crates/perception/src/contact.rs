//! Arm–object contact from video (thesis Sec. 6.2.2.2, "Detecting
//! Arm-Object Contact"): the "explosion of movement" test after Fitzpatrick.
//!
//! In every frame, inside the tracked object's window, the frame is
//! background-subtracted and thresholded (HSV, as Alg. 7), and the largest
//! connected component of the result is found; its area `A_i` is compared
//! with the running mean `m_{i−1}` of the areas over the previous
//! [`ContactParams::mean_frames`] frames. Contact is the first frame where
//! the difference is significant:
//!
//! `A_i − m_{i−1} > max(relative_jump · m_{i−1}, min_jump · (w + h)²)`,
//!
//! `w`, `h` the half-width and half-height of the object's window (pixels):
//! the floor is the area of a band `min_jump · (w + h)` pixels wide along
//! half the window's outline, about what the object's edges sweep when it
//! moves by that fraction of its size. Every length of the rule is a
//! fraction of the object's window — the floor's band and the dilation
//! radius ([`ContactParams::dilation`]) — so the areas, the mean and the
//! floor all scale with the square of the video's resolution (and of the
//! object's apparent size) and the test's outcome does not depend on
//! either. (It used to take both in pixels: a 4-pixel dilation that joins
//! a moving book's stripes at 320×240 leaves them apart at 640×480, where
//! the largest component stayed a single stripe and no contact was found.)
//! The jump `relative_jump` = 1.0 and the foreground's shadow test
//! ([`ForegroundParams`]) were chosen on the tuning set of simulated trials
//! (seeds 0 and 1 of the tuning range 0–9, realistic sensors, 320×240;
//! `crates/rig/examples/tune_perception.rs`) and are scored on the separate
//! test set (seeds from 100, both 320×240 and 640×480; `afford
//! score-perception`), crate README.
//!
//! ## The reference image
//!
//! [`Reference::PreviousFrame`] (the recommended one) subtracts the previous frame,
//! the movement *between frames* of the thesis's wording: before contact
//! only the arm moves in the object's window (a thin band along its moving
//! edges); when it pushes the object, the object's edges and texture move
//! too and the area jumps. [`Reference::Background`] subtracts the
//! pre-learned background image instead (the tracker's background), so the
//! component is the object's own mask and the jump should come when the
//! arm's blob merges with it. On the simulated Katana rig the gripper
//! overlaps the object in the Flea image from about ten frames before it
//! touches it, so the merged blob grows gradually (pepsi can: 1164 pixels
//! 10 frames before contact, 1419 at contact) and no frame's area jumps;
//! with the default thresholds that reading finds no contact (measured on
//! the can, the green tea box and the book while this module was written).
//!
//! Before labelling, the mask is dilated by [`ContactParams::dilation`]
//! times the window's `w + h` (at least one pixel) so that the thin, broken bands a slowly moving textured object
//! leaves in a frame difference (one per edge of its label's stripes, a few
//! pixels apart) join into one component; a component's area counts the
//! undilated foreground pixels. Without it the largest component of a
//! moving book is a single stripe, no larger than the band along the arm's
//! moving edge.

use image::RgbImage;

use crate::cloud::DepthImage;
use crate::error::{PerceptionError, Result};
use crate::tracking::foreground::{foreground_rgb, ForegroundParams, Rect, WindowMask};
use crate::trajectory::{ImageWindow, Trajectory};

/// What each frame is background-subtracted against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference<'a> {
    /// The previous video frame (movement between frames).
    PreviousFrame,
    /// A pre-learned background image of the video's size.
    Background(&'a RgbImage),
}

/// Settings of [`detect_contact`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// HSV thresholds of the subtraction.
    pub foreground: ForegroundParams,
    /// The window searched is the tracked window scaled by this.
    pub window_scale: f64,
    /// Dilation radius before labelling (square), as a fraction of the
    /// window's half-width plus half-height; rounded, at least one pixel.
    pub dilation: f64,
    /// The running mean is over this many previous frames (all previous
    /// frames if 0).
    pub mean_frames: usize,
    /// A jump must exceed this multiple of the running mean area…
    pub relative_jump: f64,
    /// …and this fraction of the square of the window's half-width plus
    /// half-height (a band `min_jump · (w + h)` pixels wide along `w + h`).
    pub min_jump: f64,
    /// Frames at the start that are not tested (they only feed the mean).
    pub warm_up: usize,
    /// With an RGB-D video ([`detect_contact_rgbd`]): a pixel whose depth
    /// changed by more than this (m) since the previous frame is foreground
    /// too, besides the colour test — meant for a brown box on the wooden
    /// table, which changes colour too little between frames where it
    /// moves, while its edges change depth by its height. `None` (the
    /// default): colour only. On the KUKA tuning set the depth test found
    /// contact early (the Kinect's flickering depth edges and the arm's own
    /// depth change): at 5 mm 23 of 80 trials failed and 48.8 % were within
    /// ±3 frames, at 10 mm 3 failed and 78.8 % were within, at 20 mm it
    /// changed nothing (colour only: 5 failed, 93.8 % within; crate
    /// README), so it is off.
    pub depth_change: Option<f64>,
    /// Not in the thesis: when the explosion test finds no contact, the
    /// contact is the first frame at which the tracked object has moved more
    /// than this (m) from its first tracked position
    /// ([`ContactDetection::or_motion_onset`], [`motion_onset`]) — the
    /// trackers' own estimate of when the push began, from the same sensor
    /// data. Meant for the coffee box on the KUKA rig, brown on the wooden
    /// table, whose frame differences stay below the explosion test's floor.
    /// `None`: no fallback; a video without a significant jump is a
    /// [`PerceptionError::NoContact`]. Default 1 cm, chosen on the KUKA
    /// tuning seeds 0–1 (80 trials, realistic sensors): no fallback 5
    /// failures (all the coffee box) and 93.8 % of contacts within ±3
    /// frames; 5 mm and 10 mm 0 failures and 100 %; 20 mm 0 failures and
    /// 93.8 % (crate README). 1 cm rather than 5 mm, the tie's larger
    /// margin over the Kinect tracker's jitter at rest.
    pub motion_onset: Option<f64>,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            foreground: ForegroundParams::default(),
            window_scale: 1.3,
            dilation: 0.08,
            mean_frames: 3,
            relative_jump: 1.0,
            min_jump: 0.024,
            warm_up: 2,
            depth_change: None,
            motion_onset: Some(0.01),
        }
    }
}

impl ContactParams {
    /// Checks the settings; errors name the field.
    pub fn validate(&self) -> Result<()> {
        self.foreground.validate()?;
        let bad = |f: &str, v: f64| {
            Err(PerceptionError::InvalidInput(format!(
                "ContactParams::{f} must be finite and > 0, got {v}"
            )))
        };
        if !(self.window_scale.is_finite() && self.window_scale > 0.0) {
            return bad("window_scale", self.window_scale);
        }
        if !(self.relative_jump.is_finite() && self.relative_jump > 0.0) {
            return bad("relative_jump", self.relative_jump);
        }
        if !(self.min_jump.is_finite() && self.min_jump > 0.0) {
            return bad("min_jump", self.min_jump);
        }
        if self.warm_up == 0 {
            return Err(PerceptionError::InvalidInput(
                "ContactParams::warm_up must be ≥ 1 (the mean needs a frame)".into(),
            ));
        }
        if let Some(d) = self.depth_change {
            if !(d.is_finite() && d > 0.0) {
                return bad("depth_change", d);
            }
        }
        if let Some(d) = self.motion_onset {
            if !(d.is_finite() && d > 0.0) {
                return bad("motion_onset", d);
            }
        }
        if !(self.dilation.is_finite() && (0.0..=0.5).contains(&self.dilation)) {
            return Err(PerceptionError::InvalidInput(format!(
                "ContactParams::dilation must be in [0, 0.5], got {}",
                self.dilation
            )));
        }
        Ok(())
    }
}

/// The result of [`detect_contact`].
#[derive(Clone, Debug, PartialEq)]
pub struct ContactDetection {
    /// The first frame of contact, `None` if no frame's jump was significant.
    pub contact: Option<usize>,
    /// Largest-component area `A_i` per frame (pixels).
    pub areas: Vec<usize>,
    /// The jump `A_i − m_{i−1}` per frame (0 where not tested).
    pub jumps: Vec<f64>,
}

impl ContactDetection {
    /// The contact frame, or [`PerceptionError::NoContact`] when none was
    /// detected (e.g. the arm missed the object).
    pub fn frame(&self) -> Result<usize> {
        self.contact.ok_or_else(|| PerceptionError::NoContact {
            frames: self.areas.len(),
            largest_jump: self.jumps.iter().cloned().fold(0.0, f64::max),
        })
    }

    /// The contact frame, or — when no jump was significant and `distance`
    /// is given ([`ContactParams::motion_onset`]) — the trajectory's
    /// [`motion_onset`]; [`PerceptionError::NoContact`] when neither finds
    /// one (the object never moved that far).
    pub fn or_motion_onset(&self, trajectory: &Trajectory, distance: Option<f64>) -> Result<usize> {
        match (self.contact, distance) {
            (Some(frame), _) => Ok(frame),
            (None, Some(d)) => motion_onset(trajectory, d).map_or_else(|| self.frame(), Ok),
            (None, None) => self.frame(),
        }
    }
}

/// The first frame at which the tracked position is more than `distance`
/// (m) from the first tracked frame's, `None` if it never is.
///
/// ```
/// use afford_perception::contact::motion_onset;
/// use afford_perception::trajectory::{TrackPoint, Trajectory};
///
/// let at = |frame: usize, x: f64| TrackPoint { frame, t: frame as f64 / 30.0, position: [x, 0.0, 0.03], window: None };
/// let track = Trajectory { points: vec![at(0, 0.600), at(1, 0.602), at(2, 0.609), at(3, 0.620), at(4, 0.640)] };
/// assert_eq!(motion_onset(&track, 0.01), Some(3));
/// assert_eq!(motion_onset(&track, 0.05), None);
/// ```
pub fn motion_onset(trajectory: &Trajectory, distance: f64) -> Option<usize> {
    let start = trajectory.points.first()?.position;
    trajectory
        .points
        .iter()
        .find(|p| {
            let d2: f64 = p.position.iter().zip(&start).map(|(a, b)| (a - b).powi(2)).sum();
            d2 > distance * distance
        })
        .map(|p| p.frame)
}

/// Largest 8-connected component of `mask` after a square dilation by `r`,
/// its area counted in undilated pixels (Sec. 6.2.2.2).
pub fn largest_component_area(mask: &WindowMask, r: u32) -> usize {
    let (w, h) = (mask.rect.width as usize, mask.rect.height as usize);
    let r = r as usize;
    let dilated: Vec<bool> = if r == 0 {
        mask.data.clone()
    } else {
        // Separable square dilation: rows, then columns.
        let mut rows = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                if mask.data[y * w + x] {
                    for xx in x.saturating_sub(r)..(x + r + 1).min(w) {
                        rows[y * w + xx] = true;
                    }
                }
            }
        }
        let mut out = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                if rows[y * w + x] {
                    for yy in y.saturating_sub(r)..(y + r + 1).min(h) {
                        out[yy * w + x] = true;
                    }
                }
            }
        }
        out
    };
    let mut seen = vec![false; w * h];
    let mut stack = Vec::new();
    let mut best = 0usize;
    for start in 0..w * h {
        if !dilated[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut area = 0usize;
        while let Some(i) = stack.pop() {
            area += usize::from(mask.data[i]);
            let (x, y) = (i % w, i / w);
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    let j = yy * w + xx;
                    if dilated[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        best = best.max(area);
    }
    best
}

/// The dilation radius (pixels) for a window: `fraction · (w + h)`,
/// rounded, at least one pixel (none for a zero fraction), at most 64.
fn dilation_radius(win: &ImageWindow, fraction: f64) -> u32 {
    if fraction <= 0.0 {
        return 0;
    }
    let r = (fraction * (win.half_size[0] + win.half_size[1])).round();
    if r.is_finite() {
        r.clamp(1.0, 64.0) as u32
    } else {
        1
    }
}

/// Marks the pixels of `mask`'s window whose depth differs by more than
/// `tau` between `now` and `before` (both finite and positive).
fn add_depth_change(mask: &mut WindowMask, now: &DepthImage, before: &DepthImage, tau: f32) {
    let r = mask.rect;
    let w = now.width as usize;
    for y in 0..r.height as usize {
        let row = (r.y0 as usize + y) * w + r.x0 as usize;
        for x in 0..r.width as usize {
            let (a, b) = (now.data[row + x], before.data[row + x]);
            if a > 0.0 && b > 0.0 && (a - b).abs() > tau {
                mask.data[y * r.width as usize + x] = true;
            }
        }
    }
}

/// Sec. 6.2.2.2: the first frame of arm–object contact in a video.
///
/// `windows[i]` is the object's window in frame `i` (e.g. the refined
/// windows of the colour tracker, [`TrackPoint::window`](crate::trajectory::TrackPoint::window)).
/// The frames must show the object at rest at the start. Errors name the
/// argument for mismatched sizes.
pub fn detect_contact(
    frames: &[&RgbImage],
    windows: &[ImageWindow],
    reference: Reference<'_>,
    params: &ContactParams,
) -> Result<ContactDetection> {
    detect_contact_rgbd(frames, &[], windows, reference, params)
}

/// [`detect_contact`] on an RGB-D video: `depths[i]`, registered to
/// `frames[i]` (same size), adds the pixels whose depth changed by more than
/// [`ContactParams::depth_change`] since the previous frame (both depths
/// valid) to the colour test's foreground. `depths` empty: colour only, as
/// [`detect_contact`].
pub fn detect_contact_rgbd(
    frames: &[&RgbImage],
    depths: &[&DepthImage],
    windows: &[ImageWindow],
    reference: Reference<'_>,
    params: &ContactParams,
) -> Result<ContactDetection> {
    params.validate()?;
    if !depths.is_empty() && depths.len() != frames.len() {
        return Err(PerceptionError::InvalidInput(format!(
            "{} frames but {} depth images",
            frames.len(),
            depths.len()
        )));
    }
    if frames.len() != windows.len() {
        return Err(PerceptionError::InvalidInput(format!(
            "{} frames but {} windows",
            frames.len(),
            windows.len()
        )));
    }
    let Some(first) = frames.first() else {
        return Err(PerceptionError::InvalidInput("frames: the video has no frames".into()));
    };
    let (w, h) = first.dimensions();
    if let Some((i, f)) = frames.iter().enumerate().find(|(_, f)| f.dimensions() != (w, h)) {
        return Err(PerceptionError::InvalidInput(format!(
            "frames[{i}] is {:?}, frames[0] is {w}×{h}",
            f.dimensions()
        )));
    }
    if let Some((i, d)) = depths.iter().enumerate().find(|(_, d)| (d.width, d.height) != (w, h)) {
        return Err(PerceptionError::InvalidInput(format!(
            "depths[{i}] is {}×{}, the frames are {w}×{h}",
            d.width, d.height
        )));
    }
    let depth_change = params.depth_change.filter(|_| !depths.is_empty());
    if let Reference::Background(b) = reference {
        if b.dimensions() != (w, h) {
            return Err(PerceptionError::InvalidInput(format!(
                "background is {:?}, the frames are {w}×{h}",
                b.dimensions()
            )));
        }
    }
    let n = frames.len();
    let mut areas = vec![0usize; n];
    let mut jumps = vec![0.0f64; n];
    let mut contact = None;
    // Frame 0 has no previous frame: with that reference it has no area
    // and takes no part in the mean.
    let from = usize::from(matches!(reference, Reference::PreviousFrame));
    for i in from..n {
        let win = &windows[i];
        let half = win.half_size.map(|s| s * params.window_scale);
        let rect: Option<Rect> = Rect::around(win.centre, half, w, h);
        let area = match rect {
            None => 0,
            Some(rect) => {
                let reference = match reference {
                    Reference::PreviousFrame => frames[i - 1],
                    Reference::Background(b) => b,
                };
                let mut mask = foreground_rgb(frames[i], reference, rect, &params.foreground)?;
                if let (Some(tau), Some(prev)) = (depth_change, i.checked_sub(1)) {
                    add_depth_change(&mut mask, depths[i], depths[prev], tau as f32);
                }
                largest_component_area(&mask, dilation_radius(win, params.dilation))
            }
        };
        areas[i] = area;
        if i - from >= params.warm_up && contact.is_none() {
            let first = if params.mean_frames == 0 {
                from
            } else {
                i.saturating_sub(params.mean_frames).max(from)
            };
            let mean = areas[first..i].iter().sum::<usize>() as f64 / (i - first) as f64;
            let jump = area as f64 - mean;
            jumps[i] = jump;
            let floor = params.min_jump * (win.half_size[0] + win.half_size[1]).powi(2);
            if jump > (params.relative_jump * mean).max(floor) {
                contact = Some(i);
            }
        }
    }
    Ok(ContactDetection { contact, areas, jumps })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(w: u32, h: u32, on: &[(u32, u32)]) -> WindowMask {
        let mut data = vec![false; (w * h) as usize];
        for &(x, y) in on {
            data[(y * w + x) as usize] = true;
        }
        WindowMask {
            rect: Rect::full(w, h),
            data,
        }
    }

    /// The explosion test's frame wins; without one the motion onset is the
    /// contact when asked for, and an object that never moved is no contact.
    #[test]
    fn motion_onset_is_the_fallback_only() {
        use crate::trajectory::TrackPoint;
        let at = |frame: usize, x: f64| TrackPoint {
            frame,
            t: frame as f64 / 30.0,
            position: [x, 0.0, 0.03],
            window: None,
        };
        let moving = Trajectory {
            points: (0..10)
                .map(|f| at(f, 0.6 + 0.004 * f.saturating_sub(5) as f64))
                .collect(),
        };
        let still = Trajectory {
            points: (0..10).map(|f| at(f, 0.6)).collect(),
        };
        let found = ContactDetection {
            contact: Some(4),
            areas: vec![0; 10],
            jumps: vec![0.0; 10],
        };
        let missed = ContactDetection {
            contact: None,
            ..found.clone()
        };
        assert_eq!(found.or_motion_onset(&moving, Some(0.01)).unwrap(), 4);
        assert_eq!(missed.or_motion_onset(&moving, Some(0.01)).unwrap(), 8);
        assert!(matches!(
            missed.or_motion_onset(&moving, None),
            Err(PerceptionError::NoContact { .. })
        ));
        assert!(matches!(
            missed.or_motion_onset(&still, Some(0.01)),
            Err(PerceptionError::NoContact { .. })
        ));
        let bad = ContactParams {
            motion_onset: Some(0.0),
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("motion_onset"));
    }

    #[test]
    fn dilation_joins_broken_bands() {
        let m = mask(10, 5, &[(1, 1), (3, 1), (5, 1), (9, 4)]);
        assert_eq!(largest_component_area(&m, 0), 1);
        assert_eq!(largest_component_area(&m, 1), 3);
        assert_eq!(largest_component_area(&m, 3), 4);
    }

    /// A static textured square that starts moving at frame 6, pushed by a
    /// thin bar (the arm) that slides towards it by a pixel a frame.
    #[test]
    fn detects_the_frame_the_object_starts_moving() {
        let frame = |i: u32| {
            let shift = i.saturating_sub(5);
            RgbImage::from_fn(80, 60, |x, y| {
                let ox = x as i64 - (30 + shift) as i64;
                if (0..16).contains(&ox) && (20..36).contains(&y) {
                    if (ox / 2) % 2 == 0 {
                        image::Rgb([200, 30, 30])
                    } else {
                        image::Rgb([30, 30, 200])
                    }
                } else if (x as i64 - (23 + i.min(5) + shift) as i64).abs() <= 1 && (24..32).contains(&y) {
                    image::Rgb([40, 40, 40])
                } else {
                    image::Rgb([180, 130, 80])
                }
            })
        };
        let frames: Vec<RgbImage> = (0..12).map(frame).collect();
        let refs: Vec<&RgbImage> = frames.iter().collect();
        let windows: Vec<ImageWindow> = (0..12u32)
            .map(|i| ImageWindow {
                centre: [37.5 + i.saturating_sub(5) as f64, 27.5],
                half_size: [14.0, 12.0],
            })
            .collect();
        let d = detect_contact(&refs, &windows, Reference::PreviousFrame, &ContactParams::default()).unwrap();
        assert_eq!(d.contact, Some(6), "{d:?}");
        assert_eq!(d.frame().unwrap(), 6);
        // Nothing moves: no contact, and a typed error from `frame`.
        let still = vec![&frames[0]; 12];
        let d = detect_contact(&still, &windows, Reference::PreviousFrame, &ContactParams::default()).unwrap();
        assert_eq!(d.contact, None);
        assert!(matches!(d.frame(), Err(PerceptionError::NoContact { .. })));
        assert!(detect_contact(
            &refs[..3],
            &windows,
            Reference::PreviousFrame,
            &ContactParams::default()
        )
        .is_err());
    }

    /// A box the colour of the table (the coffee box on the laminate) is
    /// pushed from frame 6 on by an arm moving 3 pixels a frame throughout:
    /// the colour difference shows only the arm, the depth difference the
    /// box's moving edges as well.
    #[test]
    fn depth_change_finds_the_contact_colour_misses() {
        let table = image::Rgb([150, 100, 60]);
        let on_box = |i: u32, x: u32, y: u32| {
            let ox = x as i64 - (45 + 3 * i.saturating_sub(5)) as i64;
            (0..16).contains(&ox) && (10..46).contains(&y)
        };
        let arm = |i: u32, x: u32, y: u32| (x as i64 - (29 + 3 * i) as i64).abs() <= 1 && (24..32).contains(&y);
        let frames: Vec<RgbImage> = (0..12)
            .map(|i| {
                RgbImage::from_fn(
                    120,
                    60,
                    |x, y| {
                        if arm(i, x, y) {
                            image::Rgb([40, 40, 40])
                        } else {
                            table
                        }
                    },
                )
            })
            .collect();
        let depths: Vec<DepthImage> = (0..12)
            .map(|i| {
                let data = (0..60u32)
                    .flat_map(|y| (0..120u32).map(move |x| (x, y)))
                    .map(|(x, y)| {
                        if arm(i, x, y) {
                            1.0
                        } else if on_box(i, x, y) {
                            1.25
                        } else {
                            1.3
                        }
                    })
                    .collect();
                DepthImage::new(120, 60, data).unwrap()
            })
            .collect();
        let refs: Vec<&RgbImage> = frames.iter().collect();
        let drefs: Vec<&DepthImage> = depths.iter().collect();
        let windows: Vec<ImageWindow> = (0..12u32)
            .map(|i| ImageWindow {
                centre: [52.5 + 3.0 * i.saturating_sub(5) as f64, 27.5],
                half_size: [22.0, 20.0],
            })
            .collect();
        let p = ContactParams {
            depth_change: Some(0.01),
            ..Default::default()
        };
        let colour = detect_contact(&refs, &windows, Reference::PreviousFrame, &p).unwrap();
        assert_eq!(colour.contact, None, "{colour:?}");
        let rgbd = detect_contact_rgbd(&refs, &drefs, &windows, Reference::PreviousFrame, &p).unwrap();
        assert_eq!(rgbd.contact, Some(6), "{rgbd:?}");
        // Turned off, the depths are ignored; of the wrong count or size, an error.
        let off = ContactParams {
            depth_change: None,
            ..p
        };
        let d = detect_contact_rgbd(&refs, &drefs, &windows, Reference::PreviousFrame, &off).unwrap();
        assert_eq!(d, colour);
        assert!(detect_contact_rgbd(&refs, &drefs[..3], &windows, Reference::PreviousFrame, &p).is_err());
        let small = DepthImage::new(2, 2, vec![1.0; 4]).unwrap();
        let mut wrong = drefs.clone();
        wrong[4] = &small;
        let e = detect_contact_rgbd(&refs, &wrong, &windows, Reference::PreviousFrame, &p).unwrap_err();
        assert!(e.to_string().contains("depths[4]"), "{e}");
        let bad = ContactParams {
            depth_change: Some(-1.0),
            ..p
        };
        assert!(detect_contact_rgbd(&refs, &drefs, &windows, Reference::PreviousFrame, &bad).is_err());
    }
}
