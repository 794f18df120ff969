//! Host copies into mapped staging and out of mapped readback on one thread against split over
//! the rayon threads, by size: how `gpu/host_copy.rs` chose the size above which it splits.
//!
//! `cargo run --release --example host_copy_speed` (one GPU, the default adapter; set
//! `WGPU_BACKEND=vulkan` for lavapipe). Prints GB/s (bytes counted once), median of 5 runs.

use quatflux::gpu::{Gpu, GpuOptions};

fn main() -> quatflux::Result<()> {
    let gpu = Gpu::new(GpuOptions::default())?;
    let threads = rayon::current_num_threads();
    println!("{}; {threads} rayon threads", gpu.adapter());
    println!(
        "{:>10} {:>14} {:>14} {:>14} {:>14}",
        "bytes", "in, 1 thread", "in, split", "out, 1 thread", "out, split"
    );
    for kib in [64u64, 256, 512, 1024, 2048, 4096, 32 << 10] {
        let bytes = kib << 10;
        let reps = (((256u64 << 20) / bytes) as u32).clamp(4, 400);
        let median = |pieces: usize| -> quatflux::Result<(f64, f64)> {
            let mut runs = Vec::new();
            for _ in 0..5 {
                let (i, o) = gpu.measure_host_copies(bytes, reps, pieces)?;
                runs.push((i.gb_per_s(), o.gb_per_s()));
            }
            let mut i: Vec<f64> = runs.iter().map(|r| r.0).collect();
            let mut o: Vec<f64> = runs.iter().map(|r| r.1).collect();
            i.sort_by(f64::total_cmp);
            o.sort_by(f64::total_cmp);
            Ok((i[2], o[2]))
        };
        let (one, split) = (median(1)?, median(threads)?);
        println!(
            "{:>10} {:>14.2} {:>14.2} {:>14.2} {:>14.2}",
            bytes, one.0, split.0, one.1, split.1
        );
    }
    Ok(())
}
