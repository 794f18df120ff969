//! The sign of unit quaternions (q and −q are one rotation): scipy's canonical sign, and signs
//! made continuous along a track.

use rayon::prelude::*;

use super::Quat;
use super::check::{CHUNK, check_quat, first_error, norm_ok, par_map1, rows};
use super::product::{norm2, renormalize};
use crate::error::{Result, check_len};

/// `q` or `−q`, whichever has scipy's canonical sign: w > 0, or with w = 0 the first non-zero
/// of x, y, z positive.
#[inline(always)]
pub(super) fn canonical_sign(q: Quat) -> Quat {
    let lead = if q.w != 0.0 {
        q.w
    } else if q.x != 0.0 {
        q.x
    } else if q.y != 0.0 {
        q.y
    } else {
        q.z
    };
    if lead < 0.0 { -q } else { q }
}

/// Normalizes each quaternion and gives it scipy's canonical sign (`as_quat(canonical=True)`):
/// w > 0, or with w = 0 the first non-zero of x, y, z positive.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn canonical(quats: &[Quat], out: &mut [Quat]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    par_map1(
        quats,
        out,
        rows(|q: Quat| {
            let n2 = norm2(q);
            let r = canonical_sign(renormalize(q));
            (r, norm_ok(n2) & r.is_finite())
        }),
        |row, q| check_quat("quats", row, *q),
    )
}

/// Normalizes each quaternion and flips signs along the track so that consecutive rows have a
/// non-negative dot product (row 0 keeps its sign): what plotting and interpolation need.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn continuous(quats: &[Quat], out: &mut [Quat]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    // Each chunk is made continuous from its own first row, in parallel; then whole chunks are
    // flipped to continue the chunk before (a prefix XOR of one flip per chunk).
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(quats.par_chunks(CHUNK))
        .enumerate()
        .filter_map(|(c, (o, q))| {
            let mut ok = true;
            let mut prev: Option<Quat> = None;
            for (q, o) in q.iter().zip(o.iter_mut()) {
                ok &= norm_ok(norm2(*q));
                let mut r = renormalize(*q);
                if let Some(p) = prev
                    && p.dot(r) < 0.0
                {
                    r = -r;
                }
                ok &= r.is_finite();
                *o = r;
                prev = Some(r);
            }
            if ok {
                return None;
            }
            q.iter()
                .enumerate()
                .find_map(|(i, x)| check_quat("quats", c * CHUNK + i, *x).err())
        });
    first_error(errors)?;
    let mut flips = Vec::with_capacity(out.len().div_ceil(CHUNK));
    let mut flip = false;
    let mut last: Option<Quat> = None;
    for chunk in out.chunks(CHUNK) {
        if let Some(l) = last {
            // `l` is the previous chunk's last row as it will be written (after its own flip).
            flip = l.dot(chunk[0]) < 0.0;
        }
        flips.push(flip);
        let end = chunk[chunk.len() - 1];
        last = Some(if flip { -end } else { end });
    }
    out.par_chunks_mut(CHUNK)
        .zip(flips.par_iter())
        .filter(|(_, f)| **f)
        .for_each(|(o, _)| o.iter_mut().for_each(|q| *q = -*q));
    Ok(())
}
