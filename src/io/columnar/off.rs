//! Parquet and Arrow tables without the `arrow` feature: every opening and creation refused,
//! saying how to get them.

use std::path::Path;

use crate::io::csv::CsvOptions;
use crate::io::shape::Expect;
use crate::io::{Codec, Dtype, Element, FileError};

/// As with the feature (there a bound on the writer's memory).
pub const ROW_GROUP_BYTES: usize = 64 << 20;

/// Why nothing can be done.
const OFF: &str = "Parquet and Arrow tables need quatflux built with its `arrow` feature (on by \
                   default)";

/// Where the bytes would go.
type Out = std::io::BufWriter<Box<dyn std::io::Write + Send>>;

/// Never made.
pub(in crate::io) enum ColumnRows {}

/// Never made.
pub(in crate::io) enum ColumnSink {}

/// As with the feature.
pub(in crate::io) enum Table {
    Parquet,
    IpcFile,
    IpcStream,
}

/// Never made.
#[allow(dead_code)]
pub(in crate::io) enum ReadError {
    At {
        row: u64,
        column: usize,
        msg: String,
    },
    File(FileError),
}

/// Never made.
pub(in crate::io) struct Selected {
    pub fields: Vec<usize>,
    pub names: Vec<String>,
    pub dims: Vec<usize>,
    pub by_name: bool,
}

/// Never made.
pub(in crate::io) struct Opened {
    pub rows: ColumnRows,
    pub selected: Selected,
    pub count: Option<u64>,
}

/// Refused.
pub(in crate::io) fn open_parquet(
    path: &Path,
    _: &Expect,
    _: Option<&[i64]>,
    _: &CsvOptions,
) -> Result<Opened, FileError> {
    Err(FileError::new(path, OFF))
}

/// Refused.
pub(in crate::io) fn open_ipc_file(
    path: &Path,
    _: &Expect,
    _: Option<&[i64]>,
    _: &CsvOptions,
) -> Result<Opened, FileError> {
    Err(FileError::new(path, OFF))
}

/// Refused.
pub(in crate::io) fn open_ipc_stream(
    path: &Path,
    _: Box<dyn std::io::Read + Send>,
    _: &Expect,
    _: Option<&[i64]>,
    _: &CsvOptions,
) -> Result<Opened, FileError> {
    Err(FileError::new(path, OFF))
}

impl ColumnRows {
    pub(in crate::io) fn dtype(&self) -> Dtype {
        match *self {}
    }
    pub(in crate::io) fn unit(&self, _: usize) -> Option<f64> {
        match *self {}
    }
    pub(in crate::io) fn integer(&self, _: usize) -> bool {
        match *self {}
    }
    pub(in crate::io) fn read_as<T: Element>(
        &mut self,
        _: u64,
        _: usize,
        _: &mut Vec<T>,
    ) -> Result<usize, ReadError> {
        match *self {}
    }
    pub(in crate::io) fn read_integers(
        &mut self,
        _: u64,
        _: usize,
        _: &mut Vec<i64>,
    ) -> Result<usize, ReadError> {
        match *self {}
    }
}

impl ColumnSink {
    pub(in crate::io) fn new(
        _: Table,
        _: Out,
        _: &[String],
        _: Dtype,
    ) -> Result<ColumnSink, String> {
        Err(OFF.into())
    }
    pub(in crate::io) fn set_codec(&mut self, _: Codec) -> Result<(), String> {
        match *self {}
    }
    pub(in crate::io) fn write_as<T: Element>(&mut self, _: &[T]) -> Result<(), String> {
        match *self {}
    }
    pub(in crate::io) fn finish(self) -> Result<(), String> {
        match self {}
    }
}
