//! One handler per subcommand: open the inputs, stream them through the engine chunk by chunk
//! (bounded memory whatever the input size; integration and IMU carry their state across
//! chunks), write the output to a temporary file renamed into place only on success.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::cell::OnceCell;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use glam::{DMat3, DQuat, DVec3, DVec4};

use super::{
    BackendArg, ChainArgs, Cli, Command, ComposeArgs, ConvertArgs, EarthFrameArg, FrameArg,
    ImuArgs, IntegrateArgs, OnInvalid, OrientationArg, Precision, RotateArgs,
};
use quatflux::io::{self, Dtype, Expect, FileError, Sink, Source};
use quatflux::{AngleUnit, EulerSeq, Frame, QuatOrder};

/// Runs the body once with `$m` naming the module of the precision's types and CPU functions
/// (`cpu::f32` or `cpu::f64`) and `$e` the engine that runs the operations: in f32 the `Engine`
/// chosen by `--backend`, in f64 the CPU engine; so each handler is written once for both.
macro_rules! by_precision {
    ($ctx:expr, $p:expr, $m:ident, $e:ident => $body:block) => {
        match $p {
            Precision::F32 => {
                #[allow(unused_imports)]
                use quatflux::cpu::f32 as $m;
                let $e = $ctx.engine()?;
                $body
            }
            Precision::F64 => {
                #[allow(unused_imports)]
                use quatflux::cpu::f64 as $m;
                let $e = &Cpu64;
                $body
            }
        }
    };
}

/// The f64 CPU engine under the method names of `Engine`, so each handler is written once.
struct Cpu64;

macro_rules! cpu64 {
    ($(fn $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty;)*) => {
        impl Cpu64 {
            $(fn $name(&self, $($arg: $ty),*) -> quatflux::Result<$ret> {
                quatflux::cpu::f64::$name($($arg),*)
            })*
        }
    };
}

cpu64! {
    fn rotate_each(quats: &[DQuat], vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_each_inverse(quats: &[DQuat], vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_all(quat: DQuat, vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_all_inverse(quat: DQuat, vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn compose_each(a: &[DQuat], b: &[DQuat], out: &mut [DQuat]) -> ();
    fn chain(quats: &[DQuat], k: usize, out: &mut [DQuat]) -> ();
    fn normalize(quats: &[DQuat], out: &mut [DQuat]) -> f64;
    fn quat_to_matrix(quats: &[DQuat], out: &mut [DMat3]) -> ();
    fn matrix_to_quat(matrices: &[DMat3], out: &mut [DQuat]) -> usize;
    fn quat_to_rotvec(quats: &[DQuat], unit: AngleUnit, out: &mut [DVec3]) -> ();
    fn rotvec_to_quat(rotvecs: &[DVec3], unit: AngleUnit, out: &mut [DQuat]) -> ();
    fn quat_to_axis_angle(quats: &[DQuat], unit: AngleUnit, out: &mut [DVec4]) -> ();
    fn axis_angle_to_quat(axis_angle: &[DVec4], unit: AngleUnit, out: &mut [DQuat]) -> ();
    fn euler_to_quat(angles: &[DVec3], seq: EulerSeq, unit: AngleUnit, out: &mut [DQuat]) -> ();
    fn quat_to_euler(quats: &[DQuat], seq: EulerSeq, unit: AngleUnit, out: &mut [DVec3], locked: Option<&mut [bool]>) -> usize;
}

impl Cpu64 {
    fn integrate_gyro(
        &self,
        omega: &[DVec3],
        dt: f64,
        initial: DQuat,
        frame: Frame,
        out: &mut [DQuat],
    ) -> quatflux::Result<()> {
        // The increments into `out`, then the scan in place: no second buffer.
        quatflux::cpu::f64::gyro_to_delta(omega, dt, out)?;
        quatflux::cpu::f64::prefix_product_in_place(out, initial, frame)
    }
}

/// `Engine::integrate_gyro` for the f32 engine: the GPU scan or the CPU one.
trait Integrate {
    fn integrate_gyro(
        &self,
        omega: &[glam::Vec3],
        dt: f32,
        initial: glam::Quat,
        frame: Frame,
        out: &mut [glam::Quat],
    ) -> quatflux::Result<()>;
}

impl Integrate for quatflux::Engine {
    fn integrate_gyro(
        &self,
        omega: &[glam::Vec3],
        dt: f32,
        initial: glam::Quat,
        frame: Frame,
        out: &mut [glam::Quat],
    ) -> quatflux::Result<()> {
        match self.gpu() {
            Some(gpu) => gpu.integrate_gyro(omega, dt, initial, frame, out),
            None => {
                quatflux::cpu::f32::gyro_to_delta(omega, dt, out)?;
                quatflux::cpu::f32::prefix_product_in_place(out, initial, frame)
            }
        }
    }
}

/// Set by Ctrl-C; the streams stop at the next chunk and write nothing.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The error of an interrupted run (exit status 130).
#[derive(Debug, thiserror::Error)]
#[error("interrupted: stopped before the end, no output written")]
pub struct Interrupted;

fn check_interrupt() -> Result<()> {
    if INTERRUPTED.load(Ordering::Relaxed) {
        return Err(Interrupted.into());
    }
    Ok(())
}

/// What the command needs to know besides its own options.
struct Ctx {
    order: QuatOrder,
    precision: Option<Precision>,
    backend: quatflux::Backend,
    quiet: bool,
    chunk: usize,
    on_invalid: OnInvalid,
    shape: Option<Vec<i64>>,
    /// The f32 engine (`--backend`), made on first use.
    engine: OnceCell<quatflux::Engine>,
}

impl Ctx {
    fn note(&self, msg: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("quatflux: {msg}");
        }
    }

    fn engine(&self) -> Result<&quatflux::Engine> {
        if let Some(e) = self.engine.get() {
            return Ok(e);
        }
        let engine = quatflux::Engine::new(self.backend)?;
        self.note(engine.describe());
        Ok(self.engine.get_or_init(|| engine))
    }

    /// `--precision`, or the inputs' own: f32 when every input is stored in float32, else f64.
    fn precision(&self, sources: &[&Source]) -> Result<Precision> {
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

    fn open(&self, path: &Path, expect: &Expect) -> Result<Source> {
        let shape = match io::Format::of(path)? {
            io::Format::Raw(_) => self.shape.as_deref(),
            _ => None,
        };
        Ok(Source::open(path, expect, shape)?)
    }

    fn quat_header(&self) -> Vec<String> {
        let names = self.order.from_xyzw(["qx", "qy", "qz", "qw"]);
        names.iter().map(|s| s.to_string()).collect()
    }

    fn quat(&self, row: &[f64]) -> [f64; 4] {
        self.order.to_xyzw([row[0], row[1], row[2], row[3]])
    }

    fn no_policy(&self, what: &str) -> Result<()> {
        if self.on_invalid != OnInvalid::Error {
            bail!(
                "--on-invalid {:?} does not apply to {what}: each sample carries the state to the next, so a bad one cannot be skipped; fix the input",
                self.on_invalid
            );
        }
        Ok(())
    }
}

fn dtype(p: Precision) -> Dtype {
    match p {
        Precision::F32 => Dtype::F32,
        Precision::F64 => Dtype::F64,
    }
}

fn header(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn parse_list<const N: usize>(what: &str, text: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!("{what} needs {N} comma-separated numbers, got {text:?}");
    }
    let mut out = [0.0f64; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p
            .parse()
            .with_context(|| format!("{what}: {p:?} is not a number"))?;
        if !o.is_finite() {
            bail!("{what}: {p:?} is not a finite number");
        }
    }
    Ok(out)
}

/// Parses `--shape` (`-1,3`, `1000,4`, `-1,8,4`).
pub fn parse_shape(text: &str) -> Result<Vec<i64>> {
    let dims: Vec<i64> = text
        .split(',')
        .map(|d| d.trim().parse::<i64>())
        .collect::<Result<_, _>>()
        .with_context(|| {
            format!("--shape {text:?}: expected comma-separated integers, e.g. -1,3")
        })?;
    if dims.len() < 2 || dims[0] < -1 || dims[1..].iter().any(|&d| d <= 0) {
        bail!(
            "--shape {text:?}: expected the row count (or -1 for all) then the row's dimensions, e.g. -1,3 or -1,8,4"
        );
    }
    Ok(dims)
}

/// A progress bar on stderr with rows/s, drawn only when stderr is a terminal and not `--quiet`.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
}

impl Progress {
    fn new(ctx: &Ctx, total_bytes: u64) -> Progress {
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

    fn update(&self, bytes: u64, rows: u64) {
        if let Some(bar) = &self.bar {
            let secs = self.start.elapsed().as_secs_f64().max(1e-9);
            bar.set_position(bytes);
            bar.set_message(format!("{rows} rows, {:.0} rows/s", rows as f64 / secs));
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Places a library error in the file its field names.
fn place(e: quatflux::Error, sources: &[&Source], fields: &[&str], start: u64) -> anyhow::Error {
    let i = e
        .field()
        .and_then(|f| fields.iter().position(|g| *g == f))
        .unwrap_or(0);
    match (e.row(), e.field()) {
        (Some(row), Some(field)) => anyhow::Error::new(sources[i].error_at(
            start + row as u64,
            None,
            format!("{field} {}", e.detail()),
        )),
        _ => anyhow::anyhow!("{}: {e}", sources[i].path().display()),
    }
}

/// Whether a row can enter the engine: finite, and for a quaternion a usable norm.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Quat,
    Values,
}

fn row_ok(role: Role, row: &[f64], p: Precision) -> bool {
    if !row.iter().all(|x| x.is_finite()) {
        return false;
    }
    match (role, p) {
        (Role::Values, _) => true,
        (Role::Quat, Precision::F64) => {
            let n2: f64 = row.iter().map(|x| x * x).sum();
            n2.is_finite() && n2 >= f64::MIN_POSITIVE
        }
        (Role::Quat, Precision::F32) => {
            let n2: f32 = row.iter().map(|&x| (x as f32) * (x as f32)).sum();
            n2.is_finite() && n2 >= f32::MIN_POSITIVE
        }
    }
}

/// A harmless row that stands in for an invalid one while the chunk runs.
fn neutral(role: Role, width: usize, order: QuatOrder) -> Vec<f64> {
    match role {
        Role::Quat => order.from_xyzw([0.0, 0.0, 0.0, 1.0]).to_vec(),
        Role::Values if width == 9 => vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        Role::Values if width == 4 => vec![1.0, 0.0, 0.0, 0.0],
        Role::Values => vec![0.0; width],
    }
}

/// One input of a row-by-row operation: the file, what its rows are, the library's name for it.
struct Input {
    source: Source,
    role: Role,
    field: &'static str,
}

/// Reads the next chunk of every input in lockstep; 0 at the end. Inputs of different lengths
/// are an error naming both files and their row counts.
fn read_lockstep(rows: usize, inputs: &mut [Input], bufs: &mut [Vec<f64>]) -> Result<usize> {
    let mut n = None;
    for i in 0..inputs.len() {
        let got = inputs[i].source.read(rows, &mut bufs[i])?;
        match n {
            None => n = Some(got),
            Some(m) if m != got => return Err(length_mismatch(inputs)),
            Some(_) => {}
        }
    }
    Ok(n.unwrap_or(0))
}

fn length_mismatch(inputs: &mut [Input]) -> anyhow::Error {
    let mut counts = Vec::new();
    for input in inputs.iter_mut() {
        match input.source.count_rest() {
            Ok(n) => counts.push(n),
            Err(e) => return e.into(),
        }
    }
    let parts: Vec<String> = inputs
        .iter()
        .zip(&counts)
        .map(|(i, n)| format!("{} has {n} rows", i.source.path().display()))
        .collect();
    anyhow::anyhow!(
        "inputs of different lengths: {} (every input needs one row per record)",
        parts.join(" but ")
    )
}

fn check_lengths(inputs: &[Input]) -> Result<()> {
    let known: Vec<(u64, &Source)> = inputs
        .iter()
        .filter_map(|i| i.source.rows().map(|n| (n, &i.source)))
        .collect();
    if let Some(&(n0, s0)) = known.first()
        && let Some(&(n, s)) = known.iter().find(|(n, _)| *n != n0)
    {
        bail!(
            "inputs of different lengths: {} has {n0} rows but {} has {n} (every input needs one row per record)",
            s0.path().display(),
            s.path().display()
        );
    }
    Ok(())
}

/// What a row-by-row run did.
struct Done {
    rows: u64,
    invalid: u64,
    first_invalid: Option<String>,
}

/// Streams row-by-row work: each chunk of the inputs goes through `compute` (input buffers, row
/// count, output values) and into the sink. Invalid rows follow `--on-invalid`: the first is an
/// error naming its place, or each is skipped, or its output row is NaN.
fn stream_rows(
    ctx: &Ctx,
    p: Precision,
    inputs: &mut [Input],
    sink: &mut Sink,
    out_width: usize,
    mut compute: impl FnMut(&[Vec<f64>], usize, &mut Vec<f64>) -> quatflux::Result<()>,
) -> Result<Done> {
    check_lengths(inputs)?;
    let total: u64 = inputs.iter().map(|i| i.source.len()).sum();
    let progress = Progress::new(ctx, total);
    let mut bufs = vec![Vec::new(); inputs.len()];
    let mut out = Vec::new();
    let mut done = Done {
        rows: 0,
        invalid: 0,
        first_invalid: None,
    };
    let fields: Vec<&str> = inputs.iter().map(|i| i.field).collect();
    loop {
        check_interrupt()?;
        let start = inputs[0].source.rows_read();
        let n = read_lockstep(ctx.chunk, inputs, &mut bufs)?;
        if n == 0 {
            break;
        }
        let mut bad = vec![false; n];
        if ctx.on_invalid != OnInvalid::Error {
            for (input, buf) in inputs.iter().zip(&mut bufs) {
                let w = input.source.width();
                let stand_in = neutral(input.role, w, ctx.order);
                for (r, row) in buf.chunks_exact_mut(w).enumerate() {
                    if !row_ok(input.role, row, p) {
                        bad[r] = true;
                        row.copy_from_slice(&stand_in);
                    }
                }
            }
        }
        loop {
            out.clear();
            match compute(&bufs, n, &mut out) {
                Ok(()) => break,
                Err(e) => {
                    let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
                    let (Some(row), OnInvalid::Skip | OnInvalid::Nan) = (e.row(), ctx.on_invalid)
                    else {
                        return Err(place(e, &sources, &fields, start));
                    };
                    // What the engine still refuses (a singular matrix, …): stand it in, rerun.
                    let row = row.min(n - 1);
                    if bad[row] {
                        return Err(place(e, &sources, &fields, start));
                    }
                    bad[row] = true;
                    for (input, buf) in inputs.iter().zip(&mut bufs) {
                        let w = input.source.width();
                        buf[row * w..(row + 1) * w]
                            .copy_from_slice(&neutral(input.role, w, ctx.order));
                    }
                }
            }
        }
        let invalid = bad.iter().filter(|b| **b).count();
        if invalid > 0 {
            if done.first_invalid.is_none() {
                let r = bad.iter().position(|b| *b).expect("one is bad");
                done.first_invalid = Some(inputs[0].source.at(start + r as u64, None));
            }
            done.invalid += invalid as u64;
            match ctx.on_invalid {
                OnInvalid::Nan => {
                    for (r, _) in bad.iter().enumerate().filter(|(_, b)| **b) {
                        out[r * out_width..(r + 1) * out_width].fill(f64::NAN);
                    }
                }
                _ => {
                    let kept: Vec<f64> = out
                        .chunks_exact(out_width)
                        .zip(&bad)
                        .filter(|(_, b)| !**b)
                        .flat_map(|(row, _)| row.iter().copied())
                        .collect();
                    out = kept;
                }
            }
        }
        sink.write(&out)?;
        done.rows += n as u64;
        let pos: u64 = inputs.iter().map(|i| i.source.position()).sum();
        progress.update(pos, done.rows);
    }
    progress.finish();
    if done.invalid > 0 {
        let what = match ctx.on_invalid {
            OnInvalid::Skip => "skipped (left out of the output)",
            _ => "written as NaN",
        };
        ctx.note(format!(
            "{} of {} rows were invalid (NaN, infinity, zero norm, not a rotation) and were {what}; the first: {}",
            done.invalid,
            done.rows,
            done.first_invalid.as_deref().unwrap_or("?")
        ));
    }
    Ok(done)
}

/// Parses the command line, runs it, and turns an error into a message and exit status 1
/// (130 when interrupted).
pub fn run(cli: Cli) -> Result<ExitCode> {
    let backend = match cli.backend {
        BackendArg::Auto => quatflux::Backend::Auto,
        BackendArg::Gpu => quatflux::Backend::Gpu,
        BackendArg::Cpu => quatflux::Backend::Cpu,
    };
    if cli.chunk_rows == 0 {
        bail!("--chunk-rows must be at least 1");
    }
    let shape = cli.shape.as_deref().map(parse_shape).transpose()?;
    let ctx = Ctx {
        order: if cli.scalar_first {
            QuatOrder::Wxyz
        } else {
            QuatOrder::Xyzw
        },
        precision: cli.precision,
        backend,
        quiet: cli.quiet,
        chunk: cli.chunk_rows,
        on_invalid: cli.on_invalid,
        shape,
        engine: OnceCell::new(),
    };
    if !matches!(cli.command, Command::Info | Command::Bench(_)) {
        // The first Ctrl-C stops at the next chunk (the temporary output is removed); a second
        // one ends the process at once.
        let _ = ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    match cli.command {
        Command::Rotate(a) => rotate(&ctx, a)?,
        Command::Compose(a) => compose(&ctx, a)?,
        Command::Chain(a) => chain(&ctx, a)?,
        Command::Integrate(a) => integrate(&ctx, a)?,
        Command::Imu(a) => imu(&ctx, a)?,
        Command::Bench(a) => super::bench::bench(&a)?,
        Command::Convert(a) => convert(&ctx, a)?,
        Command::Info => info(),
    }
    Ok(ExitCode::SUCCESS)
}

fn info() {
    println!("quatflux {}", env!("CARGO_PKG_VERSION"));
    println!(
        "CPU engine: f32 and f64, {} threads (rayon; RAYON_NUM_THREADS overrides)",
        rayon::current_num_threads()
    );
    #[cfg(target_arch = "x86_64")]
    println!("f32 rotate_each kernel: SSE2");
    let options = quatflux::gpu::GpuOptions::default();
    let adapters = quatflux::gpu::Gpu::adapters(&options);
    if adapters.is_empty() {
        println!(
            "GPU adapters: none (apt-get install mesa-vulkan-drivers libvulkan1 for Mesa's software Vulkan)"
        );
    }
    for a in &adapters {
        let i = a.get_info();
        println!(
            "GPU adapter: {} ({:?}, {:?})",
            i.name, i.backend, i.device_type
        );
    }
    match quatflux::gpu::Gpu::new(options) {
        Ok(gpu) => {
            let r = gpu.adapter();
            println!("chosen (high performance; WGPU_BACKEND / WGPU_ADAPTER_NAME override): {r}");
            println!(
                "  max storage binding {} MiB, {} workgroups per dimension, timestamp queries: {}",
                r.max_binding >> 20,
                r.max_workgroups,
                if r.timestamps { "yes" } else { "no" }
            );
        }
        Err(e) => println!("chosen: none ({e})"),
    }
}

fn quats_expect() -> Expect {
    Expect::rows("quaternions", 4)
}

fn rotate(ctx: &Ctx, a: RotateArgs) -> Result<()> {
    io::check_output(&a.out, &[&a.quats, &a.vectors])?;
    let mut single = quats_expect();
    single.single = true;
    let mut q = ctx.open(&a.quats, &single)?;
    let v = ctx.open(&a.vectors, &Expect::rows("vectors", 3))?;
    // One quaternion for all vectors, or one per vector.
    let mut first = Vec::new();
    let broadcast = match q.rows() {
        Some(n) => n == 1,
        None => q.read(2, &mut first)? == 1,
    };
    let p = ctx.precision(&[&q, &v])?;
    let mut sink = Sink::create(&a.out, &header(&["x", "y", "z"]), &[3], dtype(p))?;
    let done = if broadcast {
        if first.is_empty() {
            q.read(1, &mut first)?;
        }
        let quat = ctx.quat(&first);
        let mut inputs = [Input {
            source: v,
            role: Role::Values,
            field: "vectors",
        }];
        by_precision!(ctx, p, m, e => {
            let quat = m::Quat::from_array(quat.map(|x| x as m::Real));
            let mut vecs = Vec::new();
            stream_rows(ctx, p, &mut inputs, &mut sink, 3, |bufs, n, out| {
                vecs.clear();
                vecs.extend(bufs[0].chunks_exact(3).map(|c| m::Vec3::new(c[0] as m::Real, c[1] as m::Real, c[2] as m::Real)));
                let mut res = vec![m::Vec3::ZERO; n];
                if a.inverse { e.rotate_all_inverse(quat, &vecs, &mut res) } else { e.rotate_all(quat, &vecs, &mut res) }?;
                out.extend(res.iter().flat_map(|r| r.to_array()).map(|x| x as f64));
                Ok(())
            })
            .map_err(|err| match err.downcast_ref::<FileError>() {
                // The one quaternion is at fault: say so in its own file.
                Some(fe) if fe.msg.starts_with("quat ") => anyhow::Error::new(q.error_at(0, None, fe.msg.clone())),
                _ => err,
            })?
        })
    } else {
        let q = ctx.open(&a.quats, &quats_expect())?;
        let mut inputs = [
            Input {
                source: q,
                role: Role::Quat,
                field: "quats",
            },
            Input {
                source: v,
                role: Role::Values,
                field: "vectors",
            },
        ];
        by_precision!(ctx, p, m, e => {
            let (mut quats, mut vecs) = (Vec::new(), Vec::new());
            stream_rows(ctx, p, &mut inputs, &mut sink, 3, |bufs, n, out| {
                quats.clear();
                quats.extend(bufs[0].chunks_exact(4).map(|c| m::Quat::from_array(ctx.quat(c).map(|x| x as m::Real))));
                vecs.clear();
                vecs.extend(bufs[1].chunks_exact(3).map(|c| m::Vec3::new(c[0] as m::Real, c[1] as m::Real, c[2] as m::Real)));
                let mut res = vec![m::Vec3::ZERO; n];
                if a.inverse { e.rotate_each_inverse(&quats, &vecs, &mut res) } else { e.rotate_each(&quats, &vecs, &mut res) }?;
                out.extend(res.iter().flat_map(|r| r.to_array()).map(|x| x as f64));
                Ok(())
            })?
        })
    };
    let rows = sink.finish()?;
    ctx.note(format!(
        "rotated {} vectors into {} ({rows} rows)",
        done.rows,
        a.out.display()
    ));
    Ok(())
}

fn compose(ctx: &Ctx, a: ComposeArgs) -> Result<()> {
    io::check_output(&a.out, &[&a.left, &a.right])?;
    let l = ctx.open(&a.left, &quats_expect())?;
    let r = ctx.open(&a.right, &quats_expect())?;
    let p = ctx.precision(&[&l, &r])?;
    let mut sink = Sink::create(&a.out, &ctx.quat_header(), &[4], dtype(p))?;
    let mut inputs = [
        Input {
            source: l,
            role: Role::Quat,
            field: "left",
        },
        Input {
            source: r,
            role: Role::Quat,
            field: "right",
        },
    ];
    let done = by_precision!(ctx, p, m, e => {
        let (mut lq, mut rq) = (Vec::new(), Vec::new());
        stream_rows(ctx, p, &mut inputs, &mut sink, 4, |bufs, n, out| {
            for (q, buf) in [(&mut lq, &bufs[0]), (&mut rq, &bufs[1])] {
                q.clear();
                q.extend(buf.chunks_exact(4).map(|c| m::Quat::from_array(ctx.quat(c).map(|x| x as m::Real))));
            }
            let mut res = vec![m::Quat::IDENTITY; n];
            e.compose_each(&lq, &rq, &mut res)?;
            out.extend(res.iter().flat_map(|q| ctx.order.from_xyzw(q.to_array())).map(|x| x as f64));
            Ok(())
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "composed {} pairs into {}",
        done.rows,
        a.out.display()
    ));
    Ok(())
}

fn chain(ctx: &Ctx, a: ChainArgs) -> Result<()> {
    io::check_output(&a.out, &[&a.quats])?;
    let expect = Expect {
        what: "chains of quaternions".into(),
        dims: vec![None, Some(4)],
        single: false,
    };
    let t = ctx.open(&a.quats, &expect)?;
    let k = t.dims()[0];
    let p = ctx.precision(&[&t])?;
    let mut sink = Sink::create(&a.out, &ctx.quat_header(), &[4], dtype(p))?;
    let mut inputs = [Input {
        source: t,
        role: Role::Values,
        field: "quats",
    }];
    let order = ctx.order;
    let done = by_precision!(ctx, p, m, e => {
        let mut quats = Vec::new();
        stream_rows(ctx, p, &mut inputs, &mut sink, 4, |bufs, n, out| {
            quats.clear();
            quats.extend(bufs[0].chunks_exact(4).map(|c| m::Quat::from_array(ctx.quat(c).map(|x| x as m::Real))));
            let mut res = vec![m::Quat::IDENTITY; n];
            // The library counts quaternions; the file counts rows of k.
            e.chain(&quats, k, &mut res).map_err(|err| match err {
                quatflux::Error::NonFinite { row, .. } => quatflux::Error::NonFinite { field: "quats", row: row / k },
                quatflux::Error::ZeroNorm { row, .. } => quatflux::Error::ZeroNorm { field: "quats", row: row / k },
                quatflux::Error::NormOverflow { row, .. } => quatflux::Error::NormOverflow { field: "quats", row: row / k },
                other => other,
            })?;
            out.extend(res.iter().flat_map(|q| order.from_xyzw(q.to_array())).map(|x| x as f64));
            Ok(())
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "chained {} rows of {k} into {}",
        done.rows,
        a.out.display()
    ));
    Ok(())
}

fn integrate(ctx: &Ctx, a: IntegrateArgs) -> Result<()> {
    io::check_output(&a.out, &[&a.gyro])?;
    ctx.no_policy("integrate")?;
    if !(a.dt.is_finite() && a.dt > 0.0) {
        bail!("invalid dt: {} is not a finite number above 0", a.dt);
    }
    let initial = ctx.order.to_xyzw(parse_list::<4>("--initial", &a.initial)?);
    let n2: f64 = initial.iter().map(|x| x * x).sum();
    if n2 < f64::MIN_POSITIVE {
        bail!(
            "--initial {}: has zero norm and names no rotation",
            a.initial
        );
    }
    let g = ctx.open(&a.gyro, &Expect::rows("angular rates", 3))?;
    let frame = match a.frame {
        FrameArg::Body => Frame::Body,
        FrameArg::World => Frame::World,
    };
    let p = ctx.precision(&[&g])?;
    let mut sink = Sink::create(&a.out, &ctx.quat_header(), &[4], dtype(p))?;
    let mut inputs = [Input {
        source: g,
        role: Role::Values,
        field: "gyro",
    }];
    let order = ctx.order;
    let done = by_precision!(ctx, p, m, e => {
        // The orientation carried from chunk to chunk: q_{−1}, then the last of each chunk.
        let mut carry = m::Quat::from_array(initial.map(|x| x as m::Real));
        let mut rates = Vec::new();
        stream_rows(ctx, p, &mut inputs, &mut sink, 4, |bufs, n, out| {
            rates.clear();
            rates.extend(bufs[0].chunks_exact(3).map(|c| m::Vec3::new(c[0] as m::Real, c[1] as m::Real, c[2] as m::Real)));
            let mut res = vec![m::Quat::IDENTITY; n];
            e.integrate_gyro(&rates, a.dt as m::Real, carry, frame, &mut res)?;
            carry = res[n - 1];
            out.extend(res.iter().flat_map(|q| order.from_xyzw(q.to_array())).map(|x| x as f64));
            Ok(())
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "integrated {} samples into {}",
        done.rows,
        a.out.display()
    ));
    Ok(())
}

/// A rotation form of `convert`.
#[derive(Clone, Copy, Debug)]
enum Form {
    Quat,
    Matrix,
    Rotvec,
    AxisAngle,
    Euler(EulerSeq),
}

impl Form {
    fn parse(s: &str) -> Result<Form> {
        Ok(match s {
            "quat" => Form::Quat,
            "matrix" => Form::Matrix,
            "rotvec" => Form::Rotvec,
            "axis-angle" => Form::AxisAngle,
            _ => match s.strip_prefix("euler:") {
                Some(seq) => Form::Euler(seq.parse()?),
                None => bail!(
                    "unknown form {s:?}: expected quat, matrix, rotvec, axis-angle or euler:SEQ (e.g. euler:ZYX)"
                ),
            },
        })
    }

    fn dims(self) -> Vec<usize> {
        match self {
            Form::Quat | Form::AxisAngle => vec![4],
            Form::Matrix => vec![3, 3],
            Form::Rotvec | Form::Euler(_) => vec![3],
        }
    }

    fn header(self, ctx: &Ctx) -> Vec<String> {
        match self {
            Form::Quat => ctx.quat_header(),
            Form::Matrix => header(&[
                "m00", "m01", "m02", "m10", "m11", "m12", "m20", "m21", "m22",
            ]),
            Form::Rotvec => header(&["rx", "ry", "rz"]),
            Form::AxisAngle => header(&["ux", "uy", "uz", "angle"]),
            Form::Euler(seq) => {
                let s = seq.to_string();
                s.chars()
                    .enumerate()
                    .map(|(i, c)| format!("angle{}_{c}", i + 1))
                    .collect()
            }
        }
    }
}

fn convert(ctx: &Ctx, a: ConvertArgs) -> Result<()> {
    io::check_output(&a.out, &[&a.input])?;
    let (from, to) = (Form::parse(&a.from)?, Form::parse(&a.to)?);
    let unit = if a.degrees {
        AngleUnit::Degrees
    } else {
        AngleUnit::Radians
    };
    let expect = Expect {
        what: format!("{} rows", a.from),
        dims: from.dims().into_iter().map(Some).collect(),
        single: false,
    };
    let t = ctx.open(&a.input, &expect)?;
    let p = ctx.precision(&[&t])?;
    let mut sink = Sink::create(&a.out, &to.header(ctx), &to.dims(), dtype(p))?;
    let width: usize = to.dims().iter().product();
    let mut inputs = [Input {
        source: t,
        role: if matches!(from, Form::Quat) {
            Role::Quat
        } else {
            Role::Values
        },
        field: "input",
    }];
    let (mut projected, mut locked) = (0usize, 0usize);
    let done = by_precision!(ctx, p, m, e => {
        stream_rows(ctx, p, &mut inputs, &mut sink, width, |bufs, n, out| {
            let buf = &bufs[0];
            let real = |i: usize| buf[i] as m::Real;
            let mut quats = vec![m::Quat::IDENTITY; n];
            match from {
                Form::Quat => {
                    for (q, c) in quats.iter_mut().zip(buf.chunks_exact(4)) {
                        *q = m::Quat::from_array(ctx.quat(c).map(|x| x as m::Real));
                    }
                }
                Form::Matrix => {
                    let mats: Vec<m::Mat3> = (0..n).map(|i| m::Mat3::from_cols_array(&std::array::from_fn(|k| real(9 * i + k))).transpose()).collect();
                    projected += e.matrix_to_quat(&mats, &mut quats)?;
                }
                Form::Rotvec => {
                    let r: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| real(3 * i + k)))).collect();
                    e.rotvec_to_quat(&r, unit, &mut quats)?;
                }
                Form::AxisAngle => {
                    let r: Vec<m::Vec4> = (0..n).map(|i| m::Vec4::from_array(std::array::from_fn(|k| real(4 * i + k)))).collect();
                    e.axis_angle_to_quat(&r, unit, &mut quats)?;
                }
                Form::Euler(seq) => {
                    let r: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| real(3 * i + k)))).collect();
                    e.euler_to_quat(&r, seq, unit, &mut quats)?;
                }
            }
            match to {
                Form::Quat => {
                    e.normalize(&quats.clone(), &mut quats)?;
                    out.extend(quats.iter().flat_map(|q| ctx.order.from_xyzw(q.to_array())).map(|x| x as f64));
                }
                Form::Matrix => {
                    let mut mats = vec![m::Mat3::IDENTITY; n];
                    e.quat_to_matrix(&quats, &mut mats)?;
                    out.extend(mats.iter().flat_map(|x| x.transpose().to_cols_array()).map(|x| x as f64));
                }
                Form::Rotvec => {
                    let mut r = vec![m::Vec3::ZERO; n];
                    e.quat_to_rotvec(&quats, unit, &mut r)?;
                    out.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
                }
                Form::AxisAngle => {
                    let mut r = vec![m::Vec4::ZERO; n];
                    e.quat_to_axis_angle(&quats, unit, &mut r)?;
                    out.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
                }
                Form::Euler(seq) => {
                    let mut r = vec![m::Vec3::ZERO; n];
                    locked += e.quat_to_euler(&quats, seq, unit, &mut r, None)?;
                    out.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
                }
            }
            Ok(())
        })?
    });
    sink.finish()?;
    let n = done.rows;
    if projected > 0 {
        ctx.note(format!(
            "{projected} of {n} matrices were not orthogonal and were projected onto the nearest rotation"
        ));
    }
    if locked > 0 {
        ctx.note(format!(
            "{locked} of {n} rows are at gimbal lock: their third angle is set to 0 and the first carries the rest"
        ));
    }
    ctx.note(format!(
        "converted {n} rows from {} to {} into {}",
        a.from,
        a.to,
        a.out.display()
    ));
    Ok(())
}

/// Where each sensor's columns are in the inputs: (input index, first column or column list).
struct ImuLayout {
    time: Option<(usize, usize)>,
    gyro: Option<(usize, [usize; 3])>,
    accel: (usize, [usize; 3]),
    mag: Option<(usize, [usize; 3])>,
    quats: Option<(usize, [usize; 4])>,
}

/// Opens the IMU inputs: one CSV log with named columns, or one file per sensor.
fn imu_inputs(ctx: &Ctx, a: &ImuArgs) -> Result<(Vec<Input>, ImuLayout)> {
    let given = a.orientation == OrientationArg::Given;
    if let Some(path) = &a.input {
        if io::Format::of(path)? != io::Format::Csv {
            bail!(
                "{}: an IMU log is a CSV file with a header naming its columns; for NPY or raw data give --gyro, --accel (and --mag, --quats) as separate files",
                path.display()
            );
        }
        let mut mapping = std::collections::HashMap::new();
        for pair in a
            .columns
            .split(',')
            .map(str::trim)
            .filter(|p| !p.is_empty())
        {
            let Some((name, header)) = pair.split_once('=') else {
                bail!("--columns: {pair:?} is not NAME=HEADER (e.g. gx=GyroX)");
            };
            mapping.insert(name.trim().to_string(), header.trim().to_string());
        }
        let log = ctx.open(
            path,
            &Expect {
                what: "IMU log columns".into(),
                dims: vec![None],
                single: false,
            },
        )?;
        let find = |name: &str| {
            let header = mapping.get(name).map(String::as_str).unwrap_or(name);
            log.header().iter().position(|h| h == header)
        };
        let need = |names: &[&str]| -> Result<Vec<usize>> {
            names
                .iter()
                .map(|name| {
                    find(name).ok_or_else(|| {
                        anyhow::anyhow!(
                            "{}: no column {name:?} (header: {}); --columns maps another name, e.g. --columns {name}=MyName",
                            log.path().display(),
                            log.header().join(",")
                        )
                    })
                })
                .collect()
        };
        let three = |v: Vec<usize>| [v[0], v[1], v[2]];
        let accel = (0, three(need(&["ax", "ay", "az"])?));
        let gyro = if given {
            None
        } else {
            Some((0, three(need(&["gx", "gy", "gz"])?)))
        };
        let mag = match ["mx", "my", "mz"].map(find) {
            [Some(x), Some(y), Some(z)] => Some((0, [x, y, z])),
            [None, None, None] => None,
            _ => bail!(
                "{}: a magnetometer needs all of mx, my, mz",
                log.path().display()
            ),
        };
        let quats = if given {
            let c = need(&["qx", "qy", "qz", "qw"]).map_err(|e| {
                anyhow::anyhow!("--orientation given needs qx,qy,qz,qw columns: {e}")
            })?;
            Some((0, [c[0], c[1], c[2], c[3]]))
        } else {
            None
        };
        let time = find("t").map(|c| (0, c));
        let layout = ImuLayout {
            time,
            gyro,
            accel,
            mag,
            quats,
        };
        return Ok((
            vec![Input {
                source: log,
                role: Role::Values,
                field: "log",
            }],
            layout,
        ));
    }
    let Some(accel_path) = &a.accel else {
        bail!("give --input LOG.csv, or --accel (with --gyro, or --quats and --orientation given)");
    };
    let mut inputs = vec![Input {
        source: ctx.open(accel_path, &Expect::rows("accelerometer rows", 3))?,
        role: Role::Values,
        field: "accel",
    }];
    let add = |inputs: &mut Vec<Input>, path: &Path, what: &str, width, field| -> Result<usize> {
        inputs.push(Input {
            source: ctx.open(path, &Expect::rows(what, width))?,
            role: Role::Values,
            field,
        });
        Ok(inputs.len() - 1)
    };
    let gyro = if given {
        None
    } else {
        let Some(path) = &a.gyro else {
            bail!("--orientation gyro needs --gyro (or --input)")
        };
        Some((
            add(&mut inputs, path, "gyroscope rows", 3, "gyro")?,
            [0, 1, 2],
        ))
    };
    let mag = match &a.mag {
        Some(path) => Some((
            add(&mut inputs, path, "magnetometer rows", 3, "mag")?,
            [0, 1, 2],
        )),
        None => None,
    };
    let quats = if given {
        let Some(path) = &a.quats else {
            bail!("--orientation given needs --quats (or qx,qy,qz,qw columns in --input)")
        };
        let i = add(&mut inputs, path, "quaternions", 4, "orientation")?;
        let c: [usize; 4] = ctx.order.to_xyzw([0, 1, 2, 3]);
        Some((i, c))
    } else {
        None
    };
    let layout = ImuLayout {
        time: None,
        gyro,
        accel: (0, [0, 1, 2]),
        mag,
        quats,
    };
    Ok((inputs, layout))
}

/// The last sample of a chunk, prepended to the next chunk so that the trapezoid sums and the
/// orientation continue across it exactly as they would within one chunk.
struct ImuCarry {
    /// Its raw inputs (one row per input, as read).
    rows: Vec<Vec<f64>>,
    /// The orientation before it (x, y, z, w), for the gyro integration of the overlap.
    q_before: [f64; 4],
    /// Its orientation (x, y, z, w), the overlap's given orientation under a filter.
    q: [f64; 4],
    /// Its velocity and position.
    v: [f64; 3],
    p: [f64; 3],
}

/// The running states of the orientation filter across chunks, in the precision of the run.
enum Filtering {
    F64(quatflux::filter::FilterState<DQuat, DVec3>),
    F32(quatflux::filter::FilterState<glam::Quat, glam::Vec3>),
}

/// A track as rows of f64: q (x, y, z, w), a, v, p, then m (zero without a magnetometer).
fn track_rows<Q: Copy, V: Copy>(
    t: &quatflux::imu::ImuTrack<Q, V>,
    q: impl Fn(Q) -> [f64; 4],
    v: impl Fn(V) -> [f64; 3],
) -> Vec<[f64; 17]> {
    (0..t.orientation.len())
        .map(|k| {
            let mut r = [0.0; 17];
            r[..4].copy_from_slice(&q(t.orientation[k]));
            r[4..7].copy_from_slice(&v(t.accel[k]));
            r[7..10].copy_from_slice(&v(t.velocity[k]));
            r[10..13].copy_from_slice(&v(t.position[k]));
            if let Some(m) = &t.mag {
                r[13..16].copy_from_slice(&v(m[k]));
            }
            r
        })
        .collect()
}

fn imu(ctx: &Ctx, a: ImuArgs) -> Result<()> {
    let paths: Vec<&Path> = [&a.input, &a.gyro, &a.accel, &a.mag, &a.quats]
        .into_iter()
        .flatten()
        .map(|p| p.as_path())
        .collect();
    io::check_output(&a.out, &paths)?;
    ctx.no_policy("imu")?;
    if let Some(dt) = a.dt
        && !(dt.is_finite() && dt > 0.0)
    {
        bail!("invalid dt: {dt} is not a finite number above 0");
    }
    let (mut inputs, layout) = imu_inputs(ctx, &a)?;
    let frame = match a.frame {
        EarthFrameArg::Enu => quatflux::imu::EarthFrame::Enu,
        EarthFrameArg::Nwu => quatflux::imu::EarthFrame::Nwu,
        EarthFrameArg::Ned => quatflux::imu::EarthFrame::Ned,
    };
    let initial = ctx.order.to_xyzw(parse_list::<4>("--initial", &a.initial)?);
    let base = quatflux::imu::ImuConfig {
        dt: a.dt.unwrap_or(1.0),
        initial: DQuat::from_array(initial),
        v0: DVec3::from_array(parse_list::<3>("--v0", &a.v0)?),
        p0: DVec3::from_array(parse_list::<3>("--p0", &a.p0)?),
        gravity: a.gravity,
        frame,
    };
    if initial.iter().map(|x| x * x).sum::<f64>() < f64::MIN_POSITIVE {
        bail!(
            "--initial {}: has zero norm and names no rotation",
            a.initial
        );
    }
    if !(a.gravity.is_finite()) {
        bail!("--gravity {}: not a finite number", a.gravity);
    }
    check_lengths(&inputs)?;
    let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
    let p = ctx.precision(&sources)?;
    let mut names = vec!["t".to_string()];
    names.extend(ctx.quat_header());
    names.extend(["ax", "ay", "az", "vx", "vy", "vz", "px", "py", "pz"].map(String::from));
    if layout.mag.is_some() {
        names.extend(["mx", "my", "mz"].map(String::from));
    }
    let width = names.len();
    let mut sink = Sink::create(&a.out, &names, &[width], dtype(p))?;
    let total: u64 = inputs.iter().map(|i| i.source.len()).sum();
    let progress = Progress::new(ctx, total);
    let fields: Vec<&str> = inputs.iter().map(|i| i.field).collect();
    let mut bufs = vec![Vec::new(); inputs.len()];
    let mut carry: Option<ImuCarry> = None;
    let mut cpu_track = quatflux::imu::ImuTrack::default();
    let filter_kind = match a.orientation {
        OrientationArg::Madgwick => Some(quatflux::filter::FilterKind::Madgwick { beta: a.beta }),
        OrientationArg::Mahony => Some(quatflux::filter::FilterKind::Mahony { kp: a.kp, ki: a.ki }),
        _ => None,
    };
    let mut filtering = filter_kind.map(|_| match p {
        Precision::F64 => Filtering::F64(quatflux::filter::FilterState::<DQuat, DVec3>::new(
            DQuat::from_array(initial),
        )),
        Precision::F32 => Filtering::F32(
            quatflux::filter::FilterState::<glam::Quat, glam::Vec3>::new(
                DQuat::from_array(initial).as_quat(),
            ),
        ),
    });
    let mut dt = a.dt;
    let mut last_t: Option<f64> = None;
    let mut rows = 0u64;
    let mut out = Vec::new();
    loop {
        check_interrupt()?;
        let start = inputs[0].source.rows_read();
        // At least two rows, so that the first chunk gives the time step of a `t` column.
        let n = read_lockstep(ctx.chunk.max(2), &mut inputs, &mut bufs)?;
        if n == 0 {
            break;
        }
        let widths: Vec<usize> = inputs.iter().map(|i| i.source.width()).collect();
        // The time column: the step from the first chunk, every step checked against it.
        let times: Option<Vec<f64>> = layout
            .time
            .map(|(i, c)| bufs[i].chunks_exact(widths[i]).map(|r| r[c]).collect());
        if let Some(t) = &times {
            if dt.is_none() && n >= 2 {
                dt = Some((t[n - 1] - t[0]) / (n - 1) as f64);
            }
            if a.dt.is_none()
                && let Some(step) = dt
            {
                let mut prev = last_t;
                for (k, &tk) in t.iter().enumerate() {
                    if let Some(tp) = prev {
                        let d = tk - tp;
                        if !step.is_finite() || step <= 0.0 || !(d - step).abs().le(&(0.01 * step))
                        {
                            bail!(
                                "{}: line {}: the time step {d} differs from the first steps' mean {step} by more than 1%; the pipeline needs a constant rate (give --dt to use one anyway)",
                                inputs[0].source.path().display(),
                                start + k as u64 + 2
                            );
                        }
                    }
                    prev = Some(tk);
                }
            }
            last_t = t.last().copied();
        }
        let Some(dt) = dt else {
            bail!("give --dt SECONDS (no evenly spaced t column to read it from)");
        };
        // This chunk's samples, the previous chunk's last one first.
        let skip = usize::from(carry.is_some());
        let m = n + skip;
        let pick = |idx: usize, cols: &[usize]| -> Vec<Vec<f64>> {
            let mut v = Vec::with_capacity(m);
            if let Some(c) = &carry {
                v.push(cols.iter().map(|&k| c.rows[idx][k]).collect());
            }
            v.extend(
                bufs[idx]
                    .chunks_exact(widths[idx])
                    .map(|r| cols.iter().map(|&k| r[k]).collect()),
            );
            v
        };
        let gyro = layout.gyro.map(|(i, c)| pick(i, &c));
        let accel = pick(layout.accel.0, &layout.accel.1);
        let mag = layout.mag.map(|(i, c)| pick(i, &c));
        let quats = match (filter_kind, &mut filtering) {
            (Some(kind), Some(state)) => {
                // The filtered orientation of this chunk's samples, the overlap's carried first.
                let fcfg = quatflux::filter::FilterConfig::new(kind, dt, frame);
                let rows = |layout: Option<(usize, [usize; 3])>| -> Vec<DVec3> {
                    layout.map_or_else(Vec::new, |(i, c)| {
                        bufs[i]
                            .chunks_exact(widths[i])
                            .map(|r| DVec3::new(r[c[0]], r[c[1]], r[c[2]]))
                            .collect()
                    })
                };
                let (g, acc, mg) = (
                    rows(layout.gyro),
                    rows(Some(layout.accel)),
                    rows(layout.mag),
                );
                let offsets = [0, n];
                let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
                let place_filter = |e: quatflux::Error| {
                    let e = match e {
                        quatflux::Error::InRecording { source, .. } => *source,
                        e => e,
                    };
                    place(e, &sources, &fields, start)
                };
                let filtered: Vec<[f64; 4]> = match state {
                    Filtering::F64(s) => {
                        let batch = quatflux::filter::Batch {
                            offsets: &offsets,
                            gyro: &g,
                            accel: &acc,
                            mag: layout.mag.map(|_| &mg[..]),
                        };
                        let mut out = vec![DQuat::IDENTITY; n];
                        quatflux::filter::f64::run(
                            &fcfg,
                            &batch,
                            std::slice::from_mut(s),
                            &mut out,
                        )
                        .map_err(place_filter)?;
                        out.iter().map(|q| q.to_array()).collect()
                    }
                    Filtering::F32(s) => {
                        let v32 = |v: &[DVec3]| v.iter().map(|x| x.as_vec3()).collect::<Vec<_>>();
                        let (g, acc, mg) = (v32(&g), v32(&acc), v32(&mg));
                        let batch = quatflux::filter::Batch {
                            offsets: &offsets,
                            gyro: &g,
                            accel: &acc,
                            mag: layout.mag.map(|_| &mg[..]),
                        };
                        let mut out = vec![glam::Quat::IDENTITY; n];
                        let states = std::slice::from_mut(s);
                        match ctx.engine()?.gpu() {
                            Some(gpu) => gpu.filter(&fcfg, &batch, states, &mut out),
                            None => quatflux::filter::f32::run(&fcfg, &batch, states, &mut out),
                        }
                        .map_err(place_filter)?;
                        out.iter().map(|q| q.to_array().map(|x| x as f64)).collect()
                    }
                };
                let mut q: Vec<Vec<f64>> = Vec::with_capacity(m);
                if let Some(c) = &carry {
                    q.push(c.q.to_vec());
                }
                q.extend(filtered.iter().map(|r| r.to_vec()));
                Some(q)
            }
            _ => layout.quats.map(|(i, c)| pick(i, &c)),
        };

        let mut cfg = base;
        cfg.dt = dt;
        if let Some(c) = &carry {
            cfg.initial = DQuat::from_array(c.q_before);
            cfg.v0 = DVec3::from_array(c.v);
            cfg.p0 = DVec3::from_array(c.p);
        }
        let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
        // Library rows count from the overlap; the file's from `start`.
        let origin = start - skip as u64;
        let place_imu = |e: quatflux::Error| {
            let field = match e.field() {
                Some("gyro") => layout.gyro.map(|g| g.0),
                Some("accel") => Some(layout.accel.0),
                Some("mag") => layout.mag.map(|g| g.0),
                Some("orientation") | Some("quats") => layout.quats.map(|g| g.0),
                _ => None,
            }
            .unwrap_or(0);
            match e.row() {
                Some(r) => anyhow::Error::new(sources[field].error_at(
                    origin + r as u64,
                    None,
                    format!("{} {}", e.field().unwrap_or("value"), e.detail()),
                )),
                None => place(e, &sources, &fields, origin),
            }
        };
        // Results as rows of f64: q (x, y, z, w), a, v, p, [m].
        let track: Vec<[f64; 17]> = match p {
            Precision::F64 => {
                let v3 = |v: &Vec<Vec<f64>>| {
                    v.iter()
                        .map(|r| DVec3::new(r[0], r[1], r[2]))
                        .collect::<Vec<_>>()
                };
                let q: Option<Vec<DQuat>> = quats.as_ref().map(|q| {
                    q.iter()
                        .map(|r| DQuat::from_xyzw(r[0], r[1], r[2], r[3]))
                        .collect()
                });
                let orientation = match &q {
                    Some(q) => quatflux::imu::Orientation::Given(&q[..]),
                    None => quatflux::imu::Orientation::Gyro,
                };
                let g = if quats.is_some() {
                    Vec::new()
                } else {
                    gyro.as_ref().map(v3).unwrap_or_default()
                };
                let mg = mag.as_ref().map(v3);
                let t =
                    quatflux::imu::process_f64(orientation, &g, &v3(&accel), mg.as_deref(), &cfg)
                        .map_err(place_imu)?;
                track_rows(&t, |q: DQuat| q.to_array(), |v: DVec3| v.to_array())
            }
            Precision::F32 => {
                let v3 = |v: &Vec<Vec<f64>>| {
                    v.iter()
                        .map(|r| glam::Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32))
                        .collect::<Vec<_>>()
                };
                let q: Option<Vec<glam::Quat>> = quats.as_ref().map(|q| {
                    q.iter()
                        .map(|r| {
                            glam::Quat::from_xyzw(
                                r[0] as f32,
                                r[1] as f32,
                                r[2] as f32,
                                r[3] as f32,
                            )
                        })
                        .collect()
                });
                let orientation = match &q {
                    Some(q) => quatflux::imu::Orientation::Given(&q[..]),
                    None => quatflux::imu::Orientation::Gyro,
                };
                let g = if quats.is_some() {
                    Vec::new()
                } else {
                    gyro.as_ref().map(v3).unwrap_or_default()
                };
                let mg = mag.as_ref().map(v3);
                let acc = v3(&accel);
                let gpu_track;
                let t = match ctx.engine()?.gpu() {
                    Some(gpu) => {
                        gpu_track = gpu
                            .imu(orientation, &g, &acc, mg.as_deref(), &cfg)
                            .map_err(place_imu)?;
                        &gpu_track
                    }
                    None => {
                        // The CPU path reuses one track's buffers from chunk to chunk.
                        quatflux::imu::process_into(
                            orientation,
                            &g,
                            &acc,
                            mg.as_deref(),
                            &cfg,
                            &mut cpu_track,
                        )
                        .map_err(place_imu)?;
                        &cpu_track
                    }
                };
                track_rows(
                    t,
                    |q: glam::Quat| q.to_array().map(|x| x as f64),
                    |v: glam::Vec3| v.to_array().map(|x| x as f64),
                )
            }
        };
        out.clear();
        for (k, r) in track.iter().enumerate().skip(skip) {
            let row = k - skip;
            out.push(match &times {
                Some(t) => t[row],
                None => (start + row as u64) as f64 * dt,
            });
            let q: [f64; 4] = [r[0], r[1], r[2], r[3]];
            out.extend(ctx.order.from_xyzw(q));
            out.extend_from_slice(&r[4..13]);
            if layout.mag.is_some() {
                out.extend_from_slice(&r[13..16]);
            }
        }
        sink.write(&out)?;
        let last = &track[m - 1];
        let q_before = if m >= 2 {
            let b = &track[m - 2];
            [b[0], b[1], b[2], b[3]]
        } else {
            cfg.initial.to_array()
        };
        carry = Some(ImuCarry {
            rows: bufs
                .iter()
                .zip(&widths)
                .map(|(b, &w)| b[(n - 1) * w..n * w].to_vec())
                .collect(),
            q_before,
            q: [last[0], last[1], last[2], last[3]],
            v: [last[7], last[8], last[9]],
            p: [last[10], last[11], last[12]],
        });
        rows += n as u64;
        let pos: u64 = inputs.iter().map(|i| i.source.position()).sum();
        progress.update(pos, rows);
    }
    progress.finish();
    sink.finish()?;
    ctx.note(format!(
        "reprocessed {rows} samples ({frame:?} frame, dt {} s) into {}",
        dt.unwrap_or(f64::NAN),
        a.out.display()
    ));
    Ok(())
}
