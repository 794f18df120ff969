// slerp: rotations at query times between key rotations (scipy's Slerp), each query's segment
// found by bisection over the key times; params.n = queries in this chunk, params.k = segments.
// Times travel as two f32s, hi + lo, after the first key (an f32 alone keeps 1 µs of 10 s).
// Dispatch: one thread per query, workgroups of 256, grid-stride loop. Bindings (the scan layout,
// for its read-only slot 6; 0, 4 in common.wgsl; 2 and 5 unused):
//   1  at     read        array<vec2<f32>>  query time, hi and lo
//   3  out    read_write  array<vec4<f32>>
//   6  keys   read        array<vec4<f32>>  4 per segment: start key; arc (rotation vector of
//                                           start⁻¹ ⊗ end) xyz; start hi, lo, end hi, lo; end key
@group(0) @binding(1) var<storage, read> at: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> keys: array<vec4<f32>>;

// Whether time a is before time b (hi first; lo breaks a tie, as for the f64 they sum to).
fn before(a: vec2<f32>, b: vec2<f32>) -> bool {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let t = at[i];
        // The first segment whose end is not before t: numpy's searchsorted(times, t) − 1,
        // with the first key's time in segment 0 (the host keeps t within the keys).
        var lo = 0u;
        var hi = params.k - 1u;
        while lo < hi {
            let mid = (lo + hi) / 2u;
            if before(keys[4u * mid + 2u].zw, t) {
                lo = mid + 1u;
            } else {
                hi = mid;
            }
        }
        let span = keys[4u * lo + 2u];
        let alpha = ((t.x - span.x) + (t.y - span.y)) / ((span.z - span.x) + (span.w - span.y));
        var q: vec4<f32>;
        if alpha <= 0.0 {
            q = keys[4u * lo];
        } else if alpha >= 1.0 {
            q = keys[4u * lo + 3u];
        } else {
            q = hamilton(keys[4u * lo], rotvec_to_quat(keys[4u * lo + 1u].xyz * alpha));
        }
        out[i] = q;
    }
}
