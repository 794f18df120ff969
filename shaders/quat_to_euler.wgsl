// quat_to_euler: Euler angles by Bernardes & Viollet's direct method, with scipy's ranges and
// gimbal-lock rule (third angle 0, the first carries the rest), as the CPU's `quat_to_euler_row`,
// through trig.wgsl's atan2 kept in parts (octants and a remainder), so that the sums of angles
// and the wrap into [−π, π) round once.
// Rows are (first, middle, third, flag): flag 0, or 1 at gimbal lock, or 2 where the middle angle
// lies within LOCK_MARGIN of the lock threshold: this kernel's middle angle and the CPU engine's
// may then fall on different sides of it, so the host converts that row on the CPU (its lock flag
// and angles are then the CPU's). status.count receives the locked rows (flag 1), one atomicAdd
// per workgroup.
// params.flags: bits 0–1, 2–3, 4–5 the axes, bit 6 intrinsic; params.s0 = 1 or 180/π;
// params.s1 = the gimbal-lock half-width (rad).
// Dispatch: one thread per row, workgroups of 256, grid-stride loop. Bindings (0, 4 in common.wgsl):
//   1  quats  read        array<vec4<f32>>
//   2  (unused)
//   3  out    read_write  array<vec4<f32>>
@group(0) @binding(1) var<storage, read> quats: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> out: array<vec4<f32>>;

// This kernel's middle angle is within 7e-7 rad of the exact one for the f32 quaternion, the CPU
// engine's within 3e-7 (docs/gpu.md): 4e-6 leaves a factor 4 over their sum, fused or not.
const LOCK_MARGIN: f32 = 4e-6;

// An angle n·π/4 + t (n an exact integer, |t| ≤ π/4) wrapped into [−π, π), rounded once.
fn wrap_parts(n: f32, t: f32) -> f32 {
    var m = n - 8.0 * floor((n + 4.0) * 0.125); // exact: [−4, 3]
    if m == -4.0 && t < 0.0 {
        m = 4.0;
    }
    if m == 3.0 && t >= QUARTER_PI_HI {
        m = -5.0;
    }
    return from_parts(vec2<f32>(m, t));
}

@compute @workgroup_size(256)
fn main(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(num_workgroups) nwg: vec3<u32>,
) {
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
    var locked_rows = 0u;
    for (var round = 0u; round < grid_rounds(params.n, stride); round++) {
        let row = gid.x + round * stride;
        if row < params.n {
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
            let half_middle = atan2_parts(sqrt_c(c * c + d * d), sqrt_c(a * a + b * b));
            let hs = atan2_parts(b, a);
            let hd = atan2_parts(d, c);
            let middle = from_parts(2.0 * half_middle);
            let near_zero = abs(middle) <= params.s1;
            let near_pi = abs(middle - PI) <= params.s1;
            let locked = near_zero || near_pi;
            let undecided = abs(abs(middle) - params.s1) <= LOCK_MARGIN
                || abs(abs(middle - PI) - params.s1) <= LOCK_MARGIN;
            var first: f32;
            var third: f32;
            if !locked {
                let sum = hs + hd;
                let diff = hs - hd;
                if extrinsic {
                    first = wrap_parts(diff.x, diff.y);
                    third = wrap_parts(sum.x * s, sum.y * s);
                } else {
                    first = wrap_parts(sum.x * s, sum.y * s);
                    third = wrap_parts(diff.x, diff.y);
                }
            } else {
                var carried: vec2<f32>;
                if near_zero {
                    carried = 2.0 * hs;
                } else if extrinsic {
                    carried = -2.0 * hd;
                } else {
                    carried = 2.0 * hd;
                }
                carried = select(carried * s, carried, extrinsic);
                first = wrap_parts(carried.x, carried.y);
                third = 0.0;
            }
            // Tait–Bryan: the middle angle less π/2 (two octants), still rounded once.
            let shifted = select(from_parts(2.0 * half_middle - vec2<f32>(2.0, 0.0)), middle, symmetric);
            let r = vec3<f32>(first, shifted, third) * params.s0;
            let flag = select(select(0.0, 1.0, locked), 2.0, undecided);
            out[row] = vec4<f32>(r, flag);
            if locked && !undecided {
                locked_rows += 1u;
            }
            if !(norm_ok(norm2(q)) && finite3(r)) {
                flag_bad(row);
            }
        }
    }
    let group_locked = workgroup_sum(lid, locked_rows);
    if lid == 0u && group_locked > 0u {
        atomicAdd(&status.count, group_locked);
    }
}
