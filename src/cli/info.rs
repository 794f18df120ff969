//! `quatflux info`: the engines this build has and the machine they run on.

/// Runs `quatflux info`: prints the engines and adapters.
pub fn info() {
    println!("quatflux {}", env!("CARGO_PKG_VERSION"));
    println!(
        "CPU engine: f32 and f64, {} threads (rayon; RAYON_NUM_THREADS overrides)",
        rayon::current_num_threads()
    );
    #[cfg(target_arch = "x86_64")]
    println!("f32 rotate_each kernel: SSE2");
    let options = quatflux::gpu::GpuOptions::default();
    let adapters = quatflux::gpu::Gpu::adapters(&options);
    if adapters.is_empty() {
        println!(
            "GPU adapters: none (apt-get install mesa-vulkan-drivers libvulkan1 for Mesa's software Vulkan)"
        );
    }
    for a in &adapters {
        let i = a.get_info();
        println!(
            "GPU adapter: {} ({:?}, {})",
            i.name,
            i.backend,
            quatflux::gpu::device_kind(i.device_type)
        );
    }
    match quatflux::gpu::Gpu::new(options) {
        Ok(gpu) => {
            let r = gpu.adapter();
            println!("chosen (high performance; WGPU_BACKEND / WGPU_ADAPTER_NAME override): {r}");
            println!(
                "  max storage binding {} MiB, {} workgroups per dimension, timestamp queries: {}",
                r.max_binding >> 20,
                r.max_workgroups,
                if r.timestamps { "yes" } else { "no" }
            );
        }
        Err(e) => println!("chosen: none ({e})"),
    }
}
