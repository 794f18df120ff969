//! The per-recording GPU driver's speed (`gpu/records.rs`): the Madgwick filter and the batched
//! IMU pipeline on 10² recordings of 10⁴ samples, 10⁴ of 10² and 10⁶ of 64 (the filter only:
//! the IMU tracks of 10⁶ recordings would need ~5 GB), end to end, best of a few runs.
//!
//! `cargo run --release --example records_speed` (one GPU, the default adapter; set
//! `WGPU_BACKEND=vulkan` for lavapipe).

use std::time::{Duration, Instant};

use glam::{Quat, Vec3};
use quatflux::filter::{Batch, FilterConfig, FilterKind, FilterState};
use quatflux::imu::{EarthFrame, ImuConfig, Orientation, Recording};

/// Readings of a slowly turning sensor, deterministic and not constant.
fn inputs(total: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    let wiggle = |i: usize, k: f32| ((i as f32) * k).sin();
    let g = (0..total)
        .map(|i| Vec3::new(0.1, -0.05, 0.2) + 0.01 * wiggle(i, 0.37) * Vec3::ONE)
        .collect();
    let a = (0..total)
        .map(|i| Vec3::new(0.0, 0.0, 9.8) + 0.05 * wiggle(i, 0.11) * Vec3::X)
        .collect();
    let m = (0..total)
        .map(|i| Vec3::new(0.0, 22.0, -42.0) + 0.5 * wiggle(i, 0.23) * Vec3::Y)
        .collect();
    (g, a, m)
}

fn best(runs: usize, mut f: impl FnMut()) -> Duration {
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .expect("one run")
}

fn main() {
    let gpu = quatflux::gpu::Gpu::new(Default::default()).expect("a GPU adapter");
    println!("adapter: {}", gpu.adapter().name);
    println!("| kernel | recordings × samples | best (ms) | Msamples/s |");
    println!("|---|---|---:|---:|");
    for (recordings, samples, runs, imu) in [
        (100, 10_000, 3, true),
        (10_000, 100, 3, true),
        (1_000_000, 64, 2, false),
    ] {
        let total = recordings * samples;
        let (g, a, m) = inputs(total);
        let offsets: Vec<usize> = (0..=recordings).map(|r| r * samples).collect();
        let batch = Batch {
            offsets: &offsets,
            gyro: &g,
            accel: &a,
            mag: Some(&m),
        };
        let cfg = FilterConfig::new(FilterKind::MADGWICK, 0.01, EarthFrame::Enu);
        let mut out = vec![Quat::IDENTITY; total];
        let fresh = || vec![FilterState::<Quat, Vec3>::new(Quat::IDENTITY); recordings];
        gpu.filter(&cfg, &batch, &mut fresh(), &mut out)
            .expect("filter");
        let t = best(runs, || {
            gpu.filter(&cfg, &batch, &mut fresh(), &mut out)
                .expect("filter")
        });
        let label = format!("{recordings} × {samples}");
        let rate = total as f64 / t.as_secs_f64() / 1e6;
        println!(
            "| filter | {label} | {:.1} | {rate:.1} |",
            t.as_secs_f64() * 1e3
        );
        // A checksum, so that a change of results between runs of this program shows.
        let sum: f64 = out.iter().map(|q| (q.x + q.y + q.z) as f64).sum();
        eprintln!("filter {label}: checksum {sum:.6}");
        if imu {
            let config = ImuConfig {
                dt: 0.01,
                ..ImuConfig::default()
            };
            let recs: Vec<Recording<'_>> = offsets
                .windows(2)
                .map(|w| {
                    let mut r =
                        Recording::new(Orientation::Gyro, &g[w[0]..w[1]], &a[w[0]..w[1]], config);
                    r.mag = Some(&m[w[0]..w[1]]);
                    r
                })
                .collect();
            let mut tracks = gpu.imu_many(&recs).expect("imu_many");
            let t = best(runs, || tracks = gpu.imu_many(&recs).expect("imu_many"));
            let rate = total as f64 / t.as_secs_f64() / 1e6;
            println!(
                "| imu_many | {label} | {:.1} | {rate:.1} |",
                t.as_secs_f64() * 1e3
            );
            let sum: f64 = tracks
                .iter()
                .flat_map(|t| &t.position)
                .map(|p| p.x as f64 + p.y as f64 + p.z as f64)
                .sum();
            eprintln!("imu_many {label}: checksum {sum:.6}");
        }
    }
}
