// normalize: out[i] = q[i] / |q[i]|; status.max_bits receives the largest |‖q‖ − 1| (as f32 bits:
// non-negative floats order as unsigned integers, so atomicMax on the bits is a float max), one
// atomicMax per workgroup after a workgroup reduction (reduce.wgsl).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
    let stride = nwg.x * WG;
    var worst = 0.0;
    for (var round = 0u; round < grid_rounds(params.n, stride); round++) {
        let i = gid.x + round * stride;
        if i < params.n {
            let q = quats[i];
            let n2 = norm2(q);
            let n = sqrt_c(n2);
            let r = q * div_c(1.0, n);
            out[i] = r;
            if norm_ok(n2) && finite4(r) {
                worst = max(worst, abs(n - 1.0));
            } else {
                flag_bad(i);
            }
        }
    }
    let group_worst = workgroup_max(lid, worst);
    if lid == 0u && group_worst > 0.0 {
        atomicMax(&status.max_bits, bitcast<u32>(group_worst));
    }
}
