// imu_earth: sensor-frame vectors into the earth frame, out[i] = q[i] ⊗ v[i] ⊗ q[i]* − g, with
// g = (params.m0.xyz): the gravity reading for the accelerometer, zero for the magnetometer.
// The orientations are the prefix-product output, still on the device (no host round trip).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  vectors       read        array<f32>        packed x, y, z (sensor frame)
//   2  orientations  read        array<vec4<f32>>  sensor → earth
//   3  out           read_write  array<f32>        packed x, y, z (earth frame)
@group(0) @binding(1) var<storage, read> vectors: array<f32>;
@group(0) @binding(2) var<storage, read> orientations: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let v = vec3<f32>(vectors[3u * i], vectors[3u * i + 1u], vectors[3u * i + 2u]);
        let r = rotate(orientations[i], v) - params.m0.xyz;
        out[3u * i] = r.x;
        out[3u * i + 1u] = r.y;
        out[3u * i + 2u] = r.z;
        if !finite3(r) {
            flag_bad(i);
        }
    }
}
