// scan_reduce (prefix product, pass 1): the total of each block of BLOCK increments, in order.
// Dispatch: ceil(n / BLOCK) workgroups of WG = 256 threads, ITEMS consecutive increments per thread.
// Bindings: scan_common.wgsl (writes the df32 pair partials[2·workgroup], [2·workgroup + 1]).
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let first = wid.x * BLOCK + lid * ITEMS;
    var acc = DQ_IDENTITY;
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < params.n {
            acc = combine(acc, increment(first + j));
        }
    }
    var total: Dq;
    _ = block_exclusive(lid, acc, &total);
    if lid == 0u {
        partials[2u * wid.x] = total.hi;
        partials[2u * wid.x + 1u] = total.lo;
    }
}
