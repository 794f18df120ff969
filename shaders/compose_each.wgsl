// compose_each: out[i] = a[i] ⊗ b[i], the raw Hamilton product (b applied first).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  left   read        array<vec4<f32>>
//   2  right  read        array<vec4<f32>>
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> left: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> right: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let r = hamilton(left[i], right[i]);
        out[i] = r;
        if !norm_ok(norm2(r)) {
            flag_bad(i);
        }
    }
}
