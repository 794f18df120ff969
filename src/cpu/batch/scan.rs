//! Orientation integration: the exponential map, gyro rates to increments, and the prefix
//! product (the sequential reference and the parallel lane scan; its use on rates is `rates.rs`).
//! The running orientation is f64 in both precisions (lanes, carries, and increments made from
//! rates), the engine's precision only at the edges: f32 in, f32 out, the error of f32 inputs and not of an f32 chain.

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use super::check::{BLOCK, avx2_dispatch, blocks, check_quat, check_vec3, par_map1};
use super::{Quat, Real, Vec3, narrow_quat, widen_quat};
use crate::convention::Frame;
use crate::error::{Result, check_len, check_positive};

/// Rows per scan block of [`prefix_product`]: fixed, so the result does not depend on the
/// number of threads.
pub(super) const SCAN_BLOCK: usize = 1 << 14;

/// Independent sub-chains a scan block is split into, stepped in lockstep so that the
/// multiply latency of one hides behind the others.
pub(super) const SCAN_LANES: usize = 8;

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

/// Eight lanes' orientations (or increments), component by component (x, y, z, w), in f64 in
/// both precisions: the running product of millions of increments is what limits an f32 chain
/// (each f32 step rounds the orientation by ~6e-8 rad, and gyro dead reckoning turns that tilt
/// into g·t²/2 of position), so the state is carried in f64 and only the outputs are rounded.
type Lanes = [[f64; SCAN_LANES]; 4];

/// The exponential map in f64, for increments made from rates inside the scan: ω·dt is taken in
/// f64 and never rounded to f32. Below 0.25 rad (every gyro step short of 50 rad/s at 200 Hz)
/// sin(x)/x and cos(x), x = |r|/2, by their Taylor series through x¹⁰ and x¹² (truncation under
/// 1e-20, so f64 rounding is the error), which costs a few multiplies instead of sin and cos.
#[inline(always)]
pub(crate) fn rotvec_to_dquat(r: DVec3) -> DQuat {
    let a2 = r.length_squared();
    if a2 <= 0.0625 {
        // Horner in x² with the coefficients as constants (a division per term would cost more
        // than sin and cos).
        let x2 = 0.25 * a2;
        let sinc = 1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0
                    + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0 + x2 * (-1.0 / 39916800.0)))));
        let cos = 1.0
            + x2 * (-0.5
                + x2 * (1.0 / 24.0
                    + x2 * (-1.0 / 720.0
                        + x2 * (1.0 / 40320.0
                            + x2 * (-1.0 / 3628800.0 + x2 * (1.0 / 479001600.0))))));
        let s = 0.5 * sinc;
        return DQuat::from_xyzw(r.x * s, r.y * s, r.z * s, cos);
    }
    let angle = a2.sqrt();
    let scale = (angle * 0.5).sin() / angle;
    DQuat::from_xyzw(r.x * scale, r.y * scale, r.z * scale, (angle * 0.5).cos())
}

#[inline(always)]
fn hamilton_wide(a: DQuat, b: DQuat) -> DQuat {
    DQuat::from_xyzw(
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    )
}

#[inline(always)]
fn renormalize_wide(q: DQuat) -> DQuat {
    let inv = 1.0 / (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    DQuat::from_xyzw(q.x * inv, q.y * inv, q.z * inv, q.w * inv)
}

/// One renormalized step in the frame's order (the operations of [`lanes_step`], so the two
/// agree bit for bit).
#[inline(always)]
fn step_wide<const WORLD: bool>(q: DQuat, dq: DQuat) -> DQuat {
    if WORLD {
        renormalize_wide(hamilton_wide(dq, q))
    } else {
        renormalize_wide(hamilton_wide(q, dq))
    }
}

/// One step of every lane, the operations of [`step_wide`] in the same order, written over
/// component arrays so that the compiler vectorizes across the lanes.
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

/// Row `t` of every lane of a full block (`inc` takes the row within the block).
#[inline(always)]
fn gather(inc: &impl Fn(usize) -> DQuat, lane_len: usize, t: usize) -> Lanes {
    let q: [DQuat; SCAN_LANES] = std::array::from_fn(|l| inc(l * lane_len + t));
    [
        q.map(|q| q.x),
        q.map(|q| q.y),
        q.map(|q| q.z),
        q.map(|q| q.w),
    ]
}

fn lanes_from(quats: &[DQuat]) -> Lanes {
    let mut g = [[0.0; SCAN_LANES]; 4];
    for (l, q) in quats.iter().enumerate() {
        g[0][l] = q.x;
        g[1][l] = q.y;
        g[2][l] = q.z;
        g[3][l] = q.w;
    }
    g
}

fn lane(g: &Lanes, l: usize) -> DQuat {
    DQuat::from_xyzw(g[0][l], g[1][l], g[2][l], g[3][l])
}

/// The lane totals of one full scan block (pass 1).
#[inline(always)]
fn reduce_block_body<const WORLD: bool>(inc: &impl Fn(usize) -> DQuat, lane_len: usize) -> Lanes {
    let mut acc = lanes_from(&[DQuat::IDENTITY; SCAN_LANES]);
    for t in 0..lane_len {
        lanes_product::<WORLD>(&mut acc, &gather(inc, lane_len, t));
        if t % 64 == 63 {
            lanes_renormalize(&mut acc);
        }
    }
    lanes_renormalize(&mut acc);
    acc
}

/// Every orientation of one full scan block from its lanes' carries (pass 2), handed to `emit`
/// with its row in the block.
#[inline(always)]
fn sweep_block_body<const WORLD: bool>(
    inc: &impl Fn(usize) -> DQuat,
    lane_len: usize,
    carry: &[DQuat],
    emit: &mut impl FnMut(usize, DQuat),
) {
    let mut acc = lanes_from(carry);
    for t in 0..lane_len {
        lanes_step::<WORLD>(&mut acc, &gather(inc, lane_len, t));
        for l in 0..SCAN_LANES {
            emit(l * lane_len + t, lane(&acc, l));
        }
    }
}

// The lane loops compiled twice on x86-64: for the baseline (SSE2) and for AVX, chosen at run
// time. AVX only widens the vectors (four f64 lanes in one register); no FMA, so the results are
// the same bit for bit on every machine.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn reduce_block_avx<const WORLD: bool>(inc: &impl Fn(usize) -> DQuat, lane_len: usize) -> Lanes {
    reduce_block_body::<WORLD>(inc, lane_len)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn sweep_block_avx<const WORLD: bool>(
    inc: &impl Fn(usize) -> DQuat,
    lane_len: usize,
    carry: &[DQuat],
    emit: &mut impl FnMut(usize, DQuat),
) {
    sweep_block_body::<WORLD>(inc, lane_len, carry, emit)
}

fn reduce_block<const WORLD: bool>(inc: &impl Fn(usize) -> DQuat, lane_len: usize) -> Lanes {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: AVX is present (checked just above).
        return unsafe { reduce_block_avx::<WORLD>(inc, lane_len) };
    }
    reduce_block_body::<WORLD>(inc, lane_len)
}

/// Every orientation of block `b` (`len` rows) from its lanes' carries: `inc` and `emit` take the
/// row within the block. The lanes of a full block run in lockstep, a short last block lane by
/// lane (the same operations, so the results do not depend on which).
pub(crate) fn sweep_block<const WORLD: bool>(
    len: usize,
    carry: &[DQuat],
    inc: impl Fn(usize) -> DQuat,
    mut emit: impl FnMut(usize, DQuat),
) {
    let lane_len = SCAN_BLOCK / SCAN_LANES;
    if len == SCAN_BLOCK {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: AVX is present (checked just above).
            return unsafe { sweep_block_avx::<WORLD>(&inc, lane_len, carry, &mut emit) };
        }
        return sweep_block_body::<WORLD>(&inc, lane_len, carry, &mut emit);
    }
    for (l, start) in carry.iter().enumerate().take(len.div_ceil(lane_len)) {
        let mut q = *start;
        for i in l * lane_len..((l + 1) * lane_len).min(len) {
            q = step_wide::<WORLD>(q, inc(i));
            emit(i, q);
        }
    }
}

/// Pass 1 and the carries of the lane scan over `n` increments (`inc` takes the row): the
/// orientation before every lane, in f64, `SCAN_LANES` per block of [`SCAN_BLOCK`] rows. A lane
/// whose total is not finite is re-read with `check`, whose first error is returned; then
/// `initial` is checked (in the engine's precision).
pub(crate) fn lane_carries<const WORLD: bool>(
    n: usize,
    inc: &(impl Fn(usize) -> DQuat + Sync),
    check: impl Fn(usize) -> Result<()>,
    initial: DQuat,
) -> Result<Vec<DQuat>> {
    let lane_len = SCAN_BLOCK / SCAN_LANES;
    let blocks = n.div_ceil(SCAN_BLOCK);
    let lane_totals: Vec<DQuat> = (0..blocks)
        .into_par_iter()
        .flat_map_iter(|b| {
            let start = b * SCAN_BLOCK;
            let len = SCAN_BLOCK.min(n - start);
            let local = |i: usize| inc(start + i);
            let mut totals = [DQuat::IDENTITY; SCAN_LANES];
            if len == SCAN_BLOCK {
                let acc = reduce_block::<WORLD>(&local, lane_len);
                for (l, total) in totals.iter_mut().enumerate() {
                    *total = lane(&acc, l);
                }
            } else {
                for (l, total) in totals.iter_mut().enumerate().take(len.div_ceil(lane_len)) {
                    *total = (l * lane_len..((l + 1) * lane_len).min(len))
                        .fold(DQuat::IDENTITY, |acc, i| step_wide::<WORLD>(acc, local(i)));
                }
            }
            totals.into_iter().take(len.div_ceil(lane_len))
        })
        .collect();
    if let Some(bad) = lane_totals.iter().position(|t| !t.is_finite()) {
        let start = bad * lane_len;
        for k in start..(start + lane_len).min(n) {
            check(k)?;
        }
    }
    check_quat("initial", 0, narrow_quat(initial))?;
    let mut carries = Vec::with_capacity(blocks * SCAN_LANES);
    let mut q = renormalize_wide(initial);
    for total in &lane_totals {
        carries.push(q);
        q = step_wide::<WORLD>(q, *total);
    }
    Ok(carries)
}

/// Integrates orientation increments one after another, in order: row k of `out` is the
/// orientation after sample k, `q_k = q_{k−1} ⊗ dq_k` ([`Frame::Body`]) or
/// `q_k = dq_k ⊗ q_{k−1}` ([`Frame::World`]), `q_{−1} = initial`, renormalized at every step;
/// the running orientation is carried in f64 (in the f32 engine too) and rounded once per row.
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
    let mut q = renormalize_wide(widen_quat(initial));
    for (row, (d, o)) in dq.iter().zip(out.iter_mut()).enumerate() {
        check_quat("increments", row, *d)?;
        q = match frame {
            Frame::Body => step_wide::<false>(q, widen_quat(*d)),
            Frame::World => step_wide::<true>(q, widen_quat(*d)),
        };
        *o = narrow_quat(q);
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
/// the thread count, so the result is the same on every machine. Lanes and carries are f64 in
/// both engines; only the outputs are rounded to the engine's precision.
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
    check_quat("initial", 0, initial)?;
    let n = out.len();
    let carries = {
        let input: &[Quat] = dq.unwrap_or(&*out);
        lane_carries::<WORLD>(
            n,
            &|k| widen_quat(input[k]),
            |k| check_quat("increments", k, input[k]),
            widen_quat(initial),
        )?
    };
    out.par_chunks_mut(SCAN_BLOCK)
        .enumerate()
        .zip(carries.par_chunks(SCAN_LANES))
        .for_each(|((b, o), carry)| {
            let start = b * SCAN_BLOCK;
            let len = o.len();
            match dq {
                Some(d) => sweep_block::<WORLD>(
                    len,
                    carry,
                    |i| widen_quat(d[start + i]),
                    |i, q| o[i] = narrow_quat(q),
                ),
                None => {
                    // In place: the block's increments are read from a copy, so that each
                    // orientation can be written over its increment.
                    let copy = o.to_vec();
                    sweep_block::<WORLD>(
                        len,
                        carry,
                        |i| widen_quat(copy[i]),
                        |i, q| o[i] = narrow_quat(q),
                    )
                }
            }
        });
    Ok(())
}

/// Rows per block of the lane scan (for callers that sweep blocks with [`sweep_rates_block`]).
pub(crate) const fn scan_block() -> usize {
    SCAN_BLOCK
}

/// Lanes per block of the lane scan.
pub(crate) const fn scan_lanes() -> usize {
    SCAN_LANES
}
