//! A recorded push trial in memory: the same sensor data as the `sensors/`
//! part of a trial folder ([`crate::trial_folder`]), handed over directly by
//! a camera driver or an online rig instead of being read from disk.
//!
//! [`crate::perceive::perceive_recording`] perceives one;
//! [`TrialFolder::load`] reads a trial folder into one, so a trial perceived
//! from disk and the same trial handed over in memory give the same
//! features, provided the in-memory images carry what the files would: 8-bit
//! colour or intensity, and depth in whole millimetres with NaN where the
//! sensor measured nothing ([`crate::trial_folder::depth_from_millimetres`]).

use image::RgbImage;

use crate::cloud::DepthImage;
use crate::error::{PerceptionError, Result};
use crate::trial_folder::{Camera, Still, TrialFolder};

/// One video frame with its images.
#[derive(Debug, Clone)]
pub struct RecordedFrame {
    /// Frame index.
    pub index: usize,
    /// Seconds since the trial started.
    pub t: f64,
    /// 8-bit RGB image, if the video camera records colour.
    pub colour: Option<RgbImage>,
    /// Depth in metres (NaN = missing), if the video camera measures depth.
    pub depth: Option<DepthImage>,
}

/// The push video: its camera (at the video resolution) and its frames in order.
#[derive(Debug, Clone)]
pub struct Video {
    /// The video camera, named `video_<camera>` as in a trial folder.
    pub camera: Camera,
    /// Frames in time order.
    pub frames: Vec<RecordedFrame>,
}

/// The sensor data of one push trial.
#[derive(Debug, Clone)]
pub struct Recording {
    /// A name for messages (a trial folder's path, or a campaign's trial id).
    pub name: String,
    /// The empty scene before the object was placed (the tracker's background).
    pub background: Vec<Still>,
    /// Still cameras before the push.
    pub before: Vec<Still>,
    /// Still cameras after the object came to rest.
    pub after: Vec<Still>,
    /// The push video, if recorded.
    pub video: Option<Video>,
}

/// Which stage of the trial a still belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The empty table (`background/`).
    Background,
    /// Before the push (`before/`).
    Before,
    /// After the object came to rest (`after/`).
    After,
}

impl Stage {
    /// The folder name of the stage in a trial folder.
    pub fn as_str(self) -> &'static str {
        match self {
            Stage::Background => "background",
            Stage::Before => "before",
            Stage::After => "after",
        }
    }
}

impl Recording {
    /// The stills of `stage`.
    pub fn stills(&self, stage: Stage) -> &[Still] {
        match stage {
            Stage::Background => &self.background,
            Stage::Before => &self.before,
            Stage::After => &self.after,
        }
    }

    /// Camera `camera`'s still of `stage`; an error naming what was recorded otherwise.
    pub fn still(&self, stage: Stage, camera: &str) -> Result<&Still> {
        let stills = self.stills(stage);
        stills.iter().find(|s| s.camera.name == camera).ok_or_else(|| {
            let names: Vec<&str> = stills.iter().map(|s| s.camera.name.as_str()).collect();
            PerceptionError::InvalidInput(format!(
                "{}: no {} images of camera `{camera}` (recorded: {})",
                self.name,
                stage.as_str(),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ))
        })
    }
}

impl TrialFolder {
    /// Reads every still and video frame of the folder into memory.
    pub fn load(&self) -> Result<Recording> {
        let stage = |s: Stage| -> Result<Vec<Still>> {
            if !self.root().join("sensors").join(s.as_str()).is_dir() {
                return Ok(Vec::new());
            }
            self.still_cameras(s.as_str())?
                .iter()
                .map(|n| self.still(s.as_str(), n))
                .collect()
        };
        let video = match self.video()? {
            None => None,
            Some((camera, frames)) => {
                let frames = frames
                    .into_iter()
                    .map(|f| {
                        Ok(RecordedFrame {
                            index: f.index,
                            t: f.t,
                            colour: f.colour.as_deref().map(crate::trial_folder::read_colour).transpose()?,
                            depth: f.depth.as_deref().map(crate::trial_folder::read_depth).transpose()?,
                        })
                    })
                    .collect::<Result<Vec<_>>>()?;
                Some(Video { camera, frames })
            }
        };
        Ok(Recording {
            name: self.root().display().to_string(),
            background: stage(Stage::Background)?,
            before: stage(Stage::Before)?,
            after: stage(Stage::After)?,
            video,
        })
    }
}
