//! `quatflux bench`: the CPU and GPU engines side by side in one process, with the ceilings they
//! are measured against (host copy bandwidth; on a GPU, device copy bandwidth and the host↔device
//! transfer rate) measured by the same run. Inputs from a fixed-seed RNG, a warm-up before
//! timing, the median of several runs, and every timed result checked against an f64 reference.

mod generated;
mod hand;
mod ops;
mod plot;
mod report;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use rayon::prelude::*;

use super::values::{InvalidValue, List};
use ops::{Op, Operation, max_diff, prepare, random_inputs};
use plot::plot;
use quatflux::gpu::Gpu;
use report::{Record, print_header, print_row, write_json};

/// The options of `quatflux bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Operations, comma-separated, or `all`.
    #[arg(long, default_value = "all", value_parser = parse_ops)]
    pub ops: List<Operation>,
    /// Backends, comma-separated: cpu, gpu (GPU rows are skipped, with a message, without an adapter).
    #[arg(long, default_value = "cpu,gpu", value_parser = parse_backends)]
    pub backends: List<BenchBackend>,
    /// Row counts, comma-separated.
    #[arg(long, default_value = "1024,65536,1048576,4194304", value_parser = parse_sizes)]
    pub sizes: List<usize>,
    /// Timed runs per measurement (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Write the records as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw throughput against size (SVG) to this file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// An engine that `quatflux bench` times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchBackend {
    Cpu,
    Gpu,
}

impl BenchBackend {
    /// Its name in `--backends`, the table and the JSON records.
    fn name(self) -> &'static str {
        match self {
            BenchBackend::Cpu => "cpu",
            BenchBackend::Gpu => "gpu",
        }
    }
}

impl std::fmt::Display for BenchBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // `pad`, so that the table's `{:<4}` aligns it.
        f.pad(self.name())
    }
}

/// Parses `--ops`: operation names, comma-separated, or `all`.
fn parse_ops(text: &str) -> Result<List<Operation>, InvalidValue> {
    if text == "all" {
        return Ok(List(Operation::all()));
    }
    let ops = text
        .split(',')
        .map(|name| Operation::from_name(name.trim()))
        .collect::<Result<_>>()?;
    Ok(List(ops))
}

/// Parses `--backends`: cpu, gpu, comma-separated.
fn parse_backends(text: &str) -> Result<List<BenchBackend>, InvalidValue> {
    let backends = text
        .split(',')
        .map(|b| match b.trim() {
            "cpu" => Ok(BenchBackend::Cpu),
            "gpu" => Ok(BenchBackend::Gpu),
            b => Err(InvalidValue(format!("--backends: {b:?} is not cpu or gpu"))),
        })
        .collect::<Result<_, _>>()?;
    Ok(List(backends))
}

/// Parses `--sizes`: row counts of at least 4, comma-separated.
fn parse_sizes(text: &str) -> Result<List<usize>, InvalidValue> {
    let sizes: Vec<usize> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<usize>()
                .with_context(|| format!("--sizes: {s:?} is not a row count"))
        })
        .collect::<Result<_>>()?;
    if sizes.iter().any(|&n| n < 4) {
        return Err(InvalidValue(
            "--sizes: every size must be at least 4".into(),
        ));
    }
    Ok(List(sizes))
}

/// The CPU's model name (from /proc/cpuinfo), else the architecture.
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

/// The median of the run times (the upper one of an even count).
fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(|a, b| a.total_cmp(b));
    xs[xs.len() / 2]
}

/// The GPU time split of an operation at `n` rows, each part measured alone in this run: the
/// upload of the inputs, the kernel with its data resident (`None` where no resident kernel
/// time is measured), the readback; in seconds. For the scan also its fraction of a device copy
/// of the same bytes (read + written), measured beside it.
fn gpu_time_split(
    g: &Gpu,
    op: &Op,
    operation: Operation,
    n: usize,
) -> Result<(f64, Option<f64>, f64, Option<f64>)> {
    // The multi-pass ones resident too (at most one chunk, scaled to n rows).
    let scaled = |m: quatflux::gpu::Measured, row_bytes: u64| {
        m.seconds * n as f64 / (m.bytes / row_bytes).max(1) as f64
    };
    let mut of_copy = None;
    let kernel = match (op.kernel, operation) {
        (Some((kernel, k)), _) => Some(g.measure_kernel(kernel, n / k, k, 10)?.seconds),
        (None, Operation::Integrate) => {
            let scan = g.measure_scan_resident(n, 10)?;
            // A copy moving the scan's bytes: half of them read, half written.
            let copy = g.measure_device_copy(scan.bytes / 2, 10)?;
            of_copy = Some(copy.seconds / scan.seconds);
            Some(scaled(scan, 40))
        }
        (None, Operation::Imu) => Some(scaled(g.measure_imu_resident(n, false, 10)?, 76)),
        // The per-group reductions: the sums kernel alone (the host's solves are not in it).
        (None, Operation::Extra(_))
            if matches!(operation.name(), "mean_groups" | "align_groups") =>
        {
            let align = operation.name() == "align_groups";
            let rows = if align { 24 } else { 16 };
            let m = g.measure_group_sums(align, n, hand::GROUP_ROWS, 10)?;
            Some(scaled(m, rows))
        }
        (None, _) => None,
    };
    let up = g.measure_upload((n * op.bytes.0) as u64, 3)?.seconds;
    let down = g.measure_readback((n * op.bytes.1) as u64, 3)?.seconds;
    Ok((up, kernel, down, of_copy))
}

/// Runs `quatflux bench`: the table on stdout, then the plot and the JSON records if asked; a
/// note on stderr unless `quiet`.
pub fn bench(args: &BenchArgs, quiet: bool) -> Result<()> {
    let cpu_name = format!("{} ({} threads)", cpu_model(), rayon::current_num_threads());
    let copy = host_copy_gb_per_s();
    println!("host: {cpu_name}; copy bandwidth {copy:.2} GB/s (read + written)");
    let gpu = if args.backends.contains(&BenchBackend::Gpu) {
        let options = quatflux::gpu::GpuOptions::default();
        match Gpu::new(options.clone()) {
            Ok(g) => Some(g),
            // Asked for a hardware GPU (QUATFLUX_REQUIRE_GPU=discrete), the bench must not
            // time the CPU through a software adapter, nor quietly leave the GPU rows out.
            Err(e) if options.refuses_software() => return Err(e.into()),
            Err(e) => {
                if !quiet {
                    eprintln!("quatflux: bench: GPU rows SKIPPED: {e}");
                }
                None
            }
        }
    } else {
        None
    };
    let mut naive_transfer = None;
    let ceilings = match &gpu {
        Some(g) => {
            let device_copy = g.measure_device_copy(128 << 20, 10)?;
            // The fair ceiling (the engine's own pipelined transfers, no kernel) is what GPU rows
            // are divided by; the single-thread one is printed beside it, as it was reported.
            let transfer = g.measure_transfer_streamed(256 << 20, 3)?;
            let naive = g.measure_transfer(64 << 20, 5)?;
            println!(
                "GPU: {}; device copy {:.2} GB/s, host<->device transfer {:.2} GB/s (the engine's \
                 streamed transfers, {} threads; one thread, fresh staging: {:.2} GB/s)",
                g.adapter(),
                device_copy.gb_per_s(),
                transfer.gb_per_s(),
                rayon::current_num_threads(),
                naive.gb_per_s()
            );
            naive_transfer = Some(naive.gb_per_s());
            Some((device_copy.gb_per_s(), transfer.gb_per_s()))
        }
        None => None,
    };
    print_header();
    let mut records = Vec::new();
    for &n in args.sizes.iter() {
        let input = random_inputs(n);
        for &operation in args.ops.iter() {
            let name = operation.name();
            let op = prepare(operation, &input)?;
            for &backend in args.backends.iter() {
                let device = match backend {
                    BenchBackend::Gpu => match &gpu {
                        Some(g) => Some(g),
                        None => continue,
                    },
                    BenchBackend::Cpu => None,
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
                    (BenchBackend::Gpu, Some((_, transfer))) => {
                        ("host<->device transfer", transfer)
                    }
                    _ => ("host copy", copy),
                };
                let (upload_s, kernel_s, readback_s, kernel_of_device_copy) = match device {
                    Some(g) => {
                        let (up, kernel, down, of_copy) = gpu_time_split(g, &op, operation, n)?;
                        (Some(up), kernel, Some(down), of_copy)
                    }
                    None => (None, None, None, None),
                };
                let record = Record {
                    op: name.to_string(),
                    backend: backend.name().to_string(),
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
                    kernel_of_device_copy,
                    device_copy_gb_per_s: device.and(ceilings.map(|c| c.0)),
                    transfer_gb_per_s: device.and(ceilings.map(|c| c.1)),
                    single_thread_transfer_gb_per_s: device.and(naive_transfer),
                };
                print_row(&record, worst);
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
        write_json(path, &records)?;
    }
    Ok(())
}
