// vqf: VQF's online step (src/filter/vqf/step.rs, the f32 path, line for line) over whole
// recordings, one recording per thread (each is sequential; the parallelism is across
// recordings); the low-pass filters' delay lines, warm-up sums and coefficients in df32 pairs
// (df32.wgsl), where the CPU keeps them in f64: their poles lie within 1e-3 of 1, so an f32
// delay line would keep only a few bits of each sample. Dispatch: workgroups of 64, grid-stride
// over the recordings of a group (src/gpu/records.rs: sorted longest first), k time steps of
// them, the rows time-major. Bindings (the scan layout; 0 and 4 in common.wgsl):
//   1  samples  read        array<f32>        9 per sample: gx,gy,gz, ax,ay,az, mx,my,mz
//   2  bases    read_write  array<u32>        k + 1 row offsets (only read): step t of recording
//                                                 r at row bases[t] + r, while that is < bases[t + 1]
//   3  out      read_write  array<vec4<f32>>  per row: q (x, y, z, w); with flags bit 1, then
//                                                 the bias estimate (xyz, rad/s)
//   5  states   read_write  array<vec4<f32>>  SW / 4 per recording: the state, laid out as the
//                                                 S_* offsets below (src/gpu/vqf.rs packs it)
//   6  coef     read        array<f32>        the coefficients, laid out as the C_* offsets
//                                                 (src/gpu/vqf.rs computes them in f64)
// params: n = recordings, k = time steps; flags bit 0: 9D (the magnetometer), bit 1: write the
// bias, bit 2: motion bias estimation, bit 3: rest bias estimation, bit 4: magnetic
// disturbance rejection, bit 5: the field's norm and dip are low-pass filtered.
@group(0) @binding(1) var<storage, read> samples: array<f32>;
@group(0) @binding(2) var<storage, read_write> bases: array<u32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> states: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> coef: array<f32>;

// The state's layout (keep in sync with `state_words` in src/gpu/vqf.rs). A low-pass filter of
// N channels at b: b count, b+1 started (0/1), b+2.. the N warm-up sums (df32 pairs), then per
// channel its two delay values (df32 pairs, 4 floats).
const S_GYR_QUAT: u32 = 0u;
const S_ACC_QUAT: u32 = 4u;
const S_DELTA: u32 = 8u;
const S_REST_DETECTED: u32 = 9u;
const S_MAG_DIST_DETECTED: u32 = 10u;
const S_K_MAG_INIT: u32 = 11u;
const S_BIAS: u32 = 12u;
const S_BIAS_P: u32 = 15u; // 9, column-major
const S_LAST_ACC_LP: u32 = 24u;
const S_REST_LAST_GYR_LP: u32 = 27u;
const S_REST_LAST_ACC_LP: u32 = 30u;
const S_REST_T: u32 = 33u;
const S_MAG_REF_NORM: u32 = 34u;
const S_MAG_REF_DIP: u32 = 35u;
const S_MAG_UNDISTURBED_T: u32 = 36u;
const S_MAG_REJECT_T: u32 = 37u;
const S_MAG_CANDIDATE_NORM: u32 = 38u;
const S_MAG_CANDIDATE_DIP: u32 = 39u;
const S_MAG_CANDIDATE_T: u32 = 40u;
const S_MAG_NORM_DIP: u32 = 41u; // 2
const S_ACC_LP: u32 = 44u; // 3 channels: 20
const S_REST_GYR_LP: u32 = 64u; // 3: 20
const S_REST_ACC_LP: u32 = 84u; // 3: 20
const S_MOTION_BIAS_LP: u32 = 104u; // 2: 14
const S_MAG_NORM_DIP_LP: u32 = 118u; // 2: 14
const S_MOTION_R_LP: u32 = 132u; // 9: 56
const SW: u32 = 188u;

// The coefficients' layout (keep in sync with `coefficients` in src/gpu/vqf.rs). A filter at
// f: b0, b1, b2, a1, a2, 1 − b0, b2 − a2 as df32 pairs, then the sample count that starts it.
const C_ACC_LP: u32 = 0u;
const C_REST_GYR_LP: u32 = 16u;
const C_REST_ACC_LP: u32 = 32u;
const C_MAG_NORM_DIP_LP: u32 = 48u;
const C_GYR_TS: u32 = 64u;
const C_ACC_TS: u32 = 65u;
const C_MAG_TS: u32 = 66u;
const C_K_MAG: u32 = 67u;
const C_K_MAG_REF: u32 = 68u;
const C_BIAS_P0: u32 = 69u;
const C_BIAS_V: u32 = 70u;
const C_BIAS_MOTION_W: u32 = 71u;
const C_BIAS_VERTICAL_W: u32 = 72u;
const C_BIAS_REST_W: u32 = 73u;
const C_BIAS_CLIP: u32 = 74u;
const C_REST_TH_GYR: u32 = 75u;
const C_REST_TH_ACC: u32 = 76u;
const C_REST_MIN_T: u32 = 77u;
const C_MAG_NORM_TH: u32 = 78u;
const C_MAG_DIP_TH: u32 = 79u;
const C_MAG_NEW_TIME: u32 = 80u;
const C_MAG_NEW_FIRST_TIME: u32 = 81u;
const C_MAG_NEW_MIN_GYR: u32 = 82u;
const C_MAG_MIN_UNDISTURBED_TIME: u32 = 83u;
const C_MAG_MAX_REJECTION_TIME: u32 = 84u;
const C_MAG_REJECTION_FACTOR: u32 = 85u;
const C_TAU_MAG: u32 = 86u;
const C_FRAME: u32 = 88u; // 4: the turn from east-north-up into the output's frame

const EPS: f32 = 1.1920929e-7; // f32::EPSILON, as the CPU's `Real::EPSILON`

// One recording's state while its thread walks it.
var<private> st: array<f32, SW>;

fn s_df(i: u32) -> vec2<f32> {
    return vec2<f32>(st[i], st[i + 1u]);
}

fn set_df(i: u32, v: vec2<f32>) {
    st[i] = v.x;
    st[i + 1u] = v.y;
}

fn s_v3(i: u32) -> vec3<f32> {
    return vec3<f32>(st[i], st[i + 1u], st[i + 2u]);
}

fn set_v3(i: u32, v: vec3<f32>) {
    st[i] = v.x;
    st[i + 1u] = v.y;
    st[i + 2u] = v.z;
}

fn s_q(i: u32) -> vec4<f32> {
    return vec4<f32>(st[i], st[i + 1u], st[i + 2u], st[i + 3u]);
}

fn set_q(i: u32, q: vec4<f32>) {
    st[i] = q.x;
    st[i + 1u] = q.y;
    st[i + 2u] = q.z;
    st[i + 3u] = q.w;
}

fn s_bool(i: u32) -> bool {
    return st[i] != 0.0;
}

fn set_bool(i: u32, b: bool) {
    st[i] = select(0.0, 1.0, b);
}

fn c_df(i: u32) -> vec2<f32> {
    return vec2<f32>(coef[i], coef[i + 1u]);
}

// The low-pass filters, written without inner loops: Mesa's shader compiler counts an inner
// loop's iterations over the whole dispatch and ends it after 65,535 (src/gpu/records.rs), which
// a loop over the channels would reach after a few thousand samples.
//
// Counts one more sample of the filter of coefficients f and state b: 0 once it filters, else
// the samples averaged so far (this one included), the filter marked started when they reach
// its start count.
fn lp_count(f: u32, b: u32) -> f32 {
    if st[b + 1u] != 0.0 {
        return 0.0;
    }
    let count = st[b] + 1.0;
    st[b] = count;
    if count >= coef[f + 14u] {
        st[b + 1u] = 1.0;
    }
    return count;
}

// Channel i of n of that filter, for one sample x: while warming up (count > 0) the mean of the
// samples seen, which then starts the delay line in its steady state; after, the second-order
// filter in df32.
fn lp_ch(f: u32, b: u32, n: u32, i: u32, x: f32, count: f32) -> f32 {
    let z = b + 2u + 2u * n + 4u * i;
    if count == 0.0 {
        let y = df_add(df_mul_f(c_df(f), x), s_df(z));
        set_df(z, df_add(df_add(df_mul_f(c_df(f + 2u), x), -df_mul(c_df(f + 6u), y)), s_df(z + 2u)));
        set_df(z + 2u, df_add(df_mul_f(c_df(f + 4u), x), -df_mul(c_df(f + 8u), y)));
        // quick_two_sum leaves hi the f32 rounding of the pair: the CPU's `y as Real`.
        return y.x;
    }
    let at = b + 2u + 2u * i;
    let sum = df_add(s_df(at), df(x));
    set_df(at, sum);
    let y = div_c(sum.x + sum.y, count);
    if count >= coef[f + 14u] {
        set_df(z, df_mul_f(c_df(f + 10u), y));
        set_df(z + 2u, df_mul_f(c_df(f + 12u), y));
    }
    return y;
}

fn lp3(f: u32, b: u32, v: vec3<f32>) -> vec3<f32> {
    let c = lp_count(f, b);
    return vec3<f32>(lp_ch(f, b, 3u, 0u, v.x, c), lp_ch(f, b, 3u, 1u, v.y, c), lp_ch(f, b, 3u, 2u, v.z, c));
}

fn lp2(f: u32, b: u32, v: vec2<f32>) -> vec2<f32> {
    let c = lp_count(f, b);
    return vec2<f32>(lp_ch(f, b, 2u, 0u, v.x, c), lp_ch(f, b, 2u, 1u, v.y, c));
}

// A 3 × 3 matrix, its nine entries column by column as the nine channels.
fn lp_mat(f: u32, b: u32, m: mat3x3<f32>) -> mat3x3<f32> {
    let c = lp_count(f, b);
    return mat3x3<f32>(
        vec3<f32>(lp_ch(f, b, 9u, 0u, m[0].x, c), lp_ch(f, b, 9u, 1u, m[0].y, c), lp_ch(f, b, 9u, 2u, m[0].z, c)),
        vec3<f32>(lp_ch(f, b, 9u, 3u, m[1].x, c), lp_ch(f, b, 9u, 4u, m[1].y, c), lp_ch(f, b, 9u, 5u, m[1].z, c)),
        vec3<f32>(lp_ch(f, b, 9u, 6u, m[2].x, c), lp_ch(f, b, 9u, 7u, m[2].y, c), lp_ch(f, b, 9u, 8u, m[2].z, c)),
    );
}

// q / |q|, or q as it is where |q| is below epsilon (the CPU's `normalized`).
fn normalized(q: vec4<f32>) -> vec4<f32> {
    let n = sqrt_c(norm2(q));
    if n < EPS {
        return q;
    }
    return vec4<f32>(div_c(q.x, n), div_c(q.y, n), div_c(q.z, n), div_c(q.w, n));
}

fn wrap(a: f32) -> f32 {
    if a > PI {
        return a - 2.0 * PI;
    }
    if a < -PI {
        return a + 2.0 * PI;
    }
    return a;
}

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

// glam's Mat3::from_quat.
fn mat_from_quat(q: vec4<f32>) -> mat3x3<f32> {
    let x2 = q.x + q.x;
    let y2 = q.y + q.y;
    let z2 = q.z + q.z;
    let xx = q.x * x2;
    let xy = q.x * y2;
    let xz = q.x * z2;
    let yy = q.y * y2;
    let yz = q.y * z2;
    let zz = q.z * z2;
    let wx = q.w * x2;
    let wy = q.w * y2;
    let wz = q.w * z2;
    return mat3x3<f32>(
        vec3<f32>(1.0 - (yy + zz), xy + wz, xz - wy),
        vec3<f32>(xy - wz, 1.0 - (xx + zz), yz + wx),
        vec3<f32>(xz + wy, yz - wx, 1.0 - (xx + yy)),
    );
}

// glam's Mat3::determinant.
fn det3(m: mat3x3<f32>) -> f32 {
    return dot(m[2], cross(m[0], m[1]));
}

// glam's Mat3::inverse: the adjugate's columns over the determinant, transposed.
fn inverse3(m: mat3x3<f32>) -> mat3x3<f32> {
    let t0 = cross(m[1], m[2]);
    let t1 = cross(m[2], m[0]);
    let t2 = cross(m[0], m[1]);
    let inv = div_c(1.0, dot(m[2], t2));
    return transpose(mat3x3<f32>(t0 * inv, t1 * inv, t2 * inv));
}

fn quat_6d() -> vec4<f32> {
    return hamilton(s_q(S_ACC_QUAT), s_q(S_GYR_QUAT));
}

fn quat_9d() -> vec4<f32> {
    let sc = sincos(st[S_DELTA] * 0.5);
    return hamilton(vec4<f32>(0.0, 0.0, sc.x, sc.y), quat_6d());
}

fn flag(bit: u32) -> bool {
    return (params.flags & (1u << bit)) != 0u;
}

// The gyroscope update: rest detection's gyro part, then the integration of the rate less the
// bias estimate.
fn update_gyr(gyr: vec3<f32>) {
    let clip = coef[C_BIAS_CLIP];
    if flag(3u) || flag(4u) {
        let lp = lp3(C_REST_GYR_LP, S_REST_GYR_LP, gyr);
        set_v3(S_REST_LAST_GYR_LP, lp);
        let d = gyr - lp;
        let th = coef[C_REST_TH_GYR];
        if dot(d, d) >= th * th || max3(abs(lp)) > clip {
            st[S_REST_T] = 0.0;
            set_bool(S_REST_DETECTED, false);
        }
    }
    let g = gyr - s_v3(S_BIAS);
    let norm = len3_c(g);
    if norm > EPS {
        let sc = sincos(norm * coef[C_GYR_TS] * 0.5);
        let v = g * div_c(sc.x, norm);
        set_q(S_GYR_QUAT, normalized(hamilton(s_q(S_GYR_QUAT), vec4<f32>(v, sc.y))));
    }
}

// The bias's Kalman filter (the CPU's `update_bias`).
fn update_bias(earth: vec3<f32>) {
    let rot = mat_from_quat(quat_6d());
    var bias = s_v3(S_BIAS);
    let rb = rot * bias;
    var r = lp_mat(C_ACC_LP, S_MOTION_R_LP, rot);
    let bias_lp = lp2(C_ACC_LP, S_MOTION_BIAS_LP, rb.xy);
    var e = vec3<f32>(0.0);
    var w = vec3<f32>(0.0);
    var measured = false;
    if s_bool(S_REST_DETECTED) && flag(3u) {
        e = s_v3(S_REST_LAST_GYR_LP) - bias;
        r = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
        w = vec3<f32>(coef[C_BIAS_REST_W]);
        measured = true;
    } else if flag(2u) {
        let rb2 = r * bias;
        let ts = coef[C_ACC_TS];
        e = vec3<f32>(
            div_c(-earth.y, ts) + bias_lp.x - rb2.x,
            div_c(earth.x, ts) + bias_lp.y - rb2.y,
            -rb2.z,
        );
        let mw = coef[C_BIAS_MOTION_W];
        w = vec3<f32>(mw, mw, coef[C_BIAS_VERTICAL_W]);
        measured = true;
    }
    // The covariance grows even without a measurement, up to its initial value.
    var p = mat3x3<f32>(s_v3(S_BIAS_P), s_v3(S_BIAS_P + 3u), s_v3(S_BIAS_P + 6u));
    let p0 = coef[C_BIAS_P0];
    let v = coef[C_BIAS_V];
    if p[0].x < p0 {
        p[0].x += v;
    }
    if p[1].y < p0 {
        p[1].y += v;
    }
    if p[2].z < p0 {
        p[2].z += v;
    }
    if measured {
        let clip = coef[C_BIAS_CLIP];
        e = clamp(e, vec3<f32>(-clip), vec3<f32>(clip));
        let pt = p * transpose(r);
        let innovation = r * pt + mat3x3<f32>(vec3<f32>(w.x, 0.0, 0.0), vec3<f32>(0.0, w.y, 0.0), vec3<f32>(0.0, 0.0, w.z));
        var inverse = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
        if abs(det3(innovation)) > EPS {
            inverse = inverse3(innovation);
        }
        let gain = pt * inverse;
        bias = bias + gain * e;
        p = p - gain * r * p;
        bias = clamp(bias, vec3<f32>(-clip), vec3<f32>(clip));
        set_v3(S_BIAS, bias);
    }
    set_v3(S_BIAS_P, p[0]);
    set_v3(S_BIAS_P + 3u, p[1]);
    set_v3(S_BIAS_P + 6u, p[2]);
}

// The accelerometer update: rest detection's accelerometer part, the inclination correction
// from the low-pass accelerometer in the almost-inertial frame, then the bias estimate.
fn update_acc(acc: vec3<f32>) {
    if all(acc == vec3<f32>(0.0)) {
        return;
    }
    if flag(3u) {
        let lp = lp3(C_REST_ACC_LP, S_REST_ACC_LP, acc);
        set_v3(S_REST_LAST_ACC_LP, lp);
        let d = acc - lp;
        let th = coef[C_REST_TH_ACC];
        if dot(d, d) >= th * th {
            st[S_REST_T] = 0.0;
            set_bool(S_REST_DETECTED, false);
        } else {
            st[S_REST_T] += coef[C_ACC_TS];
            if st[S_REST_T] >= coef[C_REST_MIN_T] {
                set_bool(S_REST_DETECTED, true);
            }
        }
    }
    let inertial = rotate(s_q(S_GYR_QUAT), acc);
    let lp = lp3(C_ACC_LP, S_ACC_LP, inertial);
    set_v3(S_LAST_ACC_LP, lp);
    var earth = rotate(s_q(S_ACC_QUAT), lp);
    let n = len3_c(earth);
    if n >= EPS {
        earth = vec3<f32>(div_c(earth.x, n), div_c(earth.y, n), div_c(earth.z, n));
    }
    // The shortest rotation taking the low-pass accelerometer to +z (near −z, the half turn
    // about x).
    let qw = sqrt_c((earth.z + 1.0) * 0.5);
    var correction = vec4<f32>(1.0, 0.0, 0.0, 0.0);
    if qw > 1e-6 {
        correction = vec4<f32>(div_c(0.5 * earth.y, qw), div_c(-0.5 * earth.x, qw), 0.0, qw);
    }
    set_q(S_ACC_QUAT, normalized(hamilton(correction, s_q(S_ACC_QUAT))));
    if flag(2u) || flag(3u) {
        update_bias(earth);
    }
}

// asin(x) for |x| ≤ 1 through atan2_c.
fn asin_c(x: f32) -> f32 {
    return atan2_c(x, sqrt_c(max(1.0 - x * x, 0.0)));
}

// The magnetometer update: disturbance detection against the reference norm and dip angle,
// acceptance of a new steady field, then the heading correction (rejected while disturbed).
fn update_mag(mag: vec3<f32>) {
    if all(mag == vec3<f32>(0.0)) {
        return;
    }
    let earth = rotate(quat_6d(), mag);
    let mag_ts = coef[C_MAG_TS];
    let k_ref = coef[C_K_MAG_REF];
    if flag(4u) {
        let n0 = len3_c(earth);
        var nd = vec2<f32>(n0, -asin_c(div_c(earth.z, n0)));
        if flag(5u) {
            nd = lp2(C_MAG_NORM_DIP_LP, S_MAG_NORM_DIP_LP, nd);
        }
        st[S_MAG_NORM_DIP] = nd.x;
        st[S_MAG_NORM_DIP + 1u] = nd.y;
        let norm = nd.x;
        let dip = nd.y;
        let norm_th = coef[C_MAG_NORM_TH];
        let dip_th = coef[C_MAG_DIP_TH];
        let ref_norm = st[S_MAG_REF_NORM];
        if abs(norm - ref_norm) < norm_th * ref_norm && abs(dip - st[S_MAG_REF_DIP]) < dip_th {
            st[S_MAG_UNDISTURBED_T] += mag_ts;
            if st[S_MAG_UNDISTURBED_T] >= coef[C_MAG_MIN_UNDISTURBED_TIME] {
                set_bool(S_MAG_DIST_DETECTED, false);
                st[S_MAG_REF_NORM] += k_ref * (norm - st[S_MAG_REF_NORM]);
                st[S_MAG_REF_DIP] += k_ref * (dip - st[S_MAG_REF_DIP]);
            }
        } else {
            st[S_MAG_UNDISTURBED_T] = 0.0;
            set_bool(S_MAG_DIST_DETECTED, true);
        }
        let cand = st[S_MAG_CANDIDATE_NORM];
        if abs(norm - cand) < norm_th * cand && abs(dip - st[S_MAG_CANDIDATE_DIP]) < dip_th {
            if len3_c(s_v3(S_REST_LAST_GYR_LP)) >= coef[C_MAG_NEW_MIN_GYR] {
                st[S_MAG_CANDIDATE_T] += mag_ts;
            }
            st[S_MAG_CANDIDATE_NORM] += k_ref * (norm - st[S_MAG_CANDIDATE_NORM]);
            st[S_MAG_CANDIDATE_DIP] += k_ref * (dip - st[S_MAG_CANDIDATE_DIP]);
            let first = st[S_MAG_REF_NORM] == 0.0 && st[S_MAG_CANDIDATE_T] >= coef[C_MAG_NEW_FIRST_TIME];
            if s_bool(S_MAG_DIST_DETECTED) && (st[S_MAG_CANDIDATE_T] >= coef[C_MAG_NEW_TIME] || first) {
                st[S_MAG_REF_NORM] = st[S_MAG_CANDIDATE_NORM];
                st[S_MAG_REF_DIP] = st[S_MAG_CANDIDATE_DIP];
                set_bool(S_MAG_DIST_DETECTED, false);
                st[S_MAG_UNDISTURBED_T] = coef[C_MAG_MIN_UNDISTURBED_TIME];
            }
        } else {
            st[S_MAG_CANDIDATE_T] = 0.0;
            st[S_MAG_CANDIDATE_NORM] = norm;
            st[S_MAG_CANDIDATE_DIP] = dip;
        }
    }
    // The heading error: the horizontal field should point north (+y).
    let disagreement = wrap(atan2_c(earth.x, earth.y) - st[S_DELTA]);
    var k = coef[C_K_MAG];
    if flag(4u) {
        if s_bool(S_MAG_DIST_DETECTED) {
            if st[S_MAG_REJECT_T] <= coef[C_MAG_MAX_REJECTION_TIME] {
                st[S_MAG_REJECT_T] += mag_ts;
                k = 0.0;
            } else {
                k = div_c(k, coef[C_MAG_REJECTION_FACTOR]);
            }
        } else {
            let back = coef[C_MAG_REJECTION_FACTOR] * mag_ts;
            st[S_MAG_REJECT_T] = max(st[S_MAG_REJECT_T] - back, 0.0);
        }
    }
    // The gain is at least 1/N at the N-th sample, so that the heading converges at once.
    let init = st[S_K_MAG_INIT];
    if init != 0.0 {
        k = max(k, init);
        var next = div_c(init, init + 1.0);
        if next * coef[C_TAU_MAG] < mag_ts {
            next = 0.0;
        }
        st[S_K_MAG_INIT] = next;
    }
    st[S_DELTA] = wrap(st[S_DELTA] + k * disagreement);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * 64u;
    let has_mag = flag(0u);
    let with_bias = flag(1u);
    let frame = vec4<f32>(coef[C_FRAME], coef[C_FRAME + 1u], coef[C_FRAME + 2u], coef[C_FRAME + 3u]);
    for (var r = gid.x; r < params.n; r += stride) {
        for (var j = 0u; j < SW / 4u; j++) {
            let v = states[SW / 4u * r + j];
            st[4u * j] = v.x;
            st[4u * j + 1u] = v.y;
            st[4u * j + 2u] = v.z;
            st[4u * j + 3u] = v.w;
        }
        for (var t = 0u; t < params.k; t++) {
            // The recordings still running at step t are the first bases[t + 1] − bases[t].
            let i = bases[t] + r;
            if i >= bases[t + 1u] {
                break;
            }
            let b = 9u * i;
            update_gyr(vec3<f32>(samples[b], samples[b + 1u], samples[b + 2u]));
            update_acc(vec3<f32>(samples[b + 3u], samples[b + 4u], samples[b + 5u]));
            var q: vec4<f32>;
            if has_mag {
                update_mag(vec3<f32>(samples[b + 6u], samples[b + 7u], samples[b + 8u]));
                q = quat_9d();
            } else {
                q = quat_6d();
            }
            q = hamilton(frame, q);
            if with_bias {
                out[2u * i] = q;
                out[2u * i + 1u] = vec4<f32>(s_v3(S_BIAS), 0.0);
            } else {
                out[i] = q;
            }
        }
        for (var j = 0u; j < SW / 4u; j++) {
            states[SW / 4u * r + j] = vec4<f32>(st[4u * j], st[4u * j + 1u], st[4u * j + 2u], st[4u * j + 3u]);
        }
    }
}
