//! # afford-learner
//!
//! The online self-supervised multi-view learner of B. Ridge, *Learning
//! Basic Object Affordances in a Robotic System* (PhD thesis, University of
//! Ljubljana, 2014), Chapter 4. A robot sees an object (the **input view**,
//! e.g. shape features) and then the effect of pushing it (the **output
//! view**, e.g. motion features). The learner hyper-clusters each view with
//! a codebook of prototypes on a self-organizing map, links the two with a
//! Hebbian co-occurrence map, discovers classes of effects by
//! meta-clustering the output codebook, and learns to predict them from the
//! input view with learning vector quantization driven by cross-view
//! probabilities instead of labels. It learns one sample at a time and
//! keeps no samples.
//!
//! ## Example: the three-class dual-view data of Sec. 7.2.1.1
//!
//! ```
//! use afford_learner::prelude::*;
//!
//! let data = three_class_dual_view(1);
//! let epochs = 100;
//! let planned = (epochs * data.len()) as u64;
//! // The thesis's long regime (Sec. 7.2.3.1): SOM, then self-supervised
//! // LVQ1 after a tenth of the run; output-view relevance (Sec. 5.3.2.1)
//! // refreshed every epoch, which docs/kstar.md shows class discovery needs.
//! let mut params = LearnerParams::thesis(LearnerKind::SsLvq, 13, 13, planned)
//!     .with_switch(PhaseSwitch::AtFraction { fraction: 0.1, planned })
//!     .with_output_relevance(data.len() as u64);
//! // Scale each view to [0, 1] from its observed range (Alg. 1, step 1).
//! params.input.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.inputs).unwrap());
//! params.output.scaling = Scaling::MinMax(MinMaxScaler::fit(&data.outputs).unwrap());
//! params.seed = 7;
//! let mut learner = SelfSupervisedLearner::new(params).unwrap();
//! assert_eq!(learner.to_string(), "(SOM → LVQ1) ⇔ SOM");
//!
//! for _ in 0..epochs {
//!     for i in 0..data.len() {
//!         learner.partial_fit(&data.inputs[i], &data.outputs[i]).unwrap();
//!     }
//! }
//! let classifier = learner.classifier(ClassifierParams::default()).unwrap();
//! assert_eq!(classifier.k_star(), 3);
//! let scores = score(&classifier, &data.outputs, &data.labels, &data.inputs, &data.outputs, &data.labels).unwrap();
//! assert!(scores.prediction > 0.8, "{scores:?}");
//! let p = classifier.predict(&data.inputs[0]).unwrap();
//! assert!(p.class.is_some() && !p.bmu_culled);
//! ```
//!
//! ## Map of the crate
//!
//! | module | thesis |
//! | --- | --- |
//! | [`scaling`] | normalisation (Alg. 1 step 1, Sec. 4.1.3.2) |
//! | [`lattice`], [`codebook`] | codebooks, Eqs. 4.2–4.6 |
//! | [`neighbourhood`], [`schedule`], [`som`] | SOM, Eqs. 4.7–4.10 |
//! | [`activation`] | Eqs. 4.11–4.15 |
//! | [`hebbian`] | Eqs. 4.20–4.23, 4.55 |
//! | [`meta`] | meta-clustering, Eqs. 4.24–4.32 |
//! | [`classify`], [`discovery`] | Eqs. 4.33–4.37, Algorithms 3 and 4; Sec. 5.3.2.1 for class discovery |
//! | [`frc`] | relevance at classification time (FRC, Sec. 5.3.2) |
//! | [`lvq`] | LVQ1 and GLVQ, Eqs. 4.41–4.46 |
//! | [`self_supervised`], [`learner`] | Eqs. 4.47–4.53, Appendix A, Algorithm 5 |
//! | [`relevance`] | the seam for Chapter 5's relevance rules |
//! | [`evaluation`] | class discovery and prediction, Sec. 7.2.2 |
//! | [`persist`] | saving and loading |
//! | [`synthetic`] | the data of Sec. 7.2.1.1 |
//!
//! `docs/learner.md` in the repository maps every public item to its
//! equation or algorithm step.

#![warn(missing_docs)]

pub mod activation;
pub mod classify;
pub mod codebook;
pub mod discovery;
pub mod error;
pub mod evaluation;
pub mod frc;
pub mod hebbian;
pub mod lattice;
pub mod learner;
pub mod lvq;
pub mod meta;
pub mod neighbourhood;
pub mod persist;
pub mod relevance;
pub mod scaling;
pub mod schedule;
pub mod self_supervised;
pub mod som;
pub mod synthetic;
pub mod view;

pub use error::{LearnerError, Result};

/// The types most programs need.
pub mod prelude {
    pub use crate::classify::{
        ClassifierParams, ClusterOn, ClusterWeights, CrossViewClassifier, OutputFeatures, Prediction,
    };
    pub use crate::error::{LearnerError, Result};
    pub use crate::evaluation::{score, Scores};
    pub use crate::learner::{
        InputRule, LearnerKind, LearnerParams, OutputRelevanceSchedule, Phase, PhaseSwitch, SelfSupervisedLearner,
    };
    pub use crate::scaling::{MinMaxScaler, OnlineScaler, Scaler};
    pub use crate::schedule::Schedule;
    pub use crate::synthetic::{three_class_dual_view, DualViewData};
    pub use crate::view::{Scaling, ViewParams};
}

/// The workspace README's Rust examples, run as doctests so that they keep
/// compiling and running as written.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;
