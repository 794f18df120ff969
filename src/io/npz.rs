//! NumPy `.npz` archives (`np.savez`, `np.savez_compressed`): one array, `file.npz:name` or the
//! only one, read as an NPY file streamed out of the zip archive.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::FileError;

/// The archive and the array that `path` names: `file.npz` (the only array) or
/// `file.npz:name`; `None` for any other path.
pub(super) fn split(path: &Path) -> Option<(PathBuf, Option<String>)> {
    let s = path.to_str()?;
    // ASCII lowering keeps every byte offset.
    let lower = s.to_ascii_lowercase();
    if lower.ends_with(".npz") {
        return Some((path.to_path_buf(), None));
    }
    let at = lower.rfind(".npz:")?;
    Some((PathBuf::from(&s[..at + 4]), Some(s[at + 5..].to_string())))
}

/// Refuses `path` as an output when it names an archive (only `.npy` is written).
pub(super) fn refuse_output(path: &Path) -> Result<(), FileError> {
    match split(path) {
        Some(_) => Err(FileError::new(
            path,
            "an .npz archive is read, not written: write .npy (numpy.load reads it)",
        )),
        None => Ok(()),
    }
}

/// Opens the array of `archive` that `name` names (the only one when `None`): a reader of its
/// NPY bytes and their length; `path` (the whole `file.npz:name`) names it in messages. Stored
/// and deflated members stream from the file; the CRC is checked at the end.
///
/// # Errors
/// An unreadable archive, a missing array (the message lists the archive's arrays), several
/// arrays and no name, a compression other than stored or deflate.
pub(super) fn open_member(
    path: &Path,
    archive: &Path,
    name: Option<&str>,
) -> Result<(Box<dyn Read + Send>, u64), FileError> {
    let err = |msg: String| FileError::new(path, msg);
    let file = File::open(archive).map_err(|e| FileError::io(archive, "cannot open", e))?;
    let mut zip = zip::ZipArchive::new(BufReader::new(file))
        .map_err(|e| err(format!("not a readable .npz (zip) archive: {e}")))?;
    // np.savez names each array's member NAME.npy.
    let arrays: Vec<String> = zip
        .file_names()
        .filter_map(|n| n.strip_suffix(".npy"))
        .map(String::from)
        .collect();
    let listed = || {
        if arrays.is_empty() {
            "none".to_string()
        } else {
            arrays.join(", ")
        }
    };
    let member = match name {
        Some(n) => format!("{n}.npy"),
        None => match arrays.as_slice() {
            [only] => format!("{only}.npy"),
            [] => return Err(err("the archive holds no arrays (.npy members)".into())),
            [first, ..] => {
                return Err(err(format!(
                    "the archive holds {} arrays ({}): name one, e.g. {}:{first}",
                    arrays.len(),
                    listed(),
                    archive.display()
                )));
            }
        },
    };
    let index = zip.index_for_name(&member).ok_or_else(|| {
        err(format!(
            "no array {:?} in the archive (its arrays: {})",
            name.unwrap_or_default(),
            listed()
        ))
    })?;
    let entry = zip
        .by_index_raw(index)
        .map_err(|e| err(format!("cannot read the archive's entry {member}: {e}")))?;
    let (method, packed, size, crc) = (
        entry.compression(),
        entry.compressed_size(),
        entry.size(),
        entry.crc32(),
    );
    let start = entry
        .data_start()
        .ok_or_else(|| err(format!("cannot locate the data of {member}")))?;
    drop(entry);
    let mut file = File::open(archive).map_err(|e| FileError::io(archive, "cannot open", e))?;
    file.seek(SeekFrom::Start(start))
        .map_err(|e| FileError::io(archive, "cannot read", e))?;
    let raw = BufReader::with_capacity(1 << 20, file).take(packed);
    // The zip crate is built without codecs: flate2 decodes deflate here.
    let body: Box<dyn Read + Send> = match method {
        zip::CompressionMethod::STORE => Box::new(raw),
        zip::CompressionMethod::DEFLATE => Box::new(flate2::read::DeflateDecoder::new(raw)),
        _ => {
            return Err(err(format!(
                "{member} is compressed with {method:?}: only stored (np.savez) and deflated \
                 (np.savez_compressed) arrays are read"
            )));
        }
    };
    let checked = Checked {
        inner: body,
        crc: flate2::Crc::new(),
        left: size,
        want: crc,
    };
    Ok((Box::new(checked), size))
}

/// A member's bytes with their CRC-32 checked once the last byte is read.
struct Checked {
    inner: Box<dyn Read + Send>,
    crc: flate2::Crc,
    left: u64,
    want: u32,
}

impl Read for Checked {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if self.left > 0 {
            self.crc.update(&buf[..n]);
            self.left = self.left.saturating_sub(n as u64);
            if self.left == 0 && self.crc.sum() != self.want {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    "the archive member's CRC-32 does not match: the .npz is corrupt",
                ));
            }
        }
        Ok(n)
    }
}
