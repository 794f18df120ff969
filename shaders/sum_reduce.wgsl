// sum_reduce (trapezoid sum, pass 1): the sum of the terms of each block of BLOCK rows (df32).
// Dispatch: ceil(n / BLOCK) workgroups of 256 threads, ITEMS consecutive rows per thread.
// Bindings: sum_common.wgsl (writes the pair partials[2·workgroup], [2·workgroup + 1]).
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let first = wid.x * BLOCK + lid * ITEMS;
    var acc = DV_ZERO;
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < params.n {
            acc = dv_add(acc, term(first + j));
        }
    }
    let total = workgroup_inclusive_sum(lid, acc);
    if lid == WG - 1u {
        partials[2u * wid.x] = vec4<f32>(total.hi, 0.0);
        partials[2u * wid.x + 1u] = vec4<f32>(total.lo, 0.0);
    }
}
