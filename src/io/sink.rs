//! [`Sink`]: a table written in chunks to a temporary file and renamed into place when complete,
//! or streamed to a pipe.

use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::columnar::{ColumnSink, Table};
use super::tum::{self, Field};
use super::{Codec, Dtype, Element, FileError, Format, is_stdio, npy, raw};

/// The most bytes of data an NPY output to a stream holds in memory by default (1 GiB): its
/// header, written first, holds the row count, known only at the end.
pub const MAX_PIPE_NPY_BYTES: u64 = 1 << 30;

/// Refuses an output path that is one of the inputs (an input is never overwritten), an output
/// whose folder does not exist, and standard input (`-`) given for more than one input.
/// An output of `-` (standard output) passes; its format, like that of a name without a known
/// extension, is checked when it is created.
///
/// # Errors
/// The output is an input, its folder is missing, or two inputs are `-`.
pub fn check_output(out: &Path, inputs: &[&Path]) -> Result<(), FileError> {
    let piped = inputs.iter().filter(|p| is_stdio(p)).count();
    if piped > 1 {
        return Err(FileError::new(
            Path::new("standard input"),
            format!(
                "given for {piped} inputs (-), but only one input can read it: save the others to \
                 files"
            ),
        ));
    }
    if is_stdio(out) {
        return Ok(());
    }
    for input in inputs.iter().filter(|p| !is_stdio(p)) {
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
    Ok(())
}

/// The folder a file is in (`.` for a bare name).
fn folder(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// A table written in chunks of rows: to a temporary file beside its destination, renamed into
/// place by [`Sink::finish`] only, so that dropped unfinished (an error, an interrupt) it leaves
/// nothing; or to a stream ([`Sink::to_stream`], standard output), which cannot be written
/// atomically: rows are written as they come, and a reader sees a run that fails midway as
/// output that ends early (the caller must then report the failure, e.g. by its exit status).
pub struct Sink {
    path: PathBuf,
    /// The temporary file renamed into place by `finish`; `None` for a stream.
    tmp: Option<tempfile::NamedTempFile>,
    dtype: Dtype,
    width: usize,
    rows: u64,
    rows_out: RowsOut,
    /// One CSV or TUM field's text, reused for every field.
    text: String,
    /// Values converted to the file's dtype, reused for every chunk.
    bytes: Vec<u8>,
    /// Flush the file to the storage device before renaming it into place.
    durable: bool,
    /// The time of TUM row `k`, for rows without one: `start + k·step`.
    times: Option<(f64, f64)>,
    /// The most bytes an NPY output to a stream holds.
    limit: u64,
}

/// Where the bytes go: the temporary file, or the stream.
type Out = BufWriter<Box<dyn Write + Send>>;

/// Where the rows go: CSV records, binary values after an NPY header (held in memory for a
/// stream, whose header cannot be rewritten), raw binary values, or TUM lines.
enum RowsOut {
    Csv(Box<::csv::Writer<Out>>),
    Npy {
        out: Out,
        dims: Vec<usize>,
        header_len: usize,
        held: Option<Vec<u8>>,
    },
    Raw(Out),
    Tum {
        out: Out,
        fields: [Field; 8],
    },
    Columns(Box<ColumnSink>),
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
        Sink::create_as(path, Format::of(path)?, header, dims, dtype)
    }

    /// A table at `path` as [`Sink::create`] makes it, in `format` whatever its extension; a
    /// TUM table's `header` names which TUM columns the rows hold (at least `qx qy qz qw`; the
    /// others are the time, see [`Sink::set_times`], and a zero translation).
    ///
    /// # Errors
    /// As [`Sink::create`]; rows that a TUM table cannot hold.
    pub fn create_as(
        path: &Path,
        format: Format,
        header: &[String],
        dims: &[usize],
        dtype: Dtype,
    ) -> Result<Sink, FileError> {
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
        Sink::start(path, Some(tmp), Box::new(file), format, header, dims, dtype)
    }

    /// A table streamed to `writer` (standard output, a pipe; `name` names it in messages) in
    /// `format`, as [`Sink::create_as`] would write it to a file. Rows go out as they are
    /// written, not atomically (see [`Sink`]); an NPY table is held in memory until
    /// [`Sink::finish`] knows its row count, up to [`MAX_PIPE_NPY_BYTES`] (see
    /// [`Sink::set_memory_limit`]).
    ///
    /// # Errors
    /// Rows that a TUM table cannot hold; a write failure.
    pub fn to_stream(
        name: &Path,
        writer: Box<dyn Write + Send>,
        format: Format,
        header: &[String],
        dims: &[usize],
        dtype: Dtype,
    ) -> Result<Sink, FileError> {
        Sink::start(name, None, writer, format, header, dims, dtype)
    }

    /// The sink of `format` writing to `writer`, renamed into place from `tmp` when one.
    fn start(
        path: &Path,
        tmp: Option<tempfile::NamedTempFile>,
        writer: Box<dyn Write + Send>,
        format: Format,
        header: &[String],
        dims: &[usize],
        dtype: Dtype,
    ) -> Result<Sink, FileError> {
        let fail = |e: &dyn std::fmt::Display| FileError::new(path, format!("cannot write: {e}"));
        let mut out = BufWriter::with_capacity(1 << 20, writer);
        let (rows_out, dtype) = match format {
            Format::Csv => {
                let mut w = ::csv::Writer::from_writer(out);
                w.write_record(header).map_err(|e| fail(&e))?;
                (RowsOut::Csv(Box::new(w)), dtype)
            }
            Format::Npy if tmp.is_none() => {
                let npy = RowsOut::Npy {
                    out,
                    dims: dims.to_vec(),
                    header_len: 0,
                    held: Some(Vec::new()),
                };
                (npy, dtype)
            }
            Format::Npy => {
                let text = npy::header_text(dtype, None, dims, None);
                out.write_all(&text).map_err(|e| fail(&e))?;
                let npy = RowsOut::Npy {
                    out,
                    dims: dims.to_vec(),
                    header_len: text.len(),
                    held: None,
                };
                (npy, dtype)
            }
            Format::Raw(d) => (RowsOut::Raw(out), d),
            Format::Tum => {
                let fields = tum::layout(path, header)?;
                (RowsOut::Tum { out, fields }, dtype)
            }
            Format::Parquet | Format::Arrow | Format::ArrowStream => {
                let width: usize = dims.iter().product();
                if header.len() != width {
                    return Err(FileError::new(
                        path,
                        format!(
                            "{} column names for rows of {width} values: a table names every column",
                            header.len()
                        ),
                    ));
                }
                // A pipe cannot be sought: Arrow goes to it in the stream format.
                let table = match format {
                    Format::Parquet => Table::Parquet,
                    Format::Arrow if tmp.is_some() => Table::IpcFile,
                    _ => Table::IpcStream,
                };
                let sink = ColumnSink::new(table, out, header, dtype).map_err(|e| fail(&e))?;
                (RowsOut::Columns(Box::new(sink)), dtype)
            }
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
            times: None,
            limit: MAX_PIPE_NPY_BYTES,
        })
    }

    /// Whether [`Sink::finish`] flushes the file to the storage device (`fsync`) before renaming
    /// it into place, so that it survives a power loss; off by default, as for `cp`, numpy and
    /// pandas: a finished output is complete for every reader either way, and a failed or
    /// interrupted run leaves nothing. No effect on a stream.
    pub fn set_durable(&mut self, durable: bool) {
        self.durable = durable;
    }

    /// The time written in a TUM row that has none: `start + k·step` for row `k` (0-based).
    pub fn set_times(&mut self, start: f64, step: f64) {
        self.times = Some((start, step));
    }

    /// The most bytes of data an NPY table written to a stream holds in memory (its header,
    /// written first, holds the row count); beyond it a write is refused.
    pub fn set_memory_limit(&mut self, bytes: u64) {
        self.limit = bytes;
    }

    /// How a Parquet or Arrow output's values are compressed (Parquet: snappy unless set, as
    /// pandas writes it; Arrow: uncompressed unless set); before the first rows.
    ///
    /// # Errors
    /// Another format, rows already written, or snappy for Arrow (which has zstd and lz4).
    pub fn set_codec(&mut self, codec: Codec) -> Result<(), FileError> {
        match &mut self.rows_out {
            RowsOut::Columns(c) => c
                .set_codec(codec)
                .map_err(|e| FileError::new(&self.path, e)),
            _ => Err(FileError::new(
                &self.path,
                "only Parquet and Arrow outputs are compressed",
            )),
        }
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
    /// `T` is the file's dtype, else each value rounded once to it; CSV and TUM fields as the
    /// shortest text that reads back to each value at the lower of `T`'s and the file's
    /// precision.
    ///
    /// # Errors
    /// Values that are not whole rows; a write failure (a full disk, a closed pipe); TUM rows
    /// without times; an NPY stream over its memory limit.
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
        let as_f32 = self.dtype == Dtype::F32 || T::DTYPE == Dtype::F32;
        match &mut self.rows_out {
            RowsOut::Csv(w) => {
                super::csv::write_rows(w, values, self.width, self.dtype, &mut self.text)
                    .map_err(|e| fail(&e))?
            }
            RowsOut::Npy {
                held: Some(held), ..
            } => {
                raw::write_values(held, values, self.dtype, &mut self.bytes)
                    .map_err(|e| fail(&e))?;
                if held.len() as u64 > self.limit {
                    return Err(FileError::new(
                        &self.path,
                        format!(
                            "an NPY output to a pipe is held in memory until its row count is known (NPY's header \
                             holds it), and this one is over the {} MiB limit: write it to a file, or \
                             stream it as raw f32/f64 or CSV",
                            self.limit >> 20
                        ),
                    ));
                }
            }
            RowsOut::Npy { out, .. } | RowsOut::Raw(out) => {
                raw::write_values(out, values, self.dtype, &mut self.bytes).map_err(|e| fail(&e))?
            }
            RowsOut::Columns(c) => c.write_as(values).map_err(|e| fail(&e))?,
            RowsOut::Tum { out, fields } => {
                let times = match (fields[0], self.times) {
                    (Field::Time, None) => {
                        return Err(FileError::new(
                            &self.path,
                            "a TUM row needs a time, and these rows have none: write CSV, NPY \
                             or raw instead",
                        ));
                    }
                    (_, times) => times.unwrap_or((0.0, 0.0)),
                };
                let (width, first) = (self.width, self.rows);
                tum::write_rows(
                    out,
                    values,
                    width,
                    fields,
                    times,
                    first,
                    as_f32,
                    &mut self.text,
                )
                .map_err(|e| fail(&e))?
            }
        }
        self.rows += (values.len() / self.width.max(1)) as u64;
        Ok(())
    }

    /// Completes the table (the NPY header gets its row count) and, for a file, syncs it (see
    /// [`Sink::set_durable`]) and renames it into place. Returns the number of rows written.
    ///
    /// # Errors
    /// A write failure, or a destination that cannot be replaced.
    pub fn finish(self) -> Result<u64, FileError> {
        let path = self.path;
        let fail = |e: &dyn std::fmt::Display| FileError::new(&path, format!("cannot write: {e}"));
        match self.rows_out {
            RowsOut::Csv(mut w) => w.flush().map_err(|e| fail(&e))?,
            RowsOut::Raw(mut out) | RowsOut::Tum { mut out, .. } => {
                out.flush().map_err(|e| fail(&e))?
            }
            RowsOut::Columns(c) => c.finish().map_err(|e| fail(&e))?,
            RowsOut::Npy {
                mut out,
                dims,
                held: Some(held),
                ..
            } => {
                let text = npy::header_text(self.dtype, Some(self.rows), &dims, None);
                out.write_all(&text).map_err(|e| fail(&e))?;
                out.write_all(&held).map_err(|e| fail(&e))?;
                out.flush().map_err(|e| fail(&e))?;
            }
            RowsOut::Npy {
                mut out,
                dims,
                header_len,
                held: None,
            } => {
                out.flush().map_err(|e| fail(&e))?;
                let text = npy::header_text(self.dtype, Some(self.rows), &dims, Some(header_len));
                let mut file = self.tmp.as_ref().expect("an NPY file has one").as_file();
                file.seek(SeekFrom::Start(0)).map_err(|e| fail(&e))?;
                file.write_all(&text).map_err(|e| fail(&e))?;
            }
        }
        let Some(tmp) = self.tmp else {
            return Ok(self.rows);
        };
        if self.durable {
            tmp.as_file().sync_all().map_err(|e| fail(&e))?;
        }
        tmp.persist(&path)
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
