// scan_downsweep (prefix product, pass 3): every orientation of the chunk, renormalized, from its
// block's exclusive prefix; the last one becomes carry[0] for the next chunk.
// Dispatch: ceil(n / BLOCK) workgroups of WG = 256 threads, ITEMS consecutive rows per thread.
// Bindings: scan_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let first = wid.x * BLOCK + lid * ITEMS;
    var dq: array<vec4<f32>, 8>;
    var acc = IDENTITY;
    for (var j = 0u; j < ITEMS; j++) {
        dq[j] = IDENTITY;
        if first + j < params.n {
            dq[j] = increment(first + j);
        }
        acc = combine(acc, dq[j]);
    }
    _ = workgroup_inclusive(lid, acc);
    var q = partials[wid.x];
    if lid > 0u {
        q = combine(q, shared_q[lid - 1u]);
    }
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < params.n {
            q = combine(q, dq[j]);
            out[first + j] = q;
            if first + j == params.n - 1u {
                carry[0] = q;
            }
        }
    }
}
