// sum_downsweep (trapezoid sum, pass 3): every y of the chunk from its block's prefix; the last
// row leaves (y, x) in the other carry bank, for the next chunk.
// Dispatch: ceil(n / BLOCK) workgroups of 256 threads, ITEMS consecutive rows per thread.
// Bindings: sum_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let first = wid.x * BLOCK + lid * ITEMS;
    var terms: array<vec3<f32>, 8>;
    var acc = vec3<f32>(0.0);
    for (var j = 0u; j < ITEMS; j++) {
        terms[j] = vec3<f32>(0.0);
        if first + j < params.n {
            terms[j] = term(first + j);
        }
        acc += terms[j];
    }
    _ = workgroup_inclusive_sum(lid, acc);
    var y = partials[wid.x].xyz;
    if lid > 0u {
        y += shared_s[lid - 1u];
    }
    for (var j = 0u; j < ITEMS; j++) {
        let i = first + j;
        if i < params.n {
            y += terms[j];
            out[3u * i] = y.x;
            out[3u * i + 1u] = y.y;
            out[3u * i + 2u] = y.z;
            if i == params.n - 1u {
                carry[next_slot()] = vec4<f32>(y, 0.0);
                carry[next_slot() + 1u] = vec4<f32>(x_at(i), 0.0);
            }
        }
    }
}
