//! The IMU pipeline on the GPU: one long recording through the scans, many short ones batched.

use crate::common::{angle_between, gaussian_dvec3s};
use crate::{devices, f32q, f32v, smooth_rates};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;
use quatflux::cpu::f64 as c64;

#[test]
fn the_imu_pipeline_on_the_gpu_recovers_an_analytic_motion_and_matches_the_cpu_path() {
    use crate::common::{M_EARTH, Motion, sensors};
    use quatflux::imu::{EarthFrame, ImuConfig, Orientation, process, process_f64};
    let m = Motion {
        q0: DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.2, 0.4),
        omega: DVec3::new(0.3, -0.2, 0.5),
    };
    let to32 = |v: &[DVec3]| v.iter().map(|x| x.as_vec3()).collect::<Vec<Vec3>>();
    for d in devices() {
        // Small chunks (1000 rows) so the running orientation, velocity and position cross chunks.
        for (gpu, n, dt) in [(&d.small, 3_517, 0.002), (&d.full, 10_001, 0.001)] {
            let frame = EarthFrame::Ned;
            let (gyro, accel, mag) = sensors(&m, n, dt, frame, 9.80665);
            let cfg = ImuConfig {
                dt,
                initial: m.q(-dt),
                v0: m.v(0.0),
                p0: m.p(0.0),
                frame,
                ..Default::default()
            };
            let t = |k: usize| k as f64 * dt;
            let reference =
                process_f64(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg).unwrap();
            let got = gpu
                .imu(
                    Orientation::Gyro,
                    &to32(&gyro),
                    &to32(&accel),
                    Some(&to32(&mag)),
                    &cfg,
                )
                .unwrap();
            let cpu32 = process(
                Orientation::Gyro,
                &to32(&gyro),
                &to32(&accel),
                Some(&to32(&mag)),
                &cfg,
            )
            .unwrap();
            let err = |a: &[Vec3], b: &[DVec3]| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x.as_dvec3() - *y).length())
                    .fold(0.0, f64::max)
            };
            let q_err = (0..n)
                .map(|k| angle_between(got.orientation[k].as_dquat(), m.q(t(k))))
                .fold(0.0, f64::max);
            // f32 throughout (see tests/imu.rs for where the f32 error comes from): the GPU is held
            // to the f32 CPU path's bounds for 10 s at 1 kHz.
            assert!(q_err < 2e-4, "{} orientation {q_err:e}", gpu.adapter());
            assert!(
                err(&got.accel, &reference.accel) < 2e-3,
                "{} accel {:e}",
                gpu.adapter(),
                err(&got.accel, &reference.accel)
            );
            assert!(
                err(&got.velocity, &reference.velocity) < 1e-2,
                "{} velocity {:e}",
                gpu.adapter(),
                err(&got.velocity, &reference.velocity)
            );
            assert!(
                err(&got.position, &reference.position) < 3e-2,
                "{} position {:e}",
                gpu.adapter(),
                err(&got.position, &reference.position)
            );
            assert!(
                got.mag
                    .as_ref()
                    .unwrap()
                    .iter()
                    .all(|x| (x.as_dvec3() - M_EARTH).length() < 1e-4)
            );
            // And near the f32 CPU path.
            assert!(
                err(
                    &got.position,
                    &cpu32
                        .position
                        .iter()
                        .map(|p| p.as_dvec3())
                        .collect::<Vec<_>>()
                ) < 3e-2
            );
            // Orientation given per sample: the earth-frame stages alone.
            let given: Vec<Quat> = (0..n).map(|k| m.q(t(k)).as_quat()).collect();
            let g = gpu
                .imu(Orientation::Given(&given), &[], &to32(&accel), None, &cfg)
                .unwrap();
            assert!(
                err(&g.position, &reference.position) < 1e-2,
                "{} given {:e}",
                gpu.adapter(),
                err(&g.position, &reference.position)
            );
            assert!(g.mag.is_none());
        }
        // A bad row is named as the CPU path names it.
        let mut accel = vec![Vec3::Z; 2500];
        accel[1999] = Vec3::new(0.0, f32::NAN, 0.0);
        let cfg = ImuConfig::default();
        assert_eq!(
            d.small
                .imu(
                    Orientation::Gyro,
                    &vec![Vec3::ZERO; 2500],
                    &accel,
                    None,
                    &cfg
                )
                .unwrap_err(),
            Error::NonFinite {
                field: "accel",
                row: 1999
            }
        );
    }
}

#[test]
fn many_imu_recordings_in_one_gpu_call() {
    use quatflux::imu::{ImuConfig, Orientation, Recording, process_f64};
    // Short ones (batched, one per thread) and one longer than BATCH_MAX (the scans), with and
    // without magnetometer, integrated or given orientations, each its own settings.
    let lengths = [
        1usize,
        2,
        2049,
        1000,
        5000,
        0,
        7,
        quatflux::gpu::BATCH_MAX + 3000,
        300,
    ];
    // gyro, accelerometer, magnetometer, orientation
    type Sensors<V, Q> = (Vec<V>, Vec<V>, Vec<V>, Vec<Q>);
    let data: Vec<Sensors<DVec3, DQuat>> = lengths
        .iter()
        .enumerate()
        .map(|(i, &n)| {
            let w = smooth_rates(n, i as u64);
            let mut q = vec![DQuat::IDENTITY; n];
            let mut dq = vec![DQuat::IDENTITY; n];
            c64::gyro_to_delta(&w, 0.005, &mut dq).unwrap();
            c64::prefix_product_sequential(&dq, DQuat::IDENTITY, quatflux::Frame::Body, &mut q)
                .unwrap();
            (
                w,
                gaussian_dvec3s(i as u64, n),
                gaussian_dvec3s(100 + i as u64, n),
                q,
            )
        })
        .collect();
    let f32data: Vec<Sensors<Vec3, Quat>> = data
        .iter()
        .map(|(w, a, m, q)| (f32v(w), f32v(a), f32v(m), f32q(q)))
        .collect();
    let config = |i: usize| ImuConfig {
        dt: 0.005 * (1.0 + 0.1 * i as f64),
        initial: DQuat::from_rotation_z(0.1 * i as f64),
        v0: DVec3::new(0.1 * i as f64, 0.0, -0.2),
        p0: DVec3::new(1.0, i as f64, 0.0),
        frame: if i % 3 == 2 {
            quatflux::imu::EarthFrame::Ned
        } else {
            quatflux::imu::EarthFrame::Enu
        },
        ..Default::default()
    };
    let given = |i: usize| i % 4 == 3;
    let with_mag = |i: usize| i % 2 == 1;
    let recordings: Vec<Recording<'_>> = f32data
        .iter()
        .enumerate()
        .map(|(i, (w, a, m, q))| Recording {
            orientation: if given(i) {
                Orientation::Given(q)
            } else {
                Orientation::Gyro
            },
            gyro: if given(i) { &[] } else { w },
            accel: a,
            mag: with_mag(i).then_some(&m[..]),
            config: config(i),
            steps: None,
        })
        .collect();
    let cpu = quatflux::imu::process_many(&recordings).unwrap();
    for d in devices() {
        for gpu in [&d.small, &d.full] {
            let tracks = gpu.imu_many(&recordings).unwrap();
            for (i, t) in tracks.iter().enumerate() {
                let (w, a, m, q) = &data[i];
                let orientation = if given(i) {
                    Orientation::Given(&q[..])
                } else {
                    Orientation::Gyro
                };
                let want =
                    process_f64(orientation, w, a, with_mag(i).then_some(&m[..]), &config(i))
                        .unwrap();
                assert_eq!(t.position.len(), lengths[i]);
                assert_eq!(t.mag.is_some(), with_mag(i));
                // Against the f64 reference: random accelerations with gravity left in reach
                // 140 km in 165 s; f32 positions hold that to about 1e-6 relative (measured: the
                // batched kernel 5e-7, the scans 7e-7; the CPU f32 path, summing in f64, 1e-7):
                // within 2e-6 of the largest |p|, plus 1 mm.
                let worst = |x: &[Vec3]| {
                    x.iter()
                        .zip(&want.position)
                        .map(|(g, w)| (g.as_dvec3() - *w).length())
                        .fold(0.0, f64::max)
                };
                let (eg, ec) = (worst(&t.position), worst(&cpu[i].position));
                let scale = want.position.iter().map(|p| p.length()).fold(0.0, f64::max);
                assert!(
                    eg <= 2e-6 * scale + 1e-3,
                    "{} recording {i} ({} samples, |p| up to {scale:.0} m): GPU {eg:.2e} m (CPU f32 {ec:.2e} m)",
                    gpu.adapter(),
                    lengths[i]
                );
                for (k, (got, w)) in t.orientation.iter().zip(&want.orientation).enumerate() {
                    assert!(
                        angle_between(got.as_dquat(), *w) < 1e-4,
                        "recording {i} row {k}"
                    );
                }
                if let (Some(gm), Some(wm)) = (&t.mag, &want.mag) {
                    for (g, w) in gm.iter().zip(wm) {
                        assert!((g.as_dvec3() - *w).length() < 1e-4 * (1.0 + w.length()));
                    }
                }
            }
        }
        // The first bad recording in index order, with the CPU path's own error.
        let mut bad = f32data[4].1.clone();
        bad[17].y = f32::NAN;
        let mut broken = recordings.clone();
        broken[4].accel = &bad;
        let e = d.full.imu_many(&broken).unwrap_err();
        assert_eq!(
            e,
            Error::InRecording {
                index: 4,
                source: Box::new(Error::NonFinite {
                    field: "accel",
                    row: 17
                })
            }
        );
    }
}
