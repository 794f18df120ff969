// filter: Madgwick's or Mahony's orientation filter over whole recordings, one recording per
// thread (each is sequential; the parallelism is across recordings). The same arithmetic as the
// CPU's src/filter/step.rs, line for line. Dispatch: workgroups of 64, grid-stride over the
// recordings of a group (src/gpu/records.rs: sorted longest first), k time steps of them, the
// rows time-major. Bindings (the scan layout; 0 and 4 in common.wgsl):
//   1  samples  read        array<f32>        9 per sample: gx,gy,gz, ax,ay,az, mx,my,mz; 10 with
//                                                 flags bit 2, the 10th the sample's own step dt_k
//   2  bases    read_write  array<u32>        k + 1 row offsets (only read): step t of recording
//                                                 r at row bases[t] + r, while that is < bases[t + 1]
//   3  out      read_write  array<vec4<f32>>  the orientation after each sample (by row)
//   5  states   read_write  array<vec4<f32>>  2 per recording: q (x, y, z, w), integral (xyz)
// params: n = recordings, k = time steps; flags bit 0: Mahony (else Madgwick), bit 1: use the magnetometer,
// bit 2: each sample's own step (in the samples) instead of s0;
// s0 = dt; s1 = β (Madgwick) or Kp (Mahony); m0.x = Ki; m1.xyz = what a level accelerometer
// reads (unit); m2.xyz = north (unit).
@group(0) @binding(1) var<storage, read> samples: array<f32>;
@group(0) @binding(2) var<storage, read_write> bases: array<u32>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> states: array<vec4<f32>>;

fn conj(q: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(-q.xyz, q.w);
}

// ∇ of ½|q* ⊗ d ⊗ q − s|² given f = q* ⊗ d ⊗ q − s: −2·(d ⊗ q ⊗ f).
fn gradient(q: vec4<f32>, d: vec3<f32>, f: vec3<f32>) -> vec4<f32> {
    return -2.0 * hamilton(hamilton(vec4<f32>(d, 0.0), q), vec4<f32>(f, 0.0));
}

// The field's earth-frame reference for unit field m at q: horizontal magnitude along north.
fn field_reference(q: vec4<f32>, m: vec3<f32>, north: vec3<f32>) -> vec3<f32> {
    let h = rotate(q, m);
    return north * sqrt(h.x * h.x + h.y * h.y) + vec3<f32>(0.0, 0.0, h.z);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * 64u;
    let mahony = (params.flags & 1u) != 0u;
    let has_mag = (params.flags & 2u) != 0u;
    let stepped = (params.flags & 4u) != 0u;
    let width = select(9u, 10u, stepped);
    let gain = params.s1;
    let ki = params.m0.x;
    let up = params.m1.xyz;
    let north = params.m2.xyz;
    for (var r = gid.x; r < params.n; r += stride) {
        // Normalized once per call on the host, as the CPU does: renormalizing here, at every
        // window, would make the results depend on the windowing.
        var q = states[2u * r];
        var integral = states[2u * r + 1u].xyz;
        for (var t = 0u; t < params.k; t++) {
            // The recordings still running at step t are the first bases[t + 1] − bases[t].
            let i = bases[t] + r;
            if i >= bases[t + 1u] {
                break;
            }
            let b = width * i;
            var dt = params.s0;
            if stepped {
                dt = samples[b + 9u];
            }
            let g = vec3<f32>(samples[b], samples[b + 1u], samples[b + 2u]);
            let a = vec3<f32>(samples[b + 3u], samples[b + 4u], samples[b + 5u]);
            let m = vec3<f32>(samples[b + 6u], samples[b + 7u], samples[b + 8u]);
            let an = length(a);
            let mn = length(m);
            let use_m = has_mag && mn > 0.0;
            if !mahony {
                var grad = vec4<f32>(0.0);
                if an > 0.0 {
                    let au = a / an;
                    grad = gradient(q, up, rotate(conj(q), up) - au);
                    if use_m {
                        let mu = m / mn;
                        let bref = field_reference(q, mu, north);
                        grad = grad + gradient(q, bref, rotate(conj(q), bref) - mu);
                    }
                }
                var next = hamilton(q, rotvec_to_quat(g * dt));
                let gn = length(grad);
                if gn > 0.0 {
                    next = next - grad * (gain * dt / gn);
                }
                q = renormalize(next);
            } else {
                var e = vec3<f32>(0.0);
                if an > 0.0 {
                    let au = a / an;
                    e = cross(au, rotate(conj(q), up));
                    if use_m {
                        let mu = m / mn;
                        let bref = field_reference(q, mu, north);
                        e = e + cross(mu, rotate(conj(q), bref));
                    }
                }
                if ki > 0.0 {
                    integral = integral + e * (ki * dt);
                } else {
                    integral = vec3<f32>(0.0);
                }
                let w = g + e * gain + integral;
                q = renormalize(hamilton(q, rotvec_to_quat(w * dt)));
            }
            out[i] = q;
        }
        states[2u * r] = q;
        states[2u * r + 1u] = vec4<f32>(integral, 0.0);
    }
}
