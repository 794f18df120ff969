//! What every handler shares: the run's settings and engine (`Context`), `by_precision!`, the Ctrl-C
//! flag, inputs and outputs (files and pipes), output headers and the progress bar.

use std::cell::{Cell, OnceCell};
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{Context as _, Result, bail};

use super::{OnInvalid, Precision};
use quatflux::QuatOrder;
use quatflux::io::{self, CsvOptions, Dtype, Expect, Sink, Source};

mod stdin;

pub use stdin::Kept;
use stdin::LOOK_AHEAD_LIMIT;

/// Runs the body once with `$m` naming the module of the precision's types (`cpu::f32` or
/// `cpu::f64`: `Real`, `Quat`, `Vec3`, …) and `$e` the library's facade of that precision: in
/// f32 the engine chosen by `--backend` (GPU or CPU), in f64 the CPU engine; so each handler is
/// written once for both.
/// With a fifth name, `$i` names the precision's `imu` module (its streams).
macro_rules! by_precision {
    ($ctx:expr, $p:expr, $m:ident, $e:ident => $body:block) => {
        by_precision!($ctx, $p, $m, imu_of_precision, $e => $body)
    };
    ($ctx:expr, $p:expr, $m:ident, $i:ident, $e:ident => $body:block) => {
        match $p {
            $crate::cli::Precision::F32 => {
                #[allow(unused_imports)]
                use quatflux::cpu::f32 as $m;
                #[allow(unused_imports)]
                use quatflux::imu::f32 as $i;
                let $e = $ctx.engine()?.f32();
                $body
            }
            $crate::cli::Precision::F64 => {
                #[allow(unused_imports)]
                use quatflux::cpu::f64 as $m;
                #[allow(unused_imports)]
                use quatflux::imu::f64 as $i;
                let $e = quatflux::F64;
                $body
            }
        }
    };
}

pub(crate) use by_precision;

/// Set by Ctrl-C; the streams stop at the next chunk and write nothing.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Lets Ctrl-C stop the run: the first stops the streams at the next chunk (the temporary output
/// is removed), a second one ends the process at once.
pub fn catch_interrupts() {
    // Without a handler (one already set) Ctrl-C still ends the process, only less tidily.
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
}

/// The error of an interrupted run (exit status 130).
#[derive(Debug, thiserror::Error)]
#[error("interrupted: stopped before the end, no output written")]
pub struct Interrupted;

/// The `Interrupted` error once Ctrl-C was pressed.
pub fn check_interrupt() -> Result<()> {
    if INTERRUPTED.load(Ordering::Relaxed) {
        return Err(Interrupted.into());
    }
    Ok(())
}

/// What a handler needs to know besides its own options: the global options, and the engine.
pub struct Context {
    /// The order of quaternion components in files and options (`--scalar-first`).
    pub order: QuatOrder,
    /// `--precision`, if given.
    pub precision: Option<Precision>,
    pub backend: quatflux::Backend,
    pub quiet: bool,
    /// Rows per chunk (at least 1).
    pub chunk_rows: usize,
    pub on_invalid: OnInvalid,
    /// `--shape`, for raw inputs.
    pub shape: Option<Vec<i64>>,
    /// `--fsync`: outputs flushed to the device before they are renamed into place.
    pub fsync: bool,
    /// `--no-header`: CSV columns read by position.
    pub no_header: bool,
    /// `--delimiter`, if given.
    pub delimiter: Option<u8>,
    /// `--format-in`: the format of `-` and of inputs without a known extension.
    pub format_in: Option<io::Format>,
    /// `--format-out`: the format of an output `-` or without a known extension.
    pub format_out: Option<io::Format>,
    /// `--compression`: the codec of a Parquet or Arrow output.
    pub compression: Option<io::Codec>,
    /// Standard input's first bytes, kept for a second opening of `-`, made on first use.
    pub stdin: OnceCell<Arc<Mutex<Kept>>>,
    /// The f32 engine (`--backend`), made on first use.
    pub engine: OnceCell<quatflux::Engine>,
    /// The job's size in rows, at most (set with the precision from the inputs); `None`: unknown.
    pub work: Cell<Option<u64>>,
}

impl Context {
    /// Prints a note on stderr, unless `--quiet`.
    pub fn note(&self, msg: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("quatflux: {msg}");
        }
    }

    /// The engine of the f32 calls, made on first use; its notes (the engine chosen, and why
    /// when a GPU was passed over) shown unless `--quiet`.
    pub fn engine(&self) -> Result<&quatflux::Engine> {
        if let Some(e) = self.engine.get() {
            return Ok(e);
        }
        let rows = self
            .work
            .get()
            .map(|n| usize::try_from(n).unwrap_or(usize::MAX));
        let options = quatflux::gpu::GpuOptions::default();
        let engine = quatflux::Engine::with_options_for(self.backend, options, rows)?;
        for note in engine.notes() {
            self.note(note);
        }
        Ok(self.engine.get_or_init(|| engine))
    }

    /// `--precision`, or the inputs' own: f32 when every input is stored in float32, else f64;
    /// under `--backend auto` in f32, the job's size is noted for the engine's choice
    /// (`work_rows`).
    pub fn precision(&self, sources: &[&Source]) -> Result<Precision> {
        let p = self.precision.unwrap_or_else(|| {
            if !sources.is_empty() && sources.iter().all(|s| s.dtype() == Some(Dtype::F32)) {
                Precision::F32
            } else {
                Precision::F64
            }
        });
        if p == Precision::F64 && self.backend == quatflux::Backend::Gpu {
            bail!(
                "--precision f64 runs on the CPU engine (the GPU kernels are f32): use --precision f32 with --backend gpu{}",
                if self.precision.is_none() {
                    " (f64 was chosen because an input is CSV or float64)"
                } else {
                    ""
                }
            );
        }
        // Only `auto` in f32 chooses by size.
        if p == Precision::F32 && self.backend == quatflux::Backend::Auto {
            self.work.set(self.work_rows(sources)?);
        }
        Ok(p)
    }

    /// The most work the inputs can hold, in rows of a quaternion's size (a row of 4·K values
    /// counts K): a row count where the file has one, else the bound its size gives (a CSV's:
    /// one digit and one separator per value); `None` when an input's size is unknown.
    /// Standard input of unknown length is read ahead up to the GPU threshold's worth of rows,
    /// which the first chunk would wait for anyway, so a short stream is known to be short.
    fn work_rows(&self, sources: &[&Source]) -> Result<Option<u64>> {
        let mut most = 0;
        for s in sources {
            let units = (s.width() as u64 / 4).max(1);
            let rows = match s.rows() {
                Some(n) => n,
                None if !s.is_empty() => s.len() / row_bytes(s),
                None if s.path() == Path::new(STDIN) => {
                    let rows = (quatflux::AUTO_GPU_MIN_ROWS as u64).div_ceil(units);
                    let limit = rows.saturating_mul(row_bytes(s));
                    if rows > self.chunk_rows as u64 || limit > LOOK_AHEAD_LIMIT {
                        return Ok(None);
                    }
                    match self.stdin_size_within(limit)? {
                        Some(bytes) => bytes / row_bytes(s),
                        None => return Ok(None),
                    }
                }
                None => return Ok(None),
            };
            most = most.max(rows.saturating_mul(units));
        }
        Ok(Some(most))
    }

    /// Opens an input, with `--shape` if it is a raw file (whose shape errors then name the
    /// option, which the library does not know).
    pub fn open(&self, path: &Path, expect: &Expect) -> Result<Source> {
        self.open_input(path, expect, "", &[])
    }

    /// Opens the input of option `input` (`quats`), its CSV columns mapped by the pairs of
    /// `--columns` (`NAME=HEADER` or `INPUT.NAME=HEADER`) that name its values; a quaternion
    /// header that puts w last while `--scalar-first` says first is refused.
    pub fn open_input(
        &self,
        path: &Path,
        expect: &Expect,
        input: &str,
        columns: &[(String, String)],
    ) -> Result<Source> {
        self.open_source(path, expect, input, columns, None)
    }

    /// Opens an input as `open_input` does, for a handler that reads it a second time (its
    /// integer timestamps, exactly): returns the file to read it again from, `path` itself, or,
    /// for a CSV, Arrow or NPY input on standard input (`-`), a copy of it spooled whole into the
    /// system's temporary folder first and removed when the run ends; `None` for another format
    /// on standard input (streamed, never read twice).
    pub fn open_input_twice(
        &self,
        path: &Path,
        expect: &Expect,
        input: &str,
        columns: &[(String, String)],
    ) -> Result<(Source, Option<PathBuf>)> {
        if !io::is_stdio(path) {
            let source = self.open_input(path, expect, input, columns)?;
            return Ok((source, Some(path.to_path_buf())));
        }
        // What is read twice: a CSV's fields, an Arrow table's or an NPY array's integers.
        let twice = [
            io::Format::Csv,
            io::Format::Arrow,
            io::Format::ArrowStream,
            io::Format::Npy,
        ];
        if !twice.contains(&self.input_format(path)?) {
            return Ok((self.open_input(path, expect, input, columns)?, None));
        }
        let spool = self.spool_stdin()?;
        let file = File::open(&spool).with_context(|| format!("{STDIN}: cannot read its spool"))?;
        let len = file.metadata().map_or(0, |m| m.len());
        let reader: Box<dyn Read + Send> = Box::new(BufReader::with_capacity(1 << 20, file));
        let source = self.open_source(path, expect, input, columns, Some((reader, len)))?;
        Ok((source, Some(spool)))
    }

    /// Opens input `path`; standard input from `spooled` (a reader of its copy, and its length)
    /// when it was spooled.
    fn open_source(
        &self,
        path: &Path,
        expect: &Expect,
        input: &str,
        columns: &[(String, String)],
        spooled: Option<(Box<dyn Read + Send>, u64)>,
    ) -> Result<Source> {
        let format = self.input_format(path)?;
        let raw = matches!(format, io::Format::Raw(_));
        let shape = if raw { self.shape.as_deref() } else { None };
        let options = CsvOptions {
            header: !self.no_header,
            delimiter: self.delimiter,
            rename: renames(columns, input, expect),
        };
        let opened = if io::is_stdio(path) {
            let name = Path::new(STDIN);
            match spooled {
                Some((reader, len)) => {
                    Source::from_reader_with(name, reader, len, format, expect, shape, &options)
                }
                None => {
                    Source::from_stream(name, self.stdin_reader()?, format, expect, shape, &options)
                }
            }
        } else if io::Format::of(path).is_ok() {
            Source::open_with(path, expect, shape, &options)
        } else {
            Source::open_as(path, format, expect, shape, &options)
        };
        let source = opened.map_err(|mut e| {
            if raw {
                if e.msg.contains("its shape must be given") {
                    e.msg.push_str(" (--shape)");
                }
                e.msg = e.msg.replace("the given shape says", "--shape says");
            }
            e
        })?;
        // A TUM row's quaternion is x, y, z, w by definition: nothing to contradict.
        if let Some(cols) = source.file_columns()
            && source.format() != io::Format::Tum
            && self.order == QuatOrder::Wxyz
            && is_quats(expect)
            && cols[3] > cols[0]
        {
            bail!(
                "{}: the header puts w after x ({}), but --scalar-first says w comes first: a header's names give its order, so drop --scalar-first (or fix the names, or map them with --columns)",
                path.display(),
                source.header().join(",")
            );
        }
        Ok(source)
    }

    /// The format of input `path`: its extension's, else `--format-in`'s (which `-` needs).
    pub fn input_format(&self, path: &Path) -> Result<io::Format> {
        format_of(path, self.format_in, STDIN, "--format-in")
    }

    /// The format of output `path`: its extension's, else `--format-out`'s (which `-` needs).
    pub fn output_format(&self, path: &Path) -> Result<io::Format> {
        format_of(path, self.format_out, STDOUT, "--format-out")
    }

    /// The output at `path` (see [`Sink::create`]; `-`: standard output), made durable with
    /// `--fsync`; a TUM output is refused here, since its rows need times (see `create_timed`).
    pub fn create(
        &self,
        path: &Path,
        header: &[String],
        dims: &[usize],
        p: Precision,
    ) -> Result<Sink> {
        if self.output_format(path)? == io::Format::Tum && !header.iter().any(|h| h == "t") {
            bail!(
                "{}: a TUM trajectory's rows need a time, which this command does not give (integrate does: t = (k+1)·dt); write CSV, NPY or raw instead",
                output_name(path)
            );
        }
        self.sink(path, header, dims, p)
    }

    /// The output at `path` as `create` makes it, the time of row k (TUM) being (k+1)·`dt`: the
    /// end of the sample that row k follows.
    pub fn create_timed(
        &self,
        path: &Path,
        header: &[String],
        dims: &[usize],
        p: Precision,
        dt: f64,
    ) -> Result<Sink> {
        let mut sink = self.sink(path, header, dims, p)?;
        sink.set_times(dt, dt);
        Ok(sink)
    }

    /// The sink of `path`, a file or standard output.
    fn sink(&self, path: &Path, header: &[String], dims: &[usize], p: Precision) -> Result<Sink> {
        let format = self.output_format(path)?;
        let mut sink = if io::is_stdio(path) {
            let stdout = Box::new(std::io::stdout());
            Sink::to_stream(Path::new(STDOUT), stdout, format, header, dims, dtype(p))?
        } else if io::Format::of(path).is_ok() {
            Sink::create(path, header, dims, dtype(p))?
        } else {
            Sink::create_as(path, format, header, dims, dtype(p))?
        };
        sink.set_durable(self.fsync);
        if let Some(codec) = self.compression {
            sink.set_codec(codec)
                .map_err(|e| anyhow::anyhow!("{e} (--compression)"))?;
        }
        Ok(sink)
    }

    /// The header of quaternion columns, in the order of `--scalar-first`.
    pub fn quat_header(&self) -> Vec<String> {
        let names = self.order.from_xyzw(["qx", "qy", "qz", "qw"]);
        names.iter().map(|s| s.to_string()).collect()
    }

    /// A quaternion read from a row of `source` in its order, as x, y, z, w.
    pub fn quat_xyzw(&self, source: &Source, row: &[f64]) -> [f64; 4] {
        super::stream::input_order(self, source).to_xyzw([row[0], row[1], row[2], row[3]])
    }

    /// Refuses `--on-invalid skip|nan` for a command whose samples carry state to the next.
    pub fn require_on_invalid_error(&self, what: &str) -> Result<()> {
        if self.on_invalid != OnInvalid::Error {
            bail!(
                "--on-invalid {:?} does not apply to {what}: each sample carries the state to the next, so a bad one cannot be skipped; fix the input",
                self.on_invalid
            );
        }
        Ok(())
    }
}

/// The fewest bytes a row of `source` takes: its stored size in a binary format, else one digit
/// and one separator per value (CSV, TUM).
fn row_bytes(source: &Source) -> u64 {
    let width = source.width().max(1) as u64;
    match source.dtype() {
        Some(Dtype::F32) => 4 * width,
        Some(Dtype::F64) => 8 * width,
        None => 2 * width,
    }
}

/// How standard input is named in messages.
const STDIN: &str = "standard input";

/// How standard output is named in messages.
const STDOUT: &str = "standard output";

/// The format of `path` (`-`: the stream `stdio`): its extension's, else the one given by
/// `option`.
fn format_of(
    path: &Path,
    given: Option<io::Format>,
    stdio: &str,
    option: &str,
) -> Result<io::Format> {
    if io::is_stdio(path) {
        return given.ok_or_else(|| {
            anyhow::anyhow!(
                "{stdio} (-) has no name to tell its format: give {option} csv|npy|f32|f64|tum|arrow|arrows"
            )
        });
    }
    match (io::Format::of(path), given) {
        (Ok(format), _) => Ok(format),
        (Err(_), Some(format)) => Ok(format),
        (Err(e), None) => bail!("{e} ({option})"),
    }
}

/// An output's name in messages.
fn output_name(path: &Path) -> String {
    if io::is_stdio(path) {
        STDOUT.into()
    } else {
        path.display().to_string()
    }
}

/// The stored type of an output in this precision.
pub fn dtype(p: Precision) -> Dtype {
    match p {
        Precision::F32 => Dtype::F32,
        Precision::F64 => Dtype::F64,
    }
}

/// An output header from column names.
pub fn header(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// What an input of one quaternion per row must hold.
pub fn quats_expect() -> Expect {
    Expect::quaternions()
}

/// Whether `expect` is of quaternions named by the header (`qx … qw`).
fn is_quats(expect: &Expect) -> bool {
    expect.columns.len() == 4 && expect.columns[3][0] == "qw"
}

/// The pairs of `--columns` for the input of option `input`: `INPUT.NAME=HEADER`, or
/// `NAME=HEADER` for a name of its values; the prefixed ones win.
fn renames(columns: &[(String, String)], input: &str, expect: &Expect) -> Vec<(String, String)> {
    let mut plain = Vec::new();
    let mut prefixed = Vec::new();
    for (key, header) in columns {
        match key.split_once('.') {
            Some((i, name)) if i == input => prefixed.push((name.to_string(), header.clone())),
            Some(_) => {}
            None if expect
                .columns
                .iter()
                .any(|n| n[0].eq_ignore_ascii_case(key)) =>
            {
                plain.push((key.clone(), header.clone()))
            }
            None => {}
        }
    }
    plain.extend(prefixed);
    plain
}

/// Refuses a `--columns` key that names no value of the inputs (option name, expectation),
/// naming the keys that exist.
pub fn check_columns(columns: &[(String, String)], inputs: &[(&str, &Expect)]) -> Result<()> {
    let names = |e: &Expect| e.columns.iter().map(|n| n[0].clone()).collect::<Vec<_>>();
    let has = |e: &Expect, name: &str| names(e).iter().any(|n| n.eq_ignore_ascii_case(name));
    for (key, _) in columns {
        let known = match key.split_once('.') {
            Some((input, name)) => inputs.iter().any(|(i, e)| *i == input && has(e, name)),
            None => inputs.iter().any(|(_, e)| has(e, key)),
        };
        if !known {
            let keys: Vec<String> = inputs
                .iter()
                .filter(|(_, e)| !e.columns.is_empty())
                .map(|(i, e)| format!("{} (--{i}; also as {i}.NAME)", names(e).join(",")))
                .collect();
            if keys.is_empty() {
                bail!(
                    "--columns {key}: the inputs of this command are read by position, they have no column names to map"
                );
            }
            bail!(
                "--columns: unknown key {key:?}: the keys are {}",
                keys.join("; ")
            );
        }
    }
    Ok(())
}

/// A progress bar on stderr with rows/s, drawn only when stderr is a terminal and not `--quiet`.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
}

impl Progress {
    pub fn new(ctx: &Context, total_bytes: u64) -> Progress {
        use std::io::IsTerminal;
        let bar = (!ctx.quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(total_bytes),
                indicatif::ProgressDrawTarget::stderr_with_hz(4),
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{wide_bar}] {bytes}/{total_bytes} {msg} (eta {eta})",
                )
                .expect("the template is valid")
                .progress_chars("=> "),
            );
            bar
        });
        Progress {
            bar,
            start: Instant::now(),
        }
    }

    pub fn update(&self, bytes: u64, rows: u64) {
        if let Some(bar) = &self.bar {
            let secs = self.start.elapsed().as_secs_f64().max(1e-9);
            bar.set_position(bytes);
            bar.set_message(format!("{rows} rows, {:.0} rows/s", rows as f64 / secs));
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
