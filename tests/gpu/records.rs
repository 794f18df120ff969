//! The per-recording driver (`gpu/records.rs`): recordings sorted by length and streamed
//! time-major in windows, with their states kept on the device; every result must come back in
//! the caller's order, the same whatever the grouping and windowing.

use crate::common::{angle_between, filter_recording};
use crate::{devices, f32v};
use glam::{DVec3, Quat, Vec3};
use quatflux::filter::{Batch, FilterConfig, FilterKind, FilterState, f32 as cpu32};
use quatflux::imu::{EarthFrame, ImuConfig, ImuTrack, Orientation, Recording};

/// Whether two tracks hold the same values (bit for bit, NaN never equal).
fn same(x: &ImuTrack<Quat, Vec3>, y: &ImuTrack<Quat, Vec3>) -> bool {
    x.orientation == y.orientation
        && x.accel == y.accel
        && x.velocity == y.velocity
        && x.position == y.position
        && x.mag == y.mag
}

/// 12,000 lengths in no order, some empty, a few longer than a window (the sort must not leak).
fn mixed_lengths() -> Vec<usize> {
    (0..12_000)
        .map(|i| match i % 997 {
            5 => 3000 + i % 7,
            _ => (i * 7919) % 301,
        })
        .collect()
}

/// Readings for recordings of `lengths`, each a different stretch of one long recording.
fn readings(lengths: &[usize]) -> (Vec<usize>, Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    let long = filter_recording(
        5000,
        0.01,
        0.2,
        DVec3::new(0.005, -0.004, 0.003),
        (0.01, 0.05, 0.5),
        3,
    );
    let (g, a, m) = (f32v(&long.gyro), f32v(&long.accel), f32v(&long.mag));
    let mut offsets = vec![0];
    for n in lengths {
        offsets.push(offsets.last().unwrap() + n);
    }
    let pick = |v: &[Vec3]| -> Vec<Vec3> {
        lengths
            .iter()
            .enumerate()
            .flat_map(|(i, &n)| v[(i * 13) % 1000..][..n].to_vec())
            .collect()
    };
    (offsets, pick(&g), pick(&a), pick(&m))
}

/// 12,000 recordings of mixed lengths in one call: each orientation within 1e-4 rad of the
/// CPU's f32 filter (the filter tests' bound against f64 over 100,000 samples: the filter
/// contracts rounding; measured here 1.1e-5 with Mahony's integral, while a result of another
/// recording, another stretch from another initial state, would be off by more than 2e-4), each
/// final state too, in the caller's order; the same bits on the full-size and the small-window
/// context (the grouping and windowing change nothing), and within 5e-6 rad (measured 5.5e-7)
/// when the call is cut in two with the states carried between them (each call normalizes its
/// starting states).
#[test]
fn many_recordings_of_mixed_lengths_come_back_in_the_callers_order() {
    let lengths = mixed_lengths();
    let (offsets, g, a, m) = readings(&lengths);
    let total = *offsets.last().unwrap();
    let batch = Batch {
        offsets: &offsets,
        gyro: &g,
        accel: &a,
        mag: Some(&m),
    };
    let init: Vec<FilterState<Quat, Vec3>> = (0..lengths.len())
        .map(|i| FilterState::<Quat, Vec3>::new(Quat::from_rotation_x(0.001 * i as f32)))
        .collect();
    let cfg = FilterConfig::new(
        FilterKind::Mahony { kp: 0.5, ki: 0.1 },
        0.01,
        EarthFrame::Enu,
    );
    let mut sc = init.clone();
    let mut oc = vec![Quat::NAN; total];
    cpu32::run(&cfg, &batch, &mut sc, &mut oc).unwrap();
    for d in devices() {
        let mut runs = Vec::new();
        for gpu in [&d.full, &d.small] {
            let mut sg = init.clone();
            let mut og = vec![Quat::NAN; total];
            gpu.filter(&cfg, &batch, &mut sg, &mut og).unwrap();
            for (r, w) in offsets.windows(2).enumerate() {
                let worst = (w[0]..w[1])
                    .map(|i| angle_between(og[i].as_dquat(), oc[i].as_dquat()))
                    .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m });
                assert!(
                    worst < 1e-4,
                    "{}: recording {r}: {worst:.2e} rad",
                    gpu.adapter()
                );
                let e = angle_between(sg[r].q.as_dquat(), sc[r].q.as_dquat());
                assert!(e < 1e-4, "{}: state {r}: {e:.2e} rad", gpu.adapter());
                assert!((sg[r].integral - sc[r].integral).length() < 1e-4);
            }
            // An empty recording keeps its state exactly.
            let empty = lengths.iter().position(|&n| n == 0).unwrap();
            assert_eq!(sg[empty], init[empty]);
            runs.push((og, sg));
        }
        assert!(
            runs[0] == runs[1],
            "{}: full and small windows differ",
            d.full.adapter()
        );
        // Cut in two: the first `cut` samples of every recording, then the rest from the states.
        let cut = 150;
        let part = |first: bool| {
            let mut offs = vec![0];
            let mut rows = Vec::new();
            for w in offsets.windows(2) {
                let k = (w[1] - w[0]).min(cut);
                let range = if first {
                    w[0]..w[0] + k
                } else {
                    w[0] + k..w[1]
                };
                offs.push(offs.last().unwrap() + range.len());
                rows.extend(range);
            }
            (offs, rows)
        };
        let mut sg = init.clone();
        let mut og = vec![Quat::NAN; total];
        for first in [true, false] {
            let (offs, rows) = part(first);
            let take = |v: &[Vec3]| rows.iter().map(|&i| v[i]).collect::<Vec<_>>();
            let (gp, ap, mp) = (take(&g), take(&a), take(&m));
            let b = Batch {
                offsets: &offs,
                gyro: &gp,
                accel: &ap,
                mag: Some(&mp),
            };
            let mut o = vec![Quat::NAN; rows.len()];
            d.full.filter(&cfg, &b, &mut sg, &mut o).unwrap();
            for (&i, q) in rows.iter().zip(o) {
                og[i] = q;
            }
        }
        // Not the same bits: each call normalizes its starting states (as the CPU's `run` does),
        // which moves a unit quaternion by an ulp or so (~1e-7 rad); the filter contracts that.
        let worst = og
            .iter()
            .zip(&runs[0].0)
            .map(|(x, y)| angle_between(x.as_dquat(), y.as_dquat()))
            .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m });
        crate::say(&format!(
            "{}: a call cut in two vs one call: {worst:.1e} rad",
            d.full.adapter()
        ));
        assert!(
            worst < 5e-6,
            "{}: a call cut in two vs one: {worst:.2e} rad",
            d.full.adapter()
        );
        for (x, y) in sg.iter().zip(&runs[0].1) {
            assert!(angle_between(x.q.as_dquat(), y.q.as_dquat()) < 5e-6);
        }
    }
}

/// The batched IMU pipeline on 12,000 recordings of mixed lengths: each track the same bits as
/// that recording run alone (the caller's order kept through the sort), on the full-size and
/// the small-window context alike.
#[test]
fn the_batched_imu_pipeline_keeps_the_callers_order() {
    let lengths = mixed_lengths();
    let (offsets, g, a, m) = readings(&lengths);
    let recordings: Vec<Recording<'_>> = offsets
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let config = ImuConfig {
                dt: 0.01 + 1e-5 * (i % 10) as f64,
                ..ImuConfig::default()
            };
            let mut r = Recording::new(Orientation::Gyro, &g[w[0]..w[1]], &a[w[0]..w[1]], config);
            r.mag = (i % 2 == 1).then_some(&m[w[0]..w[1]]);
            r
        })
        .collect();
    for d in devices() {
        let full = d.full.imu_many(&recordings).unwrap();
        let small = d.small.imu_many(&recordings).unwrap();
        let all_same =
            full.len() == small.len() && full.iter().zip(&small).all(|(x, y)| same(x, y));
        assert!(
            all_same,
            "{}: full and small windows differ",
            d.full.adapter()
        );
        for i in (0..recordings.len()).step_by(331).chain([5, 997 + 5]) {
            let alone = d.full.imu_many(&recordings[i..i + 1]).unwrap();
            assert!(
                same(&alone[0], &full[i]),
                "{}: recording {i} ({} samples) differs from its run alone",
                d.full.adapter(),
                lengths[i]
            );
        }
    }
}
