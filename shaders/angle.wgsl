// angle: out[i] = the rotation angle of q, 2·atan2(|q.xyz|, |q.w|) in [0, π], times params.s0
// (the unit factor): q = left[i] (magnitude, flags 0), or q = a* ⊗ b at flags bit 0 (the angle
// between two orientations).
// Broadcasting (with bit 0): at flags bit 3 a is the one row params.m0 and binding 1 holds the b
// rows; at bit 4 b is params.m0 and binding 1 holds the a rows; binding 2 is then unused.
// Dispatch: one thread per row, workgroups of WG = 256, grid-stride loop. Bindings (0 and 4 in
// common.wgsl):
//   1  left   read        array<vec4<f32>>  a (the b rows at bit 3)
//   2  right  read        array<vec4<f32>>  b
//   3  out    read_write  array<f32>
@group(0) @binding(1) var<storage, read> left: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> right: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

// atan(y/x) for y, x ≥ 0 (not both 0), to about 1e-7: the platform's atan2 is not accurate
// enough on every adapter (llvmpipe's errs by 4e-6 near π/4). Reduced to t ∈ [0, 1] (swapping
// y and x), then to |s| ≤ tan(π/8) by atan t = π/4 + atan((t − 1)/(t + 1)), where the odd series
// to s¹⁷ errs by under 3e-9.
fn atan_series(s: f32) -> f32 {
    let s2 = s * s;
    var p = 1.0 / 17.0;
    p = 1.0 / 15.0 - s2 * p;
    p = 1.0 / 13.0 - s2 * p;
    p = 1.0 / 11.0 - s2 * p;
    p = 1.0 / 9.0 - s2 * p;
    p = 1.0 / 7.0 - s2 * p;
    p = 1.0 / 5.0 - s2 * p;
    p = 1.0 / 3.0 - s2 * p;
    p = 1.0 - s2 * p;
    return s * p;
}

fn atan_unit(t: f32) -> f32 {
    if t > 0.41421356 {
        return 0.78539816 + atan_series((t - 1.0) / (t + 1.0));
    }
    return atan_series(t);
}

fn atan2_positive(y: f32, x: f32) -> f32 {
    if y > x {
        return 1.57079633 - atan_unit(x / y);
    }
    return atan_unit(y / x);
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let f = params.flags;
    for (var i = gid.x; i < params.n; i += stride) {
        var a = left[i];
        var q = a;
        var ok = norm_ok(norm2(a));
        if (f & 1u) != 0u {
            var b = params.m0;
            if (f & 8u) != 0u {
                b = a;
                a = params.m0;
            } else if (f & 16u) == 0u {
                b = right[i];
            }
            ok = norm_ok(norm2(a)) && norm_ok(norm2(b));
            q = hamilton(vec4<f32>(-a.xyz, a.w), b);
        }
        let v = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
        let r = 2.0 * atan2_positive(v, abs(q.w)) * params.s0;
        out[i] = r;
        if !(ok && finite(r)) {
            flag_bad(i);
        }
    }
}
