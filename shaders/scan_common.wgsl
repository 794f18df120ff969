// Shared by the three prefix-product passes (prepended after common.wgsl and df32.wgsl): the
// scan's monoid and its bindings. The monoid is `combine(earlier, later)`: body frame
// `earlier ⊗ later` (q_k = q_{k−1} ⊗ dq_k), world frame `later ⊗ earlier` (q_k = dq_k ⊗ q_{k−1});
// identity (0,0,0,1); associative, order kept (the product does not commute). Every value is a
// df32 quaternion (df32.wgsl): an f32 chain rounds the orientation by ~6e-8 rad at each product,
// which millions of products turn into drift; in df32 the f32 inputs set the error. No workgroup
// ever waits on another: reduce, scan of the block totals, down-sweep are three dispatches.
// The passes' block step, `block_exclusive`, follows this file: scan_subgroup.wgsl where the
// device has subgroup operations, else scan_portable.wgsl (this file's Brent–Kung).
//
// params.flags: bit 0 the input is angular rates (packed f32 × 3, turned into increments with
// dt = (params.s0, params.s1), a df32 step, as they are read), else increments (f32 × 4, x, y, z,
// w); bit 1 world frame; bit 2 (with bit 0) each rate's own step, the df32 pair steps[2i],
// steps[2i + 1], instead of params.s0/s1; bit 3 the down-sweep writes each orientation as its
// df32 pair (out[2i] hi, out[2i + 1] lo, for the earth-frame rotation), else the rounded f32.
// Bindings (0 params and 4 status in common.wgsl):
//   1  input     read        array<f32>        rates or increments of this chunk
//   2  partials  read_write  array<vec4<f32>>  block totals (pass 1), exclusive block prefixes
//                                              (pass 2), as df32 pairs: [2b] hi, [2b + 1] lo
//   3  out       read_write  array<vec4<f32>>  orientations (pass 3), rounded or pairs (bit 3)
//   5  carry     read_write  array<vec4<f32>>  [0], [1]: the orientation before this chunk (df32)
//   6  steps     read        array<f32>        each row's step as a df32 pair (bit 2 only)
@group(0) @binding(1) var<storage, read> input: array<f32>;
@group(0) @binding(2) var<storage, read_write> partials: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> carry: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> steps: array<f32>;

// Elements per thread and per workgroup (keep ITEMS in sync with SCAN_ITEMS in src/gpu/scan.rs).
// Each thread reads its ITEMS rows straight from the buffer: staging the block through workgroup
// memory so that consecutive threads load consecutive words was tried and made the scan 1.7×
// slower on lavapipe (docs/benchmarks.md), so it waits for a real GPU to be measured on.
const ITEMS: u32 = 16u;
const BLOCK: u32 = 4096u; // WG · ITEMS

var<workgroup> shared_hi: array<vec4<f32>, 256>;
var<workgroup> shared_lo: array<vec4<f32>, 256>;

fn combine(earlier: Dq, later: Dq) -> Dq {
    if (params.flags & 2u) != 0u {
        return dq_renormalize(dq_hamilton(later, earlier));
    }
    return dq_renormalize(dq_hamilton(earlier, later));
}

fn load_pair(buffer_index: u32, from_partials: bool) -> Dq {
    if from_partials {
        return Dq(partials[2u * buffer_index], partials[2u * buffer_index + 1u]);
    }
    return Dq(carry[0], carry[1]);
}

fn shared_at(i: u32) -> Dq {
    return Dq(shared_hi[i], shared_lo[i]);
}

fn shared_put(i: u32, q: Dq) {
    shared_hi[i] = q.hi;
    shared_lo[i] = q.lo;
}

// Increment i of the chunk (rates turned into the rotation of |ω|·dt about ω, dt the chunk's
// or the row's own step, ω·dt formed in df32); flags a bad row.
fn increment(i: u32) -> Dq {
    if (params.flags & 1u) != 0u {
        let w = vec3<f32>(input[3u * i], input[3u * i + 1u], input[3u * i + 2u]);
        var dt = vec2<f32>(params.s0, params.s1);
        if (params.flags & 4u) != 0u {
            dt = vec2<f32>(steps[2u * i], steps[2u * i + 1u]);
        }
        if !finite3(w) {
            flag_bad(i);
            return DQ_IDENTITY;
        }
        return dq_exp(df_mul_f(dt, w.x), df_mul_f(dt, w.y), df_mul_f(dt, w.z));
    }
    let dq = vec4<f32>(input[4u * i], input[4u * i + 1u], input[4u * i + 2u], input[4u * i + 3u]);
    if !(finite4(dq) && norm_ok(norm2(dq))) {
        flag_bad(i);
        return DQ_IDENTITY;
    }
    return Dq(dq, vec4<f32>(0.0));
}

// Exclusive scan of one value per thread across the workgroup, in thread order: the product of
// the values of threads 0 … lid − 1 (the identity for thread 0); `total` receives all WG values'.
// Brent–Kung (work-efficient: about 2·WG combines, where Hillis–Steele made WG·log2 WG, as many
// as the rows themselves; the active threads of each level are the lowest, so whole subgroups
// idle). Every thread calls it: the barriers are in uniform control flow.
fn workgroup_exclusive(lid: u32, x: Dq, total: ptr<function, Dq>) -> Dq {
    shared_put(lid, x);
    workgroupBarrier();
    // Up-sweep: entry t ends a run of 2d values and becomes their product.
    for (var d = 1u; d < WG; d <<= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t < WG {
            shared_put(t, combine(shared_at(t - d), shared_at(t)));
        }
        workgroupBarrier();
    }
    // Down-sweep: every entry becomes its inclusive prefix.
    for (var d = WG / 4u; d >= 1u; d >>= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t + d < WG {
            shared_put(t + d, combine(shared_at(t), shared_at(t + d)));
        }
        workgroupBarrier();
    }
    *total = shared_at(WG - 1u);
    var prefix = DQ_IDENTITY;
    if lid > 0u {
        prefix = shared_at(lid - 1u);
    }
    workgroupBarrier();
    return prefix;
}
