// rotate_all: out[i] = M · v[i], with M = the matrix of one quaternion (or its transpose for the
// inverse), computed once on the host and passed in params.m0..m2 (columns).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  vectors  read        array<f32>  packed x, y, z
//   2  (unused)
//   3  out      read_write  array<f32>  packed x, y, z
@group(0) @binding(1) var<storage, read> vectors: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let m = mat3x3<f32>(params.m0.xyz, params.m1.xyz, params.m2.xyz);
    for (var i = gid.x; i < params.n; i += stride) {
        let v = vec3<f32>(vectors[3u * i], vectors[3u * i + 1u], vectors[3u * i + 2u]);
        let r = m * v;
        out[3u * i] = r.x;
        out[3u * i + 1u] = r.y;
        out[3u * i + 2u] = r.z;
        if !finite3(r) {
            flag_bad(i);
        }
    }
}
