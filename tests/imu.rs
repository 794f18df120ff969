//! The IMU pipeline against known answers: an analytic motion (constant body rate, a smooth
//! earth-frame trajectory) that the pipeline must recover, and a stationary tilted sensor; both
//! paths (f64 reference, f32 fast), with the error bounds stated in each test.

mod common;

use common::{M_EARTH, Motion, angle_between, assert_track_near_f64, sensors};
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
            steps: None,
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
