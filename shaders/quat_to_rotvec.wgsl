// quat_to_rotvec: rotation vectors (axis × angle, angle in [0, π]) as scipy computes them;
// params.s0 = 1 (radians) or 180/π (degrees). Roots, quotients and atan2 from trig.wgsl; the
// scale is angle / |xyz| (the CPU's angle / sin(angle/2), with the sine the vector's own length,
// which spares a sine's error).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<f32>  packed x, y, z
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let n2 = norm2(quats[i]);
        let q = canonical(renormalize(quats[i]));
        let s = len3_c(q.xyz);
        let angle = from_parts(2.0 * atan2_parts(s, q.w));
        var scale: f32;
        if angle <= 1e-3 {
            let a2 = angle * angle;
            scale = 2.0 + a2 * (1.0 / 12.0) + a2 * a2 * (7.0 / 2880.0);
        } else {
            scale = div_c(angle, s);
        }
        let r = q.xyz * scale * params.s0;
        out[3u * i] = r.x;
        out[3u * i + 1u] = r.y;
        out[3u * i + 2u] = r.z;
        if !(norm_ok(n2) && finite3(r)) {
            flag_bad(i);
        }
    }
}
