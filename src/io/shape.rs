//! What a command expects of an input's rows, and how a file's shape is matched against it.

/// What a command expects of an input.
#[derive(Clone, Debug)]
pub struct Expect {
    /// What the rows are, for messages ("quaternions").
    pub what: String,
    /// The shape of one row; `None` marks the one dimension left free (the K of `(N, K, 4)`, or
    /// any column count). A CSV row holds the product of these values.
    pub dims: Vec<Option<usize>>,
    /// A one-row NPY array may be stored without its row axis (`(4,)` for one quaternion).
    pub single: bool,
}

impl Expect {
    /// Rows of `width` values (`what` names them in messages).
    pub fn rows(what: &str, width: usize) -> Expect {
        Expect {
            what: what.into(),
            dims: vec![Some(width)],
            single: false,
        }
    }

    /// The product of the fixed dimensions.
    fn fixed(&self) -> usize {
        self.dims.iter().flatten().product()
    }

    /// The expected array shape in words: `(N, 3)`, `(N, K, 4)`.
    pub(super) fn shape_text(&self) -> String {
        let dims: Vec<String> = self
            .dims
            .iter()
            .map(|d| d.map_or("K".into(), |d| d.to_string()))
            .collect();
        format!("(N, {})", dims.join(", "))
    }

    /// The expected CSV column count in words: `3`, `a multiple of 4`, `at least one`.
    pub(super) fn columns_text(&self) -> String {
        let fixed = self.fixed();
        if self.dims.iter().any(Option::is_none) {
            if fixed == 1 {
                "at least one".into()
            } else {
                format!("a multiple of {fixed}")
            }
        } else {
            fixed.to_string()
        }
    }
}

/// The dims of a CSV row of `width` values, or `None` when it cannot hold them.
pub(super) fn resolve(dims: &[Option<usize>], width: usize) -> Option<Vec<usize>> {
    let fixed: usize = dims.iter().flatten().product();
    let free = dims.iter().filter(|d| d.is_none()).count();
    match free {
        0 if width == fixed => Some(dims.iter().flatten().copied().collect()),
        1 if fixed > 0 && width > 0 && width.is_multiple_of(fixed) => {
            Some(dims.iter().map(|d| d.unwrap_or(width / fixed)).collect())
        }
        _ => None,
    }
}

/// An explicit shape as given: `-1,2,4`.
pub(super) fn join(shape: &[i64]) -> String {
    shape
        .iter()
        .map(i64::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

/// An NPY shape as NumPy prints it: `(5,)`, `(5, 3)`.
pub(super) fn shape_tuple(shape: &[u64]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Rows and row dims of an NPY array of `shape`, or `None` when it does not fit.
pub(super) fn npy_rows(shape: &[u64], expect: &Expect) -> Option<(u64, Vec<usize>)> {
    let fits = |inner: &[u64]| -> Option<Vec<usize>> {
        if inner.len() == expect.dims.len() {
            let ok = inner
                .iter()
                .zip(&expect.dims)
                .all(|(&s, d)| d.is_none_or(|d| s == d as u64) && s > 0);
            return ok.then(|| inner.iter().map(|&s| s as usize).collect());
        }
        // Fixed dims may be flattened into one axis: matrices as (N, 9).
        let all_fixed = expect.dims.iter().all(Option::is_some);
        (all_fixed && inner.len() == 1 && inner[0] == expect.fixed() as u64)
            .then(|| expect.dims.iter().flatten().copied().collect())
    };
    if let Some((&n, inner)) = shape.split_first()
        && let Some(dims) = fits(inner)
    {
        return Some((n, dims));
    }
    if expect.single {
        return fits(shape).map(|dims| (1, dims));
    }
    None
}

/// The row dims of an explicit raw-file shape (rows first, -1 for as many as the file holds), or
/// `None` when it does not fit.
pub(super) fn raw_dims(shape: &[i64], expect: &Expect) -> Option<Vec<usize>> {
    let (&n, inner) = shape.split_first()?;
    if n < -1 || inner.iter().any(|&d| d <= 0) {
        return None;
    }
    let inner: Vec<u64> = inner.iter().map(|&d| d as u64).collect();
    let mut probe = vec![0u64];
    probe.extend(&inner);
    npy_rows(&probe, expect).map(|(_, dims)| dims)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_dims_resolve_the_free_dimension() {
        assert_eq!(resolve(&[None, Some(4)], 12), Some(vec![3, 4]));
        assert_eq!(resolve(&[None, Some(4)], 10), None);
        assert_eq!(resolve(&[Some(3), Some(3)], 9), Some(vec![3, 3]));
        assert_eq!(resolve(&[Some(3)], 4), None);
    }
}
