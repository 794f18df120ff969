// scan_downsweep (prefix product, pass 3): every orientation of the chunk, renormalized, from its
// block's exclusive prefix; the last one becomes carry[0], [1] (df32) for the next chunk.
// Dispatch: ceil(n / BLOCK) workgroups of WG = 256 threads, ITEMS consecutive rows per thread;
// the increments are staged as in pass 1, the orientations staged back a tile at a time and
// stored by consecutive threads to consecutive vec4s.
// Bindings: scan_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let block = wid.x * BLOCK;
    let mine = lid * ITEMS;
    let tile = tile_rows();
    var dq: array<Dq, ITEMS>;
    var acc = DQ_IDENTITY;
    for (var t0 = 0u; t0 < BLOCK; t0 += tile) {
        let count = rows_from(block + t0, min(tile, BLOCK - t0));
        stage_tile(lid, block + t0, count);
        workgroupBarrier();
        if mine >= t0 && mine < t0 + tile {
            for (var j = 0u; j < ITEMS; j++) {
                let r = mine - t0 + j;
                dq[j] = DQ_IDENTITY;
                if r < count {
                    dq[j] = increment(block + mine + j, r, count);
                }
                acc = combine(acc, dq[j]);
            }
        }
        workgroupBarrier();
    }
    var all: Dq;
    let before = workgroup_exclusive(lid, acc, &all);
    var q = combine(load_pair(wid.x, true), before);
    // Out words per row: 4 (the rounded f32), or 8 (the df32 pair).
    let pairs = (params.flags & 8u) != 0u;
    let vecs = select(1u, 2u, pairs);
    let out_tile = STAGE / (4u * vecs);
    for (var t0 = 0u; t0 < BLOCK; t0 += out_tile) {
        let count = rows_from(block + t0, min(out_tile, BLOCK - t0));
        if mine >= t0 && mine < t0 + out_tile {
            for (var j = 0u; j < ITEMS; j++) {
                let r = mine - t0 + j;
                if r < count {
                    q = combine(q, dq[j]);
                    let b = 4u * vecs * r;
                    stage[b] = q.hi.x;
                    stage[b + 1u] = q.hi.y;
                    stage[b + 2u] = q.hi.z;
                    stage[b + 3u] = q.hi.w;
                    if pairs {
                        stage[b + 4u] = q.lo.x;
                        stage[b + 5u] = q.lo.y;
                        stage[b + 6u] = q.lo.z;
                        stage[b + 7u] = q.lo.w;
                    }
                    if block + mine + j == params.n - 1u {
                        carry[0] = q.hi;
                        carry[1] = q.lo;
                    }
                }
            }
        }
        workgroupBarrier();
        for (var k = lid; k < vecs * count; k += WG) {
            out[vecs * (block + t0) + k] =
                vec4<f32>(stage[4u * k], stage[4u * k + 1u], stage[4u * k + 2u], stage[4u * k + 3u]);
        }
        workgroupBarrier();
    }
}
