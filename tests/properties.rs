//! Property tests on random rotations drawn uniformly over SO(3) (normalized 4-D Gaussians from a
//! proptest-chosen seed), with the bound of each property written beside it.

mod common;

use common::{angle_between, assert_quat_close, gaussian_dvec3, rng, uniform_dquat};
use glam::{DQuat, DVec3, DVec4, Quat, Vec3};
use proptest::prelude::*;
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, EulerSeq, Frame};

fn rotate64(q: DQuat, v: DVec3) -> DVec3 {
    let mut out = [DVec3::ZERO];
    c64::rotate_each(&[q], &[v], &mut out).unwrap();
    out[0]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn rotation_preserves_norm_and_q_and_minus_q_agree(seed in any::<u64>()) {
        let mut r = rng(seed);
        let (q, v) = (uniform_dquat(&mut r), gaussian_dvec3(&mut r) * 10.0);
        let a = rotate64(q, v);
        prop_assert!((a.length() - v.length()).abs() <= 1e-14 * v.length().max(1.0));
        prop_assert!((a - rotate64(-q, v)).abs().max_element() <= 1e-14 * v.length().max(1.0));
        // Against glam's own quaternion–vector product, an independent formula.
        prop_assert!((a - q * v).abs().max_element() <= 1e-14 * v.length().max(1.0));
    }

    #[test]
    fn rotating_by_a_product_is_rotating_twice(seed in any::<u64>()) {
        let mut r = rng(seed);
        let (a, b, v) = (uniform_dquat(&mut r), uniform_dquat(&mut r), gaussian_dvec3(&mut r));
        let mut ab = [DQuat::IDENTITY];
        c64::compose_each(&[a], &[b], &mut ab).unwrap();
        let once = rotate64(ab[0], v);
        let twice = rotate64(a, rotate64(b, v));
        prop_assert!((once - twice).abs().max_element() <= 1e-14 * v.length().max(1.0));
        // The inverse undoes it.
        let mut back = [DVec3::ZERO];
        c64::rotate_each_inverse(&ab, &[once], &mut back).unwrap();
        prop_assert!((back[0] - v).abs().max_element() <= 1e-14 * v.length().max(1.0));
    }

    #[test]
    fn matrix_rotation_vector_and_axis_angle_round_trip(seed in any::<u64>()) {
        let mut r = rng(seed);
        let q = uniform_dquat(&mut r);
        let mut m = [glam::DMat3::IDENTITY];
        c64::quat_to_matrix(&[q], &mut m).unwrap();
        let v = gaussian_dvec3(&mut r);
        // Cross-check: the matrix rotates as the quaternion does.
        prop_assert!((m[0] * v - rotate64(q, v)).abs().max_element() <= 1e-14 * v.length().max(1.0));
        let mut back = [DQuat::IDENTITY];
        prop_assert_eq!(c64::matrix_to_quat(&m, &mut back).unwrap(), 0);
        assert_quat_close(back[0], q, 1e-15, "matrix");
        let mut rv = [DVec3::ZERO];
        c64::quat_to_rotvec(&[q], AngleUnit::Radians, &mut rv).unwrap();
        prop_assert!(rv[0].length() <= std::f64::consts::PI + 1e-15);
        c64::rotvec_to_quat(&rv, AngleUnit::Radians, &mut back).unwrap();
        assert_quat_close(back[0], q, 1e-15, "rotvec");
        let mut aa = [DVec4::ZERO];
        c64::quat_to_axis_angle(&[q], AngleUnit::Degrees, &mut aa).unwrap();
        prop_assert!((0.0..=180.0).contains(&aa[0].w));
        prop_assert!((aa[0].truncate().length() - 1.0).abs() < 1e-15);
        c64::axis_angle_to_quat(&aa, AngleUnit::Degrees, &mut back).unwrap();
        assert_quat_close(back[0], q, 1e-14, "axis-angle");
    }

    #[test]
    fn euler_round_trips_in_all_24_sequences_away_from_gimbal_lock(seed in any::<u64>()) {
        let mut r = rng(seed);
        let q = uniform_dquat(&mut r);
        for seq in EulerSeq::all() {
            let mut angles = [DVec3::ZERO];
            let mut locked = [true];
            c64::quat_to_euler(&[q], seq, AngleUnit::Radians, &mut angles, Some(&mut locked)).unwrap();
            let middle = angles[0].y;
            let margin = if seq.is_proper_euler() { middle.min(std::f64::consts::PI - middle) } else { std::f64::consts::FRAC_PI_2 - middle.abs() };
            if margin < 1e-3 {
                continue;
            }
            prop_assert!(!locked[0]);
            let mut back = [DQuat::IDENTITY];
            c64::euler_to_quat(&angles, seq, AngleUnit::Radians, &mut back).unwrap();
            prop_assert!(angle_between(back[0], q) <= 1e-13 / margin, "{} {}", seq, q);
            // f32 within a stated bound of f64: 2e-6 rad / margin on the recovered rotation.
            let mut a32 = [Vec3::ZERO];
            c32::quat_to_euler(&[q.as_quat()], seq, AngleUnit::Radians, &mut a32, None).unwrap();
            let mut b32 = [Quat::IDENTITY];
            c32::euler_to_quat(&a32, seq, AngleUnit::Radians, &mut b32).unwrap();
            prop_assert!(angle_between(b32[0].as_dquat(), q) <= 2e-6 / margin.min(1.0), "f32 {}", seq);
        }
    }

    #[test]
    fn intrinsic_zyx_equals_extrinsic_xyz_reversed(a in -3.0..3.0f64, b in -1.5..1.5f64, c in -3.0..3.0f64) {
        let (zyx, xyz): (EulerSeq, EulerSeq) = ("ZYX".parse().unwrap(), "xyz".parse().unwrap());
        let (mut p, mut q) = ([DQuat::IDENTITY], [DQuat::IDENTITY]);
        c64::euler_to_quat(&[DVec3::new(a, b, c)], zyx, AngleUnit::Radians, &mut p).unwrap();
        c64::euler_to_quat(&[DVec3::new(c, b, a)], xyz, AngleUnit::Radians, &mut q).unwrap();
        assert_quat_close(p[0], q[0], 1e-15, "ZYX vs xyz");
        // And every intrinsic sequence equals its reversed extrinsic one.
        for s in EulerSeq::all().into_iter().filter(|s| s.is_intrinsic()) {
            let [i, j, k] = s.axes();
            let e = EulerSeq::new([k, j, i], false).unwrap();
            c64::euler_to_quat(&[DVec3::new(a, b, c)], s, AngleUnit::Radians, &mut p).unwrap();
            c64::euler_to_quat(&[DVec3::new(c, b, a)], e, AngleUnit::Radians, &mut q).unwrap();
            assert_quat_close(p[0], q[0], 1e-15, "intrinsic vs extrinsic");
        }
    }

    #[test]
    fn f32_rotate_each_is_within_2e_6_relative_of_f64_and_simd_equals_scalar(seed in any::<u64>(), n in 0usize..80) {
        let mut r = rng(seed);
        let q64: Vec<DQuat> = (0..n).map(|_| uniform_dquat(&mut r) * 3.0).collect();
        let v64: Vec<DVec3> = (0..n).map(|_| gaussian_dvec3(&mut r) * 100.0).collect();
        let q32: Vec<Quat> = q64.iter().map(|q| q.as_quat()).collect();
        let v32: Vec<Vec3> = v64.iter().map(|v| v.as_vec3()).collect();
        let mut want = vec![DVec3::ZERO; n];
        c64::rotate_each(&q64, &v64, &mut want).unwrap();
        let mut got = vec![Vec3::ZERO; n];
        c32::rotate_each(&q32, &v32, &mut got).unwrap();
        for i in 0..n {
            let err = (got[i].as_dvec3() - want[i]).length();
            prop_assert!(err <= 2e-6 * v64[i].length(), "row {}: {:e}", i, err / v64[i].length());
        }
        let mut scalar = vec![Vec3::ZERO; n];
        prop_assert!(c32::rotate_each_scalar(&q32, &v32, &mut scalar));
        for i in 0..n {
            prop_assert_eq!(got[i].to_array().map(f32::to_bits), scalar[i].to_array().map(f32::to_bits));
        }
    }

    #[test]
    fn prefix_product_equals_the_sequential_loop(seed in any::<u64>(), n in 0usize..300, world in any::<bool>()) {
        let mut r = rng(seed);
        let frame = if world { Frame::World } else { Frame::Body };
        let dq: Vec<DQuat> = (0..n).map(|_| uniform_dquat(&mut r)).collect();
        let initial = uniform_dquat(&mut r);
        let mut want = vec![DQuat::IDENTITY; n];
        let mut q = initial;
        for (d, w) in dq.iter().zip(want.iter_mut()) {
            q = if world { *d * q } else { q * *d };
            *w = q;
        }
        let mut got = vec![DQuat::IDENTITY; n];
        c64::prefix_product(&dq, initial, frame, &mut got).unwrap();
        for k in 0..n {
            prop_assert!(angle_between(got[k], want[k]) <= 1e-13 * (k as f64 + 1.0).sqrt(), "row {}", k);
        }
    }
}
