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
        let r = 2.0 * atan2(v, abs(q.w)) * params.s0;
        out[i] = r;
        if !(ok && finite(r)) {
            flag_bad(i);
        }
    }
}
