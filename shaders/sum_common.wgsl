// Shared by the three trapezoid-sum passes (prepended after common.wgsl and df32.wgsl):
// y_k = y_{k−1} + term_k, term_k = dt/2·(x_{k−1} + x_k) (params.s0, s1 = dt/2 as a df32 pair),
// a prefix sum in blocks in three dispatches like the prefix product's, every running value in
// df32 (df32.wgsl): the f32 inputs x set the error, not the sums.
// The running values cross chunks in carry (vec4 slots, xyz used), two banks of eight slots:
// slot s = 8·bank + 4·stage holds y before the chunk (s: hi, s + 1: lo) and s + 2 the last x of
// the previous chunk; stage 0: velocity from acceleration, 1: position from velocity
// (params.flags bit 1). Chunks alternate between the banks (params.flags bit 2 = the bank read;
// the down-sweep writes the other), so no workgroup reads a slot another workgroup of the same
// dispatch writes.
// params.flags bit 0: this chunk starts the recording (y_0 = the value read, no term at row 0);
// bit 3: each row's own step, term_k = dt_k/2·(x_{k−1} + x_k) with dt_k the df32 pair steps[2k],
// steps[2k + 1] (the step from the row before, the previous chunk's last row for row 0).
// Each pass stages its block through workgroup memory in tiles (coalesced loads and stores), while
// each thread owns ITEMS consecutive rows.
// Bindings (0 params and 4 status in common.wgsl):
//   1  input     read        array<f32>        x, packed x, y, z
//   2  partials  read_write  array<vec4<f32>>  block sums (pass 1), exclusive block prefixes
//                                              (pass 2), df32 pairs: [2b] hi, [2b + 1] lo
//   3  out       read_write  array<f32>        y rounded to f32, packed x, y, z
//   5  carry     read_write  array<vec4<f32>>
//   6  steps     read        array<f32>        each row's step as a df32 pair (bit 3 only)
@group(0) @binding(1) var<storage, read> input: array<f32>;
@group(0) @binding(2) var<storage, read_write> partials: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(5) var<storage, read_write> carry: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> steps: array<f32>;

// Keep ITEMS in sync with SCAN_ITEMS in src/gpu/scan.rs (the IMU pipeline shares the blocks).
const ITEMS: u32 = 8u;
const BLOCK: u32 = 2048u;

// Workgroup memory, 16 KiB, used as in scan_common.wgsl: a staged tile of rows (x of the row
// before the tile, then x of each row, then each row's step), then the scan of the threads'
// totals (6 floats each), then the tile's y on their way out.
const STAGE: u32 = 4096u;
var<workgroup> stage: array<f32, STAGE>;

// The first slot this chunk reads; the down-sweep writes the same slot of the other bank.
fn slot() -> u32 {
    return 8u * ((params.flags >> 2u) & 1u) + 4u * ((params.flags >> 1u) & 1u);
}

fn next_slot() -> u32 {
    return (slot() + 8u) % 16u;
}

fn carried_y() -> Dv {
    return Dv(carry[slot()].xyz, carry[slot() + 1u].xyz);
}

fn stepped() -> bool {
    return (params.flags & 8u) != 0u;
}

// Rows per staged tile: a whole number of threads' rows whose words fit the stage.
fn tile_rows() -> u32 {
    return (STAGE - 3u) / (3u + 2u * u32(stepped())) / ITEMS * ITEMS;
}

// The rows of a block that are in the chunk, from `first` (0 past its end).
fn rows_from(first: u32, most: u32) -> u32 {
    if first >= params.n {
        return 0u;
    }
    return min(most, params.n - first);
}

// Rows [first, first + count) of the chunk into the stage: x of row first − 1 (the previous
// chunk's last x for row 0), x of each row, each row's step. Consecutive threads copy
// consecutive words. Call between barriers.
fn stage_tile(lid: u32, first: u32, count: u32) {
    if count == 0u {
        return;
    }
    if first == 0u {
        if lid < 3u {
            stage[lid] = carry[slot() + 2u][lid];
        }
        for (var k = lid; k < 3u * count; k += WG) {
            stage[3u + k] = input[k];
        }
    } else {
        for (var k = lid; k < 3u * (count + 1u); k += WG) {
            stage[k] = input[3u * (first - 1u) + k];
        }
    }
    if stepped() {
        for (var k = lid; k < 2u * count; k += WG) {
            stage[3u * (count + 1u) + k] = steps[2u * first + k];
        }
    }
}

// x of staged row r (r = −1 .. count − 1, passed as r + 1).
fn staged_x(r1: u32) -> vec3<f32> {
    return vec3<f32>(stage[3u * r1], stage[3u * r1 + 1u], stage[3u * r1 + 2u]);
}

// term_i of this chunk, (x_{i−1} + x_i)·dt_i/2 in df32, row i staged as row r of `count`.
fn term(i: u32, r: u32, count: u32) -> Dv {
    if i == 0u && (params.flags & 1u) != 0u {
        return DV_ZERO;
    }
    var half = vec2<f32>(params.s0, params.s1);
    if stepped() {
        let b = 3u * (count + 1u) + 2u * r;
        half = 0.5 * vec2<f32>(stage[b], stage[b + 1u]);
    }
    return dv_scale(two_sum3(staged_x(r), staged_x(r + 1u)), half);
}

fn staged_dv(t: u32) -> Dv {
    let b = 6u * t;
    return Dv(
        vec3<f32>(stage[b], stage[b + 1u], stage[b + 2u]),
        vec3<f32>(stage[b + 3u], stage[b + 4u], stage[b + 5u]),
    );
}

fn stage_dv(t: u32, v: Dv) {
    let b = 6u * t;
    stage[b] = v.hi.x;
    stage[b + 1u] = v.hi.y;
    stage[b + 2u] = v.hi.z;
    stage[b + 3u] = v.lo.x;
    stage[b + 4u] = v.lo.y;
    stage[b + 5u] = v.lo.z;
}

// Exclusive sum of one value per thread across the workgroup (threads 0 … lid − 1); `total`
// receives all WG values'. Brent–Kung in the stage, as scan_common.wgsl's `workgroup_exclusive`
// (df32 addition is not associative bit for bit either, so the order is kept). Every thread
// calls it, with the stage free.
fn workgroup_exclusive_sum(lid: u32, x: Dv, total: ptr<function, Dv>) -> Dv {
    stage_dv(lid, x);
    workgroupBarrier();
    for (var d = 1u; d < WG; d <<= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t < WG {
            stage_dv(t, dv_add(staged_dv(t - d), staged_dv(t)));
        }
        workgroupBarrier();
    }
    for (var d = WG / 4u; d >= 1u; d >>= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t + d < WG {
            stage_dv(t + d, dv_add(staged_dv(t), staged_dv(t + d)));
        }
        workgroupBarrier();
    }
    *total = staged_dv(WG - 1u);
    var prefix = DV_ZERO;
    if lid > 0u {
        prefix = staged_dv(lid - 1u);
    }
    workgroupBarrier();
    return prefix;
}
