// chain: out[n] = q[n·k + k−1] ⊗ … ⊗ q[n·k], params.k quaternions per row, the first applied first.
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>  rows of k
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let k = params.k;
    for (var i = gid.x; i < params.n; i += stride) {
        var acc = quats[i * k];
        for (var j = 1u; j < k; j++) {
            acc = hamilton(quats[i * k + j], acc);
        }
        out[i] = acc;
        if !norm_ok(norm2(acc)) {
            flag_bad(i);
        }
    }
}
