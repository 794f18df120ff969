//! Integer timestamps too large for `f64` (epoch nanoseconds, as EuRoC and ROS write them), read
//! as integers with the first subtracted before any conversion to floating point.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use anyhow::{Context as _, Result};
use quatflux::io::{Place, Source};

/// The largest integer below which every integer is an `f64` (2^53): a `t` column of smaller
/// integers, read as `f64`, loses nothing, and neither does subtracting the first.
const EXACT_IN_F64: i64 = 1 << 53;

/// A CSV log's `t` column read a second time, as integers (the log's reader parses every field
/// as a float, which keeps only 256 ns of a timestamp of 1.4e18 ns).
pub struct IntegerStamps {
    /// Where the source's rows are, for messages (a spooled standard input is named so).
    place: Place,
    reader: csv::Reader<BufReader<File>>,
    record: csv::ByteRecord,
    column: usize,
    /// The value of the source's rows that `column` holds, for messages.
    value: usize,
    first: i64,
    /// Whether the first data row, read at opening, is still to be handed out.
    pending: bool,
}

impl IntegerStamps {
    /// Opens file column `column` of the CSV `source`, read again from `file` (its path, or
    /// where standard input was spooled), when its first data row is an integer that `f64`
    /// cannot hold exactly; `None` otherwise (the source's own reader is then exact) or for
    /// another format.
    pub fn open(file: &Path, source: &Source, column: usize) -> Result<Option<IntegerStamps>> {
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
        let value = source
            .file_columns()
            .and_then(|c| c.iter().position(|&f| f == column))
            .unwrap_or(column);
        Ok(Some(IntegerStamps {
            place: source.place(),
            reader,
            record,
            column,
            value,
            first,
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
            let row = start + k as u64;
            let value = if std::mem::take(&mut self.pending) {
                self.first
            } else {
                if !self.reader.read_byte_record(&mut self.record)? {
                    let e = self.place.error_at(row, None, "the log ended early");
                    return Err(e.into());
                }
                let field = self.record.get(self.column).unwrap_or_default();
                match parse_integer(field) {
                    Some(v) => v,
                    None => {
                        let e = self.place.error_at(
                            row,
                            Some(self.value),
                            format!(
                                "{:?} is not an integer, like the first timestamp (integer timestamps are read exactly)",
                                String::from_utf8_lossy(field)
                            ),
                        );
                        return Err(e.into());
                    }
                }
            };
            // Exact in i64, then one rounding to f64 (nanoseconds after the first: exact to
            // 2^53 ns, 104 days).
            out.push((i128::from(value) - i128::from(self.first)) as f64 * factor);
        }
        Ok(())
    }
}

/// A field of decimal digits (an optional sign) as an integer.
fn parse_integer(field: &[u8]) -> Option<i64> {
    std::str::from_utf8(field).ok()?.parse().ok()
}
