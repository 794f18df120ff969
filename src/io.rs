//! Files of rows of numbers, read in chunks and written atomically, so that an input far larger
//! than memory streams through in bounded memory and an output is never half written.
//!
//! Formats, chosen by extension:
//! - `.csv`: a header row, then one row of numbers per record (fields may be quoted);
//! - `.npy`: NumPy's format, float32 or float64, C order (the header is parsed by `npyz`, checked,
//!   and pickled object arrays are refused);
//! - `.f32` / `.f64`: raw little-endian floats, no header: the shape comes from what the command
//!   reads (3 values per vector, …) or from an explicit shape (`-1,K,4`).
//!
//! Every error is a [`FileError`] naming the file and, where it applies, the row and the column.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// A file's storage precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// IEEE binary32.
    F32,
    /// IEEE binary64.
    F64,
}

impl Dtype {
    /// Bytes per value.
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 => 4,
            Dtype::F64 => 8,
        }
    }
}

/// A file format, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values with a header row.
    Csv,
    /// NumPy `.npy`.
    Npy,
    /// Raw little-endian floats (`.f32`, `.f64`).
    Raw(Dtype),
}

impl Format {
    /// The format of `path`, by its extension.
    ///
    /// # Errors
    /// An extension that is none of `.csv`, `.npy`, `.f32`, `.f64`.
    pub fn of(path: &Path) -> Result<Format, FileError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("csv") => Ok(Format::Csv),
            Some("npy") => Ok(Format::Npy),
            Some("f32") => Ok(Format::Raw(Dtype::F32)),
            Some("f64") => Ok(Format::Raw(Dtype::F64)),
            _ => Err(FileError::new(
                path,
                "unknown format: the file name must end in .csv, .npy, .f32 (raw little-endian \
                 float32) or .f64",
            )),
        }
    }
}

/// A file that cannot be read or written, with the place in it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {}{msg}", path.display(), at.as_deref().map(|a| format!("{a}: ")).unwrap_or_default())]
pub struct FileError {
    /// The file.
    pub path: PathBuf,
    /// Where in it (`line 5 (data row 4), column gx`, `row 12`), when it applies.
    pub at: Option<String>,
    /// The 0-based data row, when it applies.
    pub row: Option<u64>,
    /// What is wrong.
    pub msg: String,
}

impl FileError {
    /// An error about the whole file.
    pub fn new(path: &Path, msg: impl Into<String>) -> FileError {
        FileError {
            path: path.to_path_buf(),
            at: None,
            row: None,
            msg: msg.into(),
        }
    }

    fn io(path: &Path, what: &str, e: std::io::Error) -> FileError {
        FileError::new(path, format!("{what}: {e}"))
    }
}

/// What a command expects of an input.
#[derive(Clone, Debug)]
pub struct Expect {
    /// What the rows are, for messages ("quaternions").
    pub what: String,
    /// The shape of one row; `None` marks the one dimension left free (the K of `(N, K, 4)`, or
    /// any column count). A CSV row holds the product of these values.
    pub dims: Vec<Option<usize>>,
    /// A one-row NPY array may be stored without its row axis (`(4,)` for one quaternion).
    pub single: bool,
}

impl Expect {
    /// Rows of `width` values (`what` names them in messages).
    pub fn rows(what: &str, width: usize) -> Expect {
        Expect {
            what: what.into(),
            dims: vec![Some(width)],
            single: false,
        }
    }

    fn fixed(&self) -> usize {
        self.dims.iter().flatten().product()
    }

    fn shape_text(&self) -> String {
        let dims: Vec<String> = self
            .dims
            .iter()
            .map(|d| d.map_or("K".into(), |d| d.to_string()))
            .collect();
        format!("(N, {})", dims.join(", "))
    }
}

/// A table read in chunks of rows.
pub struct Source {
    path: PathBuf,
    format: Format,
    dtype: Option<Dtype>,
    dims: Vec<usize>,
    width: usize,
    rows: Option<u64>,
    header: Vec<String>,
    next_row: u64,
    len: u64,
    body: Body,
}

enum Body {
    Csv {
        reader: Box<csv::Reader<Box<dyn Read>>>,
        record: csv::ByteRecord,
    },
    Binary {
        reader: Box<dyn Read>,
        dtype: Dtype,
        big_endian: bool,
        start: u64,
        buf: Vec<u8>,
    },
}

/// The largest NPY header read (NumPy writes about a hundred bytes; a corrupt length field must
/// not make the reader allocate gigabytes).
const MAX_NPY_HEADER: usize = 1 << 20;

impl Source {
    /// Opens `path` (format by extension) for rows as `expect` says; `shape` is the explicit
    /// shape of a raw file (`[-1, 3]`, `[1000, 3]`; -1 for as many rows as the file holds).
    ///
    /// # Errors
    /// A missing or unreadable file, an unknown extension, a header or shape that does not fit.
    pub fn open(path: &Path, expect: &Expect, shape: Option<&[i64]>) -> Result<Source, FileError> {
        let format = Format::of(path)?;
        let file = File::open(path).map_err(|e| FileError::io(path, "cannot open", e))?;
        let len = file
            .metadata()
            .map_err(|e| FileError::io(path, "cannot read", e))?
            .len();
        let reader: Box<dyn Read> = Box::new(BufReader::with_capacity(1 << 20, file));
        Source::from_reader(path, reader, len, format, expect, shape)
    }

    /// Reads a table of `format` from any reader of `len` bytes (`path` names it in messages).
    ///
    /// # Errors
    /// As [`Source::open`].
    pub fn from_reader(
        path: &Path,
        mut reader: Box<dyn Read>,
        len: u64,
        format: Format,
        expect: &Expect,
        shape: Option<&[i64]>,
    ) -> Result<Source, FileError> {
        let mut source = Source {
            path: path.to_path_buf(),
            format,
            dtype: None,
            dims: Vec::new(),
            width: 0,
            rows: None,
            header: Vec::new(),
            next_row: 0,
            len,
            body: Body::Csv {
                reader: Box::new(csv::Reader::from_reader(Box::new(std::io::empty()))),
                record: csv::ByteRecord::new(),
            },
        };
        let err = |msg: String| FileError::new(path, msg);
        match format {
            Format::Csv => {
                if shape.is_some() {
                    return Err(err(
                        "--shape is for raw .f32/.f64 inputs; a CSV file has a header".into(),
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
                        columns_text(expect)
                    ))
                })?;
                source.width = header.len();
                source.dims = dims;
                source.header = header;
                source.body = Body::Csv {
                    reader: Box::new(csv),
                    record: csv::ByteRecord::new(),
                };
            }
            Format::Npy => {
                let (dtype, big_endian, shape, start) = npy_header(path, &mut reader, len)?;
                let (rows, dims) = npy_rows(&shape, expect).ok_or_else(|| {
                    err(format!(
                        "shape {} does not fit {}: expected {}",
                        shape_tuple(&shape),
                        expect.what,
                        expect.shape_text()
                    ))
                })?;
                let width: usize = dims.iter().product();
                let need = rows
                    .checked_mul(width as u64 * dtype.size() as u64)
                    .and_then(|b| b.checked_add(start))
                    .ok_or_else(|| {
                        err(format!("corrupt: shape {} overflows", shape_tuple(&shape)))
                    })?;
                if len < need {
                    return Err(err(format!(
                        "truncated: the header says {rows} rows of {width} values ({need} bytes in \
                         all), but the file has {len} bytes"
                    )));
                }
                if len > need {
                    return Err(err(format!(
                        "corrupt: {} bytes past the end of the {rows} rows the header describes",
                        len - need
                    )));
                }
                source.set_binary(reader, dtype, big_endian, start, dims, Some(rows));
            }
            Format::Raw(dtype) => {
                let dims = match shape {
                    Some(shape) => raw_dims(shape, expect).ok_or_else(|| {
                        err(format!(
                            "--shape {} does not fit {}: expected {}",
                            join(shape),
                            expect.what,
                            expect.shape_text()
                        ))
                    })?,
                    None => match expect.dims.iter().copied().collect::<Option<Vec<usize>>>() {
                        Some(d) => d,
                        None => {
                            return Err(err(format!(
                                "a raw file has no header: give its shape, e.g. --shape=-1,K,4 for \
                                 {} {}",
                                expect.what,
                                expect.shape_text()
                            )));
                        }
                    },
                };
                let width: usize = dims.iter().product();
                let row_bytes = (width * dtype.size()) as u64;
                if width == 0 || len % row_bytes != 0 {
                    return Err(err(format!(
                        "truncated or not {} rows: {len} bytes is not a whole number of \
                         {row_bytes}-byte rows ({width} values of {} bytes)",
                        expect.what,
                        dtype.size()
                    )));
                }
                let rows = len / row_bytes;
                if let Some(&n) = shape.and_then(|s| s.first())
                    && n >= 0
                    && n as u64 != rows
                {
                    return Err(err(format!(
                        "truncated or too long: --shape says {n} rows, the file holds {rows}"
                    )));
                }
                source.set_binary(reader, dtype, false, 0, dims, Some(rows));
            }
        }
        Ok(source)
    }

    fn set_binary(
        &mut self,
        reader: Box<dyn Read>,
        dtype: Dtype,
        big_endian: bool,
        start: u64,
        dims: Vec<usize>,
        rows: Option<u64>,
    ) {
        self.width = dims.iter().product();
        self.header = (0..self.width).map(|i| format!("column {i}")).collect();
        self.dims = dims;
        self.rows = rows;
        self.dtype = Some(dtype);
        self.body = Body::Binary {
            reader,
            dtype,
            big_endian,
            start,
            buf: Vec::new(),
        };
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its format.
    pub fn format(&self) -> Format {
        self.format
    }

    /// The storage precision of an NPY or raw file; `None` for CSV.
    pub fn dtype(&self) -> Option<Dtype> {
        self.dtype
    }

    /// The shape of one row (the free dimension resolved).
    pub fn dims(&self) -> &[usize] {
        &self.dims
    }

    /// Values per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The number of rows, when the file says it up front (NPY, raw).
    pub fn rows(&self) -> Option<u64> {
        self.rows
    }

    /// The column names (a CSV header, or `column i`).
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Rows read so far.
    pub fn rows_read(&self) -> u64 {
        self.next_row
    }

    /// The file's size in bytes.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the file is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Bytes consumed so far (for progress).
    pub fn position(&self) -> u64 {
        match &self.body {
            Body::Csv { reader, .. } => reader.position().byte(),
            Body::Binary { dtype, start, .. } => {
                start + self.next_row * (self.width * dtype.size()) as u64
            }
        }
    }

    /// Where data row `row` (0-based) and column `column` are, in words.
    pub fn at(&self, row: u64, column: Option<usize>) -> String {
        let col = column
            .and_then(|c| self.header.get(c))
            .map(|c| format!(", column {c}"))
            .unwrap_or_default();
        match self.format {
            Format::Csv => format!("line {} (data row {}){col}", row + 2, row + 1),
            _ => format!("row {row}{col}"),
        }
    }

    /// An error at data row `row`.
    pub fn error_at(&self, row: u64, column: Option<usize>, msg: impl Into<String>) -> FileError {
        FileError {
            path: self.path.clone(),
            at: Some(self.at(row, column)),
            row: Some(row),
            msg: msg.into(),
        }
    }

    /// Reads up to `max_rows` rows into `out` (cleared first, `width` values per row); returns
    /// the number of rows read, 0 at the end.
    ///
    /// # Errors
    /// A non-numeric CSV field, a ragged row, malformed CSV, a read failure.
    pub fn read(&mut self, max_rows: usize, out: &mut Vec<f64>) -> Result<usize, FileError> {
        out.clear();
        let width = self.width;
        let first = self.next_row;
        let rows = match &mut self.body {
            Body::Csv { reader, record } => {
                let mut rows = 0;
                while rows < max_rows {
                    let row = first + rows as u64;
                    let more = reader.read_byte_record(record).map_err(|e| FileError {
                        path: self.path.clone(),
                        at: Some(format!("line {}", row + 2)),
                        row: Some(row),
                        msg: format!("malformed CSV: {e}"),
                    })?;
                    if !more {
                        break;
                    }
                    if record.len() != width {
                        return Err(FileError {
                            path: self.path.clone(),
                            at: Some(format!("line {} (data row {})", row + 2, row + 1)),
                            row: Some(row),
                            msg: format!(
                                "{} fields, but the header has {width} ({})",
                                record.len(),
                                self.header.join(",")
                            ),
                        });
                    }
                    for (c, field) in record.iter().enumerate() {
                        let value = std::str::from_utf8(field)
                            .ok()
                            .and_then(|s| s.parse::<f64>().ok());
                        match value {
                            Some(x) => out.push(x),
                            None => {
                                return Err(FileError {
                                    path: self.path.clone(),
                                    at: Some(format!(
                                        "line {} (data row {}), column {}",
                                        row + 2,
                                        row + 1,
                                        self.header[c]
                                    )),
                                    row: Some(row),
                                    msg: format!(
                                        "{:?} is not a number",
                                        String::from_utf8_lossy(field)
                                    ),
                                });
                            }
                        }
                    }
                    rows += 1;
                }
                rows
            }
            Body::Binary {
                reader,
                dtype,
                big_endian,
                buf,
                ..
            } => {
                let left = self.rows.unwrap_or(0) - first;
                let rows = (max_rows as u64).min(left) as usize;
                let size = dtype.size();
                buf.resize(rows * width * size, 0);
                reader.read_exact(buf).map_err(|e| FileError {
                    path: self.path.clone(),
                    at: Some(format!("row {first}")),
                    row: Some(first),
                    msg: format!("truncated or unreadable: {e}"),
                })?;
                out.reserve(rows * width);
                match (*dtype, *big_endian) {
                    (Dtype::F32, false) => out.extend(
                        buf.chunks_exact(4)
                            .map(|b| f32::from_le_bytes(b.try_into().unwrap()) as f64),
                    ),
                    (Dtype::F32, true) => out.extend(
                        buf.chunks_exact(4)
                            .map(|b| f32::from_be_bytes(b.try_into().unwrap()) as f64),
                    ),
                    (Dtype::F64, false) => out.extend(
                        buf.chunks_exact(8)
                            .map(|b| f64::from_le_bytes(b.try_into().unwrap())),
                    ),
                    (Dtype::F64, true) => out.extend(
                        buf.chunks_exact(8)
                            .map(|b| f64::from_be_bytes(b.try_into().unwrap())),
                    ),
                }
                rows
            }
        };
        self.next_row += rows as u64;
        Ok(rows)
    }

    /// Counts the rows left without keeping them (to name both lengths when two inputs differ).
    ///
    /// # Errors
    /// As [`Source::read`].
    pub fn count_rest(&mut self) -> Result<u64, FileError> {
        let mut buf = Vec::new();
        while self.read(1 << 16, &mut buf)? > 0 {}
        Ok(self.next_row)
    }
}

/// The dims of a CSV row of `width` values, or `None` when it cannot hold them.
fn resolve(dims: &[Option<usize>], width: usize) -> Option<Vec<usize>> {
    let fixed: usize = dims.iter().flatten().product();
    let free = dims.iter().filter(|d| d.is_none()).count();
    match free {
        0 if width == fixed => Some(dims.iter().flatten().copied().collect()),
        1 if fixed > 0 && width > 0 && width % fixed == 0 => {
            Some(dims.iter().map(|d| d.unwrap_or(width / fixed)).collect())
        }
        _ => None,
    }
}

fn columns_text(expect: &Expect) -> String {
    let fixed = expect.fixed();
    if expect.dims.iter().any(Option::is_none) {
        if fixed == 1 {
            "at least one".into()
        } else {
            format!("a multiple of {fixed}")
        }
    } else {
        fixed.to_string()
    }
}

fn join(shape: &[i64]) -> String {
    shape
        .iter()
        .map(i64::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

fn shape_tuple(shape: &[u64]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Rows and row dims of an NPY array of `shape`, or `None` when it does not fit.
fn npy_rows(shape: &[u64], expect: &Expect) -> Option<(u64, Vec<usize>)> {
    let fits = |inner: &[u64]| -> Option<Vec<usize>> {
        if inner.len() == expect.dims.len() {
            let ok = inner
                .iter()
                .zip(&expect.dims)
                .all(|(&s, d)| d.is_none_or(|d| s == d as u64) && s > 0);
            return ok.then(|| inner.iter().map(|&s| s as usize).collect());
        }
        // Fixed dims may be flattened into one axis: matrices as (N, 9).
        let all_fixed = expect.dims.iter().all(Option::is_some);
        (all_fixed && inner.len() == 1 && inner[0] == expect.fixed() as u64)
            .then(|| expect.dims.iter().flatten().copied().collect())
    };
    if let Some((&n, inner)) = shape.split_first()
        && let Some(dims) = fits(inner)
    {
        return Some((n, dims));
    }
    if expect.single {
        return fits(shape).map(|dims| (1, dims));
    }
    None
}

fn raw_dims(shape: &[i64], expect: &Expect) -> Option<Vec<usize>> {
    let (&n, inner) = shape.split_first()?;
    if n < -1 || inner.iter().any(|&d| d <= 0) {
        return None;
    }
    let inner: Vec<u64> = inner.iter().map(|&d| d as u64).collect();
    let mut probe = vec![0u64];
    probe.extend(&inner);
    npy_rows(&probe, expect).map(|(_, dims)| dims)
}

/// Reads and checks an NPY header: the dtype, its byte order, the shape and where data begins.
fn npy_header(
    path: &Path,
    reader: &mut Box<dyn Read>,
    len: u64,
) -> Result<(Dtype, bool, Vec<u64>, u64), FileError> {
    let err = |msg: String| FileError::new(path, msg);
    if len == 0 {
        return Err(err("empty: not an NPY file (0 bytes)".into()));
    }
    // The fixed prologue, checked here so that a corrupt length is refused before any allocation.
    let mut head = [0u8; 12];
    let got = read_up_to(reader, &mut head).map_err(|e| FileError::io(path, "cannot read", e))?;
    if got < 6 || &head[..6] != b"\x93NUMPY" {
        return Err(err("corrupt: not an NPY file (no \\x93NUMPY magic)".into()));
    }
    if got < 10 {
        return Err(err("truncated: the NPY header ends early".into()));
    }
    let (major, minor) = (head[6], head[7]);
    let (text_len, prologue) = match major {
        1 => (u16::from_le_bytes([head[8], head[9]]) as usize, 10),
        2 | 3 if got == 12 => (
            u32::from_le_bytes([head[8], head[9], head[10], head[11]]) as usize,
            12,
        ),
        2 | 3 => return Err(err("truncated: the NPY header ends early".into())),
        _ => {
            return Err(err(format!(
                "unsupported NPY format version {major}.{minor} (1.0, 2.0 and 3.0 are read)"
            )));
        }
    };
    // The shortest valid dict is far longer than 16 bytes; a shorter one would also end before
    // the 12 bytes read above.
    if text_len < 16 {
        return Err(err(format!("corrupt: an NPY header of {text_len} bytes")));
    }
    if text_len > MAX_NPY_HEADER {
        return Err(err(format!(
            "corrupt: an NPY header of {text_len} bytes (more than {MAX_NPY_HEADER})"
        )));
    }
    let start = (prologue + text_len) as u64;
    if start > len {
        return Err(err(format!(
            "truncated: the NPY header needs {start} bytes, the file has {len}"
        )));
    }
    let mut all = head[..got].to_vec();
    all.resize(prologue + text_len, 0);
    reader
        .read_exact(&mut all[got..])
        .map_err(|e| err(format!("truncated: the NPY header ends early ({e})")))?;
    let header = npyz::NpyHeader::from_reader(&all[..])
        .map_err(|e| err(format!("corrupt NPY header: {e}")))?;
    if header.uses_pickled_array() {
        return Err(err(
            "refused: a pickled object array (dtype object); save numbers as float32 or float64"
                .into(),
        ));
    }
    if header.order() == npyz::Order::Fortran {
        return Err(err(
            "unsupported: Fortran order; save in C order (numpy.ascontiguousarray)".into(),
        ));
    }
    let descr = header.dtype().descr();
    let (dtype, big_endian) = match descr.as_str() {
        "'<f4'" | "<f4" => (Dtype::F32, false),
        "'>f4'" | ">f4" => (Dtype::F32, true),
        "'<f8'" | "<f8" => (Dtype::F64, false),
        "'>f8'" | ">f8" => (Dtype::F64, true),
        other => {
            return Err(err(format!(
                "unsupported dtype {other}: quatflux reads float32 and float64 arrays"
            )));
        }
    };
    Ok((dtype, big_endian, header.shape().to_vec(), start))
}

fn read_up_to(reader: &mut dyn Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match reader.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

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
    Format::of(out)?;
    Ok(())
}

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
    body: SinkBody,
    text: String,
}

enum SinkBody {
    Csv(Box<csv::Writer<BufWriter<File>>>),
    Npy {
        out: BufWriter<File>,
        dims: Vec<usize>,
        header_len: usize,
    },
    Raw(BufWriter<File>),
}

/// The NPY header text: dict, padded with spaces and a newline to a multiple of 64 bytes in all.
fn npy_header_text(
    dtype: Dtype,
    rows: Option<u64>,
    dims: &[usize],
    total: Option<usize>,
) -> Vec<u8> {
    let descr = match dtype {
        Dtype::F32 => "<f4",
        Dtype::F64 => "<f8",
    };
    // Unknown row count: room for the largest (20 digits), rewritten by finish.
    let n = rows.map_or_else(|| "0".repeat(20), |n| n.to_string());
    let mut shape = vec![n];
    shape.extend(dims.iter().map(usize::to_string));
    let mut dict = format!(
        "{{'descr': '{descr}', 'fortran_order': False, 'shape': ({}), }}",
        shape.join(", ")
    );
    let total = total.unwrap_or_else(|| (10 + dict.len() + 1).div_ceil(64) * 64);
    while 10 + dict.len() + 1 < total {
        dict.push(' ');
    }
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((dict.len() as u16).to_le_bytes());
    out.extend(dict.as_bytes());
    out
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
        let out = BufWriter::with_capacity(1 << 20, file);
        let width: usize = dims.iter().product();
        let (body, dtype) = match format {
            Format::Csv => {
                let mut w = csv::Writer::from_writer(out);
                w.write_record(header)
                    .map_err(|e| FileError::new(path, format!("cannot write: {e}")))?;
                (SinkBody::Csv(Box::new(w)), dtype)
            }
            Format::Npy => {
                let mut out = out;
                let text = npy_header_text(dtype, None, dims, None);
                out.write_all(&text)
                    .map_err(|e| FileError::io(path, "cannot write", e))?;
                (
                    SinkBody::Npy {
                        out,
                        dims: dims.to_vec(),
                        header_len: text.len(),
                    },
                    dtype,
                )
            }
            Format::Raw(d) => (SinkBody::Raw(out), d),
        };
        Ok(Sink {
            path: path.to_path_buf(),
            tmp,
            dtype,
            width,
            rows: 0,
            body,
            text: String::new(),
        })
    }

    /// The precision values are written in.
    pub fn dtype(&self) -> Dtype {
        self.dtype
    }

    /// Appends rows (`width` values each).
    ///
    /// # Errors
    /// A write failure (a full disk).
    pub fn write(&mut self, values: &[f64]) -> Result<(), FileError> {
        debug_assert_eq!(values.len() % self.width.max(1), 0);
        let fail =
            |e: &dyn std::fmt::Display| FileError::new(&self.path, format!("cannot write: {e}"));
        match &mut self.body {
            SinkBody::Csv(w) => {
                use std::fmt::Write as _;
                for row in values.chunks_exact(self.width) {
                    for &x in row {
                        self.text.clear();
                        // Debug: the shortest text that reads back to the same value, with an
                        // exponent for very small or large magnitudes (Display never has one).
                        match self.dtype {
                            Dtype::F32 => write!(self.text, "{:?}", x as f32),
                            Dtype::F64 => write!(self.text, "{x:?}"),
                        }
                        .expect("formatting into a String cannot fail");
                        w.write_field(self.text.as_bytes()).map_err(|e| fail(&e))?;
                    }
                    w.write_record(None::<&[u8]>).map_err(|e| fail(&e))?;
                }
            }
            SinkBody::Npy { out, .. } | SinkBody::Raw(out) => {
                let mut bytes = Vec::with_capacity(values.len() * self.dtype.size());
                match self.dtype {
                    Dtype::F32 => {
                        bytes.extend(values.iter().flat_map(|&x| (x as f32).to_le_bytes()))
                    }
                    Dtype::F64 => bytes.extend(values.iter().flat_map(|&x| x.to_le_bytes())),
                }
                out.write_all(&bytes).map_err(|e| fail(&e))?;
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
        match self.body {
            SinkBody::Csv(mut w) => w.flush().map_err(|e| fail(&e))?,
            SinkBody::Raw(mut out) => out.flush().map_err(|e| fail(&e))?,
            SinkBody::Npy {
                mut out,
                dims,
                header_len,
            } => {
                out.flush().map_err(|e| fail(&e))?;
                let text = npy_header_text(self.dtype, Some(self.rows), &dims, Some(header_len));
                let file = out.get_mut();
                file.seek(SeekFrom::Start(0)).map_err(|e| fail(&e))?;
                file.write_all(&text).map_err(|e| fail(&e))?;
            }
        }
        self.tmp.as_file().sync_all().map_err(|e| fail(&e))?;
        self.tmp
            .persist(&path)
            .map_err(|e| FileError::new(&path, format!("cannot create: {}", e.error)))?;
        Ok(self.rows)
    }
}

/// Reads `data` as a file of `format` under each of the shapes the commands read, to the end,
/// returning the rows each gave or its error. For the fuzz targets (`fuzz/`) and their stable
/// twin in the tests: whatever the bytes, this must return, never panic or allocate without
/// bound.
#[doc(hidden)]
pub fn exercise(format: Format, data: &[u8]) -> Vec<Result<u64, FileError>> {
    let expects = [
        Expect::rows("vectors", 3),
        Expect {
            what: "quaternions".into(),
            dims: vec![Some(4)],
            single: true,
        },
        Expect {
            what: "matrices".into(),
            dims: vec![Some(3), Some(3)],
            single: false,
        },
        Expect {
            what: "chains".into(),
            dims: vec![None, Some(4)],
            single: false,
        },
        Expect {
            what: "columns".into(),
            dims: vec![None],
            single: false,
        },
    ];
    let path = Path::new("fuzz-input");
    expects
        .iter()
        .map(|expect| {
            let reader: Box<dyn Read> = Box::new(std::io::Cursor::new(data.to_vec()));
            let mut source = Source::from_reader(
                path,
                reader,
                data.len() as u64,
                format,
                expect,
                (matches!(format, Format::Raw(_)) && expect.dims.contains(&None))
                    .then_some(&[-1, 2, 4][..]),
            )?;
            let mut buf = Vec::new();
            while source.read(1000, &mut buf)? > 0 {
                assert_eq!(buf.len() % source.width().max(1), 0);
            }
            Ok(source.rows_read())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_padded_to_64_and_keeps_its_length() {
        let open = npy_header_text(Dtype::F32, None, &[3, 3], None);
        assert_eq!(open.len() % 64, 0);
        let done = npy_header_text(Dtype::F32, Some(12), &[3, 3], Some(open.len()));
        assert_eq!(done.len(), open.len());
        assert!(String::from_utf8_lossy(&done).contains("'shape': (12, 3, 3)"));
    }

    #[test]
    fn csv_dims_resolve_the_free_dimension() {
        assert_eq!(resolve(&[None, Some(4)], 12), Some(vec![3, 4]));
        assert_eq!(resolve(&[None, Some(4)], 10), None);
        assert_eq!(resolve(&[Some(3), Some(3)], 9), Some(vec![3, 3]));
        assert_eq!(resolve(&[Some(3)], 4), None);
    }
}
