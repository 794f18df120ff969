//! The inverse, relative, angle, sign, broadcasting, transform and random operations on the CPU engine, f64 and f32, against scipy 1.17.1 (fixtures made by
//! `tests/data/make_scipy_ops_fixtures.py`): inverse, canonical sign, magnitude, relative
//! rotations, angles between orientations, broadcasting, rigid transforms; then the edges
//! (empty and one-row inputs, antipodal pairs, 180° turns) and the properties without a scipy
//! twin (continuous signs).
//!
//! Bounds: f64 1e-12 and f32 2e-6, relative to the size of the value (at least 1).

mod common_ops;

use common_ops::*;
use glam::{DQuat, DVec3};
use quatflux::{AngleUnit, Error, Frame};

/// The body of a test, once per precision: `$m` the engine module, `$tol` its bound, `$q` /
/// `$v` the conversions from f64 inputs, `$dq` / `$dv` back to f64.
macro_rules! both_precisions {
    ($name:ident, |$m:ident, $tol:ident, $q:ident, $v:ident, $dq:ident, $dv:ident, $df:ident| $body:block) => {
        mod $name {
            use super::*;
            #[test]
            fn f64() {
                use quatflux::cpu::f64 as $m;
                let $tol = F64_TOL;
                let $q = |x: &[DQuat]| x.to_vec();
                let $v = |x: &[DVec3]| x.to_vec();
                let $dq = |x: &[$m::Quat]| x.to_vec();
                let $dv = |x: &[$m::Vec3]| x.to_vec();
                let $df = |x: &[$m::Real]| x.to_vec();
                $body
            }
            #[test]
            fn f32() {
                use quatflux::cpu::f32 as $m;
                let $tol = F32_TOL;
                let $q = |x: &[DQuat]| x.iter().map(|q| q.as_quat()).collect::<Vec<_>>();
                let $v = |x: &[DVec3]| x.iter().map(|v| v.as_vec3()).collect::<Vec<_>>();
                let $dq = |x: &[$m::Quat]| x.iter().map(|q| q.as_dquat()).collect::<Vec<_>>();
                let $dv = |x: &[$m::Vec3]| x.iter().map(|v| v.as_dvec3()).collect::<Vec<_>>();
                let $df = |x: &[$m::Real]| x.iter().map(|&a| a as f64).collect::<Vec<_>>();
                $body
            }
        }
    };
}

both_precisions!(
    inverse_canonical_and_magnitude_match_scipy,
    |m, tol, q, v, dq, dv, df| {
        let _ = (&v, &dv);
        let t = Table::read("scipy_ops_quats.csv");
        let input = q(&quats(&t, "q"));
        let n = input.len();
        let mut out = vec![m::Quat::IDENTITY; n];
        m::inverse(&input, &mut out).unwrap();
        check_quats(&dq(&out), &quats(&t, "i"), tol, false, "inverse");
        m::canonical(&input, &mut out).unwrap();
        // The sign is part of the result: compared exactly, not up to sign.
        check_quats(&dq(&out), &quats(&t, "c"), tol, false, "canonical");
        let mut angles = vec![0.0; n];
        m::magnitude(&input, AngleUnit::Radians, &mut angles).unwrap();
        check_angles(&df(&angles), &t.scalars("angle"), tol, "magnitude");
        m::magnitude(&input, AngleUnit::Degrees, &mut angles).unwrap();
        let degrees: Vec<f64> = t.scalars("angle").iter().map(|a| a.to_degrees()).collect();
        check_angles(&df(&angles), &degrees, tol * 180.0, "magnitude in degrees");
    }
);

both_precisions!(
    relative_angles_products_and_rotation_match_scipy,
    |m, tol, q, v, dq, dv, df| {
        let t = Table::read("scipy_ops_pairs.csv");
        let (a, b, vs) = (q(&quats(&t, "a")), q(&quats(&t, "b")), v(&vecs(&t, "v")));
        let n = a.len();
        let mut out = vec![m::Quat::IDENTITY; n];
        m::relative(&a, &b, Frame::Body, &mut out).unwrap();
        check_quats(&dq(&out), &quats(&t, "rb"), tol, true, "relative body");
        m::relative(&a, &b, Frame::World, &mut out).unwrap();
        check_quats(&dq(&out), &quats(&t, "rw"), tol, true, "relative world");
        let mut angles = vec![0.0; n];
        m::angle_between(&a, &b, AngleUnit::Radians, &mut angles).unwrap();
        check_angles(&df(&angles), &t.scalars("angle"), tol, "angle_between");
        // The edge rows: antipodal pairs are 0 apart, a half turn from the identity π.
        let got = df(&angles);
        assert!(
            got[0] <= tol && got[2] <= tol,
            "antipodal: {} {}",
            got[0],
            got[2]
        );
        assert!(
            (got[4] - std::f64::consts::PI).abs() <= tol * 4.0,
            "half turn: {}",
            got[4]
        );
        // compose is the raw product: scipy's, once normalized.
        m::compose(&a, &b, &mut out).unwrap();
        let unit: Vec<DQuat> = dq(&out).iter().map(|x| x.normalize()).collect();
        check_quats(&unit, &quats(&t, "p"), tol, true, "compose");
        let mut rotated = vec![m::Vec3::ZERO; n];
        m::rotate(&a, &vs, &mut rotated).unwrap();
        check_vecs(&dv(&rotated), &vecs(&t, "o"), tol, "rotate");
    }
);

both_precisions!(
    one_row_stands_for_every_row_of_the_other,
    |m, tol, q, v, dq, dv, df| {
        let _ = &df;
        let t = Table::read("scipy_ops_one_vector.csv");
        let qs = q(&quats(&t, "q"));
        let n = qs.len();
        let one = v(&[DVec3::new(0.3, -1.2, 2.5)]);
        let mut out = vec![m::Vec3::ZERO; n];
        m::rotate(&qs, &one, &mut out).unwrap();
        check_vecs(&dv(&out), &vecs(&t, "o"), tol, "rotate, one vector");
        m::rotate_vector(&qs, one[0], &mut out).unwrap();
        check_vecs(&dv(&out), &vecs(&t, "o"), tol, "rotate_vector");
        m::rotate_vector_inverse(&qs, one[0], &mut out).unwrap();
        check_vecs(&dv(&out), &vecs(&t, "i"), tol, "rotate_vector_inverse");
        // Broadcasting is the per-row operation on the one row repeated, bit for bit.
        let many = vec![one[0]; n];
        let mut each = vec![m::Vec3::ZERO; n];
        m::rotate_each(&qs, &many, &mut each).unwrap();
        m::rotate(&qs, &one, &mut out).unwrap();
        assert_eq!(
            out, each,
            "rotate with one vector = rotate_each on it repeated"
        );
        let lone = vec![qs[5]; n];
        let mut want = vec![m::Quat::IDENTITY; n];
        let mut got = vec![m::Quat::IDENTITY; n];
        for frame in [Frame::Body, Frame::World] {
            m::relative(&lone, &qs, frame, &mut want).unwrap();
            m::relative(&qs[5..6], &qs, frame, &mut got).unwrap();
            assert_eq!(got, want, "relative, one from, {frame:?}");
            m::relative(&qs, &lone, frame, &mut want).unwrap();
            m::relative(&qs, &qs[5..6], frame, &mut got).unwrap();
            assert_eq!(got, want, "relative, one to, {frame:?}");
        }
        m::compose(&lone, &qs, &mut want).unwrap();
        m::compose(&qs[5..6], &qs, &mut got).unwrap();
        assert_eq!(got, want, "compose, one left");
        m::compose_each(&qs, &lone, &mut want).unwrap();
        m::compose(&qs, &qs[5..6], &mut got).unwrap();
        assert_eq!(got, want, "compose, one right = compose_each");
        let (mut wa, mut ga) = (vec![0.0; n], vec![0.0; n]);
        m::angle_between(&lone, &qs, AngleUnit::Radians, &mut wa).unwrap();
        m::angle_between(&qs[5..6], &qs, AngleUnit::Radians, &mut ga).unwrap();
        assert_eq!(ga, wa, "angle_between, one left");
        assert_eq!(ga[5], 0.0, "an orientation is 0 from itself");
        m::rotate_all(qs[3], &[one[0]; 7], &mut each[..7]).unwrap();
        m::rotate(&qs[3..4], &[one[0]; 7], &mut out[..7]).unwrap();
        assert_eq!(
            out[..7],
            each[..7],
            "rotate with one quaternion = rotate_all"
        );
        let _ = &dq;
    }
);

both_precisions!(rigid_transforms_match_scipy, |m, tol, q, v, dq, dv, df| {
    let _ = &df;
    let t = Table::read("scipy_ops_poses.csv");
    let (q1, t1, p) = (q(&quats(&t, "q1")), v(&vecs(&t, "t1")), v(&vecs(&t, "p")));
    let (q2, t2) = (q(&quats(&t, "q2")), v(&vecs(&t, "t2")));
    let n = q1.len();
    let mut out = vec![m::Vec3::ZERO; n];
    m::transform(&q1, &t1, &p, &mut out).unwrap();
    check_vecs(&dv(&out), &vecs(&t, "a"), tol, "transform");
    m::transform_inverse(&q1, &t1, &p, &mut out).unwrap();
    check_vecs(&dv(&out), &vecs(&t, "b"), tol, "transform_inverse");
    let (mut oq, mut ot) = (vec![m::Quat::IDENTITY; n], vec![m::Vec3::ZERO; n]);
    m::pose_compose(&q1, &t1, &q2, &t2, &mut oq, &mut ot).unwrap();
    check_quats(
        &dq(&oq),
        &quats(&t, "cq"),
        tol,
        true,
        "pose_compose rotation",
    );
    check_vecs(&dv(&ot), &vecs(&t, "ct"), tol, "pose_compose translation");
    m::pose_invert(&q1, &t1, &mut oq, &mut ot).unwrap();
    check_quats(
        &dq(&oq),
        &quats(&t, "iq"),
        tol,
        true,
        "pose_invert rotation",
    );
    check_vecs(&dv(&ot), &vecs(&t, "it"), tol, "pose_invert translation");
    // A chain of two is the composition, the first applied first.
    let mut pairs_q = Vec::new();
    let mut pairs_t = Vec::new();
    for i in 0..n {
        pairs_q.extend([q2[i], q1[i]]);
        pairs_t.extend([t2[i], t1[i]]);
    }
    let (mut cq, mut ct) = (vec![m::Quat::IDENTITY; n], vec![m::Vec3::ZERO; n]);
    m::pose_chain(&pairs_q, &pairs_t, 2, &mut cq, &mut ct).unwrap();
    check_quats(&dq(&cq), &quats(&t, "cq"), tol, true, "pose_chain rotation");
    check_vecs(&dv(&ct), &vecs(&t, "ct"), tol, "pose_chain translation");
    // One pose for every point.
    let one = Table::read("scipy_ops_one_pose.csv");
    let pose: Vec<f64> = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/scipy_ops_one_pose.txt"
    ))
    .unwrap()
    .trim()
    .split(',')
    .map(|x| x.parse().unwrap())
    .collect();
    let pq = q(&[DQuat::from_xyzw(pose[0], pose[1], pose[2], pose[3])]);
    let pt = v(&[DVec3::new(pose[4], pose[5], pose[6])]);
    let pts = v(&vecs(&one, "p"));
    m::transform(&pq, &pt, &pts, &mut out).unwrap();
    check_vecs(&dv(&out), &vecs(&one, "a"), tol, "transform, one pose");
    m::transform_inverse(&pq, &pt, &pts, &mut out).unwrap();
    check_vecs(
        &dv(&out),
        &vecs(&one, "b"),
        tol,
        "transform_inverse, one pose",
    );
    // One point for every pose: the per-row transform of it repeated.
    let mut want = vec![m::Vec3::ZERO; n];
    m::transform(&q1, &t1, &vec![p[0]; n], &mut want).unwrap();
    m::transform(&q1, &t1, &p[..1], &mut out).unwrap();
    assert_eq!(out, want, "transform, one point");
});

both_precisions!(
    edges_empty_one_row_and_errors,
    |m, tol, q, v, dq, dv, df| {
        let _ = (&tol, &q, &v, &dq, &dv, &df);
        let none: [m::Quat; 0] = [];
        let mut nothing: [m::Quat; 0] = [];
        m::inverse(&none, &mut nothing).unwrap();
        m::canonical(&none, &mut nothing).unwrap();
        m::continuous(&none, &mut nothing).unwrap();
        m::relative(&none, &none, Frame::Body, &mut nothing).unwrap();
        // One row against none: an empty broadcast.
        m::relative(&[m::Quat::IDENTITY], &none, Frame::Body, &mut nothing).unwrap();
        m::magnitude(&none, AngleUnit::Radians, &mut []).unwrap();
        m::transform(&none, &[], &[], &mut []).unwrap();
        m::random_rotations(1, 0, &mut nothing).unwrap();
        // One row: the identity's inverse, magnitude, and relative to itself.
        let id = [m::Quat::IDENTITY];
        let mut one = [m::Quat::from_xyzw(9.0, 9.0, 9.0, 9.0)];
        m::inverse(&id, &mut one).unwrap();
        assert_eq!(one, id);
        let mut angle = [7.0];
        m::magnitude(&id, AngleUnit::Radians, &mut angle).unwrap();
        assert_eq!(angle, [0.0]);
        let half = [m::Quat::from_xyzw(0.0, 0.0, -2.0, 0.0)];
        m::canonical(&half, &mut one).unwrap();
        assert_eq!(
            one,
            [m::Quat::from_xyzw(0.0, 0.0, 1.0, 0.0)],
            "w = 0: the first non-zero made positive"
        );
        m::magnitude(&half, AngleUnit::Degrees, &mut angle).unwrap();
        assert_eq!(angle, [180.0]);
        // Antipodal inputs: one canonical form, no angle between them.
        let a = [m::Quat::from_xyzw(0.1, -0.7, 0.2, -0.5)];
        let b = [-a[0] * 3.0];
        let (mut ca, mut cb) = ([m::Quat::IDENTITY], [m::Quat::IDENTITY]);
        m::canonical(&a, &mut ca).unwrap();
        m::canonical(&b, &mut cb).unwrap();
        assert!(
            (ca[0] - cb[0]).length() < 4.0 * m::Real::EPSILON,
            "{} {}",
            ca[0],
            cb[0]
        );
        assert!(ca[0].w > 0.0);
        m::angle_between(&a, &b, AngleUnit::Radians, &mut angle).unwrap();
        assert!(angle[0] < 1e-3 * m::Real::EPSILON.sqrt(), "{}", angle[0]);
        // Lengths that neither match nor broadcast, and bad rows named.
        let three = [m::Quat::IDENTITY; 3];
        let mut two = [m::Quat::IDENTITY; 2];
        assert!(matches!(
            m::relative(&three, &three[..2], Frame::Body, &mut two),
            Err(Error::LengthMismatch { .. })
        ));
        assert!(matches!(
            m::compose(&three, &three[..1], &mut two),
            Err(Error::LengthMismatch { .. })
        ));
        let mut bad = three;
        bad[2] = m::Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        let mut out3 = [m::Quat::IDENTITY; 3];
        assert_eq!(
            m::inverse(&bad, &mut out3),
            Err(Error::ZeroNorm {
                field: "quats",
                row: 2
            })
        );
        assert_eq!(
            m::relative(&three[..1], &bad, Frame::Body, &mut out3),
            Err(Error::ZeroNorm {
                field: "to",
                row: 2
            })
        );
        assert_eq!(
            m::relative(&bad[2..], &three, Frame::Body, &mut out3),
            Err(Error::ZeroNorm {
                field: "from",
                row: 0
            })
        );
        let mut v3 = [m::Vec3::ZERO; 3];
        let nan = [m::Vec3::new(0.0, m::Real::NAN, 0.0)];
        assert_eq!(
            m::transform(&three, &[m::Vec3::ZERO; 3], &nan, &mut v3),
            Err(Error::NonFinite {
                field: "points",
                row: 0
            })
        );
        assert_eq!(
            m::rotate(&three, &nan, &mut v3),
            Err(Error::NonFinite {
                field: "vectors",
                row: 0
            })
        );
        assert_eq!(
            m::rotate(&bad, &[m::Vec3::X; 3], &mut v3),
            Err(Error::ZeroNorm {
                field: "quats",
                row: 2
            })
        );
        assert_eq!(
            m::rotate(&bad[2..], &[m::Vec3::X; 3], &mut v3),
            Err(Error::ZeroNorm {
                field: "quats",
                row: 0
            })
        );
    }
);

both_precisions!(
    continuous_signs_follow_the_track,
    |m, tol, q, v, dq, dv, df| {
        let _ = (&tol, &v, &dv, &df);
        // A slowly turning track with random signs, across several parallel chunks (16,384 rows).
        let n = 40_000;
        let mut state = 7u64;
        let track: Vec<DQuat> = (0..n)
            .map(|i| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let sign = if state >> 63 == 1 { -1.0 } else { 1.0 };
                DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 2.0).normalize(), i as f64 * 1e-3)
                    * (sign * 1.5)
            })
            .collect();
        let input = q(&track);
        let mut out = vec![m::Quat::IDENTITY; n];
        m::continuous(&input, &mut out).unwrap();
        let got = dq(&out);
        assert!(
            (got[0] - track[0] / 1.5).length() < 1e-6,
            "row 0 keeps its sign"
        );
        for i in 0..n {
            let unit = track[i] / 1.5;
            let d = (got[i] - unit).length().min((got[i] + unit).length());
            assert!(d < 1e-6, "row {i}: ±the normalized input");
            if i > 0 {
                assert!(got[i - 1].dot(got[i]) >= 0.0, "rows {} and {i}", i - 1);
            }
        }
        // Continuity over the track: the angle turns smoothly, so every row is near the first's sign.
        assert!(
            got[n - 1].dot(DQuat::from_axis_angle(
                DVec3::new(1.0, 2.0, 2.0).normalize(),
                (n - 1) as f64 * 1e-3
            )) > 0.0
        );
    }
);
