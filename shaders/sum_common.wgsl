// Shared by the three trapezoid-sum passes (prepended after common.wgsl): y_k = y_{k−1} + term_k,
// term_k = dt/2·(x_{k−1} + x_k) (params.s0 = dt/2), a prefix sum in blocks (a tree of sums: its
// f32 rounding grows like log n, not n) in three dispatches like the prefix product's.
// The running values cross chunks in carry (vec4 slots, xyz used): slot s holds y before the
// chunk, slot s + 1 the last x of the previous chunk; s = 2·stage (stage 0: velocity from
// acceleration, 1: position from velocity, params.flags bit 1). Chunks alternate between two
// banks of four slots (params.flags bit 2 = the bank read; the down-sweep writes the other), so
// no workgroup reads a slot another workgroup of the same dispatch writes.
// params.flags bit 0: this chunk starts the recording (y_0 = the value read, no term at row 0);
// bit 3: each row's own step, term_k = dt_k/2·(x_{k−1} + x_k) with dt_k = steps[k] (the step from
// the row before, the previous chunk's last row for row 0), instead of params.s0.
// Bindings (0 params and 4 status in common.wgsl):
//   1  input     read        array<f32>        x, packed x, y, z
//   2  partials  read_write  array<vec4<f32>>  block sums (pass 1), exclusive block prefixes (pass 2)
//   3  out       read_write  array<f32>        y, packed x, y, z
//   5  carry     read_write  array<vec4<f32>>
//   6  steps     read        array<f32>        the time step of each row of this chunk (bit 3 only)
@group(0) @binding(1) var<storage, read> input: array<f32>;
@group(0) @binding(2) var<storage, read_write> partials: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(5) var<storage, read_write> carry: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> steps: array<f32>;

const ITEMS: u32 = 8u;
const BLOCK: u32 = 2048u;

var<workgroup> shared_s: array<vec3<f32>, 256>;

// The slot this chunk reads; the down-sweep writes the same slot of the other bank.
fn slot() -> u32 {
    return 4u * ((params.flags >> 2u) & 1u) + 2u * ((params.flags >> 1u) & 1u);
}

fn next_slot() -> u32 {
    return (slot() + 4u) % 8u;
}

fn x_at(i: u32) -> vec3<f32> {
    return vec3<f32>(input[3u * i], input[3u * i + 1u], input[3u * i + 2u]);
}

// dt/2 for the term of row i: the chunk's, or the row's own.
fn half_step(i: u32) -> f32 {
    if (params.flags & 8u) != 0u {
        return 0.5 * steps[i];
    }
    return params.s0;
}

// term_i of this chunk.
fn term(i: u32) -> vec3<f32> {
    if i == 0u {
        if (params.flags & 1u) != 0u {
            return vec3<f32>(0.0);
        }
        return (carry[slot() + 1u].xyz + x_at(0u)) * half_step(0u);
    }
    return (x_at(i - 1u) + x_at(i)) * half_step(i);
}

fn workgroup_inclusive_sum(lid: u32, x: vec3<f32>) -> vec3<f32> {
    shared_s[lid] = x;
    workgroupBarrier();
    for (var offset = 1u; offset < WG; offset <<= 1u) {
        var v = shared_s[lid];
        if lid >= offset {
            v = shared_s[lid - offset] + v;
        }
        workgroupBarrier();
        shared_s[lid] = v;
        workgroupBarrier();
    }
    return shared_s[lid];
}
