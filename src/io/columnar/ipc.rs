//! Arrow IPC tables: the file format (`.arrow`, Feather v2, as pandas' `to_feather` and
//! pyarrow write it, lz4 or zstd compressed included) and the stream format (`.arrows`, and
//! any IPC table through a pipe), read one record batch at a time.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use arrow_ipc::reader::{FileReader, StreamReader};

use super::{ColumnRows, Opened, failed, select};
use crate::io::FileError;
use crate::io::csv::CsvOptions;
use crate::io::shape::Expect;

/// The first bytes of an Arrow IPC file (`ARROW1` and two bytes of padding), before its
/// stream of messages.
const MAGIC: &[u8; 6] = b"ARROW1";

/// Opens an Arrow IPC file at `path`: the file format when it starts so, else the stream
/// format.
///
/// # Errors
/// A file that is neither (Feather v1 included), or whose columns do not fit (see
/// [`select`]).
pub(in crate::io) fn open_file(
    path: &Path,
    expect: &Expect,
    shape: Option<&[i64]>,
    options: &CsvOptions,
) -> Result<Opened, FileError> {
    let mut file =
        File::open(path).map_err(|e| FileError::new(path, format!("cannot open: {e}")))?;
    let mut head = [0u8; 6];
    let is_file = file.read_exact(&mut head).is_ok() && &head == MAGIC;
    file.seek(SeekFrom::Start(0)).map_err(|e| failed(path, e))?;
    if !is_file {
        let reader = Box::new(BufReader::with_capacity(1 << 20, file));
        return open_stream(path, reader, expect, shape, options);
    }
    let reader = FileReader::try_new_buffered(file, None).map_err(|e| not_ipc(path, e))?;
    let selected = select(path, &reader.schema(), expect, shape, options)?;
    let fields = selected.fields.clone();
    let name = path.to_path_buf();
    let batches = reader.map(move |b| {
        b.and_then(|b| b.project(&fields))
            .map_err(|e| failed(&name, e))
    });
    Ok(Opened {
        rows: ColumnRows::new(Box::new(batches), selected.kinds.clone()),
        selected,
        count: None,
    })
}

/// Reads an Arrow IPC stream from `reader` (a pipe; `name` names it in messages), or an IPC
/// file's bytes from start to end (its footer, at the end, is then not needed).
///
/// # Errors
/// A stream that is not Arrow IPC, or whose columns do not fit (see [`select`]).
pub(in crate::io) fn open_stream(
    name: &Path,
    mut reader: Box<dyn Read + Send>,
    expect: &Expect,
    shape: Option<&[i64]>,
    options: &CsvOptions,
) -> Result<Opened, FileError> {
    let mut head = Vec::with_capacity(8);
    (&mut reader)
        .take(8)
        .read_to_end(&mut head)
        .map_err(|e| failed(name, e))?;
    // An IPC file holds a stream after its 8 magic bytes.
    let rest: Box<dyn Read + Send> = if head.starts_with(MAGIC) {
        reader
    } else {
        Box::new(std::io::Cursor::new(head).chain(reader))
    };
    let reader = StreamReader::try_new(BufReader::with_capacity(1 << 20, rest), None)
        .map_err(|e| not_ipc(name, e))?;
    let selected = select(name, &reader.schema(), expect, shape, options)?;
    let fields = selected.fields.clone();
    let path = name.to_path_buf();
    let batches = reader.map(move |b| {
        b.and_then(|b| b.project(&fields))
            .map_err(|e| failed(&path, e))
    });
    Ok(Opened {
        rows: ColumnRows::new(Box::new(batches), selected.kinds.clone()),
        selected,
        count: None,
    })
}

/// A file that Arrow's IPC reader refuses.
fn not_ipc(path: &Path, e: impl std::fmt::Display) -> FileError {
    FileError::new(
        path,
        format!(
            "not a readable Arrow IPC (Feather v2) table: {e} (a Feather v1 file must be \
             rewritten, e.g. with pyarrow.feather.write_feather)"
        ),
    )
}
