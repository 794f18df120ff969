//! The row checks and the parallel drivers under every batch operation: the kernels run over
//! chunks in parallel and only flag a suspect chunk; the flagged chunk is then re-read row by row,
//! so the check costs nearly nothing on good data and the first bad row is always the one named.

use rayon::prelude::*;

use super::{Quat, Real, Vec3};
use crate::convention::AngleUnit;
use crate::error::{Error, Result};

/// Rows per parallel task: big enough to amortize scheduling, small enough to balance cores.
pub(super) const CHUNK: usize = 1 << 14;

/// Rows per block of the vectorized kernels (the conversions): the lanes their trigonometry runs
/// across, two AVX registers of f32.
pub(super) const BLOCK: usize = 16;

/// Defines `$name` as `$body` compiled twice on x86-64, for the baseline (SSE2) and for AVX2,
/// chosen at run time: the lane loops then run on 8 f32 (4 f64) lanes instead of 4 (2). Rust never
/// fuses a multiply and an add on its own, so both builds give the same bits on every machine.
macro_rules! avx2_dispatch {
    ($vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty => $body:path) => {
        #[inline(always)]
        $vis fn $name($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) -> $ret {
                    $body($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: AVX2 is present (checked just above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
    // The same for a function generic over constants (which variant of a row loop), `$body`
    // taking the same constants.
    ($vis:vis fn $name:ident<$(const $c:ident: $ct:ty),+>($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty => $body:ident) => {
        #[inline(always)]
        $vis fn $name<$(const $c: $ct),+>($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2<$(const $c: $ct),+>($($arg: $ty),*) -> $ret {
                    $body::<$($c),+>($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: AVX2 is present (checked just above).
                    return unsafe { avx2::<$($c),+>($($arg),*) };
                }
            }
            $body::<$($c),+>($($arg),*)
        }
    };
}
pub(super) use avx2_dispatch;

/// Rows between two software prefetches of the streaming kernels, and how far ahead they ask.
const STREAM_ROWS: usize = 64;
const PREFETCH_AHEAD: usize = 256;

/// Runs `row(i)` for every `i < n` in runs of `STREAM_ROWS`, asking the cache for the lines of each
/// input `PREFETCH_AHEAD` rows ahead first: the hardware prefetcher alone leaves a core well short
/// of the machine's copy bandwidth on two or three streams (the measurement is in `simd.rs`).
/// `row` is inlined into a plain counted loop, which the compiler vectorizes across rows.
#[inline(always)]
pub(super) fn stream<T, U>(n: usize, a: &[T], b: &[U], mut row: impl FnMut(usize)) {
    let mut start = 0;
    while start < n {
        let end = (start + STREAM_ROWS).min(n);
        prefetch_rows(a, start + PREFETCH_AHEAD, STREAM_ROWS);
        prefetch_rows(b, start + PREFETCH_AHEAD, STREAM_ROWS);
        for i in start..end {
            row(i);
        }
        start = end;
    }
}

/// Output bytes from which the memory-bound f32 kernels (`simd_quat.rs`) store with
/// non-temporal stores, which skip reading each output line before writing it but leave the
/// output out of cache. Measured on the CI machine with `inverse`: plain stores faster at 16 MB,
/// non-temporal ones at 32 MB and above.
const STREAM_STORE_MIN: usize = 32 << 20;

/// Whether an output of `rows` rows of `O` is large enough for non-temporal stores.
pub(super) fn stores_stream<O>(rows: usize) -> bool {
    rows.saturating_mul(std::mem::size_of::<O>()) >= STREAM_STORE_MIN
}

/// Asks for the cache lines of `rows` rows of `s` from row `at` (a hint: past the end it does
/// nothing and never faults).
#[inline(always)]
fn prefetch_rows<T>(s: &[T], at: usize, rows: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        let size = std::mem::size_of::<T>();
        if size == 0 {
            return;
        }
        let base = s.as_ptr().wrapping_add(at) as *const i8;
        for line in (0..rows * size).step_by(64) {
            // SAFETY: a prefetch is a hint: it never faults, whatever the address.
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                    base.wrapping_add(line),
                )
            };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, at, rows);
}

/// Branch-free (`&`, not `&&`), so the row loops that use it stay straight-line code.
#[inline(always)]
#[allow(clippy::manual_range_contains)]
pub(super) fn norm_ok(n2: Real) -> bool {
    (n2 >= Real::MIN_POSITIVE) & (n2 <= Real::MAX)
}

#[inline(always)]
#[allow(clippy::eq_op)]
pub(super) fn finite3(v: Vec3) -> bool {
    // `x - x` is 0 for finite x and NaN otherwise; one comparison checks all three.
    (v.x - v.x) + (v.y - v.y) + (v.z - v.z) == 0.0
}

#[inline(always)]
#[allow(clippy::eq_op)]
pub(super) fn finite4(v: [Real; 4]) -> bool {
    (v[0] - v[0]) + (v[1] - v[1]) + (v[2] - v[2]) + (v[3] - v[3]) == 0.0
}

/// The exact diagnosis of one quaternion: finite, non-zero, norm representable.
pub(crate) fn check_quat(field: &'static str, row: usize, q: Quat) -> Result<()> {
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

pub(super) fn check_vec3(field: &'static str, row: usize, v: Vec3) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFinite { field, row })
    }
}

pub(super) fn first_error(errors: impl ParallelIterator<Item = Error>) -> Result<()> {
    match errors.min_by_key(|e| e.row().unwrap_or(0)) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// A chunk kernel from a block function over [`BLOCK`] rows; the last, partial block is padded with
/// the chunk's first row (a row of the chunk, so it passes or fails with it).
pub(super) fn blocks<A: Copy, O: Copy + Default>(
    block: impl Fn(&[A; BLOCK], &mut [O; BLOCK]) -> bool + Sync + Send,
) -> impl Fn(&[A], &mut [O]) -> bool + Sync + Send {
    move |a, out| {
        let mut ok = true;
        let mut a_blocks = a.chunks_exact(BLOCK);
        let mut o_blocks = out.chunks_exact_mut(BLOCK);
        for (a, o) in (&mut a_blocks).zip(&mut o_blocks) {
            ok &= block(a.try_into().unwrap(), o.try_into().unwrap());
        }
        let (rest, o_rest) = (a_blocks.remainder(), o_blocks.into_remainder());
        if let Some(first) = rest.first() {
            let mut padded = [*first; BLOCK];
            padded[..rest.len()].copy_from_slice(rest);
            let mut o = [O::default(); BLOCK];
            ok &= block(&padded, &mut o);
            o_rest.copy_from_slice(&o[..rest.len()]);
        }
        ok
    }
}

/// Runs `kernel` on matching chunks of `a` and `out`; a chunk the kernel flags is re-read row by
/// row with `diagnose`, and the first failing row is the error.
pub(super) fn par_map1<A: Sync, O: Send>(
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
                .or_else(|| overflowed(c * CHUNK, o, |i, o| kernel(&a[i..=i], o)))
        });
    first_error(errors)
}

/// The error of a chunk the kernel flagged though every input row in it is valid: a result out
/// of the precision's range (the arithmetic overflowed, not an input). The first such row, found
/// by running the kernel row by row, is named; never a success with non-finite rows in `out`.
fn overflowed<O>(
    base: usize,
    out: &mut [O],
    mut row_ok: impl FnMut(usize, &mut [O]) -> bool,
) -> Option<Error> {
    (0..out.len())
        .find(|&i| !row_ok(i, &mut out[i..=i]))
        .map(|i| Error::NormOverflow {
            field: "result",
            row: base + i,
        })
}

/// [`par_map1`] with two inputs.
pub(super) fn par_map2<A: Sync, B: Sync, O: Send>(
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
                .or_else(|| overflowed(c * CHUNK, o, |i, o| kernel(&a[i..=i], &b[i..=i], o)))
        });
    first_error(errors)
}

pub(super) fn to_radians(x: Real, unit: AngleUnit) -> Real {
    match unit {
        AngleUnit::Radians => x,
        AngleUnit::Degrees => x.to_radians(),
    }
}

pub(super) fn from_radians(x: Real, unit: AngleUnit) -> Real {
    match unit {
        AngleUnit::Radians => x,
        AngleUnit::Degrees => x.to_degrees(),
    }
}
