//! Per-sample time steps on the GPU (jittered timestamps): the gyro scan, the IMU pipeline, the
//! streams and the filters, against f64 references written here from the formulas
//! `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)`, `v_k = v_{k−1} + dt_k/2·(a_{k−1} + a_k)`,
//! `p_k = p_{k−1} + dt_k/2·(v_{k−1} + v_k)` (not from the code under test).

use crate::common::{angle_between, assert_track_near_f64, quat_diff_up_to_sign};
use crate::{SMALL_CHUNK, devices, f32q, f32v, poison_quat, say, smooth_rates};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;
use quatflux::imu::{EarthFrame, ImuConfig, ImuTrack, Orientation};

/// ±20 % jitter around `dt`, as real loggers stamp samples: integer nanoseconds, each step
/// `dt·(1 + 0.2·u)` with u spread over [−1, 1); `steps[0]` = t_1 − t_0, as the command makes it.
fn jittered_steps(n: usize, dt: f64) -> Vec<f64> {
    let mut t_ns = vec![1_700_000_000_000_000_000i64];
    for k in 1..n.max(2) {
        let u = ((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0;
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

/// The sample times of `steps`, from 0 at sample 0.
fn times(steps: &[f64]) -> Vec<f64> {
    let mut t = vec![0.0; steps.len()];
    for k in 1..steps.len() {
        t[k] = t[k - 1] + steps[k];
    }
    t
}

/// The rules written out in f64, one sample after another: the orientation integrated from the
/// gyro (or given), `a_k = q_k ⊗ f_k ⊗ q_k* − g`, the two trapezoid sums with dt_k, the field.
fn reference(
    given: Option<&[DQuat]>,
    gyro: &[DVec3],
    accel: &[DVec3],
    mag: Option<&[DVec3]>,
    steps: &[f64],
    cfg: &ImuConfig,
) -> ImuTrack<DQuat, DVec3> {
    let mut t = ImuTrack {
        mag: mag.map(|_| Vec::new()),
        ..Default::default()
    };
    let (mut q, mut v, mut p) = (cfg.initial, cfg.v0, cfg.p0);
    let g = cfg.frame.gravity_reading(cfg.gravity);
    for k in 0..accel.len() {
        let dt = steps[k];
        q = match given {
            Some(g) => g[k].normalize(),
            None => (q * DQuat::from_scaled_axis(gyro[k] * dt)).normalize(),
        };
        let a = q * accel[k] - g;
        if k > 0 {
            let v_next = v + (t.accel[k - 1] + a) * (0.5 * dt);
            p += (v + v_next) * (0.5 * dt);
            v = v_next;
        }
        t.orientation.push(q);
        t.accel.push(a);
        t.velocity.push(v);
        t.position.push(p);
        if let (Some(out), Some(m)) = (t.mag.as_mut(), mag) {
            out.push(q * m[k]);
        }
    }
    t
}

/// The gyro chain alone: `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)` (body) or `exp(ω_k·dt_k) ⊗ q_{k−1}`.
fn chain_reference(
    w: &[DVec3],
    steps: &[f64],
    initial: DQuat,
    frame: quatflux::Frame,
) -> Vec<DQuat> {
    let mut q = initial;
    w.iter()
        .zip(steps)
        .map(|(w, &dt)| {
            let dq = DQuat::from_scaled_axis(*w * dt);
            q = match frame {
                quatflux::Frame::Body => q * dq,
                quatflux::Frame::World => dq * q,
            }
            .normalize();
            q
        })
        .collect()
}

/// The largest |got − want| of two vector columns (a NaN, an element never written, is the worst).
fn worst(got: &[Vec3], want: &[DVec3]) -> f64 {
    got.iter()
        .zip(want)
        .map(|(g, w)| (g.as_dvec3() - *w).length())
        .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m })
}

#[test]
fn gyro_integration_with_jittered_steps_follows_the_f64_chain() {
    use quatflux::Frame;
    for d in devices() {
        for (gpu, sizes) in [
            (
                &d.small,
                &[0, 1, 2, 999, 1000, 1001, 3 * SMALL_CHUNK + 17][..],
            ),
            (&d.full, &[2047, 2048, 2049, 5 * 2048 + 3, 100_000][..]),
        ] {
            for &n in sizes {
                for frame in [Frame::Body, Frame::World] {
                    let w = smooth_rates(n, n as u64);
                    let steps = jittered_steps(n, 0.005);
                    let initial = DQuat::from_rotation_x(0.4);
                    let want = chain_reference(&w, &steps, initial, frame);
                    let mut got = poison_quat(n);
                    gpu.integrate_gyro_steps(&f32v(&w), &steps, initial.as_quat(), frame, &mut got)
                        .unwrap();
                    for k in 0..n {
                        // The bound of the uniform scan (tests/gpu/scan.rs): f32 rounding of a
                        // tree of products grows like log n, plus the inputs' own rounding, which
                        // now includes the f32 step (relative 6e-8, far below the rest).
                        let bound = 2e-6 + 1e-7 * ((k + 1) as f64).sqrt();
                        let e = angle_between(got[k].as_dquat(), want[k]);
                        assert!(
                            e <= bound,
                            "{} {frame:?} n={n} row {k}: {e:e} > {bound:e}",
                            gpu.adapter()
                        );
                    }
                }
            }
        }
        // A bad step is named by its row, as the CPU names it; the lengths must agree.
        let w = f32v(&smooth_rates(3000, 1));
        let mut steps = jittered_steps(3000, 0.005);
        steps[2345] = f64::NAN;
        let mut out = poison_quat(3000);
        let e = d
            .small
            .integrate_gyro_steps(&w, &steps, Quat::IDENTITY, Frame::Body, &mut out)
            .unwrap_err();
        assert!(e.to_string().contains("row 2345"), "{e}");
        let e = d
            .small
            .integrate_gyro_steps(&w, &steps[1..], Quat::IDENTITY, Frame::Body, &mut out)
            .unwrap_err();
        assert!(matches!(e, Error::LengthMismatch { .. }), "{e}");
    }
}

#[test]
fn the_imu_pipeline_with_jittered_steps_follows_the_f64_formulas() {
    use crate::common::Motion;
    let m = Motion {
        q0: DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.2, 0.4),
        omega: DVec3::new(0.3, -0.2, 0.5),
    };
    for d in devices() {
        // The sizes and rates of the uniform test (tests/gpu/imu.rs): small chunks (1000 rows)
        // so that the orientation, velocity and position cross chunks; 10 s at 1 kHz.
        for (gpu, n, dt) in [(&d.small, 3_517, 0.002), (&d.full, 10_001, 0.001)] {
            let frame = EarthFrame::Ned;
            let steps = jittered_steps(n, dt);
            let t = times(&steps);
            // The motion sampled at the jittered times: the sensors read ω, q(t_k), a(t_k).
            let gyro = vec![m.omega; n];
            let reading = frame.gravity_reading(9.80665);
            let accel: Vec<DVec3> = t
                .iter()
                .map(|&t| m.q(t).conjugate() * (m.a(t) + reading))
                .collect();
            let mag: Vec<DVec3> = t
                .iter()
                .map(|&t| m.q(t).conjugate() * crate::common::M_EARTH)
                .collect();
            let cfg = ImuConfig {
                dt: 0.5, // not used with steps
                initial: m.q(-steps[0]),
                v0: m.v(0.0),
                p0: m.p(0.0),
                frame,
                ..Default::default()
            };
            let want = reference(None, &gyro, &accel, Some(&mag), &steps, &cfg);
            let got = gpu
                .imu_steps(
                    Orientation::Gyro,
                    &f32v(&gyro),
                    &f32v(&accel),
                    Some(&f32v(&mag)),
                    &cfg,
                    &steps,
                )
                .unwrap();
            // The f32 bounds of today's tests (tests/common F32_BOUNDS: 2e-4 rad, 2e-3 m/s²,
            // 1e-2 m/s, 3e-2 m for 10 s at 1 kHz), which the uniform GPU test holds the GPU to:
            // the steps change neither the number of f32 operations nor their sizes.
            assert_track_near_f64(&got, &want, &format!("{} imu_steps n={n}", gpu.adapter()));
            // The tracks are those of the motion (the reference is not trivially near the GPU).
            assert!(angle_between(want.orientation[n - 1], m.q(t[n - 1])) < 1e-9);
            assert!((want.position[n - 1] - m.p(t[n - 1])).length() < 1e-3);
            // What the f32 steps on the device cost: the same formulas with the steps rounded to
            // f32 differ from the exact ones by a negligible part of the bounds above.
            let rounded: Vec<f64> = steps.iter().map(|&s| s as f32 as f64).collect();
            let r32 = reference(None, &gyro, &accel, Some(&mag), &rounded, &cfg);
            let step_cost = |a: &[DVec3], b: &[DVec3]| {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (*x - *y).length())
                    .fold(0.0, f64::max)
            };
            let (dq, dv, dp) = (
                (0..n)
                    .map(|k| angle_between(r32.orientation[k], want.orientation[k]))
                    .fold(0.0, f64::max),
                step_cost(&r32.velocity, &want.velocity),
                step_cost(&r32.position, &want.position),
            );
            say(&format!(
                "f32 steps, n={n}: orientation {dq:.1e} rad, velocity {dv:.1e} m/s, position {dp:.1e} m \
                 (GPU against f64: position {:.1e} m)",
                worst(&got.position, &want.position)
            ));
            assert!(dq < 2e-7 && dv < 1e-5 && dp < 3e-5, "{dq:e} {dv:e} {dp:e}");
            // Orientation given per sample: the steps reach the sums alone.
            let given: Vec<DQuat> = t.iter().map(|&t| m.q(t)).collect();
            let want = reference(Some(&given), &[], &accel, None, &steps, &cfg);
            let got = gpu
                .imu_steps(
                    Orientation::Given(&f32q(&given)),
                    &[],
                    &f32v(&accel),
                    None,
                    &cfg,
                    &steps,
                )
                .unwrap();
            assert_track_near_f64(&got, &want, &format!("{} given n={n}", gpu.adapter()));
        }
        // A bad step is named by its row; a bad sample too, as the CPU path names them.
        let n = 2500;
        let (g, a) = (vec![Vec3::ZERO; n], vec![Vec3::Z; n]);
        let mut steps = jittered_steps(n, 0.01);
        steps[1999] = 0.0;
        let cfg = ImuConfig::default();
        let e = d
            .small
            .imu_steps(Orientation::Gyro, &g, &a, None, &cfg, &steps)
            .unwrap_err();
        assert!(e.to_string().contains("row 1999"), "{e}");
        let steps = jittered_steps(n, 0.01);
        let mut bad = a.clone();
        bad[1234] = Vec3::new(0.0, f32::NAN, 0.0);
        assert_eq!(
            d.small
                .imu_steps(Orientation::Gyro, &g, &bad, None, &cfg, &steps)
                .unwrap_err(),
            Error::NonFinite {
                field: "accel",
                row: 1234
            }
        );
    }
}

#[test]
fn steps_all_equal_to_dt_give_the_uniform_gpu_result() {
    for d in devices() {
        for (gpu, n) in [(&d.small, 3 * SMALL_CHUNK + 7), (&d.full, 20_000)] {
            let gyro = f32v(&smooth_rates(n, 5));
            let accel = f32v(&crate::common::gaussian_dvec3s(6, n));
            let mag = f32v(&crate::common::gaussian_dvec3s(7, n));
            let cfg = ImuConfig {
                dt: 0.005,
                initial: DQuat::from_rotation_y(0.3),
                v0: DVec3::new(0.5, -1.0, 0.0),
                ..Default::default()
            };
            let steps = vec![cfg.dt; n];
            let uniform = gpu
                .imu(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg)
                .unwrap();
            let stepped = gpu
                .imu_steps(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg, &steps)
                .unwrap();
            // The same kernels with dt read from the steps instead of the parameters: the same
            // f32 operations on the same values (dt as f32, then ω·dt and dt/2 on the device),
            // so the results agree to f32 rounding of each value (measured: bit for bit).
            let near = |a: &[Vec3], b: &[Vec3], what: &str| {
                for (k, (x, y)) in a.iter().zip(b).enumerate() {
                    assert!(
                        (*x - *y).length() <= 1e-6 * (1.0 + y.length()),
                        "{} {what} row {k}: {x} vs {y}",
                        gpu.adapter()
                    );
                }
            };
            for (k, (x, y)) in stepped
                .orientation
                .iter()
                .zip(&uniform.orientation)
                .enumerate()
            {
                let e = quat_diff_up_to_sign(x.as_dquat(), y.as_dquat());
                assert!(e <= 1e-6, "{} q row {k}: {e:e}", gpu.adapter());
            }
            near(&stepped.accel, &uniform.accel, "a");
            near(&stepped.velocity, &uniform.velocity, "v");
            near(&stepped.position, &uniform.position, "p");
            near(
                stepped.mag.as_ref().unwrap(),
                uniform.mag.as_ref().unwrap(),
                "m",
            );
            let (mut a, mut b) = (poison_quat(n), poison_quat(n));
            let (q0, frame) = (Quat::from_rotation_z(0.2), quatflux::Frame::World);
            // integrate_gyro takes dt as f32, and the steps (f64) reach the scan as df32 pairs:
            // equal steps are the f32 dt here.
            let steps32 = vec![cfg.dt as f32 as f64; n];
            gpu.integrate_gyro(&gyro, cfg.dt as f32, q0, frame, &mut a)
                .unwrap();
            gpu.integrate_gyro_steps(&gyro, &steps32, q0, frame, &mut b)
                .unwrap();
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                let e = quat_diff_up_to_sign(x.as_dquat(), y.as_dquat());
                assert!(e <= 1e-6, "{} integrate row {k}: {e:e}", gpu.adapter());
            }
            let identical = a == b && stepped.position == uniform.position;
            say(&format!(
                "{}: steps equal to dt, bit-identical to the uniform path: {identical}",
                gpu.adapter()
            ));
        }
    }
}

/// Engines on every adapter, with small chunks, for the streams (which take an engine facade).
fn small_chunk_engines() -> Vec<quatflux::Engine> {
    use quatflux::gpu::{Gpu, GpuOptions};
    if devices().is_empty() {
        return Vec::new();
    }
    let options = GpuOptions {
        poison_outputs: true,
        chunk_rows: Some(SMALL_CHUNK),
        ..Default::default()
    };
    Gpu::adapters(&options)
        .into_iter()
        .map(|a| quatflux::Engine::from_gpu(Gpu::from_adapter(a, options.clone()).unwrap()))
        .collect()
}

#[test]
fn streams_with_steps_on_the_gpu_follow_one_call() {
    use quatflux::imu::StreamOrientation;
    use quatflux::imu::f32::{GyroStream, ImuStream};
    let n = 3 * SMALL_CHUNK + 321;
    let steps = jittered_steps(n, 0.01);
    let gyro = f32v(&smooth_rates(n, 11));
    let accel: Vec<Vec3> = f32v(&crate::common::gaussian_dvec3s(12, n))
        .iter()
        .map(|a| *a * 0.3 + Vec3::new(0.0, 0.0, 9.8))
        .collect();
    let mag = f32v(&crate::common::gaussian_dvec3s(13, n));
    let cfg = ImuConfig {
        dt: 0.01,
        initial: DQuat::from_rotation_x(0.3),
        v0: DVec3::new(0.2, 0.0, -0.1),
        ..Default::default()
    };
    // Chunks of every kind: one sample, a workgroup ±1, across the 1000-row chunks of the device.
    let cuts = [0, 1, 256, 513, 1513, 2999, 3000, 3001, n];
    for engine in small_chunk_engines() {
        let gpu = engine.gpu().expect("a GPU engine");
        let f = engine.f32();
        assert!(f.on_gpu());
        let mut want = ImuTrack::default();
        f.imu_steps(
            Orientation::Gyro,
            &gyro,
            &accel,
            Some(&mag),
            &cfg,
            &steps,
            &mut want,
        )
        .unwrap();
        let mut stream = ImuStream::new(cfg, StreamOrientation::Gyro).unwrap();
        let mut got: ImuTrack<Quat, Vec3> = ImuTrack {
            mag: Some(Vec::new()),
            ..Default::default()
        };
        for w in cuts.windows(2) {
            let r = w[0]..w[1];
            let rows = stream
                .push_steps(
                    f,
                    &gyro[r.clone()],
                    &accel[r.clone()],
                    Some(&mag[r.clone()]),
                    None,
                    Some(&steps[r]),
                )
                .unwrap();
            got.orientation.extend_from_slice(rows.orientation);
            got.accel.extend_from_slice(rows.accel);
            got.velocity.extend_from_slice(rows.velocity);
            got.position.extend_from_slice(rows.position);
            got.mag
                .as_mut()
                .unwrap()
                .extend_from_slice(rows.mag.unwrap());
        }
        // The stream restarts its scan and sums at every seam from the carried f32 orientation,
        // velocity and position (one call carries them through its trees): the same values to
        // f32 rounding. Orientation: the scan's own bound (tests/gpu/scan.rs), 2e-6 + 1e-7·√n;
        // a and m turn with it (2·angle·|input|, doubled); v and p (here up to 320 m/s and
        // 4.7 km): 1e-6 of the largest value, about 16 f32 ulps (measured 2e-7: 3 ulps).
        let up = |v: &[Vec3]| v.iter().map(|x| x.as_dvec3()).collect::<Vec<_>>();
        let big = |v: &[Vec3]| v.iter().map(|x| x.length() as f64).fold(0.0, f64::max);
        let q = got
            .orientation
            .iter()
            .zip(&want.orientation)
            .map(|(a, b)| angle_between(a.as_dquat(), b.as_dquat()))
            .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m });
        let (ea, ev, ep, em) = (
            worst(&got.accel, &up(&want.accel)),
            worst(&got.velocity, &up(&want.velocity)),
            worst(&got.position, &up(&want.position)),
            worst(got.mag.as_ref().unwrap(), &up(want.mag.as_ref().unwrap())),
        );
        say(&format!(
            "{}: stream vs one call: q {q:.1e} rad, a {ea:.1e}, v {ev:.1e}, p {ep:.1e}, m {em:.1e}",
            gpu.adapter()
        ));
        assert_eq!(got.position.len(), n);
        let q_bound = 2e-6 + 1e-7 * (n as f64).sqrt();
        assert!(q < q_bound, "{} q {q:e}", gpu.adapter());
        assert!(
            ea < 4.0 * q_bound * big(&accel),
            "{} a {ea:e}",
            gpu.adapter()
        );
        assert!(em < 4.0 * q_bound * big(&mag), "{} m {em:e}", gpu.adapter());
        assert!(
            ev < 1e-6 * big(&want.velocity),
            "{} v {ev:e}",
            gpu.adapter()
        );
        assert!(
            ep < 1e-6 * big(&want.position),
            "{} p {ep:e}",
            gpu.adapter()
        );
        // The gyro stream: chunk after chunk, the one call's orientations.
        let mut one = poison_quat(n);
        f.integrate_gyro_steps(
            &gyro,
            &steps,
            Quat::IDENTITY,
            quatflux::Frame::Body,
            &mut one,
        )
        .unwrap();
        let mut stream = GyroStream::new(Quat::IDENTITY, 0.01, quatflux::Frame::Body).unwrap();
        let mut chunked = poison_quat(n);
        for w in cuts.windows(2) {
            let r = w[0]..w[1];
            stream
                .push_steps(f, &gyro[r.clone()], &steps[r.clone()], &mut chunked[r])
                .unwrap();
        }
        for (k, (a, b)) in chunked.iter().zip(&one).enumerate() {
            // Each seam starts a new tree from the carried orientation: f32 rounding of a
            // product chain of 4,000 terms (the scan's own bound, 2e-6 + 1e-7·√k).
            let e = angle_between(a.as_dquat(), b.as_dquat());
            assert!(
                e < 2e-6 + 1e-7 * ((k + 1) as f64).sqrt(),
                "{} row {k}: {e:e}",
                gpu.adapter()
            );
        }
        // A filter stream on the GPU takes the steps too.
        let mut filtered = ImuStream::new(
            cfg,
            StreamOrientation::Filter(quatflux::filter::FilterKind::MADGWICK),
        )
        .unwrap();
        for w in cuts.windows(2) {
            let r = w[0]..w[1];
            let rows = filtered
                .push_steps(
                    f,
                    &gyro[r.clone()],
                    &accel[r.clone()],
                    None,
                    None,
                    Some(&steps[r]),
                )
                .unwrap();
            assert!(
                rows.orientation
                    .iter()
                    .all(|q| (q.length() - 1.0).abs() < 1e-5)
            );
        }
    }
}

#[test]
fn the_filters_with_jittered_steps_on_the_gpu_match_the_f64_step_filter() {
    use crate::common::filter_recording;
    use quatflux::filter::{
        Batch, FilterConfig, FilterKind, FilterState, f32 as cpu32, f64 as cpu64,
    };
    let n = 20_000;
    let rec = filter_recording(
        n,
        0.01,
        0.2,
        DVec3::new(0.005, -0.004, 0.003),
        (0.01, 0.05, 0.5),
        31,
    );
    let steps = jittered_steps(n, 0.01);
    let (g, a, m) = (f32v(&rec.gyro), f32v(&rec.accel), f32v(&rec.mag));
    let start = rec.truth[0];
    for d in devices() {
        // The full device runs each recording in one window; the small one in windows of 1000
        // samples, the state carried between them.
        for gpu in [&d.full, &d.small] {
            for kind in [
                FilterKind::MADGWICK,
                FilterKind::Mahony { kp: 0.5, ki: 0.1 },
            ] {
                for mag in [true, false] {
                    let cfg = FilterConfig::new(kind, 0.02, EarthFrame::Enu);
                    let offsets = [0, n];
                    let batch = Batch {
                        offsets: &offsets,
                        gyro: &g,
                        accel: &a,
                        mag: mag.then_some(&m[..]),
                    };
                    let mut got = poison_quat(n);
                    let mut s = [FilterState::<Quat, Vec3>::new(start.as_quat())];
                    gpu.filter_steps(&cfg, &batch, &steps, &mut s, &mut got)
                        .unwrap();
                    let mut cpu = poison_quat(n);
                    let mut sc = [FilterState::<Quat, Vec3>::new(start.as_quat())];
                    cpu32::run_steps(&cfg, &batch, &steps, &mut sc, &mut cpu).unwrap();
                    let b64 = Batch {
                        offsets: &offsets,
                        gyro: &rec.gyro,
                        accel: &rec.accel,
                        mag: mag.then_some(&rec.mag[..]),
                    };
                    let mut want = vec![DQuat::NAN; n];
                    let mut s64 = [FilterState::<DQuat, DVec3>::new(start)];
                    cpu64::run_steps(&cfg, &b64, &steps, &mut s64, &mut want).unwrap();
                    let worst_q = |x: &[Quat]| {
                        x.iter()
                            .zip(&want)
                            .map(|(q, w)| angle_between(q.as_dquat(), *w))
                            .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m })
                    };
                    let (wg, wc) = (worst_q(&got), worst_q(&cpu));
                    // The bounds of the uniform filter test (tests/gpu/filter.rs, 100,000
                    // samples): 1e-4 rad where the filter observes every axis (with the
                    // magnetometer), 1e-3 where the heading is unobserved and accumulates
                    // rounding as a gyro chain does.
                    let bound = if mag { 1e-4 } else { 1e-3 };
                    assert!(
                        wg < bound && wc < bound,
                        "{}: {kind:?} mag {mag}: GPU {wg:.2e}, CPU f32 {wc:.2e} rad",
                        gpu.adapter()
                    );
                    assert!(angle_between(s[0].q.as_dquat(), s64[0].q) < bound);
                    // The steps matter: the filter at the even mean step (0.01 s) strays from
                    // the step filter by more than 3 bounds (measured 3e-3 to 8e-3 rad).
                    let mut even = poison_quat(n);
                    let mut se = [FilterState::<Quat, Vec3>::new(start.as_quat())];
                    gpu.filter(
                        &FilterConfig::new(kind, 0.01, EarthFrame::Enu),
                        &batch,
                        &mut se,
                        &mut even,
                    )
                    .unwrap();
                    assert!(
                        worst_q(&even) > 3.0 * bound,
                        "{kind:?} mag {mag}: {:e}",
                        worst_q(&even)
                    );
                }
            }
            // Many recordings of different lengths (some empty) in one call, each sample with
            // its own step, against the f64 step filter.
            let lengths: Vec<usize> = (0..300).map(|i| (i * 7919) % 97).collect();
            let mut offsets = vec![0];
            for l in &lengths {
                offsets.push(offsets.last().unwrap() + l);
            }
            let total = *offsets.last().unwrap();
            let cfg = FilterConfig::new(
                FilterKind::Mahony { kp: 0.5, ki: 0.2 },
                0.01,
                EarthFrame::Ned,
            );
            let batch = Batch {
                offsets: &offsets,
                gyro: &g[..total],
                accel: &a[..total],
                mag: Some(&m[..total]),
            };
            let b64 = Batch {
                offsets: &offsets,
                gyro: &rec.gyro[..total],
                accel: &rec.accel[..total],
                mag: Some(&rec.mag[..total]),
            };
            let mut got = poison_quat(total);
            let mut states = vec![FilterState::<Quat, Vec3>::new(Quat::IDENTITY); lengths.len()];
            gpu.filter_steps(&cfg, &batch, &steps[..total], &mut states, &mut got)
                .unwrap();
            let mut want = vec![DQuat::NAN; total];
            let mut s64 = vec![FilterState::<DQuat, DVec3>::new(DQuat::IDENTITY); lengths.len()];
            cpu64::run_steps(&cfg, &b64, &steps[..total], &mut s64, &mut want).unwrap();
            for (k, (q, w)) in got.iter().zip(&want).enumerate() {
                // At most 96 samples from the identity: f32 rounding only.
                assert!(
                    angle_between(q.as_dquat(), *w) < 1e-5,
                    "{} sample {k}",
                    gpu.adapter()
                );
            }
            // Steps of another length are refused, as on the CPU.
            let e = gpu
                .filter_steps(&cfg, &batch, &steps[..total - 1], &mut states, &mut got)
                .unwrap_err();
            assert!(matches!(e, Error::LengthMismatch { .. }), "{e}");
        }
    }
}
