//! `rotate_each` at N = 10,000,000 (override with QUATFLUX_BENCH_N) on the CPU, side by side:
//!
//! - `copy`: the machine's copy bandwidth, a parallel memcpy on all cores of a buffer as large as
//!   rotate_each's whole traffic; throughput counts bytes read + written.
//! - `cpu_naive`: the fair baseline a user would write, one thread, `out[i] = q[i] * v[i]` with
//!   glam over `Vec<Quat>` and `Vec<Vec3>` into a preallocated `Vec<Vec3>`.
//! - `cpu_peer`: the same glam loop on every core, `out.par_iter_mut().zip(..).for_each(..)`;
//! - `cpu`: `quatflux::cpu::f32::rotate_each` (multi-threaded, vectorized, validated);
//! - `gpu_kernel`: the rotate_each kernel alone, its data resident on the device (at most one
//!   binding of rows, the time scaled to N rows);
//! - `gpu_end_to_end`: `quatflux::gpu::Gpu::rotate_each` on the adapter `Gpu::new` chooses
//!   (`WGPU_BACKEND` / `WGPU_ADAPTER_NAME` pick another): upload, compute and readback of every
//!   chunk, into the caller's slice. Skipped, with a message, when there is no adapter.
//!
//! A second group, `rotate_each_sweep`, runs cpu_naive, cpu, gpu_kernel and gpu_end_to_end at
//! 2^10 … 2^24 rows (QUATFLUX_BENCH_SIZES overrides; 2^10 as a test), throughput in elements.
//!
//! Throughput is in bytes for all three (rotate: 16 B quaternion + 12 B vector in, 12 B out),
//! so criterion's GiB/s figures compare directly; the ratios are printed at the end.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use glam::{Quat, Vec3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;

/// 10,000,000 under `cargo bench`; 4,096 when `cargo test --all-targets` runs the bench once as a
/// test (no `--bench` argument); QUATFLUX_BENCH_N overrides both.
fn n_from_env() -> usize {
    let benchmarking = std::env::args().any(|a| a == "--bench");
    let default = if benchmarking { 10_000_000 } else { 4_096 };
    std::env::var("QUATFLUX_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn inputs(n: usize) -> (Vec<Quat>, Vec<Vec3>) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut g = || rng.sample::<f32, _>(StandardNormal);
    let q = (0..n)
        .map(|_| Quat::from_xyzw(g(), g(), g(), g()).normalize())
        .collect();
    let v = (0..n).map(|_| Vec3::new(g(), g(), g())).collect();
    (q, v)
}

fn naive(q: &[Quat], v: &[Vec3], out: &mut [Vec3]) {
    for ((q, v), o) in q.iter().zip(v).zip(out.iter_mut()) {
        *o = *q * *v;
    }
}

fn parallel_copy(src: &[u8], dst: &mut [u8]) {
    let chunk = src
        .len()
        .div_ceil(rayon::current_num_threads() * 4)
        .max(1 << 20);
    dst.par_chunks_mut(chunk)
        .zip(src.par_chunks(chunk))
        .for_each(|(d, s)| d.copy_from_slice(s));
}

/// The GPU's own ceilings and kernel-only time, measured in this run (printed by the summary).
struct GpuCeilings {
    adapter: String,
    device_copy: quatflux::gpu::Measured,
    transfer: quatflux::gpu::Measured,
    kernel: quatflux::gpu::Measured,
}

fn bench(c: &mut Criterion) -> Option<GpuCeilings> {
    let n = n_from_env();
    let (q, v) = inputs(n);
    let mut out = vec![Vec3::ZERO; n];
    let rotate_bytes = (n * (16 + 12 + 12)) as u64;

    // Every timed result is checked once: a wrong fast answer is not a result.
    quatflux::cpu::f32::rotate_each(&q, &v, &mut out).unwrap();
    let mut want = vec![Vec3::ZERO; n];
    naive(&q, &v, &mut want);
    let worst = out
        .iter()
        .zip(&want)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f32::max);
    assert!(worst < 1e-5, "rotate_each disagrees with glam by {worst}");

    let mut g = c.benchmark_group(format!("rotate_each_n{n}"));
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Bytes(rotate_bytes));
    let src = vec![0x5au8; rotate_bytes as usize / 2];
    let mut dst = vec![0u8; src.len()];
    g.bench_function("copy", |b| {
        b.iter(|| parallel_copy(black_box(&src), black_box(&mut dst)))
    });
    drop((src, dst));
    g.bench_function("cpu_naive", |b| {
        b.iter(|| naive(black_box(&q), black_box(&v), black_box(&mut out)))
    });
    g.bench_function("cpu_peer", |b| {
        b.iter(|| {
            out.par_iter_mut()
                .zip(q.par_iter().zip(&v))
                .for_each(|(o, (q, v))| *o = *q * *v);
            black_box(&out);
        })
    });
    g.bench_function("cpu", |b| {
        b.iter(|| {
            quatflux::cpu::f32::rotate_each(black_box(&q), black_box(&v), black_box(&mut out))
                .unwrap()
        })
    });
    let mut ceilings = None;
    match quatflux::gpu::Gpu::new(Default::default()) {
        Ok(gpu) => {
            let mut got = vec![Vec3::ZERO; n];
            gpu.rotate_each(&q, &v, &mut got).unwrap();
            let worst = got
                .iter()
                .zip(&want)
                .map(|(a, b)| (*a - *b).abs().max_element())
                .fold(0.0, f32::max);
            assert!(
                worst < 1e-5,
                "GPU rotate_each disagrees with glam by {worst}"
            );
            eprintln!("gpu_end_to_end adapter: {}", gpu.adapter());
            // The kernel alone, data resident: many dispatches between two synchronizations.
            g.bench_function("gpu_kernel", |b| {
                b.iter_custom(|iters| {
                    let m = gpu
                        .measure_kernel(quatflux::gpu::Kernel::RotateEach, n, 1, iters as u32)
                        .unwrap();
                    // At most one binding of rows fits: scale the time to n rows (it is linear in rows).
                    let rows = (m.bytes / 40) as f64;
                    Duration::from_secs_f64(m.seconds * iters as f64 * n as f64 / rows)
                })
            });
            g.bench_function("gpu_end_to_end", |b| {
                b.iter(|| {
                    gpu.rotate_each(black_box(&q), black_box(&v), black_box(&mut got))
                        .unwrap()
                })
            });
            ceilings = Some(GpuCeilings {
                adapter: gpu.adapter().to_string(),
                device_copy: gpu.measure_device_copy(128 << 20, 10).unwrap(),
                transfer: gpu.measure_transfer(64 << 20, 5).unwrap(),
                kernel: gpu.measure_rotate_each_resident(n, 10).unwrap(),
            });
        }
        Err(e) => eprintln!("gpu_end_to_end SKIPPED: {e}"),
    }
    g.finish();
    ceilings
}

/// Reads criterion's median estimates of this run and prints the ratios the README reports.
fn summary(ceilings: Option<GpuCeilings>) {
    let n = n_from_env();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("target/criterion/rotate_each_n{n}"));
    let median = |name: &str| -> Option<f64> {
        let text = std::fs::read_to_string(dir.join(name).join("new/estimates.json")).ok()?;
        let at = text.find("\"median\"")?;
        let rest = &text[at..];
        let p = rest.find("\"point_estimate\":")? + "\"point_estimate\":".len();
        rest[p..]
            .split([',', '}'])
            .next()?
            .trim()
            .parse::<f64>()
            .ok()
    };
    let (Some(copy), Some(naive), Some(cpu)) = (median("copy"), median("cpu_naive"), median("cpu"))
    else {
        eprintln!(
            "summary: criterion estimates not found under {}",
            dir.display()
        );
        return;
    };
    let gb = |ns: f64| (n * 40) as f64 / ns; // bytes per ns = GB/s
    println!(
        "\nrotate_each, N = {n}, {} threads (median times)",
        rayon::current_num_threads()
    );
    println!(
        "  copy       {:8.2} ms  {:6.2} GB/s (read + written)",
        copy / 1e6,
        gb(copy)
    );
    println!(
        "  cpu_naive  {:8.2} ms  {:6.2} GB/s",
        naive / 1e6,
        gb(naive)
    );
    println!("  cpu        {:8.2} ms  {:6.2} GB/s", cpu / 1e6, gb(cpu));
    if let Some(peer) = median("cpu_peer") {
        println!(
            "  cpu_peer   {:8.2} ms  {:6.2} GB/s   cpu / cpu_peer speed: {:.2}x (target >= 1.5x or 85% of copy)",
            peer / 1e6,
            gb(peer),
            peer / cpu
        );
    }
    println!(
        "  cpu / copy bandwidth: {:.0}%   (target >= 70%)",
        100.0 * copy / cpu
    );
    println!(
        "  cpu / cpu_naive speed: {:.2}x  (target >= 3x)",
        naive / cpu
    );
    if let Some(gpu) = median("gpu_end_to_end") {
        println!(
            "  gpu_end_to_end {:8.2} ms  {:6.2} GB/s",
            gpu / 1e6,
            gb(gpu)
        );
        println!("  gpu_end_to_end time / cpu time: {:.1}x", gpu / cpu);
        if let Some(c) = &ceilings {
            println!("  GPU adapter: {}", c.adapter);
            println!(
                "  device copy bandwidth:   {:7.2} GB/s (read + written)",
                c.device_copy.gb_per_s()
            );
            println!(
                "  host<->device transfer:  {:7.2} GB/s (upload + readback, bytes each way)",
                c.transfer.gb_per_s()
            );
            let rows = c.kernel.bytes / 40;
            println!(
                "  gpu_kernel (resident, {rows} rows): {:.2} ms, {:.2} GB/s = {:.0}% of device copy (target >= 70% on a real GPU)",
                c.kernel.seconds * 1e3,
                c.kernel.gb_per_s(),
                100.0 * c.kernel.gb_per_s() / c.device_copy.gb_per_s()
            );
            println!(
                "  gpu_end_to_end: {:.0}% of the host<->device transfer rate (target >= 70% on a real GPU)",
                100.0 * gb(gpu) / c.transfer.gb_per_s()
            );
        }
    }
}

/// The same series across sizes (group `rotate_each_sweep`), each result checked once.
fn sweep(c: &mut Criterion) {
    let gpu = quatflux::gpu::Gpu::new(Default::default()).ok();
    let mut g = c.benchmark_group("rotate_each_sweep");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for n in common::sizes() {
        let (q, v) = inputs(n);
        let mut out = vec![Vec3::ZERO; n];
        let mut want = vec![Vec3::ZERO; n];
        naive(&q, &v, &mut want);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("cpu_naive", n), &n, |b, _| {
            b.iter(|| naive(black_box(&q), black_box(&v), black_box(&mut out)))
        });
        g.bench_with_input(BenchmarkId::new("cpu", n), &n, |b, _| {
            b.iter(|| {
                quatflux::cpu::f32::rotate_each(black_box(&q), black_box(&v), black_box(&mut out))
                    .unwrap()
            })
        });
        let close = |got: &[Vec3]| {
            got.iter()
                .zip(&want)
                .all(|(a, b)| (*a - *b).abs().max_element() < 1e-5)
        };
        // Checked on a run of its own: a filtered-out bench leaves `out` untouched.
        quatflux::cpu::f32::rotate_each(&q, &v, &mut out).unwrap();
        assert!(close(&out), "cpu at {n}");
        if let Some(gpu) = &gpu {
            g.bench_with_input(BenchmarkId::new("gpu_kernel", n), &n, |b, _| {
                b.iter_custom(|iters| {
                    let m = gpu
                        .measure_kernel(quatflux::gpu::Kernel::RotateEach, n, 1, iters as u32)
                        .unwrap();
                    let rows = (m.bytes / 40) as f64;
                    Duration::from_secs_f64(m.seconds * iters as f64 * n as f64 / rows)
                })
            });
            g.bench_with_input(BenchmarkId::new("gpu_end_to_end", n), &n, |b, _| {
                b.iter(|| {
                    gpu.rotate_each(black_box(&q), black_box(&v), black_box(&mut out))
                        .unwrap()
                })
            });
            gpu.rotate_each(&q, &v, &mut out).unwrap();
            assert!(close(&out), "gpu at {n}");
        }
    }
    g.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    sweep(&mut c);
    let ceilings = bench(&mut c);
    c.final_summary();
    if std::env::args().any(|a| a == "--bench") {
        summary(ceilings);
    }
}
