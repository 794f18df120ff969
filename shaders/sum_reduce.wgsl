// sum_reduce (trapezoid sum, pass 1): the sum of the terms of each block of BLOCK rows (df32).
// Dispatch: ceil(n / BLOCK) workgroups of 256 threads, ITEMS consecutive rows per thread, staged
// through workgroup memory a tile at a time (coalesced loads).
// Bindings: sum_common.wgsl (writes the pair partials[2·workgroup], [2·workgroup + 1]).
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let block = wid.x * BLOCK;
    let mine = lid * ITEMS;
    let tile = tile_rows();
    var acc = DV_ZERO;
    for (var t0 = 0u; t0 < BLOCK; t0 += tile) {
        let count = rows_from(block + t0, min(tile, BLOCK - t0));
        stage_tile(lid, block + t0, count);
        workgroupBarrier();
        if mine >= t0 && mine < t0 + tile {
            for (var j = 0u; j < ITEMS; j++) {
                let r = mine - t0 + j;
                if r < count {
                    acc = dv_add(acc, term(block + mine + j, r, count));
                }
            }
        }
        workgroupBarrier();
    }
    var total: Dv;
    _ = workgroup_exclusive_sum(lid, acc, &total);
    if lid == 0u {
        partials[2u * wid.x] = vec4<f32>(total.hi, 0.0);
        partials[2u * wid.x + 1u] = vec4<f32>(total.lo, 0.0);
    }
}
