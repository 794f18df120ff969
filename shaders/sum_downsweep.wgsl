// sum_downsweep (trapezoid sum, pass 3): every y of the chunk from its block's prefix, rounded to
// f32 once; the last row leaves (y in df32, x) in the other carry bank, for the next chunk.
// Dispatch: ceil(n / BLOCK) workgroups of 256 threads, ITEMS consecutive rows per thread; the
// rows staged as in pass 1, the y staged back a tile at a time and stored by consecutive threads
// to consecutive words.
// Bindings: sum_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let block = wid.x * BLOCK;
    let mine = lid * ITEMS;
    let tile = tile_rows();
    var terms: array<Dv, ITEMS>;
    var acc = DV_ZERO;
    for (var t0 = 0u; t0 < BLOCK; t0 += tile) {
        let count = rows_from(block + t0, min(tile, BLOCK - t0));
        stage_tile(lid, block + t0, count);
        workgroupBarrier();
        if mine >= t0 && mine < t0 + tile {
            for (var j = 0u; j < ITEMS; j++) {
                let r = mine - t0 + j;
                terms[j] = DV_ZERO;
                if r < count {
                    terms[j] = term(block + mine + j, r, count);
                    if block + mine + j == params.n - 1u {
                        carry[next_slot() + 2u] = vec4<f32>(staged_x(r + 1u), 0.0);
                    }
                }
                acc = dv_add(acc, terms[j]);
            }
        }
        workgroupBarrier();
    }
    var all: Dv;
    let before = workgroup_exclusive_sum(lid, acc, &all);
    var y = dv_add(Dv(partials[2u * wid.x].xyz, partials[2u * wid.x + 1u].xyz), before);
    let out_tile = STAGE / 3u / ITEMS * ITEMS;
    for (var t0 = 0u; t0 < BLOCK; t0 += out_tile) {
        let count = rows_from(block + t0, min(out_tile, BLOCK - t0));
        if mine >= t0 && mine < t0 + out_tile {
            for (var j = 0u; j < ITEMS; j++) {
                let r = mine - t0 + j;
                if r < count {
                    y = dv_add(y, terms[j]);
                    stage[3u * r] = y.hi.x;
                    stage[3u * r + 1u] = y.hi.y;
                    stage[3u * r + 2u] = y.hi.z;
                    if block + mine + j == params.n - 1u {
                        carry[next_slot()] = vec4<f32>(y.hi, 0.0);
                        carry[next_slot() + 1u] = vec4<f32>(y.lo, 0.0);
                    }
                }
            }
        }
        workgroupBarrier();
        for (var k = lid; k < 3u * count; k += WG) {
            out[3u * (block + t0) + k] = stage[k];
        }
        workgroupBarrier();
    }
}
