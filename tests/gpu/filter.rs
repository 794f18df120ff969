//! The orientation filters on the GPU against their CPU twins.

use crate::common::angle_between;
use crate::{devices, f32v};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;

/// The orientation filters, one recording per GPU thread, against their CPU twins: a 100,000-sample
/// recording (both filters, with and without magnetometer), the known answer on the device, and
/// 1, 2 and 10,000 recordings of different lengths in one call; on the small-chunk device the
/// same calls cross many chunk windows with the states carried between them.
#[test]
fn the_orientation_filters_on_the_gpu_match_their_cpu_twins() {
    use crate::common::{filter_recording, heading_error, tilt_error};
    use quatflux::filter::{
        Batch, FilterConfig, FilterKind, FilterState, f32 as cpu32, f64 as cpu64,
    };
    use quatflux::imu::EarthFrame;
    let dt = 0.01;
    let bias = DVec3::new(0.005, -0.004, 0.003);
    let noise = (0.01, 0.05, 0.5);
    let long = filter_recording(100_000, dt, 0.2, bias, noise, 21);
    let (g, a, m) = (f32v(&long.gyro), f32v(&long.accel), f32v(&long.mag));
    let start = long.truth[0];
    for d in devices() {
        for gpu in [&d.full, &d.small] {
            for kind in [
                FilterKind::MADGWICK,
                FilterKind::Mahony { kp: 0.5, ki: 0.1 },
            ] {
                for frame in [EarthFrame::Enu, EarthFrame::Ned] {
                    let cfg = FilterConfig::new(kind, dt, frame);
                    // The same sensor readings in NED: ENU → NED is a half turn about (1, 1, 0).
                    let start = match frame {
                        EarthFrame::Ned => {
                            DQuat::from_axis_angle(
                                DVec3::new(1.0, 1.0, 0.0).normalize(),
                                std::f64::consts::PI,
                            ) * start
                        }
                        _ => start,
                    };
                    for mag in [true, false] {
                        let batch = Batch {
                            offsets: &[0, g.len()],
                            gyro: &g,
                            accel: &a,
                            mag: mag.then_some(&m[..]),
                        };
                        let mut got = vec![Quat::NAN; g.len()];
                        let mut s = [FilterState::<Quat, Vec3>::new(start.as_quat())];
                        gpu.filter(&cfg, &batch, &mut s, &mut got).unwrap();
                        let mut cpu = vec![Quat::NAN; g.len()];
                        let mut sc = [FilterState::<Quat, Vec3>::new(start.as_quat())];
                        cpu32::run(&cfg, &batch, &mut sc, &mut cpu).unwrap();
                        let mut want = vec![DQuat::NAN; g.len()];
                        let mut s64 = [FilterState::<DQuat, DVec3>::new(start)];
                        let b64 = Batch {
                            offsets: &[0, g.len()],
                            gyro: &long.gyro,
                            accel: &long.accel,
                            mag: mag.then_some(&long.mag[..]),
                        };
                        cpu64::run(&cfg, &b64, &mut s64, &mut want).unwrap();
                        let worst = |x: &[Quat]| {
                            // A NaN anywhere makes the worst NaN (f64::max would skip it).
                            x.iter()
                                .zip(&want)
                                .map(|(q, w)| angle_between(q.as_dquat(), *w))
                                .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m })
                        };
                        // Every output a unit quaternion (a kernel cut short leaves zeros).
                        let short = got.iter().position(|q| (q.length() - 1.0).abs() > 1e-5);
                        assert_eq!(short, None, "{}: a non-unit output", gpu.adapter());
                        let (wg, wc) = (worst(&got), worst(&cpu));
                        // Both f32 paths stay within 1e-4 rad of the f64 reference over 100,000
                        // samples where the filter observes every axis (with the magnetometer): it
                        // contracts rounding errors instead of accumulating them. Without it the
                        // heading is unobserved and its rounding accumulates as in a plain gyro
                        // chain: 1e-3 rad, and the tilt alone within 1e-4.
                        let bound = if mag { 1e-4 } else { 1e-3 };
                        assert!(
                            wg < bound && wc < bound,
                            "{}: {kind:?} {frame:?} mag {mag}: GPU {wg:.2e}, CPU f32 {wc:.2e} rad",
                            gpu.adapter()
                        );
                        let tilt = got
                            .iter()
                            .zip(&want)
                            .map(|(q, w)| tilt_error(*w, q.as_dquat()))
                            .fold(0.0, f64::max);
                        assert!(
                            tilt < 1e-4,
                            "{}: {kind:?} {frame:?} mag {mag}: tilt {tilt:.2e} rad",
                            gpu.adapter()
                        );
                        assert!(
                            angle_between(s[0].q.as_dquat(), s64[0].q) < bound,
                            "final state {:?} vs {:?}",
                            s[0],
                            s64[0]
                        );
                        if frame == EarthFrame::Enu && mag {
                            // The known answer, on the device: tilt < 1°, heading < 2° after 20 s.
                            for (t, q) in long.truth.iter().zip(&got).skip(2000) {
                                assert!(tilt_error(*t, q.as_dquat()).to_degrees() < 1.0);
                                assert!(heading_error(*t, q.as_dquat()).to_degrees() < 2.0);
                            }
                        }
                    }
                }
            }
            // 1, 2 and 10,000 recordings of different lengths (some empty) in one call.
            let cfg = FilterConfig::new(FilterKind::MADGWICK, dt, EarthFrame::Enu);
            for lengths in [
                vec![1234],
                vec![700, 3],
                (0..10_000).map(|i| (i * 7919) % 53).collect::<Vec<usize>>(),
            ] {
                let mut offsets = vec![0];
                for n in &lengths {
                    offsets.push(offsets.last().unwrap() + n);
                }
                let total = *offsets.last().unwrap();
                // Each recording a different stretch of the long one.
                let pick = |v: &[Vec3]| -> Vec<Vec3> {
                    lengths
                        .iter()
                        .enumerate()
                        .flat_map(|(i, &n)| v[(i * 13) % 1000..][..n].to_vec())
                        .collect()
                };
                let (gi, ai, mi) = (pick(&g), pick(&a), pick(&m));
                let batch = Batch {
                    offsets: &offsets,
                    gyro: &gi,
                    accel: &ai,
                    mag: Some(&mi),
                };
                let init: Vec<FilterState<Quat, Vec3>> = (0..lengths.len())
                    .map(|i| FilterState::<Quat, Vec3>::new(Quat::from_rotation_x(0.01 * i as f32)))
                    .collect();
                let (mut sg, mut sc) = (init.clone(), init);
                let (mut og, mut oc) = (vec![Quat::NAN; total], vec![Quat::NAN; total]);
                gpu.filter(&cfg, &batch, &mut sg, &mut og).unwrap();
                cpu32::run(&cfg, &batch, &mut sc, &mut oc).unwrap();
                let worst = og
                    .iter()
                    .zip(&oc)
                    .map(|(x, y)| angle_between(x.as_dquat(), y.as_dquat()))
                    .fold(0.0, f64::max);
                assert!(
                    worst < 1e-5,
                    "{}: {} recordings: {worst:.2e} rad",
                    gpu.adapter(),
                    lengths.len()
                );
                for (x, y) in sg.iter().zip(&sc) {
                    assert!(angle_between(x.q.as_dquat(), y.q.as_dquat()) < 1e-5);
                }
            }
            // Bad input: the CPU engine's error, naming the recording and row.
            let mut bad = g[..100].to_vec();
            bad[57].z = f32::INFINITY;
            let batch = Batch {
                offsets: &[0, 50, 100],
                gyro: &bad,
                accel: &a[..100],
                mag: None,
            };
            let mut s = vec![FilterState::<Quat, Vec3>::new(Quat::IDENTITY); 2];
            let e = gpu
                .filter(&cfg, &batch, &mut s, &mut vec![Quat::IDENTITY; 100])
                .unwrap_err();
            assert_eq!(
                e,
                Error::InRecording {
                    index: 1,
                    source: Box::new(Error::NonFinite {
                        field: "gyro",
                        row: 7
                    })
                }
            );
        }
    }
}
