// mean_partials: the sums behind `mean` (scipy's Rotation.mean) for tiles of rows, in df32: per
// tile the upper triangle of Σ wᵢ qᵢ qᵢᵀ / |qᵢ|² (00 01 02 03 11 12 13 22 23 33) and Σ wᵢ,
// which the host adds per group in f64 and hands to the CPU engine's eigen solver.
// params.n = rows in this chunk (in group order), params.k = tiles; flags bit 0: weighted.
// Dispatch: one thread per tile (a tile is at most 64 consecutive rows of one group, bounds in
// `tiles`), workgroups of 256, grid-stride loop over tiles. Bindings (the scan layout, for its
// read-only slot 6; 0, 4 in common.wgsl; 5 unused):
//   1  quats    read        array<vec4<f32>>  x, y, z, w
//   2  tiles    read_write  array<u32>        tile t is rows tiles[t] .. tiles[t + 1] (k + 1)
//   3  out      read_write  array<f32>        24 per tile: value v as hi [2v], lo [2v + 1]
//   6  weights  read        array<f32>        one per row (flags bit 0), else a stand-in
// status.first_bad: a row the CPU engine refuses (or may: it decides); status.count: rows
// outside the range in which these sums are df32-accurate (a weight ≥ 2^100 or a nonzero one
// under 2^-90), which the CPU engine then sums instead.
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> tiles: array<u32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(6) var<storage, read> weights: array<f32>;

// Keep in sync with PARTIAL_FLOATS in src/gpu/groups.rs.
const PARTIAL: u32 = 24u;

// q times the power of two that brings its largest component into [1, 2): exact, and
// q qᵀ/|q|² unchanged, so no product below overflows or loses its low half to a subnormal.
// Rows reach here with |q|² within [2^-125, 2^125] (norm_ok), so the factor is a normal f32.
fn scaled(q: vec4<f32>) -> vec4<f32> {
    let m = max(max(abs(q.x), abs(q.y)), max(abs(q.z), abs(q.w)));
    let e = (bitcast<u32>(m) >> 23u) & 0xffu;
    return q * bitcast<f32>((254u - e) << 23u);
}

// Whether weight w (finite, ≥ 0) is within the range the df32 sums keep accurate.
fn weight_in_range(w: f32) -> bool {
    return w == 0.0 || (w >= 8.077936e-28 && w < 1.2676506e30); // [2^-90, 2^100)
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let weighted = (params.flags & 1u) != 0u;
    for (var t = gid.x; t < params.k; t += stride) {
        var acc: array<vec2<f32>, 11>;
        for (var i = tiles[t]; i < tiles[t + 1u]; i++) {
            let q = quats[i];
            var w = 1.0;
            if weighted {
                w = weights[i];
            }
            // The CPU engine's row checks (check_quat, check_weights), on its safe side.
            if !finite4(q) || !norm_ok(norm2(q)) || !finite(w) || w < 0.0 {
                flag_bad(i);
                continue;
            }
            if !weight_in_range(w) {
                atomicAdd(&status.count, 1u);
                continue;
            }
            let p = scaled(q);
            let n2 = df_sum4(two_prod(p.x, p.x), two_prod(p.y, p.y), two_prod(p.z, p.z), two_prod(p.w, p.w));
            // 1/|p|² (|p|² in [1, 8)): the f32 quotient, then one Newton step in df32.
            let y0 = 1.0 / n2.x;
            let r = df_add(df(1.0), -df_mul_f(n2, y0));
            let inv = quick_two_sum(y0, y0 * (r.x + r.y));
            let s = df_mul_f(inv, w);
            var v = 0u;
            for (var a = 0u; a < 4u; a++) {
                for (var b = a; b < 4u; b++) {
                    acc[v] = df_add(acc[v], df_mul(s, two_prod(p[a], p[b])));
                    v++;
                }
            }
            acc[10] = df_add(acc[10], df(w));
        }
        for (var v = 0u; v < 11u; v++) {
            out[PARTIAL * t + 2u * v] = acc[v].x;
            out[PARTIAL * t + 2u * v + 1u] = acc[v].y;
        }
        out[PARTIAL * t + 22u] = 0.0;
        out[PARTIAL * t + 23u] = 0.0;
    }
}
