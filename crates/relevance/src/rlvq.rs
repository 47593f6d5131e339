//! RLVQ (Bojer et al., 2001; thesis Sec. 5.1.1, Eq. 5.1): a Hebbian
//! adjustment of the metric weights alongside each LVQ1 update.

use serde::{Deserialize, Serialize};

use crate::seam::{LvqEvent, RelevanceContext, RelevanceRule};

/// RLVQ's relevance update, Eq. 5.1: for the winning prototype `w^j`,
///
/// ```text
/// λ_l := λ_l − β (x_l − w^j_l)²   if w^j classifies x correctly,
/// λ_l := λ_l + β (x_l − w^j_l)²   otherwise,
/// ```
///
/// for every dimension `l`, followed (by the learner, see
/// [`crate::seam::apply_update`]) by clamping at 0 and normalising to sum 1.
/// Dimensions in which the sample is missing (NaN) are left untouched.
///
/// RLVQ is defined for LVQ1-type updates ([`LvqEvent::Winner`]); on a
/// GLVQ-type [`LvqEvent::Pair`] it changes nothing — use
/// [`crate::grlvq::Grlvq`] there.
///
/// ```
/// use afford_relevance::rlvq::Rlvq;
/// use afford_relevance::seam::RelevanceRule;
/// assert_eq!(Rlvq { beta: 0.1 }.name("LVQ1"), "RLVQ1");
/// assert!(Rlvq { beta: 1.5 }.check().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rlvq {
    /// The learning rate `β ∈ (0, 1)` of the weight adjustments.
    pub beta: f64,
}

impl Default for Rlvq {
    /// `β = 0.1`, the one-epoch setting of Sec. 7.1.3.
    fn default() -> Self {
        Rlvq { beta: 0.1 }
    }
}

/// The thesis's name of a base algorithm with an RLVQ-type rule:
/// `"LVQ1"` → `"RLVQ1"`, `"GLVQ"` → `"GRLVQ"`.
pub(crate) fn relevance_name(base: &str) -> String {
    match base.strip_prefix('G') {
        Some(rest) => format!("GR{rest}"),
        None => format!("R{base}"),
    }
}

/// Validates a learning rate in the open interval `(0, 1)`.
pub(crate) fn check_rate(name: &str, value: f64) -> Result<(), String> {
    if value.is_finite() && value > 0.0 && value < 1.0 {
        Ok(())
    } else {
        Err(format!("{name} must be a finite number in (0, 1), got {value}"))
    }
}

impl RelevanceRule for Rlvq {
    fn name(&self, base: &str) -> String {
        relevance_name(base)
    }

    fn check(&self) -> Result<(), String> {
        check_rate("beta", self.beta)
    }

    fn update(&mut self, ctx: &RelevanceContext<'_>, lambda: &mut [f64]) -> bool {
        let LvqEvent::Winner { winner, correct } = ctx.event else {
            return false;
        };
        let dim = ctx.dim;
        let Some(w) = crate::util::row(ctx.prototypes, winner, dim) else {
            return false;
        };
        let sign = if correct { -1.0 } else { 1.0 };
        let mut changed = false;
        for ((l, &x), &wl) in lambda.iter_mut().zip(ctx.sample).zip(w) {
            let d = x - wl;
            if d.is_finite() {
                *l += sign * self.beta * d * d;
                changed = true;
            }
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{ctx, Labels};

    #[test]
    fn correct_winner_shrinks_the_weights_of_distant_dimensions() {
        // x = (1, 0, NaN), w^0 = (0.5, 0, 0.3); λ = (⅓, ⅓, ⅓), β = 0.2:
        // λ_0 = ⅓ − 0.2·0.25 = ⅓ − 0.05; λ_1 unchanged; λ_2 untouched (missing).
        let judge = Labels::new(vec![0, 1], 0);
        let protos = [0.5, 0.0, 0.3, 9.0, 9.0, 9.0];
        let c = ctx(
            &[1.0, 0.0, f64::NAN],
            &protos,
            3,
            &[1.0 / 3.0; 3],
            &[0.25, 1.0],
            LvqEvent::Winner {
                winner: 0,
                correct: true,
            },
            &judge,
        );
        let mut lambda = vec![1.0 / 3.0; 3];
        assert!(Rlvq { beta: 0.2 }.update(&c, &mut lambda));
        assert!((lambda[0] - (1.0 / 3.0 - 0.05)).abs() < 1e-15);
        assert_eq!(lambda[1], 1.0 / 3.0);
        assert_eq!(lambda[2], 1.0 / 3.0);
    }

    #[test]
    fn wrong_winner_grows_them() {
        let judge = Labels::new(vec![0, 1], 1);
        let protos = [0.5, 0.0, 9.0, 9.0];
        let c = ctx(
            &[1.0, 2.0],
            &protos,
            2,
            &[0.5; 2],
            &[0.25, 1.0],
            LvqEvent::Winner {
                winner: 0,
                correct: false,
            },
            &judge,
        );
        let mut lambda = vec![0.5; 2];
        Rlvq { beta: 0.1 }.update(&c, &mut lambda);
        assert!((lambda[0] - 0.525).abs() < 1e-15);
        assert!((lambda[1] - 0.9).abs() < 1e-15);
    }

    #[test]
    fn pairs_and_bad_indices_change_nothing() {
        let judge = Labels::new(vec![0, 1], 0);
        let protos = [0.0, 1.0];
        let pair = LvqEvent::Pair {
            correct: 0,
            incorrect: 1,
            d_correct: 1.0,
            d_incorrect: 0.0,
            dfdg: 0.25,
        };
        let mut lambda = vec![1.0];
        assert!(!Rlvq::default().update(&ctx(&[1.0], &protos, 1, &[1.0], &[1.0, 0.0], pair, &judge), &mut lambda));
        let bad = LvqEvent::Winner {
            winner: 7,
            correct: true,
        };
        assert!(!Rlvq::default().update(&ctx(&[1.0], &protos, 1, &[1.0], &[1.0, 0.0], bad, &judge), &mut lambda));
        assert_eq!(lambda, vec![1.0]);
    }

    #[test]
    fn names_and_checks() {
        assert_eq!(Rlvq::default().name("LVQ1"), "RLVQ1");
        assert_eq!(Rlvq::default().name("GLVQ"), "GRLVQ");
        for beta in [0.0, 1.0, -0.1, f64::NAN, f64::INFINITY] {
            let e = Rlvq { beta }.check().unwrap_err();
            assert!(e.contains("beta") && e.contains("(0, 1)"), "{e}");
        }
        assert!(Rlvq { beta: 0.01 }.check().is_ok());
    }
}
