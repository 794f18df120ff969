//! Rotation angles: of each quaternion, and between two orientations.

use super::check::{check_quat, from_radians, par_map1, rows};
use super::inverse::{broadcast_len, conjugate, par_broadcast};
use super::product::{hamilton, norm2};
use super::{Quat, Real};
use crate::convention::AngleUnit;
use crate::error::{Result, check_len};

/// The angle of the rotation of q/|q|, in [0, π]: `2·atan2(|v|, |w|)`, accurate near 0 and π
/// (where `2·acos(|w|)` loses half its digits) and unchanged by the norm of q.
#[inline(always)]
pub(super) fn angle_of(q: Quat) -> Real {
    let v = (q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    2.0 * v.atan2(q.w.abs())
}

/// The rotation angle of each quaternion, in [0, π] (scipy `magnitude()`), in `unit`.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn magnitude(quats: &[Quat], unit: AngleUnit, out: &mut [Real]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    par_map1(
        quats,
        out,
        rows(|q: Quat| {
            let n2 = norm2(q);
            (from_radians(angle_of(q), unit), super::check::norm_ok(n2))
        }),
        |row, q| check_quat("quats", row, *q),
    )
}

/// The angle between each pair of orientations, in [0, π]: the angle of `left⁻¹ ⊗ right`
/// (scipy `(a.inv() * b).magnitude()`), in `unit`. One row of either stands for every row of
/// the other.
///
/// # Errors
/// Lengths that neither match nor broadcast; a quaternion that is not finite or has zero norm.
pub fn angle_between(
    left: &[Quat],
    right: &[Quat],
    unit: AngleUnit,
    out: &mut [Real],
) -> Result<()> {
    broadcast_len("left", left.len(), "right", right.len(), out.len())?;
    par_broadcast(
        left,
        right,
        out,
        |a: Quat, b: Quat| {
            let n2 = norm2(a) * norm2(b);
            let angle = angle_of(hamilton(conjugate(a), b));
            (from_radians(angle, unit), super::check::norm_ok(n2))
        },
        |r, q| check_quat("left", r, *q),
        |r, q| check_quat("right", r, *q),
    )
}
