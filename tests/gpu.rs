//! The GPU engine against the f64 CPU reference, on every adapter found (lavapipe through Vulkan,
//! llvmpipe through GL, a real GPU where there is one), with the error bound written in each test.
//!
//! Without an adapter each test prints SKIPPED and passes, unless QUATFLUX_REQUIRE_GPU=1 (CI),
//! where it fails; QUATFLUX_REQUIRE_BACKENDS=vulkan,gl also fails when one of those is missing.
//! Output buffers are poisoned (NaN) before every dispatch, so an unwritten element fails.

mod common;

use std::sync::OnceLock;

use common::{angle_between, gaussian_dvec3s, rng, uniform_dquats};
use glam::{DQuat, DVec3, Mat3, Quat, Vec3, Vec4};
use quatflux::cpu::f64 as c64;
use quatflux::gpu::{Gpu, GpuOptions, Kernel};
use quatflux::{AngleUnit, Error, EulerSeq};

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
        let require = std::env::var("QUATFLUX_REQUIRE_GPU").is_ok_and(|v| v == "1");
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

/// Rotated vectors: within 2e-6 of the f64 reference, relative to |v| (f32 rounding of ~20 ops).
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

#[test]
fn every_kernel_is_valid_wgsl_for_naga() {
    // Needs no adapter: parse and validate every module as wgpu will see it.
    for &kernel in Kernel::ALL {
        let source = kernel.module_source();
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}: {}", kernel.file(), e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {e:?}", kernel.file()));
    }
    assert!(Kernel::ALL.len() >= 13);
}

#[test]
fn rotate_each_and_inverse_match_the_f64_reference() {
    each_gpu(|gpu, n| {
        let q = uniform_dquats(n as u64, n);
        let v: Vec<DVec3> = gaussian_dvec3s(n as u64 + 1, n)
            .iter()
            .map(|v| *v * 10.0)
            .collect();
        let mut want = vec![DVec3::ZERO; n];
        c64::rotate_each(&q, &v, &mut want).unwrap();
        let mut got = poison_vec3(n);
        gpu.rotate_each(&f32q(&q), &f32v(&v), &mut got).unwrap();
        check_vectors(gpu, &got, &want, &v, &format!("rotate_each n={n}"));
        let mut back = poison_vec3(n);
        gpu.rotate_each_inverse(&f32q(&q), &f32v(&want), &mut back)
            .unwrap();
        check_vectors(gpu, &back, &v, &v, &format!("rotate_each_inverse n={n}"));
        // The change of basis is the same pair of kernels.
        let mut fixed = poison_vec3(n);
        gpu.to_fixed_basis(&f32q(&q), &f32v(&v), &mut fixed)
            .unwrap();
        check_vectors(gpu, &fixed, &want, &v, "to_fixed_basis");
    });
}

#[test]
fn rotate_all_and_inverse_match_the_f64_reference() {
    each_gpu(|gpu, n| {
        let q = uniform_dquats(7, 1)[0] * 2.5; // non-unit: the rotation of q/|q|
        let v = gaussian_dvec3s(n as u64, n);
        let mut want = vec![DVec3::ZERO; n];
        c64::rotate_all(q, &v, &mut want).unwrap();
        let mut got = poison_vec3(n);
        gpu.rotate_all(q.as_quat(), &f32v(&v), &mut got).unwrap();
        check_vectors(gpu, &got, &want, &v, &format!("rotate_all n={n}"));
        let mut back = poison_vec3(n);
        gpu.rotate_all_inverse(q.as_quat(), &f32v(&want), &mut back)
            .unwrap();
        check_vectors(gpu, &back, &v, &v, &format!("rotate_all_inverse n={n}"));
    });
}

#[test]
fn products_and_increments_match_the_f64_reference() {
    each_gpu(|gpu, n| {
        let a = uniform_dquats(n as u64, n);
        let b = uniform_dquats(n as u64 + 9, n);
        let mut want = vec![DQuat::IDENTITY; n];
        c64::compose_each(&a, &b, &mut want).unwrap();
        let mut got = poison_quat(n);
        gpu.compose_each(&f32q(&a), &f32q(&b), &mut got).unwrap();
        // A product of unit quaternions: components within 1e-6 (f32 rounding of 4 products).
        check_quats(gpu, &got, &want, 1e-6, "compose_each");
        // chain: rows of 3.
        let k = 3;
        let c = uniform_dquats(n as u64 + 5, n * k);
        let mut want = vec![DQuat::IDENTITY; n];
        c64::chain(&c, k, &mut want).unwrap();
        let mut got = poison_quat(n);
        gpu.chain(&f32q(&c), k, &mut got).unwrap();
        check_quats(gpu, &got, &want, 2e-6, "chain");
        // gyro_to_delta: rates up to ~10 rad/s, dt = 5 ms.
        let w: Vec<DVec3> = gaussian_dvec3s(n as u64 + 3, n)
            .iter()
            .map(|v| *v * 5.0)
            .collect();
        let mut want = vec![DQuat::IDENTITY; n];
        c64::gyro_to_delta(&w, 0.005, &mut want).unwrap();
        let mut got = poison_quat(n);
        gpu.gyro_to_delta(&f32v(&w), 0.005, &mut got).unwrap();
        check_quats(gpu, &got, &want, 1e-7, "gyro_to_delta");
        // normalize, with the largest correction reported.
        let scaled: Vec<DQuat> = a
            .iter()
            .enumerate()
            .map(|(i, q)| *q * (1.0 + (i % 5) as f64 * 0.1))
            .collect();
        let mut got = poison_quat(n);
        let worst = gpu.normalize(&f32q(&scaled), &mut got).unwrap();
        check_quats(gpu, &got, &a, 2e-7, "normalize");
        let expected = if n == 0 {
            0.0
        } else {
            [0.0, 0.1, 0.2, 0.3, 0.4][..n.min(5)]
                .iter()
                .cloned()
                .fold(0.0, f64::max)
        };
        assert!(
            (worst as f64 - expected).abs() < 1e-6,
            "{} normalize worst {worst} vs {expected}",
            gpu.adapter()
        );
    });
}

/// Bound (rad) on a rotation recovered through the GPU's transcendental functions: WGSL lets
/// atan2, sin and cos be off by thousands of ulps (llvmpipe measured up to 4.6e-6 rad here).
const TRIG_TOL: f64 = 2e-5;

#[test]
fn conversions_match_the_f64_reference() {
    each_gpu(|gpu, n| {
        let q = uniform_dquats(n as u64 + 11, n);
        let q32 = f32q(&q);
        // Matrices: entries within 1e-6.
        let mut m = vec![Mat3::from_cols_array(&[f32::NAN; 9]); n];
        gpu.quat_to_matrix(&q32, &mut m).unwrap();
        let mut want = vec![glam::DMat3::IDENTITY; n];
        c64::quat_to_matrix(&q, &mut want).unwrap();
        for i in 0..n {
            assert!(
                m[i].as_dmat3().abs_diff_eq(want[i], 1e-6),
                "{} quat_to_matrix row {i}",
                gpu.adapter()
            );
        }
        // Rotation vectors and back, in degrees: the same rotation within TRIG_TOL.
        let mut rv = poison_vec3(n);
        gpu.quat_to_rotvec(&q32, AngleUnit::Degrees, &mut rv)
            .unwrap();
        let mut want_rv = vec![DVec3::ZERO; n];
        c64::quat_to_rotvec(&q, AngleUnit::Degrees, &mut want_rv).unwrap();
        for i in 0..n {
            // Near a half turn the rotation vector's sign is ill-conditioned: compare as rotations there.
            let d = (rv[i].as_dvec3() - want_rv[i]).length();
            let mut a = [DQuat::IDENTITY];
            c64::rotvec_to_quat(&[rv[i].as_dvec3()], AngleUnit::Degrees, &mut a).unwrap();
            assert!(
                d <= 1e-4 || angle_between(a[0], q[i]) <= TRIG_TOL,
                "{} quat_to_rotvec row {i}: {} vs {} (q {}), angle err {:e}",
                gpu.adapter(),
                rv[i],
                want_rv[i],
                q[i],
                angle_between(a[0], q[i])
            );
        }
        let mut back = poison_quat(n);
        gpu.rotvec_to_quat(&rv, AngleUnit::Degrees, &mut back)
            .unwrap();
        for i in 0..n {
            assert!(
                angle_between(back[i].as_dquat(), q[i]) <= TRIG_TOL,
                "{} rotvec_to_quat row {i}",
                gpu.adapter()
            );
        }
        // Axis–angle and back.
        let mut aa = vec![Vec4::NAN; n];
        gpu.quat_to_axis_angle(&q32, AngleUnit::Radians, &mut aa)
            .unwrap();
        let mut back = poison_quat(n);
        gpu.axis_angle_to_quat(&aa, AngleUnit::Radians, &mut back)
            .unwrap();
        for i in 0..n {
            assert!((0.0..=std::f32::consts::PI + 1e-6).contains(&aa[i].w));
            assert!(
                angle_between(back[i].as_dquat(), q[i]) <= TRIG_TOL,
                "{} axis-angle row {i}",
                gpu.adapter()
            );
        }
    });
}

#[test]
fn euler_angles_match_the_f64_reference_in_all_24_sequences() {
    for d in devices() {
        for (s, seq) in EulerSeq::all().into_iter().enumerate() {
            for n in [0, 1, 257, 2 * SMALL_CHUNK + 3] {
                let gpu = &d.small;
                let q = uniform_dquats((s * 31 + n) as u64, n);
                let mut want = vec![DVec3::ZERO; n];
                let mut want_locked = vec![false; n];
                c64::quat_to_euler(
                    &q,
                    seq,
                    AngleUnit::Radians,
                    &mut want,
                    Some(&mut want_locked),
                )
                .unwrap();
                let mut got = poison_vec3(n);
                let mut locked = vec![true; n];
                let count = gpu
                    .quat_to_euler(
                        &f32q(&q),
                        seq,
                        AngleUnit::Radians,
                        &mut got,
                        Some(&mut locked),
                    )
                    .unwrap();
                assert_eq!(count, locked.iter().filter(|l| **l).count());
                for i in 0..n {
                    let middle = want[i].y;
                    let margin = if seq.is_proper_euler() {
                        middle.min(std::f64::consts::PI - middle)
                    } else {
                        std::f64::consts::FRAC_PI_2 - middle.abs()
                    };
                    if margin < 1e-2 {
                        continue; // near gimbal lock the split of first and third is ill-conditioned in f32
                    }
                    assert!(!locked[i]);
                    for k in 0..3 {
                        let diff = (got[i][k] as f64 - want[i][k]).abs();
                        let diff = diff.min((diff - 2.0 * std::f64::consts::PI).abs());
                        assert!(
                            diff <= 5e-5 / margin.min(1.0),
                            "{} {seq} row {i} angle {k}: {} vs {}",
                            gpu.adapter(),
                            got[i][k],
                            want[i][k]
                        );
                    }
                }
                // And back: the same rotation within TRIG_TOL.
                let mut back = poison_quat(n);
                gpu.euler_to_quat(&got, seq, AngleUnit::Radians, &mut back)
                    .unwrap();
                for i in 0..n {
                    assert!(
                        angle_between(back[i].as_dquat(), q[i]) <= TRIG_TOL,
                        "{} {seq} euler_to_quat row {i}: angles {} (f64 {}), err {:e}",
                        gpu.adapter(),
                        got[i],
                        want[i],
                        angle_between(back[i].as_dquat(), q[i])
                    );
                }
            }
        }
        // Gimbal lock is flagged on the GPU too: pitch exactly 90° in ZYX.
        let zyx: EulerSeq = "ZYX".parse().unwrap();
        let mut q = [Quat::IDENTITY; 2];
        d.full
            .euler_to_quat(
                &[
                    Vec3::new(0.4, std::f32::consts::FRAC_PI_2, -0.3),
                    Vec3::new(0.1, 0.2, 0.3),
                ],
                zyx,
                AngleUnit::Radians,
                &mut q,
            )
            .unwrap();
        let mut e = [Vec3::NAN; 2];
        let mut l = [false; 2];
        assert_eq!(
            d.full
                .quat_to_euler(&q, zyx, AngleUnit::Radians, &mut e, Some(&mut l))
                .unwrap(),
            1
        );
        assert_eq!(l, [true, false]);
        assert_eq!(e[0].z, 0.0);
    }
}

#[test]
fn bad_rows_are_the_cpu_engines_errors() {
    for d in devices() {
        for gpu in [&d.small, &d.full] {
            let n = 2500;
            let mut q = f32q(&uniform_dquats(3, n));
            let v = vec![Vec3::X; n];
            q[2100] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
            q[1700] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
            let mut out = poison_vec3(n);
            assert_eq!(
                gpu.rotate_each(&q, &v, &mut out).unwrap_err(),
                Error::NonFinite {
                    field: "quats",
                    row: 1700
                }
            );
            let mut qo = poison_quat(n);
            assert_eq!(
                gpu.compose_each(&q, &q, &mut qo).unwrap_err(),
                Error::NonFinite {
                    field: "left",
                    row: 1700
                }
            );
            assert_eq!(
                gpu.normalize(&q, &mut qo).unwrap_err(),
                Error::NonFinite {
                    field: "quats",
                    row: 1700
                }
            );
            assert_eq!(
                gpu.chain(&q[..2500], 5, &mut qo[..500]).unwrap_err(),
                Error::NonFinite {
                    field: "quats",
                    row: 1700
                }
            );
            let mut w = vec![Vec3::ZERO; n];
            w[5] = Vec3::new(0.0, f32::INFINITY, 0.0);
            assert_eq!(
                gpu.gyro_to_delta(&w, 0.01, &mut qo).unwrap_err(),
                Error::NonFinite {
                    field: "gyro",
                    row: 5
                }
            );
            assert!(matches!(
                gpu.gyro_to_delta(&w, -1.0, &mut qo),
                Err(Error::InvalidParameter { name: "dt", .. })
            ));
            assert_eq!(
                gpu.rotate_each(&q[..3], &v[..2], &mut out[..2])
                    .unwrap_err()
                    .to_string(),
                "length mismatch: quats has 3 rows but vectors has 2"
            );
        }
    }
}

#[test]
fn an_input_whose_quaternions_exceed_one_128_mib_binding() {
    // 8.5 M quaternions = 136 MB: more than one storage binding on the Mesa adapters.
    let n = 8_500_000;
    for d in devices() {
        let mut r = rng(5);
        let q: Vec<DQuat> = (0..n).map(|_| common::uniform_dquat(&mut r)).collect();
        let v: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new((i % 17) as f64 - 8.0, 1.0, (i % 5) as f64))
            .collect();
        let mut want = vec![DVec3::ZERO; n];
        c64::rotate_each(&q, &v, &mut want).unwrap();
        let mut got = poison_vec3(n);
        d.full.rotate_each(&f32q(&q), &f32v(&v), &mut got).unwrap();
        check_vectors(&d.full, &got, &want, &v, "rotate_each 8.5M");
    }
}

#[test]
fn one_api_over_both_engines_and_a_clear_error_without_an_adapter() {
    use quatflux::{Backend, Engine};
    let none = GpuOptions {
        adapter_name: Some("no-such-adapter".into()),
        ..Default::default()
    };
    let err = Engine::with_options(Backend::Gpu, none.clone())
        .err()
        .expect("no adapter matches");
    assert!(matches!(err, Error::NoAdapter(_)));
    assert!(
        err.to_string()
            .contains("apt-get install mesa-vulkan-drivers"),
        "{err}"
    );
    // Auto falls back to the CPU engine.
    let auto = Engine::with_options(Backend::Auto, none).unwrap();
    assert!(auto.gpu().is_none() && auto.describe().starts_with("CPU"));
    let cpu = Engine::new(Backend::Cpu).unwrap();
    let q = f32q(&uniform_dquats(1, 300));
    let v = f32v(&gaussian_dvec3s(2, 300));
    let mut a = poison_vec3(300);
    cpu.rotate_each(&q, &v, &mut a).unwrap();
    for d in devices() {
        // The same call on the GPU, through the same API.
        let mut b = poison_vec3(300);
        let gpu = &d.full;
        gpu.rotate_each(&q, &v, &mut b).unwrap();
        for i in 0..300 {
            assert!(
                (a[i] - b[i]).length() <= 4e-6 * v[i].length().max(1.0),
                "{} row {i}",
                gpu.adapter()
            );
        }
    }
    // Auto takes a real GPU, and leaves a software adapter for the faster CPU engine.
    let real = devices()
        .iter()
        .any(|d| d.full.adapter().device_type != quatflux::gpu::wgpu::DeviceType::Cpu);
    let auto = Engine::new(Backend::Auto).unwrap();
    assert_eq!(auto.gpu().is_some(), real, "{}", auto.describe());
    if !devices().is_empty() {
        let forced = Engine::new(Backend::Gpu).unwrap();
        assert!(
            forced.describe().starts_with("GPU"),
            "{}",
            forced.describe()
        );
        let mut b = poison_vec3(300);
        forced.rotate_each(&q, &v, &mut b).unwrap();
        for i in 0..300 {
            assert!(
                (a[i] - b[i]).length() <= 4e-6 * v[i].length().max(1.0),
                "Engine on the GPU, row {i}"
            );
        }
    }
}

#[test]
fn matrices_to_quaternions_with_projection_and_errors() {
    each_gpu(|gpu, n| {
        let q = uniform_dquats(n as u64 + 21, n);
        let mut m: Vec<Mat3> = q
            .iter()
            .map(|q| glam::DMat3::from_quat(*q).as_mat3())
            .collect();
        // Every seventh matrix skewed off SO(3): projected on the CPU, and counted.
        let mut skewed = 0;
        for i in (3..n).step_by(7) {
            m[i] = Mat3::from_cols(
                m[i].x_axis * 1.02,
                m[i].y_axis + m[i].x_axis * 0.01,
                m[i].z_axis,
            );
            skewed += 1;
        }
        let mut got = poison_quat(n);
        let projected = gpu.matrix_to_quat(&m, &mut got).unwrap();
        assert_eq!(projected, skewed, "{} n={n}", gpu.adapter());
        let mut want = vec![Quat::IDENTITY; n];
        assert_eq!(
            quatflux::cpu::f32::matrix_to_quat(&m, &mut want).unwrap(),
            skewed
        );
        // Orthogonal rows: within 1e-6 of the f64 quaternion; projected rows: the CPU's own answer.
        for i in 0..n {
            if (i >= 3) && (i - 3) % 7 == 0 {
                assert_eq!(got[i], want[i], "{} projected row {i}", gpu.adapter());
            } else {
                let err = common::quat_diff_up_to_sign(got[i].as_dquat(), q[i]);
                assert!(
                    err <= 1e-6,
                    "{} row {i}: {} vs {} ({err:e})",
                    gpu.adapter(),
                    got[i],
                    q[i]
                );
            }
        }
    });
    for d in devices() {
        let mut m = vec![Mat3::IDENTITY; 3000];
        m[2999] = Mat3::from_diagonal(Vec3::new(1.0, 1.0, -1.0));
        m[1500] = Mat3::from_diagonal(Vec3::new(1.0, f32::NAN, 1.0));
        let mut out = poison_quat(3000);
        assert_eq!(
            d.small.matrix_to_quat(&m, &mut out).unwrap_err(),
            Error::NonFinite {
                field: "matrices",
                row: 1500
            }
        );
        m[1500] = Mat3::IDENTITY;
        assert!(matches!(
            d.small.matrix_to_quat(&m, &mut out),
            Err(Error::NotARotation {
                field: "matrices",
                row: 2999,
                ..
            })
        ));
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

#[test]
fn prefix_product_matches_the_f64_sequential_chain_across_blocks_and_chunks() {
    use quatflux::Frame;
    const BLOCK: usize = 2048;
    for d in devices() {
        for (gpu, sizes) in [
            (&d.small, &[0, 1, 2, 999, 1000, 1001, 3 * 1000 + 17][..]),
            (
                &d.full,
                &[BLOCK - 1, BLOCK, BLOCK + 1, 5 * BLOCK + 3, 100_000][..],
            ),
        ] {
            for &n in sizes {
                for frame in [Frame::Body, Frame::World] {
                    let w = smooth_rates(n, n as u64);
                    let dt = 0.005;
                    let mut dq = vec![DQuat::IDENTITY; n];
                    c64::gyro_to_delta(&w, dt, &mut dq).unwrap();
                    let initial = DQuat::from_rotation_x(0.4);
                    let mut want = vec![DQuat::IDENTITY; n];
                    c64::prefix_product_sequential(&dq, initial, frame, &mut want).unwrap();
                    let mut got = poison_quat(n);
                    gpu.prefix_product(&f32q(&dq), initial.as_quat(), frame, &mut got)
                        .unwrap();
                    let mut fused = poison_quat(n);
                    gpu.integrate_gyro(&f32v(&w), dt as f32, initial.as_quat(), frame, &mut fused)
                        .unwrap();
                    for k in 0..n {
                        // f32 rounding: a tree of products grows like log n, plus the inputs' own rounding.
                        let bound = 2e-6 + 1e-7 * ((k + 1) as f64).sqrt();
                        let e1 = angle_between(got[k].as_dquat(), want[k]);
                        let e2 = angle_between(fused[k].as_dquat(), want[k]);
                        assert!(
                            e1 <= bound && e2 <= bound,
                            "{} {frame:?} n={n} row {k}: {e1:e} / {e2:e} > {bound:e}",
                            gpu.adapter()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn prefix_product_is_deterministic_and_refuses_bad_rows() {
    use quatflux::Frame;
    for d in devices() {
        let n = 30_000;
        let w = f32v(&smooth_rates(n, 3));
        let (mut a, mut b) = (poison_quat(n), poison_quat(n));
        d.full
            .integrate_gyro(&w, 0.005, Quat::IDENTITY, Frame::Body, &mut a)
            .unwrap();
        d.full
            .integrate_gyro(&w, 0.005, Quat::IDENTITY, Frame::Body, &mut b)
            .unwrap();
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)),
            "bit-identical"
        );
        let mut bad = w.clone();
        bad[2345] = Vec3::new(f32::NAN, 0.0, 0.0);
        assert_eq!(
            d.small
                .integrate_gyro(&bad, 0.005, Quat::IDENTITY, Frame::Body, &mut a)
                .unwrap_err(),
            Error::NonFinite {
                field: "gyro",
                row: 2345
            }
        );
        let mut dq = vec![Quat::IDENTITY; n];
        dq[12_000] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        assert_eq!(
            d.small
                .prefix_product(&dq, Quat::IDENTITY, Frame::World, &mut a)
                .unwrap_err(),
            Error::ZeroNorm {
                field: "increments",
                row: 12_000
            }
        );
        let zero = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        assert_eq!(
            d.full
                .prefix_product(&dq[..10], zero, Frame::Body, &mut a[..10])
                .unwrap_err(),
            Error::ZeroNorm {
                field: "initial",
                row: 0
            }
        );
    }
}

#[test]
fn the_imu_pipeline_on_the_gpu_recovers_an_analytic_motion_and_matches_the_cpu_path() {
    use common::{M_EARTH, Motion, sensors};
    use quatflux::imu::{EarthFrame, ImuConfig, Orientation, process, process_f64};
    let m = Motion {
        q0: DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.2, 0.4),
        omega: DVec3::new(0.3, -0.2, 0.5),
    };
    let to32 = |v: &[DVec3]| v.iter().map(|x| x.as_vec3()).collect::<Vec<Vec3>>();
    for d in devices() {
        // Small chunks (1000 rows) so the running orientation, velocity and position cross chunks.
        for (gpu, n, dt) in [(&d.small, 3_517, 0.002), (&d.full, 10_001, 0.001)] {
            let frame = EarthFrame::Ned;
            let (gyro, accel, mag) = sensors(&m, n, dt, frame, 9.80665);
            let cfg = ImuConfig {
                dt,
                initial: m.q(-dt),
                v0: m.v(0.0),
                p0: m.p(0.0),
                frame,
                ..Default::default()
            };
            let t = |k: usize| k as f64 * dt;
            let reference =
                process_f64(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg).unwrap();
            let got = gpu
                .imu(
                    Orientation::Gyro,
                    &to32(&gyro),
                    &to32(&accel),
                    Some(&to32(&mag)),
                    &cfg,
                )
                .unwrap();
            let cpu32 = process(
                Orientation::Gyro,
                &to32(&gyro),
                &to32(&accel),
                Some(&to32(&mag)),
                &cfg,
            )
            .unwrap();
            let err = |a: &[Vec3], b: &[DVec3]| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x.as_dvec3() - *y).length())
                    .fold(0.0, f64::max)
            };
            let q_err = (0..n)
                .map(|k| angle_between(got.orientation[k].as_dquat(), m.q(t(k))))
                .fold(0.0, f64::max);
            // f32 throughout (see tests/imu.rs for where the f32 error comes from): the GPU is held
            // to the f32 CPU path's bounds for 10 s at 1 kHz.
            assert!(q_err < 2e-4, "{} orientation {q_err:e}", gpu.adapter());
            assert!(
                err(&got.accel, &reference.accel) < 2e-3,
                "{} accel {:e}",
                gpu.adapter(),
                err(&got.accel, &reference.accel)
            );
            assert!(
                err(&got.velocity, &reference.velocity) < 1e-2,
                "{} velocity {:e}",
                gpu.adapter(),
                err(&got.velocity, &reference.velocity)
            );
            assert!(
                err(&got.position, &reference.position) < 3e-2,
                "{} position {:e}",
                gpu.adapter(),
                err(&got.position, &reference.position)
            );
            assert!(
                got.mag
                    .as_ref()
                    .unwrap()
                    .iter()
                    .all(|x| (x.as_dvec3() - M_EARTH).length() < 1e-4)
            );
            // And near the f32 CPU path.
            assert!(
                err(
                    &got.position,
                    &cpu32
                        .position
                        .iter()
                        .map(|p| p.as_dvec3())
                        .collect::<Vec<_>>()
                ) < 3e-2
            );
            // Orientation given per sample: the earth-frame stages alone.
            let given: Vec<Quat> = (0..n).map(|k| m.q(t(k)).as_quat()).collect();
            let g = gpu
                .imu(Orientation::Given(&given), &[], &to32(&accel), None, &cfg)
                .unwrap();
            assert!(
                err(&g.position, &reference.position) < 1e-2,
                "{} given {:e}",
                gpu.adapter(),
                err(&g.position, &reference.position)
            );
            assert!(g.mag.is_none());
        }
        // A bad row is named as the CPU path names it.
        let mut accel = vec![Vec3::Z; 2500];
        accel[1999] = Vec3::new(0.0, f32::NAN, 0.0);
        let cfg = ImuConfig::default();
        assert_eq!(
            d.small
                .imu(
                    Orientation::Gyro,
                    &vec![Vec3::ZERO; 2500],
                    &accel,
                    None,
                    &cfg
                )
                .unwrap_err(),
            Error::NonFinite {
                field: "accel",
                row: 1999
            }
        );
    }
}

#[test]
fn many_imu_recordings_in_one_gpu_call() {
    use quatflux::imu::{ImuConfig, Orientation, Recording, process_f64};
    // Short ones (batched, one per thread) and one longer than BATCH_MAX (the scans), with and
    // without magnetometer, integrated or given orientations, each its own settings.
    let lengths = [
        1usize,
        2,
        2049,
        1000,
        5000,
        0,
        7,
        quatflux::gpu::BATCH_MAX + 3000,
        300,
    ];
    // gyro, accelerometer, magnetometer, orientation
    type Sensors<V, Q> = (Vec<V>, Vec<V>, Vec<V>, Vec<Q>);
    let data: Vec<Sensors<DVec3, DQuat>> = lengths
        .iter()
        .enumerate()
        .map(|(i, &n)| {
            let w = smooth_rates(n, i as u64);
            let mut q = vec![DQuat::IDENTITY; n];
            let mut dq = vec![DQuat::IDENTITY; n];
            c64::gyro_to_delta(&w, 0.005, &mut dq).unwrap();
            c64::prefix_product_sequential(&dq, DQuat::IDENTITY, quatflux::Frame::Body, &mut q)
                .unwrap();
            (
                w,
                gaussian_dvec3s(i as u64, n),
                gaussian_dvec3s(100 + i as u64, n),
                q,
            )
        })
        .collect();
    let f32data: Vec<Sensors<Vec3, Quat>> = data
        .iter()
        .map(|(w, a, m, q)| (f32v(w), f32v(a), f32v(m), f32q(q)))
        .collect();
    let config = |i: usize| ImuConfig {
        dt: 0.005 * (1.0 + 0.1 * i as f64),
        initial: DQuat::from_rotation_z(0.1 * i as f64),
        v0: DVec3::new(0.1 * i as f64, 0.0, -0.2),
        p0: DVec3::new(1.0, i as f64, 0.0),
        frame: if i % 3 == 2 {
            quatflux::imu::EarthFrame::Ned
        } else {
            quatflux::imu::EarthFrame::Enu
        },
        ..Default::default()
    };
    let given = |i: usize| i % 4 == 3;
    let with_mag = |i: usize| i % 2 == 1;
    let recordings: Vec<Recording<'_>> = f32data
        .iter()
        .enumerate()
        .map(|(i, (w, a, m, q))| Recording {
            orientation: if given(i) {
                Orientation::Given(q)
            } else {
                Orientation::Gyro
            },
            gyro: if given(i) { &[] } else { w },
            accel: a,
            mag: with_mag(i).then_some(&m[..]),
            config: config(i),
        })
        .collect();
    let cpu = quatflux::imu::process_many(&recordings).unwrap();
    for d in devices() {
        for gpu in [&d.small, &d.full] {
            let tracks = gpu.imu_many(&recordings).unwrap();
            for (i, t) in tracks.iter().enumerate() {
                let (w, a, m, q) = &data[i];
                let orientation = if given(i) {
                    Orientation::Given(&q[..])
                } else {
                    Orientation::Gyro
                };
                let want =
                    process_f64(orientation, w, a, with_mag(i).then_some(&m[..]), &config(i))
                        .unwrap();
                assert_eq!(t.position.len(), lengths[i]);
                assert_eq!(t.mag.is_some(), with_mag(i));
                // Against the f64 reference: random accelerations with gravity left in reach
                // 140 km in 165 s; f32 positions hold that to about 1e-6 relative (measured: the
                // batched kernel 5e-7, the scans 7e-7; the CPU f32 path, summing in f64, 1e-7):
                // within 2e-6 of the largest |p|, plus 1 mm.
                let worst = |x: &[Vec3]| {
                    x.iter()
                        .zip(&want.position)
                        .map(|(g, w)| (g.as_dvec3() - *w).length())
                        .fold(0.0, f64::max)
                };
                let (eg, ec) = (worst(&t.position), worst(&cpu[i].position));
                let scale = want.position.iter().map(|p| p.length()).fold(0.0, f64::max);
                assert!(
                    eg <= 2e-6 * scale + 1e-3,
                    "{} recording {i} ({} samples, |p| up to {scale:.0} m): GPU {eg:.2e} m (CPU f32 {ec:.2e} m)",
                    gpu.adapter(),
                    lengths[i]
                );
                for (k, (got, w)) in t.orientation.iter().zip(&want.orientation).enumerate() {
                    assert!(
                        angle_between(got.as_dquat(), *w) < 1e-4,
                        "recording {i} row {k}"
                    );
                }
                if let (Some(gm), Some(wm)) = (&t.mag, &want.mag) {
                    for (g, w) in gm.iter().zip(wm) {
                        assert!((g.as_dvec3() - *w).length() < 1e-4 * (1.0 + w.length()));
                    }
                }
            }
        }
        // The first bad recording in index order, with the CPU path's own error.
        let mut bad = f32data[4].1.clone();
        bad[17].y = f32::NAN;
        let mut broken = recordings.clone();
        broken[4].accel = &bad;
        let e = d.full.imu_many(&broken).unwrap_err();
        assert_eq!(
            e,
            Error::InRecording {
                index: 4,
                source: Box::new(Error::NonFinite {
                    field: "accel",
                    row: 17
                })
            }
        );
    }
}

/// The orientation filters, one recording per GPU thread, against their CPU twins: a 100,000-sample
/// recording (both filters, with and without magnetometer), the known answer on the device, and
/// 1, 2 and 10,000 recordings of different lengths in one call; on the small-chunk device the
/// same calls cross many chunk windows with the states carried between them.
#[test]
fn the_orientation_filters_on_the_gpu_match_their_cpu_twins() {
    use common::{filter_recording, heading_error, tilt_error};
    use quatflux::filter::{
        Batch, FilterConfig, FilterKind, FilterState, f32 as cpu32, f64 as cpu64,
    };
    use quatflux::imu::EarthFrame;
    let dt = 0.01;
    let bias = DVec3::new(0.005, -0.004, 0.003);
    let noise = (0.01, 0.05, 0.5);
    let long = filter_recording(100_000, dt, 0.2, bias, noise, 21);
    let (g, a, m) = (f32v(&long.gyro), f32v(&long.accel), f32v(&long.mag));
    let start = long.truth[0];
    for d in devices() {
        for gpu in [&d.full, &d.small] {
            for kind in [
                FilterKind::MADGWICK,
                FilterKind::Mahony { kp: 0.5, ki: 0.1 },
            ] {
                for frame in [EarthFrame::Enu, EarthFrame::Ned] {
                    let cfg = FilterConfig::new(kind, dt, frame);
                    // The same sensor readings in NED: ENU → NED is a half turn about (1, 1, 0).
                    let start = match frame {
                        EarthFrame::Ned => {
                            DQuat::from_axis_angle(
                                DVec3::new(1.0, 1.0, 0.0).normalize(),
                                std::f64::consts::PI,
                            ) * start
                        }
                        _ => start,
                    };
                    for mag in [true, false] {
                        let batch = Batch {
                            offsets: &[0, g.len()],
                            gyro: &g,
                            accel: &a,
                            mag: mag.then_some(&m[..]),
                        };
                        let mut got = vec![Quat::NAN; g.len()];
                        let mut s = [FilterState::<Quat, Vec3>::new(start.as_quat())];
                        gpu.filter(&cfg, &batch, &mut s, &mut got).unwrap();
                        let mut cpu = vec![Quat::NAN; g.len()];
                        let mut sc = [FilterState::<Quat, Vec3>::new(start.as_quat())];
                        cpu32::run(&cfg, &batch, &mut sc, &mut cpu).unwrap();
                        let mut want = vec![DQuat::NAN; g.len()];
                        let mut s64 = [FilterState::<DQuat, DVec3>::new(start)];
                        let b64 = Batch {
                            offsets: &[0, g.len()],
                            gyro: &long.gyro,
                            accel: &long.accel,
                            mag: mag.then_some(&long.mag[..]),
                        };
                        cpu64::run(&cfg, &b64, &mut s64, &mut want).unwrap();
                        let worst = |x: &[Quat]| {
                            // A NaN anywhere makes the worst NaN (f64::max would skip it).
                            x.iter()
                                .zip(&want)
                                .map(|(q, w)| angle_between(q.as_dquat(), *w))
                                .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m })
                        };
                        // Every output a unit quaternion (a kernel cut short leaves zeros).
                        let short = got.iter().position(|q| (q.length() - 1.0).abs() > 1e-5);
                        assert_eq!(short, None, "{}: a non-unit output", gpu.adapter());
                        let (wg, wc) = (worst(&got), worst(&cpu));
                        // Both f32 paths stay within 1e-4 rad of the f64 reference over 100,000
                        // samples where the filter observes every axis (with the magnetometer): it
                        // contracts rounding errors instead of accumulating them. Without it the
                        // heading is unobserved and its rounding accumulates as in a plain gyro
                        // chain: 1e-3 rad, and the tilt alone within 1e-4.
                        let bound = if mag { 1e-4 } else { 1e-3 };
                        assert!(
                            wg < bound && wc < bound,
                            "{}: {kind:?} {frame:?} mag {mag}: GPU {wg:.2e}, CPU f32 {wc:.2e} rad",
                            gpu.adapter()
                        );
                        let tilt = got
                            .iter()
                            .zip(&want)
                            .map(|(q, w)| tilt_error(*w, q.as_dquat()))
                            .fold(0.0, f64::max);
                        assert!(
                            tilt < 1e-4,
                            "{}: {kind:?} {frame:?} mag {mag}: tilt {tilt:.2e} rad",
                            gpu.adapter()
                        );
                        assert!(
                            angle_between(s[0].q.as_dquat(), s64[0].q) < bound,
                            "final state {:?} vs {:?}",
                            s[0],
                            s64[0]
                        );
                        if frame == EarthFrame::Enu && mag {
                            // The known answer, on the device: tilt < 1°, heading < 2° after 20 s.
                            for (t, q) in long.truth.iter().zip(&got).skip(2000) {
                                assert!(tilt_error(*t, q.as_dquat()).to_degrees() < 1.0);
                                assert!(heading_error(*t, q.as_dquat()).to_degrees() < 2.0);
                            }
                        }
                    }
                }
            }
            // 1, 2 and 10,000 recordings of different lengths (some empty) in one call.
            let cfg = FilterConfig::new(FilterKind::MADGWICK, dt, EarthFrame::Enu);
            for lengths in [
                vec![1234],
                vec![700, 3],
                (0..10_000).map(|i| (i * 7919) % 53).collect::<Vec<usize>>(),
            ] {
                let mut offsets = vec![0];
                for n in &lengths {
                    offsets.push(offsets.last().unwrap() + n);
                }
                let total = *offsets.last().unwrap();
                // Each recording a different stretch of the long one.
                let pick = |v: &[Vec3]| -> Vec<Vec3> {
                    lengths
                        .iter()
                        .enumerate()
                        .flat_map(|(i, &n)| v[(i * 13) % 1000..][..n].to_vec())
                        .collect()
                };
                let (gi, ai, mi) = (pick(&g), pick(&a), pick(&m));
                let batch = Batch {
                    offsets: &offsets,
                    gyro: &gi,
                    accel: &ai,
                    mag: Some(&mi),
                };
                let init: Vec<FilterState<Quat, Vec3>> = (0..lengths.len())
                    .map(|i| FilterState::<Quat, Vec3>::new(Quat::from_rotation_x(0.01 * i as f32)))
                    .collect();
                let (mut sg, mut sc) = (init.clone(), init);
                let (mut og, mut oc) = (vec![Quat::NAN; total], vec![Quat::NAN; total]);
                gpu.filter(&cfg, &batch, &mut sg, &mut og).unwrap();
                cpu32::run(&cfg, &batch, &mut sc, &mut oc).unwrap();
                let worst = og
                    .iter()
                    .zip(&oc)
                    .map(|(x, y)| angle_between(x.as_dquat(), y.as_dquat()))
                    .fold(0.0, f64::max);
                assert!(
                    worst < 1e-5,
                    "{}: {} recordings: {worst:.2e} rad",
                    gpu.adapter(),
                    lengths.len()
                );
                for (x, y) in sg.iter().zip(&sc) {
                    assert!(angle_between(x.q.as_dquat(), y.q.as_dquat()) < 1e-5);
                }
            }
            // Bad input: the CPU engine's error, naming the recording and row.
            let mut bad = g[..100].to_vec();
            bad[57].z = f32::INFINITY;
            let batch = Batch {
                offsets: &[0, 50, 100],
                gyro: &bad,
                accel: &a[..100],
                mag: None,
            };
            let mut s = vec![FilterState::<Quat, Vec3>::new(Quat::IDENTITY); 2];
            let e = gpu
                .filter(&cfg, &batch, &mut s, &mut vec![Quat::IDENTITY; 100])
                .unwrap_err();
            assert_eq!(
                e,
                Error::InRecording {
                    index: 1,
                    source: Box::new(Error::NonFinite {
                        field: "gyro",
                        row: 7
                    })
                }
            );
        }
    }
}
