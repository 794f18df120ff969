//! Many recordings at once with each sample's own time step (`Recording::steps`): on the CPU
//! engine in both precisions, against the one-recording `process_steps` of each recording and
//! against the f64 track of the motion the samples were taken from.

mod common;

use common::{Motion, angle_between, assert_track_near_f64};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;
use quatflux::imu::{EarthFrame, ImuConfig, Orientation, Recording};

/// ±20 % jitter around `dt`, stamped in integer nanoseconds as loggers stamp samples;
/// `steps[0]` = t_1 − t_0, as the command makes it. `seed` shifts the jitter pattern.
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

/// One recording's samples of the analytic motion, taken at its jittered times (f64).
struct Sampled {
    steps: Vec<f64>,
    gyro: Vec<DVec3>,
    accel: Vec<DVec3>,
    mag: Vec<DVec3>,
    given: Vec<DQuat>,
    config: ImuConfig,
}

fn motion(i: usize) -> Motion {
    Motion {
        q0: DQuat::from_euler(glam::EulerRot::ZYX, 0.7 - 0.1 * i as f64, -0.2, 0.4),
        omega: DVec3::new(0.3, -0.2 + 0.05 * i as f64, 0.5),
    }
}

/// Recording `i` of `n` samples: its own motion, mean step, frame, start.
fn sampled(i: usize, n: usize) -> Sampled {
    let m = motion(i);
    // Each recording spans at most 10 s, the span of the f32 bounds.
    let dt = (0.002 * (1.0 + 0.25 * i as f64)).min(10.0 / n.max(1) as f64);
    let steps = jittered_steps(n, dt, i);
    let mut t = vec![0.0; n];
    for k in 1..n {
        t[k] = t[k - 1] + steps[k];
    }
    let frame = if i % 3 == 2 {
        EarthFrame::Ned
    } else {
        EarthFrame::Enu
    };
    let reading = frame.gravity_reading(9.80665);
    Sampled {
        gyro: vec![m.omega; n],
        accel: t
            .iter()
            .map(|&t| m.q(t).conjugate() * (m.a(t) + reading))
            .collect(),
        mag: t
            .iter()
            .map(|&t| m.q(t).conjugate() * common::M_EARTH)
            .collect(),
        given: t.iter().map(|&t| m.q(t)).collect(),
        config: ImuConfig {
            dt: 0.5, // not used with steps
            initial: m.q(-steps.first().copied().unwrap_or(0.0)),
            v0: m.v(0.0),
            p0: m.p(0.0),
            frame,
            ..Default::default()
        },
        steps,
    }
}

/// Lengths across the edges: none, one, two, a sum block of the CPU path (16,384) crossed.
const LENGTHS: [usize; 9] = [0, 1, 2, 17, 1000, 3001, 20_000, 333, 5];

/// Which recordings take a given orientation, a magnetometer, their own steps (the others dt).
fn given(i: usize) -> bool {
    i % 4 == 3
}
fn with_mag(i: usize) -> bool {
    i % 2 == 1
}
fn stepped(i: usize) -> bool {
    i != 7
}

fn narrow(v: &[DVec3]) -> Vec<Vec3> {
    v.iter().map(|v| v.as_vec3()).collect()
}

/// Gyro, accelerometer, magnetometer, orientation of one recording.
type Sensors<V, Q> = (Vec<V>, Vec<V>, Vec<V>, Vec<Q>);

/// The recordings of `data` in either precision, built with the constructor and builders.
fn recordings<'a, Q, V>(
    data: &'a [Sensors<V, Q>],
    sampled: &'a [Sampled],
) -> Vec<Recording<'a, Q, V>> {
    data.iter()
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
            } else {
                // A recording without steps runs on its dt, as before.
                r.config.dt = s.steps.first().copied().unwrap_or(0.01);
            }
            r
        })
        .collect()
}

#[test]
fn many_recordings_with_jittered_steps_are_each_recording_alone() {
    let sampled: Vec<Sampled> = LENGTHS
        .iter()
        .enumerate()
        .map(|(i, &n)| sampled(i, n))
        .collect();
    let d64: Vec<Sensors<DVec3, DQuat>> = sampled
        .iter()
        .map(|s| {
            let (w, a, m) = (s.gyro.clone(), s.accel.clone(), s.mag.clone());
            (w, a, m, s.given.clone())
        })
        .collect();
    let d32: Vec<Sensors<Vec3, Quat>> = sampled
        .iter()
        .map(|s| {
            let q: Vec<Quat> = s.given.iter().map(|q| q.as_quat()).collect();
            (narrow(&s.gyro), narrow(&s.accel), narrow(&s.mag), q)
        })
        .collect();
    let r64 = recordings(&d64, &sampled);
    let r32 = recordings(&d32, &sampled);
    let many64 = quatflux::imu::f64::process_many(&r64).unwrap();
    let many32 = quatflux::imu::f32::process_many(&r32).unwrap();
    let engine = quatflux::Engine::cpu();
    let facade64 = engine.f64().imu_many(&r64).unwrap();
    let facade32 = engine.f32().imu_many(&r32).unwrap();
    for (i, &n) in LENGTHS.iter().enumerate() {
        let r = &r64[i];
        let alone64 = match r.steps {
            Some(steps) => quatflux::imu::f64::process_steps(
                r.orientation,
                r.gyro,
                r.accel,
                r.mag,
                &r.config,
                steps,
            ),
            None => quatflux::imu::f64::process(r.orientation, r.gyro, r.accel, r.mag, &r.config),
        }
        .unwrap();
        let r = &r32[i];
        let alone32 = match r.steps {
            Some(steps) => quatflux::imu::f32::process_steps(
                r.orientation,
                r.gyro,
                r.accel,
                r.mag,
                &r.config,
                steps,
            ),
            None => quatflux::imu::f32::process(r.orientation, r.gyro, r.accel, r.mag, &r.config),
        }
        .unwrap();
        // The batched call is the one-recording call, exactly, in both precisions and through
        // the facades.
        for (what, got) in [("f64", &many64[i]), ("Engine::f64", &facade64[i])] {
            assert_eq!(got.orientation, alone64.orientation, "{what} {i}");
            assert_eq!(got.velocity, alone64.velocity, "{what} {i}");
            assert_eq!(got.position, alone64.position, "{what} {i}");
            assert_eq!(got.mag, alone64.mag, "{what} {i}");
        }
        for (what, got) in [("f32", &many32[i]), ("Engine::f32", &facade32[i])] {
            assert_eq!(got.orientation, alone32.orientation, "{what} {i}");
            assert_eq!(got.accel, alone32.accel, "{what} {i}");
            assert_eq!(got.position, alone32.position, "{what} {i}");
            assert_eq!(got.mag, alone32.mag, "{what} {i}");
        }
        assert_eq!(many64[i].position.len(), n);
        assert_eq!(many64[i].mag.is_some(), with_mag(i));
        if n < 2 || !stepped(i) {
            continue;
        }
        // The per-sample track is the motion's (so the steps were used).
        let t: f64 = sampled[i].steps[1..].iter().sum();
        let m = motion(i);
        let got = &many64[i];
        let turn = angle_between(got.orientation[n - 1], m.q(t));
        assert!(turn < 1e-9, "recording {i}: {turn:e} rad from the motion");
        let reach = (got.position[n - 1] - m.p(t)).length();
        assert!(reach < 1e-3, "recording {i}: {reach} m from the motion");
        // f32 within the f32 bounds of the other tests, against the f64 track.
        assert_track_near_f64(&many32[i], got, &format!("f32 recording {i}"));
    }
    // Run on one even step (the mean), the jittered recording lands away from its motion:
    // the test can tell the steps from dt.
    let (i, n) = (6, LENGTHS[6]);
    let mut even = r64[i];
    even.steps = None;
    even.config.dt = sampled[i].steps[1..].iter().sum::<f64>() / (n - 1) as f64;
    let off = quatflux::imu::f64::process_many(&[even]).unwrap();
    let gap = (off[0].position[n - 1] - many64[i].position[n - 1]).length();
    assert!(
        gap > 1e-3,
        "the even step lands {gap} m from the per-sample track"
    );
}

#[test]
fn steps_equal_to_dt_are_the_uniform_batched_path_and_bad_steps_are_named() {
    let lengths = [1usize, 2, 500, 20_000];
    let data: Vec<(Vec<DVec3>, Vec<DVec3>)> = lengths
        .iter()
        .map(|&n| {
            let (g, a, _) = common::sensors(&motion(1), n, 0.004, EarthFrame::Enu, 9.81);
            (g, a)
        })
        .collect();
    let cfg = ImuConfig {
        dt: 0.004,
        initial: DQuat::from_rotation_y(0.3),
        v0: DVec3::new(0.5, -1.0, 0.0),
        ..Default::default()
    };
    let steps: Vec<Vec<f64>> = lengths.iter().map(|&n| vec![cfg.dt; n]).collect();
    // A struct literal with the rest from Default.
    let uniform: Vec<Recording<'_, DQuat, DVec3>> = data
        .iter()
        .map(|(g, a)| Recording {
            gyro: g,
            accel: a,
            config: cfg,
            ..Default::default()
        })
        .collect();
    let even: Vec<_> = uniform
        .iter()
        .zip(&steps)
        .map(|(r, s)| r.with_steps(s))
        .collect();
    let (u, e) = (
        quatflux::imu::f64::process_many(&uniform).unwrap(),
        quatflux::imu::f64::process_many(&even).unwrap(),
    );
    for i in 0..lengths.len() {
        // The orientation exactly; the sums to rounding (a block spans m·dt on the uniform
        // path, the sum of its steps here).
        assert_eq!(e[i].orientation, u[i].orientation, "recording {i}");
        for (x, y) in e[i].position.iter().zip(&u[i].position) {
            assert!((*x - *y).length() <= 1e-12 * (1.0 + y.length()), "{x} {y}");
        }
    }
    // f32 too, to f32 rounding.
    let d32: Vec<(Vec<Vec3>, Vec<Vec3>)> =
        data.iter().map(|(g, a)| (narrow(g), narrow(a))).collect();
    let u32: Vec<Recording<'_>> = d32
        .iter()
        .map(|(g, a)| Recording::new(Orientation::Gyro, g, a, cfg))
        .collect();
    let e32: Vec<_> = u32
        .iter()
        .zip(&steps)
        .map(|(r, s)| r.with_steps(s))
        .collect();
    let (u, e) = (
        quatflux::imu::f32::process_many(&u32).unwrap(),
        quatflux::imu::f32::process_many(&e32).unwrap(),
    );
    for i in 0..lengths.len() {
        for (x, y) in e[i].orientation.iter().zip(&u[i].orientation) {
            assert!(angle_between(x.as_dquat(), y.as_dquat()) <= 1e-6);
        }
        for (x, y) in e[i].position.iter().zip(&u[i].position) {
            assert!((*x - *y).length() <= 1e-5 * (1.0 + y.length()), "{x} {y}");
        }
    }
    // A bad step names its recording and row; steps of another length are refused.
    let mut bad = steps[2].clone();
    bad[123] = -0.001;
    let mut broken = even.clone();
    broken[2].steps = Some(&bad);
    let err = quatflux::imu::f64::process_many(&broken)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("recording 2: ") && err.contains("row 123"),
        "{err}"
    );
    broken[2].steps = Some(&steps[2][1..]);
    match quatflux::imu::f64::process_many(&broken).unwrap_err() {
        Error::InRecording { index: 2, source } => {
            assert!(matches!(*source, Error::LengthMismatch { .. }), "{source}")
        }
        e => panic!("{e}"),
    }
}
