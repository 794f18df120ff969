//! `Gpu::imu_many` with each sample's own time step (`Recording::steps`): the batched kernel
//! (`imu_batch.wgsl`, the step an 11th value of each row) and the scans for a long recording,
//! against the f64 pipeline's per-sample track, and against the uniform batched path when
//! every step is dt.

use crate::common::{Motion, angle_between, assert_track_near_f64};
use crate::{devices, f32q, f32v, say};
use glam::{DQuat, DVec3};
use quatflux::Error;
use quatflux::gpu::BATCH_MAX;
use quatflux::imu::{EarthFrame, ImuConfig, Orientation, Recording};

/// ±20 % jitter around `dt` in integer nanoseconds, `steps[0]` = t_1 − t_0 (as the command
/// makes them); `seed` shifts the pattern.
fn jittered_steps(n: usize, dt: f64, seed: usize) -> Vec<f64> {
    let mut t_ns = vec![1_700_000_000_000_000_000i64];
    for k in 1..n.max(2) {
        let u = (((k + seed) * 7919 + 13) % 1000) as f64 / 500.0 - 1.0;
        t_ns.push(t_ns[k - 1] + (dt * 1e9 * (1.0 + 0.2 * u)).round() as i64);
    }
    let mut steps: Vec<f64> = t_ns
        .windows(2)
        .map(|w| (w[1] - w[0]) as f64 * 1e-9)
        .collect();
    steps.insert(0, steps[0]);
    steps.truncate(n);
    steps
}

/// Short ones (batched, one per thread) across workgroup and window edges, and one longer
/// than BATCH_MAX (the scans).
const LENGTHS: [usize; 8] = [1, 2, 7, 300, 1000, 2049, BATCH_MAX + 3000, 0];

/// Which recordings take a given orientation, a magnetometer, their own steps.
fn given(i: usize) -> bool {
    i % 4 == 3
}
fn with_mag(i: usize) -> bool {
    i % 2 == 1
}
fn stepped(i: usize) -> bool {
    i != 4
}

/// The samples of recording `i`: an analytic motion taken at jittered times, at most 10 s
/// (the span of the f32 bounds).
struct Sampled {
    steps: Vec<f64>,
    gyro: Vec<DVec3>,
    accel: Vec<DVec3>,
    mag: Vec<DVec3>,
    given: Vec<DQuat>,
    config: ImuConfig,
}

fn sampled(i: usize, n: usize) -> Sampled {
    let m = Motion {
        q0: DQuat::from_euler(glam::EulerRot::ZYX, 0.7 - 0.1 * i as f64, -0.2, 0.4),
        omega: DVec3::new(0.3, -0.2 + 0.05 * i as f64, 0.5),
    };
    let dt = (0.002 * (1.0 + 0.25 * i as f64)).min(10.0 / n.max(1) as f64);
    let steps = jittered_steps(n, dt, i);
    let mut t = vec![0.0; n];
    for k in 1..n {
        t[k] = t[k - 1] + steps[k];
    }
    let frame = match i % 3 {
        2 => EarthFrame::Ned,
        _ => EarthFrame::Enu,
    };
    let reading = frame.gravity_reading(9.80665);
    let mut config = ImuConfig {
        initial: m.q(-steps.first().copied().unwrap_or(0.0)),
        v0: m.v(0.0),
        p0: m.p(0.0),
        frame,
        ..Default::default()
    };
    // A recording without steps runs on its dt; with steps, dt is not used.
    config.dt = if stepped(i) { 0.5 } else { dt };
    Sampled {
        gyro: vec![m.omega; n],
        accel: t
            .iter()
            .map(|&t| m.q(t).conjugate() * (m.a(t) + reading))
            .collect(),
        mag: t
            .iter()
            .map(|&t| m.q(t).conjugate() * crate::common::M_EARTH)
            .collect(),
        given: t.iter().map(|&t| m.q(t)).collect(),
        config,
        steps: if stepped(i) { steps } else { vec![dt; n] },
    }
}

#[test]
fn many_recordings_with_jittered_steps_on_the_gpu_follow_the_f64_tracks() {
    let sampled: Vec<Sampled> = LENGTHS
        .iter()
        .enumerate()
        .map(|(i, &n)| sampled(i, n))
        .collect();
    let f32data: Vec<_> = sampled
        .iter()
        .map(|s| (f32v(&s.gyro), f32v(&s.accel), f32v(&s.mag), f32q(&s.given)))
        .collect();
    let recordings: Vec<Recording<'_>> = f32data
        .iter()
        .enumerate()
        .map(|(i, (w, a, m, q))| {
            let s = &sampled[i];
            let mut r = match given(i) {
                true => Recording::new(Orientation::Given(q), &[], a, s.config),
                false => Recording::new(Orientation::Gyro, w, a, s.config),
            };
            if with_mag(i) {
                r = r.with_mag(m);
            }
            if stepped(i) {
                r = r.with_steps(&s.steps);
            }
            r
        })
        .collect();
    // The f64 reference: the CPU pipeline's per-sample rule (tests/steps.rs holds it to the
    // formulas written out).
    let want: Vec<_> = sampled
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let orientation = match given(i) {
                true => Orientation::Given(&s.given[..]),
                false => Orientation::Gyro,
            };
            let mag = with_mag(i).then_some(&s.mag[..]);
            quatflux::imu::f64::process_steps(
                orientation,
                &s.gyro,
                &s.accel,
                mag,
                &s.config,
                &s.steps,
            )
            .unwrap()
        })
        .collect();
    for d in devices() {
        for gpu in [&d.small, &d.full] {
            let tracks = gpu.imu_many(&recordings).unwrap();
            assert_eq!(tracks.len(), LENGTHS.len());
            for (i, t) in tracks.iter().enumerate() {
                // The f32 bounds of today's tests (2e-4 rad, 2e-3 m/s², 1e-2 m/s, 3e-2 m over
                // 10 s): the steps change neither the number of f32 operations nor their sizes.
                let what = format!("{} recording {i} ({} samples)", gpu.adapter(), LENGTHS[i]);
                assert_track_near_f64(t, &want[i], &what);
            }
        }
        // Errors as the CPU path gives them, naming the recording: a bad step, steps of
        // another length, a bad sample in a stepped recording.
        let mut bad = sampled[5].steps.clone();
        bad[1500] = 0.0;
        let mut broken = recordings.clone();
        broken[5].steps = Some(&bad);
        let e = d.full.imu_many(&broken).unwrap_err();
        let cpu = quatflux::imu::f32::process_many(&broken).unwrap_err();
        assert_eq!(e, cpu);
        assert!(e.to_string().starts_with("recording 5: ") && e.to_string().contains("row 1500"));
        broken[5].steps = Some(&sampled[5].steps[1..]);
        match d.full.imu_many(&broken).unwrap_err() {
            Error::InRecording { index: 5, source } => {
                assert!(matches!(*source, Error::LengthMismatch { .. }), "{source}")
            }
            e => panic!("{e}"),
        }
        let mut nan = f32data[5].1.clone();
        nan[17].y = f32::NAN;
        let mut broken = recordings.clone();
        broken[5].accel = &nan;
        assert_eq!(
            d.full.imu_many(&broken).unwrap_err(),
            Error::InRecording {
                index: 5,
                source: Box::new(Error::NonFinite {
                    field: "accel",
                    row: 17
                })
            }
        );
    }
}

#[test]
fn steps_all_equal_to_dt_give_the_uniform_batched_gpu_result() {
    let sampled: Vec<Sampled> = LENGTHS
        .iter()
        .enumerate()
        .map(|(i, &n)| sampled(i, n))
        .collect();
    let f32data: Vec<_> = sampled
        .iter()
        .map(|s| (f32v(&s.gyro), f32v(&s.accel), f32v(&s.mag), f32q(&s.given)))
        .collect();
    let dt = 0.004;
    let even: Vec<Vec<f64>> = LENGTHS.iter().map(|&n| vec![dt; n]).collect();
    let uniform: Vec<Recording<'_>> = f32data
        .iter()
        .enumerate()
        .map(|(i, (w, a, m, q))| {
            let config = ImuConfig {
                dt,
                ..sampled[i].config
            };
            let r = match given(i) {
                true => Recording::new(Orientation::Given(q), &[], a, config),
                false => Recording::new(Orientation::Gyro, w, a, config),
            };
            if with_mag(i) { r.with_mag(m) } else { r }
        })
        .collect();
    // Every recording with steps equal to dt, and a mixed call where only some carry them.
    let all: Vec<Recording<'_>> = uniform
        .iter()
        .zip(&even)
        .map(|(r, s)| r.with_steps(s))
        .collect();
    let mixed: Vec<Recording<'_>> = all
        .iter()
        .enumerate()
        .map(|(i, r)| match i % 2 {
            0 => uniform[i],
            _ => *r,
        })
        .collect();
    for d in devices() {
        for gpu in [&d.small, &d.full] {
            let want = gpu.imu_many(&uniform).unwrap();
            for (what, recs) in [("all stepped", &all), ("mixed", &mixed)] {
                let got = gpu.imu_many(recs).unwrap();
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    if LENGTHS[i] <= BATCH_MAX {
                        // The batched kernel with dt read from the row instead of the state:
                        // the same f32 value, the same operations.
                        assert_eq!(g.orientation, w.orientation, "{what} {i}");
                        assert_eq!(g.accel, w.accel, "{what} {i}");
                        assert_eq!(g.velocity, w.velocity, "{what} {i}");
                        assert_eq!(g.position, w.position, "{what} {i}");
                        assert_eq!(g.mag, w.mag, "{what} {i}");
                    } else {
                        // The scans: to f32 rounding (tests/gpu/steps.rs).
                        for (k, (x, y)) in g.position.iter().zip(&w.position).enumerate() {
                            assert!(
                                (*x - *y).length() <= 1e-6 * (1.0 + y.length()),
                                "{what} {i} row {k}: {x} vs {y}"
                            );
                        }
                        for (x, y) in g.orientation.iter().zip(&w.orientation) {
                            assert!(angle_between(x.as_dquat(), y.as_dquat()) <= 1e-6);
                        }
                    }
                }
            }
            say(&format!(
                "{}: imu_many with steps equal to dt is bit-identical to the uniform batch",
                gpu.adapter()
            ));
        }
    }
}
