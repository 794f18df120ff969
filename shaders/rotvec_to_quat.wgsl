// rotvec_to_quat: unit quaternions of rotation vectors, exact for tiny angles;
// params.s0 = 1 (radians) or π/180 (degrees). An angle beyond ±TRIG_MAX flags its row.
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  rotvecs  read        array<f32>  packed x, y, z
//   2  (unused)
//   3  out      read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> rotvecs: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let r = vec3<f32>(rotvecs[3u * i], rotvecs[3u * i + 1u], rotvecs[3u * i + 2u]);
        let rr = r * params.s0;
        let q = rotvec_to_quat(rr);
        out[i] = q;
        if !(finite4(q) && dot(rr, rr) <= TRIG_MAX * TRIG_MAX) {
            flag_bad(i);
        }
    }
}
