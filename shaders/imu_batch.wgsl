// imu_batch: the IMU pipeline of many short recordings, one recording per thread, each walked in
// order: orientation (given, or q ⊗ exp(ω·dt) renormalized), earth-frame acceleration minus
// gravity, trapezoid velocity and position (blocked f32 sums), earth-frame magnetic field.
// The sequential definition of src/imu.rs, for recordings too short to fill the three-pass
// scans; with each sample's own step dt_k in place of dt when params.flags bit 0 is set (the
// rule of src/imu/pipeline.rs: q ⊗ exp(ω_k·dt_k), then dt_k/2 in both trapezoid sums).
// Dispatch: workgroups of 64, grid-stride over the recordings of a group (src/gpu/records.rs:
// sorted longest first), params.k time steps of them, the rows time-major. Bindings (the scan
// layout; 0 and 4 in common.wgsl):
//   1  samples  read        array<f32>        10 per sample: gx,gy,gz,0 (or qx,qy,qz,qw), a, m;
//                                                 11 with flags bit 0, the 11th the step dt_k
//   2  bases    read_write  array<u32>        k + 1 row offsets (only read): step t of recording
//                                                 r at row bases[t] + r, while that is < bases[t + 1]
//   3  out      read_write  array<f32>        16 per row: q (4), a, v, p, m (3 each)
//   5  states   read_write  array<vec4<f32>>  8 per recording:
//        0 q before the next sample   1 v, w: 1 once the first sample is done   2 p
//        3 a of the last sample, w: flags (1 given orientation, 2 magnetometer)
//        4 v's running block sum, w: terms in the block   5 p's running block sum
//        6 g (the gravity reading), w: dt (not read when the rows carry their steps)
//
// The sums are blocked: the terms of BLOCK samples add up in a small local sum, folded into the
// total when the block is full, so rounding grows like n/BLOCK + BLOCK instead of n. (Kahan's
// compensation would be better still, but Mesa's compiler may simplify its (t − s) − y to 0:
// WGSL offers no way to mark arithmetic exact.)
@group(0) @binding(1) var<storage, read> samples: array<f32>;
@group(0) @binding(2) var<storage, read_write> bases: array<u32>;
@group(0) @binding(3) var<storage, read_write> out: array<f32>;
@group(0) @binding(5) var<storage, read_write> states: array<vec4<f32>>;

const BLOCK: f32 = 64.0;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * 64u;
    let stepped = (params.flags & 1u) != 0u;
    let width = select(10u, 11u, stepped);
    for (var r = gid.x; r < params.n; r += stride) {
        let base = 8u * r;
        var q = states[base];
        var started = states[base + 1u].w;
        var v_total = states[base + 1u].xyz;
        var p_total = states[base + 2u].xyz;
        var v_local = states[base + 4u].xyz;
        var p_local = states[base + 5u].xyz;
        var terms = states[base + 4u].w;
        var a_prev = states[base + 3u].xyz;
        let flags = u32(states[base + 3u].w);
        let g = states[base + 6u].xyz;
        let recording_dt = states[base + 6u].w;
        for (var t = 0u; t < params.k; t++) {
            // The recordings still running at step t are the first bases[t + 1] − bases[t].
            let i = bases[t] + r;
            if i >= bases[t + 1u] {
                break;
            }
            let b = width * i;
            var dt = recording_dt;
            if stepped {
                dt = samples[b + 10u];
            }
            let half = 0.5 * dt;
            let x = vec4<f32>(samples[b], samples[b + 1u], samples[b + 2u], samples[b + 3u]);
            let f = vec3<f32>(samples[b + 4u], samples[b + 5u], samples[b + 6u]);
            let m = vec3<f32>(samples[b + 7u], samples[b + 8u], samples[b + 9u]);
            if (flags & 1u) != 0u {
                q = renormalize(x);
            } else {
                q = renormalize(hamilton(q, rotvec_to_quat(x.xyz * dt)));
            }
            let a = rotate(q, f) - g;
            let v_prev = v_total + v_local;
            if started != 0.0 {
                v_local = v_local + (a_prev + a) * half;
                p_local = p_local + (v_prev + (v_total + v_local)) * half;
                terms = terms + 1.0;
                if terms >= BLOCK {
                    v_total = v_total + v_local;
                    p_total = p_total + p_local;
                    v_local = vec3<f32>(0.0);
                    p_local = vec3<f32>(0.0);
                    terms = 0.0;
                }
            }
            let v = v_total + v_local;
            let p = p_total + p_local;
            started = 1.0;
            a_prev = a;
            var field = vec3<f32>(0.0);
            if (flags & 2u) != 0u {
                field = rotate(q, m);
            }
            let o = 16u * i;
            out[o] = q.x;
            out[o + 1u] = q.y;
            out[o + 2u] = q.z;
            out[o + 3u] = q.w;
            out[o + 4u] = a.x;
            out[o + 5u] = a.y;
            out[o + 6u] = a.z;
            out[o + 7u] = v.x;
            out[o + 8u] = v.y;
            out[o + 9u] = v.z;
            out[o + 10u] = p.x;
            out[o + 11u] = p.y;
            out[o + 12u] = p.z;
            out[o + 13u] = field.x;
            out[o + 14u] = field.y;
            out[o + 15u] = field.z;
        }
        states[base] = q;
        states[base + 1u] = vec4<f32>(v_total, started);
        states[base + 2u] = vec4<f32>(p_total, 0.0);
        states[base + 3u] = vec4<f32>(a_prev, f32(flags));
        states[base + 4u] = vec4<f32>(v_local, terms);
        states[base + 5u] = vec4<f32>(p_local, 0.0);
    }
}
