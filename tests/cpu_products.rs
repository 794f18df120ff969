//! The f32 products' own row loops (AVX, eight rows at a time, with non-temporal stores for
//! outputs of 32 MiB and more): `inverse`, `relative` in both frames, `compose_each`, `compose`
//! and `quat_to_matrix`, at every size around the eight-row body and the parallel chunks, into
//! outputs of every alignment the stores care about, bit for bit the scalar formulas written out
//! below, and the first bad row named wherever it sits.

mod common;

use common::uniform_dquats;
use glam::{Mat3, Quat};
use quatflux::cpu::f32 as c32;
use quatflux::{Error, Frame};

const SIZES: [usize; 12] = [
    0,
    1,
    7,
    8,
    9,
    15,
    16,
    17,
    31,
    16383,
    16385,
    16384 * 2 + 8 * 3 + 5,
];

/// Rows past the 32 MiB from which the kernels store non-temporally.
const LARGE: usize = (32 << 20) / 16 + 13;

/// The Hamilton product, operation for operation as the library's formula (so the bits agree:
/// Rust fuses no multiply-add on its own).
fn hamilton(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    let ([ax, ay, az, aw], [bx, by, bz, bw]) = (a, b);
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn norm2([x, y, z, w]: [f32; 4]) -> f32 {
    x * x + y * y + z * z + w * w
}

fn inverse_ref(q: Quat) -> [f32; 4] {
    let [x, y, z, w] = q.to_array();
    let inv = 1.0 / norm2([x, y, z, w]).sqrt();
    [-x * inv, -y * inv, -z * inv, w * inv]
}

fn relative_ref(a: Quat, b: Quat, frame: Frame) -> [f32; 4] {
    let [x, y, z, w] = a.to_array();
    let ca = [-x, -y, -z, w];
    let p = match frame {
        Frame::Body => hamilton(ca, b.to_array()),
        Frame::World => hamilton(b.to_array(), ca),
    };
    let inv = 1.0 / norm2(p).sqrt();
    p.map(|c| c * inv)
}

/// The rotation matrix of q/|q|, column-major, operation for operation as the library's formula.
fn matrix_ref(q: Quat) -> [f32; 9] {
    let [x, y, z, w] = q.to_array();
    let s = 2.0 / norm2([x, y, z, w]);
    let (xx, yy, zz) = (s * x * x, s * y * y, s * z * z);
    let (xy, xz, yz) = (s * x * y, s * x * z, s * y * z);
    let (wx, wy, wz) = (s * w * x, s * w * y, s * w * z);
    [
        1.0 - (yy + zz),
        xy + wz,
        xz - wy,
        xy - wz,
        1.0 - (xx + zz),
        yz + wx,
        xz + wy,
        yz - wx,
        1.0 - (xx + yy),
    ]
}

/// Matrices into an output starting `shift` rows into its buffer (a `Mat3` is 4-byte aligned
/// and 36 bytes long, so shifts 0–3 put row 0 at each 16-byte offset the stores can meet).
fn check_matrices(n: usize, shift: usize) {
    let q = quats(n as u64 * 3 + 7, n, 1.7);
    let mut buf = vec![Mat3::NAN; n + shift];
    let out = &mut buf[shift..];
    c32::quat_to_matrix(&q, out).unwrap();
    for (i, m) in out.iter().enumerate() {
        let got = m.to_cols_array().map(f32::to_bits);
        assert_eq!(
            got,
            matrix_ref(q[i]).map(f32::to_bits),
            "matrix n={n} row {i}"
        );
    }
}

fn quats(seed: u64, n: usize, scale: f32) -> Vec<Quat> {
    uniform_dquats(seed, n)
        .iter()
        .map(|q| q.as_quat() * scale)
        .collect()
}

fn bits(q: &[Quat]) -> Vec<[u32; 4]> {
    q.iter().map(|q| q.to_array().map(f32::to_bits)).collect()
}

/// Runs every product on `n` rows into an output starting `shift` rows into its buffer (so both
/// 16-byte offsets of a 32-byte line are covered) and compares each row with the formulas.
fn check_size(n: usize, shift: usize) {
    let a = quats(n as u64 * 2 + 1, n, 2.5);
    let b = quats(n as u64 * 2 + 2, n, 0.75);
    let mut buf = vec![Quat::NAN; n + shift];
    let out = &mut buf[shift..];
    let expect = |f: &dyn Fn(usize) -> [f32; 4]| -> Vec<[u32; 4]> {
        (0..n).map(|i| f(i).map(f32::to_bits)).collect()
    };

    c32::inverse(&a, out).unwrap();
    assert_eq!(bits(out), expect(&|i| inverse_ref(a[i])), "inverse n={n}");
    for frame in [Frame::Body, Frame::World] {
        out.fill(Quat::NAN);
        c32::relative(&a, &b, frame, out).unwrap();
        let want = expect(&|i| relative_ref(a[i], b[i], frame));
        assert_eq!(bits(out), want, "relative {frame:?} n={n}");
    }
    let product = expect(&|i| hamilton(a[i].to_array(), b[i].to_array()));
    out.fill(Quat::NAN);
    c32::compose_each(&a, &b, out).unwrap();
    assert_eq!(bits(out), product, "compose_each n={n}");
    out.fill(Quat::NAN);
    c32::compose(&a, &b, out).unwrap();
    assert_eq!(bits(out), product, "compose n={n}");
}

#[test]
fn the_products_are_the_scalar_formulas_bit_for_bit_at_every_size_and_alignment() {
    for n in SIZES {
        for shift in [0, 1] {
            check_size(n, shift);
        }
    }
}

#[test]
fn matrices_are_the_scalar_formula_bit_for_bit_at_every_size_and_alignment() {
    for n in SIZES {
        for shift in 0..4 {
            check_matrices(n, shift);
        }
    }
}

#[test]
fn outputs_stored_non_temporally_are_the_same_bits_at_both_alignments() {
    for shift in [0, 1] {
        check_size(LARGE, shift);
    }
    // 32 MiB of matrices, from each 16-byte offset of row 0.
    for shift in 0..4 {
        check_matrices((32 << 20) / 36 + 11, shift);
    }
}

#[test]
fn the_first_bad_row_is_named_wherever_it_sits_in_the_eight_row_body() {
    let n = 61;
    for bad in [0, 1, 7, 8, 15, 32, 55, 56, 59] {
        let mut q = vec![Quat::from_xyzw(0.1, 0.2, 0.3, 0.9); n];
        q[bad] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        q[n - 1] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        let ok = vec![Quat::IDENTITY; n];
        let mut out = vec![Quat::IDENTITY; n];
        let zero = |field| Error::ZeroNorm { field, row: bad };
        assert_eq!(c32::inverse(&q, &mut out), Err(zero("quats")), "bad {bad}");
        for frame in [Frame::Body, Frame::World] {
            assert_eq!(c32::relative(&q, &ok, frame, &mut out), Err(zero("from")));
            assert_eq!(c32::relative(&ok, &q, frame, &mut out), Err(zero("to")));
        }
        assert_eq!(c32::compose_each(&ok, &q, &mut out), Err(zero("right")));
        assert_eq!(c32::compose(&q, &ok, &mut out), Err(zero("left")));
        let mut m = vec![Mat3::IDENTITY; n];
        assert_eq!(c32::quat_to_matrix(&q, &mut m), Err(zero("quats")));
    }
}

#[test]
fn a_bad_row_far_into_a_non_temporal_output_is_named() {
    let bad = LARGE - 20;
    let mut q = vec![Quat::from_xyzw(0.1, 0.2, 0.3, 0.9); LARGE];
    q[bad] = Quat::from_xyzw(0.0, f32::INFINITY, 0.0, 1.0);
    let ok = vec![Quat::IDENTITY; LARGE];
    let mut out = vec![Quat::IDENTITY; LARGE];
    let inf = |field| Error::NonFinite { field, row: bad };
    assert_eq!(c32::inverse(&q, &mut out), Err(inf("quats")));
    assert_eq!(
        c32::relative(&ok, &q, Frame::Body, &mut out),
        Err(inf("to"))
    );
    assert_eq!(c32::compose_each(&q, &ok, &mut out), Err(inf("left")));
    let mut m = vec![Mat3::IDENTITY; LARGE];
    assert_eq!(c32::quat_to_matrix(&q, &mut m), Err(inf("quats")));
}
