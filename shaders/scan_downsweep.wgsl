// scan_downsweep (prefix product, pass 3): every orientation of the chunk, renormalized, from its
// block's exclusive prefix; the last one becomes carry[0], [1] (df32) for the next chunk.
// Dispatch: ceil(n / BLOCK) workgroups of WG = 256 threads, ITEMS consecutive rows per thread.
// Bindings: scan_common.wgsl.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_id) lid3: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>) {
    let lid = lid3.x;
    let first = wid.x * BLOCK + lid * ITEMS;
    var dq: array<Dq, ITEMS>;
    var acc = DQ_IDENTITY;
    for (var j = 0u; j < ITEMS; j++) {
        dq[j] = DQ_IDENTITY;
        if first + j < params.n {
            dq[j] = increment(first + j);
        }
        acc = combine(acc, dq[j]);
    }
    var all: Dq;
    var q = combine(load_pair(wid.x, true), block_exclusive(lid, acc, &all));
    let pairs = (params.flags & 8u) != 0u;
    for (var j = 0u; j < ITEMS; j++) {
        let i = first + j;
        if i < params.n {
            q = combine(q, dq[j]);
            if pairs {
                out[2u * i] = q.hi;
                out[2u * i + 1u] = q.lo;
            } else {
                out[i] = q.hi;
            }
            if i == params.n - 1u {
                carry[0] = q.hi;
                carry[1] = q.lo;
            }
        }
    }
}
