//! CSV tables: a header row naming the columns, then one row of numbers per record.

use std::fs::File;
use std::io::{BufWriter, Read};
use std::path::Path;

use super::shape::{Expect, resolve};
use super::{Dtype, Element, FileError};

/// A CSV file after its header, read one record at a time into one reused record.
pub(super) struct CsvRows {
    reader: Box<csv::Reader<Box<dyn Read + Send>>>,
    record: csv::ByteRecord,
}

/// Reads the header of a CSV of rows as `expect` says: the rows, the column names, the row dims.
///
/// # Errors
/// An explicit shape (a CSV's header gives it), an unreadable or empty header, a column count
/// that does not fit.
pub(super) fn open(
    path: &Path,
    reader: Box<dyn Read + Send>,
    expect: &Expect,
    shape: Option<&[i64]>,
) -> Result<(CsvRows, Vec<String>, Vec<usize>), FileError> {
    let err = |msg: String| FileError::new(path, msg);
    if shape.is_some() {
        return Err(err(
            "a CSV file's header gives its columns: an explicit shape is only for raw .f32/.f64 \
             files"
                .into(),
        ));
    }
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(reader);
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
    let dims = resolve(&expect.dims, header.len()).ok_or_else(|| {
        err(format!(
            "the header has {} columns ({}), but {} need {}",
            header.len(),
            header.join(","),
            expect.what,
            expect.columns_text()
        ))
    })?;
    let rows = CsvRows {
        reader: Box::new(csv),
        record: csv::ByteRecord::new(),
    };
    Ok((rows, header, dims))
}

impl CsvRows {
    /// Bytes consumed so far.
    pub(super) fn position(&self) -> u64 {
        self.reader.position().byte()
    }

    /// Appends up to `max_rows` records to `out`, each field parsed straight into `T` (so an
    /// `f32` is rounded once, from the text); `first` is the 0-based data row of the next record.
    /// Returns the number of rows read.
    ///
    /// # Errors
    /// Malformed CSV, a record whose field count is not the header's, a field that is not a
    /// number.
    pub(super) fn read_as<T: Element>(
        &mut self,
        path: &Path,
        header: &[String],
        first: u64,
        max_rows: usize,
        out: &mut Vec<T>,
    ) -> Result<usize, FileError> {
        let width = header.len();
        let error = |row: u64, at: String, msg: String| FileError {
            path: path.to_path_buf(),
            at: Some(at),
            row: Some(row),
            msg,
        };
        let mut rows = 0;
        while rows < max_rows {
            let row = first + rows as u64;
            let more = self
                .reader
                .read_byte_record(&mut self.record)
                .map_err(|e| {
                    error(
                        row,
                        format!("line {}", row + 2),
                        format!("malformed CSV: {e}"),
                    )
                })?;
            if !more {
                break;
            }
            if self.record.len() != width {
                return Err(error(
                    row,
                    format!("line {} (data row {})", row + 2, row + 1),
                    format!(
                        "{} fields, but the header has {width} ({})",
                        self.record.len(),
                        header.join(",")
                    ),
                ));
            }
            for (c, field) in self.record.iter().enumerate() {
                let value = std::str::from_utf8(field)
                    .ok()
                    .and_then(|s| s.parse::<T>().ok());
                match value {
                    Some(x) => out.push(x),
                    None => {
                        return Err(error(
                            row,
                            format!(
                                "line {} (data row {}), column {}",
                                row + 2,
                                row + 1,
                                header[c]
                            ),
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
pub(super) fn write_rows<T: Element>(
    w: &mut csv::Writer<BufWriter<File>>,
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
