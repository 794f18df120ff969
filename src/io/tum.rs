//! TUM trajectories as evo and the TUM RGB-D tools write them: one `t tx ty tz qx qy qz qw`
//! row per line, fields separated by spaces or tabs, `#` comment lines and blank lines skipped,
//! no header.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

use super::shape::Expect;
use super::{Element, FileError};

/// The columns of a TUM row, in order.
pub const TUM_COLUMNS: [&str; 8] = ["t", "tx", "ty", "tz", "qx", "qy", "qz", "qw"];

/// A TUM file read one line at a time, the expected columns picked from each row.
pub(super) struct TumRows {
    reader: Box<dyn BufRead + Send>,
    /// The TUM column of each value of a row, in the expected order.
    cols: Vec<usize>,
    /// Lines read so far (the line of the last row read).
    line: u64,
    /// Bytes read so far.
    bytes: u64,
    /// One line's bytes, reused.
    text: Vec<u8>,
}

/// Opens a TUM trajectory for rows as `expect` says: quaternions (`qx qy qz qw`), vectors
/// (`tx ty tz`), or any of the columns named by their TUM names; returns the rows, the name of
/// each value and the file column of each.
///
/// # Errors
/// An explicit shape, or an expectation that names no TUM column (a TUM file has no header to
/// read by position from).
pub(super) fn open(
    path: &Path,
    reader: Box<dyn Read + Send>,
    expect: &Expect,
    shape: Option<&[i64]>,
    rename: &[(String, String)],
) -> Result<(TumRows, Vec<String>, Vec<usize>), FileError> {
    let err = |msg: String| FileError::new(path, msg);
    if shape.is_some() {
        return Err(err(
            "a TUM trajectory's rows are always `t tx ty tz qx qy qz qw`: an explicit shape is \
             only for raw .f32/.f64 files"
                .into(),
        ));
    }
    let find = |name: &str| {
        TUM_COLUMNS
            .iter()
            .position(|c| c.eq_ignore_ascii_case(name))
    };
    let plain_vectors = expect.columns.len() == 3
        && expect
            .columns
            .iter()
            .zip(["x", "y", "z"])
            .all(|(n, c)| n[0] == c);
    let mut cols = Vec::new();
    for names in &expect.columns {
        let renamed = rename
            .iter()
            .rev()
            .find(|(k, _)| k.eq_ignore_ascii_case(&names[0]));
        let found = match renamed {
            Some((_, h)) => find(h),
            None => names.iter().find_map(|n| find(n)).or_else(|| {
                // Plain vectors are the translations.
                plain_vectors
                    .then(|| find(&format!("t{}", names[0])))
                    .flatten()
            }),
        };
        match found {
            Some(c) => cols.push(c),
            None => {
                return Err(err(format!(
                    "a TUM trajectory holds the columns {}: it has no {} for {} ({}); give them in \
                     a CSV, NPY or raw file",
                    TUM_COLUMNS.join(" "),
                    renamed.map_or(names[0].as_str(), |(_, h)| h.as_str()),
                    expect.what,
                    expect.names_text()
                )));
            }
        }
    }
    if cols.is_empty() {
        return Err(err(format!(
            "a TUM trajectory (t tx ty tz qx qy qz qw) cannot hold {}: give them in a CSV, NPY or \
             raw file",
            expect.what
        )));
    }
    let header = cols.iter().map(|&c| TUM_COLUMNS[c].to_string()).collect();
    let rows = TumRows {
        reader: Box::new(BufReader::with_capacity(1 << 20, reader)),
        cols: cols.clone(),
        line: 0,
        bytes: 0,
        text: Vec::new(),
    };
    Ok((rows, header, cols))
}

impl TumRows {
    /// Bytes consumed so far.
    pub(super) fn position(&self) -> u64 {
        self.bytes
    }

    /// Appends up to `max_rows` rows to `out`, the expected columns in the expected order;
    /// `first` is the 0-based data row of the next one. Returns the number of rows read.
    ///
    /// # Errors
    /// A line that is not 8 fields, a field that is not a number (every field is checked, the
    /// ones not kept too), a read failure; each named by line and column.
    pub(super) fn read_as<T: Element>(
        &mut self,
        path: &Path,
        first: u64,
        max_rows: usize,
        out: &mut Vec<T>,
    ) -> Result<usize, FileError> {
        let mut rows = 0;
        while rows < max_rows {
            let row = first + rows as u64;
            self.text.clear();
            let line = self.line + 1;
            let error = |at: String, msg: String| FileError {
                path: path.to_path_buf(),
                at: Some(at),
                row: Some(row),
                msg,
            };
            let got = self
                .reader
                .read_until(b'\n', &mut self.text)
                .map_err(|e| error(format!("line {line}"), format!("cannot read: {e}")))?;
            if got == 0 {
                break;
            }
            self.line = line;
            self.bytes += got as u64;
            let text = std::str::from_utf8(&self.text).map_err(|_| {
                error(
                    format!("line {line}"),
                    "not text: a TUM trajectory is lines of numbers".into(),
                )
            })?;
            let text = text.trim();
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            let mut fields: [&str; 8] = [""; 8];
            let mut count = 0;
            for field in text.split_ascii_whitespace() {
                if count < 8 {
                    fields[count] = field;
                }
                count += 1;
            }
            if count != 8 {
                return Err(error(
                    format!("line {line} (data row {})", row + 1),
                    format!(
                        "{count} fields, but a TUM row has 8 ({}) separated by spaces",
                        TUM_COLUMNS.join(" ")
                    ),
                ));
            }
            for (c, field) in fields.iter().enumerate() {
                if field.parse::<f64>().is_err() {
                    return Err(error(
                        format!(
                            "line {line} (data row {}), column {}",
                            row + 1,
                            TUM_COLUMNS[c]
                        ),
                        format!("{field:?} is not a number"),
                    ));
                }
            }
            for &c in &self.cols {
                // Parsed straight into `T`, so an f32 is rounded once, from the text.
                out.push(
                    fields[c]
                        .parse::<T>()
                        .ok()
                        .expect("checked as a number above"),
                );
            }
            rows += 1;
        }
        Ok(rows)
    }
}

/// Where each field of a TUM row written comes from.
#[derive(Clone, Copy, Debug)]
pub(super) enum Field {
    /// This value of the row written.
    Value(usize),
    /// The row's time, from the sink's times.
    Time,
    /// Zero (a translation the rows do not have).
    Zero,
}

/// The source of each TUM field for rows whose values are named `header` (a subset of the TUM
/// columns holding at least the quaternion).
///
/// # Errors
/// A name that is no TUM column, or no quaternion.
pub(super) fn layout(path: &Path, header: &[String]) -> Result<[Field; 8], FileError> {
    let mut fields = [Field::Zero; 8];
    fields[0] = Field::Time;
    for (i, name) in header.iter().enumerate() {
        match TUM_COLUMNS
            .iter()
            .position(|c| c.eq_ignore_ascii_case(name))
        {
            Some(c) => fields[c] = Field::Value(i),
            None => {
                return Err(FileError::new(
                    path,
                    format!(
                        "a TUM trajectory holds {}: this command writes {}, which it cannot hold; \
                         write CSV, NPY or raw instead",
                        TUM_COLUMNS.join(" "),
                        header.join(",")
                    ),
                ));
            }
        }
    }
    if !(4..8).all(|c| matches!(fields[c], Field::Value(_))) {
        return Err(FileError::new(
            path,
            format!(
                "a TUM trajectory's rows hold orientations (qx qy qz qw); this command writes {}",
                header.join(",")
            ),
        ));
    }
    Ok(fields)
}

/// Writes rows of `width` values as TUM lines, each field as the shortest text that reads back
/// to it (at f32 precision when `as_f32`), the time of row `k` being `times.0 + k·times.1`.
///
/// # Errors
/// A write failure.
#[allow(clippy::too_many_arguments)]
pub(super) fn write_rows<T: Element>(
    out: &mut dyn Write,
    values: &[T],
    width: usize,
    fields: &[Field; 8],
    times: (f64, f64),
    first: u64,
    as_f32: bool,
    text: &mut String,
) -> std::io::Result<()> {
    use std::fmt::Write as _;
    for (k, row) in values.chunks_exact(width.max(1)).enumerate() {
        text.clear();
        for (c, field) in fields.iter().enumerate() {
            if c > 0 {
                text.push(' ');
            }
            match *field {
                Field::Value(i) if as_f32 => write!(text, "{:?}", row[i].to_f32()),
                Field::Value(i) => write!(text, "{:?}", row[i].to_f64()),
                Field::Time => write!(text, "{:?}", times.0 + (first + k as u64) as f64 * times.1),
                Field::Zero => write!(text, "0"),
            }
            .expect("formatting into a String cannot fail");
        }
        text.push('\n');
        out.write_all(text.as_bytes())?;
    }
    Ok(())
}
