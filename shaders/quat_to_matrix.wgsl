// quat_to_matrix: the rotation matrix of q/|q|, written as glam's column-major Mat3 (9 floats).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<f32>  9 per row, column-major
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    for (var i = gid.x; i < params.n; i += stride) {
        let q = quats[i];
        let n2 = norm2(q);
        let s = div_c(2.0, n2);
        let xx = s * q.x * q.x; let yy = s * q.y * q.y; let zz = s * q.z * q.z;
        let xy = s * q.x * q.y; let xz = s * q.x * q.z; let yz = s * q.y * q.z;
        let wx = s * q.w * q.x; let wy = s * q.w * q.y; let wz = s * q.w * q.z;
        let m = array<f32, 9>(
            1.0 - (yy + zz), xy + wz, xz - wy,
            xy - wz, 1.0 - (xx + zz), yz + wx,
            xz + wy, yz - wx, 1.0 - (xx + yy),
        );
        var ok = norm_ok(n2);
        for (var j = 0u; j < 9u; j++) {
            out[9u * i + j] = m[j];
            ok = ok && finite(m[j]);
        }
        if !ok {
            flag_bad(i);
        }
    }
}
