//! NumPy `.npy` files: the header (parsed by `npyz`, checked, pickled arrays refused) and the
//! header written before the rows of a new file.

use std::io::Read;
use std::path::Path;

use super::raw::{BinaryRows, Stored};
use super::shape::{Expect, npy_rows, shape_tuple};
use super::{Dtype, FileError};

/// The largest NPY header read (NumPy writes about a hundred bytes; a corrupt length field must
/// not make the reader allocate gigabytes).
const MAX_NPY_HEADER: usize = 1 << 20;

/// The largest Fortran-order array read (1 GiB): it is held whole in memory to be put in C
/// order, where a C-order file streams in chunks.
pub const MAX_FORTRAN_BYTES: u64 = 1 << 30;

/// Reads the header of an NPY file of `len` bytes holding rows as `expect` says, and checks that
/// the data fills the file exactly: the rows, their dims and their count. A Fortran-order array
/// (up to [`MAX_FORTRAN_BYTES`]) is read whole and put in C order here. A stream of unknown
/// length (`len` `None`, a pipe) is trusted to hold what its header says: one that ends early
/// is an error at the row it ends in, bytes past the last row are not read.
///
/// # Errors
/// A header that is corrupt, unsupported or does not fit `expect`; a file too short or too long
/// for the shape it states; a Fortran-order array over the limit.
pub(super) fn open(
    path: &Path,
    mut reader: Box<dyn Read + Send>,
    len: Option<u64>,
    expect: &Expect,
) -> Result<(BinaryRows, Vec<usize>, u64), FileError> {
    let err = |msg: String| FileError::new(path, msg);
    let (stored, big_endian, fortran, shape, start) = read_header(path, &mut reader, len)?;
    let unit = stored.1;
    let stored = stored.0;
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
        .checked_mul(width as u64 * stored.size() as u64)
        .and_then(|b| b.checked_add(start))
        .ok_or_else(|| err(format!("corrupt: shape {} overflows", shape_tuple(&shape))))?;
    let len = len.unwrap_or(need);
    if len < need {
        return Err(err(format!(
            "truncated: the header says {rows} rows of {width} values ({need} bytes in all), but \
             the file has {len} bytes"
        )));
    }
    if len > need {
        return Err(err(format!(
            "corrupt: {} bytes past the end of the {rows} rows the header describes",
            len - need
        )));
    }
    if fortran && shape.len() > 1 {
        let bytes = len - start;
        if bytes > MAX_FORTRAN_BYTES {
            return Err(err(format!(
                "Fortran order: {bytes} bytes of data, over the {} MiB that quatflux puts in C \
                 order in memory; save it in C order (numpy.ascontiguousarray(a))",
                MAX_FORTRAN_BYTES >> 20
            )));
        }
        let c_order = fortran_to_c(&mut reader, &shape, stored.size())
            .map_err(|e| FileError::io(path, "cannot read", e))?;
        let body = BinaryRows::new(
            Box::new(std::io::Cursor::new(c_order)),
            stored,
            big_endian,
            start,
        );
        return Ok((body.with_unit(unit), dims, rows));
    }
    let body = BinaryRows::new(reader, stored, big_endian, start);
    Ok((body.with_unit(unit), dims, rows))
}

/// Reads a Fortran-order array of `shape` (values of `size` bytes, the first index fastest)
/// into C order (the last index fastest), in one buffer: each value read in turn is put at its
/// C position.
fn fortran_to_c(reader: &mut dyn Read, shape: &[u64], size: usize) -> std::io::Result<Vec<u8>> {
    let dims: Vec<usize> = shape.iter().map(|&d| d as usize).collect();
    let n: usize = dims.iter().product();
    let mut out = vec![0u8; n * size];
    // C strides in values: the last axis 1.
    let mut stride = vec![1usize; dims.len()];
    for j in (0..dims.len().saturating_sub(1)).rev() {
        stride[j] = stride[j + 1] * dims[j + 1];
    }
    let mut index = vec![0usize; dims.len()];
    let mut at = 0usize; // the C position of the Fortran index `index`
    let mut buf = vec![0u8; (1 << 16) / size * size];
    let mut done = 0;
    while done < n {
        let k = (buf.len() / size).min(n - done);
        reader.read_exact(&mut buf[..k * size])?;
        for value in buf[..k * size].chunks_exact(size) {
            out[at * size..(at + 1) * size].copy_from_slice(value);
            // The next Fortran index: the first axis fastest, carried into the next.
            for j in 0..dims.len() {
                index[j] += 1;
                at += stride[j];
                if index[j] < dims[j] {
                    break;
                }
                at -= stride[j] * dims[j];
                index[j] = 0;
            }
        }
        done += k;
    }
    Ok(out)
}

/// How an array stores its values, and the seconds per unit of a `datetime64` or `timedelta64`.
type Storage = (Stored, Option<f64>);

/// Reads and checks an NPY header: how values are stored (floats, or integers and their time
/// unit), their byte order, whether it is in Fortran order, the shape and where data begins.
fn read_header(
    path: &Path,
    reader: &mut Box<dyn Read + Send>,
    len: Option<u64>,
) -> Result<(Storage, bool, bool, Vec<u64>, u64), FileError> {
    let err = |msg: String| FileError::new(path, msg);
    if len == Some(0) {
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
    if let Some(len) = len
        && start > len
    {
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
    let fortran = header.order() == npyz::Order::Fortran;
    let descr = header.dtype().descr();
    let Some((stored, big_endian)) = stored_as(&descr) else {
        return Err(err(format!(
            "unsupported dtype {descr}: quatflux reads arrays of float32, float64, integers \
             (int8 … int64, uint8 … uint64) and datetime64 or timedelta64 in s, ms, us or ns"
        )));
    };
    let unit = time_unit(&descr);
    Ok((
        (stored, unit),
        big_endian,
        fortran,
        header.shape().to_vec(),
        start,
    ))
}

/// Seconds per unit of a `datetime64` or `timedelta64` descr (`<M8[ns]`: 1e-9), stored as
/// int64; `None` for another type.
fn time_unit(descr: &str) -> Option<f64> {
    let d = descr.trim_matches('\'');
    let unit = d
        .get(1..)?
        .strip_prefix("M8[")
        .or(d.get(1..)?.strip_prefix("m8["))?;
    match unit.strip_suffix(']')? {
        "s" => Some(1.0),
        "ms" => Some(1e-3),
        "us" => Some(1e-6),
        "ns" => Some(1e-9),
        _ => None,
    }
}

/// How an NPY `descr` (`'<f8'`, `<i8`, `|u1`, `<M8[ns]`) stores its values, and whether
/// big-endian; `None` for a type that is not read (bool, complex, strings, records, datetimes
/// in units other than s, ms, us, ns).
fn stored_as(descr: &str) -> Option<(Stored, bool)> {
    let d = descr.trim_matches('\'');
    let (order, kind) = d.split_at_checked(1)?;
    if time_unit(d).is_some() {
        let big_endian = order == ">";
        return Some((
            Stored::Int {
                bytes: 8,
                signed: true,
            },
            big_endian,
        ));
    }
    let big_endian = match order {
        "<" | "|" => false,
        ">" => true,
        "=" => cfg!(target_endian = "big"),
        _ => return None,
    };
    let stored = match kind {
        "f4" => Stored::Float(Dtype::F32),
        "f8" => Stored::Float(Dtype::F64),
        _ => {
            let (signed, bytes) = kind.split_at_checked(1)?;
            let signed = match signed {
                "i" => true,
                "u" => false,
                _ => return None,
            };
            match bytes {
                "1" | "2" | "4" | "8" => Stored::Int {
                    bytes: bytes.parse().ok()?,
                    signed,
                },
                _ => return None,
            }
        }
    };
    Some((stored, big_endian))
}

/// Fills `buf` from `reader` as far as the data goes; returns the bytes read (short only at the
/// end of the data).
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

/// The NPY header of little-endian `dtype` rows of `dims`: the dict, padded with spaces and a
/// newline to `total` bytes in all (a multiple of 64 when `None`). An unknown row count leaves
/// room for the largest, so that the final header can be written over it at the same length.
pub(super) fn header_text(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_dtypes_are_floats_and_integers_of_either_byte_order() {
        let int = |bytes, signed| Stored::Int { bytes, signed };
        assert_eq!(stored_as("'<f8'"), Some((Stored::Float(Dtype::F64), false)));
        assert_eq!(stored_as(">f4"), Some((Stored::Float(Dtype::F32), true)));
        assert_eq!(stored_as("<i8"), Some((int(8, true), false)));
        assert_eq!(stored_as("'>u8'"), Some((int(8, false), true)));
        assert_eq!(stored_as("<i4"), Some((int(4, true), false)));
        assert_eq!(stored_as("|u1"), Some((int(1, false), false)));
        assert_eq!(stored_as("<M8[ns]"), Some((int(8, true), false)));
        assert_eq!(time_unit("'<M8[ns]'"), Some(1e-9));
        assert_eq!(time_unit("<m8[ms]"), Some(1e-3));
        assert_eq!(time_unit("<i8"), None);
        for other in ["|b1", "<c16", "<M8[D]", "<M8", "<f2", "<U5", "<i16", ""] {
            assert_eq!(stored_as(other), None, "{other}");
        }
    }

    #[test]
    fn npy_header_is_padded_to_64_and_keeps_its_length() {
        let open = header_text(Dtype::F32, None, &[3, 3], None);
        assert_eq!(open.len() % 64, 0);
        let done = header_text(Dtype::F32, Some(12), &[3, 3], Some(open.len()));
        assert_eq!(done.len(), open.len());
        assert!(String::from_utf8_lossy(&done).contains("'shape': (12, 3, 3)"));
    }
}
