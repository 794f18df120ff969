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

// Keep in sync with scan_common.wgsl's (the IMU pipeline counts one set of blocks for both).
const ITEMS: u32 = 16u;
const BLOCK: u32 = 4096u;

var<workgroup> shared_hi: array<vec3<f32>, 256>;
var<workgroup> shared_lo: array<vec3<f32>, 256>;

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

fn x_at(i: u32) -> vec3<f32> {
    return vec3<f32>(input[3u * i], input[3u * i + 1u], input[3u * i + 2u]);
}

// dt/2 for the term of row i (df32): the chunk's, or the row's own.
fn half_step(i: u32) -> vec2<f32> {
    if (params.flags & 8u) != 0u {
        return 0.5 * vec2<f32>(steps[2u * i], steps[2u * i + 1u]);
    }
    return vec2<f32>(params.s0, params.s1);
}

// term_i of this chunk, (x_{i−1} + x_i)·dt_i/2 in df32.
fn term(i: u32) -> Dv {
    if i == 0u {
        if (params.flags & 1u) != 0u {
            return DV_ZERO;
        }
        return dv_scale(two_sum3(carry[slot() + 2u].xyz, x_at(0u)), half_step(0u));
    }
    return dv_scale(two_sum3(x_at(i - 1u), x_at(i)), half_step(i));
}

fn shared_at(i: u32) -> Dv {
    return Dv(shared_hi[i], shared_lo[i]);
}

fn shared_put(i: u32, v: Dv) {
    shared_hi[i] = v.hi;
    shared_lo[i] = v.lo;
}

// Inclusive sum of one value per thread across the workgroup, threads 0 … lid; afterwards entry t
// of the shared arrays holds thread t's. Brent–Kung, as scan_common.wgsl's `workgroup_exclusive`
// (df32 addition is not associative bit for bit either, so the order is kept). Every thread
// calls it: the barriers are in uniform control flow.
fn workgroup_inclusive_sum(lid: u32, x: Dv) -> Dv {
    shared_put(lid, x);
    workgroupBarrier();
    for (var d = 1u; d < WG; d <<= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t < WG {
            shared_put(t, dv_add(shared_at(t - d), shared_at(t)));
        }
        workgroupBarrier();
    }
    for (var d = WG / 4u; d >= 1u; d >>= 1u) {
        let t = (lid + 1u) * 2u * d - 1u;
        if t + d < WG {
            shared_put(t + d, dv_add(shared_at(t), shared_at(t + d)));
        }
        workgroupBarrier();
    }
    return shared_at(lid);
}
