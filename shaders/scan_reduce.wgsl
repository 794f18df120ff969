// scan_reduce (prefix product, pass 1): the total of each block of BLOCK increments, in order.
// Dispatch: ceil(n / BLOCK) workgroups of WG = 256 threads, ITEMS consecutive increments per
// thread, staged through workgroup memory a tile at a time (coalesced loads).
// Bindings: scan_common.wgsl (writes the df32 pair partials[2·workgroup], [2·workgroup + 1]).
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let block = wid.x * BLOCK;
    let mine = lid * ITEMS;
    let tile = tile_rows();
    var acc = DQ_IDENTITY;
    for (var t0 = 0u; t0 < BLOCK; t0 += tile) {
        let count = rows_from(block + t0, min(tile, BLOCK - t0));
        stage_tile(lid, block + t0, count);
        workgroupBarrier();
        if mine >= t0 && mine < t0 + tile {
            for (var j = 0u; j < ITEMS; j++) {
                let r = mine - t0 + j;
                if r < count {
                    acc = combine(acc, increment(block + mine + j, r, count));
                }
            }
        }
        workgroupBarrier();
    }
    var total: Dq;
    _ = workgroup_exclusive(lid, acc, &total);
    if lid == 0u {
        partials[2u * wid.x] = total.hi;
        partials[2u * wid.x + 1u] = total.lo;
    }
}
