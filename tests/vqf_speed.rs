//! The speed of VQF's batched CPU path (f32, 9D, rayon across recordings): R recordings of
//! N samples, streamed in chunks of C samples per recording with the states carried, inputs
//! resident in memory (the filter's time only, no I/O). Ignored: run it in release, alone on
//! the machine:
//!
//! `CARGO_PROFILE_RELEASE_DEBUG=0 cargo test --release --test vqf_speed -- --ignored --nocapture`
//!
//! `QUATFLUX_VQF_SPEED=R,N,C` sets the sizes (default 10000,10000,500: 10⁸ samples, 5·10⁶ per
//! call, about 0.3 GB of buffers).

use glam::{Quat, Vec3};
use quatflux::filter::Batch;
use quatflux::filter::vqf::{VqfConfig, VqfParams, f32 as v32};
use quatflux::imu::EarthFrame;

#[test]
#[ignore = "a timing: run in release, alone (see the file's docs)"]
fn vqf_batched_cpu_speed() {
    let sizes: Vec<usize> = std::env::var("QUATFLUX_VQF_SPEED")
        .unwrap_or_else(|_| "10000,10000,500".into())
        .split(',')
        .map(|v| v.trim().parse().expect("R,N,C"))
        .collect();
    let (recordings, samples, chunk) = (sizes[0], sizes[1], sizes[2].min(sizes[1]));
    let cfg = VqfConfig::new(VqfParams::default(), 0.01, EarthFrame::Enu);
    // One chunk of a turning, tilted sensor per recording (each recording its own phase), reused
    // for every chunk: the filter does the same work as on fresh data.
    let n = recordings * chunk;
    let (mut gyro, mut accel, mut mag) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for r in 0..recordings {
        let phase = r as f32 * 0.37;
        for k in 0..chunk {
            let t = k as f32 * 0.01 + phase;
            let q = Quat::from_euler(glam::EulerRot::ZYX, 0.3 * t, 0.2 * t.sin(), 0.1 * t.cos());
            gyro.push(Vec3::new(0.1 * t.cos(), 0.2 * t.sin(), 0.3) + Vec3::splat(0.005));
            accel.push(q.conjugate() * Vec3::new(0.0, 0.0, 9.81));
            mag.push(q.conjugate() * Vec3::new(0.0, 22.0, -42.0));
        }
    }
    let offsets: Vec<usize> = (0..=recordings).map(|r| r * chunk).collect();
    let mut states = vec![v32::VqfState::new(&cfg); recordings];
    let mut out = vec![Quat::IDENTITY; n];
    let batch = Batch {
        offsets: &offsets,
        gyro: &gyro,
        accel: &accel,
        mag: Some(&mag),
    };
    let calls = samples / chunk;
    let start = std::time::Instant::now();
    for _ in 0..calls {
        v32::run(&cfg, &batch, &mut states, &mut out, None).unwrap();
    }
    let secs = start.elapsed().as_secs_f64();
    let total = (calls * n) as f64;
    println!(
        "VQF f32 9D, CPU ({} threads): {recordings} recordings × {} samples in {secs:.2} s = {:.2} M samples/s",
        rayon::current_num_threads(),
        calls * chunk,
        total / secs / 1e6
    );
    assert!(out.iter().all(|q| q.is_finite()));
}
