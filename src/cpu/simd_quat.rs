//! The f32 row loops of the memory-bound quaternion products in AVX: the inverse, the relative
//! rotation and the Hamilton product of two arrays, eight rows at a time.
//!
//! The compiler vectorizes the portable row loops (`batch/inverse.rs`, `batch/product.rs`) across
//! rows, but the transposition it derives from the packed rows spills most of its registers,
//! which left `inverse` at 0.66 and `compose_each` at 0.8 of the copy of the same bytes. Here
//! four loads of two rows each are transposed in-lane (eight shuffles) into x, y, z, w, and back.
//! Every kernel performs the same operations in the same order as its portable twin, so the
//! results are bit-identical (tested in tests/cpu_products.rs); the portable twin runs the rows
//! after the last multiple of eight, and everything where AVX2 is absent.
//!
//! With `NT` (an output too large to stay in cache: `check::stores_stream`) the rows are written
//! with non-temporal stores: a plain store to a line not in cache first reads the line, so one
//! input and one output move three streams where a copy moves two. Measured at 10⁷ rows on the
//! 2-core CI machine: `inverse` 16–18 ms → 14.4–15.4 ms (copy of the same bytes 13 ms); at 10⁶
//! rows (16 MB, still in cache) the plain stores are faster (1.25 ms against 1.9 ms).

use glam::Quat;

/// A row loop over quaternion chunks of one input (`inverse`): `(q, out) -> ok`.
pub(super) type Rows1 = fn(&[Quat], &mut [Quat]) -> bool;
/// A row loop over quaternion chunks of two inputs (`compose_each`, `relative`).
pub(super) type Rows2 = fn(&[Quat], &[Quat], &mut [Quat]) -> bool;

/// What a two-input kernel computes.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Pair {
    /// `a ⊗ b`, flagged when the product's norm is out of range.
    Compose,
    /// `a* ⊗ b` normalized (the body frame), flagged as `relative_row`.
    RelativeBody,
    /// `b ⊗ a*` normalized (the world frame).
    RelativeWorld,
}

/// `out[i] = q[i]* / |q[i]|`: false when some norm is out of range (the caller then diagnoses
/// the chunk). `portable` is the twin for the tail and machines without AVX2.
pub(super) fn inverse<const NT: bool>(q: &[Quat], out: &mut [Quat], portable: Rows1) -> bool {
    let n = q.len().min(out.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        let (head, body) = spans::<NT>(out, n);
        let ok = portable(&q[..head], &mut out[..head]);
        // SAFETY: AVX2 is present (checked above); both slices hold at least `body` rows, and
        // with `NT` the output from `head` is 32-byte aligned.
        let ok = ok & unsafe { avx::inverse::<NT>(&q[head..body], &mut out[head..body]) };
        return ok & portable(&q[body..n], &mut out[body..n]);
    }
    portable(&q[..n], &mut out[..n])
}

/// `out[i] = kind(a[i], b[i])` for arrays of one length: false when some row is flagged.
pub(super) fn pair<const NT: bool>(
    kind: Pair,
    a: &[Quat],
    b: &[Quat],
    out: &mut [Quat],
    portable: Rows2,
) -> bool {
    let n = a.len().min(b.len()).min(out.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        let (head, body) = spans::<NT>(out, n);
        let ok = portable(&a[..head], &b[..head], &mut out[..head]);
        let (a8, b8, o8) = (&a[head..body], &b[head..body], &mut out[head..body]);
        // SAFETY: AVX2 is present (checked above); the slices hold `body − head` rows each, and
        // with `NT` the output is 32-byte aligned.
        let ok = ok
            & unsafe {
                match kind {
                    Pair::Compose => avx::pair::<0, NT>(a8, b8, o8),
                    Pair::RelativeBody => avx::pair::<1, NT>(a8, b8, o8),
                    Pair::RelativeWorld => avx::pair::<2, NT>(a8, b8, o8),
                }
            };
        return ok & portable(&a[body..n], &b[body..n], &mut out[body..n]);
    }
    portable(&a[..n], &b[..n], &mut out[..n])
}

/// The rows `[head, body)` the AVX kernel runs over (a multiple of 8): from the first row whose
/// address is 32-byte aligned when the stores are non-temporal (`vmovntps` needs it; a `Quat`
/// is 16-byte aligned, so that is row 0 or 1), else from row 0.
fn spans<const NT: bool>(out: &[Quat], n: usize) -> (usize, usize) {
    let head = if NT && !(out.as_ptr() as usize).is_multiple_of(32) {
        1.min(n)
    } else {
        0
    };
    (head, head + (n - head) / 8 * 8)
}

#[cfg(target_arch = "x86_64")]
pub(super) mod avx {
    use std::arch::x86_64::*;

    use glam::Quat;

    /// How far ahead (rows) the kernels prefetch their inputs: 4 KiB of quaternions.
    const PREFETCH_ROWS: usize = 128;

    /// Rows `r..r + 8` of `p` as x, y, z, w, each lane order r0 r2 r4 r6 | r1 r3 r5 r7.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn load8(p: *const f32) -> [__m256; 4] {
        unsafe {
            let v0 = _mm256_loadu_ps(p); // rows 0, 1
            let v1 = _mm256_loadu_ps(p.add(8)); // rows 2, 3
            let v2 = _mm256_loadu_ps(p.add(16));
            let v3 = _mm256_loadu_ps(p.add(24));
            let t0 = _mm256_unpacklo_ps(v0, v1); // x0 x2 y0 y2 | x1 x3 y1 y3
            let t1 = _mm256_unpackhi_ps(v0, v1); // z0 z2 w0 w2 | z1 z3 w1 w3
            let t2 = _mm256_unpacklo_ps(v2, v3);
            let t3 = _mm256_unpackhi_ps(v2, v3);
            [
                _mm256_shuffle_ps::<0x44>(t0, t2),
                _mm256_shuffle_ps::<0xEE>(t0, t2),
                _mm256_shuffle_ps::<0x44>(t1, t3),
                _mm256_shuffle_ps::<0xEE>(t1, t3),
            ]
        }
    }

    /// Stores eight floats at `p`: non-temporal with `NT` (then `p` is 32-byte aligned).
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn store<const NT: bool>(p: *mut f32, v: __m256) {
        unsafe {
            if NT {
                _mm256_stream_ps(p, v)
            } else {
                _mm256_storeu_ps(p, v)
            }
        }
    }

    /// The inverse of [`load8`]: stores x, y, z, w as eight packed rows at `p`.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn store8<const NT: bool>(p: *mut f32, [x, y, z, w]: [__m256; 4]) {
        let u0 = _mm256_unpacklo_ps(x, y); // x0 y0 x2 y2 | x1 y1 x3 y3
        let u1 = _mm256_unpackhi_ps(x, y); // x4 y4 x6 y6 | x5 y5 x7 y7
        let u2 = _mm256_unpacklo_ps(z, w);
        let u3 = _mm256_unpackhi_ps(z, w);
        unsafe {
            store::<NT>(p, _mm256_shuffle_ps::<0x44>(u0, u2));
            store::<NT>(p.add(8), _mm256_shuffle_ps::<0xEE>(u0, u2));
            store::<NT>(p.add(16), _mm256_shuffle_ps::<0x44>(u1, u3));
            store::<NT>(p.add(24), _mm256_shuffle_ps::<0xEE>(u1, u3));
        }
    }

    /// Orders the non-temporal stores before the chunk is reported done to another thread.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn fence<const NT: bool>() {
        if NT {
            _mm_sfence();
        }
    }

    /// `norm_ok` on eight lanes: all-ones where `min ≤ n2 ≤ max` (false for NaN).
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(in crate::cpu) fn in_range(n2: __m256) -> __m256 {
        let lo = _mm256_cmp_ps::<_CMP_GE_OQ>(n2, _mm256_set1_ps(f32::MIN_POSITIVE));
        let hi = _mm256_cmp_ps::<_CMP_LE_OQ>(n2, _mm256_set1_ps(f32::MAX));
        _mm256_and_ps(lo, hi)
    }

    /// `((x·x + y·y) + z·z) + w·w`, the order of the portable loops.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn norm2([x, y, z, w]: [__m256; 4]) -> __m256 {
        let xy = _mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y));
        _mm256_add_ps(_mm256_add_ps(xy, _mm256_mul_ps(z, z)), _mm256_mul_ps(w, w))
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    pub(in crate::cpu) fn prefetch(p: *const f32, row: usize) {
        // Eight rows are two cache lines. A prefetch is a hint: past the end it does nothing
        // and never faults.
        let ahead = p.wrapping_add(4 * (row + PREFETCH_ROWS)) as *const i8;
        _mm_prefetch::<_MM_HINT_T0>(ahead);
        _mm_prefetch::<_MM_HINT_T0>(ahead.wrapping_add(64));
    }

    /// # Safety
    /// AVX2 is present; both slices have the same length, a multiple of 8; with `NT`, `out` is
    /// 32-byte aligned.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn inverse<const NT: bool>(q: &[Quat], out: &mut [Quat]) -> bool {
        let (qp, op) = (q.as_ptr() as *const f32, out.as_mut_ptr() as *mut f32);
        let ones = _mm256_set1_ps(1.0);
        let flip = _mm256_setr_ps(-0.0, -0.0, -0.0, 0.0, -0.0, -0.0, -0.0, 0.0);
        let mut ok = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        for r in (0..q.len()).step_by(8) {
            unsafe {
                prefetch(qp, r);
                let p = qp.add(4 * r);
                let v = [
                    _mm256_loadu_ps(p),
                    _mm256_loadu_ps(p.add(8)),
                    _mm256_loadu_ps(p.add(16)),
                    _mm256_loadu_ps(p.add(24)),
                ];
                // The squares transposed: n2 of each row, summed in the portable order.
                let sq = [
                    _mm256_mul_ps(v[0], v[0]),
                    _mm256_mul_ps(v[1], v[1]),
                    _mm256_mul_ps(v[2], v[2]),
                    _mm256_mul_ps(v[3], v[3]),
                ];
                let t0 = _mm256_unpacklo_ps(sq[0], sq[1]);
                let t1 = _mm256_unpackhi_ps(sq[0], sq[1]);
                let t2 = _mm256_unpacklo_ps(sq[2], sq[3]);
                let t3 = _mm256_unpackhi_ps(sq[2], sq[3]);
                let n2 = _mm256_add_ps(
                    _mm256_add_ps(
                        _mm256_add_ps(
                            _mm256_shuffle_ps::<0x44>(t0, t2),
                            _mm256_shuffle_ps::<0xEE>(t0, t2),
                        ),
                        _mm256_shuffle_ps::<0x44>(t1, t3),
                    ),
                    _mm256_shuffle_ps::<0xEE>(t1, t3),
                );
                // A norm in range gives a finite result (every component at most 1 in size).
                ok = _mm256_and_ps(ok, in_range(n2));
                let inv = _mm256_div_ps(ones, _mm256_sqrt_ps(n2));
                // inv of rows (0, 1), (2, 3), (4, 5), (6, 7) broadcast over each row's lanes;
                // (−x)·inv is −(x·inv) exactly.
                let s = [
                    _mm256_shuffle_ps::<0x00>(inv, inv),
                    _mm256_shuffle_ps::<0x55>(inv, inv),
                    _mm256_shuffle_ps::<0xAA>(inv, inv),
                    _mm256_shuffle_ps::<0xFF>(inv, inv),
                ];
                let o = op.add(4 * r);
                for k in 0..4 {
                    let rk = _mm256_xor_ps(_mm256_mul_ps(v[k], s[k]), flip);
                    store::<NT>(o.add(8 * k), rk);
                }
            }
        }
        fence::<NT>();
        _mm256_movemask_ps(ok) == 0xff
    }

    /// The Hamilton product on lanes, the formula of `hamilton_parts`.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn hamilton(a: [__m256; 4], b: [__m256; 4]) -> [__m256; 4] {
        let ([ax, ay, az, aw], [bx, by, bz, bw]) = (a, b);
        macro_rules! m {
            ($p:ident, $q:ident) => {
                _mm256_mul_ps($p, $q)
            };
        }
        [
            _mm256_sub_ps(
                _mm256_add_ps(_mm256_add_ps(m!(aw, bx), m!(ax, bw)), m!(ay, bz)),
                m!(az, by),
            ),
            _mm256_add_ps(
                _mm256_add_ps(_mm256_sub_ps(m!(aw, by), m!(ax, bz)), m!(ay, bw)),
                m!(az, bx),
            ),
            _mm256_add_ps(
                _mm256_sub_ps(_mm256_add_ps(m!(aw, bz), m!(ax, by)), m!(ay, bx)),
                m!(az, bw),
            ),
            _mm256_sub_ps(
                _mm256_sub_ps(_mm256_sub_ps(m!(aw, bw), m!(ax, bx)), m!(ay, by)),
                m!(az, bz),
            ),
        ]
    }

    /// `KIND` 0: `a ⊗ b`; 1: `a* ⊗ b` normalized; 2: `b ⊗ a*` normalized.
    ///
    /// # Safety
    /// AVX2 is present; the three slices have the same length, a multiple of 8; with `NT`, `out`
    /// is 32-byte aligned.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn pair<const KIND: u8, const NT: bool>(
        a: &[Quat],
        b: &[Quat],
        out: &mut [Quat],
    ) -> bool {
        let (ap, bp) = (a.as_ptr() as *const f32, b.as_ptr() as *const f32);
        let op = out.as_mut_ptr() as *mut f32;
        let zero = _mm256_setzero_ps();
        let ones = _mm256_set1_ps(1.0);
        let neg = _mm256_set1_ps(-0.0);
        let mut ok = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        for r in (0..a.len()).step_by(8) {
            unsafe {
                prefetch(ap, r);
                prefetch(bp, r);
                let qa = load8(ap.add(4 * r));
                let qb = load8(bp.add(4 * r));
                let o = op.add(4 * r);
                if KIND == 0 {
                    let p = hamilton(qa, qb);
                    ok = _mm256_and_ps(ok, in_range(norm2(p)));
                    store8::<NT>(o, p);
                    continue;
                }
                let ca = [
                    _mm256_xor_ps(qa[0], neg),
                    _mm256_xor_ps(qa[1], neg),
                    _mm256_xor_ps(qa[2], neg),
                    qa[3],
                ];
                let p = if KIND == 2 {
                    hamilton(qb, ca)
                } else {
                    hamilton(ca, qb)
                };
                // As `relative_row`: |a|²·|b|² in range and a finite result.
                let n2 = _mm256_mul_ps(norm2(qa), norm2(qb));
                let inv = _mm256_div_ps(ones, _mm256_sqrt_ps(norm2(p)));
                let rr = [
                    _mm256_mul_ps(p[0], inv),
                    _mm256_mul_ps(p[1], inv),
                    _mm256_mul_ps(p[2], inv),
                    _mm256_mul_ps(p[3], inv),
                ];
                // r − r is 0 for a finite r and NaN otherwise, summed in `finite4`'s order.
                let d01 = _mm256_add_ps(_mm256_sub_ps(rr[0], rr[0]), _mm256_sub_ps(rr[1], rr[1]));
                let d012 = _mm256_add_ps(d01, _mm256_sub_ps(rr[2], rr[2]));
                let d = _mm256_add_ps(d012, _mm256_sub_ps(rr[3], rr[3]));
                let finite = _mm256_cmp_ps::<_CMP_EQ_OQ>(d, zero);
                ok = _mm256_and_ps(ok, _mm256_and_ps(in_range(n2), finite));
                store8::<NT>(o, rr);
            }
        }
        fence::<NT>();
        _mm256_movemask_ps(ok) == 0xff
    }
}
