//! The library's streaming states: a recording fed in chunks of any size gives the one-call
//! result (f64 within 1e-9, f32 within its rounding), for gyro integration, the IMU pipeline with
//! each orientation source, with and without a magnetometer; error rows count from the start.

use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::filter::FilterKind;
use quatflux::imu::{self, ImuConfig, ImuTrack, Orientation, StreamOrientation};
use quatflux::{Engine, Error, Frame};

const N: usize = 1000;
/// Chunk sizes: one sample, a prime, one less and one more than a scan block's lanes, all at once.
const CHUNKS: &[usize] = &[1, 2, 7, 255, 256, 257, 999, N];

fn signals() -> (Vec<DVec3>, Vec<DVec3>, Vec<DVec3>, Vec<DQuat>) {
    let t = |i: usize| i as f64 * 0.01;
    let gyro = (0..N)
        .map(|i| {
            DVec3::new(
                0.3 * t(i).sin(),
                0.2 * (0.7 * t(i)).cos(),
                -0.1 + 0.05 * t(i),
            )
        })
        .collect();
    let accel = (0..N)
        .map(|i| DVec3::new(0.4 * (1.3 * t(i)).sin(), 0.1, 9.8 + 0.2 * t(i).cos()))
        .collect();
    let mag = (0..N)
        .map(|i| DVec3::new(0.2 + 0.01 * t(i), 0.1, -0.4))
        .collect();
    let quats = (0..N)
        .map(|i| DQuat::from_rotation_z(0.3 * t(i)) * DQuat::from_rotation_x(0.1 * t(i).sin()))
        .collect();
    (gyro, accel, mag, quats)
}

fn cfg() -> ImuConfig {
    ImuConfig {
        dt: 0.01,
        initial: DQuat::from_rotation_y(0.2),
        v0: DVec3::new(0.5, -0.2, 0.0),
        p0: DVec3::new(1.0, 2.0, 3.0),
        ..Default::default()
    }
}

fn worst_quat(a: &[DQuat], b: &[DQuat]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).length().min((*x + *y).length()))
        .fold(0.0, f64::max)
}

fn worst_vec(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x - *y).length() / (1.0 + y.length()))
        .fold(0.0, f64::max)
}

/// The whole recording in one call of the f64 pipeline, the filter run first when it is one.
fn one_call(source: StreamOrientation, with_mag: bool) -> ImuTrack<DQuat, DVec3> {
    let (gyro, accel, mag, quats) = signals();
    let engine = Engine::cpu();
    let mag = with_mag.then_some(&mag[..]);
    let filtered;
    let orientation = match source {
        StreamOrientation::Gyro => Orientation::Gyro,
        StreamOrientation::Given => Orientation::Given(&quats[..]),
        StreamOrientation::Filter(kind) => {
            let fc = quatflux::filter::FilterConfig::new(kind, cfg().dt, cfg().frame);
            let mut state = [quatflux::filter::FilterState::<DQuat, DVec3>::new(
                cfg().initial,
            )];
            let mut out = vec![DQuat::IDENTITY; N];
            let batch = quatflux::filter::Batch {
                offsets: &[0, N],
                gyro: &gyro,
                accel: &accel,
                mag,
            };
            engine
                .f64()
                .filter(&fc, &batch, &mut state, &mut out)
                .unwrap();
            filtered = out;
            Orientation::Given(&filtered[..])
        }
    };
    let mut track = ImuTrack::default();
    engine
        .f64()
        .imu(orientation, &gyro, &accel, mag, &cfg(), &mut track)
        .unwrap();
    track
}

#[test]
fn imu_stream_f64_in_chunks_equals_one_call() {
    let (gyro, accel, mag, quats) = signals();
    let engine = Engine::cpu();
    let sources = [
        StreamOrientation::Gyro,
        StreamOrientation::Given,
        StreamOrientation::Filter(FilterKind::MADGWICK),
        StreamOrientation::Filter(FilterKind::Mahony { kp: 0.5, ki: 0.1 }),
    ];
    for source in sources {
        for with_mag in [false, true] {
            let want = one_call(source, with_mag);
            for &chunk in CHUNKS {
                let mut stream = imu::f64::ImuStream::new(cfg(), source).unwrap();
                let mut got = ImuTrack::<DQuat, DVec3>::default();
                let mut got_mag = Vec::new();
                for start in (0..N).step_by(chunk) {
                    let end = (start + chunk).min(N);
                    let given = matches!(source, StreamOrientation::Given);
                    let rows = stream
                        .push(
                            engine.f64(),
                            if given { &[] } else { &gyro[start..end] },
                            &accel[start..end],
                            with_mag.then(|| &mag[start..end]),
                            given.then(|| &quats[start..end]),
                        )
                        .unwrap();
                    assert_eq!(rows.len(), end - start);
                    got.orientation.extend_from_slice(rows.orientation);
                    got.accel.extend_from_slice(rows.accel);
                    got.velocity.extend_from_slice(rows.velocity);
                    got.position.extend_from_slice(rows.position);
                    if let Some(m) = rows.mag {
                        got_mag.extend_from_slice(m);
                    }
                }
                let what = format!("{source:?}, mag {with_mag}, chunks of {chunk}");
                assert_eq!(stream.samples(), N, "{what}");
                assert!(
                    worst_quat(&got.orientation, &want.orientation) < 1e-9,
                    "{what}: q"
                );
                assert!(worst_vec(&got.accel, &want.accel) < 1e-9, "{what}: a");
                assert!(worst_vec(&got.velocity, &want.velocity) < 1e-9, "{what}: v");
                assert!(worst_vec(&got.position, &want.position) < 1e-9, "{what}: p");
                match &want.mag {
                    Some(m) => assert!(worst_vec(&got_mag, m) < 1e-9, "{what}: m"),
                    None => assert!(got_mag.is_empty(), "{what}: no m"),
                }
            }
        }
    }
}

#[test]
fn imu_stream_f32_in_chunks_follows_one_call() {
    let (gyro, accel, _, _) = signals();
    let (gyro, accel): (Vec<Vec3>, Vec<Vec3>) = (
        gyro.iter().map(|v| v.as_vec3()).collect(),
        accel.iter().map(|v| v.as_vec3()).collect(),
    );
    let engine = Engine::cpu();
    let mut want = ImuTrack::<Quat, Vec3>::default();
    engine
        .f32()
        .imu(Orientation::Gyro, &gyro, &accel, None, &cfg(), &mut want)
        .unwrap();
    let mut stream = imu::f32::ImuStream::new(cfg(), StreamOrientation::Gyro).unwrap();
    let mut positions = Vec::new();
    for (g, a) in gyro.chunks(97).zip(accel.chunks(97)) {
        let rows = stream.push(engine.f32(), g, a, None, None).unwrap();
        positions.extend_from_slice(rows.position);
    }
    // f32 scans of different lengths round differently: the bound is f32's, over 10 s.
    let worst = positions
        .iter()
        .zip(&want.position)
        .map(|(g, w)| (*g - *w).length() / (1.0 + w.length()))
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn gyro_stream_in_chunks_equals_one_call() {
    let (gyro, _, _, _) = signals();
    let engine = Engine::cpu();
    for frame in [Frame::Body, Frame::World] {
        let mut want = vec![DQuat::IDENTITY; N];
        engine
            .f64()
            .integrate_gyro(&gyro, 0.01, cfg().initial, frame, &mut want)
            .unwrap();
        for &chunk in CHUNKS {
            let mut stream = imu::f64::GyroStream::new(cfg().initial, 0.01, frame).unwrap();
            let mut got = vec![DQuat::NAN; N];
            for (g, o) in gyro.chunks(chunk).zip(got.chunks_mut(chunk)) {
                stream.push(engine.f64(), g, o).unwrap();
            }
            let worst = worst_quat(&got, &want);
            assert!(worst < 1e-9, "{frame:?}, chunks of {chunk}: {worst}");
            assert_eq!(stream.orientation(), got[N - 1]);
        }
    }
}

#[test]
fn stream_errors_name_the_row_from_the_start_and_refuse_a_changing_layout() {
    let (gyro, accel, mag, _) = signals();
    let mut bad = accel.clone();
    bad[613] = DVec3::new(f64::NAN, 0.0, 0.0);
    let engine = Engine::cpu();
    for source in [
        StreamOrientation::Gyro,
        StreamOrientation::Filter(FilterKind::MADGWICK),
    ] {
        let mut stream = imu::f64::ImuStream::new(cfg(), source).unwrap();
        let mut err = None;
        for start in (0..N).step_by(100) {
            let r = stream.push(
                engine.f64(),
                &gyro[start..start + 100],
                &bad[start..start + 100],
                None,
                None,
            );
            if let Err(e) = r {
                err = Some(e);
                break;
            }
        }
        let e = err.expect("the NaN is refused");
        assert_eq!(e.row(), Some(613), "{source:?}: {e}");
        assert_eq!(e.field(), Some("accel"), "{source:?}: {e}");
    }
    let mut stream = imu::f64::ImuStream::new(cfg(), StreamOrientation::Gyro).unwrap();
    stream
        .push(
            engine.f64(),
            &gyro[..10],
            &accel[..10],
            Some(&mag[..10]),
            None,
        )
        .unwrap();
    let e = stream
        .push(engine.f64(), &gyro[10..20], &accel[10..20], None, None)
        .unwrap_err();
    assert!(
        matches!(e, Error::InvalidParameter { name: "mag", .. }),
        "{e}"
    );
    let mut given = imu::f64::ImuStream::new(cfg(), StreamOrientation::Given).unwrap();
    let e = given
        .push(engine.f64(), &[], &accel[..10], None, None)
        .unwrap_err();
    assert!(
        matches!(e, Error::InvalidParameter { name: "quats", .. }),
        "{e}"
    );
    let bad_dt = ImuConfig { dt: 0.0, ..cfg() };
    assert!(imu::f64::ImuStream::new(bad_dt, StreamOrientation::Gyro).is_err());
}

#[test]
fn a_failed_chunk_changes_nothing_and_the_stream_goes_on() {
    let (gyro, accel, mag, _) = signals();
    let mut bad = accel.clone();
    bad[450] = DVec3::new(0.0, f64::INFINITY, 0.0);
    let engine = Engine::cpu();
    for source in [
        StreamOrientation::Gyro,
        StreamOrientation::Filter(FilterKind::MADGWICK),
    ] {
        let want = one_call(source, true);
        let mut stream = imu::f64::ImuStream::new(cfg(), source).unwrap();
        let mut positions = Vec::new();
        for start in (0..N).step_by(250) {
            let end = start + 250;
            if start == 250 {
                // The same chunk with a bad sample first: refused, leaving no trace.
                let e = stream
                    .push(
                        engine.f64(),
                        &gyro[start..end],
                        &bad[start..end],
                        Some(&mag[start..end]),
                        None,
                    )
                    .unwrap_err();
                assert_eq!(e.row(), Some(450), "{source:?}: {e}");
                assert_eq!(stream.samples(), 250, "{source:?}");
            }
            let rows = stream
                .push(
                    engine.f64(),
                    &gyro[start..end],
                    &accel[start..end],
                    Some(&mag[start..end]),
                    None,
                )
                .unwrap();
            positions.extend_from_slice(rows.position);
        }
        assert!(worst_vec(&positions, &want.position) < 1e-9, "{source:?}");
    }
}

/// Each sample's own step, ±20 % around 10 ms (the step before sample 0 is sample 1's).
fn uneven_steps() -> Vec<f64> {
    let mut steps: Vec<f64> = (1..N)
        .map(|k| 0.01 * (1.0 + 0.2 * (((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0)))
        .collect();
    steps.insert(0, steps[0]);
    steps
}

#[test]
fn imu_stream_with_uneven_steps_in_chunks_equals_one_call() {
    let (gyro, accel, mag, quats) = signals();
    let steps = uneven_steps();
    let engine = Engine::cpu();
    let e = engine.f64();
    let sources = [
        StreamOrientation::Gyro,
        StreamOrientation::Given,
        StreamOrientation::Filter(FilterKind::MADGWICK),
        StreamOrientation::Filter(FilterKind::Mahony { kp: 0.5, ki: 0.1 }),
    ];
    for source in sources {
        // One call: the filter (if any) then the pipeline, both with the per-sample steps.
        let filtered;
        let orientation = match source {
            StreamOrientation::Gyro => Orientation::Gyro,
            StreamOrientation::Given => Orientation::Given(&quats[..]),
            StreamOrientation::Filter(kind) => {
                let fc = quatflux::filter::FilterConfig::new(kind, cfg().dt, cfg().frame);
                let mut state = [quatflux::filter::FilterState::<DQuat, DVec3>::new(
                    cfg().initial,
                )];
                let mut out = vec![DQuat::IDENTITY; N];
                let batch = quatflux::filter::Batch {
                    offsets: &[0, N],
                    gyro: &gyro,
                    accel: &accel,
                    mag: Some(&mag),
                };
                e.filter_steps(&fc, &batch, &steps, &mut state, &mut out)
                    .unwrap();
                filtered = out;
                Orientation::Given(&filtered[..])
            }
        };
        let mut want = ImuTrack::default();
        e.imu_steps(
            orientation,
            &gyro,
            &accel,
            Some(&mag),
            &cfg(),
            &steps,
            &mut want,
        )
        .unwrap();
        let mut even = ImuTrack::default();
        e.imu(orientation, &gyro, &accel, Some(&mag), &cfg(), &mut even)
            .unwrap();
        assert!(
            worst_vec(&even.position, &want.position) > 1e-3,
            "{source:?}: the steps must matter"
        );
        for chunk in [1, 7, N] {
            let mut stream = imu::f64::ImuStream::new(cfg(), source).unwrap();
            let (mut q, mut p) = (Vec::new(), Vec::new());
            for start in (0..N).step_by(chunk) {
                let end = (start + chunk).min(N);
                let given = matches!(source, StreamOrientation::Given);
                let rows = stream
                    .push_steps(
                        e,
                        if given { &[] } else { &gyro[start..end] },
                        &accel[start..end],
                        Some(&mag[start..end]),
                        given.then(|| &quats[start..end]),
                        Some(&steps[start..end]),
                    )
                    .unwrap();
                q.extend_from_slice(rows.orientation);
                p.extend_from_slice(rows.position);
            }
            let what = format!("{source:?}, chunks of {chunk}");
            assert!(worst_quat(&q, &want.orientation) < 1e-9, "{what}: q");
            assert!(worst_vec(&p, &want.position) < 1e-9, "{what}: p");
        }
    }
}

#[test]
fn even_and_uneven_chunks_mix_in_one_stream() {
    let (gyro, accel, _, _) = signals();
    // Chunks of 100 samples: even (dt) and uneven ones by turns.
    let mut steps = uneven_steps();
    for (c, chunk) in steps.chunks_mut(100).enumerate() {
        if c % 2 == 0 {
            chunk.fill(cfg().dt);
        }
    }
    let e = Engine::cpu();
    let mut want = ImuTrack::default();
    e.f64()
        .imu_steps(
            Orientation::Gyro,
            &gyro,
            &accel,
            None,
            &cfg(),
            &steps,
            &mut want,
        )
        .unwrap();
    let mut stream = imu::f64::ImuStream::new(cfg(), StreamOrientation::Gyro).unwrap();
    let mut p = Vec::new();
    for (c, start) in (0..N).step_by(100).enumerate() {
        let r = start..start + 100;
        let s = (c % 2 == 1).then(|| &steps[r.clone()]);
        let rows = stream
            .push_steps(e.f64(), &gyro[r.clone()], &accel[r], None, None, s)
            .unwrap();
        p.extend_from_slice(rows.position);
    }
    assert!(worst_vec(&p, &want.position) < 1e-9);
}

#[test]
fn gyro_stream_with_uneven_steps_in_chunks_equals_one_call() {
    let (gyro, _, _, _) = signals();
    let steps = uneven_steps();
    let engine = Engine::cpu();
    let (g32, want32) = {
        let g: Vec<Vec3> = gyro.iter().map(|v| v.as_vec3()).collect();
        let mut w = vec![Quat::IDENTITY; N];
        engine
            .f32()
            .integrate_gyro_steps(&g, &steps, cfg().initial.as_quat(), Frame::Body, &mut w)
            .unwrap();
        (g, w)
    };
    for frame in [Frame::Body, Frame::World] {
        let mut want = vec![DQuat::IDENTITY; N];
        engine
            .f64()
            .integrate_gyro_steps(&gyro, &steps, cfg().initial, frame, &mut want)
            .unwrap();
        // The reference: q_k = q_{k−1} ⊗ exp(ω_k·dt_k) (body) or exp(ω_k·dt_k) ⊗ q_{k−1} (world).
        let mut q = cfg().initial;
        for k in 0..N {
            let dq = DQuat::from_scaled_axis(gyro[k] * steps[k]);
            q = match frame {
                Frame::Body => q * dq,
                Frame::World => dq * q,
            }
            .normalize();
            assert!(worst_quat(&[want[k]], &[q]) < 1e-9, "{frame:?} row {k}");
        }
        for chunk in [1, 7, N] {
            let mut stream = imu::f64::GyroStream::new(cfg().initial, 0.01, frame).unwrap();
            let mut got = vec![DQuat::NAN; N];
            for ((g, s), o) in gyro
                .chunks(chunk)
                .zip(steps.chunks(chunk))
                .zip(got.chunks_mut(chunk))
            {
                stream.push_steps(engine.f64(), g, s, o).unwrap();
            }
            let worst = worst_quat(&got, &want);
            assert!(worst < 1e-9, "{frame:?}, chunks of {chunk}: {worst}");
        }
    }
    // f32 follows f64 to its rounding.
    let mut want = vec![DQuat::IDENTITY; N];
    engine
        .f64()
        .integrate_gyro_steps(&gyro, &steps, cfg().initial, Frame::Body, &mut want)
        .unwrap();
    let up: Vec<DQuat> = want32.iter().map(|q| q.as_dquat()).collect();
    assert!(worst_quat(&up, &want) < 1e-4);
    let mut stream = imu::f32::GyroStream::new(cfg().initial.as_quat(), 0.01, Frame::Body).unwrap();
    let mut bad = steps.clone();
    bad[5] = -1.0;
    let mut out = vec![Quat::IDENTITY; N];
    let err = stream
        .push_steps(engine.f32(), &g32, &bad, &mut out)
        .unwrap_err();
    assert!(err.to_string().contains("row 5"), "{err}");
}
