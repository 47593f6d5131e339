//! Named feature vectors: what perception hands to the learner.
//!
//! Every feature set of Sec. 6.2 (O^a, O^b, O^c, E^a, E^b, E^c, E^d) is a
//! [`FeatureVector`] whose columns carry the thesis's names (`O3b`, `E12b`,
//! …) so that CSV files, reports and relevance plots can label them.

use crate::error::{PerceptionError, Result};

/// Values with one name per value, in thesis order.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureVector {
    names: Vec<String>,
    values: Vec<f64>,
}

impl FeatureVector {
    /// Pairs `names` with `values`; an error if their lengths differ or a name repeats.
    ///
    /// ```
    /// use afford_perception::features::FeatureVector;
    /// let v = FeatureVector::new(vec!["E1a".into(), "E2a".into()], vec![0.1, 0.0]).unwrap();
    /// assert_eq!(v.get("E1a"), Some(0.1));
    /// ```
    pub fn new(names: Vec<String>, values: Vec<f64>) -> Result<Self> {
        if names.len() != values.len() {
            return Err(PerceptionError::InvalidInput(format!(
                "{} feature names for {} values",
                names.len(),
                values.len()
            )));
        }
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(PerceptionError::InvalidInput(format!("feature name `{n}` repeats")));
            }
        }
        Ok(FeatureVector { names, values })
    }

    /// Features `<prefix><i><set>` for i = 1…n, e.g. `thesis("O", "b", v)` names
    /// `O1b`, `O2b`, ….
    pub fn thesis(kind: &str, set: &str, values: Vec<f64>) -> Self {
        let names = (1..=values.len()).map(|i| format!("{kind}{i}{set}")).collect();
        FeatureVector { names, values }
    }

    /// The names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The values, in order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Number of features.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether there are no features.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The value named `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.names.iter().position(|n| n == name).map(|i| self.values[i])
    }

    /// This vector followed by `other` (an error if a name repeats).
    pub fn concat(&self, other: &FeatureVector) -> Result<FeatureVector> {
        let mut names = self.names.clone();
        names.extend(other.names.iter().cloned());
        let mut values = self.values.clone();
        values.extend_from_slice(&other.values);
        FeatureVector::new(names, values)
    }

    /// `self − before`, value by value, keeping the names of `self` with the
    /// set letter replaced (`O5c` → `E5c`): the shape-change features of
    /// Sec. 6.2.2.4. An error if the names of the two vectors differ.
    pub fn difference(&self, before: &FeatureVector, kind: &str) -> Result<FeatureVector> {
        if self.names != before.names {
            return Err(PerceptionError::InvalidInput(
                "difference of feature vectors with different names".into(),
            ));
        }
        let names = self
            .names
            .iter()
            .map(|n| {
                let rest: String = n.chars().skip_while(|c| c.is_alphabetic() && !c.is_numeric()).collect();
                format!("{kind}{rest}")
            })
            .collect();
        let values = self.values.iter().zip(&before.values).map(|(a, b)| a - b).collect();
        Ok(FeatureVector { names, values })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_names_and_lookup() {
        let v = FeatureVector::thesis("O", "c", vec![1.0, 2.0, 3.0]);
        assert_eq!(v.names(), ["O1c", "O2c", "O3c"]);
        assert_eq!(v.get("O2c"), Some(2.0));
        assert_eq!(v.get("O4c"), None);
    }

    #[test]
    fn mismatched_or_repeated_names_are_errors() {
        assert!(FeatureVector::new(vec!["a".into()], vec![]).is_err());
        assert!(FeatureVector::new(vec!["a".into(), "a".into()], vec![1.0, 2.0]).is_err());
    }

    #[test]
    fn difference_renames_the_set() {
        let before = FeatureVector::thesis("O", "c", vec![1.0, 2.0]);
        let after = FeatureVector::thesis("O", "c", vec![1.5, 1.0]);
        let d = after.difference(&before, "E").unwrap();
        assert_eq!(d.names(), ["E1c", "E2c"]);
        assert_eq!(d.values(), [0.5, -1.0]);
        assert!(after
            .difference(&FeatureVector::thesis("O", "b", vec![0.0, 0.0]), "E")
            .is_err());
    }

    #[test]
    fn concat_keeps_order_and_rejects_repeats() {
        let a = FeatureVector::thesis("O", "a", vec![1.0]);
        let b = FeatureVector::thesis("O", "b", vec![2.0]);
        let ab = a.concat(&b).unwrap();
        assert_eq!(ab.names(), ["O1a", "O1b"]);
        assert!(ab.concat(&a).is_err());
    }
}
