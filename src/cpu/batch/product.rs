//! Products: pairwise (`compose_each`), chained rows (`chain`), and normalization.

use rayon::prelude::*;

use super::check::{
    BLOCK, CHUNK, avx2_dispatch, check_quat, first_error, norm_ok, par_map2, stores_stream, stream,
};
use super::{Quat, Real};
use crate::error::{Error, Result, check_len};

/// Hamilton product on components, the formula the GPU kernels use too.
#[inline(always)]
pub(super) fn hamilton(a: Quat, b: Quat) -> Quat {
    Quat::from_array(hamilton_parts(a.to_array(), b.to_array()))
}

/// [`hamilton`] on x, y, z, w arrays, for the lane loops (a glam `Quat` in a lane loop is a
/// SIMD register per row, which keeps the compiler from vectorizing across rows).
#[inline(always)]
pub(super) fn hamilton_parts(a: [Real; 4], b: [Real; 4]) -> [Real; 4] {
    let ([ax, ay, az, aw], [bx, by, bz, bw]) = (a, b);
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// Lanes of quaternions, component by component: x, y, z, w.
pub(super) type QuatLanes = [[Real; super::check::BLOCK]; 4];

/// [`hamilton`] of every lane.
#[inline(always)]
pub(super) fn hamilton_lanes(a: &QuatLanes, b: &QuatLanes) -> QuatLanes {
    let mut r = [[0.0; super::check::BLOCK]; 4];
    for l in 0..super::check::BLOCK {
        let p = hamilton_parts(
            [a[0][l], a[1][l], a[2][l], a[3][l]],
            [b[0][l], b[1][l], b[2][l], b[3][l]],
        );
        for c in 0..4 {
            r[c][l] = p[c];
        }
    }
    r
}

#[inline(always)]
pub(super) fn norm2(q: Quat) -> Real {
    q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
}

/// `q / |q|` on components (no branch; a zero q gives NaN, which the caller's check catches).
#[inline(always)]
pub(super) fn renormalize(q: Quat) -> Quat {
    let inv = 1.0 / norm2(q).sqrt();
    Quat::from_xyzw(q.x * inv, q.y * inv, q.z * inv, q.w * inv)
}

/// The raw Hamilton product of each pair: `out[i] = left[i] ⊗ right[i]` (`right[i]` applied
/// first).
///
/// Not renormalized: `(1 − 2i + j + 2k) ⊗ (1 + i − 2j + k)` is
/// exactly `3 + 4i + 3j + 6k`.
///
/// # Errors
/// Mismatched lengths; an input that is not finite or has zero norm.
pub fn compose_each(left: &[Quat], right: &[Quat], out: &mut [Quat]) -> Result<()> {
    check_len("left", left.len(), "right", right.len())?;
    check_len("right", right.len(), "out", out.len())?;
    // The N-against-N loop of `compose` (AVX in f32).
    let kernel = if stores_stream::<Quat>(out.len()) {
        super::pair_each::<{ super::inverse::COMPOSE }, true>
    } else {
        super::pair_each::<{ super::inverse::COMPOSE }, false>
    };
    par_map2(left, right, out, kernel, |row, a, b| {
        check_quat("left", row, *a)?;
        check_quat("right", row, *b)
    })
}

avx2_dispatch!(fn chain_kernel(q: &[Quat], k: usize, out: &mut [Quat]) -> bool => chain_lanes);

/// The row loop of [`chain`]: blocks of `BLOCK` chains stepped in lockstep, the products of
/// [`hamilton`] across the chains (so that they vectorize), the rest one chain at a time; false
/// when a product has a norm out of range.
#[inline(always)]
fn chain_lanes(q: &[Quat], k: usize, out: &mut [Quat]) -> bool {
    let parts: &[[Real; 4]] = bytemuck::cast_slice(q);
    let gather = |base: usize, t: usize| -> QuatLanes {
        let mut g = [[0.0; BLOCK]; 4];
        for l in 0..BLOCK {
            let p = parts[base + l * k + t];
            for c in 0..4 {
                g[c][l] = p[c];
            }
        }
        g
    };
    let mut ok = true;
    let whole = out.len() / BLOCK * BLOCK;
    for (b, o) in out[..whole].chunks_exact_mut(BLOCK).enumerate() {
        let base = b * BLOCK * k;
        let mut acc = gather(base, 0);
        for t in 1..k {
            acc = hamilton_lanes(&gather(base, t), &acc);
        }
        for (l, o) in o.iter_mut().enumerate() {
            let r = [acc[0][l], acc[1][l], acc[2][l], acc[3][l]];
            ok &= norm_ok(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
            *o = Quat::from_array(r);
        }
    }
    for (row, o) in q[whole * k..].chunks_exact(k).zip(out[whole..].iter_mut()) {
        let mut acc = row[0];
        for next in &row[1..] {
            acc = hamilton(*next, acc);
        }
        *o = acc;
        ok &= norm_ok(norm2(acc));
    }
    ok
}

/// Chains each row of `k` quaternions, the first applied first:
/// `out[n] = q[n·k + k−1] ⊗ … ⊗ q[n·k + 1] ⊗ q[n·k]` (raw product, not renormalized).
///
/// # Errors
/// `k` = 0; `quats.len()` not `out.len() · k`; an input that is not finite or has zero norm
/// (the row named is the index into `quats`).
pub fn chain(quats: &[Quat], k: usize, out: &mut [Quat]) -> Result<()> {
    if k == 0 {
        return Err(Error::InvalidParameter {
            name: "chain length",
            reason: "must be at least 1".into(),
        });
    }
    if !quats.len().is_multiple_of(k) {
        return Err(Error::InvalidParameter {
            name: "chain input",
            reason: format!("{} quaternions do not split into rows of {k}", quats.len()),
        });
    }
    check_len("chains", quats.len() / k, "out", out.len())?;
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(quats.par_chunks(CHUNK * k))
        .enumerate()
        .filter_map(|(c, (o, q))| {
            if chain_kernel(q, k, o) {
                return None;
            }
            q.iter()
                .enumerate()
                .find_map(|(i, x)| check_quat("quats", c * CHUNK * k + i, *x).err())
        });
    first_error(errors)
}

/// Normalizes each quaternion to unit norm, and returns the largest |‖q‖ − 1| it corrected.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn normalize(quats: &[Quat], out: &mut [Quat]) -> Result<Real> {
    check_len("quats", quats.len(), "out", out.len())?;
    let (worst, bad) = out
        .par_chunks_mut(CHUNK)
        .zip(quats.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (o, q))| {
            let mut ok = true;
            let mut worst: Real = 0.0;
            let pq: &[[Real; 4]] = bytemuck::cast_slice(q);
            let po: &mut [[Real; 4]] = bytemuck::cast_slice_mut(o);
            stream(pq.len().min(po.len()), pq, pq, |i| {
                let [x, y, z, w] = pq[i];
                let n2 = x * x + y * y + z * z + w * w;
                let n = n2.sqrt();
                let inv = 1.0 / n;
                let r = [x * inv, y * inv, z * inv, w * inv];
                po[i] = r;
                // Not `max`: its NaN rule is a branch per row; a NaN row fails `ok` anyway.
                let d = (n - 1.0).abs();
                worst = if d > worst { d } else { worst };
                #[allow(clippy::eq_op)]
                let finite = (r[0] - r[0]) + (r[1] - r[1]) + (r[2] - r[2]) + (r[3] - r[3]) == 0.0;
                ok &= norm_ok(n2) & finite;
            });
            let bad = if ok {
                None
            } else {
                q.iter()
                    .enumerate()
                    .find_map(|(i, x)| check_quat("quats", c * CHUNK + i, *x).err())
            };
            (worst, bad)
        })
        .reduce(
            || (0.0, None),
            |(w1, e1), (w2, e2)| {
                let e = match (e1, e2) {
                    (Some(a), Some(b)) => Some(if b.row() < a.row() { b } else { a }),
                    (a, b) => a.or(b),
                };
                (w1.max(w2), e)
            },
        );
    match bad {
        Some(e) => Err(e),
        None => Ok(worst),
    }
}
