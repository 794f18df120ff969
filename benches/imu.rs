//! The IMU pipeline (orientation from the gyro, earth-frame acceleration, trapezoid velocity and
//! position), f32, at sizes 2^10 … 2^24 (QUATFLUX_BENCH_SIZES overrides; 1,024 as a test):
//!
//! - `cpu_naive`: the sequential glam loop a user would write, one thread;
//! - `cpu`: `imu::process_into` (parallel scan and rotation, f64 blocked sums) into a track
//!   allocated once, as the naive loop writes into a buffer allocated once;
//! - `gpu_kernel`: every stage of the pipeline alone, the samples resident on the device (at most
//!   one chunk, the time scaled to N), many runs between two synchronizations, the result checked;
//! - `gpu_end_to_end`: `Gpu::imu`, resident on the device per chunk (upload, all stages, readback).
//!
//! Throughput in samples.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use glam::{Quat, Vec3};
use quatflux::imu::{ImuConfig, Orientation, process};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

/// What a user would write: integrate, rotate, remove gravity, integrate twice, one sample at a time.
fn naive(gyro: &[Vec3], accel: &[Vec3], dt: f32, g: Vec3, out: &mut [(Quat, Vec3, Vec3, Vec3)]) {
    let mut q = Quat::IDENTITY;
    let (mut v, mut p, mut a_prev) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
    for (k, ((w, f), o)) in gyro.iter().zip(accel).zip(out.iter_mut()).enumerate() {
        q = (q * Quat::from_scaled_axis(*w * dt)).normalize();
        let a = q * *f - g;
        if k > 0 {
            let v_next = v + (a_prev + a) * (0.5 * dt);
            p += (v + v_next) * (0.5 * dt);
            v = v_next;
        }
        a_prev = a;
        *o = (q, a, v, p);
    }
}

fn bench(c: &mut Criterion) {
    let gpu = quatflux::gpu::Gpu::new(Default::default())
        .map_err(|e| eprintln!("GPU series SKIPPED: {e}"))
        .ok();
    let cfg = ImuConfig {
        dt: 0.005,
        ..Default::default()
    };
    let g = cfg.frame.gravity_reading(cfg.gravity).as_vec3();
    for n in common::sizes() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(n as u64);
        let mut r = || rng.sample::<f32, _>(StandardNormal);
        let gyro: Vec<Vec3> = (0..n).map(|_| Vec3::new(r(), r(), r()) * 0.5).collect();
        let accel: Vec<Vec3> = (0..n).map(|_| Vec3::new(r(), r(), r() + 9.8)).collect();
        let mut out = vec![(Quat::IDENTITY, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO); n];
        // Check once per size: the engine's orientation agrees with the naive loop.
        naive(&gyro, &accel, 0.005, g, &mut out);
        let t = process(Orientation::Gyro, &gyro, &accel, None, &cfg).unwrap();
        let worst = t
            .orientation
            .iter()
            .zip(&out)
            .map(|(a, b)| a.angle_between(b.0))
            .fold(0.0, f32::max);
        assert!(
            worst < 1e-2,
            "imu::process drifted {worst} rad from the naive loop"
        );

        let mut group = c.benchmark_group("imu");
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::new("cpu_naive", n), |b| {
            b.iter(|| naive(black_box(&gyro), black_box(&accel), 0.005, g, &mut out))
        });
        // Into a track allocated once, as the naive loop writes into its preallocated buffer.
        let mut track = quatflux::imu::ImuTrack::default();
        group.bench_function(BenchmarkId::new("cpu", n), |b| {
            b.iter(|| {
                quatflux::imu::process_into(
                    Orientation::Gyro,
                    &gyro,
                    &accel,
                    None,
                    &cfg,
                    black_box(&mut track),
                )
                .unwrap()
            })
        });
        if let Some(gpu) = &gpu {
            group.bench_function(BenchmarkId::new("gpu_kernel", n), |b| {
                b.iter_custom(|iters| {
                    let m = gpu.measure_imu_resident(n, false, iters as u32).unwrap();
                    // At most one chunk fits: scale the time to n samples (linear in samples).
                    let rows = (m.bytes / 76) as f64;
                    Duration::from_secs_f64(m.seconds * iters as f64 * n as f64 / rows)
                })
            });
            group.bench_function(BenchmarkId::new("gpu_end_to_end", n), |b| {
                b.iter(|| {
                    black_box(
                        gpu.imu(Orientation::Gyro, &gyro, &accel, None, &cfg)
                            .unwrap(),
                    )
                })
            });
        }
        group.finish();
    }
}

/// Many short recordings in one call: 1,000 × 1,000 samples (20 × 100 as a test).
/// `cpu`: `imu::process_many` (rayon across recordings); `gpu_end_to_end`: `Gpu::imu_many`
/// (batched, one recording per thread); `gpu_one_by_one`: `Gpu::imu` per recording, as
/// `imu_many` ran before batching. Results checked against each other.
fn many(c: &mut Criterion) {
    use quatflux::imu::{Recording, process_many};
    let (count, len) = if std::env::args().any(|a| a == "--bench") {
        (1000, 1000)
    } else {
        (20, 100)
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut r = || rng.sample::<f32, _>(StandardNormal);
    let data: Vec<(Vec<Vec3>, Vec<Vec3>)> = (0..count)
        .map(|_| {
            let g: Vec<Vec3> = (0..len).map(|_| Vec3::new(r(), r(), r()) * 0.5).collect();
            let a: Vec<Vec3> = (0..len).map(|_| Vec3::new(r(), r(), r() + 9.8)).collect();
            (g, a)
        })
        .collect();
    let cfg = ImuConfig {
        dt: 0.005,
        ..Default::default()
    };
    let recordings: Vec<Recording<'_>> = data
        .iter()
        .map(|(g, a)| Recording::new(Orientation::Gyro, g, a, cfg))
        .collect();
    let want = process_many(&recordings).unwrap();
    let mut group = c.benchmark_group(format!("imu_many_{count}x{len}"));
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    group.throughput(Throughput::Elements((count * len) as u64));
    group.bench_function("cpu", |b| {
        b.iter(|| black_box(process_many(&recordings).unwrap()))
    });
    if let Ok(gpu) = quatflux::gpu::Gpu::new(Default::default()) {
        let got = gpu.imu_many(&recordings).unwrap();
        for (g, w) in got.iter().zip(&want) {
            for (a, b) in g.position.iter().zip(&w.position) {
                assert!(
                    (*a - *b).length() < 1e-3 * (1.0 + b.length()),
                    "imu_many: {a} vs {b}"
                );
            }
        }
        group.bench_function("gpu_end_to_end", |b| {
            b.iter(|| black_box(gpu.imu_many(&recordings).unwrap()))
        });
        group.bench_function("gpu_one_by_one", |b| {
            b.iter(|| {
                for r in &recordings {
                    black_box(
                        gpu.imu(r.orientation, r.gyro, r.accel, r.mag, &r.config)
                            .unwrap(),
                    );
                }
            })
        });
    }
    group.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    many(&mut c);
    c.final_summary();
}
