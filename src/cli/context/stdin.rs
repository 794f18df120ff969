//! Standard input for the command's readers: read ahead to learn a short stream's size, its
//! first bytes kept for a second opening, or copied whole into a spool file for a handler that
//! reads it twice.

use std::io::{Read, Write};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use anyhow::{Result, bail};

use super::{Context, STDIN, check_interrupt};

/// The most bytes of standard input read ahead to learn whether a stream is too short for a GPU.
pub(super) const LOOK_AHEAD_LIMIT: u64 = 16 << 20;

/// The most bytes of standard input kept for a second opening (a look at the first rows reads
/// far less: the readers' buffers, at most 1 MiB).
const KEEP_LIMIT: usize = 8 << 20;

impl Context {
    /// Standard input's whole size in bytes when it ends within `limit` bytes, else `None`; what
    /// is read to learn it is handed to its readers first.
    pub(super) fn stdin_size_within(&self, limit: u64) -> Result<Option<u64>> {
        let Some(kept) = self.stdin.get() else {
            return Ok(None);
        };
        let mut state = kept.lock().expect("no reader panics holding it");
        let mut buf = vec![0; 64 << 10];
        loop {
            let seen = state.given + (state.ahead.len() - state.served) as u64;
            if state.ended {
                return Ok(Some(seen));
            }
            if seen > limit {
                return Ok(None);
            }
            let n = match std::io::stdin().read(&mut buf) {
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => bail!("{STDIN}: cannot read: {e}"),
            };
            state.ended = n == 0;
            state.ahead.extend_from_slice(&buf[..n]);
        }
    }

    /// A reader of standard input. What the first opening reads is kept (up to `KEEP_LIMIT`),
    /// so that a handler that opens its input again after a look at its first rows reads the
    /// same bytes; a later opening takes over where the kept bytes end.
    pub(super) fn stdin_reader(&self) -> Result<Box<dyn Read + Send>> {
        let kept = self.stdin.get_or_init(Default::default).clone();
        let mut state = kept.lock().expect("no reader panics holding it");
        state.openings += 1;
        if state.openings == 1 {
            state.keeping = true;
            drop(state);
            return Ok(Box::new(StdinReader { kept }));
        }
        if state.overflow || state.openings > 2 {
            bail!(
                "{STDIN} would be read twice, and more of it was read than is kept to read again: save it to a file"
            );
        }
        // The first reader is done with: what it read is read again, then the rest.
        state.keeping = false;
        let again = std::mem::take(&mut state.bytes);
        drop(state);
        Ok(Box::new(
            std::io::Cursor::new(again).chain(StdinReader { kept }),
        ))
    }

    /// Copies standard input whole into a temporary file (in the system's temporary folder:
    /// `TMPDIR`), removed when the run ends; returns its path.
    pub(super) fn spool_stdin(&self) -> Result<PathBuf> {
        // Spooled once: a second reader of the copy reads it again.
        let kept = self.stdin.get_or_init(Default::default).clone();
        if let Some(spool) = &kept.lock().expect("no reader panics holding it").spool {
            return Ok(spool.to_path_buf());
        }
        let mut reader = self.stdin_reader()?;
        // The copy is what a second reader reads: nothing is kept in memory besides.
        kept.lock().expect("no reader panics holding it").keeping = false;
        let folder = std::env::temp_dir();
        let fail = |what: &str, e: std::io::Error| {
            anyhow::anyhow!(
                "{STDIN}: cannot {what} its copy in {} (this command reads its input twice, so standard input is spooled there first): {e}; set TMPDIR to a folder with room, or save the input to a file",
                folder.display()
            )
        };
        let mut file = tempfile::Builder::new()
            .prefix(".quatflux-stdin-")
            .suffix(".csv")
            .tempfile_in(&folder)
            .map_err(|e| fail("make", e))?;
        // In steps, so that Ctrl-C stops a long copy (the spool is then removed).
        let mut buf = vec![0u8; 1 << 20];
        loop {
            let n = match reader.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(anyhow::anyhow!("{STDIN}: cannot read: {e}")),
            };
            check_interrupt()?;
            file.write_all(&buf[..n]).map_err(|e| fail("write", e))?;
        }
        let spool = file.into_temp_path();
        let path = spool.to_path_buf();
        let mut state = kept.lock().expect("no reader panics holding it");
        // Another opening reads the spool (above), never standard input again.
        state.overflow = true;
        state.bytes = Vec::new();
        state.spool = Some(spool);
        Ok(path)
    }
}

/// Standard input's first bytes, kept while its first reader reads them.
#[derive(Default)]
pub struct Kept {
    bytes: Vec<u8>,
    keeping: bool,
    /// More was read than `KEEP_LIMIT`: it cannot be read again.
    overflow: bool,
    openings: u32,
    /// Where standard input was copied whole, removed when the run ends (with the context).
    spool: Option<tempfile::TempPath>,
    /// Read ahead of the readers (`Context::stdin_size_within`); `ahead[served..]` is theirs next.
    ahead: Vec<u8>,
    served: usize,
    /// Bytes handed to the readers so far.
    given: u64,
    /// The look ahead reached the end of standard input.
    ended: bool,
}

/// Standard input, what it reads kept while `Kept::keeping`.
struct StdinReader {
    kept: Arc<Mutex<Kept>>,
}

impl Read for StdinReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let mut kept = self.kept.lock().expect("no reader panics holding it");
        let n = if kept.served < kept.ahead.len() {
            let n = buf.len().min(kept.ahead.len() - kept.served);
            buf[..n].copy_from_slice(&kept.ahead[kept.served..kept.served + n]);
            kept.served += n;
            if kept.served == kept.ahead.len() {
                (kept.ahead, kept.served) = (Vec::new(), 0);
            }
            n
        } else if kept.ended {
            0
        } else {
            drop(kept);
            let n = std::io::stdin().read(buf)?;
            kept = self.kept.lock().expect("no reader panics holding it");
            n
        };
        kept.given += n as u64;
        if kept.keeping {
            if kept.bytes.len() + n > KEEP_LIMIT {
                kept.keeping = false;
                kept.overflow = true;
                kept.bytes = Vec::new();
            } else {
                kept.bytes.extend_from_slice(&buf[..n]);
            }
        }
        Ok(n)
    }
}
