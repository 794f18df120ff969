//! Conversions between quaternions and Euler angles, as scipy computes them.

use rayon::prelude::*;

use super::check::{
    BLOCK, CHUNK, avx2_dispatch, blocks, check_quat, check_vec3, from_radians, norm_ok, par_map1,
    to_radians,
};
use super::product::{QuatLanes, hamilton_lanes};
use super::trig::{atan2, norm_scale, sin_cos_lanes};
use super::{GIMBAL_EPS, Quat, Real, Vec3};
use crate::convention::{AngleUnit, EulerSeq};
use crate::error::{Error, Result, check_len};

avx2_dispatch!(fn euler_to_quat_block(
    seq: EulerSeq,
    unit: AngleUnit,
    angles: &[Vec3; BLOCK],
    out: &mut [Quat; BLOCK],
) -> bool => euler_to_quat_lanes);

/// The quaternions of a block of Euler angles in sequence order: intrinsic `ABC`(a, b, c) is
/// `q_A(a) ⊗ q_B(b) ⊗ q_C(c)`, extrinsic `abc`(a, b, c) is `q_c(c) ⊗ q_b(b) ⊗ q_a(a)`; false when
/// a result is not finite. Every step runs across the block's rows (the half-angle sines and
/// cosines too), so that it vectorizes.
#[inline(always)]
fn euler_to_quat_lanes(
    seq: EulerSeq,
    unit: AngleUnit,
    angles: &[Vec3; BLOCK],
    out: &mut [Quat; BLOCK],
) -> bool {
    // `x · to_radians(1)` is `to_radians(x)` bit for bit (the same product).
    let k = to_radians(1.0, unit);
    let mut half = [[0.0; BLOCK]; 3];
    for (l, a) in angles.iter().enumerate() {
        let a = a.to_array();
        for i in 0..3 {
            half[i][l] = a[i] * k * 0.5;
        }
    }
    let (mut s, mut c) = ([[0.0; BLOCK]; 3], [[0.0; BLOCK]; 3]);
    for i in 0..3 {
        sin_cos_lanes(&half[i], &mut s[i], &mut c[i]);
    }
    // The elementary rotation about `axis`: sin in that component, cos in w, zeros elsewhere.
    let elementary = |i: usize, axis: usize| -> QuatLanes {
        let mut q = [[0.0; BLOCK]; 4];
        q[axis] = s[i];
        q[3] = c[i];
        q
    };
    let [a0, a1, a2] = seq.axes();
    let (q0, q1, q2) = (elementary(0, a0), elementary(1, a1), elementary(2, a2));
    let q = if seq.is_intrinsic() {
        hamilton_lanes(&hamilton_lanes(&q0, &q1), &q2)
    } else {
        hamilton_lanes(&hamilton_lanes(&q2, &q1), &q0)
    };
    let mut ok = true;
    for (l, o) in out.iter_mut().enumerate() {
        let (x, y, z, w) = (q[0][l], q[1][l], q[2][l], q[3][l]);
        *o = Quat::from_xyzw(x, y, z, w);
        ok &= finite4(x, y, z, w);
    }
    ok
}

#[inline(always)]
#[allow(clippy::eq_op)]
fn finite4(x: Real, y: Real, z: Real, w: Real) -> bool {
    // `x - x` is 0 for finite x and NaN otherwise; one comparison checks all four.
    (x - x) + (y - y) + (z - z) + (w - w) == 0.0
}

/// Maps an angle of [−3π, 3π] into [−π, π) as scipy does (`(x + π) mod 2π − π`), the steps of
/// `rem_euclid` without its division (the same result: the modulus is one subtraction here).
#[inline(always)]
fn wrap_pi(x: Real) -> Real {
    let pi = core::f64::consts::PI as Real;
    let tau = 2.0 * pi;
    let t = x + pi;
    let t = if t >= tau {
        t - tau
    } else if t < 0.0 {
        t + tau
    } else {
        t
    };
    t - pi
}

avx2_dispatch!(fn quat_to_euler_block(
    seq: EulerSeq,
    unit: AngleUnit,
    quats: &[Quat; BLOCK],
    out: &mut [Vec3; BLOCK],
    locked: &mut [bool; BLOCK],
) -> bool => quat_to_euler_lanes);

/// Euler angles of a block of quaternions by Bernardes & Viollet's direct method (2022), the one
/// scipy uses, with scipy's ranges and gimbal-lock rule: the angles, a flag per row whose middle
/// angle is within `GIMBAL_EPS` of a singularity, and false when some row has a norm out of range
/// or a non-finite result.
#[inline(always)]
fn quat_to_euler_lanes(
    seq: EulerSeq,
    unit: AngleUnit,
    quats: &[Quat; BLOCK],
    out: &mut [Vec3; BLOCK],
    locked: &mut [bool; BLOCK],
) -> bool {
    let pi = core::f64::consts::PI as Real;
    let extrinsic = !seq.is_intrinsic();
    let axes = seq.axes();
    let (i, j, k) = if extrinsic {
        (axes[0], axes[1], axes[2])
    } else {
        (axes[2], axes[1], axes[0])
    };
    let symmetric = i == k;
    let k = if symmetric { 3 - i - j } else { k };
    let (si, sj, sk) = (i as i32, j as i32, k as i32);
    let sign = ((si - sj) * (sj - sk) * (sk - si) / 2) as Real;
    let mut ok = true;
    // The components, scaled by a power of two to a norm near 1 (exact, and the angles do not
    // depend on the norm) so that the sums of squares below neither overflow nor underflow.
    let mut q = [[0.0; BLOCK]; 4];
    for (l, row) in quats.iter().enumerate() {
        let a = row.to_array();
        let n2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3];
        ok &= norm_ok(n2);
        let scale = norm_scale(n2);
        for c in 0..4 {
            q[c][l] = a[c] * scale;
        }
    }
    let (mut a, mut b, mut c, mut d) = ([0.0; BLOCK], [0.0; BLOCK], [0.0; BLOCK], [0.0; BLOCK]);
    for l in 0..BLOCK {
        if symmetric {
            (a[l], b[l], c[l], d[l]) = (q[3][l], q[i][l], q[j][l], q[k][l] * sign);
        } else {
            a[l] = q[3][l] - q[j][l];
            b[l] = q[i][l] + q[k][l] * sign;
            c[l] = q[j][l] + q[3][l];
            d[l] = q[k][l] * sign - q[i][l];
        }
    }
    let s = if symmetric { 1.0 } else { sign };
    let to_unit = from_radians(1.0, unit);
    for l in 0..BLOCK {
        let (a, b, c, d) = (a[l], b[l], c[l], d[l]);
        let middle = 2.0 * atan2((c * c + d * d).sqrt(), (a * a + b * b).sqrt());
        let half_sum = atan2(b, a);
        let half_diff = atan2(d, c);
        let near_zero = middle.abs() <= GIMBAL_EPS;
        let near_pi = (middle - pi).abs() <= GIMBAL_EPS;
        let lock = near_zero | near_pi;
        let (first, third) = if !lock {
            if extrinsic {
                (half_sum - half_diff, (half_sum + half_diff) * s)
            } else {
                ((half_sum + half_diff) * s, half_sum - half_diff)
            }
        } else {
            // At gimbal lock only first ± third is defined: scipy sets the third angle to 0.
            let carried = if near_zero {
                2.0 * half_sum
            } else if extrinsic {
                -2.0 * half_diff
            } else {
                2.0 * half_diff
            };
            (if extrinsic { carried } else { carried * s }, 0.0)
        };
        // The middle angle is 2·atan2(≥0, ≥0) ∈ [0, π] already; scipy's wrap would send exactly
        // π to −π (the same rotation), so it is left as is, keeping the documented range.
        let middle = if symmetric { middle } else { middle - pi / 2.0 };
        let v = Vec3::new(
            wrap_pi(first) * to_unit,
            middle * to_unit,
            wrap_pi(third) * to_unit,
        );
        ok &= finite4(v.x, v.y, v.z, 0.0);
        out[l] = v;
        locked[l] = lock;
    }
    ok
}

/// Converts Euler angles (one row of three, in sequence order) to unit quaternions.
///
/// # Errors
/// Mismatched lengths; an angle that is not finite.
pub fn euler_to_quat(
    angles: &[Vec3],
    seq: EulerSeq,
    unit: AngleUnit,
    out: &mut [Quat],
) -> Result<()> {
    check_len("angles", angles.len(), "out", out.len())?;
    par_map1(
        angles,
        out,
        blocks(|a: &[Vec3; BLOCK], o: &mut [Quat; BLOCK]| euler_to_quat_block(seq, unit, a, o)),
        |row, a| check_vec3("angles", row, *a),
    )
}

/// Converts quaternions to Euler angles in sequence order, in scipy's ranges (first and third in
/// [−π, π], middle in [−π/2, π/2] for Tait–Bryan and [0, π] for proper Euler), and returns how
/// many rows are at gimbal lock. At gimbal lock the third angle is 0 and the first carries the
/// rest, as scipy does; `locked`, when given, receives a flag per row.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn quat_to_euler(
    quats: &[Quat],
    seq: EulerSeq,
    unit: AngleUnit,
    out: &mut [Vec3],
    locked: Option<&mut [bool]>,
) -> Result<usize> {
    check_len("quats", quats.len(), "out", out.len())?;
    // Per chunk: the rows at gimbal lock, and the first bad row's error (re-read row by row only
    // when the kernel flags the chunk).
    let chunk = |c: usize, q: &[Quat], o: &mut [Vec3], l: Option<&mut [bool]>| {
        let (ok, count) = quat_to_euler_chunk(seq, unit, q, o, l);
        let error = if ok {
            None
        } else {
            q.iter()
                .enumerate()
                .find_map(|(i, x)| check_quat("quats", c * CHUNK + i, *x).err())
        };
        (count, error)
    };
    let (count, error) = match locked {
        Some(l) => {
            check_len("quats", quats.len(), "locked", l.len())?;
            out.par_chunks_mut(CHUNK)
                .zip(l.par_chunks_mut(CHUNK))
                .zip(quats.par_chunks(CHUNK))
                .enumerate()
                .map(|(c, ((o, l), q))| chunk(c, q, o, Some(l)))
                .reduce(|| (0, None), merge)
        }
        // No flags asked for: none written (no buffer to allocate and touch), only counted.
        None => out
            .par_chunks_mut(CHUNK)
            .zip(quats.par_chunks(CHUNK))
            .enumerate()
            .map(|(c, (o, q))| chunk(c, q, o, None))
            .reduce(|| (0, None), merge),
    };
    match error {
        Some(e) => Err(e),
        None => Ok(count),
    }
}

/// Two chunks' results: the lock counts add up, the error of the lower row wins.
fn merge(a: (usize, Option<Error>), b: (usize, Option<Error>)) -> (usize, Option<Error>) {
    let error = match (a.1, b.1) {
        (Some(x), Some(y)) => Some(if y.row() < x.row() { y } else { x }),
        (x, y) => x.or(y),
    };
    (a.0 + b.0, error)
}

/// One chunk of [`quat_to_euler`] in blocks (the last one padded with the chunk's first row):
/// whether every row passed, and how many are at gimbal lock.
fn quat_to_euler_chunk(
    seq: EulerSeq,
    unit: AngleUnit,
    q: &[Quat],
    o: &mut [Vec3],
    mut locked: Option<&mut [bool]>,
) -> (bool, usize) {
    let (mut ok, mut count) = (true, 0);
    for (b, start) in (0..q.len()).step_by(BLOCK).enumerate() {
        let rows = BLOCK.min(q.len() - start);
        let mut flags = [false; BLOCK];
        if rows == BLOCK {
            let block = q[start..start + BLOCK].try_into().unwrap();
            let out = (&mut o[start..start + BLOCK]).try_into().unwrap();
            ok &= quat_to_euler_block(seq, unit, block, out, &mut flags);
        } else {
            let mut padded = [q[0]; BLOCK];
            padded[..rows].copy_from_slice(&q[start..]);
            let mut po = [Vec3::ZERO; BLOCK];
            ok &= quat_to_euler_block(seq, unit, &padded, &mut po, &mut flags);
            o[start..].copy_from_slice(&po[..rows]);
        }
        count += flags[..rows].iter().filter(|f| **f).count();
        if let Some(l) = locked.as_deref_mut() {
            l[b * BLOCK..b * BLOCK + rows].copy_from_slice(&flags[..rows]);
        }
    }
    (ok, count)
}
