//! The inverse, sign, angle, broadcasting and transform kernels (inverse, canonical, angle, relative and compose with broadcasting,
//! rotate_vector, transform, transform_all) against scipy 1.17.1's fixtures and the f64 CPU
//! engine, at every edge size, with broadcasting on either side and their errors.
//! Bound: f32 2e-6 relative to the size of the value (at least 1), as on the CPU.

#[path = "../common_ops/mod.rs"]
mod common_ops;

use crate::common::{gaussian_dvec3s, uniform_dquats};
use crate::{devices, each_gpu, f32q, f32v, poison_quat, poison_vec3};
use common_ops::*;
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::cpu::f64 as c64;
use quatflux::{AngleUnit, Error, Frame};

/// Rotations, translations, points and the case's name.
type PoseCase<'a> = (&'a [DQuat], &'a [DVec3], &'a [DVec3], &'a str);

fn wide_q(q: &[Quat]) -> Vec<DQuat> {
    q.iter().map(|q| q.as_dquat()).collect()
}

fn wide_v(v: &[Vec3]) -> Vec<DVec3> {
    v.iter().map(|v| v.as_dvec3()).collect()
}

fn wide_f(a: &[f32]) -> Vec<f64> {
    a.iter().map(|&a| a as f64).collect()
}

#[test]
fn issue13_kernels_match_scipy() {
    for d in devices() {
        let gpu = &d.small;
        let name = gpu.adapter().to_string();
        let t = Table::read("scipy_ops_quats.csv");
        let q = f32q(&quats(&t, "q"));
        let n = q.len();
        let mut out = poison_quat(n);
        gpu.inverse(&q, &mut out).unwrap();
        check_quats(
            &wide_q(&out),
            &quats(&t, "i"),
            F32_TOL,
            false,
            &format!("{name} inverse"),
        );
        let mut out = poison_quat(n);
        gpu.canonical(&q, &mut out).unwrap();
        check_quats(
            &wide_q(&out),
            &quats(&t, "c"),
            F32_TOL,
            false,
            &format!("{name} canonical"),
        );
        let mut angles = vec![f32::NAN; n];
        gpu.magnitude(&q, AngleUnit::Radians, &mut angles).unwrap();
        check_angles(
            &wide_f(&angles),
            &t.scalars("angle"),
            F32_TOL,
            &format!("{name} magnitude"),
        );

        let t = Table::read("scipy_ops_pairs.csv");
        let (a, b, v) = (
            f32q(&quats(&t, "a")),
            f32q(&quats(&t, "b")),
            f32v(&vecs(&t, "v")),
        );
        let n = a.len();
        for (frame, col) in [(Frame::Body, "rb"), (Frame::World, "rw")] {
            let mut out = poison_quat(n);
            gpu.relative(&a, &b, frame, &mut out).unwrap();
            check_quats(
                &wide_q(&out),
                &quats(&t, col),
                F32_TOL,
                true,
                &format!("{name} relative {frame:?}"),
            );
        }
        let mut angles = vec![f32::NAN; n];
        gpu.angle_between(&a, &b, AngleUnit::Radians, &mut angles)
            .unwrap();
        check_angles(
            &wide_f(&angles),
            &t.scalars("angle"),
            F32_TOL,
            &format!("{name} angle_between"),
        );
        let mut out = poison_quat(n);
        gpu.compose(&a, &b, &mut out).unwrap();
        let unit: Vec<DQuat> = wide_q(&out).iter().map(|q| q.normalize()).collect();
        check_quats(
            &unit,
            &quats(&t, "p"),
            F32_TOL,
            true,
            &format!("{name} compose"),
        );
        let mut rotated = poison_vec3(n);
        gpu.rotate(&a, &v, &mut rotated).unwrap();
        check_vecs(
            &wide_v(&rotated),
            &vecs(&t, "o"),
            F32_TOL,
            &format!("{name} rotate"),
        );

        let t = Table::read("scipy_ops_one_vector.csv");
        let q = f32q(&quats(&t, "q"));
        let one = Vec3::new(0.3, -1.2, 2.5);
        let mut out = poison_vec3(q.len());
        gpu.rotate(&q, &[one], &mut out).unwrap();
        check_vecs(
            &wide_v(&out),
            &vecs(&t, "o"),
            F32_TOL,
            &format!("{name} rotate, one vector"),
        );
        let mut out = poison_vec3(q.len());
        gpu.rotate_vector_inverse(&q, one, &mut out).unwrap();
        check_vecs(
            &wide_v(&out),
            &vecs(&t, "i"),
            F32_TOL,
            &format!("{name} rotate_vector_inverse"),
        );

        let t = Table::read("scipy_ops_poses.csv");
        let (q1, t1, p) = (
            f32q(&quats(&t, "q1")),
            f32v(&vecs(&t, "t1")),
            f32v(&vecs(&t, "p")),
        );
        let mut out = poison_vec3(p.len());
        gpu.transform(&q1, &t1, &p, &mut out).unwrap();
        check_vecs(
            &wide_v(&out),
            &vecs(&t, "a"),
            F32_TOL,
            &format!("{name} transform"),
        );
        let mut out = poison_vec3(p.len());
        gpu.transform_inverse(&q1, &t1, &p, &mut out).unwrap();
        check_vecs(
            &wide_v(&out),
            &vecs(&t, "b"),
            F32_TOL,
            &format!("{name} transform_inverse"),
        );
        // One pose for every point (transform_all).
        let one = Table::read("scipy_ops_one_pose.csv");
        let pose: Vec<f32> = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/data/scipy_ops_one_pose.txt"
        ))
        .unwrap()
        .trim()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
        let pq = [Quat::from_xyzw(pose[0], pose[1], pose[2], pose[3])];
        let pt = [Vec3::new(pose[4], pose[5], pose[6])];
        let pts = f32v(&vecs(&one, "p"));
        let mut out = poison_vec3(pts.len());
        gpu.transform(&pq, &pt, &pts, &mut out).unwrap();
        check_vecs(
            &wide_v(&out),
            &vecs(&one, "a"),
            F32_TOL,
            &format!("{name} transform, one pose"),
        );
        let mut out = poison_vec3(pts.len());
        gpu.transform_inverse(&pq, &pt, &pts, &mut out).unwrap();
        check_vecs(
            &wide_v(&out),
            &vecs(&one, "b"),
            F32_TOL,
            &format!("{name} transform_inverse, one pose"),
        );
    }
}

#[test]
fn issue13_kernels_broadcast_at_every_edge_size() {
    each_gpu(|gpu, n| {
        let name = gpu.adapter().to_string();
        let a = uniform_dquats(n as u64 + 1, n);
        let b = uniform_dquats(n as u64 + 2, n);
        let one = uniform_dquats(3, 1);
        let v = gaussian_dvec3s(n as u64 + 4, n);
        let shapes: [(&[DQuat], &[DQuat], &str); 3] = [
            (&a, &b, "each"),
            (&one, &b, "one left"),
            (&a, &one, "one right"),
        ];
        for (l, r, shape) in shapes {
            for frame in [Frame::Body, Frame::World] {
                let mut want = vec![DQuat::IDENTITY; n];
                c64::relative(l, r, frame, &mut want).unwrap();
                let mut got = poison_quat(n);
                gpu.relative(&f32q(l), &f32q(r), frame, &mut got).unwrap();
                check_quats(
                    &wide_q(&got),
                    &want,
                    F32_TOL,
                    true,
                    &format!("{name} relative {shape} {frame:?} n={n}"),
                );
            }
            let mut want = vec![DQuat::IDENTITY; n];
            c64::compose(l, r, &mut want).unwrap();
            let mut got = poison_quat(n);
            gpu.compose(&f32q(l), &f32q(r), &mut got).unwrap();
            check_quats(
                &wide_q(&got),
                &want,
                F32_TOL,
                true,
                &format!("{name} compose {shape} n={n}"),
            );
            let mut want = vec![0.0; n];
            c64::angle_between(l, r, AngleUnit::Degrees, &mut want).unwrap();
            let mut got = vec![f32::NAN; n];
            gpu.angle_between(&f32q(l), &f32q(r), AngleUnit::Degrees, &mut got)
                .unwrap();
            check_angles(
                &wide_f(&got),
                &want,
                F32_TOL * 180.0,
                &format!("{name} angle_between {shape} n={n}"),
            );
        }
        let tr = gaussian_dvec3s(n as u64 + 5, n);
        let p1 = [DVec3::new(1.5, -2.0, 0.25)];
        let tone = [DVec3::new(-3.0, 0.5, 2.0)];
        let poses: [PoseCase; 3] = [
            (&a, &tr, &v, "each"),
            (&one, &tone, &v, "one pose"),
            (&a, &tr, &p1, "one point"),
        ];
        for (q, t, p, shape) in poses {
            for inverse in [false, true] {
                let mut want = vec![DVec3::ZERO; n];
                let mut got = poison_vec3(n);
                if inverse {
                    c64::transform_inverse(q, t, p, &mut want).unwrap();
                    gpu.transform_inverse(&f32q(q), &f32v(t), &f32v(p), &mut got)
                        .unwrap();
                } else {
                    c64::transform(q, t, p, &mut want).unwrap();
                    gpu.transform(&f32q(q), &f32v(t), &f32v(p), &mut got)
                        .unwrap();
                }
                check_vecs(
                    &wide_v(&got),
                    &want,
                    F32_TOL,
                    &format!("{name} transform {shape} inverse={inverse} n={n}"),
                );
            }
        }
        let mut want = vec![DVec3::ZERO; n];
        c64::rotate_vector(&a, p1[0], &mut want).unwrap();
        let mut got = poison_vec3(n);
        gpu.rotate_vector(&f32q(&a), p1[0].as_vec3(), &mut got)
            .unwrap();
        check_vecs(
            &wide_v(&got),
            &want,
            F32_TOL,
            &format!("{name} rotate_vector n={n}"),
        );
        let mut want = vec![DQuat::IDENTITY; n];
        let mut got = poison_quat(n);
        let scaled: Vec<DQuat> = a.iter().map(|q| *q * -2.5).collect();
        c64::canonical(&scaled, &mut want).unwrap();
        gpu.canonical(&f32q(&scaled), &mut got).unwrap();
        check_quats(
            &wide_q(&got),
            &want,
            F32_TOL,
            false,
            &format!("{name} canonical n={n}"),
        );
        c64::inverse(&scaled, &mut want).unwrap();
        gpu.inverse(&f32q(&scaled), &mut got).unwrap();
        check_quats(
            &wide_q(&got),
            &want,
            F32_TOL,
            false,
            &format!("{name} inverse n={n}"),
        );
    });
}

#[test]
fn issue13_kernels_name_the_first_bad_row_as_the_cpu_does() {
    for d in devices() {
        let gpu = &d.small;
        let n = 2500;
        let mut q = f32q(&uniform_dquats(8, n));
        q[1700] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        q[2100] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        let one = [Quat::IDENTITY];
        let mut out = poison_quat(n);
        assert_eq!(
            gpu.inverse(&q, &mut out),
            Err(Error::ZeroNorm {
                field: "quats",
                row: 1700
            })
        );
        assert_eq!(
            gpu.relative(&one, &q, Frame::Body, &mut out),
            Err(Error::ZeroNorm {
                field: "to",
                row: 1700
            })
        );
        assert_eq!(
            gpu.relative(&q, &one, Frame::World, &mut out),
            Err(Error::ZeroNorm {
                field: "from",
                row: 1700
            })
        );
        assert_eq!(
            gpu.compose(&q[1700..1701], &q, &mut out),
            Err(Error::ZeroNorm {
                field: "left",
                row: 0
            })
        );
        let mut angles = vec![0.0; n];
        assert_eq!(
            gpu.angle_between(&q, &one, AngleUnit::Radians, &mut angles),
            Err(Error::ZeroNorm {
                field: "left",
                row: 1700
            })
        );
        let mut v = poison_vec3(n);
        let t = vec![Vec3::ZERO; n];
        assert_eq!(
            gpu.transform(&q, &t, &[Vec3::X], &mut v),
            Err(Error::ZeroNorm {
                field: "quats",
                row: 1700
            })
        );
        assert_eq!(
            gpu.rotate(&q, &[Vec3::X], &mut v),
            Err(Error::ZeroNorm {
                field: "quats",
                row: 1700
            })
        );
        let mut p = vec![Vec3::X; n];
        p[900] = Vec3::new(f32::INFINITY, 0.0, 0.0);
        assert_eq!(
            gpu.transform(&one, &[Vec3::ZERO], &p, &mut v),
            Err(Error::NonFinite {
                field: "points",
                row: 900
            })
        );
        assert!(matches!(
            gpu.relative(&q, &q[..5], Frame::Body, &mut out),
            Err(Error::LengthMismatch { .. })
        ));
    }
}
