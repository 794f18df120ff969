//! Interpolation and the per-group reductions at N = 1,000,000 rows (QUATFLUX_BENCH_N
//! overrides; 4,096 when run as a test), side by side with a straightforward glam + rayon loop
//! of the same operation (scipy's figures come from `benches/interp_scipy.py`, run in the same
//! session):
//!
//! - `slerp`: N sorted query times over 1,000 keys (`glam_rayon`: a binary search and glam's
//!   `Quat::slerp` per query; `cpu_f32`, `cpu_f64`, `cpu_f32_unsorted` with the queries
//!   shuffled, and `gpu_end_to_end`, `Gpu::slerp` with upload and readback, on any adapter);
//! - `mean_groups`: N rows in groups of 10 (`glam_rayon`: Σ q qᵀ in a `DMat4` per group, then
//!   power iteration; `cpu_f64`, `cpu_f32`, `gpu_end_to_end`: `Gpu::mean_groups`, the sums on
//!   the device with upload and readback, the eigenvectors on the host), and `mean_one`: one
//!   mean of all N rows (`cpu_f64_one_group`, `gpu_one_group`);
//! - `align_groups`: N vector pairs in groups of 10 (`glam_rayon`: Davenport's matrix in a
//!   `DMat4`, shifted power iteration; `cpu_f64`, `cpu_f32`, `gpu_end_to_end`).
//!
//! Throughput is in elements (query times, rows, vector pairs per second).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput};
use glam::{DMat4, DQuat, DVec3, DVec4, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use rand::rngs::Xoshiro256PlusPlus;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;

fn n() -> usize {
    let benchmarking = std::env::args().any(|a| a == "--bench");
    let default = if benchmarking { 1_000_000 } else { 4_096 };
    std::env::var("QUATFLUX_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

const GROUP: usize = 10;

fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    rng.sample(StandardNormal)
}

fn quats(rng: &mut Xoshiro256PlusPlus, n: usize) -> Vec<DQuat> {
    (0..n)
        .map(|_| {
            let v = DVec4::new(gaussian(rng), gaussian(rng), gaussian(rng), gaussian(rng));
            DQuat::from_vec4(v.normalize())
        })
        .collect()
}

/// The baseline slerp: a binary search, then glam's `slerp` (which takes the shorter arc too).
fn glam_slerp(times: &[f64], keys: &[Quat], at: &[f64], out: &mut [Quat]) {
    out.par_chunks_mut(1 << 14)
        .zip(at.par_chunks(1 << 14))
        .for_each(|(o, a)| {
            for (o, &t) in o.iter_mut().zip(a) {
                let i = times
                    .partition_point(|&k| k < t)
                    .saturating_sub(1)
                    .min(times.len() - 2);
                let alpha = ((t - times[i]) / (times[i + 1] - times[i])) as f32;
                *o = keys[i].slerp(keys[i + 1], alpha);
            }
        });
}

/// The dominant eigenvector of a symmetric positive semi-definite `m`, by power iteration.
fn power(m: DMat4) -> DVec4 {
    let mut v = DVec4::new(0.5, 0.5, 0.5, 0.5);
    for _ in 0..50 {
        v = (m * v).normalize();
    }
    v
}

fn glam_mean_groups(q: &[DQuat], out: &mut [DQuat]) {
    out.par_iter_mut().enumerate().for_each(|(g, o)| {
        let mut m = DMat4::ZERO;
        for q in &q[g * GROUP..(g + 1) * GROUP] {
            let v = DVec4::from(q.to_array());
            m += DMat4::from_cols(v * v.x, v * v.y, v * v.z, v * v.w);
        }
        *o = DQuat::from_vec4(power(m));
    });
}

fn glam_align_groups(a: &[DVec3], b: &[DVec3], out: &mut [DQuat]) {
    out.par_iter_mut().enumerate().for_each(|(g, o)| {
        let mut m = glam::DMat3::ZERO;
        let mut norms = 0.0;
        for (a, b) in a[g * GROUP..(g + 1) * GROUP]
            .iter()
            .zip(&b[g * GROUP..(g + 1) * GROUP])
        {
            // m[col j][row i] = Σ a_i b_j.
            m += glam::DMat3::from_cols(*a * b.x, *a * b.y, *a * b.z);
            norms += a.length_squared() + b.length_squared();
        }
        let s = m + m.transpose();
        let sigma = m.x_axis.x + m.y_axis.y + m.z_axis.z;
        let z = DVec3::new(
            m.y_axis.z - m.z_axis.y,
            m.z_axis.x - m.x_axis.z,
            m.x_axis.y - m.y_axis.x,
        );
        // Shifted by the bound on |λ| so that the largest eigenvalue dominates.
        let shift = norms;
        let k = DMat4::from_cols(
            DVec4::new(s.x_axis.x - sigma + shift, s.x_axis.y, s.x_axis.z, z.x),
            DVec4::new(s.y_axis.x, s.y_axis.y - sigma + shift, s.y_axis.z, z.y),
            DVec4::new(s.z_axis.x, s.z_axis.y, s.z_axis.z - sigma + shift, z.z),
            DVec4::new(z.x, z.y, z.z, sigma + shift),
        );
        *o = DQuat::from_vec4(power(k));
    });
}

fn bench(c: &mut Criterion) {
    let n = n();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(13);

    // slerp: 1,000 keys, N sorted queries.
    let key_count = 1_000;
    let times: Vec<f64> = (0..key_count).map(|k| k as f64 * 0.01).collect();
    let keys64 = quats(&mut rng, key_count);
    let keys32: Vec<Quat> = keys64.iter().map(|q| q.as_quat()).collect();
    let last = times[key_count - 1];
    let at: Vec<f64> = (0..n).map(|i| last * i as f64 / (n - 1) as f64).collect();
    let mut shuffled = at.clone();
    shuffled.shuffle(&mut rng);
    let mut out32 = vec![Quat::IDENTITY; n];
    let mut out64 = vec![DQuat::IDENTITY; n];
    // The timed results checked: quatflux against glam's slerp.
    let mut want = vec![Quat::IDENTITY; n];
    glam_slerp(&times, &keys32, &at, &mut want);
    c32::slerp(&times, &keys32, &at, false, &mut out32).unwrap();
    // In f64 (f32's acos resolves no angle under about 1e-3 rad near 1), and loosely: glam's
    // `slerp` takes its angle from an approximate acos, about 1.5e-3 rad off at worst.
    let worst = out32
        .iter()
        .zip(&want)
        .map(|(a, b)| a.as_dquat().angle_between(b.as_dquat()))
        .fold(0.0, f64::max);
    assert!(worst < 5e-3, "slerp is {worst} rad from glam's");
    let mut g = c.benchmark_group(format!("slerp_n{n}"));
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("glam_rayon", |b| {
        b.iter(|| glam_slerp(black_box(&times), &keys32, black_box(&at), &mut out32))
    });
    g.bench_function("cpu_f32", |b| {
        b.iter(|| {
            c32::slerp(
                black_box(&times),
                &keys32,
                black_box(&at),
                false,
                &mut out32,
            )
            .unwrap()
        })
    });
    g.bench_function("cpu_f32_unsorted", |b| {
        b.iter(|| {
            c32::slerp(
                black_box(&times),
                &keys32,
                black_box(&shuffled),
                false,
                &mut out32,
            )
            .unwrap()
        })
    });
    g.bench_function("cpu_f64", |b| {
        b.iter(|| {
            c64::slerp(
                black_box(&times),
                &keys64,
                black_box(&at),
                false,
                &mut out64,
            )
            .unwrap()
        })
    });
    match quatflux::gpu::Gpu::new(Default::default()) {
        Ok(gpu) => {
            eprintln!("slerp gpu_end_to_end on: {}", gpu.adapter());
            gpu.slerp(&times, &keys32, &at, false, &mut out32).unwrap();
            let worst = out32
                .iter()
                .zip(&want)
                .map(|(a, b)| a.as_dquat().angle_between(b.as_dquat()))
                .fold(0.0, f64::max);
            assert!(worst < 5e-3, "the GPU slerp is {worst} rad from glam's");
            g.bench_function("gpu_end_to_end", |b| {
                b.iter(|| {
                    gpu.slerp(
                        black_box(&times),
                        &keys32,
                        black_box(&at),
                        false,
                        &mut out32,
                    )
                    .unwrap()
                })
            });
        }
        Err(e) => eprintln!("slerp gpu_end_to_end skipped: {e}"),
    }
    g.finish();

    // mean: N rows in groups of GROUP, and one mean of all.
    let groups = n / GROUP;
    let rows = groups * GROUP;
    let q64 = quats(&mut rng, rows);
    let q32: Vec<Quat> = q64.iter().map(|q| q.as_quat()).collect();
    let labels: Vec<i64> = (0..rows).map(|i| (i / GROUP) as i64).collect();
    let mut means = vec![DQuat::IDENTITY; groups];
    glam_mean_groups(&q64, &mut means);
    let (_, ours) = c64::mean_groups(&q64, None, &labels).unwrap();
    // Power iteration converges slowly where the top eigenvalues are close: a loose check.
    let close = ours
        .iter()
        .zip(&means)
        .filter(|(a, b)| a.dot(**b).abs() > 0.999)
        .count();
    assert!(
        close * 10 >= groups * 9,
        "{close} of {groups} means agree with the baseline"
    );
    let mut g = c.benchmark_group(format!("mean_groups_n{rows}"));
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(rows as u64));
    g.bench_function("glam_rayon", |b| {
        b.iter(|| glam_mean_groups(black_box(&q64), &mut means))
    });
    g.bench_function("cpu_f64", |b| {
        b.iter(|| c64::mean_groups(black_box(&q64), None, &labels).unwrap())
    });
    g.bench_function("cpu_f32", |b| {
        b.iter(|| c32::mean_groups(black_box(&q32), None, &labels).unwrap())
    });
    g.bench_function("cpu_f64_one_group", |b| {
        b.iter(|| c64::mean(black_box(&q64), None).unwrap())
    });
    // The GPU's sums (one context for both reductions).
    let gpu = quatflux::gpu::Gpu::new(Default::default());
    match &gpu {
        Ok(gpu) => {
            eprintln!("mean_groups gpu_end_to_end on: {}", gpu.adapter());
            // Against the CPU f32 engine on the same f32 rows (random groups of 10 can be
            // ill-conditioned, which the rounding of the inputs would show, not the GPU).
            let (_, got) = gpu.mean_groups(&q32, None, &labels).unwrap();
            let (_, cpu32) = c32::mean_groups(&q32, None, &labels).unwrap();
            let agree = got
                .iter()
                .zip(&cpu32)
                .filter(|(a, b)| a.dot(**b).abs() > 1.0 - 1e-6)
                .count();
            assert!(
                agree * 100 >= groups * 99,
                "{agree} of {groups} GPU means agree"
            );
            g.bench_function("gpu_end_to_end", |b| {
                b.iter(|| gpu.mean_groups(black_box(&q32), None, &labels).unwrap())
            });
            g.bench_function("gpu_one_group", |b| {
                b.iter(|| gpu.mean(black_box(&q32), None).unwrap())
            });
        }
        Err(e) => eprintln!("mean_groups gpu_end_to_end skipped: {e}"),
    }
    g.finish();

    // align: N vector pairs in groups of GROUP, b rotated by a random rotation plus noise.
    let truth = quats(&mut rng, groups);
    let b64: Vec<DVec3> = (0..rows)
        .map(|_| DVec3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)))
        .collect();
    let a64: Vec<DVec3> = (0..rows)
        .map(|i| truth[i / GROUP] * b64[i] + DVec3::splat(0.01 * gaussian(&mut rng)))
        .collect();
    let a32: Vec<Vec3> = a64.iter().map(|v| v.as_vec3()).collect();
    let b32: Vec<Vec3> = b64.iter().map(|v| v.as_vec3()).collect();
    let mut rot = vec![DQuat::IDENTITY; groups];
    glam_align_groups(&a64, &b64, &mut rot);
    let (_, ours, _) = c64::align_groups(&a64, &b64, None, &labels).unwrap();
    let close = ours
        .iter()
        .zip(&truth)
        .filter(|(a, b)| a.dot(**b).abs() > 0.999)
        .count();
    assert!(
        close * 10 >= groups * 9,
        "{close} of {groups} alignments find the rotation"
    );
    let mut g = c.benchmark_group(format!("align_groups_n{rows}"));
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(rows as u64));
    g.bench_function("glam_rayon", |b| {
        b.iter(|| glam_align_groups(black_box(&a64), &b64, &mut rot))
    });
    g.bench_function("cpu_f64", |b| {
        b.iter(|| c64::align_groups(black_box(&a64), &b64, None, &labels).unwrap())
    });
    g.bench_function("cpu_f32", |b| {
        b.iter(|| c32::align_groups(black_box(&a32), &b32, None, &labels).unwrap())
    });
    if let Ok(gpu) = &gpu {
        let (_, got, _) = gpu.align_groups(&a32, &b32, None, &labels).unwrap();
        let (_, cpu32, _) = c32::align_groups(&a32, &b32, None, &labels).unwrap();
        let agree = got
            .iter()
            .zip(&cpu32)
            .filter(|(a, b)| a.dot(**b).abs() > 1.0 - 1e-6)
            .count();
        assert!(
            agree * 100 >= groups * 99,
            "{agree} of {groups} GPU alignments agree"
        );
        g.bench_function("gpu_end_to_end", |b| {
            b.iter(|| {
                gpu.align_groups(black_box(&a32), &b32, None, &labels)
                    .unwrap()
            })
        });
    }
    g.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
