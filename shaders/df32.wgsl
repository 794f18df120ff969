// Double-f32 ("df32") arithmetic, prepended after common.wgsl to the scan, sum and earth-frame
// kernels: a value is the unevaluated sum hi + lo of two f32 (vec2: x = hi, y = lo), about 44
// bits, so that a running orientation or sum over millions of samples rounds like f64 and not
// like f32 (WGSL has no f64 on most adapters). A df32 quaternion is two vec4 (`Dq`).
//
// Contraction and rewriting: a driver may fuse a*b + c into one fma and (Mesa does) simplify
// inexact expressions such as (a + b) − a → b, either of which would silently turn these
// error-free transforms into plain f32. So every intermediate the algorithms rely on being a
// rounded f32 goes through `opaque`, an integer round trip through a uniform zero that no
// compiler can see through: what follows it cannot be fused with, or simplified against, what
// made it. The products inside `two_prod` are exact (12-bit halves), so fusing them is harmless.

// params.pad0 is always 0 (src/gpu/kernels.rs); the XOR makes `x` a value the compiler cannot
// reason about.
fn opaque(x: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) ^ params.pad0);
}

// a + b exactly, as hi + lo (Knuth).
fn two_sum(a: f32, b: f32) -> vec2<f32> {
    let s = opaque(a + b);
    let bb = opaque(s - a);
    return vec2<f32>(s, (a - (s - bb)) + (b - bb));
}

// a + b exactly when |a| ≥ |b| (Dekker).
fn quick_two_sum(a: f32, b: f32) -> vec2<f32> {
    let s = opaque(a + b);
    return vec2<f32>(s, b - opaque(s - a));
}

// a = hi + lo, each with 12 significant bits (Veltkamp, 4097 = 2^12 + 1).
fn split(a: f32) -> vec2<f32> {
    let c = opaque(4097.0 * a);
    let hi = opaque(c - opaque(c - a));
    return vec2<f32>(hi, a - hi);
}

// a·b exactly, as hi + lo (Dekker), without relying on a fused multiply-add.
fn two_prod(a: f32, b: f32) -> vec2<f32> {
    let p = opaque(a * b);
    let x = split(a);
    let y = split(b);
    return vec2<f32>(p, ((x.x * y.x - p) + x.x * y.y + x.y * y.x) + x.y * y.y);
}

fn df(x: f32) -> vec2<f32> {
    return vec2<f32>(x, 0.0);
}

fn df_add(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let s = two_sum(a.x, b.x);
    return quick_two_sum(s.x, s.y + (a.y + b.y));
}

fn df_mul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let p = two_prod(a.x, b.x);
    return quick_two_sum(p.x, p.y + (a.x * b.y + a.y * b.x));
}

fn df_mul_f(a: vec2<f32>, b: f32) -> vec2<f32> {
    let p = two_prod(a.x, b);
    return quick_two_sum(p.x, p.y + a.y * b);
}

// A df32 quaternion (x, y, z, w in each half).
struct Dq {
    hi: vec4<f32>,
    lo: vec4<f32>,
}

const DQ_IDENTITY: Dq = Dq(vec4<f32>(0.0, 0.0, 0.0, 1.0), vec4<f32>(0.0));

fn dq_c(q: Dq, i: u32) -> vec2<f32> {
    return vec2<f32>(q.hi[i], q.lo[i]);
}

fn dq_from(x: vec2<f32>, y: vec2<f32>, z: vec2<f32>, w: vec2<f32>) -> Dq {
    return Dq(vec4<f32>(x.x, y.x, z.x, w.x), vec4<f32>(x.y, y.y, z.y, w.y));
}

fn df_sum4(a: vec2<f32>, b: vec2<f32>, c: vec2<f32>, d: vec2<f32>) -> vec2<f32> {
    return df_add(df_add(a, b), df_add(c, d));
}

// Hamilton product a ⊗ b, the component formula of common.wgsl's `hamilton`.
fn dq_hamilton(a: Dq, b: Dq) -> Dq {
    let ax = dq_c(a, 0u);
    let ay = dq_c(a, 1u);
    let az = dq_c(a, 2u);
    let aw = dq_c(a, 3u);
    let bx = dq_c(b, 0u);
    let by = dq_c(b, 1u);
    let bz = dq_c(b, 2u);
    let bw = dq_c(b, 3u);
    return dq_from(
        df_sum4(df_mul(aw, bx), df_mul(ax, bw), df_mul(ay, bz), -df_mul(az, by)),
        df_sum4(df_mul(aw, by), -df_mul(ax, bz), df_mul(ay, bw), df_mul(az, bx)),
        df_sum4(df_mul(aw, bz), df_mul(ax, by), -df_mul(ay, bx), df_mul(az, bw)),
        df_sum4(df_mul(aw, bw), -df_mul(ax, bx), -df_mul(ay, by), -df_mul(az, bz)),
    );
}

// q / |q| in df32: 1/sqrt from the f32 estimate and one Newton step done in df32.
fn dq_renormalize(q: Dq) -> Dq {
    let x = dq_c(q, 0u);
    let y = dq_c(q, 1u);
    let z = dq_c(q, 2u);
    let w = dq_c(q, 3u);
    let n2 = df_sum4(df_mul(x, x), df_mul(y, y), df_mul(z, z), df_mul(w, w));
    let y0 = inverseSqrt(n2.x);
    let t = df_mul(n2, two_prod(y0, y0));
    // r = 1 − n²·y0², small: y0·(1 + r/2 + 3r²/8) is 1/|q| to df32 rounding.
    let r = (1.0 - t.x) - t.y;
    let inv = quick_two_sum(y0, y0 * (0.5 * r + 0.375 * r * r));
    return dq_from(df_mul(x, inv), df_mul(y, inv), df_mul(z, inv), df_mul(w, inv));
}

// The exponential map of r = ω·dt (each component df32): the rotation of |r| about r, with
// sin(|r|/2)/|r| = 1/2 − c and cos(|r|/2) = 1 − h, c and h by their series in f32 (they are
// corrections, so their own f32 rounding is far below df32's); |r| above 1 rad per sample falls
// back to the builtins in f32.
fn dq_exp(rx: vec2<f32>, ry: vec2<f32>, rz: vec2<f32>) -> Dq {
    let a2 = rx.x * rx.x + ry.x * ry.x + rz.x * rz.x;
    if a2 > 1.0 {
        let r = vec3<f32>(rx.x, ry.x, rz.x);
        return Dq(rotvec_to_quat(r), vec4<f32>(0.0));
    }
    let x2 = 0.25 * a2;
    let c = 0.5 * x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5040.0 - x2 / 362880.0)));
    let h = x2 * (0.5 - x2 * (1.0 / 24.0 - x2 * (1.0 / 720.0 - x2 * (1.0 / 40320.0 - x2 / 3628800.0))));
    let s = quick_two_sum(0.5, -c);
    return dq_from(df_mul(rx, s), df_mul(ry, s), df_mul(rz, s), quick_two_sum(1.0, -h));
}

// df32 vectors (x, y, z in each half), for the trapezoid sums and the earth-frame rotation.
struct Dv {
    hi: vec3<f32>,
    lo: vec3<f32>,
}

const DV_ZERO: Dv = Dv(vec3<f32>(0.0), vec3<f32>(0.0));

fn opaque3(x: vec3<f32>) -> vec3<f32> {
    return bitcast<vec3<f32>>(bitcast<vec3<u32>>(x) ^ vec3<u32>(params.pad0));
}

fn two_sum3(a: vec3<f32>, b: vec3<f32>) -> Dv {
    let s = opaque3(a + b);
    let bb = opaque3(s - a);
    return Dv(s, (a - (s - bb)) + (b - bb));
}

fn quick_two_sum3(a: vec3<f32>, b: vec3<f32>) -> Dv {
    let s = opaque3(a + b);
    return Dv(s, b - opaque3(s - a));
}

fn dv_add(a: Dv, b: Dv) -> Dv {
    let s = two_sum3(a.hi, b.hi);
    return quick_two_sum3(s.hi, s.lo + (a.lo + b.lo));
}

// a · h, h a df32 scalar.
fn dv_scale(a: Dv, h: vec2<f32>) -> Dv {
    let x = two_prod(a.hi.x, h.x);
    let y = two_prod(a.hi.y, h.x);
    let z = two_prod(a.hi.z, h.x);
    let lo = vec3<f32>(x.y, y.y, z.y) + (a.hi * h.y + a.lo * h.x);
    return quick_two_sum3(vec3<f32>(x.x, y.x, z.x), lo);
}

fn dv_c(v: Dv, i: u32) -> vec2<f32> {
    return vec2<f32>(v.hi[i], v.lo[i]);
}

fn dv_from(x: vec2<f32>, y: vec2<f32>, z: vec2<f32>) -> Dv {
    return Dv(vec3<f32>(x.x, y.x, z.x), vec3<f32>(x.y, y.y, z.y));
}
