//! Integer timestamps too large for `f64` (epoch nanoseconds, as EuRoC and ROS write them), read
//! as integers with the first subtracted before any conversion to floating point.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use quatflux::io::Source;

/// The largest integer below which every integer is an `f64` (2^53): a `t` column of smaller
/// integers, read as `f64`, loses nothing, and neither does subtracting the first.
const EXACT_IN_F64: i64 = 1 << 53;

/// A CSV log's `t` column read a second time, as integers (the log's reader parses every field
/// as a float, which keeps only 256 ns of a timestamp of 1.4e18 ns).
pub struct IntegerStamps {
    path: PathBuf,
    reader: csv::Reader<BufReader<File>>,
    record: csv::ByteRecord,
    column: usize,
    first: i64,
    /// Whether the first data row, read at opening, is still to be handed out.
    pending: bool,
}

impl IntegerStamps {
    /// Opens file column `column` of the CSV `source` (at `path`) when its first data row is an
    /// integer that `f64` cannot hold exactly; `None` otherwise (the source's own reader is then
    /// exact) or for another format.
    pub fn open(path: &Path, source: &Source, column: usize) -> Result<Option<IntegerStamps>> {
        let Some((delimiter, header)) = source.csv_layout() else {
            return Ok(None);
        };
        let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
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
            path: path.to_path_buf(),
            reader,
            record,
            column,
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
            let line = start + k as u64 + 2;
            let value = if std::mem::take(&mut self.pending) {
                self.first
            } else {
                if !self.reader.read_byte_record(&mut self.record)? {
                    bail!("{}: line {line}: the log ended early", self.path.display());
                }
                let field = self.record.get(self.column).unwrap_or_default();
                match parse_integer(field) {
                    Some(v) => v,
                    None => bail!(
                        "{}: line {line}, column t: {:?} is not an integer, like the first timestamp (integer timestamps are read exactly)",
                        self.path.display(),
                        String::from_utf8_lossy(field)
                    ),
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
