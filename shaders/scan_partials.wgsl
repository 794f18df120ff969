// scan_partials (prefix product, pass 2): turns the block totals into exclusive block prefixes
// that include the orientation before the chunk (carry[0]): partials[b] = carry ⊗ T_0 ⊗ … ⊗ T_{b−1}
// (in the frame's order). params.k = number of blocks (at most WG · ITEMS).
// Dispatch: one workgroup of WG = 256 threads, ITEMS consecutive blocks per thread.
// Bindings: scan_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>) {
    let lid = lid3.x;
    let blocks = params.k;
    let first = lid * ITEMS;
    var totals: array<vec4<f32>, 8>;
    var acc = IDENTITY;
    for (var j = 0u; j < ITEMS; j++) {
        totals[j] = IDENTITY;
        if first + j < blocks {
            totals[j] = partials[first + j];
        }
        acc = combine(acc, totals[j]);
    }
    let inclusive = workgroup_inclusive(lid, acc);
    // This thread's exclusive prefix: the inclusive scan of the thread before it.
    var prefix = carry[0];
    if lid > 0u {
        prefix = combine(prefix, shared_q[lid - 1u]);
    }
    workgroupBarrier();
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < blocks {
            partials[first + j] = prefix;
        }
        prefix = combine(prefix, totals[j]);
    }
    _ = inclusive;
}
