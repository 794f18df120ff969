//! Rigid transforms (scipy `RigidTransform`): a pose is a rotation q and a translation t, and
//! maps a point p to `p′ = R(q)·p + t` (rotation first, then translation). Poses travel as two
//! slices of one length, quaternions and translations.

use rayon::prelude::*;

use super::check::{CHUNK, check_quat, check_vec3, finite3, first_error, norm_ok};
use super::inverse::{broadcast_len, conjugate};
use super::product::{hamilton, norm2, renormalize};
use super::rotate::rotate_row;
use super::{Quat, Vec3};
use crate::error::{Error, Result, check_len};

/// The index into an input of `len` rows for output row `i` of a broadcast (one row stands for all).
#[inline(always)]
fn at(len: usize, i: usize) -> usize {
    if len == 1 { 0 } else { i }
}

/// The first bad row of a pose input (quaternion then translation), for rows `range`.
fn check_poses(
    names: (&'static str, &'static str),
    quats: &[Quat],
    translations: &[Vec3],
    range: std::ops::Range<usize>,
) -> Result<()> {
    for r in range {
        check_quat(names.0, r, quats[r])?;
        check_vec3(names.1, r, translations[r])?;
    }
    Ok(())
}

/// Runs `row` for every output row `i` in parallel chunks; a chunk it flags is re-checked with
/// `diagnose(range of output rows)`, whose first error is the call's.
fn par_rows<O: Send, P: Send>(
    out: &mut [O],
    extra: &mut [P],
    row: impl Fn(usize) -> (O, P, bool) + Sync + Send,
    diagnose: impl Fn(std::ops::Range<usize>) -> Result<()> + Sync + Send,
) -> Result<()> {
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(extra.par_chunks_mut(CHUNK))
        .enumerate()
        .filter_map(|(c, (o, e))| {
            let first = c * CHUNK;
            let mut ok = true;
            for (k, (o, e)) in o.iter_mut().zip(e.iter_mut()).enumerate() {
                let (a, b, fine) = row(first + k);
                *o = a;
                *e = b;
                ok &= fine;
            }
            if ok {
                None
            } else {
                diagnose(first..first + o.len()).err()
            }
        });
    first_error(errors)
}

fn transform_impl(
    quats: &[Quat],
    translations: &[Vec3],
    points: &[Vec3],
    out: &mut [Vec3],
    inverse: bool,
) -> Result<()> {
    check_len("quats", quats.len(), "translations", translations.len())?;
    let n = broadcast_len("quats", quats.len(), "points", points.len(), out.len())?;
    let (m, p) = (quats.len(), points.len());
    if m == n && p == n {
        return transform_each(quats, translations, points, out, inverse);
    }
    let row = |i: usize| {
        let (q, t, v) = (quats[at(m, i)], translations[at(m, i)], points[at(p, i)]);
        let (r, n2) = if inverse {
            rotate_row(conjugate(q), v - t)
        } else {
            let (r, n2) = rotate_row(q, v);
            (r + t, n2)
        };
        (r, (), norm_ok(n2) & finite3(r))
    };
    let diagnose = |range: std::ops::Range<usize>| {
        for i in range {
            check_poses(
                ("quats", "translations"),
                quats,
                translations,
                at(m, i)..at(m, i) + 1,
            )?;
            check_vec3("points", at(p, i), points[at(p, i)])?;
        }
        Ok(())
    };
    let mut units = vec![(); n];
    par_rows(out, &mut units, row, diagnose)
}

/// [`transform_impl`] with one pose per point: zipped chunks, so the row loop is straight-line
/// code without the broadcast's index arithmetic.
fn transform_each(
    quats: &[Quat],
    translations: &[Vec3],
    points: &[Vec3],
    out: &mut [Vec3],
    inverse: bool,
) -> Result<()> {
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(quats.par_chunks(CHUNK))
        .zip(translations.par_chunks(CHUNK).zip(points.par_chunks(CHUNK)))
        .enumerate()
        .filter_map(|(c, ((o, q), (t, v)))| {
            let mut ok = true;
            for (((o, q), t), v) in o.iter_mut().zip(q).zip(t).zip(v) {
                let (r, n2) = if inverse {
                    rotate_row(conjugate(*q), *v - *t)
                } else {
                    let (r, n2) = rotate_row(*q, *v);
                    (r + *t, n2)
                };
                *o = r;
                ok &= norm_ok(n2) & finite3(r);
            }
            if ok {
                return None;
            }
            (0..o.len()).find_map(|i| {
                let r = c * CHUNK + i;
                check_poses(("quats", "translations"), quats, translations, r..r + 1)
                    .and_then(|()| check_vec3("points", r, points[r]))
                    .err()
            })
        });
    first_error(errors)
}

/// Applies each pose to its point, `out[i] = R(q[i])·p[i] + t[i]` (scipy `RigidTransform.apply`);
/// one pose may stand for every point, or one point for every pose.
///
/// # Errors
/// `quats` and `translations` of different lengths; poses and points whose lengths neither match
/// nor broadcast; a quaternion that is not finite or has zero norm; a translation or point that
/// is not finite.
pub fn transform(
    quats: &[Quat],
    translations: &[Vec3],
    points: &[Vec3],
    out: &mut [Vec3],
) -> Result<()> {
    transform_impl(quats, translations, points, out, false)
}

/// Applies the inverse of each pose, `out[i] = R(q[i])⁻¹·(p[i] − t[i])` (scipy
/// `apply(inverse=True)`), broadcasting as [`transform`] does.
///
/// # Errors
/// As [`transform`].
pub fn transform_inverse(
    quats: &[Quat],
    translations: &[Vec3],
    points: &[Vec3],
    out: &mut [Vec3],
) -> Result<()> {
    transform_impl(quats, translations, points, out, true)
}

/// `a ∘ b`, b applied first: `(q_a ⊗ q_b, R(q_a)·t_b + t_a)`, the quaternion unit.
#[inline(always)]
fn compose_pose(qa: Quat, ta: Vec3, qb: Quat, tb: Vec3) -> (Quat, Vec3, bool) {
    let (rt, n2) = rotate_row(qa, tb);
    let q = renormalize(hamilton(qa, qb));
    let t = rt + ta;
    (
        q,
        t,
        norm_ok(n2) & norm_ok(norm2(qb)) & q.is_finite() & finite3(t),
    )
}

/// Composes each pair of poses, `right` applied first (scipy `left * right`): rotation
/// `q_l ⊗ q_r` (unit), translation `R(q_l)·t_r + t_l`. One pose of either side stands for every
/// pose of the other.
///
/// # Errors
/// A side whose quaternions and translations differ in length; sides whose lengths neither
/// match nor broadcast; outputs of another length; a bad quaternion or translation.
pub fn pose_compose(
    left_quats: &[Quat],
    left_translations: &[Vec3],
    right_quats: &[Quat],
    right_translations: &[Vec3],
    out_quats: &mut [Quat],
    out_translations: &mut [Vec3],
) -> Result<()> {
    check_len(
        "left_quats",
        left_quats.len(),
        "left_translations",
        left_translations.len(),
    )?;
    check_len(
        "right_quats",
        right_quats.len(),
        "right_translations",
        right_translations.len(),
    )?;
    check_len(
        "out quats",
        out_quats.len(),
        "out translations",
        out_translations.len(),
    )?;
    let (l, r) = (left_quats.len(), right_quats.len());
    broadcast_len("left_quats", l, "right_quats", r, out_quats.len())?;
    let row = |i: usize| {
        let (a, b) = (at(l, i), at(r, i));
        compose_pose(
            left_quats[a],
            left_translations[a],
            right_quats[b],
            right_translations[b],
        )
    };
    let diagnose = |range: std::ops::Range<usize>| {
        for i in range {
            let (a, b) = (at(l, i), at(r, i));
            check_poses(
                ("left_quats", "left_translations"),
                left_quats,
                left_translations,
                a..a + 1,
            )?;
            check_poses(
                ("right_quats", "right_translations"),
                right_quats,
                right_translations,
                b..b + 1,
            )?;
        }
        Ok(())
    };
    par_rows(out_quats, out_translations, row, diagnose)
}

/// The inverse of each pose (scipy `inv()`): rotation `q*/|q|`, translation `−R(q)⁻¹·t`.
///
/// # Errors
/// Inputs or outputs of different lengths; a bad quaternion or translation.
pub fn pose_invert(
    quats: &[Quat],
    translations: &[Vec3],
    out_quats: &mut [Quat],
    out_translations: &mut [Vec3],
) -> Result<()> {
    check_len("quats", quats.len(), "translations", translations.len())?;
    check_len("quats", quats.len(), "out", out_quats.len())?;
    check_len(
        "out quats",
        out_quats.len(),
        "out translations",
        out_translations.len(),
    )?;
    let row = |i: usize| {
        let inv = conjugate(quats[i]);
        let (rt, n2) = rotate_row(inv, translations[i]);
        let q = renormalize(inv);
        (q, -rt, norm_ok(n2) & q.is_finite() & finite3(rt))
    };
    par_rows(out_quats, out_translations, row, |range| {
        check_poses(("quats", "translations"), quats, translations, range)
    })
}

/// Chains each row of `k` poses, the first applied first: `out[n] = P[n·k + k−1] ∘ … ∘ P[n·k]`
/// (quaternions unit).
///
/// # Errors
/// `k` = 0; inputs that do not split into rows of `k`; outputs of another length; a bad
/// quaternion or translation (the row named is the index into the inputs).
pub fn pose_chain(
    quats: &[Quat],
    translations: &[Vec3],
    k: usize,
    out_quats: &mut [Quat],
    out_translations: &mut [Vec3],
) -> Result<()> {
    check_len("quats", quats.len(), "translations", translations.len())?;
    if k == 0 {
        return Err(Error::InvalidParameter {
            name: "chain length",
            reason: "must be at least 1".into(),
        });
    }
    if !quats.len().is_multiple_of(k) {
        return Err(Error::InvalidParameter {
            name: "chain input",
            reason: format!("{} poses do not split into rows of {k}", quats.len()),
        });
    }
    check_len("chains", quats.len() / k, "out", out_quats.len())?;
    check_len(
        "out quats",
        out_quats.len(),
        "out translations",
        out_translations.len(),
    )?;
    let row = |i: usize| {
        let mut q = renormalize(quats[i * k]);
        let mut t = translations[i * k];
        let mut ok = norm_ok(norm2(quats[i * k])) & finite3(t);
        for j in i * k + 1..(i + 1) * k {
            let (nq, nt, fine) = compose_pose(quats[j], translations[j], q, t);
            ok &= fine & norm_ok(norm2(quats[j]));
            (q, t) = (nq, nt);
        }
        (q, t, ok & q.is_finite())
    };
    par_rows(out_quats, out_translations, row, |range| {
        check_poses(
            ("quats", "translations"),
            quats,
            translations,
            range.start * k..range.end * k,
        )
    })
}
