// rotate_vector: out[i] = q[i] ⊗ v ⊗ q[i]*, one vector v = params.m0.xyz for every quaternion
// (flags bit 0: the inverse, q* ⊗ v ⊗ q).
// Dispatch: one thread per row, workgroups of WG = 256, grid-stride loop. Bindings (0 and 4 in
// common.wgsl):
//   1  quats  read        array<vec4<f32>>  x, y, z, w
//   2  (unused)
//   3  out    read_write  array<f32>        packed x, y, z
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let v = params.m0.xyz;
    for (var i = gid.x; i < params.n; i += stride) {
        var q = quats[i];
        if (params.flags & 1u) != 0u {
            q = vec4<f32>(-q.xyz, q.w);
        }
        let r = rotate(q, v);
        out[3u * i] = r.x;
        out[3u * i + 1u] = r.y;
        out[3u * i + 2u] = r.z;
        if !(norm_ok(norm2(q)) && finite3(r)) {
            flag_bad(i);
        }
    }
}
