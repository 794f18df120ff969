//! The IMU pipeline against known answers: an analytic motion (constant body rate, a smooth
//! earth-frame trajectory) that the pipeline must recover, and a stationary tilted sensor; both
//! paths (f64 reference, f32 fast), with the error bounds stated in each test.

mod common;

use common::{M_EARTH, Motion, angle_between, sensors};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;
use quatflux::imu::{EarthFrame, ImuConfig, Orientation, process, process_f64};

fn worst(a: &[DVec3], b: impl Fn(usize) -> DVec3) -> f64 {
    a.iter()
        .enumerate()
        .map(|(k, x)| (*x - b(k)).length())
        .fold(0.0, f64::max)
}

#[test]
fn an_analytic_motion_is_recovered_by_both_paths() {
    let m = Motion {
        q0: DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.2, 0.4),
        omega: DVec3::new(0.3, -0.2, 0.5),
    };
    let (dt, n) = (0.001, 10_001); // 10 s at 1 kHz
    for frame in [EarthFrame::Enu, EarthFrame::Ned] {
        let (gyro, accel, mag) = sensors(&m, n, dt, frame, 9.80665);
        // Row k is the orientation after sample k, so q_{−1} is the orientation one step before t = 0.
        let cfg = ImuConfig {
            dt,
            initial: m.q(-dt),
            v0: m.v(0.0),
            p0: m.p(0.0),
            frame,
            ..Default::default()
        };
        let t = |k: usize| k as f64 * dt;
        let r = process_f64(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg).unwrap();
        let q_err = (0..n)
            .map(|k| angle_between(r.orientation[k], m.q(t(k))))
            .fold(0.0, f64::max);
        // f64: orientation to rounding; acceleration exact; trapezoid error O(dt²) over 10 s.
        assert!(q_err < 1e-11, "{frame:?} f64 orientation error {q_err:e}");
        assert!(worst(&r.accel, |k| m.a(t(k))) < 1e-11);
        assert!(
            worst(&r.velocity, |k| m.v(t(k))) < 2e-7,
            "{:e}",
            worst(&r.velocity, |k| m.v(t(k)))
        );
        assert!(
            worst(&r.position, |k| m.p(t(k))) < 2e-6,
            "{:e}",
            worst(&r.position, |k| m.p(t(k)))
        );
        assert!(worst(r.mag.as_ref().unwrap(), |_| M_EARTH) < 1e-12);
        // f32 fast path: 10,000 f32 products of increments of 0.6 mrad each lose about 1e-4 rad
        // (measured 9.7e-5; each step adds a tiny rotation to components of order 1), which tilts
        // gravity by g·1e-4 ≈ 1e-3 m/s²; integrated over 10 s that is 3 mm/s and 1 cm (measured
        // 6.7e-4 m/s², 3.2e-3 m/s, 1.1e-2 m). Bounds: 2e-4 rad, 2e-3 m/s², 1e-2 m/s, 3e-2 m.
        let to32 = |v: &[DVec3]| v.iter().map(|x| x.as_vec3()).collect::<Vec<Vec3>>();
        let f = process(
            Orientation::Gyro,
            &to32(&gyro),
            &to32(&accel),
            Some(&to32(&mag)),
            &cfg,
        )
        .unwrap();
        let q_err = (0..n)
            .map(|k| angle_between(f.orientation[k].as_dquat(), m.q(t(k))))
            .fold(0.0, f64::max);
        assert!(q_err < 2e-4, "{frame:?} f32 orientation error {q_err:e}");
        let up = |v: &[Vec3]| v.iter().map(|x| x.as_dvec3()).collect::<Vec<DVec3>>();
        assert!(
            worst(&up(&f.accel), |k| m.a(t(k))) < 2e-3,
            "{:e}",
            worst(&up(&f.accel), |k| m.a(t(k)))
        );
        assert!(
            worst(&up(&f.velocity), |k| m.v(t(k))) < 1e-2,
            "{:e}",
            worst(&up(&f.velocity), |k| m.v(t(k)))
        );
        assert!(
            worst(&up(&f.position), |k| m.p(t(k))) < 3e-2,
            "{:e}",
            worst(&up(&f.position), |k| m.p(t(k)))
        );
        // Orientation given per sample: the same results without the gyro.
        let given: Vec<DQuat> = (0..n).map(|k| m.q(t(k))).collect();
        let g = process_f64(Orientation::Given(&given), &[], &accel, None, &cfg).unwrap();
        assert!(worst(&g.position, |k| m.p(t(k))) < 2e-6);
        assert!(g.mag.is_none());
    }
}

#[test]
fn integrating_in_the_sensor_frame_would_be_a_small_catastrophe() {
    // Integrating sensor-frame accelerations is a small catastrophe: the same accelerometer
    // integrated without the earth-frame rotation ends metres away.
    let m = Motion {
        q0: DQuat::IDENTITY,
        omega: DVec3::new(0.0, 0.0, 1.0),
    };
    let (dt, n) = (0.01, 1001);
    let (gyro, accel, _) = sensors(&m, n, dt, EarthFrame::Enu, 9.80665);
    let cfg = ImuConfig {
        dt,
        initial: m.q(-dt),
        v0: m.v(0.0),
        p0: m.p(0.0),
        ..Default::default()
    };
    let right = process_f64(Orientation::Gyro, &gyro, &accel, None, &cfg).unwrap();
    let no_rotation = vec![DQuat::IDENTITY; n];
    let wrong = process_f64(Orientation::Given(&no_rotation), &[], &accel, None, &cfg).unwrap();
    let end = m.p((n - 1) as f64 * dt);
    assert!((right.position[n - 1] - end).length() < 1e-3);
    assert!((wrong.position[n - 1] - end).length() > 1.0);
}

#[test]
fn a_stationary_tilted_sensor_has_no_earth_frame_acceleration_and_a_constant_field() {
    for frame in [EarthFrame::Enu, EarthFrame::Nwu, EarthFrame::Ned] {
        let tilt = DQuat::from_rotation_x(30f64.to_radians()) * DQuat::from_rotation_z(1.1);
        let n = 20_000;
        let reading = frame.gravity_reading(9.81);
        let accel = vec![tilt.conjugate() * reading; n];
        let mag = vec![tilt.conjugate() * M_EARTH; n];
        let gyro = vec![DVec3::ZERO; n];
        let cfg = ImuConfig {
            dt: 0.005,
            initial: tilt,
            gravity: 9.81,
            frame,
            ..Default::default()
        };
        let r = process_f64(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg).unwrap();
        assert!(worst(&r.accel, |_| DVec3::ZERO) < 1e-13, "{frame:?}");
        assert!(worst(&r.position, |_| DVec3::ZERO) < 1e-9);
        assert!(worst(r.mag.as_ref().unwrap(), |_| M_EARTH) < 1e-14);
        let a32: Vec<Vec3> = accel.iter().map(|x| x.as_vec3()).collect();
        let m32: Vec<Vec3> = mag.iter().map(|x| x.as_vec3()).collect();
        let f = process(
            Orientation::Gyro,
            &vec![Vec3::ZERO; n],
            &a32,
            Some(&m32),
            &cfg,
        )
        .unwrap();
        // f32: 1e-6 relative of 9.81 m/s² is the acceleration floor; after 100 s of it, position
        // stays within 10 cm (½·a·t²).
        assert!(f.accel.iter().all(|a| a.length() < 2e-5), "{frame:?}");
        assert!(f.position.iter().all(|p| p.length() < 0.1));
        assert!(
            f.mag
                .unwrap()
                .iter()
                .all(|m| (m.as_dvec3() - M_EARTH).length() < 1e-6)
        );
    }
}

#[test]
fn bad_input_is_named() {
    let cfg = ImuConfig::default();
    let mut accel = vec![Vec3::Z; 100];
    let gyro = vec![Vec3::ZERO; 100];
    accel[42] = Vec3::new(f32::NAN, 0.0, 0.0);
    assert_eq!(
        process(Orientation::Gyro, &gyro, &accel, None, &cfg).unwrap_err(),
        Error::NonFinite {
            field: "accel",
            row: 42
        }
    );
    accel[42] = Vec3::Z;
    let err = process(Orientation::Gyro, &gyro[..99], &accel, None, &cfg).unwrap_err();
    assert_eq!(
        err.to_string(),
        "length mismatch: gyro has 99 rows but accel has 100"
    );
    let bad_dt = ImuConfig { dt: 0.0, ..cfg };
    assert!(matches!(
        process(Orientation::Gyro, &gyro, &accel, None, &bad_dt),
        Err(Error::InvalidParameter { name: "dt", .. })
    ));
    let mut given = vec![Quat::IDENTITY; 100];
    given[7] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    assert_eq!(
        process(Orientation::Given(&given), &[], &accel, None, &cfg).unwrap_err(),
        Error::ZeroNorm {
            field: "quats",
            row: 7
        }
    );
    assert!(
        process(Orientation::Gyro, &[], &[], None, &cfg)
            .unwrap()
            .position
            .is_empty()
    );
}

#[test]
fn many_recordings_of_different_lengths_in_one_call() {
    use quatflux::imu::{Recording, process_many};
    let m = Motion {
        q0: DQuat::from_rotation_y(0.3),
        omega: DVec3::new(0.1, 0.4, -0.2),
    };
    let lengths = [0usize, 1, 2, 17, 1000, 4096, 20_000, 333, 5, 70_001];
    let data: Vec<(Vec<Vec3>, Vec<Vec3>)> = lengths
        .iter()
        .map(|&n| {
            let (g, a, _) = sensors(&m, n, 0.005, EarthFrame::Enu, 9.81);
            (
                g.iter().map(|x| x.as_vec3()).collect(),
                a.iter().map(|x| x.as_vec3()).collect(),
            )
        })
        .collect();
    let cfg = ImuConfig {
        dt: 0.005,
        initial: m.q(-0.005),
        v0: m.v(0.0),
        p0: m.p(0.0),
        gravity: 9.81,
        ..Default::default()
    };
    let recordings: Vec<Recording<'_>> = data
        .iter()
        .map(|(g, a)| Recording {
            orientation: Orientation::Gyro,
            gyro: g,
            accel: a,
            mag: None,
            config: cfg,
        })
        .collect();
    for count in [1, 2, lengths.len()] {
        let tracks = process_many(&recordings[..count]).unwrap();
        assert_eq!(tracks.len(), count);
        for (i, t) in tracks.iter().enumerate() {
            let alone = process(Orientation::Gyro, &data[i].0, &data[i].1, None, &cfg).unwrap();
            assert_eq!(t.position, alone.position, "recording {i}");
            assert_eq!(t.orientation.len(), lengths[i]);
        }
    }
    // An error names the recording and the row.
    let mut bad = data[4].1.clone();
    bad[10] = Vec3::NAN;
    let mut with_bad = recordings.clone();
    with_bad[4].accel = &bad;
    let err = process_many(&with_bad).unwrap_err();
    assert_eq!(
        err.to_string(),
        "recording 4: accel at row 10 is not finite (NaN or infinity)"
    );
}

/// The f32 bounds of `an_analytic_motion_is_recovered_by_both_paths` (10 s at 1 kHz, see there
/// for where they come from): orientation (rad), acceleration (m/s²), velocity (m/s), position (m).
/// The magnetometer's field (|m| ≈ 0.6 µT) turns with the orientation error: 2e-4 µT.
const F32_BOUNDS: [f64; 5] = [2e-4, 2e-3, 1e-2, 3e-2, 2e-4];

/// `track` holds exactly `want`'s rows (lengths equal, magnetometer present exactly when it is in
/// `want`) within [`F32_BOUNDS`].
fn assert_track_near_f64(
    track: &quatflux::imu::ImuTrack<Quat, Vec3>,
    want: &quatflux::imu::ImuTrack<DQuat, DVec3>,
    what: &str,
) {
    let n = want.position.len();
    let lengths = [
        track.orientation.len(),
        track.accel.len(),
        track.velocity.len(),
        track.position.len(),
    ];
    assert_eq!(lengths, [n; 4], "{what}: the track's lengths");
    assert_eq!(
        track.mag.as_ref().map(Vec::len),
        want.mag.as_ref().map(Vec::len),
        "{what}: the magnetometer's rows"
    );
    let q_err = (0..n)
        .map(|k| angle_between(track.orientation[k].as_dquat(), want.orientation[k]))
        .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m });
    let up = |v: &[Vec3]| v.iter().map(|x| x.as_dvec3()).collect::<Vec<DVec3>>();
    // A NaN (an element never written) fails the bound: NaN < x is false.
    let diff = |got: &[Vec3], want: &[DVec3]| {
        up(got)
            .iter()
            .zip(want)
            .map(|(g, w)| (*g - *w).length())
            .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m })
    };
    let errors = [
        ("orientation", q_err),
        ("accel", diff(&track.accel, &want.accel)),
        ("velocity", diff(&track.velocity, &want.velocity)),
        ("position", diff(&track.position, &want.position)),
        (
            "mag",
            match (&track.mag, &want.mag) {
                (Some(g), Some(w)) => diff(g, w),
                _ => 0.0,
            },
        ),
    ];
    for ((name, err), bound) in errors.into_iter().zip(F32_BOUNDS) {
        assert!(
            err < bound,
            "{what}: {name} off by {err:e} (bound {bound:e})"
        );
    }
}

#[test]
fn process_into_overwrites_a_track_left_by_a_longer_recording() {
    use quatflux::imu::{ImuTrack, process_into};
    let to32 = |v: &[DVec3]| v.iter().map(|x| x.as_vec3()).collect::<Vec<Vec3>>();
    // Three recordings of 10 s (the bounds' span), each a different motion, frame and start,
    // longest first, so that every buffer holds another recording's values (and a magnetometer
    // field) when the next one comes.
    let recordings = [
        (
            Motion {
                q0: DQuat::from_euler(glam::EulerRot::XYZ, -1.2, 0.4, 2.0),
                omega: DVec3::new(-0.9, 0.6, 0.1),
            },
            40_000,
            0.000_25,
            EarthFrame::Ned,
            true,
        ),
        (
            Motion {
                q0: DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.2, 0.4),
                omega: DVec3::new(0.3, -0.2, 0.5),
            },
            10_001,
            0.001,
            EarthFrame::Enu,
            true,
        ),
        (
            Motion {
                q0: DQuat::from_rotation_y(0.3),
                omega: DVec3::new(0.1, 0.4, -0.2),
            },
            2_000,
            0.005,
            EarthFrame::Nwu,
            false,
        ),
    ];
    let mut track: ImuTrack<Quat, Vec3> = ImuTrack::default();
    for (i, (m, n, dt, frame, with_mag)) in recordings.iter().enumerate() {
        let (gyro, accel, mag) = sensors(m, *n, *dt, *frame, 9.80665);
        let cfg = ImuConfig {
            dt: *dt,
            initial: m.q(-dt),
            v0: m.v(0.0),
            p0: m.p(0.0) + DVec3::splat(i as f64),
            frame: *frame,
            ..Default::default()
        };
        let mag = with_mag.then_some(&mag[..]);
        let want = process_f64(Orientation::Gyro, &gyro, &accel, mag, &cfg).unwrap();
        let (g32, a32, m32) = (to32(&gyro), to32(&accel), mag.map(to32));
        process_into(
            Orientation::Gyro,
            &g32,
            &a32,
            m32.as_deref(),
            &cfg,
            &mut track,
        )
        .unwrap();
        assert_track_near_f64(&track, &want, &format!("recording {i} ({n} rows)"));
    }
}

#[test]
fn process_into_reuses_its_buffers_for_calls_of_the_same_size() {
    // `process` is `process_into` on a fresh track, so the equalities below say that a reused
    // track gives what a fresh one gives; the values themselves are checked against the f64
    // reference in `process_into_overwrites_a_track_left_by_a_longer_recording`.
    use glam::{Quat, Vec3};
    use quatflux::imu::{ImuConfig, ImuTrack, Orientation, process, process_into};
    let n = 40_000;
    let gyro: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(0.2 * (i as f32 * 1e-3).sin(), 0.1, -0.3))
        .collect();
    let accel: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(0.1, 0.05 * (i as f32 * 2e-3).cos(), 9.8))
        .collect();
    let mag = vec![Vec3::new(0.2, 0.1, -0.4); n];
    let cfg = ImuConfig {
        dt: 0.005,
        ..Default::default()
    };
    let want = process(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg).unwrap();
    let mut track: ImuTrack<Quat, Vec3> = ImuTrack::default();
    process_into(
        Orientation::Gyro,
        &gyro,
        &accel,
        Some(&mag),
        &cfg,
        &mut track,
    )
    .unwrap();
    let pointers = (track.orientation.as_ptr(), track.position.as_ptr());
    // A second call of the same size: the same results, in the same memory.
    process_into(
        Orientation::Gyro,
        &gyro,
        &accel,
        Some(&mag),
        &cfg,
        &mut track,
    )
    .unwrap();
    assert_eq!(
        (track.orientation.as_ptr(), track.position.as_ptr()),
        pointers
    );
    assert_eq!(track.orientation, want.orientation);
    assert_eq!(track.accel, want.accel);
    assert_eq!(track.velocity, want.velocity);
    assert_eq!(track.position, want.position);
    assert_eq!(track.mag, want.mag);
    // A shorter call without magnetometer shrinks the track and drops the field.
    process_into(
        Orientation::Gyro,
        &gyro[..10],
        &accel[..10],
        None,
        &cfg,
        &mut track,
    )
    .unwrap();
    assert_eq!(track.position.len(), 10);
    assert!(track.mag.is_none());
    assert_eq!(track.position[..], want.position[..10]);
}

/// A log with ±20 % jitter as loggers write it: integer epoch timestamps in ns, gyro in °/s,
/// accelerometer in g (converted here with the factors the command uses).
struct Jittered {
    t_ns: Vec<i64>,
    gyro: Vec<DVec3>,
    accel: Vec<DVec3>,
    steps: Vec<f64>,
}

fn jittered(n: usize) -> Jittered {
    let mut t_ns = vec![1_700_000_000_000_000_000i64];
    for k in 1..n {
        let jitter = ((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0;
        t_ns.push(t_ns[k - 1] + (10_000_000.0 * (1.0 + 0.2 * jitter)).round() as i64);
    }
    let s = |k: usize| (t_ns[k] - t_ns[0]) as f64 * 1e-9;
    let gyro_dps = |k: usize| {
        DVec3::new(
            20.0 * (0.7 * s(k)).sin(),
            10.0,
            30.0 * (1.3 * s(k)).cos() - 5.0,
        )
    };
    let accel_g = |k: usize| DVec3::new(0.05 * s(k).cos(), -0.02, 1.0 + 0.01 * (2.0 * s(k)).sin());
    let mut steps: Vec<f64> = (1..n)
        .map(|k| (t_ns[k] - t_ns[k - 1]) as f64 * 1e-9)
        .collect();
    steps.insert(0, steps[0]);
    Jittered {
        gyro: (0..n)
            .map(|k| gyro_dps(k) * (std::f64::consts::PI / 180.0))
            .collect(),
        accel: (0..n).map(|k| accel_g(k) * 9.80665).collect(),
        t_ns,
        steps,
    }
}

/// The per-sample rules written out in f64: `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)`, `a_k = q_k f_k q_k* −
/// g`, `v_k = v_{k−1} + dt_k/2·(a_{k−1} + a_k)`, `p_k = p_{k−1} + dt_k/2·(v_{k−1} + v_k)`.
fn per_sample_reference(log: &Jittered, cfg: &ImuConfig) -> quatflux::imu::ImuTrack<DQuat, DVec3> {
    let mut track = quatflux::imu::ImuTrack::default();
    let (mut q, mut v, mut p) = (cfg.initial, cfg.v0, cfg.p0);
    let g = cfg.frame.gravity_reading(cfg.gravity);
    for k in 0..log.gyro.len() {
        let dt = log.steps[k];
        q = (q * DQuat::from_scaled_axis(log.gyro[k] * dt)).normalize();
        let a = q * log.accel[k] - g;
        if k > 0 {
            let v_next = v + (track.accel[k - 1] + a) * (0.5 * dt);
            p += (v + v_next) * (0.5 * dt);
            v = v_next;
        }
        track.orientation.push(q);
        track.accel.push(a);
        track.velocity.push(v);
        track.position.push(p);
    }
    track
}

fn relative(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).length() / (1.0 + y.length()))
        .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m })
}

#[test]
fn jittered_timestamps_give_the_per_sample_track_in_both_precisions() {
    let n = 3000;
    let log = jittered(n);
    let cfg = ImuConfig {
        initial: DQuat::from_rotation_x(0.2),
        v0: DVec3::new(0.3, 0.0, -0.1),
        ..Default::default()
    };
    let want = per_sample_reference(&log, &cfg);
    let engine = quatflux::Engine::cpu();
    let check64 = |got: &quatflux::imu::ImuTrack<DQuat, DVec3>, what: &str| {
        let q = (0..n)
            .map(|k| angle_between(got.orientation[k], want.orientation[k]))
            .fold(0.0, f64::max);
        assert!(q < 1e-9, "{what}: q {q:e}");
        for (name, g, w) in [
            ("a", &got.accel, &want.accel),
            ("v", &got.velocity, &want.velocity),
            ("p", &got.position, &want.position),
        ] {
            let e = relative(g, w);
            assert!(e < 1e-9, "{what}: {name} {e:e}");
        }
    };
    let lib = quatflux::imu::f64::process_steps(
        Orientation::Gyro,
        &log.gyro,
        &log.accel,
        None,
        &cfg,
        &log.steps,
    )
    .unwrap();
    check64(&lib, "imu::f64::process_steps");
    let mut facade = quatflux::imu::ImuTrack::default();
    engine
        .f64()
        .imu_steps(
            Orientation::Gyro,
            &log.gyro,
            &log.accel,
            None,
            &cfg,
            &log.steps,
            &mut facade,
        )
        .unwrap();
    check64(&facade, "Engine::f64().imu_steps");
    // The f32 facade, within the f32 bounds of the other tests.
    let (g32, a32): (Vec<Vec3>, Vec<Vec3>) = (
        log.gyro.iter().map(|v| v.as_vec3()).collect(),
        log.accel.iter().map(|v| v.as_vec3()).collect(),
    );
    let mut t32 = quatflux::imu::ImuTrack::default();
    engine
        .f32()
        .imu_steps(
            Orientation::Gyro,
            &g32,
            &a32,
            None,
            &cfg,
            &log.steps,
            &mut t32,
        )
        .unwrap();
    assert_track_near_f64(&t32, &want, "Engine::f32().imu_steps");
    // The even step of the mean (what --dt gave before) is metres away: the test can tell.
    let span = (log.t_ns[n - 1] - log.t_ns[0]) as f64 * 1e-9;
    let even = ImuConfig {
        dt: span / (n - 1) as f64,
        ..cfg
    };
    let old = process_f64(Orientation::Gyro, &log.gyro, &log.accel, None, &even).unwrap();
    let off = (old.position[n - 1] - want.position[n - 1]).length();
    assert!(
        off > 0.1,
        "the even step lands {off} m from the per-sample track"
    );
}

#[test]
fn per_sample_steps_equal_to_dt_are_the_uniform_pipeline_and_bad_steps_are_named() {
    let log = jittered(500);
    let cfg = ImuConfig::default();
    let steps = vec![cfg.dt; 500];
    let uniform = process_f64(Orientation::Gyro, &log.gyro, &log.accel, None, &cfg).unwrap();
    let stepped = quatflux::imu::f64::process_steps(
        Orientation::Gyro,
        &log.gyro,
        &log.accel,
        None,
        &cfg,
        &steps,
    )
    .unwrap();
    assert_eq!(stepped.orientation, uniform.orientation);
    assert!(relative(&stepped.position, &uniform.position) < 1e-12);
    let mut bad = steps.clone();
    bad[123] = 0.0;
    let e = quatflux::imu::f64::process_steps(
        Orientation::Gyro,
        &log.gyro,
        &log.accel,
        None,
        &cfg,
        &bad,
    )
    .unwrap_err();
    assert!(e.to_string().contains("row 123"), "{e}");
    let e = quatflux::imu::f64::process_steps(
        Orientation::Gyro,
        &log.gyro,
        &log.accel,
        None,
        &cfg,
        &steps[1..],
    )
    .unwrap_err();
    assert!(matches!(e, Error::LengthMismatch { .. }), "{e}");
}

#[test]
fn per_sample_steps_are_refused_on_a_gpu_facade_and_run_on_its_cpu_twin() {
    // Only where a GPU adapter (a software one included) is found.
    let Ok(engine) = quatflux::Engine::new(quatflux::Backend::Gpu) else {
        eprintln!("no GPU adapter: the refusal is not checked here");
        return;
    };
    let log = jittered(100);
    let (g32, a32): (Vec<Vec3>, Vec<Vec3>) = (
        log.gyro.iter().map(|v| v.as_vec3()).collect(),
        log.accel.iter().map(|v| v.as_vec3()).collect(),
    );
    let cfg = ImuConfig::default();
    let mut track = quatflux::imu::ImuTrack::default();
    let f = engine.f32();
    assert!(f.on_gpu());
    let e = f
        .imu_steps(
            Orientation::Gyro,
            &g32,
            &a32,
            None,
            &cfg,
            &log.steps,
            &mut track,
        )
        .unwrap_err();
    assert!(e.to_string().contains("CPU engine only"), "{e}");
    let mut out = vec![Quat::IDENTITY; 100];
    let e = f
        .integrate_gyro_steps(
            &g32,
            &log.steps,
            Quat::IDENTITY,
            quatflux::Frame::Body,
            &mut out,
        )
        .unwrap_err();
    assert!(e.to_string().contains("CPU engine only"), "{e}");
    let cpu = f.cpu();
    assert!(!cpu.on_gpu());
    cpu.imu_steps(
        Orientation::Gyro,
        &g32,
        &a32,
        None,
        &cfg,
        &log.steps,
        &mut track,
    )
    .unwrap();
    let want = per_sample_reference(&log, &cfg);
    assert_track_near_f64(&track, &want, "the CPU twin of a GPU facade");
}
