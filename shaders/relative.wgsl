// relative: out[i] = a′ ⊗ b (or b ⊗ a′ at flags bit 2), a′ = a* at flags bit 0 (else a), the
// product renormalized at flags bit 1: compose with broadcasting (flags 0) and relative
// rotations (body a* ⊗ b: bits 0, 1; world b ⊗ a*: bits 0, 1, 2).
// Broadcasting: at flags bit 3 a is the one row params.m0 and binding 1 holds the b rows; at bit
// 4 b is params.m0 and binding 1 holds the a rows; binding 2 is then unused.
// Dispatch: one thread per row, workgroups of WG = 256, grid-stride loop. Bindings (0 and 4 in
// common.wgsl):
//   1  left   read        array<vec4<f32>>  a (the b rows at bit 3)
//   2  right  read        array<vec4<f32>>  b
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> left: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> right: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let f = params.flags;
    for (var i = gid.x; i < params.n; i += stride) {
        var a = left[i];
        var b = params.m0;
        if (f & 8u) != 0u {
            b = a;
            a = params.m0;
        } else if (f & 16u) == 0u {
            b = right[i];
        }
        let n2 = norm2(a) * norm2(b);
        if (f & 1u) != 0u {
            a = vec4<f32>(-a.xyz, a.w);
        }
        var r = select(hamilton(a, b), hamilton(b, a), (f & 4u) != 0u);
        if (f & 2u) != 0u {
            r = renormalize(r);
        }
        out[i] = r;
        if !(norm_ok(norm2(a)) && norm_ok(norm2(b)) && norm_ok(norm2(r)) && finite(n2)) {
            flag_bad(i);
        }
    }
}
