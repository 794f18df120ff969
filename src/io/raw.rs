//! Raw float files (`.f32`, `.f64`: little-endian, no header), and the reader of binary rows
//! that NPY files share after their header (floats, or the integers an NPY array may hold).

use std::io::{Read, Write};
use std::path::Path;

use super::shape::{Expect, join, raw_dims};
use super::{Dtype, Element, FileError};

/// How a binary file stores its values: IEEE floats, or integers of `bytes` bytes (an NPY
/// array of int8 … int64, uint8 … uint64: epoch timestamps).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stored {
    Float(Dtype),
    Int { bytes: usize, signed: bool },
}

impl Stored {
    /// Bytes per value.
    pub(super) fn size(self) -> usize {
        match self {
            Stored::Float(d) => d.size(),
            Stored::Int { bytes, .. } => bytes,
        }
    }
}

/// Binary rows of one stored type and byte order from `start` on, read straight into the
/// caller's buffer when it is of that type.
pub(super) struct BinaryRows {
    reader: Box<dyn Read + Send>,
    stored: Stored,
    big_endian: bool,
    start: u64,
    /// Seconds per unit of an NPY `datetime64` or `timedelta64` array.
    unit: Option<f64>,
    /// The stored bytes of a chunk converted to another element type, reused across chunks.
    bytes: Vec<u8>,
}

/// Checks a raw file of `len` bytes of `dtype` against `expect` and the explicit `shape`
/// (rows first, -1 for as many as the file holds), which may be left out when `expect` fixes
/// every dimension: the rows, their dims and their count (`None` for a stream of unknown
/// length, `len` `None`, without a row count in `shape`: read to its end).
///
/// # Errors
/// A shape that does not fit `expect`, a missing shape that `expect` needs, a size that is not
/// whole rows or not the stated row count.
pub(super) fn open(
    path: &Path,
    reader: Box<dyn Read + Send>,
    len: Option<u64>,
    dtype: Dtype,
    expect: &Expect,
    shape: Option<&[i64]>,
) -> Result<(BinaryRows, Vec<usize>, Option<u64>), FileError> {
    let err = |msg: String| FileError::new(path, msg);
    let dims = match shape {
        Some(shape) => raw_dims(shape, expect).ok_or_else(|| {
            err(format!(
                "the given shape {} does not fit {}: expected {}",
                join(shape),
                expect.what,
                expect.shape_text()
            ))
        })?,
        None => match expect.dims.iter().copied().collect::<Option<Vec<usize>>>() {
            Some(d) => d,
            // The command adds the name of its option to this error.
            None => {
                let example: Vec<String> = expect
                    .dims
                    .iter()
                    .map(|d| d.map_or("K".into(), |d| d.to_string()))
                    .collect();
                return Err(err(format!(
                    "a raw file has no header: its shape must be given, rows first, e.g. -1,{} \
                     for {} {}",
                    example.join(","),
                    expect.what,
                    expect.shape_text()
                )));
            }
        },
    };
    let width: usize = dims.iter().product();
    let row_bytes = (width * dtype.size()) as u64;
    let stated = shape.and_then(|s| s.first()).filter(|&&n| n >= 0);
    let Some(len) = len else {
        let rows = stated.map(|&n| n as u64);
        let body = BinaryRows::new(reader, Stored::Float(dtype), false, 0);
        return Ok((body, dims, rows));
    };
    if width == 0 || !len.is_multiple_of(row_bytes) {
        return Err(err(format!(
            "truncated or not {} rows: {len} bytes is not a whole number of {row_bytes}-byte rows \
             ({width} values of {} bytes)",
            expect.what,
            dtype.size()
        )));
    }
    let rows = len / row_bytes;
    if let Some(&n) = stated
        && n as u64 != rows
    {
        return Err(err(format!(
            "truncated or too long: the given shape says {n} rows, the file holds {rows}"
        )));
    }
    let body = BinaryRows::new(reader, Stored::Float(dtype), false, 0);
    Ok((body, dims, Some(rows)))
}

impl BinaryRows {
    /// Rows of `stored` values from `start` on, big-endian or little-endian.
    pub(super) fn new(
        reader: Box<dyn Read + Send>,
        stored: Stored,
        big_endian: bool,
        start: u64,
    ) -> Self {
        BinaryRows {
            reader,
            stored,
            big_endian,
            start,
            unit: None,
            bytes: Vec::new(),
        }
    }

    /// These rows, their values timestamps or durations of `unit` seconds each.
    pub(super) fn with_unit(self, unit: Option<f64>) -> Self {
        BinaryRows { unit, ..self }
    }

    /// Seconds per unit of a `datetime64` or `timedelta64` array.
    pub(super) fn unit(&self) -> Option<f64> {
        self.unit
    }

    /// The stored precision (`F64` for integers, which are read as `f64` or exactly).
    pub(super) fn dtype(&self) -> Dtype {
        match self.stored {
            Stored::Float(d) => d,
            Stored::Int { .. } => Dtype::F64,
        }
    }

    /// Whether the values are integers ([`BinaryRows::read_integers`] reads them exactly).
    pub(super) fn integer(&self) -> bool {
        matches!(self.stored, Stored::Int { .. })
    }

    /// The byte offset of data row `row` of `width` values.
    pub(super) fn position(&self, row: u64, width: usize) -> u64 {
        self.start + row * (width * self.stored.size()) as u64
    }

    /// Reads the next `values` values into `out` (cleared first): straight into its memory when
    /// `T` is the stored dtype (byte-swapped in place when the file's byte order is not the
    /// host's), else converted once from the stored values; `row` names the first in errors.
    ///
    /// # Errors
    /// A file that ends early or cannot be read.
    pub(super) fn read_as<T: Element>(
        &mut self,
        path: &Path,
        row: u64,
        values: usize,
        out: &mut Vec<T>,
    ) -> Result<(), FileError> {
        out.clear();
        let fail = |e: std::io::Error| FileError {
            path: path.to_path_buf(),
            at: Some(super::source::binary_row(row)),
            row: Some(row),
            msg: format!("truncated or unreadable: {e}"),
        };
        if self.stored == Stored::Float(T::DTYPE) {
            out.resize(values, T::zeroed());
            if let Err(e) = self.reader.read_exact(bytemuck::cast_slice_mut(out)) {
                out.clear();
                return Err(fail(e));
            }
            if self.big_endian != cfg!(target_endian = "big") {
                out.iter_mut().for_each(|x| *x = x.swap_bytes());
            }
            return Ok(());
        }
        self.bytes.resize(values * self.stored.size(), 0);
        self.reader.read_exact(&mut self.bytes).map_err(fail)?;
        convert(&self.bytes, self.stored, self.big_endian, out);
        Ok(())
    }

    /// Reads the next `values` integers into `out` (cleared first), exactly; `row` (of `width`
    /// values) names the first in errors.
    ///
    /// # Errors
    /// Values that are not integers; an unsigned value beyond `i64`; a file that ends early or
    /// cannot be read.
    pub(super) fn read_integers(
        &mut self,
        path: &Path,
        row: u64,
        width: usize,
        values: usize,
        out: &mut Vec<i64>,
    ) -> Result<(), FileError> {
        out.clear();
        let at = |row: u64, msg: String| FileError {
            path: path.to_path_buf(),
            at: Some(super::source::binary_row(row)),
            row: Some(row),
            msg,
        };
        let Stored::Int { bytes, signed } = self.stored else {
            return Err(FileError::new(path, "the array holds floats, not integers"));
        };
        self.bytes.resize(values * bytes, 0);
        self.reader
            .read_exact(&mut self.bytes)
            .map_err(|e| at(row, format!("truncated or unreadable: {e}")))?;
        for (k, b) in self.bytes.chunks_exact(bytes).enumerate() {
            let v = int_value(b, signed, self.big_endian);
            let v = i64::try_from(v).map_err(|_| {
                at(
                    row + (k / width.max(1)) as u64,
                    format!("{v} is beyond a 64-bit integer"),
                )
            })?;
            out.push(v);
        }
        Ok(())
    }

    /// Reads up to `max_rows` rows of `width` values into `out` (cleared first) from a stream
    /// of unknown length, stopping at its end; `row` names the first in errors. Returns the
    /// number of rows read.
    ///
    /// # Errors
    /// A stream that ends inside a row, or cannot be read.
    pub(super) fn read_rows_as<T: Element>(
        &mut self,
        path: &Path,
        row: u64,
        max_rows: usize,
        width: usize,
        out: &mut Vec<T>,
    ) -> Result<usize, FileError> {
        out.clear();
        let row_bytes = width * self.stored.size();
        let mut rows = 0;
        // In steps of bounded size, so that a large `max_rows` allocates only what comes.
        while rows < max_rows {
            let step = (max_rows - rows).min(1 << 16);
            self.bytes.resize(step * row_bytes, 0);
            let mut got = 0;
            while got < self.bytes.len() {
                match self.reader.read(&mut self.bytes[got..]) {
                    Ok(0) => break,
                    Ok(n) => got += n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => {
                        let at = row + (rows + got / row_bytes) as u64;
                        return Err(FileError {
                            path: path.to_path_buf(),
                            at: Some(super::source::binary_row(at)),
                            row: Some(at),
                            msg: format!("cannot read: {e}"),
                        });
                    }
                }
            }
            convert(
                &self.bytes[..got / row_bytes * row_bytes],
                self.stored,
                self.big_endian,
                out,
            );
            rows += got / row_bytes;
            if got % row_bytes != 0 {
                let at = row + rows as u64;
                return Err(FileError {
                    path: path.to_path_buf(),
                    at: Some(super::source::binary_row(at)),
                    row: Some(at),
                    msg: format!(
                        "truncated: the input ends {} bytes into a row of {row_bytes} bytes",
                        got % row_bytes
                    ),
                });
            }
            if got < self.bytes.len() {
                break;
            }
        }
        Ok(rows)
    }
}

/// The integer stored in `b` (1 to 8 bytes, in the byte order given), widened.
fn int_value(b: &[u8], signed: bool, big_endian: bool) -> i128 {
    let mut word = [0u8; 8];
    let n = b.len();
    if big_endian {
        word[8 - n..].copy_from_slice(b);
    } else {
        word[..n].copy_from_slice(b);
    }
    // The value in the low bytes of the word, the high ones zero.
    let raw = if big_endian {
        u64::from_be_bytes(word)
    } else {
        u64::from_le_bytes(word)
    };
    if signed {
        // Sign-extended from the stored width.
        i128::from(((raw << (64 - 8 * n)) as i64) >> (64 - 8 * n))
    } else {
        i128::from(raw)
    }
}

/// Appends the values stored in `bytes` (as `stored` says, in the byte order given) to `out` as
/// `T`: integers rounded once to `T` (an epoch timestamp in ns keeps 256 ns in `f64`, which is
/// why the command reads them with [`BinaryRows::read_integers`]).
fn convert<T: Element>(bytes: &[u8], stored: Stored, big_endian: bool, out: &mut Vec<T>) {
    let dtype = match stored {
        Stored::Float(d) => d,
        Stored::Int {
            bytes: size,
            signed,
        } => {
            out.extend(bytes.chunks_exact(size).map(|b| {
                let v = int_value(b, signed, big_endian);
                match T::DTYPE {
                    Dtype::F32 => T::from_f32(v as f32),
                    Dtype::F64 => T::from_f64(v as f64),
                }
            }));
            return;
        }
    };
    match (dtype, big_endian) {
        (Dtype::F32, false) => out.extend(
            bytes
                .chunks_exact(4)
                .map(|b| T::from_f32(f32::from_le_bytes(b.try_into().unwrap()))),
        ),
        (Dtype::F32, true) => out.extend(
            bytes
                .chunks_exact(4)
                .map(|b| T::from_f32(f32::from_be_bytes(b.try_into().unwrap()))),
        ),
        (Dtype::F64, false) => out.extend(
            bytes
                .chunks_exact(8)
                .map(|b| T::from_f64(f64::from_le_bytes(b.try_into().unwrap()))),
        ),
        (Dtype::F64, true) => out.extend(
            bytes
                .chunks_exact(8)
                .map(|b| T::from_f64(f64::from_be_bytes(b.try_into().unwrap()))),
        ),
    }
}

/// Writes `values` as little-endian `dtype`: straight from the slice when `T` is `dtype` on a
/// little-endian host, else through `bytes` (the reused conversion buffer).
///
/// # Errors
/// A write failure.
pub(super) fn write_values<T: Element>(
    out: &mut dyn Write,
    values: &[T],
    dtype: Dtype,
    bytes: &mut Vec<u8>,
) -> std::io::Result<()> {
    if dtype == T::DTYPE && cfg!(target_endian = "little") {
        return out.write_all(bytemuck::cast_slice(values));
    }
    bytes.clear();
    match dtype {
        Dtype::F32 => bytes.extend(values.iter().flat_map(|x| x.to_f32().to_le_bytes())),
        Dtype::F64 => bytes.extend(values.iter().flat_map(|x| x.to_f64().to_le_bytes())),
    }
    out.write_all(bytes)
}
