//! The conversion kernels: matrices, rotation vectors, axis–angle and Euler angles in all 24
//! sequences, against the f64 reference.

use crate::common::{angle_between, uniform_dquats};
use crate::{SMALL_CHUNK, devices, each_gpu, f32q, poison_quat, poison_vec3};
use glam::{DQuat, DVec3, Mat3, Quat, Vec3, Vec4};
use quatflux::cpu::f64 as c64;
use quatflux::{AngleUnit, Error, EulerSeq};

/// Bound (rad) on a rotation taken through two GPU conversions and back (the kernels' own
/// trigonometry, shaders/trig.wgsl): each within 1.6e-6 of f64 on any conformant driver
/// (docs/gpu.md "Precision on any driver"; tests/gpu/precision.rs holds each to 2e-6), plus the
/// f32 rounding of the intermediate angles or vectors, well inside the sum, 4e-6.
const TRIG_TOL: f64 = 4e-6;

#[test]
fn conversions_match_the_f64_reference() {
    each_gpu(|gpu, n| {
        let q = uniform_dquats(n as u64 + 11, n);
        let q32 = f32q(&q);
        // Matrices: entries within 1e-6 (derived: 2/|q|² within 6u, each entry 3 more roundings
        // and the f32 input's u per component, about 12u = 7e-7; u = 2^-24).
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
        // Orthogonal rows: within 1e-6 of the f64 quaternion (derived: the f32 matrix's u per
        // entry, Shepperd's sums 3u, the renormalization's sqrt_c and div_c 6u: about 10u =
        // 6e-7); projected rows: the CPU's own answer.
        for i in 0..n {
            if (i >= 3) && (i - 3) % 7 == 0 {
                assert_eq!(got[i], want[i], "{} projected row {i}", gpu.adapter());
            } else {
                let err = crate::common::quat_diff_up_to_sign(got[i].as_dquat(), q[i]);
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
