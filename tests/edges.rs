//! Edge rows (identity, exact half turns, 1e-8 rad, pitch exactly ±90°, non-unit quaternions),
//! sizes at the chunk and scan-block boundaries, and bad input that must be refused by row.

mod common;

use common::{angle_between, assert_quat_close, assert_vec_close, uniform_dquats};
use glam::{DMat3, DQuat, DVec3, DVec4, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, Error, EulerSeq, Frame};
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

#[test]
fn sizes_at_chunk_and_block_boundaries_agree_with_row_by_row() {
    for n in [
        0,
        1,
        3,
        4,
        5,
        255,
        256,
        257,
        16383,
        16384,
        16385,
        3 * 16384 + 17,
    ] {
        let q64 = uniform_dquats(n as u64, n);
        let q: Vec<Quat> = q64.iter().map(|q| q.as_quat()).collect();
        let v: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(i as f32, 1.0 - i as f32, 0.5))
            .collect();
        let mut out = vec![Vec3::NAN; n];
        c32::rotate_each(&q, &v, &mut out).unwrap();
        let mut inv = vec![Vec3::NAN; n];
        c32::rotate_each_inverse(&q, &out, &mut inv).unwrap();
        for i in 0..n {
            let want = q64[i] * v[i].as_dvec3();
            let scale = v[i].as_dvec3().length().max(1.0);
            assert!(
                (out[i].as_dvec3() - want).length() <= 2e-6 * scale,
                "n={n} row {i}"
            );
            assert!(
                (inv[i] - v[i]).length() as f64 <= 4e-6 * scale,
                "n={n} inverse row {i}"
            );
        }
        // prefix_product over the scan blocks and lanes equals the sequential loop.
        for frame in [Frame::Body, Frame::World] {
            let dq: Vec<DQuat> = q64
                .iter()
                .map(|q| DQuat::from_scaled_axis(q.xyz() * 0.05))
                .collect();
            let initial = DQuat::from_rotation_y(0.3);
            let mut fast = vec![DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0); n];
            let mut slow = vec![DQuat::IDENTITY; n];
            c64::prefix_product(&dq, initial, frame, &mut fast).unwrap();
            c64::prefix_product_sequential(&dq, initial, frame, &mut slow).unwrap();
            for k in 0..n {
                assert!(
                    angle_between(fast[k], slow[k]) < 1e-11,
                    "n={n} {frame:?} row {k}"
                );
            }
        }
    }
}

#[test]
fn chain_rows_apply_their_first_element_first() {
    let q = uniform_dquats(5, 3 * 4);
    let mut out = vec![DQuat::IDENTITY; 4];
    c64::chain(&q, 3, &mut out).unwrap();
    for n in 0..4 {
        assert_quat_close(
            out[n],
            q[3 * n + 2] * q[3 * n + 1] * q[3 * n],
            1e-15,
            "chain",
        );
    }
    c64::chain(&q[..4], 1, &mut out).unwrap();
    assert_eq!(out, q[..4]);
}

#[test]
fn empty_inputs_are_fine() {
    let mut q: [DQuat; 0] = [];
    let mut v: [DVec3; 0] = [];
    c64::rotate_each(&[], &[], &mut v).unwrap();
    c64::rotate_all(DQuat::IDENTITY, &[], &mut v).unwrap();
    c64::compose_each(&[], &[], &mut q).unwrap();
    c64::chain(&[], 3, &mut q).unwrap();
    assert_eq!(c64::normalize(&[], &mut q).unwrap(), 0.0);
    c64::prefix_product(&[], DQuat::IDENTITY, Frame::Body, &mut q).unwrap();
    c64::gyro_to_delta(&[], 0.01, &mut q).unwrap();
    assert_eq!(c64::matrix_to_quat(&[], &mut q).unwrap(), 0);
    assert_eq!(
        c64::quat_to_euler(
            &[],
            "xyz".parse().unwrap(),
            AngleUnit::Radians,
            &mut v,
            None
        )
        .unwrap(),
        0
    );
}

// ----- bad input -----

fn quats_with(n: usize, bad: &[(usize, DQuat)]) -> Vec<DQuat> {
    let mut q = uniform_dquats(1, n);
    for (i, b) in bad {
        q[*i] = *b;
    }
    q
}

#[test]
fn bad_quaternions_are_named_by_field_and_first_row() {
    let n = 50_000;
    let nan = DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0);
    let zero = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let inf = DQuat::from_xyzw(0.0, f64::INFINITY, 0.0, 1.0);
    // Several bad rows in different chunks: the first one is named.
    let q = quats_with(n, &[(40_000, nan), (20_001, zero), (33_000, inf)]);
    let v = vec![DVec3::X; n];
    let mut out = vec![DVec3::ZERO; n];
    let err = c64::rotate_each(&q, &v, &mut out).unwrap_err();
    assert_eq!(
        err,
        Error::ZeroNorm {
            field: "quats",
            row: 20_001
        }
    );
    assert_eq!(
        err.to_string(),
        "quats at row 20001 has zero norm and names no rotation"
    );
    let q = quats_with(n, &[(40_000, nan), (33_000, inf)]);
    assert_eq!(
        c64::rotate_each(&q, &v, &mut out).unwrap_err(),
        Error::NonFinite {
            field: "quats",
            row: 33_000
        }
    );
    // The same in f32 (the SIMD path) and for the inverse.
    let q32: Vec<Quat> = q.iter().map(|q| q.as_quat()).collect();
    let v32 = vec![Vec3::X; n];
    let mut o32 = vec![Vec3::ZERO; n];
    assert_eq!(
        c32::rotate_each_inverse(&q32, &v32, &mut o32).unwrap_err(),
        Error::NonFinite {
            field: "quats",
            row: 33_000
        }
    );
    // Overflowing norm in f32.
    let mut q32 = vec![Quat::IDENTITY; 10];
    q32[7] = Quat::from_xyzw(3e19, 0.0, 0.0, 1.0);
    assert_eq!(
        c32::rotate_each(&q32, &v32[..10], &mut o32[..10]).unwrap_err(),
        Error::NormOverflow {
            field: "quats",
            row: 7
        }
    );
    // Every other operation that reads quaternions.
    let q = quats_with(300, &[(299, zero)]);
    let mut qo = vec![DQuat::IDENTITY; 300];
    assert_eq!(
        c64::compose_each(&q, &q, &mut qo).unwrap_err(),
        Error::ZeroNorm {
            field: "left",
            row: 299
        }
    );
    let ok = uniform_dquats(2, 300);
    assert_eq!(
        c64::compose_each(&ok, &q, &mut qo).unwrap_err(),
        Error::ZeroNorm {
            field: "right",
            row: 299
        }
    );
    assert_eq!(
        c64::chain(&q, 3, &mut qo[..100]).unwrap_err(),
        Error::ZeroNorm {
            field: "quats",
            row: 299
        }
    );
    assert_eq!(
        c64::normalize(&q, &mut qo).unwrap_err(),
        Error::ZeroNorm {
            field: "quats",
            row: 299
        }
    );
    assert_eq!(
        c64::prefix_product(&q, DQuat::IDENTITY, Frame::Body, &mut qo).unwrap_err(),
        Error::ZeroNorm {
            field: "increments",
            row: 299
        }
    );
    assert_eq!(
        c64::prefix_product_sequential(&q, DQuat::IDENTITY, Frame::Body, &mut qo).unwrap_err(),
        Error::ZeroNorm {
            field: "increments",
            row: 299
        }
    );
    assert_eq!(
        c64::prefix_product(&ok, zero, Frame::Body, &mut qo).unwrap_err(),
        Error::ZeroNorm {
            field: "initial",
            row: 0
        }
    );
    assert_eq!(
        c64::rotate_all(nan, &[DVec3::X], &mut out[..1]).unwrap_err(),
        Error::NonFinite {
            field: "quat",
            row: 0
        }
    );
    let mut m = vec![DMat3::IDENTITY; 300];
    assert_eq!(
        c64::quat_to_matrix(&q, &mut m).unwrap_err(),
        Error::ZeroNorm {
            field: "quats",
            row: 299
        }
    );
    let mut e = vec![DVec3::ZERO; 300];
    assert_eq!(
        c64::quat_to_euler(&q, "ZYX".parse().unwrap(), AngleUnit::Radians, &mut e, None)
            .unwrap_err(),
        Error::ZeroNorm {
            field: "quats",
            row: 299
        }
    );
    assert_eq!(
        c64::quat_to_rotvec(&q, AngleUnit::Radians, &mut e).unwrap_err(),
        Error::ZeroNorm {
            field: "quats",
            row: 299
        }
    );
    let mut aa = vec![DVec4::ZERO; 300];
    assert_eq!(
        c64::quat_to_axis_angle(&q, AngleUnit::Radians, &mut aa).unwrap_err(),
        Error::ZeroNorm {
            field: "quats",
            row: 299
        }
    );
}

#[test]
fn bad_vectors_angles_matrices_and_parameters_are_refused() {
    let mut out = vec![DVec3::ZERO; 3];
    let v = [DVec3::X, DVec3::new(0.0, f64::NAN, 0.0), DVec3::Y];
    let q = [DQuat::IDENTITY; 3];
    assert_eq!(
        c64::rotate_each(&q, &v, &mut out).unwrap_err(),
        Error::NonFinite {
            field: "vectors",
            row: 1
        }
    );
    assert_eq!(
        c64::rotate_all(DQuat::IDENTITY, &v, &mut out).unwrap_err(),
        Error::NonFinite {
            field: "vectors",
            row: 1
        }
    );
    let mut qo = [DQuat::IDENTITY; 3];
    assert_eq!(
        c64::gyro_to_delta(&v, 0.01, &mut qo).unwrap_err(),
        Error::NonFinite {
            field: "gyro",
            row: 1
        }
    );
    assert!(matches!(
        c64::gyro_to_delta(&q.map(|_| DVec3::X), 0.0, &mut qo),
        Err(Error::InvalidParameter { name: "dt", .. })
    ));
    assert!(matches!(
        c64::gyro_to_delta(&q.map(|_| DVec3::X), f64::NAN, &mut qo),
        Err(Error::InvalidParameter { name: "dt", .. })
    ));
    assert_eq!(
        c64::euler_to_quat(&v, "xyz".parse().unwrap(), AngleUnit::Degrees, &mut qo).unwrap_err(),
        Error::NonFinite {
            field: "angles",
            row: 1
        }
    );
    assert_eq!(
        c64::rotvec_to_quat(&v, AngleUnit::Radians, &mut qo).unwrap_err(),
        Error::NonFinite {
            field: "rotvecs",
            row: 1
        }
    );
    let aa = [
        DVec4::new(1.0, 0.0, 0.0, 1.0),
        DVec4::ZERO,
        DVec4::new(0.0, 0.0, 0.0, 0.5),
    ];
    assert_eq!(
        c64::axis_angle_to_quat(&aa, AngleUnit::Radians, &mut qo).unwrap_err(),
        Error::ZeroNorm {
            field: "axis_angle axis",
            row: 2
        }
    );
    // Matrices: a reflection, a singular matrix, a NaN.
    let reflection = DMat3::from_diagonal(DVec3::new(1.0, 1.0, -1.0));
    let singular = DMat3::from_cols(DVec3::X, DVec3::X, DVec3::Z);
    for (bad, what) in [(reflection, "reflection"), (singular, "singular")] {
        let err = c64::matrix_to_quat(&[DMat3::IDENTITY, bad], &mut qo[..2]).unwrap_err();
        assert!(
            matches!(
                err,
                Error::NotARotation {
                    field: "matrices",
                    row: 1,
                    ..
                }
            ),
            "{what}: {err}"
        );
    }
    let nan = DMat3::from_diagonal(DVec3::new(1.0, f64::NAN, 1.0));
    assert_eq!(
        c64::matrix_to_quat(&[nan], &mut qo[..1]).unwrap_err(),
        Error::NonFinite {
            field: "matrices",
            row: 0
        }
    );
    // Lengths: both named.
    let err = c64::rotate_each(&q, &v[..2], &mut out).unwrap_err();
    assert_eq!(
        err.to_string(),
        "length mismatch: quats has 3 rows but vectors has 2"
    );
    assert!(matches!(
        c64::chain(&q, 0, &mut qo),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        c64::chain(&q, 2, &mut qo),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        c64::rotate_2d_matrix(f64::INFINITY, &[], &mut []),
        Err(Error::InvalidParameter { name: "angle", .. })
    ));
}

#[test]
fn a_slightly_non_orthogonal_f32_matrix_is_projected_and_counted() {
    let q = DQuat::from_euler(glam::EulerRot::ZYX, 0.3, -0.7, 1.1);
    let m = DMat3::from_quat(q);
    let skewed = DMat3::from_cols(m.x_axis * 1.01, m.y_axis + m.x_axis * 0.02, m.z_axis);
    let mut out = [Quat::IDENTITY; 2];
    let projected = c32::matrix_to_quat(&[m.as_mat3(), skewed.as_mat3()], &mut out).unwrap();
    assert_eq!(projected, 1);
    assert_quat_close(out[0].as_dquat(), q, 1e-6, "orthogonal f32 matrix");
    assert!(
        angle_between(out[1].as_dquat(), q) < 0.02,
        "projection stays near the rotation"
    );
}

#[test]
fn the_scan_in_place_is_the_scan_bit_for_bit() {
    use quatflux::cpu::f32 as c32;
    // Sizes across the 16,384-row scan block: empty, one, a lane ±1, a block ±1, several blocks.
    for n in [
        0usize,
        1,
        2047,
        2048,
        2049,
        16383,
        16384,
        16385,
        3 * 16384 + 5,
    ] {
        for frame in [quatflux::Frame::Body, quatflux::Frame::World] {
            let dq: Vec<glam::Quat> = (0..n)
                .map(|i| {
                    glam::Quat::from_scaled_axis(glam::Vec3::new(
                        0.01,
                        -0.02 * (i % 7) as f32,
                        0.005,
                    ))
                })
                .collect();
            let initial = glam::Quat::from_rotation_y(0.3);
            let mut out = vec![glam::Quat::NAN; n];
            c32::prefix_product(&dq, initial, frame, &mut out).unwrap();
            let mut inplace = dq.clone();
            c32::prefix_product_in_place(&mut inplace, initial, frame).unwrap();
            assert_eq!(inplace, out, "n = {n}, {frame:?}");
        }
    }
    let mut bad = vec![glam::Quat::IDENTITY; 20000];
    bad[17000] = glam::Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let e = c32::prefix_product_in_place(&mut bad, glam::Quat::IDENTITY, quatflux::Frame::Body)
        .unwrap_err();
    assert_eq!(
        e,
        quatflux::Error::ZeroNorm {
            field: "increments",
            row: 17000
        }
    );
}
