//! Every worked example of the project's founding notes on quaternion rotation (each stated below
//! with its equation), answered by the CPU engine in f64 and f32, with the expected values written
//! out by hand, not computed.

mod common;

use common::{assert_quat_close, assert_vec_close};
use glam::{DQuat, DVec2, DVec3, DVec4, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, EulerSeq};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_3, FRAC_PI_6, PI};

const SQRT3: f64 = 1.732_050_807_568_877_2;

#[test]
fn example_1_plane_rotation_by_60_degrees_by_matrix_and_by_complex_number() {
    let v = [DVec2::new(1.0, SQRT3)];
    let want = DVec2::new(-1.0, SQRT3);
    let mut out = [DVec2::ZERO];
    c64::rotate_2d_matrix(FRAC_PI_3, &v, &mut out).unwrap();
    assert!(
        (out[0] - want).abs().max_element() < 1e-15,
        "matrix: {}",
        out[0]
    );
    c64::rotate_2d_complex(FRAC_PI_3, &v, &mut out).unwrap();
    assert!(
        (out[0] - want).abs().max_element() < 1e-15,
        "complex: {}",
        out[0]
    );
    // 2·e^{jπ/3} · e^{jπ/3} = 2·e^{j2π/3}: the complex product of two rotations.
    let mut twice = [DVec2::ZERO];
    c64::rotate_2d_complex(FRAC_PI_3, &[DVec2::from_angle(FRAC_PI_3) * 2.0], &mut twice).unwrap();
    let want = DVec2::new(-1.0, SQRT3); // 2·(cos 120°, sin 120°)
    assert!(
        (twice[0] - want).abs().max_element() < 1e-15,
        "2e^(j2π/3): {}",
        twice[0]
    );
    // The inverse rotation (a change of basis, eq. 6) brings it back.
    let mut back = [DVec2::ZERO];
    c64::rotate_2d_matrix(-FRAC_PI_3, &out, &mut back).unwrap();
    assert!((back[0] - v[0]).abs().max_element() < 1e-15);
}

#[test]
fn example_2_hamilton_product() {
    // (1 − 2i + j + 2k) ⊗ (1 + i − 2j + k) = 3 + 4i + 3j + 6k, stored x, y, z, w.
    let a = [DQuat::from_xyzw(-2.0, 1.0, 2.0, 1.0)];
    let b = [DQuat::from_xyzw(1.0, -2.0, 1.0, 1.0)];
    let mut out = [DQuat::IDENTITY];
    c64::compose_each(&a, &b, &mut out).unwrap();
    assert_eq!(out[0].to_array(), [4.0, 3.0, 6.0, 3.0]);
    let mut out32 = [Quat::IDENTITY];
    c32::compose_each(&[a[0].as_quat()], &[b[0].as_quat()], &mut out32).unwrap();
    assert_eq!(out32[0].to_array(), [4.0, 3.0, 6.0, 3.0]);
    // chain applies its first element first: the same product.
    c64::chain(&[b[0], a[0]], 2, &mut out).unwrap();
    assert_eq!(out[0].to_array(), [4.0, 3.0, 6.0, 3.0]);
}

#[test]
fn example_3_rotation_about_an_axis() {
    // v = (1, −1, 3), φ = π/2 about u = (2, 1, 2)/3 → (29/9, −5/9, 5/9).
    let want = DVec3::new(29.0 / 9.0, -5.0 / 9.0, 5.0 / 9.0);
    let mut q = [DQuat::IDENTITY];
    c64::axis_angle_to_quat(
        &[DVec4::new(2.0, 1.0, 2.0, FRAC_PI_2)],
        AngleUnit::Radians,
        &mut q,
    )
    .unwrap();
    let s = (PI / 4.0).sin();
    // Eq. 25: r = 1/√2 + (√2/3)i + (1/(3√2))j + (√2/3)k.
    assert_quat_close(
        q[0],
        DQuat::from_xyzw(2.0 / 3.0 * s, s / 3.0, 2.0 / 3.0 * s, s),
        1e-15,
        "eq. 25",
    );
    let v = [DVec3::new(1.0, -1.0, 3.0)];
    let mut out = [DVec3::ZERO];
    c64::rotate_each(&q, &v, &mut out).unwrap();
    assert_vec_close(out[0], want, 1e-14, "rotate_each");
    c64::rotate_all(q[0], &v, &mut out).unwrap();
    assert_vec_close(out[0], want, 1e-14, "rotate_all");
    c64::rotate_each_inverse(&q, &[want], &mut out).unwrap();
    assert_vec_close(out[0], v[0], 1e-14, "rotate_each_inverse");
    // The same in f32, within f32 rounding.
    let mut out32 = [Vec3::ZERO];
    c32::rotate_each(&[q[0].as_quat()], &[v[0].as_vec3()], &mut out32).unwrap();
    assert_vec_close(out32[0].as_dvec3(), want, 2e-6, "f32 rotate_each");
}

#[test]
fn example_4_intrinsic_zyx_by_matrices_and_by_quaternions() {
    // v = (1, 2, −1); φz = −π/3, φy = π/2, φx = π/6, intrinsic z-y'-x'' → (2, 1, −1).
    let v = DVec3::new(1.0, 2.0, -1.0);
    let want = DVec3::new(2.0, 1.0, -1.0);
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    let angles = [DVec3::new(-FRAC_PI_3, FRAC_PI_2, FRAC_PI_6)];
    let mut q = [DQuat::IDENTITY];
    c64::euler_to_quat(&angles, zyx, AngleUnit::Radians, &mut q).unwrap();
    // The combined quaternion 1/2 + i/2 + j/2 − k/2 (120° about (1, 1, −1)/√3).
    assert_quat_close(q[0], DQuat::from_xyzw(0.5, 0.5, -0.5, 0.5), 1e-15, "eq. 29");
    // Eq. 28: the matrices Rz·Ry·Rx written out by hand (row-major here, transposed into glam).
    let rz = glam::DMat3::from_cols_array(&[
        0.5,
        -SQRT3 / 2.0,
        0.0,
        SQRT3 / 2.0,
        0.5,
        0.0,
        0.0,
        0.0,
        1.0,
    ]);
    let ry = glam::DMat3::from_cols_array(&[0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0]);
    let rx = glam::DMat3::from_cols_array(&[
        1.0,
        0.0,
        0.0,
        0.0,
        SQRT3 / 2.0,
        0.5,
        0.0,
        -0.5,
        SQRT3 / 2.0,
    ]);
    assert_vec_close(rz * ry * rx * v, want, 1e-15, "eq. 28 matrices");
    let mut m = [glam::DMat3::IDENTITY];
    c64::quat_to_matrix(&q, &mut m).unwrap();
    assert!(
        m[0].abs_diff_eq(rz * ry * rx, 1e-15),
        "quat_to_matrix: {}",
        m[0]
    );
    // Eq. 30: r ⊗ v ⊗ r* = 2i + j − k.
    let mut out = [DVec3::ZERO];
    c64::rotate_each(&q, &[v], &mut out).unwrap();
    assert_vec_close(out[0], want, 1e-14, "eq. 30");
    // Eq. 31: 120° about (1, 1, −1)/√3.
    let mut aa = [DVec4::ZERO];
    c64::quat_to_axis_angle(&q, AngleUnit::Degrees, &mut aa).unwrap();
    let u = 1.0 / SQRT3;
    assert!(
        (aa[0] - DVec4::new(u, u, -u, 120.0)).abs().max_element() < 1e-12,
        "eq. 31: {}",
        aa[0]
    );
    // The extrinsic reading of the same rotation: x, then fixed y, then fixed z, angles reversed.
    let xyz: EulerSeq = "xyz".parse().unwrap();
    let mut q2 = [DQuat::IDENTITY];
    c64::euler_to_quat(
        &[DVec3::new(FRAC_PI_6, FRAC_PI_2, -FRAC_PI_3)],
        xyz,
        AngleUnit::Radians,
        &mut q2,
    )
    .unwrap();
    assert_quat_close(q2[0], q[0], 1e-15, "extrinsic xyz");
}

#[test]
fn change_of_basis_eq_16_and_32() {
    // B_R is B turned by the example-4 angles; r_BR→B = rz ⊗ ry ⊗ rx, r_B→BR = rx* ⊗ ry* ⊗ rz*.
    let zyx: EulerSeq = "ZYX".parse().unwrap();
    let mut r = [DQuat::IDENTITY];
    c64::euler_to_quat(
        &[DVec3::new(-FRAC_PI_3, FRAC_PI_2, FRAC_PI_6)],
        zyx,
        AngleUnit::Radians,
        &mut r,
    )
    .unwrap();
    let (rz, ry, rx) = (
        DQuat::from_rotation_z(-FRAC_PI_3),
        DQuat::from_rotation_y(FRAC_PI_2),
        DQuat::from_rotation_x(FRAC_PI_6),
    );
    assert_quat_close(r[0], rz * ry * rx, 1e-15, "r_BR→B");
    // The sensor's x axis (1, 0, 0) in B_R is, in B, the first column of Rz·Ry·Rx.
    let mut in_fixed = [DVec3::ZERO];
    c64::to_fixed_basis(&r, &[DVec3::X], &mut in_fixed).unwrap();
    assert_vec_close(in_fixed[0], DVec3::new(0.0, 0.0, -1.0), 1e-15, "B_R → B");
    // B → B_R is the inverse (eq. 16 first line): (2, 1, −1) in B is (1, 2, −1) in B_R.
    let mut in_rotated = [DVec3::ZERO];
    c64::to_rotated_basis(&r, &[DVec3::new(2.0, 1.0, -1.0)], &mut in_rotated).unwrap();
    assert_vec_close(in_rotated[0], DVec3::new(1.0, 2.0, -1.0), 1e-14, "B → B_R");
    let b_to_br = rx.conjugate() * ry.conjugate() * rz.conjugate();
    assert_vec_close(
        b_to_br * DVec3::new(2.0, 1.0, -1.0),
        in_rotated[0],
        1e-14,
        "eq. 32 first line",
    );
}
