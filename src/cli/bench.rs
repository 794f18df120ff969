//! `quatflux bench`: the CPU and GPU engines side by side in one process, with the ceilings they
//! are measured against (host copy bandwidth; on a GPU, device copy bandwidth and the host↔device
//! transfer rate) measured by the same run. Inputs from a fixed-seed RNG, a warm-up before
//! timing, the median of several runs, and every timed result checked against an f64 reference.

use std::time::Instant;

use anyhow::{Context, Result, bail};
use glam::{DMat3, DQuat, DVec3, Mat3, Quat, Vec3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::Serialize;

use super::BenchArgs;
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::gpu::{Gpu, Kernel};
use quatflux::imu::{ImuConfig, Orientation};
use quatflux::{AngleUnit, EulerSeq, Frame};

/// One operation × backend × size.
#[derive(Serialize, Debug)]
struct Record {
    op: String,
    backend: String,
    adapter: String,
    n: usize,
    median_s: f64,
    elements_per_s: f64,
    bytes_per_element: usize,
    gb_per_s: f64,
    copy_gb_per_s: f64,
    /// What `fraction_of_ceiling` divides by: host copy bandwidth (CPU rows) or the host↔device
    /// transfer rate (GPU rows, which move every byte across).
    ceiling: &'static str,
    fraction_of_ceiling: f64,
    upload_s: Option<f64>,
    kernel_s: Option<f64>,
    readback_s: Option<f64>,
    device_copy_gb_per_s: Option<f64>,
    transfer_gb_per_s: Option<f64>,
}

const OPS: &[&str] = &[
    "rotate_each",
    "rotate_all",
    "compose_each",
    "chain",
    "euler_to_quat",
    "quat_to_matrix",
    "integrate",
    "imu",
];

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// Host copy bandwidth: a parallel memcpy of 256 MiB on all cores, bytes read + written.
fn host_copy_gb_per_s() -> f64 {
    let bytes = 256 << 20;
    let src = vec![0x5au8; bytes];
    let mut dst = vec![0u8; bytes];
    let chunk = bytes.div_ceil(rayon::current_num_threads() * 4);
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        dst.par_chunks_mut(chunk)
            .zip(src.par_chunks(chunk))
            .for_each(|(d, s)| d.copy_from_slice(s));
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&dst);
    2.0 * bytes as f64 / best / 1e9
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(|a, b| a.total_cmp(b));
    xs[xs.len() / 2]
}

/// The inputs of every operation at one size, drawn once from a fixed seed.
struct Inputs {
    q: Vec<Quat>,
    q64: Vec<DQuat>,
    b: Vec<Quat>,
    b64: Vec<DQuat>,
    v: Vec<Vec3>,
    v64: Vec<DVec3>,
    /// Small rates for integration (rad/s).
    w: Vec<Vec3>,
    w64: Vec<DVec3>,
}

fn inputs(n: usize) -> Inputs {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(n as u64 ^ 0x9e37_79b9);
    let mut g = || rng.sample::<f64, _>(StandardNormal);
    let q64: Vec<DQuat> = (0..n)
        .map(|_| DQuat::from_xyzw(g(), g(), g(), g()).normalize())
        .collect();
    let b64: Vec<DQuat> = (0..n)
        .map(|_| DQuat::from_xyzw(g(), g(), g(), g()).normalize())
        .collect();
    let v64: Vec<DVec3> = (0..n).map(|_| DVec3::new(g(), g(), g())).collect();
    let w64: Vec<DVec3> = (0..n).map(|_| DVec3::new(g(), g(), g()) * 0.5).collect();
    Inputs {
        q: q64.iter().map(|x| x.as_quat()).collect(),
        b: b64.iter().map(|x| x.as_quat()).collect(),
        v: v64.iter().map(|x| x.as_vec3()).collect(),
        w: w64.iter().map(|x| x.as_vec3()).collect(),
        q64,
        b64,
        v64,
        w64,
    }
}

/// Largest difference between two flat outputs (quaternions compared up to sign).
fn max_diff(got: &[f32], want: &[f64], quats: bool) -> f64 {
    if quats {
        got.chunks(4)
            .zip(want.chunks(4))
            .map(|(g, w)| {
                let plus = g
                    .iter()
                    .zip(w)
                    .map(|(a, b)| (*a as f64 - b).abs())
                    .fold(0.0, f64::max);
                let minus = g
                    .iter()
                    .zip(w)
                    .map(|(a, b)| (*a as f64 + b).abs())
                    .fold(0.0, f64::max);
                plus.min(minus)
            })
            .fold(0.0, f64::max)
    } else {
        got.iter()
            .zip(want)
            .map(|(a, b)| (*a as f64 - b).abs())
            .fold(0.0, f64::max)
    }
}

/// One operation: its bytes per element, the f64 reference (flat), a run on a backend into an
/// output allocated once (so the timing holds no allocation or first-touch page faults), and the
/// last output, flat, for the check (outside the timing).
struct Op<'a> {
    /// Bytes read and written per element.
    bytes: (usize, usize),
    /// The GPU kernel that does the work, for the kernel-only time (elementwise ones).
    kernel: Option<(quatflux::gpu::Kernel, usize)>,
    quats: bool,
    tolerance: f64,
    reference: Vec<f64>,
    run: Run<'a>,
    output: Box<dyn Fn() -> Vec<f32> + 'a>,
}

/// One timed call of an operation on a backend (`None`: the CPU engine).
type Run<'a> = Box<dyn Fn(Option<&Gpu>) -> quatflux::Result<()> + 'a>;

/// An output buffer shared by an operation's `run` and `output`.
type Out<T> = std::rc::Rc<std::cell::RefCell<Vec<T>>>;

fn out<T: Clone>(n: usize, fill: T) -> Out<T> {
    std::rc::Rc::new(std::cell::RefCell::new(vec![fill; n]))
}

fn output_of<'a, T: bytemuck::Pod + 'a>(o: &Out<T>) -> Box<dyn Fn() -> Vec<f32> + 'a> {
    let o = o.clone();
    Box::new(move || flat(&o.borrow()))
}

fn flat<T: bytemuck::Pod>(x: &[T]) -> Vec<f32> {
    bytemuck::cast_slice(x).to_vec()
}

fn flat64<T: bytemuck::Pod>(x: &[T]) -> Vec<f64> {
    bytemuck::cast_slice(x).to_vec()
}

fn op<'a>(name: &str, x: &'a Inputs) -> Result<Op<'a>> {
    let n = x.q.len();
    let imu_cfg = ImuConfig {
        dt: 0.005,
        ..Default::default()
    };
    Ok(match name {
        "rotate_each" => {
            let mut r = vec![DVec3::ZERO; n];
            c64::rotate_each(&x.q64, &x.v64, &mut r)?;
            let o_run = out(n, Vec3::ZERO);
            let output = output_of(&o_run);
            Op {
                bytes: (28, 12),
                kernel: Some((Kernel::RotateEach, 1)),
                quats: false,
                tolerance: 1e-5,
                reference: flat64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = o_run.borrow_mut();
                    match gpu {
                        Some(g) => g.rotate_each(&x.q, &x.v, &mut o[..])?,
                        None => c32::rotate_each(&x.q, &x.v, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        "rotate_all" => {
            let mut r = vec![DVec3::ZERO; n];
            c64::rotate_all(DQuat::from_rotation_y(0.7), &x.v64, &mut r)?;
            let o_run = out(n, Vec3::ZERO);
            let output = output_of(&o_run);
            Op {
                bytes: (12, 12),
                kernel: Some((Kernel::RotateAll, 1)),
                quats: false,
                tolerance: 1e-5,
                reference: flat64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = o_run.borrow_mut();
                    let q = Quat::from_rotation_y(0.7);
                    match gpu {
                        Some(g) => g.rotate_all(q, &x.v, &mut o[..])?,
                        None => c32::rotate_all(q, &x.v, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        "compose_each" => {
            let mut r = vec![DQuat::IDENTITY; n];
            c64::compose_each(&x.q64, &x.b64, &mut r)?;
            let o_run = out(n, Quat::IDENTITY);
            let output = output_of(&o_run);
            Op {
                bytes: (32, 16),
                kernel: Some((Kernel::ComposeEach, 1)),
                quats: true,
                tolerance: 1e-5,
                reference: flat64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = o_run.borrow_mut();
                    match gpu {
                        Some(g) => g.compose_each(&x.q, &x.b, &mut o[..])?,
                        None => c32::compose_each(&x.q, &x.b, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        "chain" => {
            // Rows of 4: n/4 chains of the first n quaternions.
            let rows = n / 4;
            let mut r = vec![DQuat::IDENTITY; rows];
            c64::chain(&x.q64[..rows * 4], 4, &mut r)?;
            let o_run = out(rows, Quat::IDENTITY);
            let output = output_of(&o_run);
            Op {
                bytes: (16, 4),
                kernel: Some((Kernel::Chain, 4)),
                quats: true,
                tolerance: 1e-5,
                reference: flat64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = o_run.borrow_mut();
                    match gpu {
                        Some(g) => g.chain(&x.q[..rows * 4], 4, &mut o[..])?,
                        None => c32::chain(&x.q[..rows * 4], 4, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        "euler_to_quat" => {
            let seq: EulerSeq = "ZYX".parse()?;
            let mut r = vec![DQuat::IDENTITY; n];
            c64::euler_to_quat(&x.v64, seq, AngleUnit::Radians, &mut r)?;
            let o_run = out(n, Quat::IDENTITY);
            let output = output_of(&o_run);
            Op {
                bytes: (12, 16),
                kernel: Some((Kernel::EulerToQuat, 1)),
                quats: true,
                tolerance: 2e-5,
                reference: flat64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = o_run.borrow_mut();
                    match gpu {
                        Some(g) => g.euler_to_quat(&x.v, seq, AngleUnit::Radians, &mut o[..])?,
                        None => c32::euler_to_quat(&x.v, seq, AngleUnit::Radians, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        "quat_to_matrix" => {
            let mut r = vec![DMat3::IDENTITY; n];
            c64::quat_to_matrix(&x.q64, &mut r)?;
            let o_run = out(n, Mat3::IDENTITY);
            let output = output_of(&o_run);
            Op {
                bytes: (16, 36),
                kernel: Some((Kernel::QuatToMatrix, 1)),
                quats: false,
                tolerance: 1e-5,
                reference: flat64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = o_run.borrow_mut();
                    match gpu {
                        Some(g) => g.quat_to_matrix(&x.q, &mut o[..])?,
                        None => c32::quat_to_matrix(&x.q, &mut o[..])?,
                    }
                    Ok(())
                }),
            }
        }
        "integrate" => {
            let mut dq = vec![DQuat::IDENTITY; n];
            c64::gyro_to_delta(&x.w64, 0.005, &mut dq)?;
            let mut r = vec![DQuat::IDENTITY; n];
            c64::prefix_product_sequential(&dq, DQuat::IDENTITY, Frame::Body, &mut r)?;
            let o_run = out(n, Quat::IDENTITY);
            let output = output_of(&o_run);
            Op {
                bytes: (12, 16),
                kernel: None,
                quats: true,
                tolerance: 2e-2, // f32 drift over up to millions of steps of random rates
                reference: flat64(&r),
                output,
                run: Box::new(move |gpu| {
                    let mut o = o_run.borrow_mut();
                    match gpu {
                        Some(g) => {
                            g.integrate_gyro(&x.w, 0.005, Quat::IDENTITY, Frame::Body, &mut o[..])?
                        }
                        None => {
                            // Increments into the output, then the scan in place.
                            c32::gyro_to_delta(&x.w, 0.005, &mut o[..])?;
                            c32::prefix_product_in_place(&mut o[..], Quat::IDENTITY, Frame::Body)?;
                        }
                    }
                    Ok(())
                }),
            }
        }
        "imu" => {
            // Orientation from the gyro, accelerometer = the vectors (m/s²); checked on the
            // orientation column (the double integral of random input is not a useful check).
            let r = quatflux::imu::process_f64(Orientation::Gyro, &x.w64, &x.v64, None, &imu_cfg)?;
            // The CPU path writes into a track allocated outside the timing (`process_into`), as
            // every other op writes into its preallocated output; the GPU path returns its track.
            let last = out(0, Quat::IDENTITY);
            let track =
                std::rc::Rc::new(std::cell::RefCell::new(quatflux::imu::ImuTrack::default()));
            // The latest run's orientations: the GPU's copied into `last`, the CPU's read in place.
            let output: Box<dyn Fn() -> Vec<f32>> = {
                let (last, track) = (last.clone(), track.clone());
                Box::new(move || {
                    let l = last.borrow();
                    if l.is_empty() {
                        flat(&track.borrow().orientation)
                    } else {
                        flat(&l)
                    }
                })
            };
            Op {
                bytes: (24, 40),
                kernel: None,
                quats: true,
                tolerance: 2e-2,
                reference: flat64(&r.orientation),
                output,
                run: Box::new(move |gpu| {
                    match gpu {
                        Some(g) => {
                            let t = g.imu(Orientation::Gyro, &x.w, &x.v, None, &imu_cfg)?;
                            *last.borrow_mut() = t.orientation;
                        }
                        None => {
                            let mut t = track.borrow_mut();
                            quatflux::imu::process_into(
                                Orientation::Gyro,
                                &x.w,
                                &x.v,
                                None,
                                &imu_cfg,
                                &mut t,
                            )?;
                            last.borrow_mut().clear();
                        }
                    }
                    Ok(())
                }),
            }
        }
        other => bail!(
            "unknown operation {other:?}: expected some of {}",
            OPS.join(",")
        ),
    })
}

/// Throughput against size, one panel per operation, one line per backend, the ceilings as
/// horizontal lines, the hardware in the title (SVG).
fn plot(
    path: &std::path::Path,
    records: &[Record],
    title: &str,
    copy: f64,
    ceilings: Option<(f64, f64)>,
) -> Result<()> {
    use plotters::prelude::*;
    let e = |err: &dyn std::fmt::Display| anyhow::anyhow!("plotting {}: {err}", path.display());
    let mut ops: Vec<&str> = Vec::new();
    for r in records {
        if !ops.contains(&r.op.as_str()) {
            ops.push(&r.op);
        }
    }
    if ops.is_empty() {
        bail!("--plot: no records to plot");
    }
    let rows = ops.len().div_ceil(2);
    let root = SVGBackend::new(path, (1100, 80 + 280 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(|x| e(&x))?;
    let panels = root.split_evenly((rows, 2));
    let (nmin, nmax) = records.iter().fold((f64::MAX, 0.0f64), |(a, b), r| {
        (a.min(r.n as f64), b.max(r.n as f64))
    });
    let (nmin, nmax) = if nmin >= nmax {
        (nmin / 2.0, nmax * 2.0)
    } else {
        (nmin, nmax)
    };
    let mut lines = vec![("host copy", copy, BLUE.mix(0.5))];
    if let Some((device_copy, transfer)) = ceilings {
        lines.push(("device copy", device_copy, MAGENTA.mix(0.5)));
        lines.push(("host<->device", transfer, RED.mix(0.5)));
    }
    for (i, (panel, op)) in panels.iter().zip(&ops).enumerate() {
        let mine: Vec<&Record> = records.iter().filter(|r| r.op == *op).collect();
        let top = mine
            .iter()
            .map(|r| r.gb_per_s)
            .chain(lines.iter().map(|l| l.1))
            .fold(0.0f64, f64::max)
            * 2.0;
        let bottom = mine
            .iter()
            .map(|r| r.gb_per_s)
            .fold(f64::MAX, f64::min)
            .min(top / 100.0)
            / 2.0;
        let mut chart = ChartBuilder::on(panel)
            .caption(*op, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(
                (nmin..nmax).log_scale(),
                (bottom.max(1e-6)..top).log_scale(),
            )
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("rows")
            .y_desc("GB/s")
            .x_label_formatter(&|x| format!("{}", *x as u64))
            .y_label_formatter(&|y| format!("{y}"))
            .draw()
            .map_err(|x| e(&x))?;
        for (name, value, style) in &lines {
            chart
                .draw_series(LineSeries::new(
                    [(nmin, *value), (nmax, *value)],
                    style.stroke_width(1),
                ))
                .map_err(|x| e(&x))?
                .label(format!("{name} {value:.1} GB/s"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], *style));
        }
        for (backend, color) in [("cpu", BLUE), ("gpu", RED)] {
            let points: Vec<(f64, f64)> = mine
                .iter()
                .filter(|r| r.backend == backend)
                .map(|r| (r.n as f64, r.gb_per_s))
                .collect();
            if points.is_empty() {
                continue;
            }
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(backend)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                });
            chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 3, color.filled())))
                .map_err(|x| e(&x))?;
        }
        // One legend, in the first panel: the lines and colours are the same in every panel.
        if i > 0 {
            continue;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

pub fn bench(args: &BenchArgs) -> Result<()> {
    let ops: Vec<&str> = if args.ops == "all" {
        OPS.to_vec()
    } else {
        args.ops.split(',').map(str::trim).collect()
    };
    let sizes: Vec<usize> = args
        .sizes
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<usize>()
                .with_context(|| format!("--sizes: {s:?} is not a row count"))
        })
        .collect::<Result<_>>()?;
    if sizes.iter().any(|&n| n < 4) {
        bail!("--sizes: every size must be at least 4");
    }
    let backends: Vec<&str> = args.backends.split(',').map(str::trim).collect();
    if let Some(b) = backends.iter().find(|b| !matches!(**b, "cpu" | "gpu")) {
        bail!("--backends: {b:?} is not cpu or gpu");
    }
    let cpu_name = format!("{} ({} threads)", cpu_model(), rayon::current_num_threads());
    let copy = host_copy_gb_per_s();
    println!("host: {cpu_name}; copy bandwidth {copy:.2} GB/s (read + written)");
    let gpu = if backends.contains(&"gpu") {
        match Gpu::new(Default::default()) {
            Ok(g) => Some(g),
            Err(e) => {
                eprintln!("quatflux: bench: GPU rows SKIPPED: {e}");
                None
            }
        }
    } else {
        None
    };
    let ceilings = match &gpu {
        Some(g) => {
            let device_copy = g.measure_device_copy(128 << 20, 10)?;
            let transfer = g.measure_transfer(64 << 20, 5)?;
            println!(
                "GPU: {}; device copy {:.2} GB/s, host<->device transfer {:.2} GB/s",
                g.adapter(),
                device_copy.gb_per_s(),
                transfer.gb_per_s()
            );
            Some((device_copy.gb_per_s(), transfer.gb_per_s()))
        }
        None => None,
    };
    println!(
        "\n{:<15} {:>9} {:<4} {:>11} {:>12} {:>9} {:>9}  check",
        "op", "n", "on", "median", "elements/s", "GB/s", "ceiling"
    );
    let mut records = Vec::new();
    for &n in &sizes {
        let x = inputs(n);
        for &name in &ops {
            let op = op(name, &x)?;
            for &backend in &backends {
                let device = match backend {
                    "gpu" => match &gpu {
                        Some(g) => Some(g),
                        None => continue,
                    },
                    _ => None,
                };
                let check = |out: &[f32]| -> Result<f64> {
                    let err = max_diff(out, &op.reference, op.quats);
                    if err.is_nan() || err > op.tolerance {
                        bail!(
                            "{name} on {backend} at n = {n}: the result is off by {err:e} (bound {:e}): a wrong fast answer is not a result",
                            op.tolerance
                        );
                    }
                    Ok(err)
                };
                (op.run)(device)?; // warm-up, checked too
                check(&(op.output)())?;
                let mut times = Vec::with_capacity(args.reps);
                let mut worst = 0.0f64;
                for _ in 0..args.reps.max(1) {
                    let t = Instant::now();
                    (op.run)(device)?;
                    times.push(t.elapsed().as_secs_f64());
                    worst = worst.max(check(&(op.output)())?);
                }
                let median_s = median(times);
                let bytes = op.bytes.0 + op.bytes.1;
                let gb = (n * bytes) as f64 / median_s / 1e9;
                let (ceiling, ceiling_gb) = match (backend, ceilings) {
                    ("gpu", Some((_, transfer))) => ("host<->device transfer", transfer),
                    _ => ("host copy", copy),
                };
                // The GPU time split, each part measured alone in this run: the upload of the
                // inputs, the kernel with its data resident (elementwise kernels), the readback.
                let (upload_s, kernel_s, readback_s) = match device {
                    Some(g) => {
                        // The multi-pass ones resident too (at most one chunk, scaled to n rows).
                        let scaled = |m: quatflux::gpu::Measured, row_bytes: u64| {
                            m.seconds * n as f64 / (m.bytes / row_bytes).max(1) as f64
                        };
                        let kernel = match (op.kernel, name) {
                            (Some((kernel, k)), _) => {
                                Some(g.measure_kernel(kernel, n / k, k, 10)?.seconds)
                            }
                            (None, "integrate") => {
                                Some(scaled(g.measure_scan_resident(n, 10)?, 40))
                            }
                            (None, "imu") => {
                                Some(scaled(g.measure_imu_resident(n, false, 10)?, 76))
                            }
                            (None, _) => None,
                        };
                        let up = g.measure_upload((n * op.bytes.0) as u64, 3)?.seconds;
                        let down = g.measure_readback((n * op.bytes.1) as u64, 3)?.seconds;
                        (Some(up), kernel, Some(down))
                    }
                    None => (None, None, None),
                };
                let record = Record {
                    op: name.to_string(),
                    backend: backend.to_string(),
                    adapter: device.map_or(cpu_name.clone(), |g| g.adapter().to_string()),
                    n,
                    median_s,
                    elements_per_s: n as f64 / median_s,
                    bytes_per_element: bytes,
                    gb_per_s: gb,
                    copy_gb_per_s: copy,
                    ceiling,
                    fraction_of_ceiling: gb / ceiling_gb,
                    upload_s,
                    kernel_s,
                    readback_s,
                    device_copy_gb_per_s: device.and(ceilings.map(|c| c.0)),
                    transfer_gb_per_s: device.and(ceilings.map(|c| c.1)),
                };
                println!(
                    "{:<15} {:>9} {:<4} {:>9.3}ms {:>12.3e} {:>9.2} {:>8.0}%  max err {worst:.1e}{}",
                    name,
                    n,
                    backend,
                    median_s * 1e3,
                    record.elements_per_s,
                    gb,
                    100.0 * record.fraction_of_ceiling,
                    match (upload_s, readback_s) {
                        (Some(u), Some(r)) => format!(
                            "; upload {:.3} ms, kernel {}, readback {:.3} ms",
                            u * 1e3,
                            kernel_s.map_or("n/a".to_string(), |k| format!("{:.3} ms", k * 1e3)),
                            r * 1e3
                        ),
                        _ => String::new(),
                    }
                );
                records.push(record);
            }
        }
    }
    if let Some(path) = &args.plot {
        let hardware = match &gpu {
            Some(g) => format!(
                "{cpu_name}; {} ({:?})",
                g.adapter().name,
                g.adapter().backend
            ),
            None => cpu_name.clone(),
        };
        plot(
            path,
            &records,
            &format!("quatflux bench — {hardware}"),
            copy,
            ceilings,
        )?;
        println!("plotted to {}", path.display());
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&records)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("\nwrote {} records to {}", records.len(), path.display());
    }
    Ok(())
}
