//! One handler per subcommand: read the tables, run the CPU engine in the chosen precision, write.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::process::ExitCode;

use anyhow::{Context, Result, bail};

use super::table::{self, Table};
use super::{
    BackendArg, ChainArgs, Cli, Command, ComposeArgs, ConvertArgs, EarthFrameArg, FrameArg,
    ImuArgs, IntegrateArgs, OrientationArg, Precision, RotateArgs,
};
use quatflux::{AngleUnit, EulerSeq, Frame, QuatOrder};

/// Runs the body once with `$m` naming the engine of the chosen precision (`cpu::f32` or
/// `cpu::f64`), so each handler is written once for both.
/// `$m` names the module of the precision's types (and its CPU functions), `$e` the engine that
/// runs the operations: in f32 the `Engine` chosen by `--backend`, in f64 the CPU engine.
macro_rules! by_precision {
    ($ctx:expr, $m:ident, $e:ident => $body:block) => {
        match $ctx.precision {
            Precision::F32 => {
                use quatflux::cpu::f32 as $m;
                let $e = $ctx
                    .engine
                    .as_ref()
                    .expect("an f32 engine is made before any command runs");
                $body
            }
            Precision::F64 => {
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

use glam::{DMat3, DQuat, DVec3, DVec4};
cpu64! {
    fn rotate_each(quats: &[DQuat], vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_each_inverse(quats: &[DQuat], vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_all(quat: DQuat, vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn rotate_all_inverse(quat: DQuat, vectors: &[DVec3], out: &mut [DVec3]) -> ();
    fn compose_each(a: &[DQuat], b: &[DQuat], out: &mut [DQuat]) -> ();
    fn chain(quats: &[DQuat], k: usize, out: &mut [DQuat]) -> ();
    fn gyro_to_delta(omega: &[DVec3], dt: f64, out: &mut [DQuat]) -> ();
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

/// What the command needs to know besides its own options.
struct Ctx {
    order: QuatOrder,
    precision: Precision,
    quiet: bool,
    /// The f32 engine (`--backend`); `None` in f64, which runs on the CPU engine.
    engine: Option<quatflux::Engine>,
}

impl Ctx {
    fn note(&self, msg: impl std::fmt::Display) {
        if !self.quiet {
            eprintln!("quatflux: {msg}");
        }
    }

    fn quat_header(&self) -> Vec<String> {
        let names = self.order.from_xyzw(["qx", "qy", "qz", "qw"]);
        names.iter().map(|s| s.to_string()).collect()
    }
}

/// The library's error, placed in the file it is about.
fn in_file(table: &Table, e: quatflux::Error) -> anyhow::Error {
    match (e.row(), e.field()) {
        (Some(row), Some(field)) if row < table.rows() => {
            anyhow::anyhow!("{}: {field} {}", table.at(row, None), e.detail())
        }
        _ => anyhow::anyhow!("{}: {e}", table.path.display()),
    }
}

/// Every row of a 4-column table (or every 4 values of a wider one) as x, y, z, w.
fn quat_rows(ctx: &Ctx, t: &Table) -> Vec<[f64; 4]> {
    t.values
        .chunks_exact(4)
        .map(|c| ctx.order.to_xyzw([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Writes `n` quaternions (given x, y, z, w) in the order the user asked for.
fn write_quats(
    ctx: &Ctx,
    path: &std::path::Path,
    n: usize,
    quat: impl Fn(usize) -> [f64; 4],
) -> Result<()> {
    table::write(path, &ctx.quat_header(), n, |i, row| {
        row.extend(ctx.order.from_xyzw(quat(i)))
    })
}

/// The library's error, placed in the table its field names (the first table when none does).
fn in_files(e: quatflux::Error, tables: &[(&str, &Table)]) -> anyhow::Error {
    let (_, table) = tables
        .iter()
        .find(|(field, _)| Some(*field) == e.field())
        .unwrap_or(&tables[0]);
    in_file(table, e)
}

fn header(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn parse_list<const N: usize>(what: &str, text: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!("{what} needs {N} comma-separated numbers, got {text:?}");
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p
            .parse()
            .with_context(|| format!("{what}: {p:?} is not a number"))?;
    }
    Ok(out)
}

/// Parses the command line, runs it, and turns an error into a message and exit status 1.
pub fn run(cli: Cli) -> Result<ExitCode> {
    let backend = match cli.backend {
        BackendArg::Auto => quatflux::Backend::Auto,
        BackendArg::Gpu => quatflux::Backend::Gpu,
        BackendArg::Cpu => quatflux::Backend::Cpu,
    };
    let computes = !matches!(cli.command, Command::Info | Command::Bench(_));
    let engine = match cli.precision {
        Precision::F32 if computes => Some(quatflux::Engine::new(backend)?),
        Precision::F64 if computes && backend == quatflux::Backend::Gpu => {
            bail!(
                "--precision f64 runs on the CPU engine (the GPU kernels are f32): use --precision f32 with --backend gpu"
            )
        }
        _ => None,
    };
    let ctx = Ctx {
        order: if cli.scalar_first {
            QuatOrder::Wxyz
        } else {
            QuatOrder::Xyzw
        },
        precision: cli.precision,
        quiet: cli.quiet,
        engine,
    };
    if let (Some(engine), false) = (&ctx.engine, ctx.quiet) {
        eprintln!("quatflux: {}", engine.describe());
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

fn rotate(ctx: &Ctx, a: RotateArgs) -> Result<()> {
    table::check_output(&a.out, &[&a.quats, &a.vectors])?;
    let q = table::read(&a.quats, "quaternions", "4", |c| c == 4)?;
    let v = table::read(&a.vectors, "vectors", "3", |c| c == 3)?;
    let n = v.rows();
    by_precision!(ctx, m, e => {
        let quats: Vec<m::Quat> = quat_rows(ctx, &q).into_iter().map(|r| m::Quat::from_array(r.map(|x| x as m::Real))).collect();
        let vecs: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| v.row(i)[k] as m::Real))).collect();
        let mut out = vec![m::Vec3::ZERO; n];
        if quats.len() == 1 && n != 1 {
            let done = if a.inverse { e.rotate_all_inverse(quats[0], &vecs, &mut out) } else { e.rotate_all(quats[0], &vecs, &mut out) };
            done.map_err(|e| in_files(e, &[("vectors", &v), ("quat", &q)]))?;
        } else {
            if quats.len() != n {
                bail!("{} has {} quaternions but {} has {n} vectors (give N quaternions, or one for all)", q.path.display(), quats.len(), v.path.display());
            }
            let done = if a.inverse { e.rotate_each_inverse(&quats, &vecs, &mut out) } else { e.rotate_each(&quats, &vecs, &mut out) };
            done.map_err(|e| in_files(e, &[("quats", &q), ("vectors", &v)]))?;
        }
        table::write(&a.out, &header(&["x", "y", "z"]), n, |i, row| row.extend(out[i].to_array().map(|x| x as f64)))?;
    });
    ctx.note(format!("rotated {n} vectors into {}", a.out.display()));
    Ok(())
}

fn compose(ctx: &Ctx, a: ComposeArgs) -> Result<()> {
    table::check_output(&a.out, &[&a.left, &a.right])?;
    let l = table::read(&a.left, "quaternions", "4", |c| c == 4)?;
    let r = table::read(&a.right, "quaternions", "4", |c| c == 4)?;
    if l.rows() != r.rows() {
        bail!(
            "{} has {} rows but {} has {}",
            l.path.display(),
            l.rows(),
            r.path.display(),
            r.rows()
        );
    }
    let n = l.rows();
    by_precision!(ctx, m, e => {
        let read = |t: &Table| -> Vec<m::Quat> {
            quat_rows(ctx, t).into_iter().map(|r| m::Quat::from_array(r.map(|x| x as m::Real))).collect()
        };
        let (lq, rq) = (read(&l), read(&r));
        let mut out = vec![m::Quat::IDENTITY; n];
        e.compose_each(&lq, &rq, &mut out).map_err(|e| in_files(e, &[("left", &l), ("right", &r)]))?;
        write_quats(ctx, &a.out, n, |i| out[i].to_array().map(|x| x as f64))?;
    });
    ctx.note(format!("composed {n} pairs into {}", a.out.display()));
    Ok(())
}

fn chain(ctx: &Ctx, a: ChainArgs) -> Result<()> {
    table::check_output(&a.out, &[&a.quats])?;
    let t = table::read(&a.quats, "chains", "a multiple of 4", |c| c % 4 == 0)?;
    let k = t.header.len() / 4;
    let n = t.rows();
    by_precision!(ctx, m, e => {
        let quats: Vec<m::Quat> = quat_rows(ctx, &t).into_iter().map(|r| m::Quat::from_array(r.map(|x| x as m::Real))).collect();
        let mut out = vec![m::Quat::IDENTITY; n];
        e.chain(&quats, k, &mut out).map_err(|e| match e.row() {
            // The library counts quaternions; the file counts rows of k.
            Some(i) => anyhow::anyhow!("{}: quaternion {} of the row {}", t.at(i / k, None), i % k, e.detail()),
            None => in_file(&t, e),
        })?;
        write_quats(ctx, &a.out, n, |i| out[i].to_array().map(|x| x as f64))?;
    });
    ctx.note(format!("chained {n} rows of {k} into {}", a.out.display()));
    Ok(())
}

fn integrate(ctx: &Ctx, a: IntegrateArgs) -> Result<()> {
    table::check_output(&a.out, &[&a.gyro])?;
    let initial = ctx.order.to_xyzw(parse_list::<4>("--initial", &a.initial)?);
    let g = table::read(&a.gyro, "angular rates", "3", |c| c == 3)?;
    let n = g.rows();
    let frame = match a.frame {
        FrameArg::Body => Frame::Body,
        FrameArg::World => Frame::World,
    };
    by_precision!(ctx, m, e => {
        let rates: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| g.row(i)[k] as m::Real))).collect();
        let mut dq = vec![m::Quat::IDENTITY; n];
        e.gyro_to_delta(&rates, a.dt as m::Real, &mut dq).map_err(|e| in_file(&g, e))?;
        let q0 = m::Quat::from_array(initial.map(|x| x as m::Real));
        let mut out = vec![m::Quat::IDENTITY; n];
        m::prefix_product(&dq, q0, frame, &mut out).map_err(|e| match e.field() {
            Some("initial") => anyhow::anyhow!("--initial {}: {}", a.initial, e.detail()),
            _ => in_file(&g, e),
        })?;
        write_quats(ctx, &a.out, n, |i| out[i].to_array().map(|x| x as f64))?;
    });
    ctx.note(format!("integrated {n} samples into {}", a.out.display()));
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

    fn columns(self) -> usize {
        match self {
            Form::Quat | Form::AxisAngle => 4,
            Form::Matrix => 9,
            Form::Rotvec | Form::Euler(_) => 3,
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
    table::check_output(&a.out, &[&a.input])?;
    let (from, to) = (Form::parse(&a.from)?, Form::parse(&a.to)?);
    let unit = if a.degrees {
        AngleUnit::Degrees
    } else {
        AngleUnit::Radians
    };
    let t = table::read(
        &a.input,
        &format!("{} rows", a.from),
        &from.columns().to_string(),
        |c| c == from.columns(),
    )?;
    let n = t.rows();
    let err = |e| in_file(&t, e);
    by_precision!(ctx, m, e => {
        let real = |i: usize, k: usize| t.row(i)[k] as m::Real;
        let mut quats = vec![m::Quat::IDENTITY; n];
        match from {
            Form::Quat => {
                for (q, r) in quats.iter_mut().zip(quat_rows(ctx, &t)) {
                    *q = m::Quat::from_array(r.map(|x| x as m::Real));
                }
            }
            Form::Matrix => {
                let mats: Vec<m::Mat3> = (0..n).map(|i| m::Mat3::from_cols_array(&std::array::from_fn(|k| real(i, k))).transpose()).collect();
                let projected = e.matrix_to_quat(&mats, &mut quats).map_err(err)?;
                if projected > 0 {
                    ctx.note(format!("{projected} of {n} matrices were not orthogonal and were projected onto the nearest rotation"));
                }
            }
            Form::Rotvec => {
                let r: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| real(i, k)))).collect();
                e.rotvec_to_quat(&r, unit, &mut quats).map_err(err)?;
            }
            Form::AxisAngle => {
                let r: Vec<m::Vec4> = (0..n).map(|i| m::Vec4::from_array(std::array::from_fn(|k| real(i, k)))).collect();
                e.axis_angle_to_quat(&r, unit, &mut quats).map_err(err)?;
            }
            Form::Euler(seq) => {
                let r: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| real(i, k)))).collect();
                e.euler_to_quat(&r, seq, unit, &mut quats).map_err(err)?;
            }
        }
        let width = to.columns();
        let mut flat: Vec<f64> = Vec::with_capacity(n * width);
        match to {
            Form::Quat => {
                e.normalize(&quats.clone(), &mut quats).map_err(err)?;
                flat.extend(quats.iter().flat_map(|q| ctx.order.from_xyzw(q.to_array())).map(|x| x as f64));
            }
            Form::Matrix => {
                let mut mats = vec![m::Mat3::IDENTITY; n];
                e.quat_to_matrix(&quats, &mut mats).map_err(err)?;
                flat.extend(mats.iter().flat_map(|x| x.transpose().to_cols_array()).map(|x| x as f64));
            }
            Form::Rotvec => {
                let mut r = vec![m::Vec3::ZERO; n];
                e.quat_to_rotvec(&quats, unit, &mut r).map_err(err)?;
                flat.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
            }
            Form::AxisAngle => {
                let mut r = vec![m::Vec4::ZERO; n];
                e.quat_to_axis_angle(&quats, unit, &mut r).map_err(err)?;
                flat.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
            }
            Form::Euler(seq) => {
                let mut r = vec![m::Vec3::ZERO; n];
                let locked = e.quat_to_euler(&quats, seq, unit, &mut r, None).map_err(err)?;
                if locked > 0 {
                    ctx.note(format!("{locked} of {n} rows are at gimbal lock: their third angle is set to 0 and the first carries the rest"));
                }
                flat.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
            }
        }
        table::write(&a.out, &to.header(ctx), n, |i, row| row.extend_from_slice(&flat[i * width..(i + 1) * width]))?;
    });
    ctx.note(format!(
        "converted {n} rows from {} to {} into {}",
        a.from,
        a.to,
        a.out.display()
    ));
    Ok(())
}

/// The sensor columns of one IMU recording, read from a log or from separate files, in f64.
struct ImuInputs {
    /// The tables read, and which one each library field (gyro, accel, …) came from, for errors.
    tables: Vec<Table>,
    fields: Vec<(&'static str, usize)>,
    time: Option<Vec<f64>>,
    gyro: Vec<DVec3>,
    accel: Vec<DVec3>,
    mag: Option<Vec<DVec3>>,
    quats: Option<Vec<[f64; 4]>>,
}

fn imu_inputs(ctx: &Ctx, a: &ImuArgs) -> Result<ImuInputs> {
    let given = a.orientation == OrientationArg::Given;
    let vec3 = |t: &Table, cols: [usize; 3]| -> Vec<DVec3> {
        (0..t.rows())
            .map(|i| DVec3::new(t.row(i)[cols[0]], t.row(i)[cols[1]], t.row(i)[cols[2]]))
            .collect()
    };
    if let Some(path) = &a.input {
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
        let log = table::read(path, "IMU log", "at least one", |c| c > 0)?;
        let find = |name: &str| {
            let header = mapping.get(name).map(String::as_str).unwrap_or(name);
            log.header.iter().position(|h| h == header)
        };
        let need = |names: [&str; 3]| -> Result<[usize; 3]> {
            let mut cols = [0; 3];
            for (c, name) in cols.iter_mut().zip(names) {
                *c = find(name).ok_or_else(|| {
                    anyhow::anyhow!(
                        "{}: no column {name:?} (header: {}); --columns maps another name, e.g. --columns {name}=MyName",
                        log.path.display(),
                        log.header.join(",")
                    )
                })?;
            }
            Ok(cols)
        };
        let accel = vec3(&log, need(["ax", "ay", "az"])?);
        let gyro = if given {
            Vec::new()
        } else {
            vec3(&log, need(["gx", "gy", "gz"])?)
        };
        let mag_cols = ["mx", "my", "mz"].map(find);
        let mag = match mag_cols {
            [Some(x), Some(y), Some(z)] => Some(vec3(&log, [x, y, z])),
            [None, None, None] => None,
            _ => bail!(
                "{}: a magnetometer needs all of mx, my, mz",
                log.path.display()
            ),
        };
        let quats = if given {
            let names = ["qx", "qy", "qz", "qw"];
            let mut cols = [0; 4];
            for (c, name) in cols.iter_mut().zip(names) {
                *c = find(name).ok_or_else(|| {
                    anyhow::anyhow!(
                        "{}: --orientation given needs a {name} column",
                        log.path.display()
                    )
                })?;
            }
            Some(
                (0..log.rows())
                    .map(|i| cols.map(|c| log.row(i)[c]))
                    .collect(),
            )
        } else {
            None
        };
        let time = find("t").map(|c| (0..log.rows()).map(|i| log.row(i)[c]).collect());
        let fields = ["gyro", "accel", "mag", "quats", "orientation"]
            .map(|f| (f, 0))
            .to_vec();
        return Ok(ImuInputs {
            tables: vec![log],
            fields,
            time,
            gyro,
            accel,
            mag,
            quats,
        });
    }
    let Some(accel_path) = &a.accel else {
        bail!("give --input LOG.csv, or --accel (with --gyro, or --quats and --orientation given)");
    };
    let accel_t = table::read(accel_path, "accelerometer rows", "3", |c| c == 3)?;
    let accel = vec3(&accel_t, [0, 1, 2]);
    let mut tables = vec![accel_t];
    let mut fields = vec![("accel", 0)];
    let gyro = if given {
        Vec::new()
    } else {
        let Some(path) = &a.gyro else {
            bail!("--orientation gyro needs --gyro (or --input)")
        };
        let t = table::read(path, "gyroscope rows", "3", |c| c == 3)?;
        let g = vec3(&t, [0, 1, 2]);
        fields.push(("gyro", tables.len()));
        tables.push(t);
        g
    };
    let mag = match &a.mag {
        Some(path) => {
            let t = table::read(path, "magnetometer rows", "3", |c| c == 3)?;
            let m = vec3(&t, [0, 1, 2]);
            fields.push(("mag", tables.len()));
            tables.push(t);
            Some(m)
        }
        None => None,
    };
    let quats = if given {
        let Some(path) = &a.quats else {
            bail!("--orientation given needs --quats (or qx,qy,qz,qw columns in --input)")
        };
        let t = table::read(path, "quaternions", "4", |c| c == 4)?;
        let q = quat_rows(ctx, &t);
        fields.extend([("quats", tables.len()), ("orientation", tables.len())]);
        tables.push(t);
        Some(q)
    } else {
        None
    };
    Ok(ImuInputs {
        tables,
        fields,
        time: None,
        gyro,
        accel,
        mag,
        quats,
    })
}

fn imu(ctx: &Ctx, a: ImuArgs) -> Result<()> {
    let inputs: Vec<&std::path::Path> = [&a.input, &a.gyro, &a.accel, &a.mag, &a.quats]
        .into_iter()
        .flatten()
        .map(|p| p.as_path())
        .collect();
    table::check_output(&a.out, &inputs)?;
    let data = imu_inputs(ctx, &a)?;
    let n = data.accel.len();
    let dt = match (a.dt, &data.time) {
        (Some(dt), _) => dt,
        (None, Some(t)) if n >= 2 => {
            let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
            for k in 1..n {
                let step = t[k] - t[k - 1];
                if !dt.is_finite() || dt <= 0.0 || (step - dt).abs() > 0.01 * dt {
                    bail!(
                        "{}: line {}: the time step {step} differs from the mean step {dt} by more than 1%; the pipeline needs a constant rate (give --dt to use one anyway)",
                        data.tables[0].path.display(),
                        k + 2
                    );
                }
            }
            dt
        }
        _ => bail!("give --dt SECONDS (no evenly spaced t column to read it from)"),
    };
    let frame = match a.frame {
        EarthFrameArg::Enu => quatflux::imu::EarthFrame::Enu,
        EarthFrameArg::Nwu => quatflux::imu::EarthFrame::Nwu,
        EarthFrameArg::Ned => quatflux::imu::EarthFrame::Ned,
    };
    let initial = ctx.order.to_xyzw(parse_list::<4>("--initial", &a.initial)?);
    let cfg = quatflux::imu::ImuConfig {
        dt,
        initial: DQuat::from_array(initial),
        v0: DVec3::from_array(parse_list::<3>("--v0", &a.v0)?),
        p0: DVec3::from_array(parse_list::<3>("--p0", &a.p0)?),
        gravity: a.gravity,
        frame,
    };
    let tables: Vec<(&str, &Table)> = data
        .fields
        .iter()
        .map(|(f, i)| (*f, &data.tables[*i]))
        .collect();
    let place = |e: quatflux::Error| match e.field() {
        Some("initial") => anyhow::anyhow!("--initial {}: {}", a.initial, e.detail()),
        _ if tables.is_empty() => anyhow::anyhow!("{e}"),
        _ => in_files(e, &tables),
    };
    // Rows of f64: q (user order), a, v, p, [m].
    let rows: Vec<Vec<f64>> = match ctx.precision {
        Precision::F64 => {
            let q: Option<Vec<DQuat>> = data
                .quats
                .as_ref()
                .map(|q| q.iter().map(|r| DQuat::from_array(*r)).collect());
            let orientation = match &q {
                Some(q) => quatflux::imu::Orientation::Given(&q[..]),
                None => quatflux::imu::Orientation::Gyro,
            };
            let t = quatflux::imu::process_f64(
                orientation,
                &data.gyro,
                &data.accel,
                data.mag.as_deref(),
                &cfg,
            )
            .map_err(place)?;
            (0..n)
                .map(|k| {
                    let mut row = ctx.order.from_xyzw(t.orientation[k].to_array()).to_vec();
                    for v in [t.accel[k], t.velocity[k], t.position[k]] {
                        row.extend(v.to_array());
                    }
                    if let Some(m) = &t.mag {
                        row.extend(m[k].to_array());
                    }
                    row
                })
                .collect()
        }
        Precision::F32 => {
            let v32 = |v: &[DVec3]| v.iter().map(|x| x.as_vec3()).collect::<Vec<glam::Vec3>>();
            let (gyro, accel) = (v32(&data.gyro), v32(&data.accel));
            let mag = data.mag.as_deref().map(v32);
            let q: Option<Vec<glam::Quat>> = data.quats.as_ref().map(|q| {
                q.iter()
                    .map(|r| glam::Quat::from_array(r.map(|x| x as f32)))
                    .collect()
            });
            let orientation = match &q {
                Some(q) => quatflux::imu::Orientation::Given(&q[..]),
                None => quatflux::imu::Orientation::Gyro,
            };
            let engine = ctx
                .engine
                .as_ref()
                .expect("an f32 engine is made before any command runs");
            let t = match engine.gpu() {
                Some(gpu) => gpu.imu(orientation, &gyro, &accel, mag.as_deref(), &cfg),
                None => quatflux::imu::process(orientation, &gyro, &accel, mag.as_deref(), &cfg),
            }
            .map_err(place)?;
            (0..n)
                .map(|k| {
                    let mut row: Vec<f64> = ctx
                        .order
                        .from_xyzw(t.orientation[k].to_array())
                        .iter()
                        .map(|x| *x as f64)
                        .collect();
                    for v in [t.accel[k], t.velocity[k], t.position[k]] {
                        row.extend(v.to_array().map(|x| x as f64));
                    }
                    if let Some(m) = &t.mag {
                        row.extend(m[k].to_array().map(|x| x as f64));
                    }
                    row
                })
                .collect()
        }
    };
    let mut header_names = vec!["t".to_string()];
    header_names.extend(ctx.quat_header());
    header_names.extend(["ax", "ay", "az", "vx", "vy", "vz", "px", "py", "pz"].map(String::from));
    if data.mag.is_some() {
        header_names.extend(["mx", "my", "mz"].map(String::from));
    }
    table::write(&a.out, &header_names, n, |k, row| {
        row.push(data.time.as_ref().map_or(k as f64 * dt, |t| t[k]));
        row.extend_from_slice(&rows[k]);
    })?;
    ctx.note(format!(
        "reprocessed {n} samples ({:?} frame, dt {dt} s) into {}",
        frame,
        a.out.display()
    ));
    Ok(())
}
