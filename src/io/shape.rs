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
    /// The names of a row's values in order, each with its aliases (the name the command writes
    /// first): a CSV header is matched against them; empty: columns by position.
    pub columns: Vec<Vec<String>>,
    /// Whether names must match in case too (Euler axes: `ZYX` and `zyx` differ).
    pub exact_case: bool,
}

impl Expect {
    /// Rows of `width` values (`what` names them in messages).
    pub fn rows(what: &str, width: usize) -> Expect {
        Expect {
            what: what.into(),
            dims: vec![Some(width)],
            single: false,
            columns: Vec::new(),
            exact_case: false,
        }
    }

    /// Rows of values named `names` (each a list: the name, then its aliases).
    pub fn named(what: &str, names: &[&[&str]]) -> Expect {
        let mut e = Expect::rows(what, names.len());
        e.columns = names
            .iter()
            .map(|n| n.iter().map(|s| s.to_string()).collect())
            .collect();
        e
    }

    /// Quaternions: `qx,qy,qz,qw` or `x,y,z,w`, in any order (the header decides it).
    pub fn quaternions() -> Expect {
        Expect::named(
            "quaternions",
            &[&["qx", "x"], &["qy", "y"], &["qz", "z"], &["qw", "w"]],
        )
    }

    /// Vectors `PREFIXx,PREFIXy,PREFIXz` (`x,y,z` also accepted): `""` for vectors, `g` for a
    /// gyroscope, `a` an accelerometer, `m` a magnetometer, `r` rotation vectors.
    pub fn vectors(what: &str, prefix: &str) -> Expect {
        let names: Vec<Vec<String>> = ["x", "y", "z"]
            .iter()
            .map(|c| {
                let mut n = vec![format!("{prefix}{c}")];
                if !prefix.is_empty() {
                    n.push(c.to_string());
                }
                n
            })
            .collect();
        let mut e = Expect::rows(what, 3);
        e.columns = names;
        e
    }

    /// Row-major 3×3 matrices, `m00,m01,…,m22`.
    pub fn matrices() -> Expect {
        let mut e = Expect::rows("matrices", 9);
        e.dims = vec![Some(3), Some(3)];
        e.columns = (0..9)
            .map(|i| vec![format!("m{}{}", i / 3, i % 3)])
            .collect();
        e
    }

    /// Euler angles of the sequence `seq` (`ZYX`), `angle1_Z,angle2_Y,angle3_X`, names matched in
    /// case since the case of the sequence carries its meaning.
    pub fn euler(seq: &str) -> Expect {
        let mut e = Expect::rows(&format!("euler:{seq} rows"), 3);
        e.columns = seq
            .chars()
            .enumerate()
            .map(|(i, c)| vec![format!("angle{}_{c}", i + 1)])
            .collect();
        e.exact_case = true;
        e
    }

    /// Whether a name in a header is `name`, in case too when names are matched so.
    pub(super) fn same(&self, header: &str, name: &str) -> bool {
        if self.exact_case {
            header == name
        } else {
            header.eq_ignore_ascii_case(name)
        }
    }

    /// Whether the columns must be found by name (a quaternion's order is never guessed).
    pub(super) fn order_by_name(&self) -> bool {
        self.columns.iter().any(|n| n[0] == "qw")
    }

    /// The names this row's columns are written with, comma-separated (`qx,qy,qz,qw`).
    pub fn names_text(&self) -> String {
        let names: Vec<&str> = self.columns.iter().map(|n| n[0].as_str()).collect();
        names.join(",")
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
    // Rows of one value may be a 1-D array, (N,), as `np.save(t)` writes a column: the same
    // values as (N, 1), whatever `single` says (one row of one value either way).
    if let [n] = shape
        && expect.dims == [Some(1)]
    {
        return Some((*n, vec![1]));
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

    #[test]
    fn a_1d_npy_array_is_rows_of_one_value_only() {
        let t = Expect::rows("timestamps", 1);
        assert_eq!(npy_rows(&[5], &t), Some((5, vec![1])));
        assert_eq!(npy_rows(&[5, 1], &t), Some((5, vec![1])));
        assert_eq!(npy_rows(&[0], &t), Some((0, vec![1])));
        assert_eq!(npy_rows(&[5, 2], &t), None);
        // Vectors are never a 1-D array of rows.
        let v = Expect::rows("vectors", 3);
        assert_eq!(npy_rows(&[6], &v), None);
        assert_eq!(npy_rows(&[6, 3], &v), Some((6, vec![3])));
    }
}
