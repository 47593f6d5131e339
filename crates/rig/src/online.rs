//! The learner of a campaign and the scorer beside it.
//!
//! [`OnlineLearner`] holds the self-supervised learner and sees only what
//! perception gave: it predicts a trial's affordance class from the object
//! features before the push, and learns from the (object, effect) pair
//! after it. [`Scorer`] holds the ground truth of the trials learned so far
//! and matches the learner's classes to labels as Sec. 7.2.2 does (each
//! class takes the label most frequent among the earlier trials whose
//! effect fell into it). The learner has no access to the scorer.

use afford_experiments::cv::derive_seed;
use afford_experiments::online::GridLearner;
use afford_experiments::table::{ColumnSelection, Table};
use afford_learner::classify::{ClassifierParams, CrossViewClassifier};
use afford_learner::prelude::*;
use afford_learner::schedule::Schedule;
use afford_relevance::any::AnyRule;

use crate::error::{Result, RigError};
use crate::log::PredictionRecord;
use crate::plan::CampaignSpec;

/// Resolves a feature selection (`O1a..O9a,O3b`) against the names perception gives.
pub fn select(names: &[String], selection: &str, what: &str) -> Result<Vec<usize>> {
    // The CSV reader wants a data row under the header; its cells are never read.
    let header = format!("{}\n{}\n", names.join(","), vec!["0"; names.len()].join(","));
    let table = Table::from_reader(header.as_bytes(), format!("the {what} features"))
        .map_err(|e| RigError::Usage(e.to_string()))?;
    table
        .columns(&ColumnSelection(selection.to_string()))
        .map_err(|e| RigError::Usage(format!("{what} view `{selection}`: {e}")))
}

fn pick(v: &[f64], cols: &[usize]) -> Vec<f64> {
    cols.iter().map(|&i| v[i]).collect()
}

/// The campaign's learner: predicts before a push, learns after it.
#[derive(Debug, Clone)]
pub struct OnlineLearner {
    learner: SelfSupervisedLearner<AnyRule>,
    input: Vec<usize>,
    output: Vec<usize>,
    frc: bool,
}

impl OnlineLearner {
    /// A fresh learner for `spec`, its views selected from the feature names.
    /// Features are scaled online (running mean and s.d., no look-ahead):
    /// a robot learning from its first push has no data to fit a range on.
    pub fn new(spec: &CampaignSpec, object_names: &[String], effect_names: &[String]) -> Result<OnlineLearner> {
        let input = select(object_names, &spec.input, "input (object)")?;
        let output = select(effect_names, &spec.output, "output (effect)")?;
        let (kind, relevance) = match GridLearner::parse(&spec.learner) {
            Ok(GridLearner::SelfSupervised { kind, relevance }) => (kind, relevance),
            _ => {
                let known: Vec<String> = GridLearner::SELF_SUPERVISED.iter().map(|l| l.short_name()).collect();
                return Err(RigError::Usage(format!(
                    "learner `{}`: a campaign learns with a self-supervised learner: {}",
                    spec.learner,
                    known.join(", ")
                )));
            }
        };
        let planned = spec.len().max(2) as u64;
        let mut p = LearnerParams::thesis(kind, input.len(), output.len(), planned);
        if kind != LearnerKind::SomSom {
            p = p.with_switch(PhaseSwitch::AtFraction {
                fraction: spec.switch,
                planned,
            });
        }
        p.first_phase.alpha = Schedule::Constant(spec.alpha);
        if let Some((_, second)) = p.second_phase.as_mut() {
            second.alpha = Schedule::Constant(spec.alpha);
        }
        p.output_alpha = Schedule::Constant(spec.alpha);
        for (view, cols, names) in [
            (&mut p.input, &input, object_names),
            (&mut p.output, &output, effect_names),
        ] {
            view.rows = spec.lattice[0];
            view.cols = spec.lattice[1];
            view.names = cols.iter().map(|&i| names[i].clone()).collect();
            view.scaling = Scaling::Online { width: 2.0 };
        }
        p.seed = derive_seed(spec.seed, &[3]);
        let rule = relevance.rule(0.1, spec.lattice[0] * spec.lattice[1], input.len());
        Ok(OnlineLearner {
            learner: SelfSupervisedLearner::with_relevance(p, rule)?,
            input,
            output,
            frc: spec.frc,
        })
    }

    /// A saved learner (`afford learn`'s or a campaign's `model.json`), its
    /// views selected by the names it was trained on.
    pub fn load(
        path: &std::path::Path,
        frc: bool,
        object_names: &[String],
        effect_names: &[String],
    ) -> Result<OnlineLearner> {
        let learner = SelfSupervisedLearner::<AnyRule>::load(path)?;
        let find = |want: &[String], have: &[String], what: &str| -> Result<Vec<usize>> {
            want.iter()
                .map(|n| {
                    have.iter().position(|h| h == n).ok_or_else(|| {
                        RigError::Usage(format!(
                            "{}: the model's {what} feature `{n}` is not one this rig perceives ({})",
                            path.display(),
                            have.join(", ")
                        ))
                    })
                })
                .collect()
        };
        let p = learner.params();
        let input = find(&p.input.names, object_names, "input")?;
        let output = find(&p.output.names, effect_names, "output")?;
        Ok(OnlineLearner {
            learner,
            input,
            output,
            frc,
        })
    }

    /// The learner.
    pub fn learner(&self) -> &SelfSupervisedLearner<AnyRule> {
        &self.learner
    }

    /// The input features of a full object-feature vector.
    pub fn input_of(&self, object: &[f64]) -> Vec<f64> {
        pick(object, &self.input)
    }

    /// The output features of a full effect-feature vector.
    pub fn output_of(&self, effect: &[f64]) -> Vec<f64> {
        pick(effect, &self.output)
    }

    /// The classifier of the learner as it is now (with FRC if asked), or
    /// `None` while it cannot classify yet (too few samples to meta-cluster).
    pub fn classifier(&self) -> Option<CrossViewClassifier> {
        if self.learner.step() == 0 {
            return None;
        }
        let mut c = self.learner.classifier(ClassifierParams::default()).ok()?;
        if self.frc {
            let lambda = afford_learner::frc::frc_relevances(&c);
            let mut with = c.clone();
            if lambda.iter().all(|l| l.is_finite()) && with.set_input_relevances(&lambda).is_ok() {
                c = with;
            }
        }
        Some(c)
    }

    /// Algorithm 4 on the object features of a trial, before the push.
    pub fn predict(&self, c: &CrossViewClassifier, object: &[f64]) -> Result<PredictionRecord> {
        let p = c.predict(&self.input_of(object))?;
        Ok(PredictionRecord {
            class: p.class,
            posteriors: p.posteriors,
            k_star: c.k_star(),
            effect_class: None,
            matched_label: None,
            correct: false,
            correct_strict: false,
        })
    }

    /// One online update with a trial's (object, effect) pair.
    pub fn learn(&mut self, object: &[f64], effect: &[f64]) -> Result<()> {
        let (x, y) = (self.input_of(object), self.output_of(effect));
        self.learner.partial_fit(&x, &y)?;
        Ok(())
    }

    /// Saves the learner (atomically: a temporary file renamed over `path`).
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        let tmp = path.with_extension("json.tmp");
        self.learner.save(&tmp)?;
        std::fs::rename(&tmp, path).map_err(|e| RigError::io(path, e))
    }
}

/// Ground truth of the trials learned so far, for matching classes to labels.
#[derive(Debug, Clone, Default)]
pub struct Scorer {
    outputs: Vec<Vec<f64>>,
    classes: Vec<usize>,
}

impl Scorer {
    /// Remembers a learned trial's output features and true class.
    pub fn add(&mut self, output: Vec<f64>, class: usize) {
        self.outputs.push(output);
        self.classes.push(class);
    }

    /// Trials remembered.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// Whether none is.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// The label index each of `c`'s classes is matched to (Sec. 7.2.2).
    pub fn match_classes(&self, c: &CrossViewClassifier) -> Result<Vec<Option<usize>>> {
        if self.outputs.is_empty() {
            return Ok(vec![None; c.k_star()]);
        }
        Ok(afford_learner::evaluation::label_clusters(
            c,
            &self.outputs,
            &self.classes,
        )?)
    }
}
