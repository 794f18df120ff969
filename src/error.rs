//! The library's error type: every failure names the input, the row and the field at fault.

/// Everything that can go wrong in a quatflux call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Two slices that must have the same number of rows do not.
    #[error("length mismatch: {a_name} has {a} rows but {b_name} has {b}")]
    LengthMismatch {
        /// Name of the first slice.
        a_name: &'static str,
        /// Rows in the first slice.
        a: usize,
        /// Name of the second slice.
        b_name: &'static str,
        /// Rows in the second slice.
        b: usize,
    },
    /// A value is NaN or infinite.
    #[error("{field} at row {row} is not finite (NaN or infinity)")]
    NonFinite {
        /// The input the value belongs to.
        field: &'static str,
        /// Its row (0-based).
        row: usize,
    },
    /// A quaternion (or a rotation axis) has zero norm and so names no rotation.
    #[error("{field} at row {row} has zero norm and names no rotation")]
    ZeroNorm {
        /// The input the value belongs to.
        field: &'static str,
        /// Its row (0-based).
        row: usize,
    },
    /// A quaternion's squared norm overflows the precision (components above about 1e19 in f32).
    #[error("{field} at row {row} is too large: its norm overflows")]
    NormOverflow {
        /// The input the value belongs to.
        field: &'static str,
        /// Its row (0-based).
        row: usize,
    },
    /// A matrix is not a rotation even after projection (singular, or a reflection).
    #[error("{field} at row {row} is not a rotation matrix: {reason}")]
    NotARotation {
        /// The input the matrix belongs to.
        field: &'static str,
        /// Its row (0-based).
        row: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A scalar parameter (time step, chain length, …) is out of its domain.
    #[error("invalid {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Why it was refused.
        reason: String,
    },
    /// No GPU adapter could be found (the message says how to get one).
    #[error("{0}")]
    NoAdapter(String),
    /// The GPU device failed: device creation, a kernel, a transfer.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// An error in one recording of a batch of recordings.
    #[error("recording {index}: {source}")]
    InRecording {
        /// The recording's index in the batch.
        index: usize,
        /// What went wrong in it.
        source: Box<Error>,
    },
    /// An Euler sequence string is not one of the 24 that scipy names.
    #[error(
        "invalid Euler sequence {0:?}: expected three axes from x, y, z, all uppercase (intrinsic, \
         e.g. \"ZYX\") or all lowercase (extrinsic, e.g. \"xyz\"), no axis twice in a row"
    )]
    InvalidEulerSeq(String),
}

impl Error {
    /// `e`, about recording `index` of a batch.
    pub(crate) fn in_recording(index: usize, e: Error) -> Error {
        Error::InRecording {
            index,
            source: Box::new(e),
        }
    }

    /// The same error about row `row + base` (for a row found in a slice starting at `base`).
    pub(crate) fn offset_row(self, base: usize) -> Error {
        self.map_row(|row| row + base)
    }

    /// The same error about input `to` when it is a row error about input `from`, else
    /// unchanged (for a generic callee whose inputs the caller names).
    pub fn rename_field(self, from: &'static str, to: &'static str) -> Error {
        if self.field() == Some(from) {
            self.with_field(to)
        } else {
            self
        }
    }

    /// The field and row of a row error, to rewrite them.
    fn place_mut(&mut self) -> Option<(&mut &'static str, &mut usize)> {
        match self {
            Error::NonFinite { field, row }
            | Error::ZeroNorm { field, row }
            | Error::NormOverflow { field, row }
            | Error::NotARotation { field, row, .. } => Some((field, row)),
            _ => None,
        }
    }

    /// The same error with its row mapped by `f` (a row error), or unchanged (any other): the
    /// one way to move an error from a callee's rows to the caller's.
    pub fn map_row(mut self, f: impl FnOnce(usize) -> usize) -> Error {
        if let Some((_, row)) = self.place_mut() {
            *row = f(*row);
        }
        self
    }

    /// The same error about input `field` (a row error), or unchanged (any other): the one way
    /// to rename the input a callee called by another name.
    pub fn with_field(mut self, field: &'static str) -> Error {
        if let Some((f, _)) = self.place_mut() {
            *f = field;
        }
        self
    }

    /// The row this error is about, when it is about one row.
    pub fn row(&self) -> Option<usize> {
        match self {
            Error::NonFinite { row, .. }
            | Error::ZeroNorm { row, .. }
            | Error::NormOverflow { row, .. }
            | Error::NotARotation { row, .. } => Some(*row),
            _ => None,
        }
    }
}

impl Error {
    /// What is wrong with the row, without the field and row (for callers that name them
    /// their own way, such as a file and line).
    pub fn detail(&self) -> String {
        match self {
            Error::NonFinite { .. } => "is not finite (NaN or infinity)".into(),
            Error::ZeroNorm { .. } => "has zero norm and names no rotation".into(),
            Error::NormOverflow { .. } => "is too large: its norm overflows".into(),
            Error::NotARotation { reason, .. } => format!("is not a rotation matrix: {reason}"),
            other => other.to_string(),
        }
    }

    /// The input a row error is about.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Error::NonFinite { field, .. }
            | Error::ZeroNorm { field, .. }
            | Error::NormOverflow { field, .. }
            | Error::NotARotation { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// `Result` with quatflux's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Fails with [`Error::LengthMismatch`] unless `a == b`.
pub(crate) fn check_len(
    a_name: &'static str,
    a: usize,
    b_name: &'static str,
    b: usize,
) -> Result<()> {
    if a == b {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            a_name,
            a,
            b_name,
            b,
        })
    }
}

/// Fails with [`Error::InvalidParameter`] unless `value` is finite and above 0 (a time step, a
/// gain that must be positive).
pub(crate) fn check_positive<T: Into<f64> + std::fmt::Display + Copy>(
    name: &'static str,
    value: T,
) -> Result<()> {
    let x: f64 = value.into();
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name,
            reason: format!("{value} is not a finite number above 0"),
        })
    }
}

/// Fails with [`Error::InvalidParameter`] unless `value` is finite (an angle).
pub(crate) fn check_finite<T: Into<f64> + std::fmt::Display + Copy>(
    name: &'static str,
    value: T,
) -> Result<()> {
    if value.into().is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name,
            reason: format!("{value} is not a finite number"),
        })
    }
}

/// Fails with [`Error::InvalidParameter`] unless `value` is finite and at or above 0 (a gain that
/// may be zero).
pub(crate) fn check_non_negative<T: Into<f64> + std::fmt::Display + Copy>(
    name: &'static str,
    value: T,
) -> Result<()> {
    let x: f64 = value.into();
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name,
            reason: format!("{value} is not a finite number at or above 0"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_row_and_with_field_rewrite_row_errors_only() {
        let e = Error::ZeroNorm {
            field: "quats",
            row: 3,
        };
        assert_eq!(
            e.clone().map_row(|r| r * 4).with_field("chains"),
            Error::ZeroNorm {
                field: "chains",
                row: 12
            }
        );
        assert_eq!(e.offset_row(10).row(), Some(13));
        let other = Error::Gpu("lost".into());
        assert_eq!(other.clone().map_row(|r| r + 1).with_field("x"), other);
    }

    #[test]
    fn parameter_checks_name_the_parameter() {
        assert!(check_positive("dt", 0.01).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = check_positive("dt", bad).unwrap_err();
            assert!(
                matches!(e, Error::InvalidParameter { name: "dt", .. }),
                "{bad}: {e}"
            );
        }
        assert!(check_non_negative("ki", 0.0).is_ok());
        assert!(check_non_negative("ki", -1e-9).is_err());
    }
}
