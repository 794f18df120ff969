//! The rotation that best maps one set of vectors onto another (Wahba's problem), of all rows
//! or per group: scipy's `Rotation.align_vectors`.

// The f64 copy of this file widens and narrows `Real` = f64 to f64: no-ops there.
#![allow(clippy::unnecessary_cast, clippy::useless_conversion)]

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use super::check::check_vec3;
use super::mean::canonical64;
use super::{Quat, Real, Vec3, narrow_quat};
use crate::cpu::eigen::largest_eigenvector4;
use crate::cpu::groups::Groups;
use crate::error::{Error, Result, check_len};

/// scipy's `from_rotvec`, in f64.
fn from_rotvec(r: DVec3) -> DQuat {
    let angle = r.length();
    let scale = if angle <= 1e-3 {
        let a2 = angle * angle;
        0.5 - a2 / 48.0 + a2 * a2 / 3840.0
    } else {
        (angle * 0.5).sin() / angle
    };
    DQuat::from_xyzw(r.x * scale, r.y * scale, r.z * scale, (angle * 0.5).cos())
}

/// The Hamilton product `a ⊗ b`, on components (scipy's `compose_quat`).
fn compose(a: DQuat, b: DQuat) -> DQuat {
    DQuat::from_xyzw(
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    )
}

/// One group's rows, widened to f64.
struct Problem {
    a: Vec<DVec3>,
    b: Vec<DVec3>,
    w: Vec<f64>,
}

/// Kabsch/Wahba by Davenport's q-method: the unit quaternion of the rotation C maximizing
/// `tr(Cᵀ B)`, `B = Σ wᵢ aᵢ bᵢᵀ`, is the eigenvector of the largest eigenvalue of the 4×4
/// matrix below, and that eigenvalue is the maximum (scipy's Σ of the sign-corrected singular
/// values), so `ssd = Σ wᵢ (|aᵢ|² + |bᵢ|²) − 2λ`.
fn align_general(p: &Problem) -> (DQuat, f64) {
    let mut m = [[0.0f64; 3]; 3];
    let mut norms = 0.0;
    for ((a, b), w) in p.a.iter().zip(&p.b).zip(&p.w) {
        let (a3, b3) = (a.to_array(), b.to_array());
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += w * a3[i] * b3[j];
            }
        }
        norms += w * (a.length_squared() + b.length_squared());
    }
    align_from_sums(m, norms)
}

/// The general case from its sums: `m = Σ wᵢ aᵢ bᵢᵀ` and `norms = Σ wᵢ (|aᵢ|² + |bᵢ|²)`
/// (shared with the GPU, which accumulates them).
pub(crate) fn align_from_sums(m: [[f64; 3]; 3], norms: f64) -> (DQuat, f64) {
    let sigma = m[0][0] + m[1][1] + m[2][2];
    // Davenport's z, negated: his attitude matrix is passive, ours the active Hamilton one.
    let z = [m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]];
    let mut k = [[0.0f64; 4]; 4];
    for i in 0..3 {
        for j in 0..3 {
            k[i][j] = m[i][j] + m[j][i] - if i == j { sigma } else { 0.0 };
        }
        k[i][3] = z[i];
        k[3][i] = z[i];
    }
    k[3][3] = sigma;
    let (e, lambda) = largest_eigenvector4(k);
    let ssd = norms - 2.0 * lambda;
    (canonical64(DQuat::from_array(e)), ssd.max(0.0).sqrt())
}

/// scipy's special case for one vector pair or an infinite weight: the shortest rotation
/// taking the primary b onto the primary a, then the rotation about a that best aligns the
/// others (the "align-constrain" algorithm), scipy's steps one for one.
fn align_primary(p: &Problem, primary: usize, label: Option<i64>) -> Result<(DQuat, f64)> {
    let n = p.a.len();
    let (a_len, b_len) = (p.a[primary].length(), p.b[primary].length());
    if a_len == 0.0 || b_len == 0.0 {
        return Err(Error::InvalidParameter {
            name: "a",
            reason: format!(
                "{}cannot align zero length primary vectors",
                group_prefix(label)
            ),
        });
    }
    let a_pri = p.a[primary] / a_len;
    let b_pri = p.b[primary] / b_len;
    let mut cross = b_pri.cross(a_pri);
    let cross_norm = cross.length();
    let mut theta = cross_norm.atan2(a_pri.dot(b_pri));
    let tolerance = 1e-3;
    let mut q_flip = DQuat::IDENTITY;
    // Near π the Taylor series of x/sin(x) diverges: flip by π, then rotate back by π − θ.
    if std::f64::consts::PI - theta < tolerance {
        let r = if cross_norm == 0.0 {
            // Antiparallel: any axis orthogonal to a, built from its smallest component.
            let (x, y, z) = (a_pri.x, a_pri.y, a_pri.z);
            let abs = [x.abs(), y.abs(), z.abs()];
            let i = if abs[0] <= abs[1] && abs[0] <= abs[2] {
                0
            } else if abs[1] <= abs[2] {
                1
            } else {
                2
            };
            match i {
                0 => DVec3::new(0.0, -z, y),
                1 => DVec3::new(z, 0.0, -x),
                _ => DVec3::new(-y, x, 0.0),
            }
        } else {
            cross
        };
        q_flip = from_rotvec(r / r.length() * std::f64::consts::PI);
        theta = std::f64::consts::PI - theta;
        cross = -cross;
    }
    let theta2 = theta * theta;
    let r = if theta.abs() < tolerance {
        cross * (1.0 + theta2 / 6.0 + theta2 * theta2 * 7.0 / 360.0)
    } else {
        cross * theta / theta.sin()
    };
    let q_pri = compose(from_rotvec(r), q_flip);
    let q_opt = if n == 1 {
        q_pri
    } else {
        let (mut sin_sum, mut cos_sum) = (0.0, 0.0);
        for i in (0..n).filter(|&i| i != primary) {
            let c = apply(q_pri, p.b[i]);
            let a = p.a[i];
            sin_sum += p.w[i] * c.cross(a).dot(a_pri);
            cos_sum += p.w[i] * (c.dot(a) - c.dot(a_pri) * a.dot(a_pri));
        }
        let phi = sin_sum.atan2(cos_sum);
        compose(from_rotvec(a_pri * phi), q_pri)
    };
    // The infinitely weighted pair aligns exactly and adds nothing (scipy forces it to 0); a
    // single pair of finite weight counts with its weight.
    let mut ssd = 0.0;
    for i in 0..n {
        let w = if p.w[i].is_infinite() { 0.0 } else { p.w[i] };
        ssd += w * (p.a[i] - apply(q_opt, p.b[i])).length_squared();
    }
    Ok((q_opt, ssd.sqrt()))
}

/// scipy's `apply`: through the rotation matrix.
fn apply(q: DQuat, v: DVec3) -> DVec3 {
    glam::DMat3::from_quat(q) * v
}

fn group_prefix(label: Option<i64>) -> String {
    label.map_or(String::new(), |l| format!("group {l}: "))
}

/// Solves one problem (group label `label` in messages, `None` for all rows).
fn solve(p: &Problem, label: Option<i64>) -> Result<(DQuat, f64)> {
    let infinite: Vec<usize> = (0..p.w.len()).filter(|&i| p.w[i].is_infinite()).collect();
    let name = |reason: String| Error::InvalidParameter {
        name: "weights",
        reason: match label {
            Some(l) => format!("group {l}: {reason}"),
            None => reason,
        },
    };
    if infinite.len() > 1 {
        return Err(name("only one infinite weight is allowed".into()));
    }
    if p.a.len() == 1 {
        return align_primary(p, 0, label);
    }
    match infinite.first() {
        Some(&i) => align_primary(p, i, label),
        None => Ok(align_general(p)),
    }
}

fn check_inputs(a: &[Vec3], b: &[Vec3], weights: Option<&[Real]>) -> Result<()> {
    check_len("a", a.len(), "b", b.len())?;
    for (row, v) in a.iter().enumerate() {
        check_vec3("a", row, *v)?;
    }
    for (row, v) in b.iter().enumerate() {
        check_vec3("b", row, *v)?;
    }
    if let Some(w) = weights {
        check_len("weights", w.len(), "a", a.len())?;
        for (row, x) in w.iter().enumerate() {
            if x.is_nan() || *x < 0.0 {
                return Err(Error::InvalidParameter {
                    name: "weights",
                    reason: format!(
                        "row {row}: {x} is not a weight at or above 0 (one may be infinite)"
                    ),
                });
            }
        }
    }
    Ok(())
}

fn widen3(v: Vec3) -> DVec3 {
    DVec3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

fn problem(a: &[Vec3], b: &[Vec3], weights: Option<&[Real]>, g: &Groups, k: usize) -> Problem {
    let rows = g.ranges[k].clone().map(|pos| g.row(pos));
    let mut p = Problem {
        a: Vec::with_capacity(g.ranges[k].len()),
        b: Vec::with_capacity(g.ranges[k].len()),
        w: Vec::with_capacity(g.ranges[k].len()),
    };
    for row in rows {
        p.a.push(widen3(a[row]));
        p.b.push(widen3(b[row]));
        p.w.push(weights.map_or(1.0, |w| f64::from(w[row])));
    }
    p
}

/// The rotation that best maps the vectors `b` onto `a` and the root-sum-squared distance left,
/// as scipy's `Rotation.align_vectors(a, b, weights)`: C minimizing `½ Σ wᵢ |aᵢ − C bᵢ|²`
/// (Kabsch, solved here by Davenport's q-method in f64), and `rssd = √(Σ wᵢ |aᵢ − C bᵢ|²)`.
/// scipy's special cases: one pair gives the shortest rotation between them; one infinite weight
/// makes its pair primary (aligned exactly, then the others about it, its own distance counted
/// 0). The quaternion has w ≥ 0 in the general case (scipy's sign comes from its matrix
/// conversion); a degenerate set (all vectors on one line) gives one of the optimal rotations.
///
/// # Errors
/// No rows; mismatched lengths; a vector that is not finite; a negative or NaN weight, or more
/// than one infinite; a zero-length primary vector.
pub fn align(a: &[Vec3], b: &[Vec3], weights: Option<&[Real]>) -> Result<(Quat, Real)> {
    check_inputs(a, b, weights)?;
    if a.is_empty() {
        return Err(Error::InvalidParameter {
            name: "a",
            reason: "no vectors: there is nothing to align".into(),
        });
    }
    let g = Groups::one(a.len());
    let (q, rssd) = solve(&problem(a, b, weights, &g, 0), None)?;
    Ok((narrow_quat(q), rssd as Real))
}

/// One alignment per group of rows, the groups named by an integer label per row: the labels in
/// ascending order, each one's rotation and rssd, as [`align`] of its rows (in parallel over
/// groups). No rows give no groups.
///
/// # Errors
/// As [`align`], naming the group; `groups` of another length.
pub fn align_groups(
    a: &[Vec3],
    b: &[Vec3],
    weights: Option<&[Real]>,
    groups: &[i64],
) -> Result<(Vec<i64>, Vec<Quat>, Vec<Real>)> {
    check_inputs(a, b, weights)?;
    check_len("groups", groups.len(), "a", a.len())?;
    let g = Groups::of(groups);
    let solved = (0..g.labels.len())
        .into_par_iter()
        .map(|k| solve(&problem(a, b, weights, &g, k), Some(g.labels[k])))
        .collect::<Result<Vec<(DQuat, f64)>>>()?;
    let quats = solved.iter().map(|(q, _)| narrow_quat(*q)).collect();
    let rssd = solved.iter().map(|(_, r)| *r as Real).collect();
    Ok((g.labels, quats, rssd))
}
