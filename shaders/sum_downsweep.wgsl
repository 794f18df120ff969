// sum_downsweep (trapezoid sum, pass 3): every y of the chunk from its block's prefix, rounded to
// f32 once; the last row leaves (y in df32, x) in the other carry bank, for the next chunk.
// Dispatch: ceil(n / BLOCK) workgroups of 256 threads, ITEMS consecutive rows per thread.
// Bindings: sum_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let first = wid.x * BLOCK + lid * ITEMS;
    var terms: array<Dv, ITEMS>;
    var acc = DV_ZERO;
    for (var j = 0u; j < ITEMS; j++) {
        terms[j] = DV_ZERO;
        if first + j < params.n {
            terms[j] = term(first + j);
        }
        acc = dv_add(acc, terms[j]);
    }
    _ = workgroup_inclusive_sum(lid, acc);
    var y = Dv(partials[2u * wid.x].xyz, partials[2u * wid.x + 1u].xyz);
    if lid > 0u {
        y = dv_add(y, shared_at(lid - 1u));
    }
    for (var j = 0u; j < ITEMS; j++) {
        let i = first + j;
        if i < params.n {
            y = dv_add(y, terms[j]);
            out[3u * i] = y.hi.x;
            out[3u * i + 1u] = y.hi.y;
            out[3u * i + 2u] = y.hi.z;
            if i == params.n - 1u {
                carry[next_slot()] = vec4<f32>(y.hi, 0.0);
                carry[next_slot() + 1u] = vec4<f32>(y.lo, 0.0);
                carry[next_slot() + 2u] = vec4<f32>(x_at(i), 0.0);
            }
        }
    }
}
