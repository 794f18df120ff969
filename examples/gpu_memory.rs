//! Measures the host memory the GPU engine uses beyond the caller's slices: peak resident set
//! (VmHWM) after the inputs and output exist, then after `Gpu::rotate_each` over them.
//! Usage: cargo run --release --example gpu_memory [N]   (Linux; default N = 20,000,000)

use glam::{Quat, Vec3};

fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kib: f64 = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|x| x.parse().ok())
        .unwrap_or(f64::NAN);
    kib / 1024.0
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000_000);
    let gpu = quatflux::gpu::Gpu::new(Default::default()).expect("a GPU adapter");
    // Warm the context (pipelines, pooled buffers) on a small call first.
    let mut small = vec![Vec3::ZERO; 1024];
    gpu.rotate_each(
        &vec![Quat::IDENTITY; 1024],
        &vec![Vec3::X; 1024],
        &mut small,
    )
    .unwrap();
    let q: Vec<Quat> = (0..n)
        .map(|i| Quat::from_rotation_z(i as f32 * 1e-3))
        .collect();
    let v = vec![Vec3::X; n];
    let mut out = vec![Vec3::ZERO; n];
    out.iter_mut().for_each(|o| *o = Vec3::NAN); // touch every page of the output
    let before = peak_rss_mib();
    gpu.rotate_each(&q, &v, &mut out).unwrap();
    let after = peak_rss_mib();
    let slices = (n * (16 + 12 + 12)) as f64 / (1 << 20) as f64;
    println!("adapter: {}", gpu.adapter());
    println!(
        "N = {n}: caller's slices {slices:.0} MiB; peak RSS {before:.0} MiB before the call, {after:.0} MiB after: {:.0} MiB more",
        after - before
    );
}
