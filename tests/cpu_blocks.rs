//! The CPU engine's vectorized kernels (blocks of 16 rows for the conversions, streamed loops for
//! the products): every row of every size around the block and chunk boundaries against an f64
//! reference written with std's trigonometry, poisoned outputs, the far path of the sines (huge
//! angles), and the first bad row named wherever it sits in a block.

mod common;

use common::{angle_between, rng, uniform_dquats};
use glam::{DMat3, DQuat, DVec3, DVec4, Mat3, Quat, Vec3, Vec4};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, Error, EulerSeq};
use rand::RngExt;

const SIZES: [usize; 10] = [0, 1, 15, 16, 17, 33, 255, 16383, 16385, 16384 + 16 * 3 + 5];

/// The reference: a rotation from its Euler angles with std's sin and cos in f64.
fn euler_ref(seq: EulerSeq, a: DVec3) -> DQuat {
    let [a0, a1, a2] = seq.axes();
    let e = |axis: usize, t: f64| {
        let mut v = [0.0; 4];
        v[axis] = (t * 0.5).sin();
        v[3] = (t * 0.5).cos();
        DQuat::from_array(v)
    };
    let (q0, q1, q2) = (e(a0, a.x), e(a1, a.y), e(a2, a.z));
    if seq.is_intrinsic() {
        q0 * q1 * q2
    } else {
        q2 * q1 * q0
    }
}

fn angles(seed: u64, n: usize, scale: f64) -> Vec<DVec3> {
    let mut r = rng(seed);
    (0..n)
        .map(|_| {
            DVec3::new(
                r.random_range(-1.0..1.0),
                r.random_range(-1.0..1.0),
                r.random_range(-1.0..1.0),
            ) * scale
        })
        .collect()
}

#[test]
fn euler_to_quat_matches_std_trigonometry_at_every_size_and_for_huge_angles() {
    for seq in EulerSeq::all() {
        for n in SIZES {
            // Mostly ordinary angles; some beyond the polynomial's reduction limit (1e6 in f64,
            // 8192 in f32), which take std's path, in the same blocks.
            let mut a = angles(n as u64, n, 4.0);
            for (i, x) in a.iter_mut().enumerate() {
                if i % 7 == 3 {
                    x.y = 3e7 + i as f64;
                }
            }
            let mut out = vec![DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0); n];
            c64::euler_to_quat(&a, seq, AngleUnit::Radians, &mut out).unwrap();
            let a32: Vec<Vec3> = a.iter().map(|v| v.as_vec3()).collect();
            let mut out32 = vec![Quat::from_xyzw(f32::NAN, 0.0, 0.0, 0.0); n];
            c32::euler_to_quat(&a32, seq, AngleUnit::Radians, &mut out32).unwrap();
            for i in 0..n {
                let want = euler_ref(seq, a[i]);
                let d = (out[i] - want).length().min((out[i] + want).length());
                assert!(
                    d <= 1e-15,
                    "{seq} n={n} row {i}: {} vs {want} ({d:e})",
                    out[i]
                );
                let want32 = euler_ref(seq, a32[i].as_dvec3());
                let d32 = angle_between(out32[i].as_dquat(), want32);
                assert!(d32 <= 4e-7, "{seq} f32 n={n} row {i}: {d32:e}");
            }
        }
    }
}

#[test]
fn quat_to_euler_round_trips_at_every_size_and_flags_gimbal_lock_in_any_lane() {
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    for n in SIZES {
        let mut q = uniform_dquats(n as u64 + 1, n);
        // Every 5th row at gimbal lock (pitch +90°), in a different lane of each block.
        for (i, r) in q.iter_mut().enumerate() {
            if i % 5 == 2 {
                *r = DQuat::from_euler(glam::EulerRot::ZYX, 0.3, std::f64::consts::FRAC_PI_2, 0.2);
            }
        }
        let mut out = vec![DVec3::NAN; n];
        let mut locked = vec![false; n];
        let count =
            c64::quat_to_euler(&q, zyx, AngleUnit::Radians, &mut out, Some(&mut locked)).unwrap();
        assert_eq!(count, (0..n).filter(|i| i % 5 == 2).count(), "n={n}");
        for i in 0..n {
            assert_eq!(locked[i], i % 5 == 2, "n={n} row {i}");
            let back = euler_ref(zyx, out[i]);
            assert!(angle_between(back, q[i]) <= 1e-14, "n={n} row {i}");
        }
        let q32: Vec<Quat> = q.iter().map(|q| q.as_quat()).collect();
        let mut out32 = vec![Vec3::NAN; n];
        // Without flags asked for, the rows at lock are still counted.
        let count32 = c32::quat_to_euler(&q32, zyx, AngleUnit::Degrees, &mut out32, None).unwrap();
        assert_eq!(count32, count, "f32 n={n}");
        for i in 0..n {
            let back = euler_ref(
                zyx,
                out32[i].as_dvec3().to_array().map(f64::to_radians).into(),
            );
            assert!(
                angle_between(back, q32[i].as_dquat()) <= 2e-6,
                "f32 n={n} row {i}"
            );
        }
    }
}

#[test]
fn huge_and_tiny_quaternions_give_the_angles_of_their_rotation() {
    // The kernel scales each row by a power of two before its sums of squares: no overflow at
    // 1e18 in f32 (|q|² near f32::MAX), no lost digits at 1e-18.
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    let unit = Quat::from_euler(glam::EulerRot::ZYX, 0.4, -0.7, 1.1);
    for s in [1e18f32, 1e-18, 1.0] {
        let q = [unit * s; 17];
        let mut out = [Vec3::NAN; 17];
        c32::quat_to_euler(&q, zyx, AngleUnit::Radians, &mut out, None).unwrap();
        for o in out {
            assert!(
                (o - Vec3::new(0.4, -0.7, 1.1)).abs().max_element() <= 1e-6,
                "scale {s}: {o}"
            );
        }
    }
}

#[test]
fn rotation_vectors_axis_angle_and_the_exponential_map_match_std_at_every_size() {
    for n in SIZES {
        let q = uniform_dquats(n as u64 + 2, n);
        let mut rv = vec![DVec3::NAN; n];
        c64::quat_to_rotvec(&q, AngleUnit::Radians, &mut rv).unwrap();
        let mut aa = vec![DVec4::NAN; n];
        c64::quat_to_axis_angle(&q, AngleUnit::Radians, &mut aa).unwrap();
        let mut back = vec![DQuat::NAN; n];
        c64::rotvec_to_quat(&rv, AngleUnit::Radians, &mut back).unwrap();
        let mut back_aa = vec![DQuat::NAN; n];
        c64::axis_angle_to_quat(&aa, AngleUnit::Radians, &mut back_aa).unwrap();
        for i in 0..n {
            let (axis, angle) = q[i].to_axis_angle();
            let want = if q[i].w < 0.0 {
                -axis * (2.0 * std::f64::consts::PI - angle)
            } else {
                axis * angle
            };
            let want = if want.length() > std::f64::consts::PI {
                want * (1.0 - 2.0 * std::f64::consts::PI / want.length())
            } else {
                want
            };
            assert!(
                (rv[i] - want).length() <= 1e-13,
                "n={n} row {i}: {} vs {want}",
                rv[i]
            );
            assert!(
                (aa[i].truncate() * aa[i].w - rv[i]).length() <= 1e-14,
                "n={n} row {i}"
            );
            assert!(angle_between(back[i], q[i]) <= 1e-14, "exp n={n} row {i}");
            assert!(
                angle_between(back_aa[i], q[i]) <= 1e-14,
                "axis-angle n={n} row {i}"
            );
        }
        // Gyro increments: the exponential map of ω·dt, with rates far beyond the reduction
        // limit in some lanes.
        let mut w: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(i as f32 * 0.01, -0.5, 2.0))
            .collect();
        for (i, x) in w.iter_mut().enumerate() {
            if i % 9 == 4 {
                x.z = 4e9;
            }
        }
        let mut dq = vec![Quat::NAN; n];
        c32::gyro_to_delta(&w, 0.005, &mut dq).unwrap();
        for i in 0..n {
            let r = (w[i] * 0.005).as_dvec3();
            let want = DQuat::from_scaled_axis(r);
            assert!(
                angle_between(dq[i].as_dquat(), want) <= 4e-7,
                "gyro n={n} row {i}"
            );
        }
    }
}

#[test]
fn products_matrices_and_normalization_match_glam_at_every_size() {
    for n in SIZES {
        let a = uniform_dquats(n as u64 + 3, n);
        let b = uniform_dquats(n as u64 + 4, n);
        let (a32, b32): (Vec<Quat>, Vec<Quat>) = (
            a.iter().map(|q| q.as_quat() * 3.0).collect(),
            b.iter().map(|q| q.as_quat()).collect(),
        );
        let mut out = vec![Quat::NAN; n];
        c32::compose_each(&a32, &b32, &mut out).unwrap();
        let mut m = vec![Mat3::NAN; n];
        c32::quat_to_matrix(&a32, &mut m).unwrap();
        let mut unit = vec![Quat::NAN; n];
        let worst = c32::normalize(&a32, &mut unit).unwrap();
        let mut m64 = vec![DMat3::NAN; n];
        c64::quat_to_matrix(&a, &mut m64).unwrap();
        for i in 0..n {
            assert!(
                (out[i] - a32[i] * b32[i]).length() <= 4e-6,
                "compose n={n} row {i}"
            );
            assert!(
                m[i].abs_diff_eq(Mat3::from_quat(a32[i].normalize()), 1e-6),
                "matrix n={n} row {i}"
            );
            assert!(
                m64[i].abs_diff_eq(DMat3::from_quat(a[i]), 2e-15),
                "matrix f64 n={n} row {i}"
            );
            assert!(
                (unit[i] - a32[i].normalize()).length() <= 4e-7,
                "normalize n={n} row {i}"
            );
        }
        if n > 0 {
            assert!(
                (worst - 2.0).abs() <= 1e-5,
                "n={n}: largest correction {worst}"
            );
        }
    }
}

#[test]
fn the_first_bad_row_is_named_wherever_it_sits_in_a_block() {
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    for bad in [0, 5, 15, 16, 17, 31, 40] {
        let mut q = vec![Quat::IDENTITY; 45];
        q[bad] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        q[44] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        let zero = Error::ZeroNorm {
            field: "quats",
            row: bad,
        };
        let mut v = vec![Vec3::ZERO; 45];
        assert_eq!(
            c32::quat_to_euler(&q, zyx, AngleUnit::Radians, &mut v, None),
            Err(zero.clone())
        );
        assert_eq!(
            c32::quat_to_rotvec(&q, AngleUnit::Radians, &mut v),
            Err(zero.clone())
        );
        let mut m = vec![Mat3::ZERO; 45];
        assert_eq!(c32::quat_to_matrix(&q, &mut m), Err(zero.clone()));
        let mut aa = vec![Vec4::ZERO; 45];
        assert_eq!(
            c32::quat_to_axis_angle(&q, AngleUnit::Radians, &mut aa),
            Err(zero.clone())
        );
        let mut out = vec![Quat::IDENTITY; 45];
        let left = Error::ZeroNorm {
            field: "left",
            row: bad,
        };
        assert_eq!(
            c32::compose_each(&q, &vec![Quat::IDENTITY; 45], &mut out),
            Err(left)
        );
        let mut angles = vec![Vec3::ZERO; 45];
        angles[bad].y = f32::INFINITY;
        let inf = Error::NonFinite {
            field: "angles",
            row: bad,
        };
        assert_eq!(
            c32::euler_to_quat(&angles, zyx, AngleUnit::Radians, &mut out),
            Err(inf)
        );
    }
}
