//! Spherical linear interpolation between key rotations at query times: scipy's `Slerp`.

// The f64 copy of this file narrows f64 to `Real` = f64: a no-op cast there.
#![allow(clippy::unnecessary_cast)]

use rayon::prelude::*;

use super::check::{CHUNK, check_quat, first_error};
use super::product::hamilton;
use super::scan::rotvec_to_quat_row;
use super::{Quat, Real, Vec3};
use crate::error::{Error, Result, check_len};

/// scipy's `as_rotvec` of a unit quaternion: the canonical sign (w ≥ 0) first, so the rotation
/// vector's angle is at most π: the shorter arc (shared with the GPU's key table).
pub(crate) fn rotvec_of_unit(q: Quat) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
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

/// The index `i` of the segment `[times[i], times[i+1]]` that holds `t` (scipy's: the last
/// segment for `t == times[last]`, the first for `t == times[0]`), searched from `hint` first
/// (sorted queries then cost a step each: a merge) and by bisection otherwise.
#[inline]
fn segment(times: &[f64], t: f64, hint: usize) -> usize {
    let last = times.len() - 2;
    if times[hint] < t && t <= times[hint + 1] {
        return hint;
    }
    if hint < last && times[hint + 1] < t && t <= times[hint + 2] {
        return hint + 1;
    }
    // The number of keys before t, minus one: numpy's `searchsorted(times, t) - 1`.
    times
        .partition_point(|&k| k < t)
        .saturating_sub(1)
        .min(last)
}

/// The rotations at times `at` interpolated between the key rotations `keys` at strictly
/// increasing `times`, as scipy's `Slerp(times, keys)(at)`: between keys `i` and `i+1`,
/// `keys[i] ⊗ exp(α·log(keys[i]⁻¹ ⊗ keys[i+1]))` with `α = (t − tᵢ)/(tᵢ₊₁ − tᵢ)`, the relative
/// rotation taken on its shorter arc (angle ≤ π, so a key and its negation interpolate alike);
/// exactly `±keys[i]/|keys[i]|` at `t = tᵢ` (the sign the arc arrives with). With `clamp`, a time outside `[times[0],
/// times[last]]` takes the nearest end's rotation. Times are f64 in both precisions (stamps in
/// seconds since an epoch need it).
///
/// # Errors
/// Mismatched lengths; fewer than 2 keys; a time that is not finite or not after the previous
/// one (naming its row); a key that is not finite or has zero norm; a query time that is not
/// finite, or outside the keys' range without `clamp`.
pub fn slerp(
    times: &[f64],
    keys: &[Quat],
    at: &[f64],
    clamp: bool,
    out: &mut [Quat],
) -> Result<()> {
    check_len("times", times.len(), "keys", keys.len())?;
    check_len("at", at.len(), "out", out.len())?;
    if keys.len() < 2 {
        return Err(Error::InvalidParameter {
            name: "keys",
            reason: format!(
                "{} key rotation{} given: interpolation needs at least 2 (as scipy's Slerp)",
                keys.len(),
                if keys.len() == 1 { "" } else { "s" }
            ),
        });
    }
    for (row, t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(Error::NonFinite {
                field: "times",
                row,
            });
        }
        if row > 0 && *t <= times[row - 1] {
            return Err(Error::InvalidParameter {
                name: "times",
                reason: format!(
                    "row {row}: {t} is not after row {}'s {}: key times must be strictly increasing",
                    row - 1,
                    times[row - 1]
                ),
            });
        }
    }
    for (row, q) in keys.iter().enumerate() {
        check_quat("keys", row, *q)?;
    }
    // Per segment, as scipy's constructor: the start key (unit) and the relative rotation's
    // rotation vector.
    let starts: Vec<Quat> = keys.iter().map(|q| q.normalize()).collect();
    let arcs: Vec<Vec3> = starts
        .windows(2)
        .map(|w| rotvec_of_unit(hamilton(w[0].conjugate(), w[1])))
        .collect();
    // Each segment's end, exactly: the next key, negated where the shorter arc ends at −key
    // (where scipy's product lands, up to rounding).
    let ends: Vec<Quat> = starts
        .windows(2)
        .map(|w| {
            if hamilton(w[0].conjugate(), w[1]).w < 0.0 {
                -w[1]
            } else {
                w[1]
            }
        })
        .collect();
    let (first, last) = (times[0], times[times.len() - 1]);
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(at.par_chunks(CHUNK))
        .enumerate()
        .filter_map(|(c, (out, at))| {
            let mut hint = 0;
            for (i, (o, &t)) in out.iter_mut().zip(at).enumerate() {
                let row = c * CHUNK + i;
                let t = match query_time(t, row, first, last, clamp) {
                    Ok(t) => t,
                    Err(e) => return Some(e),
                };
                hint = segment(times, t, hint);
                let alpha = (t - times[hint]) / (times[hint + 1] - times[hint]);
                *o = if alpha == 1.0 {
                    ends[hint]
                } else {
                    hamilton(starts[hint], rotvec_to_quat_row(arcs[hint] * alpha as Real))
                };
            }
            None
        });
    first_error(errors)
}

/// Query time `t` of row `row` checked against the key times [`first`, `last`]: clamped into
/// them with `clamp`, else refused outside them (the CPU's and the GPU's refusal alike).
///
/// # Errors
/// A time that is not finite, or outside the keys without `clamp`.
pub(crate) fn query_time(t: f64, row: usize, first: f64, last: f64, clamp: bool) -> Result<f64> {
    if !t.is_finite() {
        return Err(Error::NonFinite { field: "at", row });
    }
    if clamp {
        Ok(t.clamp(first, last))
    } else if t < first || t > last {
        Err(Error::InvalidParameter {
            name: "at",
            reason: format!(
                "row {row}: {t} is outside the key times [{first}, {last}] (clamp takes the nearest key)"
            ),
        })
    } else {
        Ok(t)
    }
}
