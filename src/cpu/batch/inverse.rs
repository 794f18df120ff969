//! Inverses, relative rotations and the broadcasting products: one row of either input may
//! stand for every row of the other (scipy's N-against-1 broadcasting).

use super::check::{
    avx2_dispatch, check_quat, check_vec3, finite4, norm_ok, par_map1, par_map2, stores_stream,
    stream,
};
use super::product::hamilton_parts;
use super::rotate::rotate_parts;
use super::{Quat, Real, Vec3};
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

/// Runs `kernel` over the pairs of a broadcast of `a` against `b` (lengths checked by
/// [`broadcast_len`]) in parallel chunks: the kernel gets a chunk of each input, or the single
/// row of a broadcast as a slice of one row, and a chunk of `out`. The first bad row is named
/// with `diagnose_a` / `diagnose_b`; the single row of a broadcast is checked first, as row 0 of
/// its input.
pub(super) fn par_broadcast<A: Sync, B: Sync, O: Send>(
    a: &[A],
    b: &[B],
    out: &mut [O],
    kernel: impl Fn(&[A], &[B], &mut [O]) -> bool + Sync + Send,
    diagnose_a: impl Fn(usize, &A) -> Result<()> + Sync + Send,
    diagnose_b: impl Fn(usize, &B) -> Result<()> + Sync + Send,
) -> Result<()> {
    if out.is_empty() {
        return Ok(());
    }
    if a.len() == out.len() && b.len() == out.len() {
        return par_map2(a, b, out, kernel, |r, x, y| {
            diagnose_a(r, x)?;
            diagnose_b(r, y)
        });
    }
    if a.len() == 1 {
        diagnose_a(0, &a[0])?;
        par_map1(b, out, |y, o| kernel(a, y, o), diagnose_b)
    } else {
        diagnose_b(0, &b[0])?;
        par_map1(a, out, |x, o| kernel(x, b, o), diagnose_a)
    }
}

/// The rows a pair kernel runs over: those of `out` that the inputs cover (a single row stands
/// for all when `one_a` / `one_b`). A minimum of the lengths, so that the compiler drops the
/// bounds checks inside the loop.
#[inline(always)]
pub(super) fn pair_rows(a: usize, one_a: bool, b: usize, one_b: bool, out: usize) -> usize {
    let cover = |len: usize, one: bool| if one && len > 0 { usize::MAX } else { len };
    out.min(cover(a, one_a)).min(cover(b, one_b))
}

/// The kernels of [`pair_kernel`]: what it computes from a row of each input.
pub(super) const COMPOSE: u8 = 0;
pub(super) const RELATIVE_BODY: u8 = 1;
pub(super) const RELATIVE_WORLD: u8 = 2;

/// The row loop of [`compose`] on x, y, z, w arrays (`ONE_A` / `ONE_B`: that input is one row
/// standing for all), so that it vectorizes across rows, the validation in the same pass: false
/// when a product's norm is out of range.
#[inline(always)]
fn compose_lanes<const ONE_A: bool, const ONE_B: bool>(
    a: &[Quat],
    b: &[Quat],
    out: &mut [Quat],
) -> bool {
    let (pa, pb): (&[[Real; 4]], &[[Real; 4]]) = (bytemuck::cast_slice(a), bytemuck::cast_slice(b));
    let po: &mut [[Real; 4]] = bytemuck::cast_slice_mut(out);
    let n = pair_rows(pa.len(), ONE_A, pb.len(), ONE_B, po.len());
    let mut ok = true;
    let row = |i: usize| {
        let p = hamilton_parts(pa[if ONE_A { 0 } else { i }], pb[if ONE_B { 0 } else { i }]);
        po[i] = p;
        ok &= norm_ok(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
    };
    if ONE_A || ONE_B {
        (0..n).for_each(row);
    } else {
        // Two arrays streamed (with `stream`'s prefetch, as `compose_each` had before it shared
        // this loop: f64, and f32 without AVX2).
        stream(n, pa, pb, row);
    }
    ok
}

/// The row loop of [`relative`] (`WORLD`: `b ⊗ a*`, else `a* ⊗ b`) as [`compose_lanes`]: false
/// when an input's norm is out of range or a result not finite.
#[inline(always)]
fn relative_lanes<const WORLD: bool, const ONE_A: bool, const ONE_B: bool>(
    a: &[Quat],
    b: &[Quat],
    out: &mut [Quat],
) -> bool {
    let (pa, pb): (&[[Real; 4]], &[[Real; 4]]) = (bytemuck::cast_slice(a), bytemuck::cast_slice(b));
    let po: &mut [[Real; 4]] = bytemuck::cast_slice_mut(out);
    let n = pair_rows(pa.len(), ONE_A, pb.len(), ONE_B, po.len());
    let mut ok = true;
    for i in 0..n {
        let qa = pa[if ONE_A { 0 } else { i }];
        let (r, fine) = relative_row::<WORLD>(qa, pb[if ONE_B { 0 } else { i }]);
        po[i] = r;
        ok &= fine;
    }
    ok
}

/// One row of [`relative_lanes`]: the unit product and whether it is fine. (A plain counted
/// loop over it vectorizes across rows; blocks of 16 rows as lanes, as the conversions run,
/// measured half as fast, and through `stream`'s closure the loop was left a call per row.)
#[inline(always)]
fn relative_row<const WORLD: bool>(a: [Real; 4], b: [Real; 4]) -> ([Real; 4], bool) {
    let ([ax, ay, az, aw], [bx, by, bz, bw]) = (a, b);
    let ca = [-ax, -ay, -az, aw];
    let p = if WORLD {
        hamilton_parts(b, ca)
    } else {
        hamilton_parts(ca, b)
    };
    // |a* ⊗ b| = |a|·|b|: one normalization of the product serves both inputs.
    let n2 = (ax * ax + ay * ay + az * az + aw * aw) * (bx * bx + by * by + bz * bz + bw * bw);
    let inv = 1.0 / (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]).sqrt();
    let r = [p[0] * inv, p[1] * inv, p[2] * inv, p[3] * inv];
    (r, norm_ok(n2) & finite4(r))
}

avx2_dispatch!(fn compose_fast<const ONE_A: bool, const ONE_B: bool>(a: &[Quat], b: &[Quat], out: &mut [Quat]) -> bool => compose_lanes);
avx2_dispatch!(fn relative_fast<const WORLD: bool, const ONE_A: bool, const ONE_B: bool>(a: &[Quat], b: &[Quat], out: &mut [Quat]) -> bool => relative_lanes);

/// The row loops of [`compose`] and [`relative`] (`OP`) for chunks of a broadcast: a single row
/// of either input stands for all. `NT`: non-temporal stores where the precision has them.
pub(super) fn pair_kernel<const OP: u8, const NT: bool>(
    a: &[Quat],
    b: &[Quat],
    out: &mut [Quat],
) -> bool {
    let world = OP == RELATIVE_WORLD;
    match (OP == COMPOSE, a.len() == 1, b.len() == 1, world) {
        (true, true, _, _) => compose_fast::<true, false>(a, b, out),
        (true, false, true, _) => compose_fast::<false, true>(a, b, out),
        (false, true, _, false) => relative_fast::<false, true, false>(a, b, out),
        (false, false, true, false) => relative_fast::<false, false, true>(a, b, out),
        (false, true, _, true) => relative_fast::<true, true, false>(a, b, out),
        (false, false, true, true) => relative_fast::<true, false, true>(a, b, out),
        // N against N: the precision's own loop (AVX in f32), its portable twin below.
        (_, false, false, _) => super::pair_each::<OP, NT>(a, b, out),
    }
}

/// The portable row loops of [`pair_kernel`] for arrays of one length (the twin of the
/// precision's `pair_each`).
pub(super) fn pair_portable<const OP: u8>(a: &[Quat], b: &[Quat], out: &mut [Quat]) -> bool {
    match OP {
        COMPOSE => compose_fast::<false, false>(a, b, out),
        RELATIVE_BODY => relative_fast::<false, false, false>(a, b, out),
        _ => relative_fast::<true, false, false>(a, b, out),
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
    let diagnose = |row, q: &Quat| check_quat("quats", row, *q);
    if stores_stream::<Quat>(out.len()) {
        par_map1(quats, out, super::inverse_each::<true>, diagnose)
    } else {
        par_map1(quats, out, super::inverse_each::<false>, diagnose)
    }
}

// The portable row loop of [`inverse`] (the twin of the precision's `inverse_each`).
avx2_dispatch!(pub(super) fn inverse_portable(q: &[Quat], out: &mut [Quat]) -> bool => inverse_lanes);

/// The row loop of [`inverse`] on x, y, z, w arrays (it vectorizes across rows), the validation
/// in the same pass: `q* / |q|`, false when a norm is out of range or a result not finite.
#[inline(always)]
fn inverse_lanes(q: &[Quat], out: &mut [Quat]) -> bool {
    let pq: &[[Real; 4]] = bytemuck::cast_slice(q);
    let po: &mut [[Real; 4]] = bytemuck::cast_slice_mut(out);
    let n = pq.len().min(po.len());
    let mut ok = true;
    for i in 0..n {
        let [x, y, z, w] = pq[i];
        let n2 = x * x + y * y + z * z + w * w;
        let inv = 1.0 / n2.sqrt();
        let r = [-x * inv, -y * inv, -z * inv, w * inv];
        po[i] = r;
        ok &= norm_ok(n2) & finite4(r);
    }
    ok
}

/// The rotation of each `to` relative to its `from`, unit: in the body frame `from⁻¹ ⊗ to` (`to`
/// seen from `from`, scipy `a.inv() * b`), in the world frame `to ⊗ from⁻¹`. One row of either
/// stands for every row of the other.
///
/// # Errors
/// Lengths that neither match nor broadcast; a quaternion that is not finite or has zero norm.
pub fn relative(from: &[Quat], to: &[Quat], frame: Frame, out: &mut [Quat]) -> Result<()> {
    broadcast_len("from", from.len(), "to", to.len(), out.len())?;
    let kernel = match (frame, stores_stream::<Quat>(out.len())) {
        (Frame::Body, false) => pair_kernel::<RELATIVE_BODY, false>,
        (Frame::Body, true) => pair_kernel::<RELATIVE_BODY, true>,
        (Frame::World, false) => pair_kernel::<RELATIVE_WORLD, false>,
        (Frame::World, true) => pair_kernel::<RELATIVE_WORLD, true>,
    };
    par_broadcast(
        from,
        to,
        out,
        kernel,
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
    let kernel = if stores_stream::<Quat>(out.len()) {
        pair_kernel::<COMPOSE, true>
    } else {
        pair_kernel::<COMPOSE, false>
    };
    par_broadcast(
        left,
        right,
        out,
        kernel,
        |r, q| check_quat("left", r, *q),
        |r, q| check_quat("right", r, *q),
    )
}

fn rotate_vector_impl(quats: &[Quat], vector: Vec3, out: &mut [Vec3], inverse: bool) -> Result<()> {
    check_vec3("vector", 0, vector)?;
    check_len("quats", quats.len(), "out", out.len())?;
    let kernel = |q: &[Quat], o: &mut [Vec3]| {
        if inverse {
            rotate_one_fast::<true>(vector, q, o)
        } else {
            rotate_one_fast::<false>(vector, q, o)
        }
    };
    par_map1(quats, out, kernel, |row, q| check_quat("quats", row, *q))
}

/// The row loop of [`rotate_vector`] (`INVERSE`: by the conjugates) on component arrays: the
/// operations of `rotate_row`, in a loop that vectorizes across rows, the checks in the same
/// pass.
#[inline(always)]
#[allow(clippy::eq_op)]
fn rotate_one_lanes<const INVERSE: bool>(v: Vec3, q: &[Quat], out: &mut [Vec3]) -> bool {
    let v = v.to_array();
    let pq: &[[Real; 4]] = bytemuck::cast_slice(q);
    let po: &mut [[Real; 3]] = bytemuck::cast_slice_mut(out);
    let n = pq.len().min(po.len());
    let mut ok = true;
    for i in 0..n {
        let [x, y, z, w] = pq[i];
        let q = if INVERSE {
            [-x, -y, -z, w]
        } else {
            [x, y, z, w]
        };
        let (r, n2) = rotate_parts(q, v);
        po[i] = r;
        ok &= norm_ok(n2) & ((r[0] - r[0]) + (r[1] - r[1]) + (r[2] - r[2]) == 0.0);
    }
    ok
}

avx2_dispatch!(fn rotate_one_fast<const INVERSE: bool>(v: Vec3, q: &[Quat], out: &mut [Vec3]) -> bool => rotate_one_lanes);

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
