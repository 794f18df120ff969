// normalize: out[i] = q[i] / |q[i]|; status.max_bits receives the largest |‖q‖ − 1| (as f32 bits:
// non-negative floats order as unsigned integers, so atomicMax on the bits is a float max).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    var worst = 0.0;
    for (var i = gid.x; i < params.n; i += stride) {
        let q = quats[i];
        let n2 = norm2(q);
        let n = sqrt(n2);
        let r = q * (1.0 / n);
        out[i] = r;
        if norm_ok(n2) && finite4(r) {
            worst = max(worst, abs(n - 1.0));
        } else {
            flag_bad(i);
        }
    }
    atomicMax(&status.max_bits, bitcast<u32>(worst));
}
