//! Sine, cosine and arctangent for lanes of rows: branch-free polynomials (Cody–Waite reduction,
//! minimax fits; the coefficients are the precision's, in `f32.rs` / `f64.rs`) that the compiler
//! vectorizes across a block of rows, where a call to libm per row would not vectorize.
//!
//! Accuracy (tests/trig.rs, against std's f64 functions): at most 2 ulp in f32 and 2e-16
//! (about 1 ulp) in f64 for sine and cosine (absolute where the result is below 1, which is where a
//! relative bound has no meaning for an argument that is itself rounded), at most 2 ulp for atan2
//! in either precision. Arguments beyond `TRIG_LIMIT` (where the reduction by π/2 would lose
//! digits) go to std, off the vectorized path.

// The constants are written once for both precisions: in f64 their casts are to the same type.
#![allow(clippy::unnecessary_cast)]

use super::trig_poly::{ATAN, ATAN_SPLIT, COS, PIO2, ROUND_MAGIC, SIN, TRIG_LIMIT};
use super::{Bits, Real};

const FRAC_2_PI: Real = core::f64::consts::FRAC_2_PI as Real;
// π/4, π/2, π as a rounded head and the rest (`rest = x − head` rounded), so that `head + (rest − r)`
// loses no more than one rounding.
const PIO4_HI: Real = core::f64::consts::FRAC_PI_4 as Real;
const PIO4_LO: Real =
    (3.061_616_997_868_383e-17 - (PIO4_HI as f64 - core::f64::consts::FRAC_PI_4)) as Real;
const PIO2_HI: Real = core::f64::consts::FRAC_PI_2 as Real;
const PIO2_LO: Real =
    (6.123_233_995_736_766e-17 - (PIO2_HI as f64 - core::f64::consts::FRAC_PI_2)) as Real;
const PI_HI: Real = core::f64::consts::PI as Real;
const PI_LO: Real = (1.224_646_799_147_353_2e-16 - (PI_HI as f64 - core::f64::consts::PI)) as Real;

#[inline(always)]
fn horner(z: Real, c: &[Real]) -> Real {
    let mut acc = c[0];
    for &k in &c[1..] {
        acc = acc * z + k;
    }
    acc
}

/// `(sin x, cos x)` for |x| ≤ `TRIG_LIMIT`, branch-free (beyond it the reduction loses digits:
/// [`sin_cos_lanes`] sends those arguments to std).
#[inline(always)]
pub(super) fn sin_cos_reduced(x: Real) -> (Real, Real) {
    // n = round(x·2/π) by the add-and-subtract trick; its low bits are the quadrant.
    let t = x * FRAC_2_PI + ROUND_MAGIC;
    let n = t - ROUND_MAGIC;
    let quadrant = t.to_bits();
    // n·PIO2[0] and n·PIO2[1] are exact (the heads have few bits), so r keeps its digits.
    let r = ((x - n * PIO2[0]) - n * PIO2[1]) - n * PIO2[2];
    let z = r * r;
    // At r = ±0 the correction r·z·SIN is +0 whatever r's sign (SIN < 0); r itself keeps it.
    let s = if z == 0.0 {
        r
    } else {
        r + r * z * horner(z, &SIN)
    };
    let c = (1.0 - 0.5 * z) + z * z * horner(z, &COS);
    let swap = quadrant & 1 != 0;
    let (sv, cv) = if swap { (c, s) } else { (s, c) };
    let top = Bits::BITS - 2;
    let sin = Real::from_bits(sv.to_bits() ^ ((quadrant & 2) << top));
    let cos = Real::from_bits(cv.to_bits() ^ ((quadrant.wrapping_add(1) & 2) << top));
    (sin, cos)
}

/// `(sin x, cos x)` of every lane: the polynomial, then std for the rare lane beyond
/// `TRIG_LIMIT` (or not finite).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(|x| ≤ limit)` is true for NaN too: std for it.
pub(super) fn sin_cos_lanes<const N: usize>(x: &[Real; N], s: &mut [Real; N], c: &mut [Real; N]) {
    let mut far = false;
    for i in 0..N {
        let (a, b) = sin_cos_reduced(x[i]);
        s[i] = a;
        c[i] = b;
        far |= !(x[i].abs() <= TRIG_LIMIT);
    }
    if far {
        sin_cos_far(x, s, c);
    }
}

#[cold]
#[inline(never)]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn sin_cos_far<const N: usize>(x: &[Real; N], s: &mut [Real; N], c: &mut [Real; N]) {
    for i in 0..N {
        if !(x[i].abs() <= TRIG_LIMIT) {
            (s[i], c[i]) = x[i].sin_cos();
        }
    }
}

/// `atan2(y, x)` for finite arguments, branch-free, with std's signs of zero (`atan2(±0, −0)` is
/// ±π).
#[inline(always)]
pub(super) fn atan2(y: Real, x: Real) -> Real {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (a, b) = if swap { (ax, ay) } else { (ay, ax) };
    // t = a/b ∈ [0, 1]; above ATAN_SPLIT use atan(t) = π/4 + atan((a − b)/(a + b)), one
    // division either way.
    let big = a > ATAN_SPLIT * b;
    let num = if big { a - b } else { a };
    let den = if big { a + b } else { b };
    let t = if den == 0.0 { 0.0 } else { num / den };
    let z = t * t;
    let p = t + t * z * horner(z, &ATAN);
    let r = if big { PIO4_HI + (p + PIO4_LO) } else { p };
    let r = if swap { PIO2_HI + (PIO2_LO - r) } else { r };
    let r = if x.is_sign_negative() {
        PI_HI + (PI_LO - r)
    } else {
        r
    };
    r.copysign(y)
}

/// 2^−⌊e/2⌋ for the binary exponent e of `n2`: scaling a quaternion of squared norm `n2` by it is
/// exact and brings its norm near 1, so sums of squares of its components neither overflow nor
/// lose digits to underflow.
#[inline(always)]
pub(super) fn norm_scale(n2: Real) -> Real {
    let mant = Real::MANTISSA_DIGITS - 1;
    let bias = (Real::MAX_EXP - 1) as i64;
    let e = ((n2.to_bits() >> mant) as i64 & (2 * bias + 1)) - bias;
    Real::from_bits(((bias - (e >> 1)) as Bits) << mant)
}

/// The scalar path behind the lanes, for the accuracy tests.
#[doc(hidden)]
pub fn trig_sin_cos(x: Real) -> (Real, Real) {
    let (mut s, mut c) = ([0.0; 1], [0.0; 1]);
    sin_cos_lanes(&[x], &mut s, &mut c);
    (s[0], c[0])
}

/// The lanes' `atan2`, for the accuracy tests.
#[doc(hidden)]
pub fn trig_atan2(y: Real, x: Real) -> Real {
    atan2(y, x)
}
