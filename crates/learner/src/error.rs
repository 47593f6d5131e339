//! The learner's typed error.

use thiserror::Error;

/// Everything that can go wrong when building, training, querying, saving or
/// loading a learner. No user input makes the crate panic: it returns one of
/// these instead.
#[derive(Debug, Error)]
pub enum LearnerError {
    /// A parameter is outside its allowed range. Raised when a learner (or a
    /// component) is built, before any sample is seen.
    #[error("invalid parameter `{name}` = {value}: {allowed}")]
    InvalidParameter {
        /// The parameter's name as it appears in the parameter struct
        /// (dotted for nested fields, e.g. `input.rows`).
        name: String,
        /// The rejected value, printed.
        value: String,
        /// What would have been accepted.
        allowed: String,
    },
    /// A sample (or prototype, or relevance vector) has the wrong length.
    #[error("{what} has {got} features, expected {expected}")]
    DimensionMismatch {
        /// What was checked, e.g. "input-view sample".
        what: String,
        /// The expected length.
        expected: usize,
        /// The length received.
        got: usize,
    },
    /// Every feature of a sample is missing (NaN): it carries no information.
    #[error("{what} has no known feature (all {len} values are NaN)")]
    AllMissing {
        /// What was checked, e.g. "output-view sample".
        what: String,
        /// The sample's length.
        len: usize,
    },
    /// A value that must be finite (or NaN, meaning missing) is infinite.
    #[error("{what}: feature {index} is infinite")]
    NonFinite {
        /// What was checked.
        what: String,
        /// The offending feature's index.
        index: usize,
    },
    /// An operation needs data it was not given (for example fitting a scaler
    /// on no samples, or class means for a class without samples).
    #[error("{0}")]
    InsufficientData(String),
    /// A saved learner could not be read.
    #[error("cannot load learner: {0}")]
    Load(String),
    /// A learner could not be written.
    #[error("cannot save learner: {0}")]
    Save(String),
}

/// Shorthand for results in this crate.
pub type Result<T, E = LearnerError> = std::result::Result<T, E>;

impl LearnerError {
    /// Builds an [`LearnerError::InvalidParameter`].
    pub fn invalid(name: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        LearnerError::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}
