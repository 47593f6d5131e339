//! # afford-experiments
//!
//! The evaluation layer: loading a user's data views from CSV
//! ([`table`]), splitting them for held-out scoring ([`split`]), labelled
//! datasets ([`dataset`]: the UCI sets and SIM of Sec. 7.1.1), repeated
//! stratified cross-validation ([`cv`]) and the supervised relevance
//! protocol of Sec. 7.1 ([`protocol`]).

#![warn(missing_docs)]

pub mod cv;
pub mod dataset;
pub mod error;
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
