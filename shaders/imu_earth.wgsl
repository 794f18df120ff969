// imu_earth: sensor-frame vectors into the earth frame, out[i] = q[i] ⊗ v[i] ⊗ q[i]* − g, with
// g = (params.m0.xyz, params.m1.xyz) a df32 vector: the gravity reading for the accelerometer,
// zero for the magnetometer. The orientations are the prefix-product output as df32 pairs, still
// on the device (no host round trip); the rotation and the subtraction run in df32 (df32.wgsl) and
// round once, so a sensor at rest reads zero to the rounding of its own f32 sample.
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  vectors       read        array<f32>        packed x, y, z (sensor frame)
//   2  orientations  read        array<vec4<f32>>  sensor → earth, unit, df32 pairs [2i] hi, [2i + 1] lo
//   3  out           read_write  array<f32>        packed x, y, z (earth frame)
@group(0) @binding(1) var<storage, read> vectors: array<f32>;
@group(0) @binding(2) var<storage, read> orientations: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

// u × v for df32 u and f32 v.
fn cross_df_f(u: Dv, v: vec3<f32>) -> Dv {
    return dv_from(
        df_add(df_mul_f(dv_c(u, 1u), v.z), -df_mul_f(dv_c(u, 2u), v.y)),
        df_add(df_mul_f(dv_c(u, 2u), v.x), -df_mul_f(dv_c(u, 0u), v.z)),
        df_add(df_mul_f(dv_c(u, 0u), v.y), -df_mul_f(dv_c(u, 1u), v.x)),
    );
}

// u × t for df32 u and t.
fn cross_df(u: Dv, t: Dv) -> Dv {
    return dv_from(
        df_add(df_mul(dv_c(u, 1u), dv_c(t, 2u)), -df_mul(dv_c(u, 2u), dv_c(t, 1u))),
        df_add(df_mul(dv_c(u, 2u), dv_c(t, 0u)), -df_mul(dv_c(u, 0u), dv_c(t, 2u))),
        df_add(df_mul(dv_c(u, 0u), dv_c(t, 1u)), -df_mul(dv_c(u, 1u), dv_c(t, 0u))),
    );
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let v = vec3<f32>(vectors[3u * i], vectors[3u * i + 1u], vectors[3u * i + 2u]);
        let hi = orientations[2u * i];
        let lo = orientations[2u * i + 1u];
        let u = Dv(hi.xyz, lo.xyz);
        let w = vec2<f32>(hi.w, lo.w);
        // v_r = v + w·t + u × t with t = 2·(u × v), for unit q.
        let c = cross_df_f(u, v);
        let t = Dv(2.0 * c.hi, 2.0 * c.lo);
        let wt = dv_from(df_mul(w, dv_c(t, 0u)), df_mul(w, dv_c(t, 1u)), df_mul(w, dv_c(t, 2u)));
        let sum = dv_add(dv_add(two_sum3(v, vec3<f32>(0.0)), wt), cross_df(u, t));
        let g = Dv(params.m0.xyz, params.m1.xyz);
        let r = dv_add(sum, Dv(-g.hi, -g.lo)).hi;
        out[3u * i] = r.x;
        out[3u * i + 1u] = r.y;
        out[3u * i + 2u] = r.z;
        if !finite3(r) {
            flag_bad(i);
        }
    }
}
