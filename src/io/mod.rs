//! Files of rows of numbers, read in chunks and written atomically, so that an input far larger
//! than memory streams through in bounded memory and an output is never half written.
//!
//! Formats, chosen by extension:
//! - `.csv`: a header row, then one row of numbers per record (fields may be quoted);
//! - `.npy`: NumPy's format, float32 or float64, C or Fortran order (the header is parsed by
//!   `npyz`, checked, and pickled object arrays are refused);
//! - `.npz`: an array of a NumPy archive, `file.npz:name` (or the only one), read as `.npy`;
//! - `.f32` / `.f64`: raw little-endian floats, no header: the shape comes from what the command
//!   reads (3 values per vector, …) or from an explicit shape (`-1,K,4`);
//! - `.tum`: a TUM trajectory (evo, the TUM RGB-D tools): `t tx ty tz qx qy qz qw` lines
//!   separated by spaces, `#` comment lines, no header;
//! - `.parquet` (or a folder of them, a dataset read in order of the file names) and Arrow IPC
//!   (`.arrow`/`.feather` files, `.arrows` streams): named columns, as in a CSV header, read a
//!   record batch at a time (cargo feature `arrow`, on by default).
//!
//! A file of another name, and a pipe (`-`: standard input or output, see [`is_stdio`]), is
//! read with [`Source::open_as`] / [`Source::from_stream`] and written with [`Sink::create_as`]
//! / [`Sink::to_stream`], its format given. A pipe is read and written as it streams, except an
//! NPY output, held in memory up to [`MAX_PIPE_NPY_BYTES`] (its header holds the row count);
//! it cannot be written atomically.
//!
//! Rows are read as `f32` or `f64` ([`Element`]): straight into the caller's buffer when the file
//! stores that type, else converted once.
//!
//! Every error is a [`FileError`] naming the file and, where it applies, the row and the column.
//!
//! Layout: `shape` (what a command expects, and how a file's shape fits it), `csv`, `npy`, `npz`,
//! `raw`, `tum` (one file per format), `columnar` (Parquet and Arrow IPC), `source` ([`Source`]), `sink` ([`Sink`]), `element` ([`Element`]),
//! `fuzz` (the readers on arbitrary bytes).

use std::path::{Path, PathBuf};

#[cfg(feature = "arrow")]
mod columnar;
#[cfg(not(feature = "arrow"))]
#[path = "columnar/off.rs"]
mod columnar;
mod csv;
mod element;
mod fuzz;
mod npy;
mod npz;
mod raw;
mod shape;
mod sink;
mod source;
mod tum;

pub use columnar::ROW_GROUP_BYTES;
pub use element::Element;
#[doc(hidden)]
pub use fuzz::read_all_for_fuzzing;
pub use npy::MAX_FORTRAN_BYTES;
pub use shape::Expect;
pub use sink::{MAX_PIPE_NPY_BYTES, Sink, check_output};
pub use source::{CsvOptions, Place, Source};
pub use tum::TUM_COLUMNS;

/// Whether `path` is `-`, the name of standard input (for an input) or output (for an output).
pub fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// A file's storage precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// IEEE binary32.
    F32,
    /// IEEE binary64.
    F64,
}

impl Dtype {
    /// Bytes per value.
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 => 4,
            Dtype::F64 => 8,
        }
    }
}

/// A file format, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// NumPy `.npy`.
    Npy,
    /// Raw little-endian floats (`.f32`, `.f64`).
    Raw(Dtype),
    /// A TUM trajectory (`.tum`): `t tx ty tz qx qy qz qw` lines separated by spaces.
    Tum,
    /// Apache Parquet (`.parquet`, `.pq`), or a folder of Parquet files (a dataset).
    Parquet,
    /// The Arrow IPC file format (`.arrow`, `.feather`: Feather v2); to a pipe it is written in
    /// the stream format, which needs no seeking.
    Arrow,
    /// The Arrow IPC stream format (`.arrows`).
    ArrowStream,
}

/// How the values of a Parquet or Arrow output are compressed ([`Sink::set_codec`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Codec {
    /// Uncompressed (Arrow IPC's default).
    None,
    /// Snappy (Parquet's default, as pandas, Spark and polars read it; not in Arrow IPC).
    Snappy,
    /// Zstandard, level 1 in Parquet.
    Zstd,
    /// LZ4 (Parquet's raw LZ4, Arrow's LZ4 frame).
    Lz4,
}

impl Format {
    /// The format of `path`, by its extension (an array of an archive, `file.npz:name` or
    /// `file.npz`, is NPY).
    ///
    /// # Errors
    /// An extension that is none of `.csv`, `.npy`, `.npz`, `.f32`, `.f64`, `.tum`, `.parquet`,
    /// `.pq`, `.arrow`, `.feather`, `.arrows` (a folder is a Parquet dataset).
    pub fn of(path: &Path) -> Result<Format, FileError> {
        if npz::split(path).is_some() {
            return Ok(Format::Npy);
        }
        if path.is_dir() {
            return Ok(Format::Parquet);
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("csv") => Ok(Format::Csv),
            Some("npy") => Ok(Format::Npy),
            Some("f32") => Ok(Format::Raw(Dtype::F32)),
            Some("f64") => Ok(Format::Raw(Dtype::F64)),
            Some("tum") => Ok(Format::Tum),
            Some("parquet" | "pq") => Ok(Format::Parquet),
            Some("arrow" | "feather") => Ok(Format::Arrow),
            Some("arrows") => Ok(Format::ArrowStream),
            _ => Err(FileError::new(
                path,
                "unknown format: the file name must end in .csv, .npy, .npz (or .npz:ARRAY), .f32 \
                 (raw little-endian float32), .f64, .tum (a TUM trajectory), .parquet, .arrow \
                 (or .feather) or .arrows (an Arrow stream), or the format be given",
            )),
        }
    }
}

/// A file that cannot be read or written, with the place in it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {}{msg}", path.display(), at.as_deref().map(|a| format!("{a}: ")).unwrap_or_default())]
pub struct FileError {
    /// The file.
    pub path: PathBuf,
    /// Where in it (`line 5 (data row 4), column gx`, `data row 13 (index 12)`), when it applies.
    pub at: Option<String>,
    /// The 0-based data row, when it applies.
    pub row: Option<u64>,
    /// What is wrong.
    pub msg: String,
}

impl FileError {
    /// An error about the whole file.
    pub fn new(path: &Path, msg: impl Into<String>) -> FileError {
        FileError {
            path: path.to_path_buf(),
            at: None,
            row: None,
            msg: msg.into(),
        }
    }

    /// An I/O failure on the whole file, `what` saying what was being done.
    fn io(path: &Path, what: &str, e: std::io::Error) -> FileError {
        FileError::new(path, format!("{what}: {e}"))
    }
}
