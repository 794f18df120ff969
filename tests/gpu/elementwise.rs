//! The one-thread-per-row kernels (rotations, products, increments, normalization), their
//! errors, and an input larger than one storage binding.

use crate::common::{gaussian_dvec3s, rng, uniform_dquats};
use crate::{check_quats, check_vectors, devices, each_gpu, f32q, f32v, poison_quat, poison_vec3};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;
use quatflux::cpu::f64 as c64;
use quatflux::gpu::Gpu;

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
        // A product of unit quaternions: components within 1e-6 (derived: the inputs' f32 rounding
        // 2u and the 4-term sums' γ4 = 4u, fused or not: 6u = 3.6e-7; u = 2^-24).
        check_quats(gpu, &got, &want, 1e-6, "compose_each");
        // chain: rows of 3.
        let k = 3;
        let c = uniform_dquats(n as u64 + 5, n * k);
        let mut want = vec![DQuat::IDENTITY; n];
        c64::chain(&c, k, &mut want).unwrap();
        let mut got = poison_quat(n);
        gpu.chain(&f32q(&c), k, &mut got).unwrap();
        // Two products: 3 inputs' rounding and two γ4, about 11u = 6.6e-7.
        check_quats(gpu, &got, &want, 2e-6, "chain");
        // gyro_to_delta: rates up to ~10 rad/s, dt = 5 ms: half-angles under 0.06 rad, where
        // trig.wgsl's cosine is within 1.1u and its sine 1.2u relative; with the f32 rates and
        // step, components within 6e-8 (derived), under the 1e-7 asserted.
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
        // Derived: |q|² within 4u, sqrt_c 1.6u, div_c 2u, the product u, the f32 input u:
        // 7.6u = 4.5e-7 on any conformant driver (2e-7 was what Mesa measured).
        check_quats(gpu, &got, &a, 5e-7, "normalize");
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

/// A kernel call on 2,500 quaternions whose row 1,700 is NaN (and row 2,100 zero), and the error
/// it returns: the first bad row, as the CPU engine names it.
type QuatsOp = fn(&Gpu, &[Quat]) -> Error;

const READS_QUATS: &[(&str, QuatsOp, Error)] = &[
    (
        "rotate_each",
        |gpu, q| {
            gpu.rotate_each(q, &vec![Vec3::X; q.len()], &mut poison_vec3(q.len()))
                .unwrap_err()
        },
        Error::NonFinite {
            field: "quats",
            row: 1700,
        },
    ),
    (
        "compose_each",
        |gpu, q| {
            gpu.compose_each(q, q, &mut poison_quat(q.len()))
                .unwrap_err()
        },
        Error::NonFinite {
            field: "left",
            row: 1700,
        },
    ),
    (
        "normalize",
        |gpu, q| gpu.normalize(q, &mut poison_quat(q.len())).unwrap_err(),
        Error::NonFinite {
            field: "quats",
            row: 1700,
        },
    ),
    (
        "chain of 5",
        |gpu, q| gpu.chain(q, 5, &mut poison_quat(q.len() / 5)).unwrap_err(),
        Error::NonFinite {
            field: "quats",
            row: 1700,
        },
    ),
];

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
            let mut qo = poison_quat(n);
            for (name, op, want) in READS_QUATS {
                assert_eq!(op(gpu, &q), *want, "{} {name}", gpu.adapter());
            }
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
        let q: Vec<DQuat> = (0..n)
            .map(|_| crate::common::uniform_dquat(&mut r))
            .collect();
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
