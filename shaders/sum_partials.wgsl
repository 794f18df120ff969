// sum_partials (trapezoid sum, pass 2): block sums into exclusive block prefixes that include
// the value before the chunk (carry[slot]). params.k = number of blocks (at most 2048).
// Dispatch: one workgroup of 256 threads, ITEMS consecutive blocks per thread.
// Bindings: sum_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>) {
    let lid = lid3.x;
    let first = lid * ITEMS;
    var sums: array<vec3<f32>, 8>;
    var acc = vec3<f32>(0.0);
    for (var j = 0u; j < ITEMS; j++) {
        sums[j] = vec3<f32>(0.0);
        if first + j < params.k {
            sums[j] = partials[first + j].xyz;
        }
        acc += sums[j];
    }
    _ = workgroup_inclusive_sum(lid, acc);
    var prefix = carry[slot()].xyz;
    if lid > 0u {
        prefix += shared_s[lid - 1u];
    }
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < params.k {
            partials[first + j] = vec4<f32>(prefix, 0.0);
        }
        prefix += sums[j];
    }
}
