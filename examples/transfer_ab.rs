//! The elementwise driver's transfers before and after, in one process and alternating, so a
//! shared machine's load falls on both alike: "two sets, one thread" (two chunks in flight, the
//! host copies on the calling thread: the driver before) against "three sets, split" (three
//! chunks in flight, the host copies over the rayon threads), end to end for `rotate_each` and
//! `compose_each`, and the streamed transfer ceiling in both modes beside the single-thread one.
//!
//! `cargo run --release --example transfer_ab [N] [ROUNDS]` (N = 10,000,000 rows, 7 rounds; one
//! GPU, the default adapter; `WGPU_BACKEND=vulkan` for lavapipe). Prints the median and range of
//! each series, milliseconds (GB/s for the ceilings).

use std::time::Instant;

use glam::{Quat, Vec3};
use quatflux::gpu::{Gpu, GpuOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(Ok(10_000_000), |a| a.parse())?;
    let rounds: usize = args.next().map_or(Ok(7), |a| a.parse())?;
    let gpu = Gpu::new(GpuOptions::default())?;
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    println!(
        "{}; N = {n}, {rounds} rounds; rayon threads {}",
        gpu.adapter(),
        rayon::current_num_threads()
    );
    let q: Vec<Quat> = (0..n)
        .map(|i| {
            let t = i as f32 * 1e-3;
            Quat::from_xyzw(t.sin(), t.cos(), 0.3, 0.7).normalize()
        })
        .collect();
    let b: Vec<Quat> = q.iter().rev().copied().collect();
    let v: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(1.0, i as f32 * 1e-6, -2.0))
        .collect();
    let mut rotated = vec![Vec3::ZERO; n];
    let mut composed = vec![Quat::IDENTITY; n];
    // (name, samples) per series; each round runs every series once, old mode then new.
    let mut series: Vec<(String, Vec<f64>)> = Vec::new();
    let mut record = |name: String, x: f64| match series.iter_mut().find(|s| s.0 == name) {
        Some(s) => s.1.push(x),
        None => series.push((name, vec![x])),
    };
    let ms = |f: &mut dyn FnMut() -> quatflux::Result<()>| -> quatflux::Result<f64> {
        let t = Instant::now();
        f()?;
        Ok(t.elapsed().as_secs_f64() * 1e3)
    };
    for round in 0..=rounds {
        for (mode, depth, split) in [
            ("two sets, one thread", 2, false),
            ("three sets, split", 3, true),
        ] {
            gpu.set_chunks_in_flight(depth);
            let run = |f: &mut (dyn FnMut() -> quatflux::Result<f64> + Send)| {
                if split {
                    f()
                } else {
                    one_thread.install(&mut *f)
                }
            };
            let r = run(&mut || ms(&mut || gpu.rotate_each(&q, &v, &mut rotated)))?;
            let c = run(&mut || ms(&mut || gpu.compose_each(&q, &b, &mut composed)))?;
            let t = run(&mut || Ok(gpu.measure_transfer_streamed(256 << 20, 1)?.gb_per_s()))?;
            if round > 0 {
                // Round 0 warms up (first use of the pools and of the pages).
                record(format!("rotate_each, {mode} (ms)"), r);
                record(format!("compose_each, {mode} (ms)"), c);
                record(format!("streamed transfer, {mode} (GB/s)"), t);
            }
        }
        if round > 0 {
            record(
                "single-thread transfer, fresh staging (GB/s)".into(),
                gpu.measure_transfer(64 << 20, 1)?.gb_per_s(),
            );
        }
    }
    for (name, mut xs) in series {
        xs.sort_by(f64::total_cmp);
        println!(
            "{name:<52} median {:>8.2}  range {:.2}–{:.2}",
            xs[xs.len() / 2],
            xs[0],
            xs[xs.len() - 1]
        );
    }
    Ok(())
}
