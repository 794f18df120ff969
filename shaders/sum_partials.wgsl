// sum_partials (trapezoid sum, pass 2): block sums into exclusive block prefixes that include
// the value before the chunk (the df32 carry), all df32 pairs. params.k = number of blocks (at
// most WG · ITEMS).
// Dispatch: one workgroup of 256 threads, ITEMS consecutive blocks per thread.
// Bindings: sum_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>) {
    let lid = lid3.x;
    let first = lid * ITEMS;
    var sums: array<Dv, ITEMS>;
    var acc = DV_ZERO;
    for (var j = 0u; j < ITEMS; j++) {
        sums[j] = DV_ZERO;
        if first + j < params.k {
            sums[j] = Dv(partials[2u * (first + j)].xyz, partials[2u * (first + j) + 1u].xyz);
        }
        acc = dv_add(acc, sums[j]);
    }
    _ = workgroup_inclusive_sum(lid, acc);
    var prefix = carried_y();
    if lid > 0u {
        prefix = dv_add(prefix, shared_at(lid - 1u));
    }
    workgroupBarrier();
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < params.k {
            partials[2u * (first + j)] = vec4<f32>(prefix.hi, 0.0);
            partials[2u * (first + j) + 1u] = vec4<f32>(prefix.lo, 0.0);
        }
        prefix = dv_add(prefix, sums[j]);
    }
}
