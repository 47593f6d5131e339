//! One module per subcommand.

pub mod cv;
pub mod evaluate;
pub mod learn;
pub mod perceive;
pub mod predict;
pub mod reproduce;
pub mod sim;

/// A command's failure, printed as `error: …`.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// From the learner.
    #[error(transparent)]
    Learner(#[from] afford_learner::LearnerError),
    /// From reading data.
    #[error(transparent)]
    Data(#[from] afford_experiments::DataError),
    /// From an evaluation protocol (`afford reproduce`, `afford cv`).
    #[error(transparent)]
    Experiment(#[from] afford_experiments::ExperimentError),
    /// From the simulated rig.
    #[error(transparent)]
    Sim(#[from] afford_sim::error::SimError),
    /// Writing an output file.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Arguments that do not fit together.
    #[error("{0}")]
    Usage(String),
}
