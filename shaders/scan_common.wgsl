// Shared by the three prefix-product passes (prepended after common.wgsl): the scan's monoid and
// its bindings. The monoid is `combine(earlier, later)`: body frame `earlier ⊗ later`
// (q_k = q_{k−1} ⊗ dq_k), world frame `later ⊗ earlier` (q_k = dq_k ⊗ q_{k−1}); identity (0,0,0,1);
// associative, order kept (the product does not commute). No workgroup ever waits on another:
// reduce, scan of the block totals, down-sweep are three dispatches.
//
// params.flags: bit 0 the input is angular rates (packed f32 × 3, turned into increments with
// dt = params.s0 as they are read), else increments (f32 × 4, x, y, z, w); bit 1 world frame;
// bit 2 (with bit 0) each rate's own step, steps[i], instead of params.s0.
// Bindings (0 params and 4 status in common.wgsl):
//   1  input     read        array<f32>        rates or increments of this chunk
//   2  partials  read_write  array<vec4<f32>>  block totals (pass 1), exclusive block prefixes (pass 2)
//   3  out       read_write  array<vec4<f32>>  orientations (pass 3)
//   5  carry     read_write  array<vec4<f32>>  [0]: the orientation before this chunk
//   6  steps     read        array<f32>        the time step of each row of this chunk (bit 2 only)
@group(0) @binding(1) var<storage, read> input: array<f32>;
@group(0) @binding(2) var<storage, read_write> partials: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> carry: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> steps: array<f32>;

// Elements per thread and per workgroup (keep ITEMS in sync with SCAN_ITEMS in src/gpu/scan.rs).
const ITEMS: u32 = 8u;
const BLOCK: u32 = 2048u; // WG · ITEMS
const IDENTITY: vec4<f32> = vec4<f32>(0.0, 0.0, 0.0, 1.0);

var<workgroup> shared_q: array<vec4<f32>, 256>;

fn combine(earlier: vec4<f32>, later: vec4<f32>) -> vec4<f32> {
    if (params.flags & 2u) != 0u {
        return renormalize(hamilton(later, earlier));
    }
    return renormalize(hamilton(earlier, later));
}

// Increment i of the chunk (rates turned into the rotation of |ω|·dt about ω, dt the chunk's
// or the row's own step: ω·dt rounded once, as the CPU's scale_rates rounds it); flags a bad row.
fn increment(i: u32) -> vec4<f32> {
    var dq: vec4<f32>;
    var ok: bool;
    if (params.flags & 1u) != 0u {
        let w = vec3<f32>(input[3u * i], input[3u * i + 1u], input[3u * i + 2u]);
        var dt = params.s0;
        if (params.flags & 4u) != 0u {
            dt = steps[i];
        }
        dq = rotvec_to_quat(w * dt);
        ok = finite3(w);
    } else {
        dq = vec4<f32>(input[4u * i], input[4u * i + 1u], input[4u * i + 2u], input[4u * i + 3u]);
        ok = finite4(dq) && norm_ok(norm2(dq));
    }
    if !ok {
        flag_bad(i);
        return IDENTITY;
    }
    return dq;
}

// Inclusive scan of one value per thread across the workgroup (Hillis–Steele, order kept).
// Every thread calls it: the barriers are in uniform control flow.
fn workgroup_inclusive(lid: u32, x: vec4<f32>) -> vec4<f32> {
    shared_q[lid] = x;
    workgroupBarrier();
    for (var offset = 1u; offset < WG; offset <<= 1u) {
        var v = shared_q[lid];
        if lid >= offset {
            v = combine(shared_q[lid - offset], v);
        }
        workgroupBarrier();
        shared_q[lid] = v;
        workgroupBarrier();
    }
    return shared_q[lid];
}
