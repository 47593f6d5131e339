//! # afford-relevance
//!
//! Feature relevance determination for prototype-based learners, after
//! Chapter 5 of B. Ridge's thesis (2014). Everything here is generic over
//! plain prototype matrices (row-major `M × n` slices) with class labels or
//! weights, so it serves any LVQ-style learner.
//!
//! - [`seam`]: the [`seam::RelevanceRule`] trait through which a rule
//!   adapts a learner's metric during training.
//! - [`rlvq`], [`grlvq`]: RLVQ (Eq. 5.1) and GRLVQ (Eqs. 5.2–5.3).
//! - [`fc1`], [`fc2`]: the thesis's Fisher-criterion rules FC1
//!   (Eqs. 5.7–5.13, and at classification time, Sec. 5.3.2) and FC2
//!   (Eqs. 5.14–5.24, supervised and self-supervised).
//! - [`any`]: one enum over all rules, for code that picks a rule at run time.
//! - [`srng`]: supervised relevance neural gas (Hammer, Strickert &
//!   Villmann, 2005), a complete online learner used as a baseline.
//! - [`fisher`]: the Fisher criterion score over weighted class prototypes
//!   (FC1, Eqs. 5.9–5.12) and its normalisation into relevance weights.
//! - [`output_view`]: relevance of output-view features for class
//!   discovery from histogram partitions (Sec. 5.3.2.1).
//! - [`staged`]: staged relevance determination (Sec. 7.4.2).
//!
//! See `docs/relevance.md` for the equations and the readings taken.

#![warn(missing_docs)]

pub mod any;
pub mod fc1;
pub mod fc2;
pub mod fisher;
pub mod grlvq;
pub mod output_view;
pub mod rlvq;
pub mod seam;
pub mod srng;
pub mod staged;
pub(crate) mod util;

#[cfg(test)]
pub(crate) mod testing;
