// align_partials: the sums behind `align` (scipy's Rotation.align_vectors) for tiles of rows, in
// df32: per tile Σ wᵢ aᵢ bᵢᵀ (row-major, 9 values), Σ wᵢ (|aᵢ|² + |bᵢ|²) and the count of
// infinite weights (whose rows add nothing here: scipy's primary-vector case, which the host
// solves from the group's rows), which the host adds per group in f64 and hands to the CPU
// engine's solver (Davenport's matrix, its largest eigenvector; the rssd from the same sums).
// params.n = rows in this chunk (in group order), params.k = tiles; flags bit 0: weighted.
// Dispatch: one thread per tile (a tile is at most 64 consecutive rows of one group, bounds in
// `tiles`), workgroups of 256, grid-stride loop over tiles. Bindings (the scan layout, for its
// read-only slot 6; 0, 4 in common.wgsl; 5 unused):
//   1  vectors  read        array<f32>   the chunk's a rows, then its b rows, packed x, y, z
//   2  tiles    read_write  array<u32>   tile t is rows tiles[t] .. tiles[t + 1] (k + 1)
//   3  out      read_write  array<f32>   24 per tile: value v as hi [2v], lo [2v + 1]
//                                        (v < 10), the infinite weights at [20]
//   6  weights  read        array<f32>   one per row (flags bit 0), else a stand-in
// status.first_bad: a row the CPU engine refuses; status.count: rows outside the range in which
// these sums are df32-accurate (w·max|aᵢ|² or w·max|bᵢ|² at or above 2^100, or a nonzero product
// of the largest components and the weight under 2^-90), which the CPU engine then sums instead.
@group(0) @binding(1) var<storage, read> vectors: array<f32>;
@group(0) @binding(2) var<storage, read_write> tiles: array<u32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(6) var<storage, read> weights: array<f32>;

// Keep in sync with PARTIAL_FLOATS in src/gpu/groups.rs.
const PARTIAL: u32 = 24u;

// The unbiased exponent of the largest component's magnitude.
fn exponent(v: vec3<f32>) -> i32 {
    let m = max(max(abs(v.x), abs(v.y)), abs(v.z));
    return i32((bitcast<u32>(m) >> 23u) & 0xffu) - 127;
}

fn is_zero(v: vec3<f32>) -> bool {
    return v.x == 0.0 && v.y == 0.0 && v.z == 0.0;
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let weighted = (params.flags & 1u) != 0u;
    for (var t = gid.x; t < params.k; t += stride) {
        var acc: array<vec2<f32>, 10>;
        var infinite = 0u;
        for (var i = tiles[t]; i < tiles[t + 1u]; i++) {
            let a = vec3<f32>(vectors[3u * i], vectors[3u * i + 1u], vectors[3u * i + 2u]);
            let j = params.n + i;
            let b = vec3<f32>(vectors[3u * j], vectors[3u * j + 1u], vectors[3u * j + 2u]);
            var w = 1.0;
            if weighted {
                w = weights[i];
            }
            // The CPU engine's row checks: finite vectors, a weight at or above 0 (not NaN),
            // by the bits (a compiler may fold w != w away).
            let w_bits = bitcast<u32>(w) & 0x7fffffffu;
            if !finite3(a) || !finite3(b) || w_bits > 0x7f800000u || w < 0.0 {
                flag_bad(i);
                continue;
            }
            if w_bits == 0x7f800000u {
                infinite++;
                continue;
            }
            if w == 0.0 {
                continue;
            }
            let ea = exponent(a);
            let eb = exponent(b);
            let ew = i32(w_bits >> 23u) - 127;
            let tiny = !is_zero(a) && !is_zero(b) && ea + eb + ew < -90;
            // Every product and sum below under 2^108 (split's 4097·x under 2^128).
            if 2 * max(ea, eb) + ew >= 100 || ew >= 100 || tiny {
                atomicAdd(&status.count, 1u);
                continue;
            }
            for (var r = 0u; r < 3u; r++) {
                for (var c = 0u; c < 3u; c++) {
                    acc[3u * r + c] = df_add(acc[3u * r + c], df_mul_f(two_prod(a[r], b[c]), w));
                }
            }
            let norms = df_add(
                df_add(df_add(two_prod(a.x, a.x), two_prod(a.y, a.y)), two_prod(a.z, a.z)),
                df_add(df_add(two_prod(b.x, b.x), two_prod(b.y, b.y)), two_prod(b.z, b.z)),
            );
            acc[9] = df_add(acc[9], df_mul_f(norms, w));
        }
        for (var v = 0u; v < 10u; v++) {
            out[PARTIAL * t + 2u * v] = acc[v].x;
            out[PARTIAL * t + 2u * v + 1u] = acc[v].y;
        }
        out[PARTIAL * t + 20u] = f32(infinite);
        for (var v = 21u; v < PARTIAL; v++) {
            out[PARTIAL * t + v] = 0.0;
        }
    }
}
