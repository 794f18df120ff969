//! The GPU engine against the f64 CPU reference, on every adapter found (lavapipe through Vulkan,
//! llvmpipe through GL, a real GPU where there is one), with the error bound written in each test.
//!
//! Without an adapter each test prints SKIPPED and passes, unless QUATFLUX_REQUIRE_GPU=1 (CI),
//! where it fails; QUATFLUX_REQUIRE_BACKENDS=vulkan,gl also fails when one of those is missing.
//! Output buffers are poisoned (NaN) before every dispatch, so an unwritten element fails.

#[path = "../common/mod.rs"]
mod common;
mod conversions;
mod elementwise;
mod engine;
mod f32_accuracy;
mod filter;
mod groups;
mod groups_edges;
mod imu;
mod imu_many_steps;
mod operations;
mod precision;
mod records;
mod scan;
mod shaders;
mod steps;
mod transfers;
mod vqf;
mod vqf_scenarios;

use std::sync::OnceLock;

use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::gpu::{Gpu, GpuOptions};

/// Rows per chunk of the small-chunk contexts, so that tests cross chunk boundaries cheaply.
const SMALL_CHUNK: usize = 1000;

/// Writes past the test harness's output capture, so the adapter list and a SKIPPED notice show
/// even when the tests pass.
fn say(msg: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{msg}");
}

struct Device {
    /// Chunks as large as the adapter allows.
    full: Gpu,
    /// Chunks of SMALL_CHUNK rows.
    small: Gpu,
}

fn devices() -> &'static [Device] {
    static DEVICES: OnceLock<Vec<Device>> = OnceLock::new();
    DEVICES.get_or_init(|| {
        let base = GpuOptions { poison_outputs: true, ..Default::default() };
        let mut found = Vec::new();
        for adapter in Gpu::adapters(&base) {
            let info = adapter.get_info();
            let full = Gpu::from_adapter(adapter, base.clone()).unwrap_or_else(|e| panic!("{}: {e}", info.name));
            let small_adapter = Gpu::adapters(&base).into_iter().find(|a| {
                let i = a.get_info();
                i.name == info.name && i.backend == info.backend
            });
            let small = Gpu::from_adapter(small_adapter.unwrap(), GpuOptions { chunk_rows: Some(SMALL_CHUNK), ..base.clone() }).unwrap();
            say(&format!("GPU tests run on: {}", full.adapter()));
            found.push(Device { full, small });
        }
        let required = std::env::var("QUATFLUX_REQUIRE_GPU").unwrap_or_default();
        let require = required == "1" || required.eq_ignore_ascii_case("discrete");
        // On a GPU machine: the vendor's adapter must be among those tested, not only lavapipe.
        if required.eq_ignore_ascii_case("discrete") {
            assert!(
                found.iter().any(|d| d.full.adapter().device_type != quatflux::gpu::wgpu::DeviceType::Cpu),
                "QUATFLUX_REQUIRE_GPU=discrete but every adapter found runs on the CPU: the vendor's Vulkan driver is missing or not visible"
            );
        }
        if found.is_empty() {
            assert!(!require, "QUATFLUX_REQUIRE_GPU=1 but no GPU adapter was found (apt-get install mesa-vulkan-drivers libvulkan1)");
            say("\n*** SKIPPED: no GPU adapter found; the GPU tests did not run (QUATFLUX_REQUIRE_GPU=1 fails instead) ***\n");
        }
        if let Ok(list) = std::env::var("QUATFLUX_REQUIRE_BACKENDS") {
            for want in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                assert!(
                    found.iter().any(|d| format!("{:?}", d.full.adapter().backend).eq_ignore_ascii_case(want)),
                    "QUATFLUX_REQUIRE_BACKENDS asks for {want}, but no such adapter was found"
                );
            }
        }
        found
    })
}

/// Sizes at the edges: empty, one, a workgroup ±1, a small chunk ±1 and several chunks.
const SIZES: &[usize] = &[
    0,
    1,
    255,
    256,
    257,
    SMALL_CHUNK - 1,
    SMALL_CHUNK,
    SMALL_CHUNK + 1,
    3 * SMALL_CHUNK + 7,
];

fn each_gpu(mut f: impl FnMut(&Gpu, usize)) {
    for d in devices() {
        for &n in SIZES {
            f(&d.small, n);
        }
        f(&d.full, 5000);
    }
}

fn f32q(q: &[DQuat]) -> Vec<Quat> {
    q.iter().map(|q| q.as_quat()).collect()
}

fn f32v(v: &[DVec3]) -> Vec<Vec3> {
    v.iter().map(|v| v.as_vec3()).collect()
}

fn poison_vec3(n: usize) -> Vec<Vec3> {
    vec![Vec3::NAN; n]
}

fn poison_quat(n: usize) -> Vec<Quat> {
    vec![Quat::from_xyzw(f32::NAN, f32::NAN, f32::NAN, f32::NAN); n]
}

/// Rotated vectors: within 2e-6 of the f64 reference, relative to |v|. Derived for any
/// conformant driver: 2/|q|² within 6u (div_c), the cross products' and sums' roundings about
/// 12u of |v|, the f32 inputs 5u: about 1.4e-6·|v| (u = 2^-24; the matrix path of rotate_all
/// less).
fn check_vectors(gpu: &Gpu, got: &[Vec3], want: &[DVec3], scale: &[DVec3], what: &str) {
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let err = (g.as_dvec3() - *w).length();
        assert!(
            err <= 2e-6 * scale[i].length().max(1e-3),
            "{} {what} row {i}: {g} vs {w}",
            gpu.adapter()
        );
    }
}

/// Quaternions up to sign, within `tol` per component.
fn check_quats(gpu: &Gpu, got: &[Quat], want: &[DQuat], tol: f64, what: &str) {
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let err = common::quat_diff_up_to_sign(g.as_dquat(), *w);
        assert!(
            err <= tol,
            "{} {what} row {i}: {g} vs {w} ({err:e})",
            gpu.adapter()
        );
    }
}

/// Smooth increments: a rate that wanders up to a few rad/s, at dt = 5 ms.
fn smooth_rates(n: usize, seed: u64) -> Vec<DVec3> {
    let phase = (seed % 7) as f64;
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.005;
            DVec3::new(
                3.0 * (0.7 * t + phase).sin(),
                2.0 * (1.3 * t).cos(),
                4.0 * (0.4 * t + 1.0).sin(),
            )
        })
        .collect()
}
