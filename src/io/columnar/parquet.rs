//! Parquet files and datasets (a folder of Parquet files, read in order of their names), read
//! one record batch at a time, only the needed columns decoded.

use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};

use super::{BATCH_ROWS, ColumnRows, Opened, failed, same_columns, select};
use crate::io::csv::CsvOptions;
use crate::io::shape::Expect;
use crate::io::{FileError, is_stdio};

/// Opens a Parquet file, or a folder of them (a dataset: every file with the same columns,
/// read in order of their names), for rows as `expect` says.
///
/// # Errors
/// A file that is not Parquet or cannot be read; columns that do not fit (see
/// [`select`]); a dataset file without the first's columns; a folder holding no Parquet file,
/// or partition subfolders (`key=value/`, whose key would be lost).
pub(in crate::io) fn open(
    path: &Path,
    expect: &Expect,
    shape: Option<&[i64]>,
    options: &CsvOptions,
) -> Result<Opened, FileError> {
    if is_stdio(path) {
        return Err(FileError::new(
            path,
            "a Parquet file cannot be read from a pipe (its schema is in its footer, at the \
             end): save it to a file, or pipe Arrow IPC (--format-in arrow)",
        ));
    }
    let files = if path.is_dir() {
        dataset(path)?
    } else {
        vec![path.to_path_buf()]
    };
    let (first, builder) = reader(&files[0])?;
    let selected = select(&files[0], builder.schema(), expect, shape, options)?;
    // Every file's footer is read up front: a dataset whose files disagree is refused before
    // any row is read.
    let mut count = first;
    let mut fields = vec![selected.fields.clone()];
    for file in &files[1..] {
        let (rows, builder) = reader(file)?;
        fields.push(same_columns(file, builder.schema(), &selected)?);
        count += rows;
    }
    let kinds = selected.kinds.clone();
    let batches = DatasetBatches {
        files: files.into_iter().zip(fields).collect(),
        next: 0,
        reader: None,
        order: Vec::new(),
    };
    Ok(Opened {
        rows: ColumnRows::new(Box::new(batches), kinds),
        selected,
        count: Some(count),
    })
}

/// The Parquet files of a dataset folder, in order of their names (Spark's `_SUCCESS`, hidden
/// and checksum files left out).
///
/// # Errors
/// An unreadable folder, one without Parquet files, or with partition subfolders.
fn dataset(dir: &Path) -> Result<Vec<PathBuf>, FileError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| FileError::new(dir, format!("cannot list: {e}")))?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| FileError::new(dir, format!("cannot list: {e}")))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || name.starts_with('_') {
            continue;
        }
        if path.is_dir() {
            return Err(FileError::new(
                dir,
                format!(
                    "holds a subfolder ({name}): a partitioned dataset's folder names carry \
                     values (key=value) that would be lost; give one partition's folder, or \
                     write the dataset without partitions"
                ),
            ));
        }
        if name.to_ascii_lowercase().ends_with(".parquet") {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(FileError::new(
            dir,
            "a folder read as a Parquet dataset, but it holds no .parquet file",
        ));
    }
    files.sort();
    Ok(files)
}

/// A Parquet file's row count and reader builder.
fn reader(path: &Path) -> Result<(u64, ParquetRecordBatchReaderBuilder<File>), FileError> {
    let file = File::open(path).map_err(|e| FileError::new(path, format!("cannot open: {e}")))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| FileError::new(path, format!("not a readable Parquet file: {e}")))?;
    let rows = builder.metadata().file_metadata().num_rows().max(0) as u64;
    Ok((rows, builder))
}

/// The batches of every file of a dataset in turn, each holding the values of a row in order.
struct DatasetBatches {
    /// Each file, with the schema field of each value in it.
    files: Vec<(PathBuf, Vec<usize>)>,
    /// The next file to open.
    next: usize,
    /// The file being read: its path and reader.
    reader: Option<(PathBuf, ParquetRecordBatchReader)>,
    /// The column of the decoded batch that holds each value.
    order: Vec<usize>,
}

impl DatasetBatches {
    /// Opens the next file, decoding only the values' columns.
    fn open_next(&mut self) -> Result<bool, FileError> {
        let Some((path, fields)) = self.files.get(self.next) else {
            return Ok(false);
        };
        self.next += 1;
        let (_, builder) = reader(path)?;
        let mask = ProjectionMask::roots(builder.parquet_schema(), fields.iter().copied());
        let reader = builder
            .with_projection(mask)
            .with_batch_size(BATCH_ROWS)
            .build()
            .map_err(|e| failed(path, e))?;
        // Decoded columns come in the file's order; each value's is its rank among them.
        let mut sorted = fields.clone();
        sorted.sort_unstable();
        self.order = fields
            .iter()
            .map(|f| sorted.binary_search(f).expect("a projected field"))
            .collect();
        self.reader = Some((path.clone(), reader));
        Ok(true)
    }
}

impl Iterator for DatasetBatches {
    type Item = Result<RecordBatch, FileError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some((path, reader)) = &mut self.reader {
                match reader.next() {
                    Some(batch) => {
                        let batch = batch
                            .and_then(|b| b.project(&self.order))
                            .map_err(|e| failed(path, e));
                        return Some(batch);
                    }
                    None => self.reader = None,
                }
            }
            match self.open_next() {
                Ok(true) => {}
                Ok(false) => return None,
                Err(e) => return Some(Err(e)),
            }
        }
    }
}
