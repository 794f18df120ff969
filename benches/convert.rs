//! Products and conversions, f32: `compose_each`, `chain` (rows of 4), `euler_to_quat` (ZYX),
//! `quat_to_matrix`, at sizes 2^10 … 2^24 (QUATFLUX_BENCH_SIZES overrides, e.g. "1024,16777216";
//! 1,024 only when run as a test). Series, side by side in one run:
//!
//! - `cpu_naive`: the plain single-threaded glam loop a user would write (`a * b`,
//!   `Quat::from_euler`, `Mat3::from_quat`);
//! - `cpu_peer`: the same glam loop on every core, `out.par_iter_mut().zip(..).for_each(..)`
//!   into a preallocated output (the fair multi-threaded baseline: the engine must beat it);
//! - `cpu`: the engine's CPU path (multi-threaded, validated);
//! - `gpu_kernel`: the GPU kernel alone, data resident on the device (many dispatches between two
//!   synchronizations; the time reported is the GPU's per dispatch);
//! - `gpu_end_to_end`: upload + compute + readback into the caller's slice.
//!
//! `compose_each` and `quat_to_matrix` (memory-bound) also run `copy`: a parallel memcpy moving as
//! many bytes as the operation reads and writes, the floor of its time.
//!
//! Groups ending in `_f64` run cpu_peer and cpu in f64 (glam's `DQuat`), and `quat_to_euler`
//! (ZYX) has no GPU series here.
//!
//! GPU series are skipped, with a message, when there is no adapter. Throughput in elements.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use glam::{EulerRot, Mat3, Quat, Vec3};
use quatflux::cpu::f32 as c32;
use quatflux::gpu::{Gpu, Kernel};
use quatflux::{AngleUnit, EulerSeq};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;

fn quats(n: usize, seed: u64) -> Vec<Quat> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut g = || rng.sample::<f32, _>(StandardNormal);
    (0..n)
        .map(|_| Quat::from_xyzw(g(), g(), g(), g()).normalize())
        .collect()
}

/// A parallel memcpy on every core of `bytes / 2` bytes: read + written, the traffic of an
/// operation that reads and writes `bytes` in all (its time is the memory-bound floor).
fn copy_series(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    n: usize,
    bytes: usize,
) {
    let src = vec![0x5au8; bytes / 2];
    let mut dst = vec![0u8; src.len()];
    g.bench_function(BenchmarkId::new("copy", n), |bn| {
        bn.iter(|| {
            let chunk = src
                .len()
                .div_ceil(rayon::current_num_threads() * 4)
                .max(1 << 20);
            dst.par_chunks_mut(chunk)
                .zip(src.par_chunks(chunk))
                .for_each(|(d, s)| d.copy_from_slice(s));
            black_box(&dst);
        })
    });
}

fn bench(c: &mut Criterion) {
    let gpu = match Gpu::new(Default::default()) {
        Ok(g) => {
            eprintln!("GPU series on: {}", g.adapter());
            Some(g)
        }
        Err(e) => {
            eprintln!("GPU series SKIPPED: {e}");
            None
        }
    };
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    for n in common::sizes() {
        let (a, b) = (quats(n, 1), quats(n, 2));
        let angles: Vec<Vec3> = b.iter().map(|q| Vec3::new(q.x, q.y, q.z) * 3.0).collect();
        let (mut oq, mut om) = (vec![Quat::IDENTITY; n], vec![Mat3::IDENTITY; n]);
        let mut chains = vec![Quat::IDENTITY; n / 4];
        let kernel_time = |kernel: Kernel, rows: usize, k: usize| {
            move |iters: u64, gpu: &Gpu| {
                Duration::from_secs_f64(
                    gpu.measure_kernel(kernel, rows, k, iters as u32)
                        .unwrap()
                        .seconds
                        * iters as f64,
                )
            }
        };

        let mut g = c.benchmark_group("compose_each");
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(2));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::new("cpu_naive", n), |bn| {
            bn.iter(|| {
                for ((x, y), o) in a.iter().zip(&b).zip(oq.iter_mut()) {
                    *o = *x * *y;
                }
                black_box(&oq);
            })
        });
        copy_series(&mut g, n, n * 48);
        g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
            bn.iter(|| {
                oq.par_iter_mut()
                    .zip(a.par_iter().zip(&b))
                    .for_each(|(o, (x, y))| *o = *x * *y);
                black_box(&oq);
            })
        });
        g.bench_function(BenchmarkId::new("cpu", n), |bn| {
            bn.iter(|| c32::compose_each(&a, &b, &mut oq).unwrap())
        });
        if let Some(gpu) = &gpu {
            let t = kernel_time(Kernel::ComposeEach, n, 1);
            g.bench_function(BenchmarkId::new("gpu_kernel", n), |bn| {
                bn.iter_custom(|iters| t(iters, gpu))
            });
            g.bench_function(BenchmarkId::new("gpu_end_to_end", n), |bn| {
                bn.iter(|| gpu.compose_each(&a, &b, &mut oq).unwrap())
            });
        }
        g.finish();

        let mut g = c.benchmark_group("chain");
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(2));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::new("cpu_naive", n), |bn| {
            bn.iter(|| {
                for (row, o) in a.chunks_exact(4).zip(chains.iter_mut()) {
                    *o = row[3] * row[2] * row[1] * row[0];
                }
                black_box(&chains);
            })
        });
        g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
            bn.iter(|| {
                chains
                    .par_iter_mut()
                    .zip(a.par_chunks_exact(4))
                    .for_each(|(o, row)| *o = row[3] * row[2] * row[1] * row[0]);
                black_box(&chains);
            })
        });
        g.bench_function(BenchmarkId::new("cpu", n), |bn| {
            bn.iter(|| c32::chain(&a[..n / 4 * 4], 4, &mut chains).unwrap())
        });
        if let Some(gpu) = &gpu {
            let t = kernel_time(Kernel::Chain, n / 4, 4);
            g.bench_function(BenchmarkId::new("gpu_kernel", n), |bn| {
                bn.iter_custom(|iters| t(iters, gpu))
            });
            g.bench_function(BenchmarkId::new("gpu_end_to_end", n), |bn| {
                bn.iter(|| gpu.chain(&a[..n / 4 * 4], 4, &mut chains).unwrap())
            });
        }
        g.finish();

        let mut g = c.benchmark_group("euler_to_quat");
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(2));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::new("cpu_naive", n), |bn| {
            bn.iter(|| {
                for (e, o) in angles.iter().zip(oq.iter_mut()) {
                    *o = Quat::from_euler(EulerRot::ZYX, e.x, e.y, e.z);
                }
                black_box(&oq);
            })
        });
        g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
            bn.iter(|| {
                oq.par_iter_mut()
                    .zip(&angles)
                    .for_each(|(o, e)| *o = Quat::from_euler(EulerRot::ZYX, e.x, e.y, e.z));
                black_box(&oq);
            })
        });
        g.bench_function(BenchmarkId::new("cpu", n), |bn| {
            bn.iter(|| c32::euler_to_quat(&angles, zyx, AngleUnit::Radians, &mut oq).unwrap())
        });
        if let Some(gpu) = &gpu {
            let t = kernel_time(Kernel::EulerToQuat, n, 1);
            g.bench_function(BenchmarkId::new("gpu_kernel", n), |bn| {
                bn.iter_custom(|iters| t(iters, gpu))
            });
            g.bench_function(BenchmarkId::new("gpu_end_to_end", n), |bn| {
                bn.iter(|| {
                    gpu.euler_to_quat(&angles, zyx, AngleUnit::Radians, &mut oq)
                        .unwrap()
                })
            });
        }
        g.finish();

        let mut g = c.benchmark_group("quat_to_matrix");
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(2));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::new("cpu_naive", n), |bn| {
            bn.iter(|| {
                for (q, o) in a.iter().zip(om.iter_mut()) {
                    *o = Mat3::from_quat(*q);
                }
                black_box(&om);
            })
        });
        copy_series(&mut g, n, n * (16 + 36));
        g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
            bn.iter(|| {
                om.par_iter_mut()
                    .zip(&a)
                    .for_each(|(o, q)| *o = Mat3::from_quat(*q));
                black_box(&om);
            })
        });
        g.bench_function(BenchmarkId::new("cpu", n), |bn| {
            bn.iter(|| c32::quat_to_matrix(&a, &mut om).unwrap())
        });
        if let Some(gpu) = &gpu {
            let t = kernel_time(Kernel::QuatToMatrix, n, 1);
            g.bench_function(BenchmarkId::new("gpu_kernel", n), |bn| {
                bn.iter_custom(|iters| t(iters, gpu))
            });
            g.bench_function(BenchmarkId::new("gpu_end_to_end", n), |bn| {
                bn.iter(|| gpu.quat_to_matrix(&a, &mut om).unwrap())
            });
        }
        g.finish();

        let mut ov = vec![Vec3::ZERO; n];
        let mut g = c.benchmark_group("quat_to_euler");
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(2));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
            bn.iter(|| {
                ov.par_iter_mut().zip(&a).for_each(|(o, q)| {
                    let (z, y, x) = q.to_euler(EulerRot::ZYX);
                    *o = Vec3::new(z, y, x);
                });
                black_box(&ov);
            })
        });
        g.bench_function(BenchmarkId::new("cpu", n), |bn| {
            bn.iter(|| c32::quat_to_euler(&a, zyx, AngleUnit::Radians, &mut ov, None).unwrap())
        });
        g.finish();
        bench_f64(c, n, zyx);

        // The results are checked once per size: a wrong fast answer is not a result.
        c32::quat_to_matrix(&a, &mut om).unwrap();
        for (q, m) in a.iter().zip(&om) {
            assert!(m.abs_diff_eq(Mat3::from_quat(*q), 1e-5));
        }
        c32::euler_to_quat(&angles, zyx, AngleUnit::Radians, &mut oq).unwrap();
        for (e, q) in angles.iter().zip(&oq) {
            let want = Quat::from_euler(EulerRot::ZYX, e.x, e.y, e.z);
            assert!(want.dot(*q).abs() > 1.0 - 1e-5, "{e} -> {q}");
        }
        if let Some(gpu) = &gpu {
            gpu.compose_each(&a, &b, &mut oq).unwrap();
            for ((x, y), o) in a.iter().zip(&b).zip(&oq) {
                assert!((*x * *y - *o).length() < 1e-5);
            }
        }
    }
}

fn group_f64<'a>(
    c: &'a mut Criterion,
    name: &str,
    n: usize,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(format!("{name}_f64"));
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(n as u64));
    g
}

/// The f64 groups: cpu_peer (glam's `DQuat` on every core) against cpu.
fn bench_f64(c: &mut Criterion, n: usize, zyx: EulerSeq) {
    use glam::{DMat3, DQuat, DVec3};
    use quatflux::cpu::f64 as c64;
    let (a, b): (Vec<DQuat>, Vec<DQuat>) = (
        quats(n, 1).iter().map(|q| q.as_dquat()).collect(),
        quats(n, 2).iter().map(|q| q.as_dquat()).collect(),
    );
    let angles: Vec<DVec3> = b.iter().map(|q| DVec3::new(q.x, q.y, q.z) * 3.0).collect();
    let (mut oq, mut om, mut ov) = (
        vec![DQuat::IDENTITY; n],
        vec![DMat3::IDENTITY; n],
        vec![DVec3::ZERO; n],
    );
    let mut g = group_f64(c, "compose_each", n);
    copy_series(&mut g, n, n * 96);
    g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
        bn.iter(|| {
            oq.par_iter_mut()
                .zip(a.par_iter().zip(&b))
                .for_each(|(o, (x, y))| *o = *x * *y);
            black_box(&oq);
        })
    });
    g.bench_function(BenchmarkId::new("cpu", n), |bn| {
        bn.iter(|| c64::compose_each(&a, &b, &mut oq).unwrap())
    });
    g.finish();
    let mut g = group_f64(c, "quat_to_matrix", n);
    copy_series(&mut g, n, n * (32 + 72));
    g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
        bn.iter(|| {
            om.par_iter_mut()
                .zip(&a)
                .for_each(|(o, q)| *o = DMat3::from_quat(*q));
            black_box(&om);
        })
    });
    g.bench_function(BenchmarkId::new("cpu", n), |bn| {
        bn.iter(|| c64::quat_to_matrix(&a, &mut om).unwrap())
    });
    g.finish();
    let mut g = group_f64(c, "euler_to_quat", n);
    g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
        bn.iter(|| {
            oq.par_iter_mut()
                .zip(&angles)
                .for_each(|(o, e)| *o = DQuat::from_euler(EulerRot::ZYX, e.x, e.y, e.z));
            black_box(&oq);
        })
    });
    g.bench_function(BenchmarkId::new("cpu", n), |bn| {
        bn.iter(|| c64::euler_to_quat(&angles, zyx, AngleUnit::Radians, &mut oq).unwrap())
    });
    g.finish();
    let mut g = group_f64(c, "quat_to_euler", n);
    g.bench_function(BenchmarkId::new("cpu_peer", n), |bn| {
        bn.iter(|| {
            ov.par_iter_mut().zip(&a).for_each(|(o, q)| {
                let (z, y, x) = q.to_euler(EulerRot::ZYX);
                *o = DVec3::new(z, y, x);
            });
            black_box(&ov);
        })
    });
    g.bench_function(BenchmarkId::new("cpu", n), |bn| {
        bn.iter(|| c64::quat_to_euler(&a, zyx, AngleUnit::Radians, &mut ov, None).unwrap())
    });
    g.finish();
    // A wrong fast answer is not a result: the engine against glam, once per size.
    c64::quat_to_euler(&a, zyx, AngleUnit::Radians, &mut ov, None).unwrap();
    for (q, v) in a.iter().zip(&ov) {
        let back = DQuat::from_euler(EulerRot::ZYX, v.x, v.y, v.z);
        // The inputs are f32 rotations, unit only to f32's precision.
        assert!(back.dot(q.normalize()).abs() > 1.0 - 1e-12, "{q} -> {v}");
    }
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
