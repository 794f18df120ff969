//! Sizes at the chunk and scan-block boundaries, chains, empty inputs, the scan in place.

use crate::common::{angle_between, assert_quat_close, uniform_dquats};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::{AngleUnit, Frame};

#[test]
fn sizes_at_chunk_and_block_boundaries_agree_with_row_by_row() {
    for n in [
        0,
        1,
        3,
        4,
        5,
        255,
        256,
        257,
        16383,
        16384,
        16385,
        3 * 16384 + 17,
    ] {
        let q64 = uniform_dquats(n as u64, n);
        let q: Vec<Quat> = q64.iter().map(|q| q.as_quat()).collect();
        let v: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(i as f32, 1.0 - i as f32, 0.5))
            .collect();
        let mut out = vec![Vec3::NAN; n];
        c32::rotate_each(&q, &v, &mut out).unwrap();
        let mut inv = vec![Vec3::NAN; n];
        c32::rotate_each_inverse(&q, &out, &mut inv).unwrap();
        for i in 0..n {
            let want = q64[i] * v[i].as_dvec3();
            let scale = v[i].as_dvec3().length().max(1.0);
            assert!(
                (out[i].as_dvec3() - want).length() <= 2e-6 * scale,
                "n={n} row {i}"
            );
            assert!(
                (inv[i] - v[i]).length() as f64 <= 4e-6 * scale,
                "n={n} inverse row {i}"
            );
        }
        // prefix_product over the scan blocks and lanes equals the sequential loop.
        for frame in [Frame::Body, Frame::World] {
            let dq: Vec<DQuat> = q64
                .iter()
                .map(|q| DQuat::from_scaled_axis(q.xyz() * 0.05))
                .collect();
            let initial = DQuat::from_rotation_y(0.3);
            let mut fast = vec![DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 0.0); n];
            let mut slow = vec![DQuat::IDENTITY; n];
            c64::prefix_product(&dq, initial, frame, &mut fast).unwrap();
            c64::prefix_product_sequential(&dq, initial, frame, &mut slow).unwrap();
            for k in 0..n {
                assert!(
                    angle_between(fast[k], slow[k]) < 1e-11,
                    "n={n} {frame:?} row {k}"
                );
            }
        }
    }
}

#[test]
fn chain_rows_apply_their_first_element_first() {
    let q = uniform_dquats(5, 3 * 4);
    let mut out = vec![DQuat::IDENTITY; 4];
    c64::chain(&q, 3, &mut out).unwrap();
    for n in 0..4 {
        assert_quat_close(
            out[n],
            q[3 * n + 2] * q[3 * n + 1] * q[3 * n],
            1e-15,
            "chain",
        );
    }
    c64::chain(&q[..4], 1, &mut out).unwrap();
    assert_eq!(out, q[..4]);
}

#[test]
fn empty_inputs_are_fine() {
    let mut q: [DQuat; 0] = [];
    let mut v: [DVec3; 0] = [];
    c64::rotate_each(&[], &[], &mut v).unwrap();
    c64::rotate_all(DQuat::IDENTITY, &[], &mut v).unwrap();
    c64::compose_each(&[], &[], &mut q).unwrap();
    c64::chain(&[], 3, &mut q).unwrap();
    assert_eq!(c64::normalize(&[], &mut q).unwrap(), 0.0);
    c64::prefix_product(&[], DQuat::IDENTITY, Frame::Body, &mut q).unwrap();
    c64::gyro_to_delta(&[], 0.01, &mut q).unwrap();
    assert_eq!(c64::matrix_to_quat(&[], &mut q).unwrap(), 0);
    assert_eq!(
        c64::quat_to_euler(
            &[],
            "xyz".parse().unwrap(),
            AngleUnit::Radians,
            &mut v,
            None
        )
        .unwrap(),
        0
    );
}

#[test]
fn the_scan_in_place_is_the_scan_bit_for_bit() {
    use quatflux::cpu::f32 as c32;
    // Sizes across the 16,384-row scan block: empty, one, a lane ±1, a block ±1, several blocks.
    for n in [
        0usize,
        1,
        2047,
        2048,
        2049,
        16383,
        16384,
        16385,
        3 * 16384 + 5,
    ] {
        for frame in [quatflux::Frame::Body, quatflux::Frame::World] {
            let dq: Vec<glam::Quat> = (0..n)
                .map(|i| {
                    glam::Quat::from_scaled_axis(glam::Vec3::new(
                        0.01,
                        -0.02 * (i % 7) as f32,
                        0.005,
                    ))
                })
                .collect();
            let initial = glam::Quat::from_rotation_y(0.3);
            let mut out = vec![glam::Quat::NAN; n];
            c32::prefix_product(&dq, initial, frame, &mut out).unwrap();
            let mut inplace = dq.clone();
            c32::prefix_product_in_place(&mut inplace, initial, frame).unwrap();
            assert_eq!(inplace, out, "n = {n}, {frame:?}");
        }
    }
    let mut bad = vec![glam::Quat::IDENTITY; 20000];
    bad[17000] = glam::Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    let e = c32::prefix_product_in_place(&mut bad, glam::Quat::IDENTITY, quatflux::Frame::Body)
        .unwrap_err();
    assert_eq!(
        e,
        quatflux::Error::ZeroNorm {
            field: "increments",
            row: 17000
        }
    );
}
