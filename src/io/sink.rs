//! [`Sink`]: a table written in chunks to a temporary file and renamed into place when complete.

use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::{Dtype, Element, FileError, Format, npy, raw};

/// Refuses an output path that is one of the inputs (an input is never overwritten), and an
/// output whose folder does not exist.
///
/// # Errors
/// The output is an input, or its folder is missing.
pub fn check_output(out: &Path, inputs: &[&Path]) -> Result<(), FileError> {
    for input in inputs {
        let same = match (out.canonicalize(), input.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => out == *input,
        };
        if same {
            return Err(FileError::new(
                out,
                "the output is also an input: refusing to overwrite it",
            ));
        }
    }
    let dir = folder(out);
    if !dir.is_dir() {
        return Err(FileError::new(
            out,
            format!("the output folder {} does not exist", dir.display()),
        ));
    }
    super::npz::refuse_output(out)?;
    Format::of(out)?;
    Ok(())
}

/// The folder a file is in (`.` for a bare name).
fn folder(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// A table written in chunks of rows to a temporary file beside its destination, renamed into
/// place by [`Sink::finish`] only; dropped unfinished (an error, an interrupt), it leaves nothing.
pub struct Sink {
    path: PathBuf,
    tmp: tempfile::NamedTempFile,
    dtype: Dtype,
    width: usize,
    rows: u64,
    rows_out: RowsOut,
    /// One CSV field's text, reused for every field.
    text: String,
    /// Values converted to the file's dtype, reused for every chunk.
    bytes: Vec<u8>,
    /// Flush the file to the storage device before renaming it into place.
    durable: bool,
}

/// Where the rows go: CSV records, binary values after an NPY header, or raw binary values.
enum RowsOut {
    Csv(Box<::csv::Writer<BufWriter<File>>>),
    Npy {
        out: BufWriter<File>,
        dims: Vec<usize>,
        header_len: usize,
    },
    Raw(BufWriter<File>),
}

impl Sink {
    /// A table at `path` (format by extension) with rows of shape `dims` in precision `dtype`
    /// (a raw `.f32`/`.f64` file is always that precision); `header` names the CSV columns.
    ///
    /// # Errors
    /// An unknown extension, a missing folder, a file that cannot be created.
    pub fn create(
        path: &Path,
        header: &[String],
        dims: &[usize],
        dtype: Dtype,
    ) -> Result<Sink, FileError> {
        super::npz::refuse_output(path)?;
        let format = Format::of(path)?;
        let dir = folder(path);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".partial");
        // An ordinary file's permissions (0666 less the umask), not a temporary file's 0600.
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let tmp = builder
            .tempfile_in(dir)
            .map_err(|e| FileError::io(path, &format!("cannot write in {}", dir.display()), e))?;
        let file = tmp
            .as_file()
            .try_clone()
            .map_err(|e| FileError::io(path, "cannot write", e))?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        let (rows_out, dtype) = match format {
            Format::Csv => {
                let mut w = ::csv::Writer::from_writer(out);
                w.write_record(header)
                    .map_err(|e| FileError::new(path, format!("cannot write: {e}")))?;
                (RowsOut::Csv(Box::new(w)), dtype)
            }
            Format::Npy => {
                let text = npy::header_text(dtype, None, dims, None);
                out.write_all(&text)
                    .map_err(|e| FileError::io(path, "cannot write", e))?;
                let npy = RowsOut::Npy {
                    out,
                    dims: dims.to_vec(),
                    header_len: text.len(),
                };
                (npy, dtype)
            }
            Format::Raw(d) => (RowsOut::Raw(out), d),
        };
        Ok(Sink {
            path: path.to_path_buf(),
            tmp,
            dtype,
            width: dims.iter().product(),
            rows: 0,
            rows_out,
            text: String::new(),
            bytes: Vec::new(),
            durable: false,
        })
    }

    /// Whether [`Sink::finish`] flushes the file to the storage device (`fsync`) before renaming
    /// it into place, so that it survives a power loss; off by default, as for `cp`, numpy and
    /// pandas: a finished output is complete for every reader either way, and a failed or
    /// interrupted run leaves nothing.
    pub fn set_durable(&mut self, durable: bool) {
        self.durable = durable;
    }

    /// The precision values are written in.
    pub fn dtype(&self) -> Dtype {
        self.dtype
    }

    /// Appends rows (`width` values each) of `f64` (see [`Sink::write_as`]).
    ///
    /// # Errors
    /// A write failure (a full disk).
    pub fn write(&mut self, values: &[f64]) -> Result<(), FileError> {
        self.write_as(values)
    }

    /// Appends rows (`width` values each) of `T`: NPY and raw bytes straight from `values` when
    /// `T` is the file's dtype, else each value rounded once to it; CSV fields as the shortest
    /// text that reads back to each value at the lower of `T`'s and the file's precision.
    ///
    /// # Errors
    /// Values that are not whole rows; a write failure (a full disk).
    pub fn write_as<T: Element>(&mut self, values: &[T]) -> Result<(), FileError> {
        if !values.len().is_multiple_of(self.width.max(1)) {
            return Err(FileError::new(
                &self.path,
                format!(
                    "cannot write {} values as rows of {}: not a whole number of rows",
                    values.len(),
                    self.width
                ),
            ));
        }
        let fail =
            |e: &dyn std::fmt::Display| FileError::new(&self.path, format!("cannot write: {e}"));
        match &mut self.rows_out {
            RowsOut::Csv(w) => {
                super::csv::write_rows(w, values, self.width, self.dtype, &mut self.text)
                    .map_err(|e| fail(&e))?
            }
            RowsOut::Npy { out, .. } | RowsOut::Raw(out) => {
                raw::write_values(out, values, self.dtype, &mut self.bytes).map_err(|e| fail(&e))?
            }
        }
        self.rows += (values.len() / self.width.max(1)) as u64;
        Ok(())
    }

    /// Completes the file (the NPY header gets its row count), syncs it and renames it into place.
    /// Returns the number of rows written.
    ///
    /// # Errors
    /// A write failure, or a destination that cannot be replaced.
    pub fn finish(self) -> Result<u64, FileError> {
        let path = self.path;
        let fail = |e: &dyn std::fmt::Display| FileError::new(&path, format!("cannot write: {e}"));
        match self.rows_out {
            RowsOut::Csv(mut w) => w.flush().map_err(|e| fail(&e))?,
            RowsOut::Raw(mut out) => out.flush().map_err(|e| fail(&e))?,
            RowsOut::Npy {
                mut out,
                dims,
                header_len,
            } => {
                out.flush().map_err(|e| fail(&e))?;
                let text = npy::header_text(self.dtype, Some(self.rows), &dims, Some(header_len));
                let file = out.get_mut();
                file.seek(SeekFrom::Start(0)).map_err(|e| fail(&e))?;
                file.write_all(&text).map_err(|e| fail(&e))?;
            }
        }
        if self.durable {
            self.tmp.as_file().sync_all().map_err(|e| fail(&e))?;
        }
        self.tmp
            .persist(&path)
            .map_err(|e| FileError::new(&path, format!("cannot create: {}", e.error)))?;
        if self.durable {
            // The rename itself is on the device only once the folder is (a no-op elsewhere).
            #[cfg(unix)]
            File::open(folder(&path))
                .and_then(|dir| dir.sync_all())
                .map_err(|e| FileError::new(&path, format!("cannot flush its folder: {e}")))?;
        }
        Ok(self.rows)
    }
}
