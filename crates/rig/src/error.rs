//! What can go wrong in a campaign.

use thiserror::Error;

/// Errors of the rig: each names the file, line, option or trial concerned.
#[derive(Debug, Error)]
pub enum RigError {
    /// The simulator refused a scene, object, pose or push.
    #[error(transparent)]
    Sim(#[from] afford_sim::SimError),
    /// Perception failed outside a trial (a trial's own failure is logged, not raised).
    #[error(transparent)]
    Perception(#[from] afford_perception::PerceptionError),
    /// The learner refused a setting or a sample.
    #[error(transparent)]
    Learner(#[from] afford_learner::LearnerError),
    /// An evaluation or data error.
    #[error(transparent)]
    Experiments(#[from] afford_experiments::ExperimentError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A campaign log line that cannot be read (not a torn last line).
    #[error("{path}:{line}: {message}")]
    Log {
        /// The log file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A bad setting: the message names the option or scene field.
    #[error("{0}")]
    Usage(String),
}

impl RigError {
    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> RigError {
        RigError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

/// The rig's result type.
pub type Result<T> = std::result::Result<T, RigError>;
