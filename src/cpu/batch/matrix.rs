//! Conversions between quaternions and rotation matrices, with the projection of a
//! non-orthogonal matrix onto the nearest rotation.

use rayon::prelude::*;

use super::check::{CHUNK, avx2_dispatch, check_quat, norm_ok, par_map1, stores_stream, stream};
use super::product::norm2;
use super::{Mat3, ORTHOGONAL_TOL, Quat, Real, Vec3, narrow_quat, widen_mat3};
use crate::error::{Error, Result, check_len};

/// The rotation matrix of q/|q| (column-major glam matrix; `m * v` rotates v).
#[inline(always)]
pub(super) fn quat_to_matrix_row(q: Quat) -> Mat3 {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    let s = 2.0 / norm2(q);
    let (xx, yy, zz) = (s * x * x, s * y * y, s * z * z);
    let (xy, xz, yz) = (s * x * y, s * x * z, s * y * z);
    let (wx, wy, wz) = (s * w * x, s * w * y, s * w * z);
    Mat3::from_cols(
        Vec3::new(1.0 - (yy + zz), xy + wz, xz - wy),
        Vec3::new(xy - wz, 1.0 - (xx + zz), yz + wx),
        Vec3::new(xz + wy, yz - wx, 1.0 - (xx + yy)),
    )
}

/// Converts quaternions to rotation matrices (glam's column-major `Mat3`: `m * v` rotates v).
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn quat_to_matrix(quats: &[Quat], out: &mut [Mat3]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    let diagnose = |row, q: &Quat| check_quat("quats", row, *q);
    if stores_stream::<Mat3>(out.len()) {
        par_map1(quats, out, super::quat_to_matrix_each::<true>, diagnose)
    } else {
        par_map1(quats, out, super::quat_to_matrix_each::<false>, diagnose)
    }
}

// The portable row loop of [`quat_to_matrix`] (the twin of the precision's `quat_to_matrix_each`).
avx2_dispatch!(pub(super) fn quat_to_matrix_kernel(quats: &[Quat], out: &mut [Mat3]) -> bool => quat_to_matrix_kernel_lanes);

/// The row loop of [`quat_to_matrix`]: [`quat_to_matrix_row`] on arrays (so that it vectorizes
/// across rows, with the validation in the same pass); false when a norm is out of range.
#[inline(always)]
fn quat_to_matrix_kernel_lanes(quats: &[Quat], out: &mut [Mat3]) -> bool {
    let pq: &[[Real; 4]] = bytemuck::cast_slice(quats);
    let po: &mut [[Real; 9]] = bytemuck::cast_slice_mut(out);
    let mut ok = true;
    stream(pq.len().min(po.len()), pq, pq, |i| {
        let [x, y, z, w] = pq[i];
        let n2 = x * x + y * y + z * z + w * w;
        let s = 2.0 / n2;
        let (xx, yy, zz) = (s * x * x, s * y * y, s * z * z);
        let (xy, xz, yz) = (s * x * y, s * x * z, s * y * z);
        let (wx, wy, wz) = (s * w * x, s * w * y, s * w * z);
        let m = [
            1.0 - (yy + zz),
            xy + wz,
            xz - wy,
            xy - wz,
            1.0 - (xx + zz),
            yz + wx,
            xz + wy,
            yz - wx,
            1.0 - (xx + yy),
        ];
        po[i] = m;
        // A norm in range gives finite entries (each at most 2·|q|²·s = 4 in size).
        ok &= norm_ok(n2);
    });
    ok
}

/// The quaternion of an orthogonal matrix, as scipy computes it: from the largest of the
/// diagonal and the trace (Shepperd's choice), then normalized.
fn orthogonal_matrix_to_quat(m: Mat3) -> Quat {
    // `e(r, c)` is row r, column c.
    let e = |r: usize, c: usize| m.col(c)[r];
    let trace = e(0, 0) + e(1, 1) + e(2, 2);
    let decision = [e(0, 0), e(1, 1), e(2, 2), trace];
    let mut choice = 0;
    for (i, d) in decision.iter().enumerate() {
        if *d > decision[choice] {
            choice = i;
        }
    }
    let mut q = [0.0; 4];
    if choice == 3 {
        q = [
            e(2, 1) - e(1, 2),
            e(0, 2) - e(2, 0),
            e(1, 0) - e(0, 1),
            1.0 + trace,
        ];
    } else {
        let i = choice;
        let j = (i + 1) % 3;
        let k = (j + 1) % 3;
        q[i] = 1.0 - trace + 2.0 * e(i, i);
        q[j] = e(j, i) + e(i, j);
        q[k] = e(k, i) + e(i, k);
        q[3] = e(k, j) - e(j, k);
    }
    Quat::from_array(q).normalize()
}

/// The nearest rotation (Frobenius norm) to a matrix of positive determinant: the orthogonal
/// factor of its polar decomposition, by the scaled Newton iteration `X ← (γX + X⁻ᵀ/γ)/2`
/// in f64. `None` when it does not converge (a matrix too close to singular).
fn nearest_rotation(m: glam::DMat3) -> Option<glam::DMat3> {
    let mut x = m;
    for _ in 0..100 {
        let inv_t = x.inverse().transpose();
        let frob = |a: glam::DMat3| {
            let (c0, c1, c2) = (a.x_axis, a.y_axis, a.z_axis);
            (c0.length_squared() + c1.length_squared() + c2.length_squared()).sqrt()
        };
        let gamma = (frob(inv_t) / frob(x)).sqrt();
        if !gamma.is_finite() {
            return None;
        }
        let next = (x * gamma + inv_t * (1.0 / gamma)) * 0.5;
        let change = frob(next - x);
        x = next;
        if change <= 1e-15 {
            return Some(x);
        }
    }
    // Newton converges quadratically: 100 steps without settling means a degenerate input.
    let err = (x.transpose() * x - glam::DMat3::IDENTITY)
        .abs()
        .to_cols_array()
        .into_iter()
        .fold(0.0, f64::max);
    (err < 1e-12).then_some(x)
}

/// Converts matrices to quaternions, and returns how many rows had to be projected onto the
/// nearest rotation first (a matrix whose `mᵀm` differs from identity by more than
/// `ORTHOGONAL_TOL` in some entry).
///
/// # Errors
/// Mismatched lengths; a matrix that is not finite, has a determinant ≤ 0 (a reflection or a
/// singular matrix), or is too close to singular to project.
pub fn matrix_to_quat(matrices: &[Mat3], out: &mut [Quat]) -> Result<usize> {
    check_len("matrices", matrices.len(), "out", out.len())?;
    let results: Vec<(usize, Option<Error>)> = out
        .par_chunks_mut(CHUNK)
        .zip(matrices.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (o, m))| {
            let mut projected = 0;
            for (i, (m, o)) in m.iter().zip(o.iter_mut()).enumerate() {
                let row = c * CHUNK + i;
                let field = "matrices";
                if !m.is_finite() {
                    return (projected, Some(Error::NonFinite { field, row }));
                }
                if m.determinant() <= 0.0 {
                    let reason =
                        "its determinant is not positive (a reflection or a singular matrix)";
                    return (projected, Some(Error::NotARotation { field, row, reason }));
                }
                let gram = m.transpose() * *m - Mat3::IDENTITY;
                let err = gram.abs().to_cols_array().into_iter().fold(0.0, Real::max);
                if err <= ORTHOGONAL_TOL {
                    *o = orthogonal_matrix_to_quat(*m);
                } else {
                    let Some(r) = nearest_rotation(widen_mat3(*m)) else {
                        let reason = "it is too close to singular to project onto a rotation";
                        return (projected, Some(Error::NotARotation { field, row, reason }));
                    };
                    *o = narrow_quat(glam::DQuat::from_mat3(&r).normalize());
                    projected += 1;
                }
            }
            (projected, None)
        })
        .collect();
    let mut projected = 0;
    for (p, e) in results {
        if let Some(e) = e {
            return Err(e);
        }
        projected += p;
    }
    Ok(projected)
}
