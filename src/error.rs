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
        match self {
            Error::NonFinite { field, row } => Error::NonFinite {
                field,
                row: row + base,
            },
            Error::ZeroNorm { field, row } => Error::ZeroNorm {
                field,
                row: row + base,
            },
            Error::NormOverflow { field, row } => Error::NormOverflow {
                field,
                row: row + base,
            },
            Error::NotARotation { field, row, reason } => Error::NotARotation {
                field,
                row: row + base,
                reason,
            },
            other => other,
        }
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
