//! Active sets: sorted, deduplicated row indices of `G` in the user's order.

use std::fmt;

use serde::{Deserialize, Serialize};

/// The set of constraint rows that hold with equality, in the user's row
/// indices. Always sorted and deduplicated, so that equal sets compare,
/// hash and print the same way.
///
/// Deserialization goes through [`ActiveSet::try_from`]: a file that lists
/// rows unsorted or twice is rejected rather than silently reordered, since
/// every consumer binary-searches the rows and a writer that emits them out
/// of order has a bug worth reporting.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "Vec<usize>", into = "Vec<usize>")]
pub struct ActiveSet(Vec<usize>);

/// A list of rows that is not strictly ascending.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "active set rows must be strictly ascending (sorted, no repeats), found {found} after {after}"
)]
pub struct UnsortedActiveSet {
    /// The row that came before.
    pub after: usize,
    /// The row that broke the order.
    pub found: usize,
}

impl TryFrom<Vec<usize>> for ActiveSet {
    type Error = UnsortedActiveSet;

    fn try_from(rows: Vec<usize>) -> Result<Self, Self::Error> {
        if let Some(w) = rows.windows(2).find(|w| w[0] >= w[1]) {
            return Err(UnsortedActiveSet {
                after: w[0],
                found: w[1],
            });
        }
        Ok(Self(rows))
    }
}

impl From<ActiveSet> for Vec<usize> {
    fn from(set: ActiveSet) -> Self {
        set.0
    }
}

impl ActiveSet {
    /// The empty set.
    pub fn empty() -> Self {
        Self(Vec::new())
    }

    /// Builds a set from any rows; sorts and deduplicates them.
    pub fn from_rows(rows: impl IntoIterator<Item = usize>) -> Self {
        let mut v: Vec<usize> = rows.into_iter().collect();
        v.sort_unstable();
        v.dedup();
        Self(v)
    }

    /// The rows, ascending.
    pub fn rows(&self) -> &[usize] {
        &self.0
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn contains(&self, row: usize) -> bool {
        self.0.binary_search(&row).is_ok()
    }

    /// Adds a row; returns false when it was already there.
    pub fn insert(&mut self, row: usize) -> bool {
        match self.0.binary_search(&row) {
            Ok(_) => false,
            Err(pos) => {
                self.0.insert(pos, row);
                true
            }
        }
    }

    /// Removes a row; returns false when it was not there.
    pub fn remove(&mut self, row: usize) -> bool {
        match self.0.binary_search(&row) {
            Ok(pos) => {
                self.0.remove(pos);
                true
            }
            Err(_) => false,
        }
    }

    /// Position of a row inside the set (the index of its multiplier in a
    /// vector ordered like the set).
    pub fn position(&self, row: usize) -> Option<usize> {
        self.0.binary_search(&row).ok()
    }

    pub fn is_subset(&self, other: &ActiveSet) -> bool {
        self.0.iter().all(|r| other.contains(*r))
    }

    /// Rows in exactly one of the two sets.
    pub fn symmetric_difference(&self, other: &ActiveSet) -> Vec<usize> {
        let mut out: Vec<usize> = self
            .0
            .iter()
            .filter(|r| !other.contains(**r))
            .chain(other.0.iter().filter(|r| !self.contains(**r)))
            .copied()
            .collect();
        out.sort_unstable();
        out
    }
}

impl fmt::Display for ActiveSet {
    /// `{}` for the empty set, `{0, 4, 7}` otherwise.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{{")?;
        for (i, r) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{r}")?;
        }
        write!(f, "}}")
    }
}

impl FromIterator<usize> for ActiveSet {
    fn from_iter<T: IntoIterator<Item = usize>>(iter: T) -> Self {
        Self::from_rows(iter)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deserialization_rejects_unsorted_and_repeated_rows() {
        let ok: ActiveSet = serde_json::from_str("[1, 3, 8]").unwrap();
        assert_eq!(ok.rows(), &[1, 3, 8]);
        let unsorted = serde_json::from_str::<ActiveSet>("[3, 1]").unwrap_err();
        assert!(
            unsorted.to_string().contains("found 1 after 3"),
            "{unsorted}"
        );
        let repeated = serde_json::from_str::<ActiveSet>("[1, 1]").unwrap_err();
        assert!(
            repeated.to_string().contains("found 1 after 1"),
            "{repeated}"
        );
        assert_eq!(serde_json::to_string(&ok).unwrap(), "[1,3,8]");
    }

    #[test]
    fn canonical_order_and_display() {
        let a = ActiveSet::from_rows([7, 0, 4, 7]);
        assert_eq!(a.rows(), &[0, 4, 7]);
        assert_eq!(a.to_string(), "{0, 4, 7}");
        assert_eq!(ActiveSet::empty().to_string(), "{}");
        let mut b = a.clone();
        assert!(b.insert(2));
        assert!(!b.insert(2));
        assert!(b.remove(7));
        assert_eq!(b.rows(), &[0, 2, 4]);
        assert_eq!(a.symmetric_difference(&b), vec![2, 7]);
        assert_eq!(b.position(4), Some(2));
    }
}
