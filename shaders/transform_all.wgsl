// transform_all: out[i] = R(q)·p[i] + t, one pose (q = params.m0, t = params.m1.xyz) for every
// point (flags bit 0: the inverse, R(q)⁻¹·(p − t)). The rotation is the formula of rotate_each.
// Dispatch: one thread per row, workgroups of WG = 256, grid-stride loop. Bindings (0 and 4 in
// common.wgsl):
//   1  points  read        array<f32>  packed x, y, z
//   2  (unused)
//   3  out     read_write  array<f32>  packed x, y, z
@group(0) @binding(1) var<storage, read> points: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let inverse = (params.flags & 1u) != 0u;
    let q = select(params.m0, vec4<f32>(-params.m0.xyz, params.m0.w), inverse);
    let t = params.m1.xyz;
    for (var i = gid.x; i < params.n; i += stride) {
        let p = vec3<f32>(points[3u * i], points[3u * i + 1u], points[3u * i + 2u]);
        let r = select(rotate(q, p) + t, rotate(q, p - t), inverse);
        out[3u * i] = r.x;
        out[3u * i + 1u] = r.y;
        out[3u * i + 2u] = r.z;
        if !finite3(r) {
            flag_bad(i);
        }
    }
}
