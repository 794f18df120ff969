//! Accuracy of orientation integration against an f64 sequential reference: the largest angle
//! error over a smooth gyro signal (up to 5 rad/s, dt = 5 ms) for the GPU f32 scan, the CPU f32
//! sequential loop, the CPU f32 parallel scan and the CPU f64 parallel scan, beside what f32
//! data allows (the f64 chain of the f32-rounded rates and dt, rounded to f32).
//! Usage: cargo run --release --example scan_accuracy [N ...]   (default 1,000,000 and 10,000,000)

use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Frame;
use quatflux::cpu::{f32 as c32, f64 as c64};

/// The rotation angle between two orientations, by atan2 (acos of a dot product cannot resolve
/// angles below about 1e-8 rad).
fn angle(a: DQuat, b: DQuat) -> f64 {
    let d = a.conjugate() * b;
    2.0 * DVec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
}

fn worst(got: impl Iterator<Item = DQuat>, want: &[DQuat]) -> f64 {
    got.zip(want)
        .map(|(g, w)| angle(g.normalize(), *w))
        .fold(0.0, f64::max)
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![1_000_000, 10_000_000]
    } else {
        sizes
    };
    let gpu = quatflux::gpu::Gpu::new(Default::default()).ok();
    match &gpu {
        Some(g) => println!("GPU: {}", g.adapter()),
        None => println!("GPU: none (GPU column skipped)"),
    }
    let dt = 0.005;
    for n in sizes {
        let w: Vec<DVec3> = (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                DVec3::new(
                    3.0 * (0.7 * t).sin(),
                    2.5 * (1.3 * t + 0.5).cos(),
                    3.0 * (0.23 * t + 1.0).sin(),
                )
            })
            .collect();
        let peak = w.iter().map(|v| v.length()).fold(0.0, f64::max);
        let mut dq = vec![DQuat::IDENTITY; n];
        c64::gyro_to_delta(&w, dt, &mut dq).unwrap();
        let mut reference = vec![DQuat::IDENTITY; n];
        c64::prefix_product_sequential(&dq, DQuat::IDENTITY, Frame::Body, &mut reference).unwrap();
        let mut f64_scan = vec![DQuat::IDENTITY; n];
        c64::prefix_product(&dq, DQuat::IDENTITY, Frame::Body, &mut f64_scan).unwrap();
        let w32: Vec<Vec3> = w.iter().map(|v| v.as_vec3()).collect();
        let w_up: Vec<DVec3> = w32.iter().map(|v| v.as_dvec3()).collect();
        let mut limit = vec![DQuat::IDENTITY; n];
        c64::integrate_gyro(
            &w_up,
            dt as f32 as f64,
            DQuat::IDENTITY,
            Frame::Body,
            &mut limit,
        )
        .unwrap();
        let mut dq32 = vec![Quat::IDENTITY; n];
        c32::gyro_to_delta(&w32, dt as f32, &mut dq32).unwrap();
        let mut seq32 = vec![Quat::IDENTITY; n];
        c32::prefix_product_sequential(&dq32, Quat::IDENTITY, Frame::Body, &mut seq32).unwrap();
        let mut scan32 = vec![Quat::IDENTITY; n];
        c32::prefix_product(&dq32, Quat::IDENTITY, Frame::Body, &mut scan32).unwrap();
        println!(
            "N = {n} (peak rate {peak:.2} rad/s, dt = {dt} s): largest angle error against the f64 sequential chain"
        );
        println!(
            "  CPU f64 parallel scan     {:.3e} rad",
            worst(f64_scan.iter().copied(), &reference)
        );
        println!(
            "  f64 on f32 inputs (limit) {:.3e} rad",
            worst(limit.iter().map(|q| q.as_quat().as_dquat()), &reference)
        );
        println!(
            "  CPU f32 sequential loop   {:.3e} rad",
            worst(seq32.iter().map(|q| q.as_dquat()), &reference)
        );
        println!(
            "  CPU f32 parallel scan     {:.3e} rad",
            worst(scan32.iter().map(|q| q.as_dquat()), &reference)
        );
        if let Some(g) = &gpu {
            let mut out = vec![Quat::IDENTITY; n];
            g.integrate_gyro(&w32, dt as f32, Quat::IDENTITY, Frame::Body, &mut out)
                .unwrap();
            let mut fused = vec![Quat::IDENTITY; n];
            c32::integrate_gyro(&w32, dt as f32, Quat::IDENTITY, Frame::Body, &mut fused).unwrap();
            println!(
                "  CPU f32 integrate_gyro    {:.3e} rad",
                worst(fused.iter().map(|q| q.as_dquat()), &reference)
            );
            println!(
                "  GPU f32 scan (rates in)   {:.3e} rad",
                worst(out.iter().map(|q| q.as_dquat()), &reference)
            );
        }
    }
}
