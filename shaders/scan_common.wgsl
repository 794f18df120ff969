// Shared by the three prefix-product passes (prepended after common.wgsl and df32.wgsl): the
// scan's monoid and its bindings. The monoid is `combine(earlier, later)`: body frame
// `earlier ⊗ later` (q_k = q_{k−1} ⊗ dq_k), world frame `later ⊗ earlier` (q_k = dq_k ⊗ q_{k−1});
// identity (0,0,0,1); associative, order kept (the product does not commute). Every value is a
// df32 quaternion (df32.wgsl): an f32 chain rounds the orientation by ~6e-8 rad at each product,
// which millions of products turn into drift; in df32 the f32 inputs set the error. No workgroup
// ever waits on another: reduce, scan of the block totals, down-sweep are three dispatches.
//
// params.flags: bit 0 the input is angular rates (packed f32 × 3, turned into increments with
// dt = (params.s0, params.s1), a df32 step, as they are read), else increments (f32 × 4, x, y, z,
// w); bit 1 world frame; bit 2 (with bit 0) each rate's own step, the df32 pair steps[2i],
// steps[2i + 1], instead of params.s0/s1; bit 3 the down-sweep writes each orientation as its
// df32 pair (out[2i] hi, out[2i + 1] lo, for the earth-frame rotation), else the rounded f32.
// Each pass stages its block through workgroup memory in tiles, so that loads (and the
// down-sweep's stores) are coalesced, while each thread owns ITEMS consecutive rows.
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
const ITEMS: u32 = 8u;
const BLOCK: u32 = 2048u; // WG · ITEMS

// Workgroup memory, 16 KiB (WebGPU's default limit), used twice per pass: first to stage a tile
// of the block's rows, so that consecutive threads load (and the down-sweep stores) consecutive
// words, then to scan the threads' totals (a df32 quaternion is 8 floats: [8t, 8t + 8)).
const STAGE: u32 = 4096u;
var<workgroup> stage: array<f32, STAGE>;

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

fn staged_dq(t: u32) -> Dq {
    let b = 8u * t;
    return Dq(
        vec4<f32>(stage[b], stage[b + 1u], stage[b + 2u], stage[b + 3u]),
        vec4<f32>(stage[b + 4u], stage[b + 5u], stage[b + 6u], stage[b + 7u]),
    );
}

fn stage_dq(t: u32, q: Dq) {
    let b = 8u * t;
    stage[b] = q.hi.x;
    stage[b + 1u] = q.hi.y;
    stage[b + 2u] = q.hi.z;
    stage[b + 3u] = q.hi.w;
    stage[b + 4u] = q.lo.x;
    stage[b + 5u] = q.lo.y;
    stage[b + 6u] = q.lo.z;
    stage[b + 7u] = q.lo.w;
}

// Input words per row (rates 3, increments 4), and 2 more per row staged after them for steps.
fn input_words() -> u32 {
    return select(4u, 3u, (params.flags & 1u) != 0u);
}

fn stepped() -> bool {
    return (params.flags & 5u) == 5u;
}

// Rows per staged tile: a whole number of threads' rows whose words fit the stage.
fn tile_rows() -> u32 {
    return STAGE / (input_words() + 2u * u32(stepped())) / ITEMS * ITEMS;
}

// Rows [first, first + count) of the chunk into the stage: their input words, then their steps.
// Consecutive threads copy consecutive words. Call between barriers.
fn stage_tile(lid: u32, first: u32, count: u32) {
    let w = input_words();
    for (var k = lid; k < w * count; k += WG) {
        stage[k] = input[w * first + k];
    }
    if stepped() {
        for (var k = lid; k < 2u * count; k += WG) {
            stage[w * count + k] = steps[2u * first + k];
        }
    }
}

// The rows of a block that are in the chunk, from `first` (0 past its end).
fn rows_from(first: u32, most: u32) -> u32 {
    if first >= params.n {
        return 0u;
    }
    return min(most, params.n - first);
}

// Increment i of the chunk, staged as row r of a tile of `count` rows (rates turned into the
// rotation of |ω|·dt about ω, dt the chunk's or the row's own step, ω·dt formed in df32); flags a
// bad row.
fn increment(i: u32, r: u32, count: u32) -> Dq {
    if (params.flags & 1u) != 0u {
        let w = vec3<f32>(stage[3u * r], stage[3u * r + 1u], stage[3u * r + 2u]);
        var dt = vec2<f32>(params.s0, params.s1);
        if (params.flags & 4u) != 0u {
            dt = vec2<f32>(stage[3u * count + 2u * r], stage[3u * count + 2u * r + 1u]);
        }
        if !finite3(w) {
            flag_bad(i);
            return DQ_IDENTITY;
        }
        return dq_exp(df_mul_f(dt, w.x), df_mul_f(dt, w.y), df_mul_f(dt, w.z));
    }
    let b = 4u * r;
    let dq = vec4<f32>(stage[b], stage[b + 1u], stage[b + 2u], stage[b + 3u]);
    if !(finite4(dq) && norm_ok(norm2(dq))) {
        flag_bad(i);
        return DQ_IDENTITY;
    }
    return Dq(dq, vec4<f32>(0.0));
}

// Exclusive scan of one value per thread across the workgroup, in thread order: the product of
// the values of threads 0 … lid − 1 (the identity for thread 0); `total` receives all WG values'.
// Brent–Kung in the stage (work-efficient: 2·WG combines, where Hillis–Steele made WG·log2 WG;
// the active threads of each level are the lowest, so whole subgroups idle). Every thread calls
// it, with the stage free: the barriers are in uniform control flow.
fn workgroup_exclusive(lid: u32, x: Dq, total: ptr<function, Dq>) -> Dq {
    stage_dq(lid, x);
    workgroupBarrier();
    // Up-sweep: t ends a run of 2d values and gets their product.
    for (var d = 1u; d < WG; d <<= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t < WG {
            stage_dq(t, combine(staged_dq(t - d), staged_dq(t)));
        }
        workgroupBarrier();
    }
    // Down-sweep: every entry becomes its inclusive prefix.
    for (var d = WG / 4u; d >= 1u; d >>= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t + d < WG {
            stage_dq(t + d, combine(staged_dq(t), staged_dq(t + d)));
        }
        workgroupBarrier();
    }
    *total = staged_dq(WG - 1u);
    var prefix = DQ_IDENTITY;
    if lid > 0u {
        prefix = staged_dq(lid - 1u);
    }
    workgroupBarrier();
    return prefix;
}
