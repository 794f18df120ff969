//! Precision on any driver: every conversion through the kernels' own trigonometry
//! (shaders/trig.wgsl) against the f64 conversion of the same f32 input, compared as rotations,
//! near gimbal lock too; the lock and orthogonality decisions the CPU engine's; rows whose |q|²
//! lies outside the range WGSL divides in given the CPU engine's answer or error; the counts and
//! maxima reduced per workgroup the same over many workgroups.

use crate::common::{angle_between, gaussian_dvec3s, rng, uniform_dquats};
use crate::{devices, f32q, poison_quat, poison_vec3, say};
use glam::{DQuat, DVec3, DVec4, Mat3, Quat, Vec3, Vec4};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::gpu::Gpu;
use quatflux::{AngleUnit, EulerSeq};
use rand::RngExt;

/// Bound (rad) on the rotation between a GPU conversion and the f64 conversion of the same f32
/// input, on any conformant driver: derived from WGSL's guarantees for + − × (correctly
/// rounded, fused or not) and trig.wgsl's functions, at most 1.8e-6 for the worst conversion
/// (a rotation vector of 2π to a quaternion); docs/gpu.md "Precision on any driver" gives each
/// sum. The builtins' kernels before trig.wgsl failed this test on Mesa already: they classed
/// rows at the lock threshold otherwise than the CPU engine.
const ROT_TOL: f64 = 2e-6;

/// The largest error seen, per conversion, to print beside the adapter's name.
struct Worst(Vec<(&'static str, f64)>);

impl Worst {
    fn check(
        &mut self,
        gpu: &Gpu,
        what: &'static str,
        row: usize,
        err: f64,
        detail: &dyn Fn() -> String,
    ) {
        assert!(
            err <= ROT_TOL,
            "{} {what} row {row}: {err:e} rad > {ROT_TOL:e} ({})",
            gpu.adapter(),
            detail()
        );
        match self.0.iter_mut().find(|(w, _)| *w == what) {
            Some((_, e)) => *e = e.max(err),
            None => self.0.push((what, err)),
        }
    }
}

fn wide(q: &[Quat]) -> Vec<DQuat> {
    q.iter().map(|q| q.as_dquat()).collect()
}

fn euler64(angles: DVec3, seq: EulerSeq) -> DQuat {
    let mut q = [DQuat::IDENTITY];
    c64::euler_to_quat(&[angles], seq, AngleUnit::Radians, &mut q).unwrap();
    q[0]
}

/// The sign with which the third angle joins the first at gimbal lock (scipy's rule, as the
/// CPU engine's `quat_to_euler_row`): 1 for proper Euler, the axes' parity for Tait–Bryan.
fn lock_sign(seq: EulerSeq) -> f64 {
    if seq.is_proper_euler() {
        return 1.0;
    }
    let [a, b, c] = seq.axes().map(|x| x as i32);
    let (i, j, k) = if seq.is_intrinsic() {
        (c, b, a)
    } else {
        (a, b, c)
    };
    ((i - j) * (j - k) * (k - i) / 2) as f64
}

/// The f64 answer of the f32 engines' lock rule: the third angle folded into the first.
fn locked_reference(w: DVec3, seq: EulerSeq) -> DVec3 {
    let near_zero = if seq.is_proper_euler() {
        w.y < std::f64::consts::FRAC_PI_2
    } else {
        w.y < 0.0
    };
    let s = lock_sign(seq) * if near_zero { 1.0 } else { -1.0 };
    DVec3::new(w.x + s * w.z, w.y, 0.0)
}

/// Quaternions for `seq`: uniform ones, and ones whose middle angle is at, near and across the
/// lock threshold (the f32 engines' 1e-4 rad) at both singularities.
fn euler_inputs(seq: EulerSeq, seed: u64) -> Vec<Quat> {
    let mut q = f32q(&uniform_dquats(seed, 600));
    let mut r = rng(seed + 1);
    let (low, high) = if seq.is_proper_euler() {
        (0.0, std::f64::consts::PI)
    } else {
        (-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2)
    };
    for delta in [
        0.0, 1e-7, 1e-6, 1e-5, 5e-5, 9.5e-5, 9.9e-5, 1e-4, 1.01e-4, 1.05e-4, 2e-4, 1e-3, 1e-2,
    ] {
        for _ in 0..6 {
            let first = r.random_range(-3.1..3.1);
            let third = r.random_range(-3.1..3.1);
            for middle in [low + delta, high - delta] {
                q.push(euler64(DVec3::new(first, middle, third), seq).as_quat());
            }
        }
    }
    q
}

fn check_euler(gpu: &Gpu, seq: EulerSeq, worst: &mut Worst) {
    let q = euler_inputs(
        seq,
        seq.to_string().len() as u64 * 7 + seq.is_intrinsic() as u64,
    );
    let n = q.len();
    let mut got = poison_vec3(n);
    let mut locked = vec![false; n];
    let count = gpu
        .quat_to_euler(&q, seq, AngleUnit::Radians, &mut got, Some(&mut locked))
        .unwrap();
    // The lock decision is the CPU engine's on every row (the kernel leaves the undecided ones
    // to it).
    let mut cpu_locked = vec![false; n];
    let cpu_count = c32::quat_to_euler(
        &q,
        seq,
        AngleUnit::Radians,
        &mut vec![Vec3::ZERO; n],
        Some(&mut cpu_locked),
    )
    .unwrap();
    assert_eq!(locked, cpu_locked, "{} {seq}: lock flags", gpu.adapter());
    assert_eq!(count, cpu_count, "{} {seq}: locked rows", gpu.adapter());
    let mut want = vec![DVec3::ZERO; n];
    c64::quat_to_euler(&wide(&q), seq, AngleUnit::Radians, &mut want, None).unwrap();
    for i in 0..n {
        // Unlocked: the angles are the input's rotation; locked: the f64 angles with the same
        // rule applied (what is dropped at lock is the rule's, not the rounding's).
        let reference = if locked[i] {
            euler64(locked_reference(want[i], seq), seq)
        } else {
            q[i].as_dquat()
        };
        let err = angle_between(euler64(got[i].as_dvec3(), seq), reference);
        worst.check(gpu, "quat_to_euler", i, err, &|| {
            format!("{seq} {} -> {} (f64 {})", q[i], got[i], want[i])
        });
    }
    // And back: the GPU's angles, then angles anywhere in ±60 rad, in radians; in degrees,
    // within ±180° (beyond, the f32 factor π/180 alone is u·|angle| off).
    let mut r = rng(n as u64);
    let mut angles = got.clone();
    angles.extend((0..300).map(|_| {
        Vec3::new(
            r.random_range(-60.0..60.0),
            r.random_range(-60.0..60.0),
            r.random_range(-60.0..60.0),
        )
    }));
    for (unit, angles) in [
        (AngleUnit::Radians, angles),
        (
            AngleUnit::Degrees,
            (0..300)
                .map(|_| {
                    Vec3::new(
                        r.random_range(-180.0..180.0),
                        r.random_range(-180.0..180.0),
                        r.random_range(-180.0..180.0),
                    )
                })
                .collect(),
        ),
    ] {
        let mut back = poison_quat(angles.len());
        gpu.euler_to_quat(&angles, seq, unit, &mut back).unwrap();
        let mut want = vec![DQuat::IDENTITY; angles.len()];
        let wide_angles: Vec<DVec3> = angles.iter().map(|a| a.as_dvec3()).collect();
        c64::euler_to_quat(&wide_angles, seq, unit, &mut want).unwrap();
        for i in 0..angles.len() {
            let err = angle_between(back[i].as_dquat(), want[i]);
            worst.check(gpu, "euler_to_quat", i, err, &|| {
                format!("{seq} {unit:?} {}", angles[i])
            });
        }
    }
}

fn check_rotvec_and_axis_angle(gpu: &Gpu, worst: &mut Worst) {
    let mut q = f32q(&uniform_dquats(77, 3000));
    // Half turns, tiny and zero angles: where the rotation vector's formulas switch or wrap.
    for t in [
        0.0,
        1e-7,
        1e-5,
        9.9e-4,
        1e-3,
        1.01e-3,
        0.1,
        3.0,
        std::f64::consts::PI - 1e-5,
        std::f64::consts::PI,
    ] {
        let axis = DVec3::new(0.3, -0.5, 0.8).normalize();
        q.push(DQuat::from_axis_angle(axis, t).as_quat());
        q.push(DQuat::from_axis_angle(axis, -t).as_quat());
    }
    let n = q.len();
    let wq = wide(&q);
    for unit in [AngleUnit::Radians, AngleUnit::Degrees] {
        let mut rv = poison_vec3(n);
        gpu.quat_to_rotvec(&q, unit, &mut rv).unwrap();
        let rv64: Vec<DVec3> = rv.iter().map(|v| v.as_dvec3()).collect();
        let mut back = vec![DQuat::IDENTITY; n];
        c64::rotvec_to_quat(&rv64, unit, &mut back).unwrap();
        for i in 0..n {
            worst.check(
                gpu,
                "quat_to_rotvec",
                i,
                angle_between(back[i], wq[i]),
                &|| format!("{unit:?} {} -> {}", q[i], rv[i]),
            );
        }
        // And back: those vectors, vectors of every angle to 2π (to 180° in degrees) and tiny
        // ones. The f32 length of the vector is within 3u·|r| (u = 2^-24) and the f32 factor
        // π/180 scales it by 2u more, so the bound is derived for |r| ≤ 2π, or 180°.
        let mut vectors = rv.clone();
        let factor = if unit == AngleUnit::Degrees {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        let mut r = rng(8);
        vectors.extend(gaussian_dvec3s(5, 500).iter().map(|v| {
            let top = if unit == AngleUnit::Degrees {
                180.0
            } else {
                std::f64::consts::TAU
            };
            (v.normalize() * r.random_range(0.0..top)).as_vec3()
        }));
        vectors.extend(
            gaussian_dvec3s(6, 100)
                .iter()
                .map(|v| (*v * 1e-6 * factor).as_vec3()),
        );
        let mut got = poison_quat(vectors.len());
        gpu.rotvec_to_quat(&vectors, unit, &mut got).unwrap();
        let mut want = vec![DQuat::IDENTITY; vectors.len()];
        c64::rotvec_to_quat(
            &vectors.iter().map(|v| v.as_dvec3()).collect::<Vec<_>>(),
            unit,
            &mut want,
        )
        .unwrap();
        for i in 0..vectors.len() {
            worst.check(
                gpu,
                "rotvec_to_quat",
                i,
                angle_between(got[i].as_dquat(), want[i]),
                &|| format!("{unit:?} {}", vectors[i]),
            );
        }
        let mut aa = vec![Vec4::NAN; n];
        gpu.quat_to_axis_angle(&q, unit, &mut aa).unwrap();
        let aa64: Vec<DVec4> = aa.iter().map(|v| v.as_dvec4()).collect();
        let mut back = vec![DQuat::IDENTITY; n];
        c64::axis_angle_to_quat(&aa64, unit, &mut back).unwrap();
        for i in 0..n {
            worst.check(
                gpu,
                "quat_to_axis_angle",
                i,
                angle_between(back[i], wq[i]),
                &|| format!("{unit:?} {} -> {}", q[i], aa[i]),
            );
        }
        let mut rows = aa.clone();
        let mut r = rng(9);
        rows.extend(gaussian_dvec3s(7, 500).iter().map(|v| {
            // Any angle in radians (sincos reduces it exactly); within ±180° in degrees, where
            // the f32 factor π/180 adds 2u·|angle|.
            let angle = if unit == AngleUnit::Degrees {
                r.random_range(-180.0..180.0)
            } else {
                r.random_range(-20.0..20.0)
            };
            (*v * r.random_range(0.01..100.0))
                .as_vec3()
                .extend(angle as f32)
        }));
        let mut got = poison_quat(rows.len());
        gpu.axis_angle_to_quat(&rows, unit, &mut got).unwrap();
        let mut want = vec![DQuat::IDENTITY; rows.len()];
        c64::axis_angle_to_quat(
            &rows.iter().map(|v| v.as_dvec4()).collect::<Vec<_>>(),
            unit,
            &mut want,
        )
        .unwrap();
        for i in 0..rows.len() {
            worst.check(
                gpu,
                "axis_angle_to_quat",
                i,
                angle_between(got[i].as_dquat(), want[i]),
                &|| format!("{unit:?} {}", rows[i]),
            );
        }
    }
}

#[test]
fn every_conversion_is_within_2e_6_rad_of_f64_as_a_rotation() {
    for d in devices() {
        let mut worst = Worst(Vec::new());
        for seq in EulerSeq::all() {
            check_euler(&d.small, seq, &mut worst);
        }
        check_rotvec_and_axis_angle(&d.small, &mut worst);
        let list: Vec<String> = worst
            .0
            .iter()
            .map(|(w, e)| format!("{w} {e:.1e}"))
            .collect();
        say(&format!(
            "largest rotation error against f64 on {}: {}",
            d.full.adapter(),
            list.join(", ")
        ));
    }
}

#[test]
fn lock_and_orthogonality_decisions_are_the_cpu_engines_over_many_workgroups() {
    for d in devices() {
        let gpu = &d.full;
        // 200,000 rows (782 workgroups), a few hundred of them at or next to the lock threshold.
        let zyx: EulerSeq = "ZYX".parse().unwrap();
        let mut q = f32q(&uniform_dquats(41, 200_000));
        let mut r = rng(43);
        for k in (0..q.len()).step_by(641) {
            let offset = [0.0, 2e-6, -2e-6, 4e-6, -4e-6, 1e-5, -1e-5, 1e-4][k % 8];
            let pitch = std::f64::consts::FRAC_PI_2 - 1e-4 + offset;
            let pitch = if k % 3 == 0 { -pitch } else { pitch };
            q[k] = euler64(
                DVec3::new(r.random_range(-3.0..3.0), pitch, r.random_range(-3.0..3.0)),
                zyx,
            )
            .as_quat();
        }
        let n = q.len();
        let mut locked = vec![false; n];
        let mut got = poison_vec3(n);
        let count = gpu
            .quat_to_euler(&q, zyx, AngleUnit::Degrees, &mut got, Some(&mut locked))
            .unwrap();
        let mut cpu_locked = vec![false; n];
        let mut cpu_got = vec![Vec3::ZERO; n];
        let cpu_count = c32::quat_to_euler(
            &q,
            zyx,
            AngleUnit::Degrees,
            &mut cpu_got,
            Some(&mut cpu_locked),
        )
        .unwrap();
        assert!(cpu_count > 50, "the test must lock rows: {cpu_count}");
        assert_eq!(
            (count, &locked),
            (cpu_count, &cpu_locked),
            "{}",
            gpu.adapter()
        );
        for i in 0..n {
            if locked[i] {
                assert_eq!(got[i].z, 0.0, "{} row {i}", gpu.adapter());
            }
        }
        // normalize's largest correction, from the last workgroup's rows.
        let mut scaled = q.clone();
        scaled[n - 3] *= 1.75;
        scaled[1000] *= 1.5;
        let mut out = poison_quat(n);
        let worst = gpu.normalize(&scaled, &mut out).unwrap();
        let cpu_worst = c32::normalize(&scaled, &mut vec![Quat::IDENTITY; n]).unwrap();
        assert!(
            (worst - cpu_worst).abs() <= 2e-7 && (worst - 0.75).abs() <= 1e-6,
            "{} {worst} vs {cpu_worst}",
            gpu.adapter()
        );
        // Matrices whose mᵀm − I is at the CPU's tolerance (1e-5) and around it: the projected
        // rows and their count are the CPU's, over many workgroups.
        let mut m: Vec<Mat3> = q[..100_000]
            .iter()
            .map(|q| Mat3::from_quat(q.normalize()))
            .collect();
        for k in (0..m.len()).step_by(97) {
            // A column scaled by 1 + e moves one diagonal entry of mᵀm by 2e + e².
            let e = 0.5e-5 * (1.0 + [0.0, 0.02, -0.02, 0.1, -0.1, 0.3, -0.3][k % 7]);
            m[k].x_axis *= 1.0 + e as f32;
        }
        let mut out = poison_quat(m.len());
        let projected = gpu.matrix_to_quat(&m, &mut out).unwrap();
        let mut want = vec![Quat::IDENTITY; m.len()];
        assert_eq!(
            projected,
            c32::matrix_to_quat(&m, &mut want).unwrap(),
            "{}",
            gpu.adapter()
        );
        for k in (0..m.len()).step_by(97) {
            if c32::matrix_to_quat(&m[k..=k], &mut [Quat::IDENTITY]).unwrap() == 1 {
                assert_eq!(out[k], want[k], "{} projected row {k}", gpu.adapter());
            }
        }
    }
}

/// An operation on quaternions through the GPU or the CPU f32 engine: its outputs as floats.
type Both = fn(&Gpu, bool, &[Quat]) -> quatflux::Result<Vec<f32>>;

fn floats<T: bytemuck::Pod>(v: Vec<T>) -> Vec<f32> {
    bytemuck::cast_slice(&v).to_vec()
}

macro_rules! quat_op {
    ($name:literal, |$gpu:ident, $cpu:ident, $q:ident| $body:expr) => {
        ($name, (|$gpu: &Gpu, $cpu: bool, $q: &[Quat]| $body) as Both)
    };
}

const QUAT_OPS: &[(&str, Both)] = &[
    quat_op!("rotate_each", |g, cpu, q| {
        let v = vec![Vec3::new(1.0, -2.0, 0.5); q.len()];
        let mut out = poison_vec3(q.len());
        if cpu {
            c32::rotate_each(q, &v, &mut out)
        } else {
            g.rotate_each(q, &v, &mut out)
        }
        .map(|_| floats(out))
    }),
    quat_op!("rotate_each_inverse", |g, cpu, q| {
        let v = vec![Vec3::new(1.0, -2.0, 0.5); q.len()];
        let mut out = poison_vec3(q.len());
        if cpu {
            c32::rotate_each_inverse(q, &v, &mut out)
        } else {
            g.rotate_each_inverse(q, &v, &mut out)
        }
        .map(|_| floats(out))
    }),
    quat_op!("compose_each", |g, cpu, q| {
        let b = vec![Quat::from_rotation_y(0.7); q.len()];
        let mut out = poison_quat(q.len());
        if cpu {
            c32::compose_each(q, &b, &mut out)
        } else {
            g.compose_each(q, &b, &mut out)
        }
        .map(|_| floats(out))
    }),
    quat_op!("normalize", |g, cpu, q| {
        let mut out = poison_quat(q.len());
        if cpu {
            c32::normalize(q, &mut out)
        } else {
            g.normalize(q, &mut out)
        }
        .map(|_| floats(out))
    }),
    quat_op!("quat_to_matrix", |g, cpu, q| {
        let mut out = vec![Mat3::from_cols_array(&[f32::NAN; 9]); q.len()];
        if cpu {
            c32::quat_to_matrix(q, &mut out)
        } else {
            g.quat_to_matrix(q, &mut out)
        }
        .map(|_| floats(out))
    }),
    quat_op!("quat_to_rotvec", |g, cpu, q| {
        let mut out = poison_vec3(q.len());
        if cpu {
            c32::quat_to_rotvec(q, AngleUnit::Radians, &mut out)
        } else {
            g.quat_to_rotvec(q, AngleUnit::Radians, &mut out)
        }
        .map(|_| floats(out))
    }),
    quat_op!("quat_to_axis_angle", |g, cpu, q| {
        let mut out = vec![Vec4::NAN; q.len()];
        if cpu {
            c32::quat_to_axis_angle(q, AngleUnit::Radians, &mut out)
        } else {
            g.quat_to_axis_angle(q, AngleUnit::Radians, &mut out)
        }
        .map(|_| floats(out))
    }),
    quat_op!("quat_to_euler", |g, cpu, q| {
        let seq: EulerSeq = "xyz".parse().unwrap();
        let mut out = poison_vec3(q.len());
        if cpu {
            c32::quat_to_euler(q, seq, AngleUnit::Radians, &mut out, None)
        } else {
            g.quat_to_euler(q, seq, AngleUnit::Radians, &mut out, None)
        }
        .map(|_| floats(out))
    }),
    quat_op!("chain of 2", |g, cpu, q| {
        let mut out = poison_quat(q.len() / 2);
        if cpu {
            c32::chain(q, 2, &mut out)
        } else {
            g.chain(q, 2, &mut out)
        }
        .map(|_| floats(out))
    }),
];

#[test]
fn rows_with_huge_or_tiny_norms_get_the_cpu_engines_answer_or_error() {
    // |q| = 1e19 and 1.5e19: |q|² beyond 2^126, where WGSL's 2/|q|² may be 0 (Mesa's is exact,
    // so only the routing to the CPU shows here); 1.2e-19: |q|² just above f32's smallest
    // normal, which the CPU accepts; 5e-20: below it, the CPU's error.
    let unit = f32q(&uniform_dquats(99, 1200));
    for d in devices() {
        for gpu in [&d.small, &d.full] {
            for scale in [1e19f32, 1.5e19, 1.2e-19, 5e-20] {
                let mut q = unit.clone();
                q[1100] *= scale;
                q[601] *= scale;
                for (name, op) in QUAT_OPS {
                    let want = op(gpu, true, &q);
                    let got = op(gpu, false, &q);
                    match (&got, &want) {
                        (Ok(g), Ok(w)) => {
                            // Every one of these rows is flagged, and a flagged row the CPU finds
                            // fine runs the whole call on the CPU: its very bits (a row the GPU
                            // had kept would differ by rounding somewhere in 1,200).
                            for (i, (x, y)) in g.iter().zip(w).enumerate() {
                                assert!(
                                    x.to_bits() == y.to_bits(),
                                    "{} {name} |q|·{scale:e}: float {i}: {x} vs the CPU's {y}",
                                    gpu.adapter()
                                );
                            }
                        }
                        _ => assert_eq!(got, want, "{} {name} |q|·{scale:e}", gpu.adapter()),
                    }
                }
            }
        }
    }
}
