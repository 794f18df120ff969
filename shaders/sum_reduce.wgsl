// sum_reduce (trapezoid sum, pass 1): the sum of the terms of each block of BLOCK rows.
// Dispatch: ceil(n / BLOCK) workgroups of 256 threads, ITEMS consecutive rows per thread.
// Bindings: sum_common.wgsl (writes partials[workgroup]).
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let first = wid.x * BLOCK + lid * ITEMS;
    var acc = vec3<f32>(0.0);
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < params.n {
            acc += term(first + j);
        }
    }
    let total = workgroup_inclusive_sum(lid, acc);
    if lid == WG - 1u {
        partials[wid.x] = vec4<f32>(total, 0.0);
    }
}
