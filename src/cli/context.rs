//! What every handler shares: the run's settings and engine (`Context`), `by_precision!`, the Ctrl-C
//! flag, output headers and the progress bar.

use std::cell::OnceCell;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Result, bail};

use super::{OnInvalid, Precision};
use quatflux::QuatOrder;
use quatflux::io::{self, CsvOptions, Dtype, Expect, Sink, Source};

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
    /// The f32 engine (`--backend`), made on first use.
    pub engine: OnceCell<quatflux::Engine>,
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
        let engine = quatflux::Engine::new(self.backend)?;
        for note in engine.notes() {
            self.note(note);
        }
        Ok(self.engine.get_or_init(|| engine))
    }

    /// `--precision`, or the inputs' own: f32 when every input is stored in float32, else f64.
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
        Ok(p)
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
        let raw = matches!(io::Format::of(path)?, io::Format::Raw(_));
        let shape = if raw { self.shape.as_deref() } else { None };
        let options = CsvOptions {
            header: !self.no_header,
            delimiter: self.delimiter,
            rename: renames(columns, input, expect),
        };
        let source = Source::open_with(path, expect, shape, &options).map_err(|mut e| {
            if raw {
                if e.msg.contains("its shape must be given") {
                    e.msg.push_str(" (--shape)");
                }
                e.msg = e.msg.replace("the given shape says", "--shape says");
            }
            e
        })?;
        if let Some(cols) = source.file_columns()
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

    /// The output at `path` (see [`Sink::create`]), made durable with `--fsync`.
    pub fn create(
        &self,
        path: &Path,
        header: &[String],
        dims: &[usize],
        p: Precision,
    ) -> Result<Sink> {
        let mut sink = Sink::create(path, header, dims, dtype(p))?;
        sink.set_durable(self.fsync);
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
