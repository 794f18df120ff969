//! Edge rows: identity, exact half turns, 1e-8 rad, pitch exactly ±90°, non-unit quaternions.

use crate::common::{angle_between, assert_quat_close, assert_vec_close};
use glam::{DMat3, DQuat, DVec3, DVec4, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, EulerSeq};
use std::f64::consts::{FRAC_PI_2, PI};

#[test]
fn identity_changes_nothing() {
    let v = [DVec3::new(1.5, -2.0, 3.25)];
    let mut out = [DVec3::ZERO];
    c64::rotate_each(&[DQuat::IDENTITY], &v, &mut out).unwrap();
    assert_eq!(out, v);
    let mut aa = [DVec4::ZERO];
    c64::quat_to_axis_angle(&[DQuat::IDENTITY], AngleUnit::Radians, &mut aa).unwrap();
    assert_eq!(aa[0], DVec4::new(1.0, 0.0, 0.0, 0.0));
    let mut rv = [DVec3::ONE];
    c64::quat_to_rotvec(&[DQuat::IDENTITY], AngleUnit::Radians, &mut rv).unwrap();
    assert_eq!(rv[0], DVec3::ZERO);
    for seq in EulerSeq::all() {
        let mut e = [DVec3::ONE];
        c64::quat_to_euler(&[DQuat::IDENTITY], seq, AngleUnit::Radians, &mut e, None).unwrap();
        let mut back = [DQuat::IDENTITY];
        c64::euler_to_quat(&e, seq, AngleUnit::Radians, &mut back).unwrap();
        assert_quat_close(back[0], DQuat::IDENTITY, 1e-15, &seq.to_string());
    }
}

#[test]
fn exact_half_turns() {
    // 180° about z: x → −x, y → −y; as axis–angle: π about z; as rotation vector: (0, 0, π).
    let q = [DQuat::from_xyzw(0.0, 0.0, 1.0, 0.0)];
    let mut out = [DVec3::ZERO; 1];
    c64::rotate_each(&q, &[DVec3::X], &mut out).unwrap();
    assert_vec_close(out[0], -DVec3::X, 1e-15, "x");
    let mut aa = [DVec4::ZERO];
    c64::quat_to_axis_angle(&q, AngleUnit::Radians, &mut aa).unwrap();
    assert_eq!(aa[0], DVec4::new(0.0, 0.0, 1.0, PI));
    let mut rv = [DVec3::ZERO];
    c64::quat_to_rotvec(&[-q[0]], AngleUnit::Radians, &mut rv).unwrap();
    assert_vec_close(
        rv[0],
        DVec3::new(0.0, 0.0, PI),
        1e-15,
        "rotvec of −q (canonical sign)",
    );
    let mut m = [DMat3::IDENTITY];
    c64::quat_to_matrix(&q, &mut m).unwrap();
    assert_eq!(m[0], DMat3::from_diagonal(DVec3::new(-1.0, -1.0, 1.0)));
    let mut back = [DQuat::IDENTITY];
    c64::matrix_to_quat(&m, &mut back).unwrap();
    assert_quat_close(back[0], q[0], 1e-15, "matrix of a half turn");
}

#[test]
fn angles_of_1e_8_rad_survive_every_conversion() {
    let tiny = 1e-8;
    let axis = DVec3::new(2.0, -1.0, 2.0) / 3.0;
    let mut q = [DQuat::IDENTITY];
    c64::rotvec_to_quat(&[axis * tiny], AngleUnit::Radians, &mut q).unwrap();
    assert_vec_close(
        DVec3::new(q[0].x, q[0].y, q[0].z),
        axis * (tiny / 2.0),
        1e-24,
        "vector part",
    );
    let mut rv = [DVec3::ZERO];
    c64::quat_to_rotvec(&q, AngleUnit::Radians, &mut rv).unwrap();
    assert_vec_close(rv[0], axis * tiny, 1e-22, "rotvec back");
    let mut aa = [DVec4::ZERO];
    c64::quat_to_axis_angle(&q, AngleUnit::Radians, &mut aa).unwrap();
    assert!(
        (aa[0].w - tiny).abs() < 1e-22 && (aa[0].truncate() - axis).abs().max_element() < 1e-12
    );
    // gyro_to_delta at 1e-8 rad per step, in both precisions.
    let mut dq = [DQuat::IDENTITY];
    c64::gyro_to_delta(&[axis * 1e-6], 0.01, &mut dq).unwrap();
    assert!((angle_between(dq[0], DQuat::IDENTITY) - tiny).abs() < 1e-22);
    let mut dq32 = [Quat::IDENTITY];
    c32::gyro_to_delta(&[(axis * 1e-6).as_vec3()], 0.01, &mut dq32).unwrap();
    let got = DVec3::new(dq32[0].x as f64, dq32[0].y as f64, dq32[0].z as f64);
    assert_vec_close(got, axis * (tiny / 2.0), 1e-15, "f32 delta");
    // A zero rate is exactly the identity.
    c64::gyro_to_delta(&[DVec3::ZERO], 0.01, &mut dq).unwrap();
    assert_eq!(dq[0], DQuat::IDENTITY);
    // A tiny rotation of a vector.
    let mut out = [DVec3::ZERO];
    c64::rotate_each(&q, &[DVec3::X], &mut out).unwrap();
    assert_vec_close(
        out[0],
        DVec3::X + axis.cross(DVec3::X) * tiny,
        1e-16,
        "tiny rotation",
    );
}

#[test]
fn pitch_exactly_plus_minus_90_degrees_is_flagged_and_still_the_same_rotation() {
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    for pitch in [FRAC_PI_2, -FRAC_PI_2] {
        let angles = [DVec3::new(0.4, pitch, -0.3), DVec3::new(0.1, 0.2, 0.3)];
        let mut q = [DQuat::IDENTITY; 2];
        c64::euler_to_quat(&angles, zyx, AngleUnit::Radians, &mut q).unwrap();
        let mut back = [DVec3::ZERO; 2];
        let mut locked = [false; 2];
        let n =
            c64::quat_to_euler(&q, zyx, AngleUnit::Radians, &mut back, Some(&mut locked)).unwrap();
        assert_eq!((n, locked), (1, [true, false]), "one row at gimbal lock");
        assert_eq!(back[0].z, 0.0, "third angle set to 0");
        assert!((back[0].y - pitch).abs() < 1e-8);
        // Yaw and roll are not separable here; their combination is kept: same rotation.
        let mut again = [DQuat::IDENTITY; 2];
        c64::euler_to_quat(&back, zyx, AngleUnit::Radians, &mut again).unwrap();
        assert!(angle_between(again[0], q[0]) < 1e-8);
        assert_vec_close(back[1], angles[1], 1e-14, "the other row is untouched");
        // f32: the same flag.
        let mut b32 = [Vec3::ZERO];
        let mut l32 = [false];
        c32::quat_to_euler(
            &[q[0].as_quat()],
            zyx,
            AngleUnit::Degrees,
            &mut b32,
            Some(&mut l32),
        )
        .unwrap();
        assert!(l32[0] && b32[0].z == 0.0 && (b32[0].y as f64 - pitch.to_degrees()).abs() < 0.01);
    }
}

#[test]
fn non_unit_quaternions_stand_for_their_rotation() {
    let q = DQuat::from_xyzw(0.3, -0.2, 0.5, 0.7);
    let u = q.normalize();
    let v = DVec3::new(1.0, 2.0, 3.0);
    let mut a = [DVec3::ZERO];
    let mut b = [DVec3::ZERO];
    c64::rotate_each(&[q * 7.5], &[v], &mut a).unwrap();
    c64::rotate_each(&[u], &[v], &mut b).unwrap();
    assert_vec_close(a[0], b[0], 1e-14, "rotate_each");
    c64::rotate_all(q * 0.01, &[v], &mut a).unwrap();
    assert_vec_close(a[0], b[0], 1e-14, "rotate_all");
    let mut m = [DMat3::IDENTITY];
    c64::quat_to_matrix(&[q * 3.0], &mut m).unwrap();
    assert_vec_close(m[0] * v, b[0], 1e-14, "matrix");
    let mut e = [DVec3::ZERO; 2];
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    c64::quat_to_euler(&[q * 5.0, u], zyx, AngleUnit::Radians, &mut e, None).unwrap();
    assert_vec_close(e[0], e[1], 1e-15, "euler");
    let mut n = [DQuat::IDENTITY; 2];
    let worst = c64::normalize(&[q * 2.0, u], &mut n).unwrap();
    assert!(
        (worst - (2.0 * q.length() - 1.0)).abs() < 1e-15,
        "largest correction {worst}"
    );
    assert_quat_close(n[0], u, 1e-15, "normalized");
    // f32 too.
    let mut a32 = [Vec3::ZERO];
    c32::rotate_each(&[(q * 1e3).as_quat()], &[v.as_vec3()], &mut a32).unwrap();
    assert_vec_close(a32[0].as_dvec3(), b[0], 1e-5, "f32 non-unit");
}
