// euler_to_quat: quaternions of Euler angles in sequence order. params.flags: bits 0–1, 2–3, 4–5
// the three axes (0 = x, 1 = y, 2 = z), bit 6 intrinsic; params.s0 = 1 or π/180. Sines and
// cosines from trig.wgsl; an angle beyond ±TRIG_MAX flags its row (the CPU engine converts it).
// Intrinsic ABC(a, b, c) = q_A(a) ⊗ q_B(b) ⊗ q_C(c); extrinsic abc(a, b, c) = q_c(c) ⊗ q_b(b) ⊗ q_a(a).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  angles  read        array<f32>  packed, sequence order
//   2  (unused)
//   3  out     read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> angles: array<f32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

fn elementary(axis: u32, angle: f32) -> vec4<f32> {
    let sc = sincos(angle * 0.5);
    var q = vec4<f32>(0.0, 0.0, 0.0, sc.y);
    q[axis] = sc.x;
    return q;
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let f = params.flags;
    let intrinsic = (f & 64u) != 0u;
    for (var i = gid.x; i < params.n; i += stride) {
        let e = vec3<f32>(angles[3u * i], angles[3u * i + 1u], angles[3u * i + 2u]) * params.s0;
        let q0 = elementary(f & 3u, e.x);
        let q1 = elementary((f >> 2u) & 3u, e.y);
        let q2 = elementary((f >> 4u) & 3u, e.z);
        var q: vec4<f32>;
        if intrinsic {
            q = hamilton(hamilton(q0, q1), q2);
        } else {
            q = hamilton(hamilton(q2, q1), q0);
        }
        out[i] = q;
        if !(finite4(q) && all(abs(e) <= vec3<f32>(TRIG_MAX))) {
            flag_bad(i);
        }
    }
}
