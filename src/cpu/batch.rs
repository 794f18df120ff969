// The batch operations, written once for both precisions.
//
// `cpu::f32` and `cpu::f64` each `include!` this file after naming, for their precision:
// `Real`, `Quat`, `Vec2`, `Vec3`, `Vec4`, `Mat2`, `Mat3`, `GIMBAL_EPS`, `ORTHOGONAL_TOL`, and the
// helpers `widen_mat3` / `narrow_quat` (to and from f64) and `rotate_each_fast` (the row loop of
// `rotate_each`, SIMD in f32). Nothing here names a precision.
//
// Every operation has the same shape: input slices, an output slice of the same length, a
// `Result`. Quaternions stand for rotations: a non-unit quaternion is the rotation of q/|q|,
// and NaN, infinity or a zero norm is an error naming the row. The kernels run over chunks in
// parallel (rayon) and only flag a suspect chunk; the flagged chunk is then re-read row by row,
// so the check costs nearly nothing on good data and the first bad row is always the one named.
// On error the output's content is unspecified.

use rayon::prelude::*;

use crate::convention::{AngleUnit, EulerSeq, Frame};
use crate::error::{Error, Result, check_len};

/// Rows per parallel task: big enough to amortize scheduling, small enough to balance cores.
const CHUNK: usize = 1 << 14;

/// Rows per scan block of [`prefix_product`]: fixed, so the result does not depend on the
/// number of threads.
const SCAN_BLOCK: usize = 1 << 14;

/// Independent sub-chains a scan block is split into, stepped in lockstep so that the
/// multiply latency of one hides behind the others.
const SCAN_LANES: usize = 8;

// ---------------------------------------------------------------------------------------------
// Row checks and the parallel drivers.

/// Branch-free (`&`, not `&&`), so the row loops that use it stay straight-line code.
#[inline(always)]
#[allow(clippy::manual_range_contains)]
fn norm_ok(n2: Real) -> bool {
    (n2 >= Real::MIN_POSITIVE) & (n2 <= Real::MAX)
}

#[inline(always)]
#[allow(clippy::eq_op)]
fn finite3(v: Vec3) -> bool {
    // `x - x` is 0 for finite x and NaN otherwise; one comparison checks all three.
    (v.x - v.x) + (v.y - v.y) + (v.z - v.z) == 0.0
}

/// The exact diagnosis of one quaternion: finite, non-zero, norm representable.
fn check_quat(field: &'static str, row: usize, q: Quat) -> Result<()> {
    if !q.is_finite() {
        return Err(Error::NonFinite { field, row });
    }
    let n2 = q.length_squared();
    if n2.is_infinite() {
        return Err(Error::NormOverflow { field, row });
    }
    if n2 < Real::MIN_POSITIVE {
        return Err(Error::ZeroNorm { field, row });
    }
    Ok(())
}

fn check_vec3(field: &'static str, row: usize, v: Vec3) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { field, row })
    }
}

fn check_real(name: &'static str, x: Real, positive: bool) -> Result<()> {
    if !x.is_finite() || (positive && x <= 0.0) {
        let want = if positive {
            "a finite number above 0"
        } else {
            "a finite number"
        };
        return Err(Error::InvalidParameter {
            name,
            reason: format!("{x} is not {want}"),
        });
    }
    Ok(())
}

fn first_error(errors: impl ParallelIterator<Item = Error>) -> Result<()> {
    match errors.min_by_key(|e| e.row().unwrap_or(0)) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// A chunk kernel from a row function that returns the row's output and whether it looks fine.
fn rows<A: Copy, O>(
    row: impl Fn(A) -> (O, bool) + Sync + Send,
) -> impl Fn(&[A], &mut [O]) -> bool + Sync + Send {
    move |a, out| {
        let mut ok = true;
        for (a, o) in a.iter().zip(out.iter_mut()) {
            let (value, fine) = row(*a);
            *o = value;
            ok &= fine;
        }
        ok
    }
}

/// [`rows`] with two inputs.
fn rows2<A: Copy, B: Copy, O>(
    row: impl Fn(A, B) -> (O, bool) + Sync + Send,
) -> impl Fn(&[A], &[B], &mut [O]) -> bool + Sync + Send {
    move |a, b, out| {
        let mut ok = true;
        for ((a, b), o) in a.iter().zip(b).zip(out.iter_mut()) {
            let (value, fine) = row(*a, *b);
            *o = value;
            ok &= fine;
        }
        ok
    }
}

/// Runs `kernel` on matching chunks of `a` and `out`; a chunk the kernel flags is re-read row by
/// row with `diagnose`, and the first failing row is the error.
fn par_map1<A: Sync, O: Send>(
    a: &[A],
    out: &mut [O],
    kernel: impl Fn(&[A], &mut [O]) -> bool + Sync + Send,
    diagnose: impl Fn(usize, &A) -> Result<()> + Sync + Send,
) -> Result<()> {
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(a.par_chunks(CHUNK))
        .enumerate()
        .filter_map(|(c, (o, a))| {
            if kernel(a, o) {
                return None;
            }
            a.iter()
                .enumerate()
                .find_map(|(i, x)| diagnose(c * CHUNK + i, x).err())
        });
    first_error(errors)
}

/// [`par_map1`] with two inputs.
fn par_map2<A: Sync, B: Sync, O: Send>(
    a: &[A],
    b: &[B],
    out: &mut [O],
    kernel: impl Fn(&[A], &[B], &mut [O]) -> bool + Sync + Send,
    diagnose: impl Fn(usize, &A, &B) -> Result<()> + Sync + Send,
) -> Result<()> {
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(a.par_chunks(CHUNK).zip(b.par_chunks(CHUNK)))
        .enumerate()
        .filter_map(|(c, (o, (a, b)))| {
            if kernel(a, b, o) {
                return None;
            }
            a.iter()
                .zip(b)
                .enumerate()
                .find_map(|(i, (x, y))| diagnose(c * CHUNK + i, x, y).err())
        });
    first_error(errors)
}

fn to_radians(x: Real, unit: AngleUnit) -> Real {
    match unit {
        AngleUnit::Radians => x,
        AngleUnit::Degrees => x.to_radians(),
    }
}

fn from_radians(x: Real, unit: AngleUnit) -> Real {
    match unit {
        AngleUnit::Radians => x,
        AngleUnit::Degrees => x.to_degrees(),
    }
}

// ---------------------------------------------------------------------------------------------
// Rotation of vectors.

/// `q ⊗ v ⊗ q* / |q|²` (the rotation of q/|q|) and |q|², written on components so that the
/// compiler vectorizes the loop across rows. The GPU kernels use the same formula:
/// `t = u × v`, `v_r = v + (2/|q|²)·(w·t + u × t)`.
#[inline(always)]
fn rotate_row(q: Quat, v: Vec3) -> (Vec3, Real) {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    let n2 = x * x + y * y + z * z + w * w;
    let s = 2.0 / n2;
    let tx = y * v.z - z * v.y;
    let ty = z * v.x - x * v.z;
    let tz = x * v.y - y * v.x;
    let r = Vec3::new(
        v.x + s * (w * tx + (y * tz - z * ty)),
        v.y + s * (w * ty + (z * tx - x * tz)),
        v.z + s * (w * tz + (x * ty - y * tx)),
    );
    (r, n2)
}

fn rotate_each_kernel<const INVERSE: bool>(q: &[Quat], v: &[Vec3], out: &mut [Vec3]) -> bool {
    let mut ok = true;
    for ((q, v), o) in q.iter().zip(v).zip(out.iter_mut()) {
        let q = if INVERSE {
            Quat::from_xyzw(-q.x, -q.y, -q.z, q.w)
        } else {
            *q
        };
        let (r, n2) = rotate_row(q, *v);
        *o = r;
        ok &= norm_ok(n2) & finite3(r);
    }
    ok
}

fn rotate_each_impl<const INVERSE: bool>(
    quats: &[Quat],
    vectors: &[Vec3],
    out: &mut [Vec3],
) -> Result<()> {
    check_len("quats", quats.len(), "vectors", vectors.len())?;
    check_len("vectors", vectors.len(), "out", out.len())?;
    par_map2(
        quats,
        vectors,
        out,
        rotate_each_fast::<INVERSE>,
        |row, q, v| {
            check_quat("quats", row, *q)?;
            check_vec3("vectors", row, *v)
        },
    )
}

/// Rotates each vector by its own quaternion: `out[i] = q[i] ⊗ v[i] ⊗ q[i]*`.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm; a vector that is not
/// finite (the first such row is named).
pub fn rotate_each(quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    rotate_each_impl::<false>(quats, vectors, out)
}

/// Rotates each vector by the inverse of its quaternion: `out[i] = q[i]* ⊗ v[i] ⊗ q[i]`.
///
/// # Errors
/// As [`rotate_each`].
pub fn rotate_each_inverse(quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    rotate_each_impl::<true>(quats, vectors, out)
}

fn rotate_all_impl(matrix: Mat3, vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    check_len("vectors", vectors.len(), "out", out.len())?;
    par_map1(
        vectors,
        out,
        rows(|v: Vec3| {
            let value = matrix * v;
            (value, finite3(value))
        }),
        |row, v| check_vec3("vectors", row, *v),
    )
}

/// Rotates every vector by one quaternion, turned once into a matrix: `out[i] = q ⊗ v[i] ⊗ q*`.
///
/// # Errors
/// A quaternion that is not finite or has zero norm (row 0 of `quat`); a vector that is not
/// finite; mismatched lengths.
pub fn rotate_all(quat: Quat, vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    check_quat("quat", 0, quat)?;
    rotate_all_impl(quat_to_matrix_row(quat), vectors, out)
}

/// Rotates every vector by the inverse of one quaternion: `out[i] = q* ⊗ v[i] ⊗ q`.
///
/// # Errors
/// As [`rotate_all`].
pub fn rotate_all_inverse(quat: Quat, vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    check_quat("quat", 0, quat)?;
    rotate_all_impl(quat_to_matrix_row(quat).transpose(), vectors, out)
}

/// Change of basis B → B_R (seed eq. 16 and 32): coordinates in the rotated frame of vectors
/// given in the fixed frame, where `orientation[i]` is r_BR→B (B_R's orientation in B).
///
/// # Errors
/// As [`rotate_each`].
pub fn to_rotated_basis(orientation: &[Quat], v_fixed: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    rotate_each_inverse(orientation, v_fixed, out)
}

/// Change of basis B_R → B (seed eq. 16 and 32): coordinates in the fixed frame of vectors given
/// in the rotated frame, where `orientation[i]` is r_BR→B. This is what brings an IMU's sensor
/// readings into the earth frame.
///
/// # Errors
/// As [`rotate_each`].
pub fn to_fixed_basis(orientation: &[Quat], v_rotated: &[Vec3], out: &mut [Vec3]) -> Result<()> {
    rotate_each(orientation, v_rotated, out)
}

// ---------------------------------------------------------------------------------------------
// Products.

/// Hamilton product on components, the formula the GPU kernels use too.
#[inline(always)]
fn hamilton(a: Quat, b: Quat) -> Quat {
    Quat::from_xyzw(
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    )
}

#[inline(always)]
fn norm2(q: Quat) -> Real {
    q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
}

/// `q / |q|` on components (no branch; a zero q gives NaN, which the caller's check catches).
#[inline(always)]
fn renormalize(q: Quat) -> Quat {
    let inv = 1.0 / norm2(q).sqrt();
    Quat::from_xyzw(q.x * inv, q.y * inv, q.z * inv, q.w * inv)
}

/// The raw Hamilton product of each pair: `out[i] = a[i] ⊗ b[i]` (`b[i]` applied first).
///
/// Not renormalized: the product of the seed's `(1 − 2i + j + 2k) ⊗ (1 + i − 2j + k)` is
/// exactly `3 + 4i + 3j + 6k`.
///
/// # Errors
/// Mismatched lengths; an input that is not finite or has zero norm.
pub fn compose_each(a: &[Quat], b: &[Quat], out: &mut [Quat]) -> Result<()> {
    check_len("left", a.len(), "right", b.len())?;
    check_len("right", b.len(), "out", out.len())?;
    par_map2(
        a,
        b,
        out,
        rows2(|a: Quat, b: Quat| {
            let value = hamilton(a, b);
            (value, norm_ok(norm2(value)))
        }),
        |row, a, b| {
            check_quat("left", row, *a)?;
            check_quat("right", row, *b)
        },
    )
}

/// Chains each row of `k` quaternions, the first applied first:
/// `out[n] = q[n·k + k−1] ⊗ … ⊗ q[n·k + 1] ⊗ q[n·k]` (raw product, not renormalized).
///
/// # Errors
/// `k` = 0; `quats.len()` not `out.len() · k`; an input that is not finite or has zero norm
/// (the row named is the index into `quats`).
pub fn chain(quats: &[Quat], k: usize, out: &mut [Quat]) -> Result<()> {
    if k == 0 {
        return Err(Error::InvalidParameter {
            name: "chain length",
            reason: "must be at least 1".into(),
        });
    }
    if quats.len() % k != 0 {
        return Err(Error::InvalidParameter {
            name: "chain input",
            reason: format!("{} quaternions do not split into rows of {k}", quats.len()),
        });
    }
    check_len("chains", quats.len() / k, "out", out.len())?;
    let errors = out
        .par_chunks_mut(CHUNK)
        .zip(quats.par_chunks(CHUNK * k))
        .enumerate()
        .filter_map(|(c, (o, q))| {
            let mut ok = true;
            for (row, o) in q.chunks_exact(k).zip(o.iter_mut()) {
                let mut acc = row[0];
                for next in &row[1..] {
                    acc = hamilton(*next, acc);
                }
                *o = acc;
                ok &= norm_ok(norm2(acc));
            }
            if ok {
                return None;
            }
            q.iter()
                .enumerate()
                .find_map(|(i, x)| check_quat("quats", c * CHUNK * k + i, *x).err())
        });
    first_error(errors)
}

/// Normalizes each quaternion to unit norm, and returns the largest |‖q‖ − 1| it corrected.
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn normalize(quats: &[Quat], out: &mut [Quat]) -> Result<Real> {
    check_len("quats", quats.len(), "out", out.len())?;
    let (worst, bad) = out
        .par_chunks_mut(CHUNK)
        .zip(quats.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (o, q))| {
            let mut ok = true;
            let mut worst: Real = 0.0;
            for (q, o) in q.iter().zip(o.iter_mut()) {
                let n2 = norm2(*q);
                let n = n2.sqrt();
                *o = *q * (1.0 / n);
                worst = worst.max((n - 1.0).abs());
                ok &= norm_ok(n2) & o.is_finite();
            }
            let bad = if ok {
                None
            } else {
                q.iter()
                    .enumerate()
                    .find_map(|(i, x)| check_quat("quats", c * CHUNK + i, *x).err())
            };
            (worst, bad)
        })
        .reduce(
            || (0.0, None),
            |(w1, e1), (w2, e2)| {
                let e = match (e1, e2) {
                    (Some(a), Some(b)) => Some(if b.row() < a.row() { b } else { a }),
                    (a, b) => a.or(b),
                };
                (w1.max(w2), e)
            },
        );
    match bad {
        Some(e) => Err(e),
        None => Ok(worst),
    }
}

// ---------------------------------------------------------------------------------------------
// Orientation integration.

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

/// Turns angular rates ω_k (rad/s, body frame) into increments: `dq_k` is the rotation of angle
/// |ω_k|·dt about ω_k (exact exponential map, correct for zero and tiny rates).
///
/// # Errors
/// Mismatched lengths; `dt` not finite and positive; a rate that is not finite.
pub fn gyro_to_delta(omega: &[Vec3], dt: Real, out: &mut [Quat]) -> Result<()> {
    check_real("dt", dt, true)?;
    check_len("gyro", omega.len(), "out", out.len())?;
    par_map1(
        omega,
        out,
        rows(|w: Vec3| {
            let value = rotvec_to_quat_row(w * dt);
            (value, value.is_finite())
        }),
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
    if t % 4 == 0 {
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

// ---------------------------------------------------------------------------------------------
// Conversions: matrix.

/// The rotation matrix of q/|q| (column-major glam matrix; `m * v` rotates v).
#[inline(always)]
fn quat_to_matrix_row(q: Quat) -> Mat3 {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    let s = 2.0 / norm2(q);
    let (xx, yy, zz) = (s * x * x, s * y * y, s * z * z);
    let (xy, xz, yz) = (s * x * y, s * x * z, s * y * z);
    let (wx, wy, wz) = (s * w * x, s * w * y, s * w * z);
    Mat3::from_cols(
        Vec3::new(1.0 - (yy + zz), xy + wz, xz - wy),
        Vec3::new(xy - wz, 1.0 - (xx + zz), yz + wx),
        Vec3::new(xz + wy, yz - wx, 1.0 - (xx + yy)),
    )
}

/// Converts quaternions to rotation matrices (glam's column-major `Mat3`: `m * v` rotates v).
///
/// # Errors
/// Mismatched lengths; a quaternion that is not finite or has zero norm.
pub fn quat_to_matrix(quats: &[Quat], out: &mut [Mat3]) -> Result<()> {
    check_len("quats", quats.len(), "out", out.len())?;
    par_map1(
        quats,
        out,
        rows(|q: Quat| {
            let value = quat_to_matrix_row(q);
            (value, norm_ok(norm2(q)) & value.is_finite())
        }),
        |row, q| check_quat("quats", row, *q),
    )
}

/// The quaternion of an orthogonal matrix, as scipy computes it: from the largest of the
/// diagonal and the trace (Shepperd's choice), then normalized.
fn orthogonal_matrix_to_quat(m: Mat3) -> Quat {
    // `e(r, c)` is row r, column c.
    let e = |r: usize, c: usize| m.col(c)[r];
    let trace = e(0, 0) + e(1, 1) + e(2, 2);
    let decision = [e(0, 0), e(1, 1), e(2, 2), trace];
    let mut choice = 0;
    for (i, d) in decision.iter().enumerate() {
        if *d > decision[choice] {
            choice = i;
        }
    }
    let mut q = [0.0; 4];
    if choice == 3 {
        q = [
            e(2, 1) - e(1, 2),
            e(0, 2) - e(2, 0),
            e(1, 0) - e(0, 1),
            1.0 + trace,
        ];
    } else {
        let i = choice;
        let j = (i + 1) % 3;
        let k = (j + 1) % 3;
        q[i] = 1.0 - trace + 2.0 * e(i, i);
        q[j] = e(j, i) + e(i, j);
        q[k] = e(k, i) + e(i, k);
        q[3] = e(k, j) - e(j, k);
    }
    Quat::from_array(q).normalize()
}

/// The nearest rotation (Frobenius norm) to a matrix of positive determinant: the orthogonal
/// factor of its polar decomposition, by the scaled Newton iteration `X ← (γX + X⁻ᵀ/γ)/2`
/// in f64. `None` when it does not converge (a matrix too close to singular).
fn nearest_rotation(m: glam::DMat3) -> Option<glam::DMat3> {
    let mut x = m;
    for _ in 0..100 {
        let inv_t = x.inverse().transpose();
        let frob = |a: glam::DMat3| {
            let (c0, c1, c2) = (a.x_axis, a.y_axis, a.z_axis);
            (c0.length_squared() + c1.length_squared() + c2.length_squared()).sqrt()
        };
        let gamma = (frob(inv_t) / frob(x)).sqrt();
        if !gamma.is_finite() {
            return None;
        }
        let next = (x * gamma + inv_t * (1.0 / gamma)) * 0.5;
        let change = frob(next - x);
        x = next;
        if change <= 1e-15 {
            return Some(x);
        }
    }
    // Newton converges quadratically: 100 steps without settling means a degenerate input.
    let err = (x.transpose() * x - glam::DMat3::IDENTITY)
        .abs()
        .to_cols_array()
        .into_iter()
        .fold(0.0, f64::max);
    (err < 1e-12).then_some(x)
}

/// Converts matrices to quaternions, and returns how many rows had to be projected onto the
/// nearest rotation first (a matrix whose `mᵀm` differs from identity by more than
/// `ORTHOGONAL_TOL` in some entry).
///
/// # Errors
/// Mismatched lengths; a matrix that is not finite, has a determinant ≤ 0 (a reflection or a
/// singular matrix), or is too close to singular to project.
pub fn matrix_to_quat(matrices: &[Mat3], out: &mut [Quat]) -> Result<usize> {
    check_len("matrices", matrices.len(), "out", out.len())?;
    let results: Vec<(usize, Option<Error>)> = out
        .par_chunks_mut(CHUNK)
        .zip(matrices.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (o, m))| {
            let mut projected = 0;
            for (i, (m, o)) in m.iter().zip(o.iter_mut()).enumerate() {
                let row = c * CHUNK + i;
                let field = "matrices";
                if !m.is_finite() {
                    return (projected, Some(Error::NonFinite { field, row }));
                }
                if m.determinant() <= 0.0 {
                    let reason =
                        "its determinant is not positive (a reflection or a singular matrix)";
                    return (projected, Some(Error::NotARotation { field, row, reason }));
                }
                let gram = m.transpose() * *m - Mat3::IDENTITY;
                let err = gram.abs().to_cols_array().into_iter().fold(0.0, Real::max);
                if err <= ORTHOGONAL_TOL {
                    *o = orthogonal_matrix_to_quat(*m);
                } else {
                    let Some(r) = nearest_rotation(widen_mat3(*m)) else {
                        let reason = "it is too close to singular to project onto a rotation";
                        return (projected, Some(Error::NotARotation { field, row, reason }));
                    };
                    *o = narrow_quat(glam::DQuat::from_mat3(&r).normalize());
                    projected += 1;
                }
            }
            (projected, None)
        })
        .collect();
    let mut projected = 0;
    for (p, e) in results {
        if let Some(e) = e {
            return Err(e);
        }
        projected += p;
    }
    Ok(projected)
}

// ---------------------------------------------------------------------------------------------
// Conversions: rotation vector and axis–angle.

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

/// Converts axis–angle rows `(ux, uy, uz, angle)` to unit quaternions (seed eq. 21); the axis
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

// ---------------------------------------------------------------------------------------------
// Conversions: Euler angles.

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

// ---------------------------------------------------------------------------------------------
// The plane (seed §2).

/// Rotates 2D vectors by `angle` (counter-clockwise) with the matrix `R(φ)` (seed eq. 1).
///
/// # Errors
/// Mismatched lengths; a non-finite angle.
pub fn rotate_2d_matrix(angle: Real, vectors: &[Vec2], out: &mut [Vec2]) -> Result<()> {
    check_real("angle", angle, false)?;
    check_len("vectors", vectors.len(), "out", out.len())?;
    let m = Mat2::from_angle(angle);
    out.par_iter_mut()
        .zip(vectors.par_iter())
        .for_each(|(o, v)| *o = m * *v);
    Ok(())
}

/// Rotates 2D vectors, read as complex numbers x + j·y, by multiplying them with `e^{jφ}`
/// (seed eq. 7).
///
/// # Errors
/// Mismatched lengths; a non-finite angle.
pub fn rotate_2d_complex(angle: Real, vectors: &[Vec2], out: &mut [Vec2]) -> Result<()> {
    check_real("angle", angle, false)?;
    check_len("vectors", vectors.len(), "out", out.len())?;
    let rotor = Vec2::from_angle(angle);
    out.par_iter_mut()
        .zip(vectors.par_iter())
        .for_each(|(o, v)| *o = rotor.rotate(*v));
    Ok(())
}
