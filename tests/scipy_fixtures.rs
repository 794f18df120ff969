//! The CPU engine against scipy 1.17.1 (fixtures made by `tests/data/make_scipy_fixtures.py`):
//! Euler angles in all 24 sequences with scipy's ranges and gimbal-lock rule, rotation vectors,
//! and the projection of non-orthogonal matrices.

mod common;

use common::assert_quat_close;
use glam::{DMat3, DQuat, DVec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, EulerSeq};
use std::f64::consts::PI;

fn rows(name: &str) -> Vec<(String, Vec<f64>)> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .map(|line| {
            let mut fields = line.split(',');
            let first = fields.next().unwrap().to_string();
            let mut nums: Vec<f64> = fields.map(|x| x.parse().unwrap()).collect();
            match first.parse::<f64>() {
                Ok(x) => {
                    nums.insert(0, x);
                    (String::new(), nums)
                }
                Err(_) => (first, nums),
            }
        })
        .collect()
}

/// Difference of two angles, where −π and π are the same angle.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    d.min((d - 2.0 * PI).abs())
}

#[test]
fn euler_angles_match_scipy_in_all_24_sequences_including_gimbal_lock() {
    let data = rows("scipy_euler_from_quat.csv");
    assert!(data.len() > 1000);
    let mut locked_rows = 0;
    for (seq_name, v) in &data {
        let seq: EulerSeq = seq_name.parse().unwrap();
        let q = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
        let want = [v[4], v[5], v[6]];
        let want_locked = v[7] == 1.0;
        let mut out = [DVec3::ZERO];
        let mut locked = [false];
        let count =
            c64::quat_to_euler(&[q], seq, AngleUnit::Radians, &mut out, Some(&mut locked)).unwrap();
        assert_eq!(locked[0], want_locked, "{seq} {q}: gimbal flag");
        assert_eq!(count, want_locked as usize);
        let got = out[0].to_array();
        for k in 0..3 {
            // Exact ±π ties may land on either side; the middle angle is never wrapped.
            let d = if k == 1 {
                (got[k] - want[k]).abs().min(angle_diff(got[k], want[k]))
            } else {
                angle_diff(got[k], want[k])
            };
            assert!(
                d < 1e-12,
                "{seq} {q}: angle {k} is {} but scipy gives {} (all: {got:?} vs {want:?})",
                got[k],
                want[k]
            );
        }
        if want_locked {
            locked_rows += 1;
            assert_eq!(got[2], 0.0, "{seq}: at gimbal lock the third angle is 0");
        }
        // Ranges: first and third in [−π, π]; middle in [−π/2, π/2] or [0, π].
        assert!(got[0].abs() <= PI && got[2].abs() <= PI);
        if seq.is_proper_euler() {
            assert!(
                (0.0..=PI).contains(&got[1]),
                "{seq}: middle {} outside [0, π]",
                got[1]
            );
        } else {
            assert!(
                got[1].abs() <= PI / 2.0,
                "{seq}: middle {} outside [−π/2, π/2]",
                got[1]
            );
        }
        // f32: the same angles within f32 rounding, away from gimbal lock.
        if !want_locked
            && (got[1].abs() - PI / 2.0).abs() > 1e-2
            && got[1].abs() > 1e-2
            && (got[1] - PI).abs() > 1e-2
        {
            let mut out32 = [glam::Vec3::ZERO];
            c32::quat_to_euler(&[q.as_quat()], seq, AngleUnit::Radians, &mut out32, None).unwrap();
            for k in 0..3 {
                let d = angle_diff(out32[0][k] as f64, want[k]);
                assert!(d < 5e-5, "f32 {seq} {q}: angle {k} off by {d:e}");
            }
        }
    }
    assert!(
        locked_rows > 100,
        "the fixtures should exercise gimbal lock ({locked_rows} rows)"
    );
}

#[test]
fn euler_to_quat_matches_scipy_in_all_24_sequences() {
    for (seq_name, v) in rows("scipy_quat_from_euler.csv") {
        let seq: EulerSeq = seq_name.parse().unwrap();
        let mut out = [DQuat::IDENTITY];
        c64::euler_to_quat(
            &[DVec3::new(v[0], v[1], v[2])],
            seq,
            AngleUnit::Radians,
            &mut out,
        )
        .unwrap();
        assert_quat_close(
            out[0],
            DQuat::from_xyzw(v[3], v[4], v[5], v[6]),
            1e-15,
            &format!("{seq} {v:?}"),
        );
        let mut deg = [DQuat::IDENTITY];
        let degrees = DVec3::new(v[0], v[1], v[2]) * (180.0 / PI);
        c64::euler_to_quat(&[degrees], seq, AngleUnit::Degrees, &mut deg).unwrap();
        assert_quat_close(deg[0], out[0], 1e-15, "degrees");
    }
}

#[test]
fn rotation_vectors_match_scipy_including_tiny_and_half_turn_angles() {
    for (_, v) in rows("scipy_rotvec.csv") {
        let q = DQuat::from_xyzw(v[0], v[1], v[2], v[3]);
        let want = DVec3::new(v[4], v[5], v[6]);
        let mut out = [DVec3::ZERO];
        c64::quat_to_rotvec(&[q], AngleUnit::Radians, &mut out).unwrap();
        let err = (out[0] - want).abs().max_element();
        assert!(
            err <= 1e-15 * want.length().max(1.0) * 4.0,
            "{q}: {} vs scipy {want} ({err:e})",
            out[0]
        );
        // Back to a quaternion: the same rotation.
        let mut back = [DQuat::IDENTITY];
        c64::rotvec_to_quat(&[want], AngleUnit::Radians, &mut back).unwrap();
        assert_quat_close(back[0], q, 1e-15, "rotvec_to_quat");
    }
}

#[test]
fn non_orthogonal_matrices_are_projected_like_scipy() {
    let data = rows("scipy_matrix_projection.csv");
    let matrices: Vec<DMat3> = data
        .iter()
        .map(|(_, v)| {
            DMat3::from_cols_array(&[v[0], v[3], v[6], v[1], v[4], v[7], v[2], v[5], v[8]])
        })
        .collect();
    let mut out = vec![DQuat::IDENTITY; matrices.len()];
    let projected = c64::matrix_to_quat(&matrices, &mut out).unwrap();
    assert_eq!(
        projected,
        matrices.len(),
        "every fixture matrix is perturbed off SO(3)"
    );
    for ((_, v), got) in data.iter().zip(&out) {
        // scipy projects by SVD (U·Vᵀ), this engine by the polar Newton iteration: the same matrix.
        assert_quat_close(
            *got,
            DQuat::from_xyzw(v[9], v[10], v[11], v[12]),
            1e-12,
            "projection",
        );
    }
}
