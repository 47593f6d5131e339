//! One type over every training-time rule, for code that chooses the rule
//! at run time (e.g. the learners of Table 7.2 by name).

use serde::{Deserialize, Serialize};

use crate::fc1::Fc1;
use crate::fc2::Fc2;
use crate::grlvq::Grlvq;
use crate::rlvq::Rlvq;
use crate::seam::{RelevanceContext, RelevanceRule};

/// Any of this crate's training-time relevance rules.
///
/// ```
/// use afford_relevance::any::AnyRule;
/// use afford_relevance::rlvq::Rlvq;
/// use afford_relevance::seam::RelevanceRule;
/// let rules = [AnyRule::None, AnyRule::Rlvq(Rlvq { beta: 0.1 })];
/// assert_eq!(rules.map(|r| r.name("LVQ1")), ["LVQ1".to_string(), "RLVQ1".to_string()]);
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub enum AnyRule {
    /// `λ` stays as it is.
    #[default]
    None,
    /// RLVQ, Eq. 5.1.
    Rlvq(Rlvq),
    /// GRLVQ, Eqs. 5.2–5.3.
    Grlvq(Grlvq),
    /// FC1, Eqs. 5.7–5.13.
    Fc1(Fc1),
    /// FC2, Eqs. 5.14–5.24.
    Fc2(Fc2),
}

impl RelevanceRule for AnyRule {
    fn name(&self, base: &str) -> String {
        match self {
            AnyRule::None => base.to_string(),
            AnyRule::Rlvq(r) => r.name(base),
            AnyRule::Grlvq(r) => r.name(base),
            AnyRule::Fc1(r) => r.name(base),
            AnyRule::Fc2(r) => r.name(base),
        }
    }

    fn adapts(&self) -> bool {
        !matches!(self, AnyRule::None)
    }

    fn check(&self) -> Result<(), String> {
        match self {
            AnyRule::None => Ok(()),
            AnyRule::Rlvq(r) => r.check(),
            AnyRule::Grlvq(r) => r.check(),
            AnyRule::Fc1(r) => r.check(),
            AnyRule::Fc2(r) => r.check(),
        }
    }

    fn update(&mut self, ctx: &RelevanceContext<'_>, lambda: &mut [f64]) -> bool {
        match self {
            AnyRule::None => false,
            AnyRule::Rlvq(r) => r.update(ctx, lambda),
            AnyRule::Grlvq(r) => r.update(ctx, lambda),
            AnyRule::Fc1(r) => r.update(ctx, lambda),
            AnyRule::Fc2(r) => r.update(ctx, lambda),
        }
    }
}

impl From<Rlvq> for AnyRule {
    fn from(r: Rlvq) -> Self {
        AnyRule::Rlvq(r)
    }
}

impl From<Grlvq> for AnyRule {
    fn from(r: Grlvq) -> Self {
        AnyRule::Grlvq(r)
    }
}

impl From<Fc1> for AnyRule {
    fn from(r: Fc1) -> Self {
        AnyRule::Fc1(r)
    }
}

impl From<Fc2> for AnyRule {
    fn from(r: Fc2) -> Self {
        AnyRule::Fc2(r)
    }
}
