//! Conversions between quaternions and rotation vectors or axis–angle rows.

use super::check::{
    check_quat, check_vec3, finite3, from_radians, norm_ok, par_map1, rows, to_radians,
};
use super::product::norm2;
use super::scan::rotvec_to_quat_row;
use super::{Quat, Vec3, Vec4};
use crate::convention::AngleUnit;
use crate::error::{Error, Result, check_len};

/// scipy's canonical sign: w ≥ 0, and at w = 0 the first non-zero of x, y, z positive.
#[inline(always)]
fn canonical(q: Quat) -> Quat {
    let flip = q.w < 0.0
        || (q.w == 0.0 && (q.x < 0.0 || (q.x == 0.0 && (q.y < 0.0 || (q.y == 0.0 && q.z < 0.0)))));
    if flip { -q } else { q }
}

fn quat_to_rotvec_row(q: Quat) -> Vec3 {
    let q = canonical(q.normalize());
    let v = Vec3::new(q.x, q.y, q.z);
    let angle = 2.0 * v.length().atan2(q.w);
    let scale = if angle <= 1e-3 {
        let a2 = angle * angle;
        2.0 + a2 / 12.0 + 7.0 * a2 * a2 / 2880.0
    } else {
        angle / (angle * 0.5).sin()
    };
    v * scale
}

/// Converts quaternions to rotation vectors (axis × angle, angle in [0, π]), as scipy does.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn quat_to_rotvec(quats: &[Quat], unit: AngleUnit, out: &mut [Vec3]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    par_map1(
        quats,
        out,
        rows(|q: Quat| {
            let value = quat_to_rotvec_row(q) * from_radians(1.0, unit);
            (value, norm_ok(norm2(q)) & finite3(value))
        }),
        |row, q| check_quat("quats", row, *q),
    )
}

/// Converts rotation vectors (axis × angle) to unit quaternions, exact for tiny angles.
///
/// # Errors
/// Mismatched lengths; a rotation vector that is not finite.
pub fn rotvec_to_quat(rotvecs: &[Vec3], unit: AngleUnit, out: &mut [Quat]) -> Result<()> {
    check_len("rotvecs", rotvecs.len(), "out", out.len())?;
    par_map1(
        rotvecs,
        out,
        rows(|r: Vec3| {
            let value = rotvec_to_quat_row(r * to_radians(1.0, unit));
            (value, value.is_finite())
        }),
        |row, r| check_vec3("rotvecs", row, *r),
    )
}

/// Converts quaternions to axis–angle rows `(ux, uy, uz, angle)`: a unit axis and the principal
/// angle in [0, π]. The identity has axis (1, 0, 0) and angle 0.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn quat_to_axis_angle(quats: &[Quat], unit: AngleUnit, out: &mut [Vec4]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    par_map1(
        quats,
        out,
        rows(|q: Quat| {
            let n2 = norm2(q);
            let c = canonical(q.normalize());
            let v = Vec3::new(c.x, c.y, c.z);
            let s = v.length();
            let angle = 2.0 * s.atan2(c.w);
            let axis = if s > 0.0 { v / s } else { Vec3::X };
            let value = axis.extend(from_radians(angle, unit));
            (value, norm_ok(n2) & value.is_finite())
        }),
        |row, q| check_quat("quats", row, *q),
    )
}

/// Converts axis–angle rows `(ux, uy, uz, angle)` to unit quaternions `(sin(θ/2)·u/|u|, cos(θ/2))`; the axis
/// need not be unit. A zero axis is allowed only with a zero angle (the identity).
///
/// # Errors
/// Mismatched lengths; a row that is not finite; a zero axis with a non-zero angle.
pub fn axis_angle_to_quat(axis_angle: &[Vec4], unit: AngleUnit, out: &mut [Quat]) -> Result<()> {
    check_len("axis_angle", axis_angle.len(), "out", out.len())?;
    par_map1(
        axis_angle,
        out,
        rows(|aa: Vec4| {
            let axis = aa.truncate();
            let angle = to_radians(aa.w, unit);
            let len = axis.length();
            let (s, c) = (angle * 0.5).sin_cos();
            let u = if len > 0.0 {
                axis * (s / len)
            } else {
                Vec3::ZERO
            };
            let value = Quat::from_xyzw(u.x, u.y, u.z, c);
            (value, value.is_finite() & (len > 0.0 || angle == 0.0))
        }),
        |row, aa| {
            if !aa.is_finite() {
                return Err(Error::NonFinite {
                    field: "axis_angle",
                    row,
                });
            }
            if aa.truncate().length() == 0.0 && aa.w != 0.0 {
                return Err(Error::ZeroNorm {
                    field: "axis_angle axis",
                    row,
                });
            }
            Ok(())
        },
    )
}
