//! CSV tables: a header row, then one row of numbers per record. Reading names the file, line and
//! column of anything that is not a number; writing goes to a temporary file beside the output,
//! renamed into place only when complete, so an output is never half written.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// A table of numbers read from a CSV file.
pub struct Table {
    pub path: PathBuf,
    pub header: Vec<String>,
    /// Row-major, `header.len()` values per row.
    pub values: Vec<f64>,
}

impl Table {
    pub fn rows(&self) -> usize {
        self.values.len() / self.header.len().max(1)
    }

    pub fn row(&self, i: usize) -> &[f64] {
        let c = self.header.len();
        &self.values[i * c..(i + 1) * c]
    }

    /// A message naming the file, the line and (when given) the column of data row `row`.
    pub fn at(&self, row: usize, column: Option<usize>) -> String {
        let col = column
            .map(|c| format!(", column {}", self.header[c]))
            .unwrap_or_default();
        format!(
            "{}: line {} (data row {}){col}",
            self.path.display(),
            row + 2,
            row + 1
        )
    }
}

/// Reads a CSV table of `what` whose column count passes `ok` (`need` says what it must be).
pub fn read(path: &Path, what: &str, need: &str, ok: impl Fn(usize) -> bool) -> Result<Table> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("cannot read {what} from {}", path.display()))?;
    let header: Vec<String> = reader
        .headers()
        .with_context(|| format!("{}: cannot read the header row", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    if header.is_empty() || !ok(header.len()) {
        bail!(
            "{}: the header has {} columns ({}), but {what} need {need}",
            path.display(),
            header.len(),
            header.join(",")
        );
    }
    let mut values = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let record = record
            .with_context(|| format!("{}: line {}: malformed CSV", path.display(), row + 2))?;
        if record.len() != header.len() {
            bail!(
                "{}: line {} (data row {}) has {} fields, the header has {}",
                path.display(),
                row + 2,
                row + 1,
                record.len(),
                header.len()
            );
        }
        for (c, field) in record.iter().enumerate() {
            let x: f64 = field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}: line {} (data row {}), column {}: {field:?} is not a number",
                    path.display(),
                    row + 2,
                    row + 1,
                    header[c]
                )
            })?;
            values.push(x);
        }
    }
    Ok(Table {
        path: path.to_path_buf(),
        header,
        values,
    })
}

/// Refuses an output path that is one of the inputs (an input is never overwritten).
pub fn check_output(out: &Path, inputs: &[&Path]) -> Result<()> {
    for input in inputs {
        let same = match (out.canonicalize(), input.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => out == *input,
        };
        if same {
            bail!(
                "the output {} is also an input: refusing to overwrite it",
                out.display()
            );
        }
    }
    Ok(())
}

/// Writes a table atomically: a temporary file in the output's folder, renamed when complete.
pub fn write(
    path: &Path,
    header: &[String],
    rows: usize,
    mut row: impl FnMut(usize, &mut Vec<f64>),
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let tmp = tempfile::NamedTempFile::new_in(dir)
        .with_context(|| format!("cannot write in {}", dir.display()))?;
    {
        let mut w = csv::Writer::from_writer(std::io::BufWriter::new(tmp.as_file()));
        w.write_record(header)?;
        let mut buf = Vec::with_capacity(header.len());
        let mut fields: Vec<String> = Vec::with_capacity(header.len());
        for i in 0..rows {
            buf.clear();
            row(i, &mut buf);
            fields.clear();
            fields.extend(buf.iter().map(|x| x.to_string()));
            w.write_record(&fields)?;
        }
        w.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    Ok(())
}
