//! The IMU pipeline (orientation from the gyro, earth-frame acceleration, trapezoid velocity and
//! position), f32, at sizes 2^10 … 2^24 (QUATFLUX_BENCH_SIZES overrides; 1,024 as a test):
//!
//! - `cpu_naive`: the sequential glam loop a user would write, one thread;
//! - `cpu`: `imu::process` (parallel scan and rotation, f64 blocked sums);
//! - `gpu_kernel`: every stage of the pipeline alone, the samples resident on the device (at most
//!   one chunk, the time scaled to N), many runs between two synchronizations, the result checked;
//! - `gpu_end_to_end`: `Gpu::imu`, resident on the device per chunk (upload, all stages, readback).
//!
//! Throughput in samples.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use glam::{Quat, Vec3};
use quatflux::imu::{ImuConfig, Orientation, process};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

fn sizes() -> Vec<usize> {
    if let Ok(list) = std::env::var("QUATFLUX_BENCH_SIZES") {
        return list
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
    }
    if std::env::args().any(|a| a == "--bench") {
        vec![1 << 10, 1 << 14, 1 << 18, 1 << 22, 1 << 24]
    } else {
        vec![1 << 10]
    }
}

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
    for n in sizes() {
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
        group.bench_function(BenchmarkId::new("cpu", n), |b| {
            b.iter(|| black_box(process(Orientation::Gyro, &gyro, &accel, None, &cfg).unwrap()))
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

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
