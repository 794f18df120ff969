//! The orientation filters (Madgwick MARG, Mahony MARG) over many recordings at once, f32.
//! Sizes are recordings × samples per recording: 1,000 × 1,000 by default, 100 × 100 as a test,
//! `QUATFLUX_BENCH_FILTER=10000x10000` for the size (5.2 GB of inputs and outputs).
//!
//! - `cpu_1_thread`: `filter::f32::run` on one thread (the sequential loop over recordings);
//! - `cpu`: the same on every core (rayon across recordings);
//! - `gpu_end_to_end`: `Gpu::filter`, one recording per thread (upload, the kernel, readback).
//!
//! There is no `gpu_kernel` series: each chunk's kernel is one dispatch timed with its transfers.
//! Throughput in samples (all recordings together).

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use glam::{Quat, Vec3};
use quatflux::filter::{Batch, FilterConfig, FilterKind, FilterState, f32 as cpu};
use quatflux::imu::EarthFrame;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

fn size() -> (usize, usize) {
    if let Ok(s) = std::env::var("QUATFLUX_BENCH_FILTER")
        && let Some((r, n)) = s.split_once('x')
        && let (Ok(r), Ok(n)) = (r.trim().parse(), n.trim().parse())
    {
        return (r, n);
    }
    if std::env::args().any(|a| a == "--bench") {
        (1000, 1000)
    } else {
        (100, 100)
    }
}

/// Sensor readings of a slowly turning, noisy sensor (fixed seed): not zeros, not constant.
fn inputs(total: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut noise = |s: f32| {
        Vec3::new(
            r.sample::<f32, _>(StandardNormal),
            r.sample::<f32, _>(StandardNormal),
            r.sample::<f32, _>(StandardNormal),
        ) * s
    };
    let mut g = Vec::with_capacity(total);
    let mut a = Vec::with_capacity(total);
    let mut m = Vec::with_capacity(total);
    for _ in 0..total {
        g.push(Vec3::new(0.1, -0.05, 0.2) + noise(0.01));
        a.push(Vec3::new(0.0, 0.0, 9.8) + noise(0.05));
        m.push(Vec3::new(0.0, 22.0, -42.0) + noise(0.5));
    }
    (g, a, m)
}

fn bench(c: &mut Criterion) {
    let gpu = quatflux::gpu::Gpu::new(Default::default())
        .map_err(|e| eprintln!("GPU series SKIPPED: {e}"))
        .ok();
    let (recordings, samples) = size();
    let total = recordings * samples;
    let (g, a, m) = inputs(total);
    let offsets: Vec<usize> = (0..=recordings).map(|r| r * samples).collect();
    let batch = Batch {
        offsets: &offsets,
        gyro: &g,
        accel: &a,
        mag: Some(&m),
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut out = vec![Quat::IDENTITY; total];
    let fresh = || vec![FilterState::<Quat, Vec3>::new(Quat::IDENTITY); recordings];
    let label = format!("{recordings}x{samples}");
    for (name, kind) in [
        ("madgwick", FilterKind::MADGWICK),
        ("mahony", FilterKind::Mahony { kp: 0.5, ki: 0.1 }),
    ] {
        let cfg = FilterConfig::new(kind, 0.01, EarthFrame::Enu);
        // Every timed result is checked: the GPU's against the CPU's.
        let mut want = vec![Quat::IDENTITY; total];
        cpu::run(&cfg, &batch, &mut fresh(), &mut want).unwrap();
        let mut group = c.benchmark_group(format!("filter_{name}"));
        group.throughput(Throughput::Elements(total as u64));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
        group.bench_with_input(BenchmarkId::new("cpu_1_thread", &label), &(), |b, _| {
            b.iter(|| {
                one.install(|| cpu::run(&cfg, &batch, &mut fresh(), black_box(&mut out)).unwrap())
            })
        });
        assert_eq!(out, want, "the one-thread run is the parallel run");
        group.bench_with_input(BenchmarkId::new("cpu", &label), &(), |b, _| {
            b.iter(|| cpu::run(&cfg, &batch, &mut fresh(), black_box(&mut out)).unwrap())
        });
        if let Some(gpu) = &gpu {
            group.bench_with_input(BenchmarkId::new("gpu_end_to_end", &label), &(), |b, _| {
                b.iter(|| {
                    gpu.filter(&cfg, &batch, &mut fresh(), black_box(&mut out))
                        .unwrap()
                })
            });
            let worst = out
                .iter()
                .zip(&want)
                .map(|(x, y)| x.angle_between(*y))
                .fold(0.0f32, f32::max);
            assert!(worst < 5e-3, "GPU vs CPU: {worst} rad");
        }
        group.finish();
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
