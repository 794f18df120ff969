//! The f32 `rotate_each` kernel in SSE2 (part of every x86-64 CPU): four rows at a time,
//! transposed from the packed rows (16-byte quaternions, 12-byte vectors) into lanes and back.
//!
//! The compiler does not vectorize the row loop across rows by itself (stride-3 rows), and the
//! scalar loop is compute-bound at about 10 ns a row; this kernel runs at memory speed. It performs
//! the same operations in the same order as `rotate_row` in `batch/rotate.rs`, so its results are
//! bit-identical to the scalar path (tested).

use glam::{Quat, Vec3};

/// Rotates `v[i]` by `q[i]` (or its inverse) into `out[i]`; false when some row has a norm out
/// of range or a non-finite result (the caller then diagnoses the chunk row by row).
pub(super) fn rotate_each<const INVERSE: bool>(
    q: &[Quat],
    v: &[Vec3],
    out: &mut [Vec3],
    scalar: fn(&[Quat], &[Vec3], &mut [Vec3]) -> bool,
) -> bool {
    let n = q.len().min(v.len()).min(out.len());
    let body = n / 4 * 4;
    #[cfg(target_arch = "x86_64")]
    let ok = unsafe { sse2::rotate_each::<INVERSE>(&q[..body], &v[..body], &mut out[..body]) };
    #[cfg(not(target_arch = "x86_64"))]
    let ok = scalar(&q[..body], &v[..body], &mut out[..body]);
    ok & scalar(&q[body..n], &v[body..n], &mut out[body..n])
}

#[cfg(target_arch = "x86_64")]
mod sse2 {
    use std::arch::x86_64::*;

    use glam::{Quat, Vec3};

    /// How far ahead (rows) the kernel prefetches its inputs: 4 KiB of quaternions.
    const PREFETCH_ROWS: usize = 256;

    /// `_mm_shuffle_ps` selector: lanes `[a[i0], a[i1], b[i2], b[i3]]`.
    const fn sel(i0: i32, i1: i32, i2: i32, i3: i32) -> i32 {
        i0 | (i1 << 2) | (i2 << 4) | (i3 << 6)
    }

    /// # Safety
    /// The three slices have the same length, a multiple of 4. SSE2 is always present on x86-64.
    pub(super) unsafe fn rotate_each<const INVERSE: bool>(
        q: &[Quat],
        v: &[Vec3],
        out: &mut [Vec3],
    ) -> bool {
        debug_assert!(q.len() == v.len() && v.len() == out.len() && q.len().is_multiple_of(4));
        let qp = q.as_ptr() as *const f32;
        let vp = v.as_ptr() as *const f32;
        let op = out.as_mut_ptr() as *mut f32;
        unsafe {
            let two = _mm_set1_ps(2.0);
            let zero = _mm_setzero_ps();
            let min_norm = _mm_set1_ps(f32::MIN_POSITIVE);
            let max_norm = _mm_set1_ps(f32::MAX);
            let flip = _mm_set1_ps(if INVERSE { -0.0 } else { 0.0 });
            let mut ok = _mm_cmpeq_ps(zero, zero);
            for b in (0..q.len()).step_by(4) {
                // The hardware prefetcher alone leaves one core at about 7 GB/s on these three
                // streams; asking PREFETCH_ROWS ahead keeps enough lines in flight to reach the
                // machine's copy bandwidth with two cores (measured: 29 ms → 18 ms at N = 10⁷).
                // A prefetch past the end is harmless: it is a hint and never faults.
                _mm_prefetch::<_MM_HINT_T0>(qp.wrapping_add(4 * (b + PREFETCH_ROWS)) as *const i8);
                _mm_prefetch::<_MM_HINT_T0>(vp.wrapping_add(3 * (b + PREFETCH_ROWS)) as *const i8);
                // Four quaternions → lanes x, y, z, w.
                let q0 = _mm_loadu_ps(qp.add(4 * b));
                let q1 = _mm_loadu_ps(qp.add(4 * b + 4));
                let q2 = _mm_loadu_ps(qp.add(4 * b + 8));
                let q3 = _mm_loadu_ps(qp.add(4 * b + 12));
                let t0 = _mm_unpacklo_ps(q0, q1); // x0 x1 y0 y1
                let t1 = _mm_unpacklo_ps(q2, q3); // x2 x3 y2 y3
                let t2 = _mm_unpackhi_ps(q0, q1); // z0 z1 w0 w1
                let t3 = _mm_unpackhi_ps(q2, q3); // z2 z3 w2 w3
                let x = _mm_xor_ps(_mm_movelh_ps(t0, t1), flip);
                let y = _mm_xor_ps(_mm_movehl_ps(t1, t0), flip);
                let z = _mm_xor_ps(_mm_movelh_ps(t2, t3), flip);
                let w = _mm_movehl_ps(t3, t2);
                // Four packed vectors: a = x0 y0 z0 x1, c = y1 z1 x2 y2, d = z2 x3 y3 z3.
                let a = _mm_loadu_ps(vp.add(3 * b));
                let c = _mm_loadu_ps(vp.add(3 * b + 4));
                let d = _mm_loadu_ps(vp.add(3 * b + 8));
                let cd = _mm_shuffle_ps::<{ sel(2, 2, 1, 1) }>(c, d); // x2 x2 x3 x3
                let vx = _mm_shuffle_ps::<{ sel(0, 3, 0, 2) }>(a, cd);
                let ac = _mm_shuffle_ps::<{ sel(1, 1, 0, 0) }>(a, c); // y0 y0 y1 y1
                let cd2 = _mm_shuffle_ps::<{ sel(3, 3, 2, 2) }>(c, d); // y2 y2 y3 y3
                let vy = _mm_shuffle_ps::<{ sel(0, 2, 0, 2) }>(ac, cd2);
                let ac2 = _mm_shuffle_ps::<{ sel(2, 2, 1, 1) }>(a, c); // z0 z0 z1 z1
                let vz = _mm_shuffle_ps::<{ sel(0, 2, 0, 3) }>(ac2, d);
                // The formula of `rotate_row`, operation for operation.
                let n2 = _mm_add_ps(
                    _mm_add_ps(
                        _mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)),
                        _mm_mul_ps(z, z),
                    ),
                    _mm_mul_ps(w, w),
                );
                let s = _mm_div_ps(two, n2);
                let tx = _mm_sub_ps(_mm_mul_ps(y, vz), _mm_mul_ps(z, vy));
                let ty = _mm_sub_ps(_mm_mul_ps(z, vx), _mm_mul_ps(x, vz));
                let tz = _mm_sub_ps(_mm_mul_ps(x, vy), _mm_mul_ps(y, vx));
                let ox = _mm_add_ps(
                    vx,
                    _mm_mul_ps(
                        s,
                        _mm_add_ps(
                            _mm_mul_ps(w, tx),
                            _mm_sub_ps(_mm_mul_ps(y, tz), _mm_mul_ps(z, ty)),
                        ),
                    ),
                );
                let oy = _mm_add_ps(
                    vy,
                    _mm_mul_ps(
                        s,
                        _mm_add_ps(
                            _mm_mul_ps(w, ty),
                            _mm_sub_ps(_mm_mul_ps(z, tx), _mm_mul_ps(x, tz)),
                        ),
                    ),
                );
                let oz = _mm_add_ps(
                    vz,
                    _mm_mul_ps(
                        s,
                        _mm_add_ps(
                            _mm_mul_ps(w, tz),
                            _mm_sub_ps(_mm_mul_ps(x, ty), _mm_mul_ps(y, tx)),
                        ),
                    ),
                );
                // Checks: |q|² in [MIN_POSITIVE, MAX] and a finite result (r − r == 0).
                let finite = _mm_cmpeq_ps(
                    _mm_add_ps(
                        _mm_add_ps(_mm_sub_ps(ox, ox), _mm_sub_ps(oy, oy)),
                        _mm_sub_ps(oz, oz),
                    ),
                    zero,
                );
                let in_range = _mm_and_ps(_mm_cmpge_ps(n2, min_norm), _mm_cmple_ps(n2, max_norm));
                ok = _mm_and_ps(ok, _mm_and_ps(finite, in_range));
                // Lanes → packed rows: x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3.
                let xy01 = _mm_unpacklo_ps(ox, oy); // x0 y0 x1 y1
                let zx01 = _mm_shuffle_ps::<{ sel(0, 0, 1, 1) }>(oz, ox); // z0 z0 x1 x1
                let r0 = _mm_shuffle_ps::<{ sel(0, 1, 0, 2) }>(xy01, zx01);
                let yz1 = _mm_shuffle_ps::<{ sel(1, 1, 1, 1) }>(oy, oz); // y1 y1 z1 z1
                let xy23 = _mm_unpackhi_ps(ox, oy); // x2 y2 x3 y3
                let r1 = _mm_shuffle_ps::<{ sel(0, 2, 0, 1) }>(yz1, xy23);
                let zx23 = _mm_shuffle_ps::<{ sel(2, 2, 3, 3) }>(oz, ox); // z2 z2 x3 x3
                let yz3 = _mm_shuffle_ps::<{ sel(3, 3, 3, 3) }>(oy, oz); // y3 y3 z3 z3
                let r2 = _mm_shuffle_ps::<{ sel(0, 2, 0, 2) }>(zx23, yz3);
                _mm_storeu_ps(op.add(3 * b), r0);
                _mm_storeu_ps(op.add(3 * b + 4), r1);
                _mm_storeu_ps(op.add(3 * b + 8), r2);
            }
            _mm_movemask_ps(ok) == 0xf
        }
    }
}
