//! Conversions between quaternions and Euler angles, as scipy computes them.

use rayon::prelude::*;

use super::check::{
    CHUNK, check_quat, check_vec3, finite3, first_error, from_radians, norm_ok, par_map1, rows,
    to_radians,
};
use super::product::{hamilton, norm2};
use super::{GIMBAL_EPS, Quat, Real, Vec3};
use crate::convention::{AngleUnit, EulerSeq};
use crate::error::{Result, check_len};

fn elementary(axis: usize, angle: Real) -> Quat {
    let (s, c) = (angle * 0.5).sin_cos();
    let mut q = [0.0; 4];
    q[axis] = s;
    q[3] = c;
    Quat::from_array(q)
}

/// The quaternion of Euler angles in sequence order: intrinsic `ABC`(a, b, c) is
/// `q_A(a) ⊗ q_B(b) ⊗ q_C(c)`, extrinsic `abc`(a, b, c) is `q_c(c) ⊗ q_b(b) ⊗ q_a(a)`.
fn euler_to_quat_row(seq: EulerSeq, angles: [Real; 3]) -> Quat {
    let [a0, a1, a2] = seq.axes();
    let (q0, q1, q2) = (
        elementary(a0, angles[0]),
        elementary(a1, angles[1]),
        elementary(a2, angles[2]),
    );
    if seq.is_intrinsic() {
        hamilton(hamilton(q0, q1), q2)
    } else {
        hamilton(hamilton(q2, q1), q0)
    }
}

/// Maps an angle into [−π, π) as scipy does (`(x + π) mod 2π − π`).
fn wrap_pi(x: Real) -> Real {
    let pi = core::f64::consts::PI as Real;
    (x + pi).rem_euclid(2.0 * pi) - pi
}

/// Euler angles of a quaternion by Bernardes & Viollet's direct method (2022), the one scipy
/// uses, with scipy's ranges and gimbal-lock rule; returns the angles and whether the middle
/// angle is within `GIMBAL_EPS` of a singularity.
fn quat_to_euler_row(seq: EulerSeq, q: Quat) -> ([Real; 3], bool) {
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
    let qa = q.to_array();
    let (a, b, c, d) = if symmetric {
        (qa[3], qa[i], qa[j], qa[k] * sign)
    } else {
        (
            qa[3] - qa[j],
            qa[i] + qa[k] * sign,
            qa[j] + qa[3],
            qa[k] * sign - qa[i],
        )
    };
    let middle = 2.0 * c.hypot(d).atan2(a.hypot(b));
    let half_sum = b.atan2(a);
    let half_diff = d.atan2(c);
    let near_zero = middle.abs() <= GIMBAL_EPS;
    let near_pi = (middle - pi).abs() <= GIMBAL_EPS;
    let locked = near_zero || near_pi;
    let s = if symmetric { 1.0 } else { sign };
    let (first, third) = if !locked {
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
    // The middle angle is 2·atan2(≥0, ≥0) ∈ [0, π] already; scipy's wrap would send exactly π
    // to −π (the same rotation), so it is left as is, keeping the documented range.
    let middle = if symmetric { middle } else { middle - pi / 2.0 };
    ([wrap_pi(first), middle, wrap_pi(third)], locked)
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
        rows(|a: Vec3| {
            let r = a.to_array().map(|x| to_radians(x, unit));
            let value = euler_to_quat_row(seq, r);
            (value, value.is_finite())
        }),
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
    let mut scratch = Vec::new();
    let locked = match locked {
        Some(l) => {
            check_len("quats", quats.len(), "locked", l.len())?;
            l
        }
        None => {
            scratch.resize(quats.len(), false);
            &mut scratch[..]
        }
    };
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(locked.par_chunks_mut(CHUNK))
        .zip(quats.par_chunks(CHUNK))
        .enumerate()
        .filter_map(|(c, ((o, l), q))| {
            let mut ok = true;
            for ((q, o), l) in q.iter().zip(o.iter_mut()).zip(l.iter_mut()) {
                let (a, lock) = quat_to_euler_row(seq, *q);
                *o = Vec3::from_array(a.map(|x| from_radians(x, unit)));
                *l = lock;
                ok &= norm_ok(norm2(*q)) & finite3(*o);
            }
            if ok {
                return None;
            }
            q.iter()
                .enumerate()
                .find_map(|(i, x)| check_quat("quats", c * CHUNK + i, *x).err())
        });
    first_error(errors)?;
    Ok(locked.par_iter().filter(|l| **l).count())
}
