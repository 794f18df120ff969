// matrix_to_quat: quaternions of rotation matrices (glam's column-major Mat3, 9 floats a row) by
// Shepperd's choice as the CPU engine and scipy do. A row that is not finite, has det ≤ 0, or is
// not orthogonal within params.s1 (largest entry of mᵀm − I) is written as NaN and counted in
// status.count (one atomicAdd per workgroup): the host hands exactly those rows to the CPU engine,
// which projects them onto the nearest rotation (or names the error). The host passes a
// tolerance below the CPU's by a margin, so that a row this kernel's rounding (or a fused a·b+c)
// could class differently from the CPU's goes to the CPU, which classes it itself.
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  matrices  read        array<f32>  9 per row, column-major
//   2  (unused)
//   3  out       read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> matrices: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    let stride = nwg.x * WG;
    var to_cpu = 0u;
    for (var round = 0u; round < grid_rounds(params.n, stride); round++) {
        let i = gid.x + round * stride;
        if i < params.n {
            let b = 9u * i;
            let m = mat3x3<f32>(
                vec3<f32>(matrices[b], matrices[b + 1u], matrices[b + 2u]),
                vec3<f32>(matrices[b + 3u], matrices[b + 4u], matrices[b + 5u]),
                vec3<f32>(matrices[b + 6u], matrices[b + 7u], matrices[b + 8u]),
            );
            let ok_values = finite3(m[0]) && finite3(m[1]) && finite3(m[2]);
            let g = transpose(m) * m;
            let dev = max(
                max(abs(g[0] - vec3<f32>(1.0, 0.0, 0.0)), abs(g[1] - vec3<f32>(0.0, 1.0, 0.0))),
                abs(g[2] - vec3<f32>(0.0, 0.0, 1.0)),
            );
            let orthogonal = max(dev.x, max(dev.y, dev.z)) <= params.s1;
            if !(ok_values && determinant(m) > 0.0 && orthogonal) {
                out[i] = vec4<f32>(bitcast<f32>(0x7fc00000u));
                to_cpu += 1u;
            } else {
                // e(r, c) = m[c][r]
                let trace = m[0][0] + m[1][1] + m[2][2];
                var decision = array<f32, 4>(m[0][0], m[1][1], m[2][2], trace);
                var choice = 0u;
                for (var k = 1u; k < 4u; k++) {
                    if decision[k] > decision[choice] {
                        choice = k;
                    }
                }
                var q: vec4<f32>;
                if choice == 3u {
                    q = vec4<f32>(m[1][2] - m[2][1], m[2][0] - m[0][2], m[0][1] - m[1][0], 1.0 + trace);
                } else {
                    let ii = choice;
                    let jj = (ii + 1u) % 3u;
                    let kk = (jj + 1u) % 3u;
                    q[ii] = 1.0 - trace + 2.0 * m[ii][ii];
                    q[jj] = m[ii][jj] + m[jj][ii];
                    q[kk] = m[ii][kk] + m[kk][ii];
                    q[3] = m[jj][kk] - m[kk][jj];
                }
                out[i] = renormalize(q);
            }
        }
    }
    let group_to_cpu = workgroup_sum(lid, to_cpu);
    if lid == 0u && group_to_cpu > 0u {
        atomicAdd(&status.count, group_to_cpu);
    }
}
