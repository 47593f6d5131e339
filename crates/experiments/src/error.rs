//! The evaluation layer's error type.

use thiserror::Error;

use crate::table::DataError;

/// What can go wrong loading data or running an evaluation protocol.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// Reading or selecting data from a CSV file.
    #[error(transparent)]
    Data(#[from] DataError),
    /// From a learner (bad parameters, bad samples).
    #[error(transparent)]
    Learner(#[from] afford_learner::LearnerError),
    /// A class has too few samples for the requested stratified cross-validation.
    #[error(
        "class `{class}` has {count} sample(s); stratified {folds}-fold cross-validation needs at least {folds} \
         samples in every class (lower the number of folds, or merge or drop the class)"
    )]
    TooFewSamples {
        /// The class's name.
        class: String,
        /// How many samples it has.
        count: usize,
        /// The number of folds asked for.
        folds: usize,
    },
    /// A dataset that cannot be used (empty, ragged, a single class…).
    #[error("dataset `{dataset}`: {message}")]
    BadDataset {
        /// The dataset's name.
        dataset: String,
        /// What is wrong.
        message: String,
    },
    /// A learning rate or the phase switch of [`crate::online::Rates`]
    /// outside its domain, named by its field (a command line maps the
    /// field to its flag).
    #[error("{field} = {value}: must be {range}")]
    BadRate {
        /// The field: `switch`, `alpha`, `supervised alpha` or `beta`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Its domain, e.g. `in (0, 1)`.
        range: &'static str,
    },
    /// An unknown name (dataset, learner, regime) or an out-of-range option.
    #[error("{0}")]
    Usage(String),
    /// The SVM baseline failed.
    #[error("SVM: {0}")]
    Svm(String),
    /// Writing a result file.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, ExperimentError>;
