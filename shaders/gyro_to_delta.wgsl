// gyro_to_delta: dq[i] = exp(ω[i]·dt / 2), the rotation of |ω|·dt about ω (params.s0 = dt).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  rates  read        array<f32>        packed ωx, ωy, ωz (rad/s)
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> rates: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let w = vec3<f32>(rates[3u * i], rates[3u * i + 1u], rates[3u * i + 2u]);
        let q = rotvec_to_quat(w * params.s0);
        out[i] = q;
        if !finite4(q) {
            flag_bad(i);
        }
    }
}
