//! Typed failures of perception (issue 6, "failures are results, not NaNs").
//!
//! Every fallible function of this crate returns [`Result`]; a failure says
//! what went wrong (which file and element, which fit had too few points, …)
//! instead of producing NaN features.

use std::path::PathBuf;

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, PerceptionError>;

/// What went wrong in perception.
#[derive(Debug, thiserror::Error)]
pub enum PerceptionError {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A PLY file is malformed or uses an unsupported feature.
    #[error("{}: PLY element `{element}`: {message}", path.display())]
    Ply {
        /// The file.
        path: PathBuf,
        /// The element (or `header`) where the problem is.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A fit needs more points than it was given.
    #[error("too few points for {what}: need at least {needed}, got {got}")]
    TooFewPoints {
        /// Which fit (`plane`, `quadric`, …).
        what: &'static str,
        /// Minimum number of points.
        needed: usize,
        /// Number of points given.
        got: usize,
    },
    /// No object was found in the scene (e.g. nothing left after removing the table).
    #[error("no object found: {reason}")]
    NoObject {
        /// Why.
        reason: String,
    },
    /// The push video shows no arm–object contact (e.g. the arm missed the
    /// object), so no effect can be measured.
    #[error("no arm–object contact detected in {frames} frames (largest jump {largest_jump:.0} pixels)")]
    NoContact {
        /// Frames searched.
        frames: usize,
        /// The largest frame-to-frame jump of the moving area seen, pixels.
        largest_jump: f64,
    },
    /// A fit did not produce a usable model (degenerate points, no consensus).
    #[error("{what} fit failed: {reason}")]
    FitFailed {
        /// Which fit.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// An argument is out of its domain (sizes disagree, non-positive bandwidth, …).
    #[error("invalid input: {0}")]
    InvalidInput(String),
}

impl PerceptionError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        PerceptionError::Io {
            path: path.into(),
            source,
        }
    }
}
