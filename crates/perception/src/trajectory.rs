//! An object's tracked trajectory: what the trackers of Sec. 6.2.2.1 produce
//! and the motion and appearance features of Secs. 6.2.2.3 and 6.2.2.5 consume.

/// An axis-aligned image window, in pixels (centre and half-size).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageWindow {
    /// Centre column and row, pixels.
    pub centre: [f64; 2],
    /// Half-width and half-height, pixels.
    pub half_size: [f64; 2],
}

/// One tracked frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackPoint {
    /// Index of the video frame.
    pub frame: usize,
    /// Time of the frame, seconds since the trial started.
    pub t: f64,
    /// Estimated object centroid in the table frame (world, metres, z up).
    pub position: [f64; 3],
    /// Where the object is in the image (the refined window of Alg. 7 for
    /// colour video), if the tracker works in the image.
    pub window: Option<ImageWindow>,
}

/// The tracked object over a video, frames in increasing time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// One point per tracked frame.
    pub points: Vec<TrackPoint>,
}

impl Trajectory {
    /// Number of tracked frames.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether no frame was tracked.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The frames from index `from` on (e.g. from the detected contact).
    pub fn since_frame(&self, from: usize) -> Trajectory {
        Trajectory {
            points: self.points.iter().filter(|p| p.frame >= from).copied().collect(),
        }
    }
}
