// axis_angle_to_quat: unit quaternions of rows (ux, uy, uz, angle), (sin(θ/2)·u/|u|, cos(θ/2)); the axis need
// not be unit; a zero axis is allowed only with a zero angle. params.s0 = 1 or π/180. An axis
// whose |u|² lies outside the range WGSL divides in, or an angle beyond ±TRIG_MAX, flags its row:
// the CPU engine then converts it or names the error.
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  axis_angle  read        array<vec4<f32>>
//   2  (unused)
//   3  out         read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> axis_angle: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let aa = axis_angle[i];
        let angle = aa.w * params.s0;
        let len2 = dot(aa.xyz, aa.xyz);
        let len = sqrt_c(len2);
        let sc = sincos(angle * 0.5);
        var u = vec3<f32>(0.0);
        if len > 0.0 {
            u = aa.xyz * div_c(sc.x, len);
        }
        let q = vec4<f32>(u, sc.y);
        out[i] = q;
        let axis_ok = norm_ok(len2) || (len2 == 0.0 && angle == 0.0);
        if !(finite4(q) && axis_ok && abs(angle) <= TRIG_MAX) {
            flag_bad(i);
        }
    }
}
