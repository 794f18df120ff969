//! CSV tables: a header row naming the columns, then one row of numbers per record; the columns
//! a command needs are found by name (in any order, others ignored), or read by position.

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use super::shape::{Expect, resolve};
use super::{Dtype, Element, FileError};

/// How a CSV file is read: its header, its delimiter, and other names for expected columns.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsvOptions {
    /// Whether the first line is a header (else columns are read by position).
    pub header: bool,
    /// The field delimiter; `None`: `,` `;` or tab, whichever the first line holds most of.
    pub delimiter: Option<u8>,
    /// Expected column names (the first of each list of [`Expect::columns`]) mapped to the
    /// header names that hold them, case-insensitive (`("qw", "W")`).
    pub rename: Vec<(String, String)>,
}

impl Default for CsvOptions {
    fn default() -> CsvOptions {
        CsvOptions {
            header: true,
            delimiter: None,
            rename: Vec::new(),
        }
    }
}

/// A CSV file after its header, read one record at a time into one reused record.
pub(super) struct CsvRows {
    reader: Box<csv::Reader<Box<dyn Read + Send>>>,
    record: csv::ByteRecord,
    /// The field delimiter used, and whether the first line is a header.
    pub(super) layout: (u8, bool),
    /// The file column of each value of a row, in the expected order.
    cols: Vec<usize>,
    /// The header's column names, for the fields-count message.
    file_header: Vec<String>,
    /// The line of data row 0 (2 after a header, 1 without).
    line0: u64,
    /// The line the next record should start on.
    next_line: u64,
}

/// A CSV file opened: its rows, a name per value of a row, the row dims, the columns found by
/// name.
pub(super) struct Opened {
    pub rows: CsvRows,
    pub header: Vec<String>,
    pub dims: Vec<usize>,
    /// The file column of each value, when found by name.
    pub columns: Option<Vec<usize>>,
}

/// The delimiter of a header line: `,` `;` or tab, whichever it holds most of (`,` for none).
fn detect_delimiter(line: &[u8]) -> u8 {
    let count = |d: u8| line.iter().filter(|&&b| b == d).count();
    let mut best = b',';
    for d in [b';', b'\t'] {
        if count(d) > count(best) {
            best = d;
        }
    }
    best
}

/// Reads the header of a CSV of rows as `expect` says (see [`CsvOptions`]).
///
/// # Errors
/// An explicit shape (a CSV's header gives it), an unreadable or empty header, a first line of
/// numbers (no header), a header that lacks a needed column or has a column count that does not
/// fit.
pub(super) fn open(
    path: &Path,
    reader: Box<dyn Read + Send>,
    expect: &Expect,
    shape: Option<&[i64]>,
    options: &CsvOptions,
) -> Result<Opened, FileError> {
    let err = |msg: String| FileError::new(path, msg);
    if shape.is_some() {
        return Err(err(
            "a CSV file's header gives its columns: an explicit shape is only for raw .f32/.f64 \
             files"
                .into(),
        ));
    }
    // The first line is read ahead to choose the delimiter, then put back in front.
    let mut buffered = BufReader::new(reader);
    let mut first = Vec::new();
    buffered
        .read_until(b'\n', &mut first)
        .map_err(|e| err(format!("cannot read the header row: {e}")))?;
    let delimiter = options
        .delimiter
        .unwrap_or_else(|| detect_delimiter(&first));
    let reader: Box<dyn Read + Send> = Box::new(std::io::Cursor::new(first).chain(buffered));
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(options.header)
        .delimiter(delimiter)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(reader);
    // Without a header this is the first record, which is still read as a row.
    let header: Vec<String> = csv
        .headers()
        .map_err(|e| err(format!("cannot read the header row: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    if header.is_empty() || header.iter().all(String::is_empty) {
        return Err(err(format!(
            "empty: no header row (a CSV of {} needs a header, then one row per record)",
            expect.what
        )));
    }
    let width = header.len();
    let suggest = if expect.columns.is_empty() {
        String::new()
    } else {
        format!(" such as `{}`", expect.names_text())
    };
    if options.header && header.iter().all(|h| h.parse::<f64>().is_ok()) {
        return Err(err(format!(
            "the first line ({}) is numbers, not a header naming the columns: add a header{suggest}, or read the columns by position (--no-header)",
            header.join(",")
        )));
    }
    let count_error = || {
        err(format!(
            "the header has {} columns ({}), but {} need {}",
            width,
            header.join(","),
            expect.what,
            expect.columns_text()
        ))
    };
    let cols = if options.header {
        match_columns(path, &header, expect, options)?
    } else {
        None
    };
    let by_name = cols.clone();
    let (cols, dims, names) = match cols {
        Some(cols) => {
            let names = cols.iter().map(|&c| header[c].clone()).collect();
            let dims = expect.dims.iter().flatten().copied().collect();
            (cols, dims, names)
        }
        None => {
            let dims = resolve(&expect.dims, width).ok_or_else(count_error)?;
            let names = if options.header {
                header.clone()
            } else {
                (1..=width).map(|i| i.to_string()).collect()
            };
            ((0..width).collect(), dims, names)
        }
    };
    let rows = CsvRows {
        reader: Box::new(csv),
        record: csv::ByteRecord::new(),
        layout: (delimiter, options.header),
        cols,
        file_header: if options.header {
            header
        } else {
            names.clone()
        },
        line0: if options.header { 2 } else { 1 },
        next_line: if options.header { 2 } else { 1 },
    };
    Ok(Opened {
        rows,
        header: names,
        dims,
        columns: by_name,
    })
}
/// The file column of each expected value, found by name (`None`: by position, when the
/// expectation names no columns, or the header none of them and is not of quaternions, whose
/// order is never guessed).
///
/// # Errors
/// A needed column missing (naming those expected and those found), or named twice.
pub(super) fn match_columns(
    path: &Path,
    header: &[String],
    expect: &Expect,
    options: &CsvOptions,
) -> Result<Option<Vec<usize>>, FileError> {
    if expect.columns.is_empty() {
        return Ok(None);
    }
    let err = |msg: String| FileError::new(path, msg);
    let at = |f: &dyn Fn(&str) -> bool| -> Vec<usize> {
        (0..header.len()).filter(|&c| f(&header[c])).collect()
    };
    let mut cols = Vec::with_capacity(expect.columns.len());
    let mut missing = Vec::new();
    let mut renamed = false;
    for names in &expect.columns {
        let rename = options
            .rename
            .iter()
            .rev()
            .find(|(k, _)| k.eq_ignore_ascii_case(&names[0]));
        let found = match rename {
            Some((_, h)) => {
                renamed = true;
                let exact = at(&|x| x == h);
                if exact.is_empty() {
                    at(&|x| x.eq_ignore_ascii_case(h))
                } else {
                    exact
                }
            }
            None => names
                .iter()
                .map(|n| at(&|x| expect.same(x, n)))
                .find(|c| !c.is_empty())
                .unwrap_or_default(),
        };
        match found[..] {
            [c] => cols.push(c),
            [] => missing.push(rename.map_or(names[0].clone(), |(k, h)| format!("{h} (for {k})"))),
            [a, b, ..] => {
                return Err(err(format!(
                    "columns {} and {} are both named {:?}: rename one, or map the one to read with --columns {}=NAME",
                    a + 1,
                    b + 1,
                    header[a],
                    names[0]
                )));
            }
        }
    }
    if missing.is_empty() {
        for (i, &c) in cols.iter().enumerate() {
            if let Some(j) = cols[..i].iter().position(|&x| x == c) {
                return Err(err(format!(
                    "column {:?} is given for two values ({} and {})",
                    header[c], expect.columns[j][0], expect.columns[i][0]
                )));
            }
        }
        return Ok(Some(cols));
    }
    let known = |h: &String| {
        expect
            .columns
            .iter()
            .flatten()
            .any(|n| h.eq_ignore_ascii_case(n))
    };
    if !renamed && !expect.order_by_name() && !expect.exact_case && !header.iter().any(known) {
        // None of the names: the columns are read by position when their count fits. Never for
        // quaternions or Euler angles, whose order (`w` first? `roll,pitch,yaw` for `ZYX`?) would
        // be a guess.
        return Ok(None);
    }
    let aliases: Vec<&str> = expect
        .columns
        .iter()
        .filter_map(|n| n.get(1).map(String::as_str))
        .collect();
    let aliases = if aliases.len() == expect.columns.len() {
        format!(" (or {})", aliases.join(","))
    } else {
        String::new()
    };
    let case = if expect.exact_case && header.iter().any(known) {
        " (names match in case: the axes of ZYX and zyx differ)"
    } else {
        ""
    };
    Err(err(format!(
        "no column {}: {} need the columns {}{aliases}{case}, the header has {}; add or rename the columns, or map them with --columns NAME=HEADER",
        missing.join(", "),
        expect.what,
        expect.names_text(),
        header.join(",")
    )))
}

impl CsvRows {
    /// Bytes consumed so far.
    pub(super) fn position(&self) -> u64 {
        self.reader.position().byte()
    }

    /// The line of data row 0 (2 after a header, 1 without).
    pub(super) fn line0(&self) -> u64 {
        self.line0
    }

    /// Appends up to `max_rows` records to `out`, the fields of the expected columns parsed
    /// straight into `T` (so an `f32` is rounded once, from the text) in the expected order;
    /// `first` is the 0-based data row of the next record, `header` a name per value. Returns
    /// the number of rows read.
    ///
    /// # Errors
    /// Malformed CSV, a blank line between rows, a record whose field count is not the
    /// header's, a field that is not a number.
    pub(super) fn read_as<T: Element>(
        &mut self,
        path: &Path,
        header: &[String],
        first: u64,
        max_rows: usize,
        out: &mut Vec<T>,
    ) -> Result<usize, FileError> {
        let width = self.file_header.len();
        let error = |row: u64, at: String, msg: String| FileError {
            path: path.to_path_buf(),
            at: Some(at),
            row: Some(row),
            msg,
        };
        let mut rows = 0;
        while rows < max_rows {
            let row = first + rows as u64;
            let next = self.next_line;
            let more = self
                .reader
                .read_byte_record(&mut self.record)
                .map_err(|e| error(row, format!("line {next}"), format!("malformed CSV: {e}")))?;
            if !more {
                // Blank lines after the last row hold no row: they are left as they are.
                break;
            }
            // The csv crate skips blank lines: the record's own line is the reader's line after
            // it, less the record's lines, so that no row goes missing unseen with them.
            let end = self.reader.position().line();
            let inner = self
                .record
                .as_slice()
                .iter()
                .filter(|&&b| b == b'\n')
                .count() as u64;
            let line = end.saturating_sub(1 + inner).max(next);
            self.next_line = end;
            if line > next {
                return Err(error(
                    row,
                    format!("line {next}"),
                    format!(
                        "a blank line between rows (data row {row} above, data row {} on line {line}): remove it, or put the missing row there",
                        row + 1
                    ),
                ));
            }
            let place = |c: Option<usize>| {
                let col = c
                    .map(|c| format!(", column {}", header[c]))
                    .unwrap_or_default();
                format!("line {line} (data row {}){col}", row + 1)
            };
            if self.record.len() != width {
                return Err(error(
                    row,
                    place(None),
                    format!(
                        "{} fields, but the header has {width} ({})",
                        self.record.len(),
                        self.file_header.join(",")
                    ),
                ));
            }
            for (c, &col) in self.cols.iter().enumerate() {
                let field = &self.record[col];
                let value = std::str::from_utf8(field)
                    .ok()
                    .and_then(|s| s.parse::<T>().ok());
                match value {
                    Some(x) => out.push(x),
                    None => {
                        return Err(error(
                            row,
                            place(Some(c)),
                            format!("{:?} is not a number", String::from_utf8_lossy(field)),
                        ));
                    }
                }
            }
            rows += 1;
        }
        Ok(rows)
    }
}

/// Writes `values` as CSV records of `width` fields, each the shortest text that reads back to
/// the value at the lower of `T`'s precision and `dtype` (an `f32` as `0.1`, not as the `f64`
/// expansion of its value); `text` is the reused formatting buffer.
///
/// # Errors
/// A write failure.
pub(super) fn write_rows<T: Element, W: std::io::Write>(
    w: &mut csv::Writer<W>,
    values: &[T],
    width: usize,
    dtype: Dtype,
    text: &mut String,
) -> csv::Result<()> {
    use std::fmt::Write as _;
    let as_f32 = dtype == Dtype::F32 || T::DTYPE == Dtype::F32;
    for row in values.chunks_exact(width.max(1)) {
        for &x in row {
            text.clear();
            // Debug: the shortest text that reads back to the same value, with an exponent for
            // very small or large magnitudes (Display never has one).
            if as_f32 {
                write!(text, "{:?}", x.to_f32())
            } else {
                write!(text, "{:?}", x.to_f64())
            }
            .expect("formatting into a String cannot fail");
            w.write_field(text.as_bytes())?;
        }
        w.write_record(None::<&[u8]>)?;
    }
    Ok(())
}
