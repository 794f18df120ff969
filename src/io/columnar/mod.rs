//! Parquet and Arrow IPC tables: the columns a command needs found by name, as in a CSV header,
//! read one record batch at a time (a Parquet file's row groups, an IPC file's batches) and
//! written so, through the Arrow project's crates.
//!
//! Float columns keep their precision (`float32` read straight into `f32`); integer and
//! `timestamp`/`duration` columns are read as numbers of their unit (see
//! [`Source::column_unit`](super::Source::column_unit)) and, exactly, as integers
//! ([`Source::read_integers`](super::Source::read_integers)). A null value is refused naming its
//! row and column; columns of another type (text, booleans) may be present when not needed.

use std::path::Path;

use arrow_array::cast::AsArray;
use arrow_array::types::{
    DurationMicrosecondType, DurationMillisecondType, DurationNanosecondType, DurationSecondType,
    Float16Type, Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type,
    TimestampMicrosecondType, TimestampMillisecondType, TimestampNanosecondType,
    TimestampSecondType, UInt8Type, UInt16Type, UInt32Type, UInt64Type,
};
use arrow_array::{Array, ArrowPrimitiveType, PrimitiveArray, RecordBatch};
use arrow_schema::{DataType, Schema, TimeUnit};

use super::csv::{CsvOptions, match_columns};
use super::shape::{Expect, resolve};
use super::{Dtype, Element, FileError};

mod ipc;
mod parquet;
mod write;

pub(super) use ipc::{open_file as open_ipc_file, open_stream as open_ipc_stream};
pub(super) use parquet::open as open_parquet;
pub use write::ROW_GROUP_BYTES;
pub(super) use write::{ColumnSink, Table};

/// Rows per record batch read from a Parquet file.
const BATCH_ROWS: usize = 1 << 16;

/// Record batches holding exactly the values of a row, in order, or why the next cannot be read.
type Batches = Box<dyn Iterator<Item = Result<RecordBatch, FileError>> + Send>;

/// What a value's column stores.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Kind {
    /// IEEE floats of this precision (`float16` is read as `F32`).
    Float(Dtype),
    /// Integers.
    Integer,
    /// Timestamps or durations: integers of this many seconds.
    Time(f64),
}

impl Kind {
    /// The kind of a column of `data`, or `None` for one that holds no numbers.
    fn of(data: &DataType) -> Option<Kind> {
        let unit = |u: &TimeUnit| match u {
            TimeUnit::Second => 1.0,
            TimeUnit::Millisecond => 1e-3,
            TimeUnit::Microsecond => 1e-6,
            TimeUnit::Nanosecond => 1e-9,
        };
        Some(match data {
            DataType::Float16 | DataType::Float32 => Kind::Float(Dtype::F32),
            DataType::Float64 => Kind::Float(Dtype::F64),
            DataType::Int8
            | DataType::Int16
            | DataType::Int32
            | DataType::Int64
            | DataType::UInt8
            | DataType::UInt16
            | DataType::UInt32
            | DataType::UInt64 => Kind::Integer,
            DataType::Timestamp(u, _) | DataType::Duration(u) => Kind::Time(unit(u)),
            _ => return None,
        })
    }
}

/// The columns of a table chosen for the rows a command expects.
pub(super) struct Selected {
    /// The schema field of each value of a row, in the expected order.
    pub fields: Vec<usize>,
    /// The name of each value (its column's).
    pub names: Vec<String>,
    /// What each value's column stores.
    pub kinds: Vec<Kind>,
    /// The shape of one row.
    pub dims: Vec<usize>,
    /// Whether the columns were found by name (else all numeric columns, by position).
    pub by_name: bool,
}

/// Chooses the columns of `schema` for rows as `expect` says: by name as in a CSV header
/// (`options.rename` maps names), else every numeric column by position (an expectation that
/// names no columns and leaves the row's width free, as an IMU log's, takes every numeric column
/// and leaves the others out).
///
/// # Errors
/// An explicit shape; a needed column missing, named twice, or holding no numbers; columns by
/// position among which one holds no numbers, or whose count does not fit.
pub(super) fn select(
    path: &Path,
    schema: &Schema,
    expect: &Expect,
    shape: Option<&[i64]>,
    options: &CsvOptions,
) -> Result<Selected, FileError> {
    let err = |msg: String| FileError::new(path, msg);
    if shape.is_some() {
        return Err(err(
            "a Parquet or Arrow table's schema gives its columns: an explicit shape is only for \
             raw .f32/.f64 files"
                .into(),
        ));
    }
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let kinds: Vec<Option<Kind>> = schema
        .fields()
        .iter()
        .map(|f| Kind::of(f.data_type()))
        .collect();
    let type_of = |c: usize| {
        let data = schema.field(c).data_type();
        match data {
            DataType::Utf8 | DataType::LargeUtf8 | DataType::Utf8View => format!("text ({data})"),
            DataType::Boolean => "booleans".into(),
            _ => data.to_string(),
        }
    };
    let found = match_columns(path, &names, expect, options)?;
    let by_name = found.is_some();
    let fields: Vec<usize> = match found {
        Some(cols) => {
            if let Some(&c) = cols.iter().find(|&&c| kinds[c].is_none()) {
                return Err(err(format!(
                    "column {} holds {}, not numbers: {} need numbers (float, integer or timestamp)",
                    names[c],
                    type_of(c),
                    expect.what
                )));
            }
            cols
        }
        None if expect.columns.is_empty() && expect.dims.contains(&None) => {
            (0..names.len()).filter(|&c| kinds[c].is_some()).collect()
        }
        None => {
            if let Some(c) = (0..names.len()).find(|&c| kinds[c].is_none()) {
                return Err(err(format!(
                    "the columns ({}) are read by position, since none has the names of {} ({}), \
                     but column {} holds {}: rename the columns, or map them with --columns \
                     NAME=COLUMN",
                    names.join(","),
                    expect.what,
                    expect.names_text(),
                    names[c],
                    type_of(c)
                )));
            }
            (0..names.len()).collect()
        }
    };
    let dims = if by_name {
        expect.dims.iter().flatten().copied().collect()
    } else {
        resolve(&expect.dims, fields.len()).ok_or_else(|| {
            err(format!(
                "the table has {} numeric columns ({}), but {} need {}",
                fields.len(),
                fields
                    .iter()
                    .map(|&c| names[c].as_str())
                    .collect::<Vec<_>>()
                    .join(","),
                expect.what,
                expect.columns_text()
            ))
        })?
    };
    Ok(Selected {
        names: fields.iter().map(|&c| names[c].clone()).collect(),
        kinds: fields.iter().map(|&c| kinds[c].expect("numeric")).collect(),
        fields,
        dims,
        by_name,
    })
}

/// Checks that a later file of a dataset has the first file's columns, each of the same kind,
/// and returns where they are in its schema.
///
/// # Errors
/// A column missing, or of another kind.
fn same_columns(path: &Path, schema: &Schema, first: &Selected) -> Result<Vec<usize>, FileError> {
    first
        .names
        .iter()
        .zip(&first.kinds)
        .map(|(name, kind)| {
            let c = schema.index_of(name).map_err(|_| {
                FileError::new(
                    path,
                    format!(
                        "no column {name}, which the dataset's first file has: every file of a \
                         dataset needs the same columns"
                    ),
                )
            })?;
            match Kind::of(schema.field(c).data_type()) {
                Some(k) if k == *kind => Ok(c),
                _ => Err(FileError::new(
                    path,
                    format!(
                        "column {name} holds {}, unlike the dataset's first file: every file of \
                         a dataset needs the same column types",
                        schema.field(c).data_type()
                    ),
                )),
            }
        })
        .collect()
}

/// A value that cannot be read: at `row` (0-based) of value `column`, or about the table.
pub(super) enum ReadError {
    At {
        row: u64,
        column: usize,
        msg: String,
    },
    File(FileError),
}

/// A table's record batches read into rows.
pub(super) struct ColumnRows {
    batches: Batches,
    batch: Option<RecordBatch>,
    /// The next row of `batch` to hand out.
    offset: usize,
    kinds: Vec<Kind>,
}

impl ColumnRows {
    /// Rows of `batches`, whose columns are the values of a row of `kinds`, in order.
    fn new(batches: Batches, kinds: Vec<Kind>) -> ColumnRows {
        ColumnRows {
            batches,
            batch: None,
            offset: 0,
            kinds,
        }
    }

    /// The storage precision of the values read (see [`Selected::dtype`]).
    pub(super) fn dtype(&self) -> Dtype {
        if self.kinds.iter().all(|k| *k == Kind::Float(Dtype::F32)) {
            Dtype::F32
        } else {
            Dtype::F64
        }
    }

    /// Seconds per unit of value `k` when its column holds timestamps or durations.
    pub(super) fn unit(&self, k: usize) -> Option<f64> {
        match self.kinds.get(k) {
            Some(Kind::Time(s)) => Some(*s),
            _ => None,
        }
    }

    /// Whether value `k` is stored as integers (timestamps and durations included).
    pub(super) fn integer(&self, k: usize) -> bool {
        matches!(self.kinds.get(k), Some(Kind::Integer | Kind::Time(_)))
    }

    /// Moves to the batch holding the next row; `false` at the end.
    fn advance(&mut self) -> Result<bool, ReadError> {
        while self
            .batch
            .as_ref()
            .is_none_or(|b| self.offset >= b.num_rows())
        {
            match self.batches.next() {
                None => return Ok(false),
                Some(batch) => {
                    self.batch = Some(batch.map_err(ReadError::File)?);
                    self.offset = 0;
                }
            }
        }
        Ok(true)
    }

    /// Appends up to `max_rows` rows to `out` (each value converted once to `T`); `first` is the
    /// 0-based row of the next; returns the number of rows read.
    ///
    /// # Errors
    /// A null value; a batch that cannot be read.
    pub(super) fn read_as<T: Element>(
        &mut self,
        first: u64,
        max_rows: usize,
        out: &mut Vec<T>,
    ) -> Result<usize, ReadError> {
        let width = self.kinds.len();
        self.slices(first, max_rows, |batch, offset, n, _| {
            let start = out.len();
            out.resize(start + n * width, T::from_f64(0.0));
            let chunk = &mut out[start..];
            for (j, column) in batch.columns().iter().enumerate() {
                convert(column.as_ref(), offset, n, &mut chunk[j..], width);
            }
            Ok(())
        })
    }

    /// Appends up to `max_rows` values of a one-column table of integers (timestamps included)
    /// to `out`, exactly; returns the number read.
    ///
    /// # Errors
    /// As [`ColumnRows::read_as`].
    pub(super) fn read_integers(
        &mut self,
        first: u64,
        max_rows: usize,
        out: &mut Vec<i64>,
    ) -> Result<usize, ReadError> {
        self.slices(first, max_rows, |batch, offset, n, row| {
            integers(batch.column(0).as_ref(), offset, n, out).map_err(|msg| ReadError::At {
                row,
                column: 0,
                msg,
            })
        })
    }

    /// Hands `take` the next rows, up to `max_rows` in all, a batch's slice at a time (the
    /// batch, the slice's offset and length, and the 0-based row of its first, `first` being the
    /// next row's), each slice's nulls refused first; returns the number of rows handed out.
    fn slices(
        &mut self,
        first: u64,
        max_rows: usize,
        mut take: impl FnMut(&RecordBatch, usize, usize, u64) -> Result<(), ReadError>,
    ) -> Result<usize, ReadError> {
        let mut rows = 0;
        while rows < max_rows {
            if !self.advance()? {
                break;
            }
            let (batch, offset) = (self.batch.as_ref().expect("advanced"), self.offset);
            let n = (batch.num_rows() - offset).min(max_rows - rows);
            let row = first + rows as u64;
            for (j, column) in batch.columns().iter().enumerate() {
                nulls(column.as_ref(), offset, n).map_err(|i| ReadError::At {
                    row: row + i as u64,
                    column: j,
                    msg: "a null (missing) value: fill or drop the row".into(),
                })?;
            }
            take(batch, offset, n, row)?;
            self.offset = offset + n;
            rows += n;
        }
        Ok(rows)
    }
}

/// The index (from `offset`) of the first null among `n` values, as an error.
fn nulls(column: &dyn Array, offset: usize, n: usize) -> Result<(), usize> {
    if column.null_count() == 0 {
        return Ok(());
    }
    match (offset..offset + n).find(|&i| column.is_null(i)) {
        Some(i) => Err(i - offset),
        None => Ok(()),
    }
}

/// Copies `n` values of a primitive column from `offset` into every `stride`-th element of
/// `out`, each converted once by `f`.
fn copy<A: ArrowPrimitiveType, T: Element>(
    column: &PrimitiveArray<A>,
    offset: usize,
    n: usize,
    out: &mut [T],
    stride: usize,
    f: impl Fn(A::Native) -> T,
) {
    let values = &column.values()[offset..offset + n];
    for (o, &v) in out.iter_mut().step_by(stride).zip(values) {
        *o = f(v);
    }
}

/// Copies `n` values of a numeric column (see [`Kind`]) into every `stride`-th element of
/// `out`: floats converted once to `T`, integers through `f64` (exact below 2^53).
fn convert<T: Element>(column: &dyn Array, offset: usize, n: usize, out: &mut [T], stride: usize) {
    macro_rules! as_int {
        ($($t:ty),*) => {
            $(if let Some(c) = column.as_primitive_opt::<$t>() {
                return copy(c, offset, n, out, stride, |v| T::from_f64(v as f64));
            })*
        };
    }
    if let Some(c) = column.as_primitive_opt::<Float32Type>() {
        return copy(c, offset, n, out, stride, T::from_f32);
    }
    if let Some(c) = column.as_primitive_opt::<Float64Type>() {
        return copy(c, offset, n, out, stride, T::from_f64);
    }
    if let Some(c) = column.as_primitive_opt::<Float16Type>() {
        return copy(c, offset, n, out, stride, |v| T::from_f32(v.to_f32()));
    }
    as_int!(
        Int8Type,
        Int16Type,
        Int32Type,
        Int64Type,
        UInt8Type,
        UInt16Type,
        UInt32Type,
        UInt64Type,
        TimestampSecondType,
        TimestampMillisecondType,
        TimestampMicrosecondType,
        TimestampNanosecondType,
        DurationSecondType,
        DurationMillisecondType,
        DurationMicrosecondType,
        DurationNanosecondType
    );
    unreachable!("a selected column is numeric: {}", column.data_type());
}

/// Appends `n` values of an integer column from `offset` to `out`, exactly.
///
/// # Errors
/// A float column, or an unsigned value beyond `i64`.
fn integers(column: &dyn Array, offset: usize, n: usize, out: &mut Vec<i64>) -> Result<(), String> {
    macro_rules! as_int {
        ($($t:ty),*) => {
            $(if let Some(c) = column.as_primitive_opt::<$t>() {
                out.extend(c.values()[offset..offset + n].iter().map(|&v| i64::from(v)));
                return Ok(());
            })*
        };
    }
    as_int!(
        Int8Type,
        Int16Type,
        Int32Type,
        Int64Type,
        UInt8Type,
        UInt16Type,
        UInt32Type,
        TimestampSecondType,
        TimestampMillisecondType,
        TimestampMicrosecondType,
        TimestampNanosecondType,
        DurationSecondType,
        DurationMillisecondType,
        DurationMicrosecondType,
        DurationNanosecondType
    );
    if let Some(c) = column.as_primitive_opt::<UInt64Type>() {
        for &v in &c.values()[offset..offset + n] {
            out.push(i64::try_from(v).map_err(|_| format!("{v} is beyond a 64-bit integer"))?);
        }
        return Ok(());
    }
    Err(format!(
        "a column of {} is not integers",
        column.data_type()
    ))
}

/// An Arrow or Parquet failure reading `path`, as a file error.
fn failed(path: &Path, e: impl std::fmt::Display) -> FileError {
    FileError::new(path, format!("cannot read: {e}"))
}

/// A table opened: its rows, the columns chosen, and the row count when the file states it.
pub(super) struct Opened {
    pub rows: ColumnRows,
    pub selected: Selected,
    pub count: Option<u64>,
}
