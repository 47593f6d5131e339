//! Learning-rate and radius schedules over a learning phase.

use serde::{Deserialize, Serialize};

use crate::error::{LearnerError, Result};

/// A value that may change with the step `t` counted from the start of its
/// learning phase: the `α_t` of Eq. 4.7 or the `σ_t` of Eqs. 4.8–4.9.
///
/// ```
/// use afford_learner::schedule::Schedule;
/// let s = Schedule::linear(0.2, 0.0, 100);
/// assert_eq!(s.at(0), 0.2);
/// assert!((s.at(50) - 0.1).abs() < 1e-12);
/// assert_eq!(s.at(500), 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Schedule {
    /// The same value at every step.
    Constant(f64),
    /// Linear from `start` at `t = 0` to `end` at `t = length`, then `end`.
    Linear {
        /// Value at the phase's first step.
        start: f64,
        /// Value reached after `length` steps.
        end: f64,
        /// Number of steps over which the value moves.
        length: u64,
    },
}

impl Schedule {
    /// Linear schedule from `start` to `end` over `length` steps.
    pub fn linear(start: f64, end: f64, length: u64) -> Self {
        Schedule::Linear { start, end, length }
    }

    /// The value at step `t` of the phase.
    pub fn at(&self, t: u64) -> f64 {
        match *self {
            Schedule::Constant(v) => v,
            Schedule::Linear { start, end, length } => {
                if length == 0 || t >= length {
                    end
                } else {
                    start + (end - start) * (t as f64 / length as f64)
                }
            }
        }
    }

    /// Checks that every value the schedule takes lies in `[low, high]`
    /// (and is finite), naming `name` in the error.
    pub fn check(&self, name: &str, low: f64, high: f64) -> Result<()> {
        let ok = |v: f64| v.is_finite() && v >= low && v <= high;
        let (a, b) = match *self {
            Schedule::Constant(v) => (v, v),
            Schedule::Linear { start, end, length } => {
                if length == 0 {
                    return Err(LearnerError::invalid(
                        name,
                        format!("{self}"),
                        "a linear schedule needs length >= 1",
                    ));
                }
                (start, end)
            }
        };
        if ok(a) && ok(b) {
            Ok(())
        } else {
            Err(LearnerError::invalid(
                name,
                format!("{self}"),
                format!("values in [{low}, {high}]"),
            ))
        }
    }
}

impl std::fmt::Display for Schedule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Schedule::Constant(v) => write!(f, "{v}"),
            Schedule::Linear { start, end, length } => write!(f, "{start}→{end} over {length}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_ranges() {
        assert!(Schedule::Constant(0.1).check("alpha", 0.0, 1.0).is_ok());
        assert!(Schedule::Constant(1.5).check("alpha", 0.0, 1.0).is_err());
        assert!(Schedule::linear(0.2, 0.0, 0).check("alpha", 0.0, 1.0).is_err());
        assert!(Schedule::Constant(f64::NAN).check("alpha", 0.0, 1.0).is_err());
        let e = Schedule::Constant(-1.0)
            .check("input.alpha", 0.0, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("input.alpha"), "{e}");
    }
}
