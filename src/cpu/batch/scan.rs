//! Orientation integration: the exponential map, gyro rates to increments, and the prefix
//! product (the sequential reference and the parallel lane scan).

use rayon::prelude::*;

use super::check::{BLOCK, avx2_dispatch, blocks, check_quat, check_vec3, par_map1};
use super::product::{hamilton, renormalize};
use super::{Quat, Real, Vec3};
use crate::convention::Frame;
use crate::error::{Result, check_len, check_positive};

/// Rows per scan block of [`prefix_product`]: fixed, so the result does not depend on the
/// number of threads.
const SCAN_BLOCK: usize = 1 << 14;

/// Independent sub-chains a scan block is split into, stepped in lockstep so that the
/// multiply latency of one hides behind the others.
const SCAN_LANES: usize = 8;

/// The exponential map: the unit quaternion of the rotation by |r| about r, exact for zero and
/// tiny angles (a Taylor series below 1e-3 rad, the threshold and terms scipy uses).
#[inline(always)]
pub(crate) fn rotvec_to_quat_row(r: Vec3) -> Quat {
    let angle = r.length();
    let scale = if angle <= 1e-3 {
        let a2 = angle * angle;
        0.5 - a2 / 48.0 + a2 * a2 / 3840.0
    } else {
        (angle * 0.5).sin() / angle
    };
    Quat::from_xyzw(r.x * scale, r.y * scale, r.z * scale, (angle * 0.5).cos())
}

/// [`rotvec_to_quat_row`] of `factor · r` for a block of rows, across which it vectorizes (the
/// polynomial sine and cosine); false when a result is not finite.
#[inline(always)]
#[allow(clippy::eq_op)]
fn exp_map_lanes(r: &[Vec3; BLOCK], factor: Real, out: &mut [Quat; BLOCK]) -> bool {
    let (mut v, mut half) = ([[0.0; BLOCK]; 3], [0.0; BLOCK]);
    let mut angle = [0.0; BLOCK];
    for (l, r) in r.iter().enumerate() {
        let (x, y, z) = (r.x * factor, r.y * factor, r.z * factor);
        (v[0][l], v[1][l], v[2][l]) = (x, y, z);
        angle[l] = (x * x + y * y + z * z).sqrt();
        half[l] = angle[l] * 0.5;
    }
    let (mut s, mut c) = ([0.0; BLOCK], [0.0; BLOCK]);
    super::trig::sin_cos_lanes(&half, &mut s, &mut c);
    let mut ok = true;
    for (l, o) in out.iter_mut().enumerate() {
        let a = angle[l];
        let a2 = a * a;
        let scale = if a <= 1e-3 {
            0.5 - a2 / 48.0 + a2 * a2 / 3840.0
        } else {
            s[l] / a
        };
        let q = [v[0][l] * scale, v[1][l] * scale, v[2][l] * scale, c[l]];
        ok &= (q[0] - q[0]) + (q[1] - q[1]) + (q[2] - q[2]) + (q[3] - q[3]) == 0.0;
        *o = Quat::from_array(q);
    }
    ok
}

avx2_dispatch!(fn exp_map_avx2(r: &[Vec3; BLOCK], factor: Real, out: &mut [Quat; BLOCK]) -> bool => exp_map_lanes);

/// [`exp_map_lanes`] on the widest vectors present.
pub(super) fn exp_map_block(r: &[Vec3; BLOCK], factor: Real, out: &mut [Quat; BLOCK]) -> bool {
    exp_map_avx2(r, factor, out)
}

/// Turns angular rates ω_k (rad/s, body frame) into increments: `dq_k` is the rotation of angle
/// |ω_k|·dt about ω_k (exact exponential map, correct for zero and tiny rates).
///
/// # Errors
/// Mismatched lengths; `dt` not finite and positive; a rate that is not finite.
pub fn gyro_to_delta(gyro: &[Vec3], dt: Real, out: &mut [Quat]) -> Result<()> {
    check_positive("dt", dt)?;
    check_len("gyro", gyro.len(), "out", out.len())?;
    par_map1(
        gyro,
        out,
        blocks(|w: &[Vec3; BLOCK], o: &mut [Quat; BLOCK]| exp_map_block(w, dt, o)),
        |row, w| check_vec3("gyro", row, *w),
    )
}

#[inline(always)]
fn step(frame: Frame, q: Quat, dq: Quat) -> Quat {
    match frame {
        Frame::Body => renormalize(hamilton(q, dq)),
        Frame::World => renormalize(hamilton(dq, q)),
    }
}

/// Eight lanes' orientations (or increments), component by component: x, y, z, w.
type Lanes = [[Real; SCAN_LANES]; 4];

/// One step of every lane, the operations of [`step`] in the same order (so the results are
/// bit-identical to it), written over component arrays so that the compiler vectorizes across
/// the lanes.
#[inline(always)]
fn lanes_step<const WORLD: bool>(acc: &mut Lanes, dq: &Lanes) {
    for l in 0..SCAN_LANES {
        let q = [acc[0][l], acc[1][l], acc[2][l], acc[3][l]];
        let d = [dq[0][l], dq[1][l], dq[2][l], dq[3][l]];
        let (a, b) = if WORLD { (d, q) } else { (q, d) };
        let x = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
        let y = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
        let z = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
        let w = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
        let inv = 1.0 / (x * x + y * y + z * z + w * w).sqrt();
        acc[0][l] = x * inv;
        acc[1][l] = y * inv;
        acc[2][l] = z * inv;
        acc[3][l] = w * inv;
    }
}

/// Row `t` of every lane of a full block, gathered into component arrays; every fourth row (one
/// 64-byte line of each lane) it prefetches the lines 64 rows ahead: eight lanes are more streams
/// than the hardware prefetcher follows well.
#[inline(always)]
fn gather(block: &[Quat], lane_len: usize, t: usize) -> Lanes {
    #[cfg(target_arch = "x86_64")]
    if t.is_multiple_of(4) {
        for l in 0..SCAN_LANES {
            let ahead = block.as_ptr().wrapping_add(l * lane_len + t + 64);
            // SAFETY: a prefetch is a hint: it never faults, even past the end of the block.
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                    ahead as *const i8,
                )
            };
        }
    }
    let mut g = [[0.0; SCAN_LANES]; 4];
    for l in 0..SCAN_LANES {
        let q = block[l * lane_len + t];
        g[0][l] = q.x;
        g[1][l] = q.y;
        g[2][l] = q.z;
        g[3][l] = q.w;
    }
    g
}

fn lanes_from(quats: &[Quat]) -> Lanes {
    let mut g = [[0.0; SCAN_LANES]; 4];
    for (l, q) in quats.iter().enumerate() {
        g[0][l] = q.x;
        g[1][l] = q.y;
        g[2][l] = q.z;
        g[3][l] = q.w;
    }
    g
}

fn lane(g: &Lanes, l: usize) -> Quat {
    Quat::from_xyzw(g[0][l], g[1][l], g[2][l], g[3][l])
}

/// One product step of every lane without the renormalization (pass 1 only needs the lanes'
/// totals: a unit product drifts from norm 1 by about one rounding per step, renormalized in
/// blocks of 64 steps and at the end).
#[inline(always)]
fn lanes_product<const WORLD: bool>(acc: &mut Lanes, dq: &Lanes) {
    for l in 0..SCAN_LANES {
        let q = [acc[0][l], acc[1][l], acc[2][l], acc[3][l]];
        let d = [dq[0][l], dq[1][l], dq[2][l], dq[3][l]];
        let (a, b) = if WORLD { (d, q) } else { (q, d) };
        acc[0][l] = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
        acc[1][l] = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
        acc[2][l] = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
        acc[3][l] = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
    }
}

#[inline(always)]
fn lanes_renormalize(acc: &mut Lanes) {
    for l in 0..SCAN_LANES {
        let inv = 1.0
            / (acc[0][l] * acc[0][l]
                + acc[1][l] * acc[1][l]
                + acc[2][l] * acc[2][l]
                + acc[3][l] * acc[3][l])
                .sqrt();
        for c in acc.iter_mut() {
            c[l] *= inv;
        }
    }
}

/// The lane totals of one full scan block (pass 1 of [`prefix_product`]).
#[inline(always)]
fn reduce_block_body<const WORLD: bool>(block: &[Quat], lane_len: usize) -> Lanes {
    let mut acc = lanes_from(&[Quat::IDENTITY; SCAN_LANES]);
    for t in 0..lane_len {
        lanes_product::<WORLD>(&mut acc, &gather(block, lane_len, t));
        if t % 64 == 63 {
            lanes_renormalize(&mut acc);
        }
    }
    lanes_renormalize(&mut acc);
    acc
}

/// Every orientation of one full scan block from its lanes' carries (pass 2).
#[inline(always)]
fn sweep_block_body<const WORLD: bool>(
    block: Option<&[Quat]>,
    lane_len: usize,
    carry: &[Quat],
    o: &mut [Quat],
) {
    let mut acc = lanes_from(carry);
    for t in 0..lane_len {
        // In place (`block` None) the increments are read from `o`, each before it is replaced.
        let d = match block {
            Some(b) => gather(b, lane_len, t),
            None => gather(o, lane_len, t),
        };
        lanes_step::<WORLD>(&mut acc, &d);
        for l in 0..SCAN_LANES {
            o[l * lane_len + t] = lane(&acc, l);
        }
    }
}

// The lane loops compiled twice on x86-64: for the baseline (SSE2) and for AVX, chosen at run
// time. AVX only widens the vectors (8 f32 lanes in one register); no FMA, so the results are the
// same bit for bit on every machine.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn reduce_block_avx<const WORLD: bool>(block: &[Quat], lane_len: usize) -> Lanes {
    reduce_block_body::<WORLD>(block, lane_len)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn sweep_block_avx<const WORLD: bool>(
    block: Option<&[Quat]>,
    lane_len: usize,
    carry: &[Quat],
    o: &mut [Quat],
) {
    sweep_block_body::<WORLD>(block, lane_len, carry, o)
}

fn reduce_block<const WORLD: bool>(block: &[Quat], lane_len: usize) -> Lanes {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: AVX is present (checked just above).
        return unsafe { reduce_block_avx::<WORLD>(block, lane_len) };
    }
    reduce_block_body::<WORLD>(block, lane_len)
}

fn sweep_block<const WORLD: bool>(
    block: Option<&[Quat]>,
    lane_len: usize,
    carry: &[Quat],
    o: &mut [Quat],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: AVX is present (checked just above).
        return unsafe { sweep_block_avx::<WORLD>(block, lane_len, carry, o) };
    }
    sweep_block_body::<WORLD>(block, lane_len, carry, o)
}

/// Integrates orientation increments one after another, in order: row k of `out` is the
/// orientation after sample k, `q_k = q_{k−1} ⊗ dq_k` ([`Frame::Body`]) or
/// `q_k = dq_k ⊗ q_{k−1}` ([`Frame::World`]), `q_{−1} = initial`, renormalized at every step.
///
/// This is the sequential reference of [`prefix_product`], which gives the same result faster.
///
/// # Errors
/// Mismatched lengths; an increment or `initial` that is not finite or has zero norm.
pub fn prefix_product_sequential(
    dq: &[Quat],
    initial: Quat,
    frame: Frame,
    out: &mut [Quat],
) -> Result<()> {
    check_quat("initial", 0, initial)?;
    check_len("increments", dq.len(), "out", out.len())?;
    let mut q = renormalize(initial);
    for (row, (d, o)) in dq.iter().zip(out.iter_mut()).enumerate() {
        check_quat("increments", row, *d)?;
        q = step(frame, q, *d);
        *o = q;
    }
    Ok(())
}

/// Integrates orientation increments in parallel, with the result of
/// [`prefix_product_sequential`] up to rounding: row k of `out` is the orientation after
/// sample k, `q_k = q_{k−1} ⊗ dq_k` ([`Frame::Body`]) or `q_k = dq_k ⊗ q_{k−1}`
/// ([`Frame::World`]), from `q_{−1} = initial`, renormalized.
///
/// A scan as the GPU does it: the input is cut into fixed blocks of independent lanes; each
/// lane's product is reduced (in parallel, lanes in lockstep), the lane totals are chained into
/// carries in order, then every lane is swept again from its carry. Block sizes do not depend on
/// the thread count, so the result is the same on every machine.
///
/// # Errors
/// Mismatched lengths; an increment or `initial` that is not finite or has zero norm.
pub fn prefix_product(dq: &[Quat], initial: Quat, frame: Frame, out: &mut [Quat]) -> Result<()> {
    check_len("increments", dq.len(), "out", out.len())?;
    match frame {
        Frame::Body => prefix_product_lanes::<false>(Some(dq), initial, out),
        Frame::World => prefix_product_lanes::<true>(Some(dq), initial, out),
    }
}

/// [`prefix_product`] in place: `q` holds the increments and receives the orientations (the
/// same results, without a second buffer).
///
/// # Errors
/// As [`prefix_product`].
pub fn prefix_product_in_place(q: &mut [Quat], initial: Quat, frame: Frame) -> Result<()> {
    match frame {
        Frame::Body => prefix_product_lanes::<false>(None, initial, q),
        Frame::World => prefix_product_lanes::<true>(None, initial, q),
    }
}

/// The lane scan; `dq` None: in place, the increments read from `out`.
fn prefix_product_lanes<const WORLD: bool>(
    dq: Option<&[Quat]>,
    initial: Quat,
    out: &mut [Quat],
) -> Result<()> {
    let frame = if WORLD { Frame::World } else { Frame::Body };
    check_quat("initial", 0, initial)?;
    let lane_len = SCAN_BLOCK / SCAN_LANES;
    let input: &[Quat] = dq.unwrap_or(&*out);
    // Pass 1: the product of every lane (the last, short lanes too), in parallel by block.
    let lane_totals: Vec<Quat> = input
        .par_chunks(SCAN_BLOCK)
        .flat_map_iter(|block| {
            let mut totals = [Quat::IDENTITY; SCAN_LANES];
            if block.len() == SCAN_BLOCK {
                let acc = reduce_block::<WORLD>(block, lane_len);
                for (l, total) in totals.iter_mut().enumerate() {
                    *total = lane(&acc, l);
                }
            } else {
                for (total, lane) in totals.iter_mut().zip(block.chunks(lane_len)) {
                    *total = lane
                        .iter()
                        .fold(Quat::IDENTITY, |acc, d| step(frame, acc, *d));
                }
            }
            totals.into_iter().take(block.len().div_ceil(lane_len))
        })
        .collect();
    if let Some(bad) = lane_totals.iter().position(|t| !t.is_finite()) {
        let start = bad * lane_len;
        let end = (start + lane_len).min(input.len());
        for (i, d) in input[start..end].iter().enumerate() {
            check_quat("increments", start + i, *d)?;
        }
    }
    // The carries: the orientation before each lane, in order.
    let mut carries = Vec::with_capacity(lane_totals.len());
    let mut q = renormalize(initial);
    for total in &lane_totals {
        carries.push(q);
        q = step(frame, q, *total);
    }
    // Pass 2: sweep every lane from its carry, lanes in lockstep.
    out.par_chunks_mut(SCAN_BLOCK)
        .enumerate()
        .zip(carries.par_chunks(SCAN_LANES))
        .for_each(|((b, o), carry)| {
            let block = dq.map(|d| &d[b * SCAN_BLOCK..b * SCAN_BLOCK + o.len()]);
            if o.len() == SCAN_BLOCK {
                sweep_block::<WORLD>(block, lane_len, carry, o);
            } else {
                for (l, (o, start)) in o.chunks_mut(lane_len).zip(carry).enumerate() {
                    let mut a = *start;
                    for (i, o) in o.iter_mut().enumerate() {
                        let d = block.map_or(*o, |b| b[l * lane_len + i]);
                        a = step(frame, a, d);
                        *o = a;
                    }
                }
            }
        });
    Ok(())
}
