//! [`Source`]: a table of rows read in chunks from a CSV, NPY, raw or TUM file, or a pipe.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use super::columnar::{self, ColumnRows, ReadError};
pub use super::csv::CsvOptions;
use super::csv::CsvRows;
use super::raw::BinaryRows;
use super::shape::Expect;
use super::tum::TumRows;
use super::{Dtype, Element, FileError, Format, csv, npy, raw, tum};

/// A table read in chunks of rows.
pub struct Source {
    path: PathBuf,
    format: Format,
    dims: Vec<usize>,
    width: usize,
    rows: Option<u64>,
    header: Vec<String>,
    columns: Option<Vec<usize>>,
    next_row: u64,
    len: u64,
    rows_in: RowsIn,
}

/// Where the rows come from: CSV records, TUM lines, binary values after an NPY header or
/// from the start of a raw file, or the record batches of a Parquet or Arrow table.
enum RowsIn {
    Csv(CsvRows),
    Tum(TumRows),
    Binary(BinaryRows),
    Columns(ColumnRows),
}

impl Source {
    /// Opens `path` (format by extension) for rows as `expect` says; `shape` is the explicit
    /// shape of a raw file (`[-1, 3]`, `[1000, 3]`; -1 for as many rows as the file holds).
    ///
    /// # Errors
    /// A missing or unreadable file, an unknown extension, a header or shape that does not fit.
    pub fn open(path: &Path, expect: &Expect, shape: Option<&[i64]>) -> Result<Source, FileError> {
        Source::open_with(path, expect, shape, &CsvOptions::default())
    }

    /// Opens `path` as [`Source::open`] does, a CSV file read as `options` says.
    ///
    /// # Errors
    /// As [`Source::open`], and a CSV header that lacks a needed column or is numbers.
    pub fn open_with(
        path: &Path,
        expect: &Expect,
        shape: Option<&[i64]>,
        options: &CsvOptions,
    ) -> Result<Source, FileError> {
        // An array of an .npz archive (`file.npz:name`) streams out of the archive as NPY.
        if let Some((archive, name)) = super::npz::split(path) {
            let (reader, len) = super::npz::open_member(path, &archive, name.as_deref())?;
            return Source::from_reader(path, reader, len, Format::Npy, expect, shape);
        }
        Source::open_as(path, Format::of(path)?, expect, shape, options)
    }

    /// Reads a table of `format` from any reader of `len` bytes (`path` names it in messages).
    ///
    /// # Errors
    /// As [`Source::open`].
    pub fn from_reader(
        path: &Path,
        reader: Box<dyn Read + Send>,
        len: u64,
        format: Format,
        expect: &Expect,
        shape: Option<&[i64]>,
    ) -> Result<Source, FileError> {
        let csv = CsvOptions::default();
        Source::from_reader_with(path, reader, len, format, expect, shape, &csv)
    }

    /// Reads a table as [`Source::from_reader`] does, a CSV one as `options` says.
    ///
    /// # Errors
    /// As [`Source::open_with`].
    pub fn from_reader_with(
        path: &Path,
        reader: Box<dyn Read + Send>,
        len: u64,
        format: Format,
        expect: &Expect,
        shape: Option<&[i64]>,
        options: &CsvOptions,
    ) -> Result<Source, FileError> {
        Source::build(path, reader, Some(len), format, expect, shape, options)
    }

    /// Reads a table of `format` from a stream of unknown length, read once from start to end
    /// (standard input, a pipe; `name` names it in messages): CSV and TUM as from a file, NPY
    /// trusted to hold the rows its header states (a Fortran-order array is held in memory, up
    /// to [`MAX_FORTRAN_BYTES`](super::MAX_FORTRAN_BYTES)), raw rows read up to the end (or the
    /// row count of `shape`). An `.npz` archive needs a seekable file and cannot be read so.
    ///
    /// # Errors
    /// As [`Source::open_with`]; a stream that ends inside a row is an error when that row is
    /// read.
    pub fn from_stream(
        name: &Path,
        reader: Box<dyn Read + Send>,
        format: Format,
        expect: &Expect,
        shape: Option<&[i64]>,
        options: &CsvOptions,
    ) -> Result<Source, FileError> {
        Source::build(name, reader, None, format, expect, shape, options)
    }

    /// Opens `path` as a table of `format`, whatever its extension says.
    ///
    /// # Errors
    /// As [`Source::open_with`].
    pub fn open_as(
        path: &Path,
        format: Format,
        expect: &Expect,
        shape: Option<&[i64]>,
        options: &CsvOptions,
    ) -> Result<Source, FileError> {
        // Parquet and Arrow files are read where they are: a Parquet footer is at the end.
        let opened = match format {
            Format::Parquet => Some(columnar::open_parquet(path, expect, shape, options)?),
            Format::Arrow | Format::ArrowStream => {
                Some(columnar::open_ipc_file(path, expect, shape, options)?)
            }
            _ => None,
        };
        if let Some(opened) = opened {
            let len = std::fs::metadata(path).map_or(0, |m| m.len());
            return Ok(Source::of_columns(path, format, opened, Some(len)));
        }
        let file = File::open(path).map_err(|e| FileError::io(path, "cannot open", e))?;
        let len = file
            .metadata()
            .map_err(|e| FileError::io(path, "cannot read", e))?
            .len();
        let reader: Box<dyn Read + Send> = Box::new(BufReader::with_capacity(1 << 20, file));
        Source::from_reader_with(path, reader, len, format, expect, shape, options)
    }

    /// The Parquet or Arrow table `opened`, of `len` bytes when known.
    fn of_columns(
        path: &Path,
        format: Format,
        opened: columnar::Opened,
        len: Option<u64>,
    ) -> Source {
        let selected = opened.selected;
        Source {
            path: path.to_path_buf(),
            format,
            width: selected.names.len(),
            dims: selected.dims,
            rows: opened.count,
            columns: selected.by_name.then_some(selected.fields),
            header: selected.names,
            next_row: 0,
            len: len.unwrap_or(0),
            rows_in: RowsIn::Columns(opened.rows),
        }
    }

    /// The table of `format` in `reader`, of `len` bytes when known.
    fn build(
        path: &Path,
        reader: Box<dyn Read + Send>,
        len: Option<u64>,
        format: Format,
        expect: &Expect,
        shape: Option<&[i64]>,
        options: &CsvOptions,
    ) -> Result<Source, FileError> {
        let mut columns = None;
        let (rows_in, header, dims, rows) = match format {
            Format::Parquet => {
                return Err(FileError::new(
                    path,
                    "a Parquet table cannot be read from a stream (its schema is in its footer, \
                     at the end): save it to a file, or stream Arrow IPC (arrows)",
                ));
            }
            Format::Arrow | Format::ArrowStream => {
                let opened = columnar::open_ipc_stream(path, reader, expect, shape, options)?;
                return Ok(Source::of_columns(path, format, opened, len));
            }
            Format::Csv => {
                let opened = csv::open(path, reader, expect, shape, options)?;
                columns = opened.columns;
                (
                    RowsIn::Csv(opened.rows),
                    Some(opened.header),
                    opened.dims,
                    None,
                )
            }
            Format::Npy => {
                let (body, dims, rows) = npy::open(path, reader, len, expect)?;
                (RowsIn::Binary(body), None, dims, Some(rows))
            }
            Format::Raw(dtype) => {
                let (body, dims, rows) = raw::open(path, reader, len, dtype, expect, shape)?;
                (RowsIn::Binary(body), None, dims, rows)
            }
            Format::Tum => {
                let (body, names, cols) = tum::open(path, reader, expect, shape, &options.rename)?;
                columns = Some(cols);
                let dims = vec![names.len()];
                (RowsIn::Tum(body), Some(names), dims, None)
            }
        };
        let width = dims.iter().product();
        let header = header.unwrap_or_else(|| (0..width).map(|i| format!("column {i}")).collect());
        Ok(Source {
            path: path.to_path_buf(),
            format,
            dims,
            width,
            rows,
            header,
            columns,
            next_row: 0,
            len: len.unwrap_or(0),
            rows_in,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its format.
    pub fn format(&self) -> Format {
        self.format
    }

    /// The storage precision of an NPY or raw file, and of a Parquet or Arrow table's columns
    /// read (`F32` when all are floats of at most 32 bits); `None` for CSV and TUM.
    pub fn dtype(&self) -> Option<Dtype> {
        match &self.rows_in {
            RowsIn::Csv(_) | RowsIn::Tum(_) => None,
            RowsIn::Binary(b) => Some(b.dtype()),
            RowsIn::Columns(c) => Some(c.dtype()),
        }
    }

    /// Seconds per unit of value `k` of a row when its column holds Arrow timestamps or
    /// durations, or the NPY array is `datetime64` or `timedelta64` (which carry their unit);
    /// `None` for any other column or format.
    pub fn column_unit(&self, k: usize) -> Option<f64> {
        match &self.rows_in {
            RowsIn::Columns(c) => c.unit(k),
            RowsIn::Binary(b) if k < self.width => b.unit(),
            _ => None,
        }
    }

    /// Whether value `k` of a row is stored as integers (a Parquet or Arrow integer, timestamp
    /// or duration column; an NPY array of integers), which [`Source::read_integers`] reads
    /// exactly.
    pub fn is_integer(&self, k: usize) -> bool {
        match &self.rows_in {
            RowsIn::Columns(c) => c.integer(k),
            RowsIn::Binary(b) => k < self.width && b.integer(),
            _ => false,
        }
    }

    /// Reads up to `max_rows` values of a one-value row of integers (see
    /// [`Source::is_integer`]) into `out` (cleared first), exactly: epoch nanoseconds keep every
    /// nanosecond, where `f64` keeps 256 ns. Returns the number read, 0 at the end.
    ///
    /// # Errors
    /// A row of more than one value, or not of integers; a null value; a read failure.
    pub fn read_integers(
        &mut self,
        max_rows: usize,
        out: &mut Vec<i64>,
    ) -> Result<usize, FileError> {
        out.clear();
        let first = self.next_row;
        let rows = match &mut self.rows_in {
            RowsIn::Columns(c) if self.width == 1 && c.integer(0) => {
                match c.read_integers(first, max_rows, out) {
                    Ok(rows) => rows,
                    Err(e) => return Err(self.place_error(e)),
                }
            }
            // An NPY array states its row count: the rows left, up to `max_rows`.
            RowsIn::Binary(b) if self.width == 1 && b.integer() => {
                let left = self.rows.unwrap_or(0) - first;
                let rows = (max_rows as u64).min(left) as usize;
                b.read_integers(&self.path, first, 1, rows, out)?;
                rows
            }
            _ => {
                return Err(FileError::new(
                    &self.path,
                    "integers are read from a Parquet or Arrow column of integers or timestamps, \
                     or an NPY array of integers, one value per row, only",
                ));
            }
        };
        self.next_row += rows as u64;
        Ok(rows)
    }

    /// A columnar read error placed in this file.
    fn place_error(&self, e: ReadError) -> FileError {
        match e {
            ReadError::At { row, column, msg } => self.error_at(row, Some(column), msg),
            ReadError::File(e) => e,
        }
    }

    /// The shape of one row (the free dimension resolved).
    pub fn dims(&self) -> &[usize] {
        &self.dims
    }

    /// Values per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The number of rows, when the file says it up front (NPY, raw files).
    pub fn rows(&self) -> Option<u64> {
        self.rows
    }

    /// The name of each value of a row (its CSV header name, or `column i`).
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Whether the values of a row are in the expected order because the header named them
    /// (then a quaternion's order is the header's, whatever a scalar-first setting says);
    /// `false` when they are read by position (NPY, raw, a CSV without names).
    pub fn by_name(&self) -> bool {
        self.columns.is_some()
    }

    /// The file column of each value of a row, when the header named them.
    pub fn file_columns(&self) -> Option<&[usize]> {
        self.columns.as_deref()
    }

    /// For a CSV file, its field delimiter and whether its first line is a header (what a second
    /// reader of the same file must use); `None` for another format.
    pub fn csv_layout(&self) -> Option<(u8, bool)> {
        match &self.rows_in {
            RowsIn::Csv(c) => Some(c.layout),
            _ => None,
        }
    }

    /// Rows read so far.
    pub fn rows_read(&self) -> u64 {
        self.next_row
    }

    /// The file's size in bytes (0 for a stream of unknown length).
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the file is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Bytes consumed so far (for progress).
    pub fn position(&self) -> u64 {
        match &self.rows_in {
            RowsIn::Csv(c) => c.position(),
            RowsIn::Tum(t) => t.position(),
            RowsIn::Binary(b) => b.position(self.next_row, self.width),
            // Rows decoded so far, as a share of the file.
            RowsIn::Columns(_) => match self.rows {
                Some(n) if n > 0 => (self.len as f64 * self.next_row as f64 / n as f64) as u64,
                _ => 0,
            },
        }
    }

    /// Where data row `row` (0-based) and column `column` are, in words.
    pub fn at(&self, row: u64, column: Option<usize>) -> String {
        self.place().at(row, column)
    }

    /// An error at data row `row`.
    pub fn error_at(&self, row: u64, column: Option<usize>, msg: impl Into<String>) -> FileError {
        self.place().error_at(row, column, msg)
    }

    /// What places a row in this file (its path, format and header), to keep where the source
    /// itself has moved (e.g. to a reading thread).
    pub fn place(&self) -> Place {
        Place {
            path: self.path.clone(),
            format: self.format,
            header: self.header.clone(),
            line0: match &self.rows_in {
                RowsIn::Csv(c) => c.line0(),
                RowsIn::Tum(_) | RowsIn::Binary(_) | RowsIn::Columns(_) => 0,
            },
        }
    }

    /// Reads up to `max_rows` rows into `out` as `f64` (see [`Source::read_as`]).
    ///
    /// # Errors
    /// As [`Source::read_as`].
    pub fn read(&mut self, max_rows: usize, out: &mut Vec<f64>) -> Result<usize, FileError> {
        self.read_as(max_rows, out)
    }

    /// Reads up to `max_rows` rows into `out` (cleared first, its capacity kept; `width` values
    /// per row) as `T`; returns the number of rows read, 0 at the end. Binary values of `T`'s
    /// dtype are read straight into `out`, others converted once; CSV fields are parsed
    /// straight into `T`.
    ///
    /// # Errors
    /// A non-numeric CSV field, a ragged row, malformed CSV, a read failure.
    pub fn read_as<T: Element>(
        &mut self,
        max_rows: usize,
        out: &mut Vec<T>,
    ) -> Result<usize, FileError> {
        out.clear();
        let first = self.next_row;
        let rows = match &mut self.rows_in {
            RowsIn::Csv(c) => c.read_as(&self.path, &self.header, first, max_rows, out)?,
            RowsIn::Tum(t) => t.read_as(&self.path, first, max_rows, out)?,
            RowsIn::Columns(c) => match c.read_as(first, max_rows, out) {
                Ok(rows) => rows,
                Err(e) => return Err(self.place_error(e)),
            },
            RowsIn::Binary(b) if self.rows.is_none() => {
                b.read_rows_as(&self.path, first, max_rows, self.width, out)?
            }
            RowsIn::Binary(b) => {
                let left = self.rows.unwrap_or(0) - first;
                let rows = (max_rows as u64).min(left) as usize;
                b.read_as(&self.path, first, rows * self.width, out)?;
                rows
            }
        };
        self.next_row += rows as u64;
        Ok(rows)
    }

    /// Counts the rows left without keeping them (to name both lengths when two inputs differ).
    ///
    /// # Errors
    /// As [`Source::read`].
    pub fn count_rest(&mut self) -> Result<u64, FileError> {
        let mut buf = Vec::new();
        while self.read(1 << 16, &mut buf)? > 0 {}
        Ok(self.next_row)
    }
}

/// Where rows of a [`Source`] are, in words: its path, format and column names.
#[derive(Clone, Debug)]
pub struct Place {
    path: PathBuf,
    format: Format,
    header: Vec<String>,
    /// The line of a CSV's data row 0.
    line0: u64,
}

impl Place {
    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where data row `row` (0-based) and column `column` are, in words: data rows counted from
    /// 1 in every format (`line 14 (data row 13)` in a CSV, `data row 13 (index 12)` in a
    /// binary file, whose readers index from 0), and so are a binary file's columns.
    pub fn at(&self, row: u64, column: Option<usize>) -> String {
        let named = |c: usize| {
            self.header
                .get(c)
                .map(|name| format!(", column {name}"))
                .unwrap_or_default()
        };
        match self.format {
            Format::Csv => {
                let col = column.map(named).unwrap_or_default();
                format!("line {} (data row {}){col}", row + self.line0, row + 1)
            }
            // Comment lines may come between TUM rows: the row is counted, not its line.
            Format::Tum => format!(
                "data row {}{}",
                row + 1,
                column.map(named).unwrap_or_default()
            ),
            // A table's rows are numbered as a binary file's (its index is pandas' `iloc`); its
            // columns have names.
            Format::Parquet | Format::Arrow | Format::ArrowStream => format!(
                "{}{}",
                binary_row(row),
                column.map(named).unwrap_or_default()
            ),
            // A binary file's columns have no names: numbered as its rows are.
            _ => match column {
                Some(c) => format!("{}, column {} (index {c})", binary_row(row), c + 1),
                None => binary_row(row),
            },
        }
    }

    /// An error at data row `row`.
    pub fn error_at(&self, row: u64, column: Option<usize>, msg: impl Into<String>) -> FileError {
        FileError {
            path: self.path.clone(),
            at: Some(self.at(row, column)),
            row: Some(row),
            msg: msg.into(),
        }
    }
}

/// Row `row` (0-based) of a binary file in words: its data row counted from 1, as in a CSV, and
/// the 0-based index that numpy gives it (`data row 13 (index 12)`).
pub(super) fn binary_row(row: u64) -> String {
    format!("data row {} (index {row})", row + 1)
}
