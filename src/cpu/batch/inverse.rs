//! Inverses, relative rotations and the broadcasting products: one row of either input may
//! stand for every row of the other (scipy's N-against-1 broadcasting).

use super::check::{check_quat, check_vec3, finite3, norm_ok, par_map1, par_map2, rows, rows2};
use super::product::{hamilton, norm2, renormalize};
use super::rotate::rotate_row;
use super::{Quat, Vec3};
use crate::convention::Frame;
use crate::error::{Result, check_len};

/// The row count of a broadcast of `a` against `b`: both of one length, or one of them a single
/// row standing for every row of the other; `out` must have that many rows.
pub(super) fn broadcast_len(
    a_name: &'static str,
    a: usize,
    b_name: &'static str,
    b: usize,
    out: usize,
) -> Result<usize> {
    let n = match (a, b) {
        (1, n) | (n, 1) => n,
        _ => {
            check_len(a_name, a, b_name, b)?;
            a
        }
    };
    check_len(if a == n { a_name } else { b_name }, n, "out", out)?;
    Ok(n)
}

/// Runs `row` over the pairs of a broadcast of `a` against `b` (lengths checked by
/// [`broadcast_len`]), naming the first bad row with `diagnose_a` / `diagnose_b`; the single row
/// of a broadcast is checked first, as row 0 of its input.
pub(super) fn par_broadcast<A: Copy + Sync + Send, B: Copy + Sync + Send, O: Send>(
    a: &[A],
    b: &[B],
    out: &mut [O],
    row: impl Fn(A, B) -> (O, bool) + Sync + Send,
    diagnose_a: impl Fn(usize, &A) -> Result<()> + Sync + Send,
    diagnose_b: impl Fn(usize, &B) -> Result<()> + Sync + Send,
) -> Result<()> {
    if out.is_empty() {
        return Ok(());
    }
    if a.len() == out.len() && b.len() == out.len() {
        return par_map2(a, b, out, rows2(row), |r, x, y| {
            diagnose_a(r, x)?;
            diagnose_b(r, y)
        });
    }
    if a.len() == 1 {
        let one = a[0];
        diagnose_a(0, &one)?;
        par_map1(b, out, rows(|y| row(one, y)), diagnose_b)
    } else {
        let one = b[0];
        diagnose_b(0, &one)?;
        par_map1(a, out, rows(|x| row(x, one)), diagnose_a)
    }
}

/// The conjugate `(−x, −y, −z, w)`.
#[inline(always)]
pub(super) fn conjugate(q: Quat) -> Quat {
    Quat::from_xyzw(-q.x, -q.y, -q.z, q.w)
}

/// The inverse rotation of each quaternion: `out[i] = q[i]* / |q[i]|` (unit; scipy `inv()`).
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn inverse(quats: &[Quat], out: &mut [Quat]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    par_map1(
        quats,
        out,
        rows(|q: Quat| {
            let n2 = norm2(q);
            let r = renormalize(conjugate(q));
            (r, norm_ok(n2) & r.is_finite())
        }),
        |row, q| check_quat("quats", row, *q),
    )
}

/// The rotation of each `to` relative to its `from`, unit: in the body frame `from⁻¹ ⊗ to` (`to`
/// seen from `from`, scipy `a.inv() * b`), in the world frame `to ⊗ from⁻¹`. One row of either
/// stands for every row of the other.
///
/// # Errors
/// Lengths that neither match nor broadcast; a quaternion that is not finite or has zero norm.
pub fn relative(from: &[Quat], to: &[Quat], frame: Frame, out: &mut [Quat]) -> Result<()> {
    broadcast_len("from", from.len(), "to", to.len(), out.len())?;
    // |a* ⊗ b| = |a|·|b|: one normalization of the product serves both inputs.
    let row = move |a: Quat, b: Quat| {
        let p = match frame {
            Frame::Body => hamilton(conjugate(a), b),
            Frame::World => hamilton(b, conjugate(a)),
        };
        let n2 = norm2(a) * norm2(b);
        let r = renormalize(p);
        (r, norm_ok(n2) & r.is_finite())
    };
    par_broadcast(
        from,
        to,
        out,
        row,
        |r, q| check_quat("from", r, *q),
        |r, q| check_quat("to", r, *q),
    )
}

/// The raw Hamilton product `out[i] = left[i] ⊗ right[i]` (`right[i]` applied first), one row of
/// either standing for every row of the other: [`compose_each`](super::compose_each) with
/// broadcasting.
///
/// # Errors
/// Lengths that neither match nor broadcast; an input that is not finite or has zero norm.
pub fn compose(left: &[Quat], right: &[Quat], out: &mut [Quat]) -> Result<()> {
    broadcast_len("left", left.len(), "right", right.len(), out.len())?;
    par_broadcast(
        left,
        right,
        out,
        |a, b| {
            let value = hamilton(a, b);
            (value, norm_ok(norm2(value)))
        },
        |r, q| check_quat("left", r, *q),
        |r, q| check_quat("right", r, *q),
    )
}

fn rotate_vector_impl(quats: &[Quat], vector: Vec3, out: &mut [Vec3], inverse: bool) -> Result<()> {
    check_vec3("vector", 0, vector)?;
    check_len("quats", quats.len(), "out", out.len())?;
    par_map1(
        quats,
        out,
        rows(|q: Quat| {
            let q = if inverse { conjugate(q) } else { q };
            let (r, n2) = rotate_row(q, vector);
            (r, norm_ok(n2) & finite3(r))
        }),
        |row, q| check_quat("quats", row, *q),
    )
}

/// Rotates one vector by each quaternion: `out[i] = q[i] ⊗ v ⊗ q[i]*` (scipy `r.apply(v)` with
/// N rotations and one vector).
///
/// # Errors
/// Mismatched lengths; a vector that is not finite; a quaternion that is not finite or has zero norm.
pub fn rotate_vector(quats: &[Quat], vector: Vec3, out: &mut [Vec3]) -> Result<()> {
    rotate_vector_impl(quats, vector, out, false)
}

/// Rotates one vector by the inverse of each quaternion: `out[i] = q[i]* ⊗ v ⊗ q[i]`.
///
/// # Errors
/// As [`rotate_vector`].
pub fn rotate_vector_inverse(quats: &[Quat], vector: Vec3, out: &mut [Vec3]) -> Result<()> {
    rotate_vector_impl(quats, vector, out, true)
}

/// Rotates vectors by quaternions, `out[i] = q[i] ⊗ v[i] ⊗ q[i]*`, one row of either standing
/// for every row of the other: [`rotate_each`](super::rotate_each),
/// [`rotate_all`](super::rotate_all) (one quaternion) or [`rotate_vector`] (one vector).
///
/// # Errors
/// Lengths that neither match nor broadcast; a quaternion that is not finite or has zero norm;
/// a vector that is not finite.
pub fn rotate(quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    broadcast_len("quats", quats.len(), "vectors", vectors.len(), out.len())?;
    match (quats.len(), vectors.len()) {
        (1, n) if n != 1 => {
            super::rotate_all(quats[0], vectors, out).map_err(|e| e.rename_field("quat", "quats"))
        }
        (n, 1) if n != 1 => {
            rotate_vector(quats, vectors[0], out).map_err(|e| e.rename_field("vector", "vectors"))
        }
        _ => super::rotate_each(quats, vectors, out),
    }
}
