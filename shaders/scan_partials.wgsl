// scan_partials (prefix product, pass 2): turns the block totals into exclusive block prefixes
// that include the orientation before the chunk (carry[0], [1]): partials[b] = carry ⊗ T_0 ⊗ … ⊗
// T_{b−1} (in the frame's order), all df32 pairs. params.k = number of blocks (at most WG · ITEMS).
// Dispatch: one workgroup of WG = 256 threads, ITEMS consecutive blocks per thread.
// Bindings: scan_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>) {
    let lid = lid3.x;
    let blocks = params.k;
    let first = lid * ITEMS;
    var totals: array<Dq, ITEMS>;
    var acc = DQ_IDENTITY;
    for (var j = 0u; j < ITEMS; j++) {
        totals[j] = DQ_IDENTITY;
        if first + j < blocks {
            totals[j] = load_pair(first + j, true);
        }
        acc = combine(acc, totals[j]);
    }
    var all: Dq;
    var prefix = combine(load_pair(0u, false), block_exclusive(lid, acc, &all));
    for (var j = 0u; j < ITEMS; j++) {
        if first + j < blocks {
            partials[2u * (first + j)] = prefix.hi;
            partials[2u * (first + j) + 1u] = prefix.lo;
        }
        prefix = combine(prefix, totals[j]);
    }
}
