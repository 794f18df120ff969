// quat_to_axis_angle: rows (ux, uy, uz, angle), unit axis and principal angle in [0, π]; the
// identity gets axis (1, 0, 0). params.s0 = 1 (radians) or 180/π (degrees). Roots, quotients
// and atan2 from trig.wgsl.
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let n2 = norm2(quats[i]);
        let c = canonical(renormalize(quats[i]));
        let s = len3_c(c.xyz);
        let angle = from_parts(2.0 * atan2_parts(s, c.w));
        var axis = vec3<f32>(1.0, 0.0, 0.0);
        if s > 0.0 {
            axis = vec3<f32>(div_c(c.x, s), div_c(c.y, s), div_c(c.z, s));
        }
        let r = vec4<f32>(axis, angle * params.s0);
        out[i] = r;
        if !(norm_ok(n2) && finite4(r)) {
            flag_bad(i);
        }
    }
}
