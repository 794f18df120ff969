//! The mean rotation, of all rows or per group: scipy's `Rotation.mean`.

// The f64 copy of this file widens and narrows `Real` = f64 to f64: no-ops there.
#![allow(clippy::unnecessary_cast, clippy::useless_conversion)]

use rayon::prelude::*;

use super::check::check_quat;
use super::{Quat, Real, narrow_quat};
use crate::cpu::eigen::largest_eigenvector4;
use crate::cpu::groups::Groups;
use crate::error::{Error, Result, check_len};

/// The rows' weights checked: finite and at or above 0.
pub(super) fn check_weights(weights: Option<&[Real]>, rows: usize) -> Result<()> {
    let Some(w) = weights else { return Ok(()) };
    check_len("weights", w.len(), "rows", rows)?;
    for (row, x) in w.iter().enumerate() {
        if !x.is_finite() || *x < 0.0 {
            return Err(Error::InvalidParameter {
                name: "weights",
                reason: format!("row {row}: {x} is not a finite weight at or above 0"),
            });
        }
    }
    Ok(())
}

/// The sign scipy's canonical form takes: w ≥ 0, and at w = 0 the first non-zero of x, y, z
/// positive (an eigenvector's sign is arbitrary; this one is reproducible).
pub(super) fn canonical64(q: glam::DQuat) -> glam::DQuat {
    let flip = q.w < 0.0
        || (q.w == 0.0 && (q.x < 0.0 || (q.x == 0.0 && (q.y < 0.0 || (q.y == 0.0 && q.z < 0.0)))));
    if flip { -q } else { q }
}

/// The chordal mean of the rows `rows` (positions of `groups`' order).
fn mean_of(quats: &[Quat], weights: Option<&[Real]>, groups: &Groups, k: usize) -> Result<Quat> {
    // Σ wᵢ qᵢ qᵢᵀ in f64 whatever the precision: the eigenvector is as accurate as this sum.
    let mut m = [[0.0f64; 4]; 4];
    let mut total = 0.0;
    for pos in groups.ranges[k].clone() {
        let row = groups.row(pos);
        let q = quats[row];
        let q = [q.x, q.y, q.z, q.w].map(f64::from);
        let n2: f64 = q.iter().map(|x| x * x).sum();
        let w = weights.map_or(1.0, |w| f64::from(w[row])) / n2;
        total += w;
        for i in 0..4 {
            for j in i..4 {
                m[i][j] += w * q[i] * q[j];
            }
        }
    }
    if total.is_nan() || total <= 0.0 {
        return Err(Error::InvalidParameter {
            name: "weights",
            reason: format!(
                "the weights of {} sum to 0: its mean is undefined",
                if groups.ranges.len() == 1 {
                    "the rows".to_string()
                } else {
                    format!("group {}", groups.labels[k])
                }
            ),
        });
    }
    Ok(mean_from_sums(m))
}

/// The mean rotation from the upper triangle of `Σ wᵢ q̂ᵢ q̂ᵀᵢ` (q̂ᵢ = qᵢ/|qᵢ|): its largest
/// eigenvector, with scipy's canonical sign (shared with the GPU, which accumulates the sums).
pub(crate) fn mean_from_sums(m: [[f64; 4]; 4]) -> Quat {
    let (e, _) = largest_eigenvector4(m);
    narrow_quat(canonical64(glam::DQuat::from_array(e)))
}

fn check_quats(quats: &[Quat]) -> Result<()> {
    // Rows are checked in order, so the first bad one is named.
    quats
        .iter()
        .enumerate()
        .try_for_each(|(row, q)| check_quat("quats", row, *q))
}

/// The mean rotation of `quats`, optionally weighted, as scipy's `Rotation.mean`: the chordal
/// L2 mean, the eigenvector of the largest eigenvalue of `Σ wᵢ qᵢ qᵢᵀ` (each qᵢ made unit), so
/// `q` and `−q` count alike; returned with w ≥ 0 (scipy's sign is its eigen solver's).
///
/// # Errors
/// No rows; a quaternion that is not finite or has zero norm; a weight that is negative or not
/// finite, or weights that sum to 0; mismatched lengths.
pub fn mean(quats: &[Quat], weights: Option<&[Real]>) -> Result<Quat> {
    if quats.is_empty() {
        return Err(Error::InvalidParameter {
            name: "quats",
            reason: "no rotations: the mean of an empty set is undefined".into(),
        });
    }
    check_quats(quats)?;
    check_weights(weights, quats.len())?;
    mean_of(quats, weights, &Groups::one(quats.len()), 0)
}

/// One mean per group of rows, the groups named by an integer label per row: the labels in
/// ascending order and each one's mean, as [`mean`] of its rows (in parallel over groups).
/// No rows give no groups.
///
/// # Errors
/// As [`mean`], naming the group whose weights sum to 0; `groups` of another length.
pub fn mean_groups(
    quats: &[Quat],
    weights: Option<&[Real]>,
    groups: &[i64],
) -> Result<(Vec<i64>, Vec<Quat>)> {
    check_len("groups", groups.len(), "quats", quats.len())?;
    check_quats(quats)?;
    check_weights(weights, quats.len())?;
    let g = Groups::of(groups);
    let means = (0..g.labels.len())
        .into_par_iter()
        .map(|k| mean_of(quats, weights, &g, k))
        .collect::<Result<Vec<Quat>>>()?;
    Ok((g.labels, means))
}
