//! Orientation integration (`prefix_product`, body frame) at N = 10,000,000 (QUATFLUX_BENCH_N
//! overrides; 4,096 when run as a test), f32, side by side:
//!
//! - `cpu_chain_raw`: the bare sequential glam chain `q = q * dq` (no renormalization: it drifts),
//!   the latency-bound baseline a scan has to beat;
//! - `cpu_naive`: a sequential glam chain a user would write, `q = (q * dq).normalize()`, one thread;
//! - `cpu_sequential`: `prefix_product_sequential` (the reference loop, validated);
//! - `cpu`: `prefix_product` (blocks of independent lanes on every core, then the carries);
//! - `gpu_kernel`: the three scan passes alone, rates resident on the device (at most one chunk,
//!   the time scaled to N rows), many runs between two synchronizations, the first checked;
//! - `gpu_end_to_end`: `Gpu::prefix_product` (upload, the three scan passes, readback), skipped
//!   with a message when there is no adapter.
//!
//! A second group, `integrate_sweep`, runs cpu_naive, cpu, gpu_kernel and gpu_end_to_end at
//! 2^10 … 2^24 (QUATFLUX_BENCH_SIZES overrides; 2^10 as a test).
//!
//! Throughput is in elements (increments integrated per second).

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use glam::Quat;
use quatflux::Frame;
use quatflux::cpu::f32 as c32;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

fn n() -> usize {
    let benchmarking = std::env::args().any(|a| a == "--bench");
    let default = if benchmarking { 10_000_000 } else { 4_096 };
    std::env::var("QUATFLUX_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn naive(dq: &[Quat], out: &mut [Quat]) {
    let mut q = Quat::IDENTITY;
    for (d, o) in dq.iter().zip(out.iter_mut()) {
        q = (q * *d).normalize();
        *o = q;
    }
}

fn chain_raw(dq: &[Quat], out: &mut [Quat]) {
    let mut q = Quat::IDENTITY;
    for (d, o) in dq.iter().zip(out.iter_mut()) {
        q *= *d;
        *o = q;
    }
}

fn bench(c: &mut Criterion) {
    let n = n();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    // Small increments, as from a gyroscope at 200 Hz.
    let dq: Vec<Quat> = (0..n)
        .map(|_| {
            let v = glam::Vec3::new(
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
            );
            Quat::from_scaled_axis(v * 0.01)
        })
        .collect();
    let mut out = vec![Quat::IDENTITY; n];
    let mut want = vec![Quat::IDENTITY; n];
    // Check the timed results: the parallel scan agrees with the naive chain.
    naive(&dq, &mut want);
    c32::prefix_product(&dq, Quat::IDENTITY, Frame::Body, &mut out).unwrap();
    let worst = out
        .iter()
        .zip(&want)
        .map(|(a, b)| a.angle_between(*b))
        .fold(0.0, f32::max);
    assert!(
        worst < 1e-2,
        "prefix_product drifted {worst} rad from the naive chain"
    );

    let mut g = c.benchmark_group(format!("integrate_n{n}"));
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("cpu_chain_raw", |b| {
        b.iter(|| chain_raw(black_box(&dq), black_box(&mut out)))
    });
    g.bench_function("cpu_naive", |b| {
        b.iter(|| naive(black_box(&dq), black_box(&mut out)))
    });
    g.bench_function("cpu_sequential", |b| {
        b.iter(|| {
            c32::prefix_product_sequential(
                black_box(&dq),
                Quat::IDENTITY,
                Frame::Body,
                black_box(&mut out),
            )
            .unwrap()
        })
    });
    g.bench_function("cpu", |b| {
        b.iter(|| {
            c32::prefix_product(
                black_box(&dq),
                Quat::IDENTITY,
                Frame::Body,
                black_box(&mut out),
            )
            .unwrap()
        })
    });
    match quatflux::gpu::Gpu::new(Default::default()) {
        Ok(gpu) => {
            eprintln!("gpu_end_to_end on: {}", gpu.adapter());
            let mut got = vec![Quat::IDENTITY; n];
            gpu.prefix_product(&dq, Quat::IDENTITY, Frame::Body, &mut got)
                .unwrap();
            let worst = got
                .iter()
                .zip(&want)
                .map(|(a, b)| a.angle_between(*b))
                .fold(0.0, f32::max);
            assert!(
                worst < 1e-2,
                "the GPU scan drifted {worst} rad from the naive chain"
            );
            g.bench_function("gpu_kernel", |b| {
                b.iter_custom(|iters| {
                    let m = gpu.measure_scan_resident(n, iters as u32).unwrap();
                    // At most one chunk fits: scale the time to n rows (linear in rows).
                    let rows = (m.bytes / 40) as f64;
                    Duration::from_secs_f64(m.seconds * iters as f64 * n as f64 / rows)
                })
            });
            g.bench_function("gpu_end_to_end", |b| {
                b.iter(|| {
                    gpu.prefix_product(
                        black_box(&dq),
                        Quat::IDENTITY,
                        Frame::Body,
                        black_box(&mut got),
                    )
                    .unwrap()
                })
            });
        }
        Err(e) => eprintln!("gpu_end_to_end SKIPPED: {e}"),
    }
    g.finish();
}

/// cpu_naive, cpu, gpu_kernel and gpu_end_to_end across sizes (group `integrate_sweep`), the
/// results checked once per size.
fn sweep(c: &mut Criterion) {
    let gpu = quatflux::gpu::Gpu::new(Default::default()).ok();
    let mut g = c.benchmark_group("integrate_sweep");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for n in common::sizes() {
        let dq: Vec<Quat> = (0..n)
            .map(|i| {
                Quat::from_scaled_axis(glam::Vec3::new(
                    0.01,
                    -0.004,
                    0.007 * ((i % 17) as f32 - 8.0) / 8.0,
                ))
            })
            .collect();
        let mut out = vec![Quat::IDENTITY; n];
        // The f64 sequential chain checks every path; over 2^24 f32 steps of 0.01 rad the naive
        // chain itself drifts 1.6e-2 rad from it, so the bound is 5e-2 (a wrong answer is O(1)).
        let wide: Vec<glam::DQuat> = dq.iter().map(|q| q.as_dquat()).collect();
        let mut want = vec![glam::DQuat::IDENTITY; n];
        quatflux::cpu::f64::prefix_product_sequential(
            &wide,
            glam::DQuat::IDENTITY,
            Frame::Body,
            &mut want,
        )
        .unwrap();
        let check = |got: &[Quat], what: &str| {
            let worst = got
                .iter()
                .zip(&want)
                .map(|(a, b)| a.as_dquat().angle_between(*b))
                .fold(0.0, f64::max);
            assert!(
                worst < 5e-2,
                "{what} at {n}: {worst} rad from the f64 chain"
            );
        };
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("cpu_naive", n), &n, |b, _| {
            b.iter(|| naive(black_box(&dq), black_box(&mut out)))
        });
        g.bench_with_input(BenchmarkId::new("cpu", n), &n, |b, _| {
            b.iter(|| {
                c32::prefix_product(
                    black_box(&dq),
                    Quat::IDENTITY,
                    Frame::Body,
                    black_box(&mut out),
                )
                .unwrap()
            })
        });
        // Checked on a run of its own: a filtered-out bench leaves `out` untouched.
        c32::prefix_product(&dq, Quat::IDENTITY, Frame::Body, &mut out).unwrap();
        check(&out, "cpu");
        if let Some(gpu) = &gpu {
            g.bench_with_input(BenchmarkId::new("gpu_kernel", n), &n, |b, _| {
                b.iter_custom(|iters| {
                    let m = gpu.measure_scan_resident(n, iters as u32).unwrap();
                    let rows = (m.bytes / 40) as f64;
                    Duration::from_secs_f64(m.seconds * iters as f64 * n as f64 / rows)
                })
            });
            g.bench_with_input(BenchmarkId::new("gpu_end_to_end", n), &n, |b, _| {
                b.iter(|| {
                    gpu.prefix_product(
                        black_box(&dq),
                        Quat::IDENTITY,
                        Frame::Body,
                        black_box(&mut out),
                    )
                    .unwrap()
                })
            });
            gpu.prefix_product(&dq, Quat::IDENTITY, Frame::Body, &mut out)
                .unwrap();
            check(&out, "gpu");
        }
    }
    g.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    sweep(&mut c);
    bench(&mut c);
    c.final_summary();
}
