//! Bad input that must be refused by field and first row.

use crate::common::{angle_between, assert_quat_close, uniform_dquats};
use glam::{DMat3, DQuat, DVec3, DVec4, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, Error, Frame};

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
    for (name, op, want) in READS_QUATS {
        assert_eq!(op(&q), *want, "{name}");
    }
}

/// An operation on 300 quaternions whose last is zero, and the error it returns.
type QuatOp = fn(&[DQuat]) -> Error;

const fn zero_norm(field: &'static str, row: usize) -> Error {
    Error::ZeroNorm { field, row }
}

/// Every operation that reads quaternions (or a quaternion parameter), with the error that names
/// the bad one.
const READS_QUATS: &[(&str, QuatOp, Error)] = &[
    (
        "compose_each, left",
        |q| c64::compose_each(q, q, &mut vec![DQuat::IDENTITY; 300]).unwrap_err(),
        zero_norm("left", 299),
    ),
    (
        "compose_each, right",
        |q| {
            c64::compose_each(&uniform_dquats(2, 300), q, &mut vec![DQuat::IDENTITY; 300])
                .unwrap_err()
        },
        zero_norm("right", 299),
    ),
    (
        "chain",
        |q| c64::chain(q, 3, &mut [DQuat::IDENTITY; 100]).unwrap_err(),
        zero_norm("quats", 299),
    ),
    (
        "normalize",
        |q| c64::normalize(q, &mut vec![DQuat::IDENTITY; 300]).unwrap_err(),
        zero_norm("quats", 299),
    ),
    (
        "prefix_product",
        |q| {
            c64::prefix_product(
                q,
                DQuat::IDENTITY,
                Frame::Body,
                &mut vec![DQuat::IDENTITY; 300],
            )
            .unwrap_err()
        },
        zero_norm("increments", 299),
    ),
    (
        "prefix_product_sequential",
        |q| {
            c64::prefix_product_sequential(
                q,
                DQuat::IDENTITY,
                Frame::Body,
                &mut vec![DQuat::IDENTITY; 300],
            )
            .unwrap_err()
        },
        zero_norm("increments", 299),
    ),
    (
        "prefix_product, a zero initial",
        |_| {
            let zero = DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0);
            c64::prefix_product(
                &uniform_dquats(2, 300),
                zero,
                Frame::Body,
                &mut vec![DQuat::IDENTITY; 300],
            )
            .unwrap_err()
        },
        zero_norm("initial", 0),
    ),
    (
        "rotate_all, a NaN quaternion",
        |_| {
            let nan = DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0);
            c64::rotate_all(nan, &[DVec3::X], &mut [DVec3::ZERO]).unwrap_err()
        },
        Error::NonFinite {
            field: "quat",
            row: 0,
        },
    ),
    (
        "quat_to_matrix",
        |q| c64::quat_to_matrix(q, &mut vec![DMat3::IDENTITY; 300]).unwrap_err(),
        zero_norm("quats", 299),
    ),
    (
        "quat_to_euler",
        |q| {
            let zyx = "ZYX".parse().unwrap();
            c64::quat_to_euler(
                q,
                zyx,
                AngleUnit::Radians,
                &mut vec![DVec3::ZERO; 300],
                None,
            )
            .unwrap_err()
        },
        zero_norm("quats", 299),
    ),
    (
        "quat_to_rotvec",
        |q| c64::quat_to_rotvec(q, AngleUnit::Radians, &mut vec![DVec3::ZERO; 300]).unwrap_err(),
        zero_norm("quats", 299),
    ),
    (
        "quat_to_axis_angle",
        |q| {
            c64::quat_to_axis_angle(q, AngleUnit::Radians, &mut vec![DVec4::ZERO; 300]).unwrap_err()
        },
        zero_norm("quats", 299),
    ),
];

/// An operation on three rows whose middle one is bad (vectors, rates or angles with a NaN, or
/// axis–angle rows whose last axis is zero), and the error it returns.
type RowsOp = fn(&[DVec3]) -> Error;

/// Every operation that reads vectors, rates or angles, with the error that names the bad row.
const READS_VECTORS: &[(&str, RowsOp, Error)] = &[
    (
        "rotate_each",
        |v| c64::rotate_each(&[DQuat::IDENTITY; 3], v, &mut [DVec3::ZERO; 3]).unwrap_err(),
        Error::NonFinite {
            field: "vectors",
            row: 1,
        },
    ),
    (
        "rotate_all",
        |v| c64::rotate_all(DQuat::IDENTITY, v, &mut [DVec3::ZERO; 3]).unwrap_err(),
        Error::NonFinite {
            field: "vectors",
            row: 1,
        },
    ),
    (
        "gyro_to_delta",
        |v| c64::gyro_to_delta(v, 0.01, &mut [DQuat::IDENTITY; 3]).unwrap_err(),
        Error::NonFinite {
            field: "gyro",
            row: 1,
        },
    ),
    (
        "euler_to_quat",
        |v| {
            let xyz = "xyz".parse().unwrap();
            c64::euler_to_quat(v, xyz, AngleUnit::Degrees, &mut [DQuat::IDENTITY; 3]).unwrap_err()
        },
        Error::NonFinite {
            field: "angles",
            row: 1,
        },
    ),
    (
        "rotvec_to_quat",
        |v| c64::rotvec_to_quat(v, AngleUnit::Radians, &mut [DQuat::IDENTITY; 3]).unwrap_err(),
        Error::NonFinite {
            field: "rotvecs",
            row: 1,
        },
    ),
    (
        "axis_angle_to_quat, a zero axis",
        |_| {
            let aa = [
                DVec4::new(1.0, 0.0, 0.0, 1.0),
                DVec4::ZERO,
                DVec4::new(0.0, 0.0, 0.0, 0.5),
            ];
            c64::axis_angle_to_quat(&aa, AngleUnit::Radians, &mut [DQuat::IDENTITY; 3]).unwrap_err()
        },
        Error::ZeroNorm {
            field: "axis_angle axis",
            row: 2,
        },
    ),
];

/// A call with a parameter out of range.
type BadCall = fn() -> Result<(), Error>;

/// Calls with a parameter out of range, and the parameter's name (`None`: any name).
const BAD_PARAMETERS: &[(&str, BadCall, Option<&str>)] = &[
    (
        "gyro_to_delta, dt = 0",
        || c64::gyro_to_delta(&[DVec3::X; 3], 0.0, &mut [DQuat::IDENTITY; 3]),
        Some("dt"),
    ),
    (
        "gyro_to_delta, dt = NaN",
        || c64::gyro_to_delta(&[DVec3::X; 3], f64::NAN, &mut [DQuat::IDENTITY; 3]),
        Some("dt"),
    ),
    (
        "chain, K = 0",
        || c64::chain(&[DQuat::IDENTITY; 3], 0, &mut [DQuat::IDENTITY; 3]),
        None,
    ),
    (
        "chain, 3 rows not a multiple of K = 2",
        || c64::chain(&[DQuat::IDENTITY; 3], 2, &mut [DQuat::IDENTITY; 3]),
        None,
    ),
    (
        "rotate_2d_matrix, an infinite angle",
        || c64::rotate_2d_matrix(f64::INFINITY, &[], &mut []),
        Some("angle"),
    ),
];

#[test]
fn bad_vectors_angles_matrices_and_parameters_are_refused() {
    let mut out = vec![DVec3::ZERO; 3];
    let v = [DVec3::X, DVec3::new(0.0, f64::NAN, 0.0), DVec3::Y];
    let q = [DQuat::IDENTITY; 3];
    for (name, op, want) in READS_VECTORS {
        assert_eq!(op(&v), *want, "{name}");
    }
    let mut qo = [DQuat::IDENTITY; 3];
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
    for (case, call, want) in BAD_PARAMETERS {
        match call() {
            Err(Error::InvalidParameter { name, .. }) => {
                assert!(want.is_none_or(|w| w == name), "{case}: names {name}");
            }
            other => panic!("{case}: {other:?}"),
        }
    }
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
