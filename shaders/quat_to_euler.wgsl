// quat_to_euler: Euler angles by Bernardes & Viollet's direct method, with scipy's ranges and
// gimbal-lock rule (third angle 0, the first carries the rest), as the CPU's `quat_to_euler_row`.
// Rows are (first, middle, third, locked ? 1 : 0); status.count receives the locked rows.
// params.flags: bits 0–1, 2–3, 4–5 the axes, bit 6 intrinsic; params.s0 = 1 or 180/π;
// params.s1 = the gimbal-lock half-width (rad).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

// (x + π) mod 2π − π, with the floored modulo scipy uses.
fn wrap_pi(x: f32) -> f32 {
    let y = x + PI;
    return y - 2.0 * PI * floor(y / (2.0 * PI)) - PI;
}

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let stride = nwg.x * WG;
    let f = params.flags;
    let extrinsic = (f & 64u) == 0u;
    let a0 = f & 3u;
    let a1 = (f >> 2u) & 3u;
    let a2 = (f >> 4u) & 3u;
    let i = select(a2, a0, extrinsic);
    let j = a1;
    var k = select(a0, a2, extrinsic);
    let symmetric = i == k;
    if symmetric {
        k = 3u - i - j;
    }
    let si = i32(i);
    let sj = i32(j);
    let sk = i32(k);
    let sign = f32((si - sj) * (sj - sk) * (sk - si) / 2);
    let s = select(sign, 1.0, symmetric);
    for (var row = gid.x; row < params.n; row += stride) {
        let q = quats[row];
        var a: f32;
        var b: f32;
        var c: f32;
        var d: f32;
        if symmetric {
            a = q.w; b = q[i]; c = q[j]; d = q[k] * sign;
        } else {
            a = q.w - q[j]; b = q[i] + q[k] * sign; c = q[j] + q.w; d = q[k] * sign - q[i];
        }
        var middle = 2.0 * atan2(sqrt(c * c + d * d), sqrt(a * a + b * b));
        let half_sum = atan2(b, a);
        let half_diff = atan2(d, c);
        let near_zero = abs(middle) <= params.s1;
        let near_pi = abs(middle - PI) <= params.s1;
        let locked = near_zero || near_pi;
        var first: f32;
        var third: f32;
        if !locked {
            if extrinsic {
                first = half_sum - half_diff;
                third = (half_sum + half_diff) * s;
            } else {
                first = (half_sum + half_diff) * s;
                third = half_sum - half_diff;
            }
        } else {
            var carried: f32;
            if near_zero {
                carried = 2.0 * half_sum;
            } else if extrinsic {
                carried = -2.0 * half_diff;
            } else {
                carried = 2.0 * half_diff;
            }
            first = select(carried * s, carried, extrinsic);
            third = 0.0;
        }
        if !symmetric {
            middle = middle - PI / 2.0;
        }
        let r = vec3<f32>(wrap_pi(first), middle, wrap_pi(third)) * params.s0;
        out[row] = vec4<f32>(r, select(0.0, 1.0, locked));
        if locked {
            atomicAdd(&status.count, 1u);
        }
        if !(norm_ok(norm2(q)) && finite3(r)) {
            flag_bad(row);
        }
    }
}
