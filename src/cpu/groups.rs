//! Rows grouped by an integer label, for the per-group reductions (`mean`, `align`).

use std::ops::Range;

/// Rows gathered by label: the labels in ascending order, the rows in label order (stable, so
/// each group keeps its rows' order), and each label's range of that order.
pub(crate) struct Groups {
    pub labels: Vec<i64>,
    /// Row indices, grouped; `None` when the labels were already non-decreasing (the identity).
    pub order: Option<Vec<usize>>,
    pub ranges: Vec<Range<usize>>,
}

impl Groups {
    /// The groups of `labels` (one per row).
    pub fn of(labels: &[i64]) -> Groups {
        let sorted = labels.windows(2).all(|w| w[0] <= w[1]);
        let order = if sorted {
            None
        } else {
            let mut order: Vec<usize> = (0..labels.len()).collect();
            order.sort_by_key(|&i| labels[i]);
            Some(order)
        };
        let label_at = |k: usize| labels[order.as_ref().map_or(k, |o| o[k])];
        let mut out = Groups {
            labels: Vec::new(),
            order: None,
            ranges: Vec::new(),
        };
        let mut start = 0;
        for k in 1..=labels.len() {
            if k == labels.len() || label_at(k) != label_at(start) {
                out.labels.push(label_at(start));
                out.ranges.push(start..k);
                start = k;
            }
        }
        out.order = order;
        out
    }

    /// The row of position `k` of the grouped order.
    #[inline]
    pub fn row(&self, k: usize) -> usize {
        self.order.as_ref().map_or(k, |o| o[k])
    }

    /// One group of every row (no labels).
    pub fn one(rows: usize) -> Groups {
        Groups {
            labels: vec![0],
            order: None,
            ranges: std::iter::once(0..rows).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorted_and_unsorted_labels() {
        let g = Groups::of(&[3, 3, 7]);
        assert_eq!(g.labels, [3, 7]);
        assert_eq!(g.ranges, [0..2, 2..3]);
        assert!(g.order.is_none());
        let g = Groups::of(&[5, -1, 5, 2, -1]);
        assert_eq!(g.labels, [-1, 2, 5]);
        assert_eq!(g.ranges, [0..2, 2..3, 3..5]);
        let rows: Vec<usize> = (0..5).map(|k| g.row(k)).collect();
        assert_eq!(rows, [1, 4, 3, 0, 2]);
        assert!(Groups::of(&[]).labels.is_empty());
    }
}
