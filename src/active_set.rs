//! Active sets: sorted, deduplicated row indices of `G` in the user's order.

use std::fmt;

use serde::{Deserialize, Serialize};

/// The set of constraint rows that hold with equality, in the user's row
/// indices. Always sorted and deduplicated, so that equal sets compare,
/// hash and print the same way.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ActiveSet(Vec<usize>);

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
