// transform: out[i] = R(q)·p + t for pose (q, t) = poses[i] and point p = points[i] (flags bit 0:
// the inverse, R(q)⁻¹·(p − t)); at flags bit 1 one point p = params.m0.xyz for every pose and
// binding 2 is unused. The rotation is the formula of rotate_each.
// Dispatch: one thread per row, workgroups of WG = 256, grid-stride loop. Bindings (0 and 4 in
// common.wgsl):
//   1  poses   read        array<vec4<f32>>  two per row: q (x, y, z, w), then t (x, y, z, pad)
//   2  points  read        array<f32>        packed x, y, z
//   3  out     read_write  array<f32>        packed x, y, z
@group(0) @binding(1) var<storage, read> poses: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> points: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        var q = poses[2u * i];
        let t = poses[2u * i + 1u].xyz;
        var p = params.m0.xyz;
        if (params.flags & 2u) == 0u {
            p = vec3<f32>(points[3u * i], points[3u * i + 1u], points[3u * i + 2u]);
        }
        var r: vec3<f32>;
        if (params.flags & 1u) != 0u {
            q = vec4<f32>(-q.xyz, q.w);
            r = rotate(q, p - t);
        } else {
            r = rotate(q, p) + t;
        }
        out[3u * i] = r.x;
        out[3u * i + 1u] = r.y;
        out[3u * i + 2u] = r.z;
        if !(norm_ok(norm2(q)) && finite3(r)) {
            flag_bad(i);
        }
    }
}
