// canonical: out[i] = ±q[i] / |q[i]| with scipy's canonical sign (w > 0, or at w = 0 the first
// non-zero of x, y, z positive).
// Dispatch: one thread per row, workgroups of WG = 256, grid-stride loop. Bindings (0 and 4 in
// common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let q = quats[i];
        let r = canonical(renormalize(q));
        out[i] = r;
        if !(norm_ok(norm2(q)) && finite4(r)) {
            flag_bad(i);
        }
    }
}
