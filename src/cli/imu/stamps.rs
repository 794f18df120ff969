//! Integer timestamps too large for `f64` (epoch nanoseconds, as EuRoC and ROS write them), read
//! as integers with the first subtracted before any conversion to floating point.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use anyhow::{Context as _, Result};
use quatflux::io::{CsvOptions, Expect, Place, Source};

/// The largest integer below which every integer is an `f64` (2^53): a `t` column of smaller
/// integers, read as `f64`, loses nothing, and neither does subtracting the first.
const EXACT_IN_F64: i64 = 1 << 53;

/// Integers read ahead from a Parquet or Arrow column.
const STAMP_ROWS: usize = 1 << 16;

/// A `t` column read a second time, as integers (the log's reader reads every value as a
/// float, which keeps only 256 ns of a timestamp of 1.4e18 ns): a CSV column's fields, or a
/// Parquet or Arrow column of integers or timestamps.
pub struct IntegerStamps {
    /// Where the source's rows are, for messages (a spooled standard input is named so).
    place: Place,
    rows: StampRows,
    /// The value of the source's rows that the column holds, for messages.
    value: usize,
    first: i64,
    /// Whether the first data row, read at opening, is still to be handed out.
    pending: bool,
}

/// Where the integers come from.
enum StampRows {
    Csv {
        reader: Box<csv::Reader<BufReader<File>>>,
        record: csv::ByteRecord,
        column: usize,
    },
    Columns {
        source: Box<Source>,
        /// Integers read ahead, and the next to hand out.
        buf: Vec<i64>,
        at: usize,
    },
}

impl IntegerStamps {
    /// Opens file column `column` of `source`, read again from `file` (its path, or where
    /// standard input was spooled), when its first data row is an integer that `f64` cannot
    /// hold exactly; `None` otherwise (the source's own reader is then exact) or for a format
    /// without integers. A CSV column's fields are parsed as integers; a Parquet or Arrow
    /// column of integers or timestamps is read as such.
    pub fn open(file: &Path, source: &Source, column: usize) -> Result<Option<IntegerStamps>> {
        let value = source
            .file_columns()
            .and_then(|c| c.iter().position(|&f| f == column))
            .unwrap_or(column);
        if source.is_integer(value) {
            return IntegerStamps::open_column(file, source, value);
        }
        let Some((delimiter, header)) = source.csv_layout() else {
            return Ok(None);
        };
        let name = source.path().display();
        let file = File::open(file).with_context(|| format!("{name}: cannot open"))?;
        // The source's own settings (delimiter, header), so that both see the same records.
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(header)
            .delimiter(delimiter)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(BufReader::with_capacity(1 << 16, file));
        let mut record = csv::ByteRecord::new();
        if !reader.read_byte_record(&mut record).unwrap_or(false) {
            return Ok(None);
        }
        let Some(first) = record.get(column).and_then(parse_integer) else {
            return Ok(None);
        };
        if first.unsigned_abs() < EXACT_IN_F64 as u64 {
            return Ok(None);
        }
        Ok(Some(IntegerStamps {
            place: source.place(),
            rows: StampRows::Csv {
                reader: Box::new(reader),
                record,
                column,
            },
            value,
            first,
            pending: true,
        }))
    }

    /// Opens the integer column of value `value` of the Parquet or Arrow `source` a second
    /// time, from `file`.
    fn open_column(file: &Path, source: &Source, value: usize) -> Result<Option<IntegerStamps>> {
        let name = source.header()[value].as_str();
        let expect = Expect::named("timestamps", &[&[name]]);
        let options = CsvOptions::default();
        let mut again = Source::open_as(file, source.format(), &expect, None, &options)?;
        let mut buf = Vec::new();
        if again.read_integers(STAMP_ROWS, &mut buf)? == 0
            || buf[0].unsigned_abs() < EXACT_IN_F64 as u64
        {
            return Ok(None);
        }
        Ok(Some(IntegerStamps {
            place: source.place(),
            first: buf[0],
            rows: StampRows::Columns {
                source: Box::new(again),
                buf,
                at: 1,
            },
            value,
            pending: true,
        }))
    }

    /// The first timestamp, in seconds (`factor` seconds per unit), rounded once.
    pub fn first_seconds(&self, factor: f64) -> f64 {
        self.first as f64 * factor
    }

    /// Reads the next `n` timestamps into `out` (cleared) as seconds after the first
    /// (`factor` seconds per unit); `start`: the 0-based data row of the first, for messages.
    pub fn read(&mut self, n: usize, factor: f64, start: u64, out: &mut Vec<f64>) -> Result<()> {
        out.clear();
        for k in 0..n {
            let value = if std::mem::take(&mut self.pending) {
                self.first
            } else {
                self.next(start + k as u64)?
            };
            // Exact in i64, then one rounding to f64 (nanoseconds after the first: exact to
            // 2^53 ns, 104 days).
            out.push((i128::from(value) - i128::from(self.first)) as f64 * factor);
        }
        Ok(())
    }

    /// The timestamp of data row `row` (0-based), the next one.
    fn next(&mut self, row: u64) -> Result<i64> {
        match &mut self.rows {
            StampRows::Csv {
                reader,
                record,
                column,
            } => {
                if !reader.read_byte_record(record)? {
                    return Err(self.place.error_at(row, None, "the log ended early").into());
                }
                let field = record.get(*column).unwrap_or_default();
                match parse_integer(field) {
                    Some(v) => Ok(v),
                    None => {
                        let e = self.place.error_at(
                            row,
                            Some(self.value),
                            format!(
                                "{:?} is not an integer, like the first timestamp (integer timestamps are read exactly)",
                                String::from_utf8_lossy(field)
                            ),
                        );
                        Err(e.into())
                    }
                }
            }
            StampRows::Columns { source, buf, at } => {
                if *at == buf.len() {
                    *at = 0;
                    if source.read_integers(STAMP_ROWS, buf)? == 0 {
                        return Err(self.place.error_at(row, None, "the table ended early").into());
                    }
                }
                *at += 1;
                Ok(buf[*at - 1])
            }
        }
    }
}

/// A field of decimal digits (an optional sign) as an integer.
fn parse_integer(field: &[u8]) -> Option<i64> {
    std::str::from_utf8(field).ok()?.parse().ok()
}
