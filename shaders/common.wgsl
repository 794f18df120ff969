// Shared by every kernel (prepended to each kernel's source, with trig.wgsl): the parameter
// block, the status block, and the quaternion formulas, written as the CPU engine writes them
// (src/cpu/batch/) so that GPU and CPU results differ only by rounding, with trig.wgsl's roots,
// quotients, sines and cosines, whose error WGSL's guarantees bound (docs/gpu.md).
//
// Bindings common to all kernels (each kernel declares 1..3 itself):
//   0  params  uniform Params
//   4  status  storage read_write Status

// Keep in sync with `Params` in src/gpu/kernels.rs.
struct Params {
    n: u32,      // rows in this chunk
    flags: u32,  // kernel-specific: inverse bit, Euler sequence, …
    k: u32,      // chain length
    pad0: u32,
    s0: f32,     // kernel-specific scalar: dt, angle unit factor
    s1: f32,
    pad1: u32,
    pad2: u32,
    m0: vec4<f32>, // rotate_all: matrix columns (xyz used)
    m1: vec4<f32>,
    m2: vec4<f32>,
}

// Keep in sync with `Status` in src/gpu/kernels.rs.
struct Status {
    first_bad: atomic<u32>, // lowest chunk row whose input or result failed the check (0xffffffff: none)
    max_bits: atomic<u32>,  // normalize: bits of the largest |‖q‖ − 1| (non-negative f32 order as u32)
    count: atomic<u32>,     // quat_to_euler: rows at gimbal lock
    pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(4) var<storage, read_write> status: Status;

const WG: u32 = 256u;
const F32_MIN_POSITIVE: f32 = 1.17549435e-38;
const NORM_MIN: f32 = 2.3509887e-38; // 2^-125
const NORM_MAX: f32 = 4.2535296e37; // 2^125
const PI: f32 = 3.14159265358979;

// Finite by the exponent bits: `x - x == 0.0` is folded away by some compilers (Mesa's among them).
fn finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn finite3(v: vec3<f32>) -> bool {
    return finite(v.x) && finite(v.y) && finite(v.z);
}

fn finite4(v: vec4<f32>) -> bool {
    return finite(v.x) && finite(v.y) && finite(v.z) && finite(v.w);
}

fn norm2(q: vec4<f32>) -> f32 {
    return q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w;
}

// |q|² in [2^-125, 2^125]: WGSL defines x / y only within [2^-126, 2^126] (outside, 2/|q|² may
// be 0 and the row unrotated), and a factor 2 inside that keeps this test on the CPU's side of
// its own (|q|² ≥ 2^-126, finite), which the CPU's |q|² (within 4u of this one, or larger where a
// driver flushes denormal squares) then passes too. A row outside is flagged and the CPU engine
// decides it.
fn norm_ok(n2: f32) -> bool {
    return n2 >= NORM_MIN && n2 <= NORM_MAX;
}

fn flag_bad(row: u32) {
    atomicMin(&status.first_bad, row);
}

// Hamilton product a ⊗ b, component formula of the CPU's `hamilton`.
fn hamilton(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    );
}

// q ⊗ v ⊗ q* / |q|²: t = u × v, v_r = v + (2/|q|²)·(w·t + u × t).
fn rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let s = div_c(2.0, norm2(q));
    let t = vec3<f32>(q.y * v.z - q.z * v.y, q.z * v.x - q.x * v.z, q.x * v.y - q.y * v.x);
    return vec3<f32>(
        v.x + s * (q.w * t.x + (q.y * t.z - q.z * t.y)),
        v.y + s * (q.w * t.y + (q.z * t.x - q.x * t.z)),
        v.z + s * (q.w * t.z + (q.x * t.y - q.y * t.x)),
    );
}

fn renormalize(q: vec4<f32>) -> vec4<f32> {
    return q * div_c(1.0, sqrt_c(norm2(q)));
}

// The exponential map, exact for tiny angles (series below 1e-3 rad, as the CPU and scipy).
fn rotvec_to_quat(r: vec3<f32>) -> vec4<f32> {
    let angle = len3_c(r);
    let sc = sincos(angle * 0.5);
    var scale: f32;
    if angle <= 1e-3 {
        let a2 = angle * angle;
        scale = 0.5 - a2 * (1.0 / 48.0) + a2 * a2 * (1.0 / 3840.0);
    } else {
        scale = div_c(sc.x, angle);
    }
    return vec4<f32>(r * scale, sc.y);
}

// scipy's canonical sign: w ≥ 0, and at w = 0 the first non-zero of x, y, z positive.
fn canonical(q: vec4<f32>) -> vec4<f32> {
    let flip = q.w < 0.0 || (q.w == 0.0 && (q.x < 0.0 || (q.x == 0.0 && (q.y < 0.0 || (q.y == 0.0 && q.z < 0.0)))));
    return select(q, -q, flip);
}

