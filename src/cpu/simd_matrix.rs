//! The f32 row loop of `quat_to_matrix` in AVX, eight rows at a time, as `simd_quat.rs` runs the
//! products: rows 0–3 and 4–7 in the two 128-bit halves (so that every shuffle serves both),
//! the portable formula operation for operation (the same bits, tested in
//! tests/cpu_products.rs), and the nine entries of each row transposed back into packed 36-byte
//! rows. With `NT` (an output too large to stay in cache) the rows are stored non-temporally.

use glam::{Mat3, Quat};

/// The portable twin: `(q, out) -> ok`.
pub(super) type MatrixRows = fn(&[Quat], &mut [Mat3]) -> bool;

/// `out[i]` = the rotation matrix of `q[i]`: false when some norm is out of range. `portable`
/// runs the rows before the first 16-byte-aligned one (with `NT`), after the last multiple of
/// eight, and everything where AVX2 is absent.
pub(super) fn quat_to_matrix<const NT: bool>(
    q: &[Quat],
    out: &mut [Mat3],
    portable: MatrixRows,
) -> bool {
    let n = q.len().min(out.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // A `Mat3` is 4-byte aligned and 36 bytes long: one of the first four rows starts on a
        // 16-byte boundary, and then every eighth row after it (8 · 36 = 18 · 16).
        let head = if NT {
            (0..4)
                .find(|&h| (out.as_ptr() as usize + 36 * h).is_multiple_of(16))
                .unwrap_or(0)
                .min(n)
        } else {
            0
        };
        let body = head + (n - head) / 8 * 8;
        let ok = portable(&q[..head], &mut out[..head]);
        // SAFETY: AVX2 is present (checked above); both slices hold `body − head` rows, and
        // with `NT` the output from `head` is 16-byte aligned.
        let ok = ok & unsafe { avx::quat_to_matrix::<NT>(&q[head..body], &mut out[head..body]) };
        return ok & portable(&q[body..n], &mut out[body..n]);
    }
    portable(&q[..n], &mut out[..n])
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::*;

    use glam::{Mat3, Quat};

    use super::super::simd_quat::avx::{in_range, prefetch};

    /// `_mm256_shuffle_ps` selector: lanes `[a[i0], a[i1], b[i2], b[i3]]` in each half.
    const fn sel(i0: i32, i1: i32, i2: i32, i3: i32) -> i32 {
        i0 | (i1 << 2) | (i2 << 4) | (i3 << 6)
    }

    /// Each half's 4 × 4 transpose: lanes r of `v[c]` become lanes c of row r.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn transpose4(v: [__m256; 4]) -> [__m256; 4] {
        let a0 = _mm256_unpacklo_ps(v[0], v[1]); // v0_0 v1_0 v0_1 v1_1
        let a1 = _mm256_unpacklo_ps(v[2], v[3]);
        let a2 = _mm256_unpackhi_ps(v[0], v[1]); // v0_2 v1_2 v0_3 v1_3
        let a3 = _mm256_unpackhi_ps(v[2], v[3]);
        [
            _mm256_shuffle_ps::<0x44>(a0, a1),
            _mm256_shuffle_ps::<0xEE>(a0, a1),
            _mm256_shuffle_ps::<0x44>(a2, a3),
            _mm256_shuffle_ps::<0xEE>(a2, a3),
        ]
    }

    /// In each half, `[b3, a0, a1, a2]` (`SHIFT` = 12) or `[b1, b2, b3, a0]` (`SHIFT` = 4).
    #[target_feature(enable = "avx2")]
    #[inline]
    fn align<const SHIFT: i32>(a: __m256, b: __m256) -> __m256 {
        let (a, b) = (_mm256_castps_si256(a), _mm256_castps_si256(b));
        _mm256_castsi256_ps(_mm256_alignr_epi8::<SHIFT>(a, b))
    }

    /// Stores four floats at `p`: non-temporal with `NT` (then `p` is 16-byte aligned).
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn store4<const NT: bool>(p: *mut f32, v: __m128) {
        unsafe {
            if NT {
                _mm_stream_ps(p, v)
            } else {
                _mm_storeu_ps(p, v)
            }
        }
    }

    /// # Safety
    /// AVX2 is present; both slices have the same length, a multiple of 8; with `NT`, `out` is
    /// 16-byte aligned.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn quat_to_matrix<const NT: bool>(q: &[Quat], out: &mut [Mat3]) -> bool {
        let (qp, op) = (q.as_ptr() as *const f32, out.as_mut_ptr() as *mut f32);
        let (one, two) = (_mm256_set1_ps(1.0), _mm256_set1_ps(2.0));
        let mut ok = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        for r in (0..q.len()).step_by(8) {
            unsafe {
                prefetch(qp, r);
                let p = qp.add(4 * r);
                // Row k of the block in the low half, row k + 4 in the high half.
                let v = [
                    _mm256_loadu2_m128(p.add(16), p),
                    _mm256_loadu2_m128(p.add(20), p.add(4)),
                    _mm256_loadu2_m128(p.add(24), p.add(8)),
                    _mm256_loadu2_m128(p.add(28), p.add(12)),
                ];
                let [x, y, z, w] = transpose4(v);
                // `quat_to_matrix_kernel_lanes`, operation for operation.
                let n2 = _mm256_add_ps(
                    _mm256_add_ps(
                        _mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)),
                        _mm256_mul_ps(z, z),
                    ),
                    _mm256_mul_ps(w, w),
                );
                // A norm in range gives finite entries (each at most 4 in size).
                ok = _mm256_and_ps(ok, in_range(n2));
                let s = _mm256_div_ps(two, n2);
                let (sx, sy, sz, sw) = (
                    _mm256_mul_ps(s, x),
                    _mm256_mul_ps(s, y),
                    _mm256_mul_ps(s, z),
                    _mm256_mul_ps(s, w),
                );
                let (xx, yy, zz) = (
                    _mm256_mul_ps(sx, x),
                    _mm256_mul_ps(sy, y),
                    _mm256_mul_ps(sz, z),
                );
                let (xy, xz, yz) = (
                    _mm256_mul_ps(sx, y),
                    _mm256_mul_ps(sx, z),
                    _mm256_mul_ps(sy, z),
                );
                let (wx, wy, wz) = (
                    _mm256_mul_ps(sw, x),
                    _mm256_mul_ps(sw, y),
                    _mm256_mul_ps(sw, z),
                );
                let m = [
                    _mm256_sub_ps(one, _mm256_add_ps(yy, zz)),
                    _mm256_add_ps(xy, wz),
                    _mm256_sub_ps(xz, wy),
                    _mm256_sub_ps(xy, wz),
                    _mm256_sub_ps(one, _mm256_add_ps(xx, zz)),
                    _mm256_add_ps(yz, wx),
                    _mm256_add_ps(xz, wy),
                    _mm256_sub_ps(yz, wx),
                    _mm256_sub_ps(one, _mm256_add_ps(xx, yy)),
                ];
                // Entries → packed rows: t[r] = entries 0–3 of row r, u[r] entries 4–7, m[8]
                // entry 8 of each; the 36 floats of four rows are nine runs of four.
                let t = transpose4([m[0], m[1], m[2], m[3]]);
                let u = transpose4([m[4], m[5], m[6], m[7]]);
                let e = m[8];
                let k4 = _mm256_shuffle_ps::<{ sel(3, 3, 1, 1) }>(u[1], e); // u1_3 . e1 .
                let k6 = _mm256_shuffle_ps::<{ sel(2, 2, 0, 0) }>(e, t[3]); // e2 . t3_0 .
                let runs = [
                    t[0],
                    u[0],
                    align::<12>(t[1], _mm256_shuffle_ps::<0x00>(e, e)), // e0 t1_0 t1_1 t1_2
                    align::<12>(u[1], t[1]),                            // t1_3 u1_0 u1_1 u1_2
                    _mm256_shuffle_ps::<{ sel(0, 2, 0, 1) }>(k4, t[2]), // u1_3 e1 t2_0 t2_1
                    _mm256_shuffle_ps::<{ sel(2, 3, 0, 1) }>(t[2], u[2]), // t2_2 t2_3 u2_0 u2_1
                    _mm256_shuffle_ps::<{ sel(2, 3, 0, 2) }>(u[2], k6), // u2_2 u2_3 e2 t3_0
                    align::<4>(u[3], t[3]),                             // t3_1 t3_2 t3_3 u3_0
                    align::<4>(_mm256_shuffle_ps::<0xFF>(e, e), u[3]),  // u3_1 u3_2 u3_3 e3
                ];
                let o = op.add(9 * r);
                for (k, run) in runs.iter().enumerate() {
                    store4::<NT>(o.add(4 * k), _mm256_castps256_ps128(*run));
                }
                for (k, run) in runs.iter().enumerate() {
                    store4::<NT>(o.add(36 + 4 * k), _mm256_extractf128_ps::<1>(*run));
                }
            }
        }
        if NT {
            _mm_sfence();
        }
        _mm256_movemask_ps(ok) == 0xff
    }
}
