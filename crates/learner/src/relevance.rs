//! The seam through which feature-relevance rules (Chapter 5) adapt the
//! input metric's `λ` (Eq. 4.3) during LVQ-style training. The trait and
//! its context live in `afford-relevance` (so that the rules, which know
//! nothing of the learner, can implement it); they are re-exported here.
//!
//! At classification time `λ` can simply be replaced
//! ([`crate::classify::CrossViewClassifier::set_input_relevances`]).

pub use afford_relevance::seam::{apply_update, Judge, LvqEvent, NoRelevance, RelevanceContext, RelevanceRule};
