//! # afford-experiments
//!
//! The evaluation layer:
//!
//! - [`table`], [`split`]: a user's data views from CSV, hold-out splits;
//! - [`dataset`]: labelled datasets — the five UCI sets of Sec. 7.1.1
//!   (embedded), the Bojer et al. simulated set SIM, any labelled CSV;
//! - [`cv`]: repeated stratified k-fold cross-validation and min–max
//!   scaling fitted on the training folds only;
//! - [`protocol`]: the learners of Table 7.2 behind [`protocol::OnlineClassifier`],
//!   the four regimes of Sec. 7.1.3, and the parallel, seeded evaluation;
//! - [`online`]: the online evaluation of self-supervised learners on
//!   dual-view data (Sec. 7.2): the learner grid, class-discovery and
//!   class-prediction curves, Figs. 7.4–7.14 and the findings checked;
//! - [`svm`]: the RBF-kernel SVM baseline of Table 7.3 (linfa-svm) with an
//!   inner grid search;
//! - [`reference`](mod@reference): the thesis's Tables 7.2 and 7.3 as reference data;
//! - [`reproduce`]: running and writing Tables 7.2/7.3 and Figure 7.1
//!   ([`plot`]).
//!
//! ```
//! use afford_experiments::protocol::{evaluate, LearnerKind, Protocol, Regime};
//! use afford_experiments::Dataset;
//! let regime = Regime { trials: 1, ..Regime::by_id("means-1").unwrap() };
//! let cells = evaluate(&Dataset::iris(), &[LearnerKind::Lvq1], &regime, &Protocol::default(),
//!                      &indicatif::ProgressBar::hidden()).unwrap();
//! assert!(cells[0].mean > 0.85);
//! ```

#![warn(missing_docs)]

pub mod cv;
pub mod dataset;
pub mod error;
pub mod online;
pub mod plot;
pub mod protocol;
pub mod reference;
pub mod reproduce;
pub mod split;
pub mod svm;
pub mod table;

pub use dataset::Dataset;
pub use error::ExperimentError;
pub use table::{ColumnSelection, DataError, Table};
