// Trigonometry and roots of our own, prepended to every kernel with common.wgsl: WGSL lets a
// driver's sin and cos be off by 2^-11 (absolute, and only inside [-π, π]), atan2 by 4,096 ulp,
// sqrt by what 1/inverseSqrt gives and x/y by 2.5 ulp, so the conversions use only what it
// guarantees more tightly: + − × correctly rounded (fused or not), comparisons, floor, abs,
// select and bitcast exact, and the builtin sqrt and / only as a first guess that one exact
// residual step corrects. The error of each function, derived from those guarantees, is written
// beside it (u = 2^-24, half an ulp of 1); docs/gpu.md "Precision on any driver" adds them up.

// Cody–Waite split of π/2: P1 has 8 significant bits and P2 11, so k·P1 and k·P2 are exact for
// |k| < 2^13, which TRIG_MAX keeps (8192 rad is k ≤ 5,215).
const HALF_PI_1: f32 = 1.5703125;
const HALF_PI_2: f32 = 4.837512969970703125e-4;
const HALF_PI_3: f32 = 7.549790126404332e-8;
const TWO_OVER_PI: f32 = 0.6366197466850281;
// π/4 split so that n·QUARTER_PI_HI is exact for |n| ≤ 64 (18 significant bits).
const QUARTER_PI_HI: f32 = 0.7853965759277344;
const QUARTER_PI_LO: f32 = 1.5874696828177548e-6;
const TAN_PI_8: f32 = 0.4142135679721832;
// The largest |x| sincos reduces accurately; the conversions flag rows beyond it (the CPU
// engine then converts them).
const TRIG_MAX: f32 = 8192.0;
// The range in which WGSL defines x / y (and so 1/inverseSqrt): [2^-126, 2^126].
const DIV_MIN: f32 = 1.17549435e-38;
const DIV_MAX: f32 = 8.50705917e37;

// √x within 1.6u (relative) for x in [2^-126, 2^126], exact 0 at 0: the builtin's guess s
// (within ~5u) corrected by one Newton step whose residual x − s² is exact (Sterbenz, or fused).
fn sqrt_c(x: f32) -> f32 {
    let s = sqrt(x);
    let corrected = s + (x - s * s) / (s + s);
    return select(s, corrected, x >= DIV_MIN && x <= DIV_MAX);
}

// a / b within 2u (relative) for |b| in [2^-126, 2^126] and a finite quotient: the builtin's
// guess q (within 2.5 ulp) corrected by the exact residual a − q·b.
fn div_c(a: f32, b: f32) -> f32 {
    let q = a / b;
    let corrected = q + (a - q * b) / b;
    return select(q, corrected, finite(corrected));
}

fn len3_c(v: vec3<f32>) -> f32 {
    return sqrt_c(dot(v, v));
}

// (sin x, cos x) for |x| ≤ TRIG_MAX: x − k·π/2 in three exact-product steps, then cephes'
// minimax polynomials on [−π/4, π/4] (approximation 4e-9 relative for sin, 1e-10 for cos).
// Error: |x| ≤ π/4, sin within 1.2u relative and cos within 1.1u; beyond, the reduced argument
// is within 2u·π/4 + 3e-11, so each within 1.6e-7 absolute and the pair within 1.6e-7 of the
// unit circle's point (the reduction moves both along it).
fn sincos(x: f32) -> vec2<f32> {
    let k = floor(x * TWO_OVER_PI + 0.5);
    let r = ((x - k * HALF_PI_1) - k * HALF_PI_2) - k * HALF_PI_3;
    let z = r * r;
    let s = ((-1.9515295891e-4 * z + 8.3321608736e-3) * z - 1.6666654611e-1) * z * r + r;
    let c = ((2.443315711809948e-5 * z - 1.388731625493765e-3) * z + 4.166664568298827e-2) * z * z
        - 0.5 * z + 1.0;
    // Quadrant: k mod 4 (k is an exact integer in f32; two's complement keeps the low bits).
    let quadrant = u32(i32(k)) & 3u;
    var out = vec2<f32>(s, c);
    if quadrant == 1u {
        out = vec2<f32>(c, -s);
    } else if quadrant == 2u {
        out = vec2<f32>(-s, -c);
    } else if quadrant == 3u {
        out = vec2<f32>(-c, s);
    }
    return out;
}

// atan2(y, x) as (n, t) with the angle n·π/4 + t, n an integer in [−4, 4] and |t| ≤ π/8, so
// that sums of angles add the n exactly before rounding once (`from_parts`). t is within
// 1.3e-7 absolute for any y, x with max(|x|, |y|) in [2^-100, 2^100] or 0 (zero gives (0, 0)):
// the one quotient (within 4u relative, |ratio| ≤ tan π/8), cephes' atanf polynomial
// (8e-9) and its rounding (2.5e-8).
fn atan2_parts(y: f32, x: f32) -> vec2<f32> {
    var ax = abs(x);
    var ay = abs(y);
    // Scale tiny or huge pairs by an exact power of two into the range / is defined on.
    let big = max(ax, ay);
    let scale = select(select(1.0, 7.88860905e-31, big > 1.2676506e30), 1.2676506e30, big < 7.88860905e-31);
    ax = ax * scale;
    ay = ay * scale;
    var n = 0.0;
    var num = ay;
    var den = ax;
    // Region tests by products only: a point a rounding off a boundary lands in either region,
    // whose polynomial is accurate a little past tan π/8.
    if ay * TAN_PI_8 > ax {
        // Near π/2: −atan(x/y) about 2 octants.
        n = 2.0;
        num = -ax;
        den = ay;
    } else if ay > ax * TAN_PI_8 {
        // Around π/4: atan((y − x)/(y + x)) about 1 octant.
        n = 1.0;
        num = ay - ax;
        den = ay + ax;
    }
    var r = 0.0;
    if den > 0.0 {
        r = div_c(num, den);
    }
    let z = r * r;
    var t = (((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z
        - 3.33329491539e-1) * z * r + r;
    // Mirror into the left half-plane (π − angle), then below the axis (−angle).
    if x < 0.0 {
        n = 4.0 - n;
        t = -t;
    }
    if y < 0.0 {
        n = -n;
        t = -t;
    }
    return vec2<f32>(n, t);
}

// n·π/4 + t with one rounding (n an exact integer, |n| ≤ 64): within half an ulp of the result
// plus u·|t| of the exact value of the parts.
fn from_parts(p: vec2<f32>) -> f32 {
    return p.x * QUARTER_PI_HI + (p.x * QUARTER_PI_LO + p.y);
}

// atan2 within 1.3e-7 + half an ulp of the result (2.5e-7 at worst, near ±π).
fn atan2_c(y: f32, x: f32) -> f32 {
    return from_parts(atan2_parts(y, x));
}
