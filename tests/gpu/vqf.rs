//! VQF on the GPU (`Gpu::vqf`, shaders/vqf.wgsl) against the f64 CPU VQF: the shipped BROAD
//! trials (tests/data/vqf, cut from data/broad by tests/data/make_vqf_fixtures.py) in 9D and 6D,
//! with other parameters and sample times; chunked calls and many recordings in one call; bad
//! input refused as the CPU refuses it. Synthetic recordings (rest phases, a gyro bias, a
//! magnetic disturbance, the estimations switched off), the command and the timings:
//! `vqf_scenarios.rs`.
//!
//! The bounds: orientation within 0.2° of the f64 CPU at every sample (the bound for
//! the f32 and GPU paths); bias within `BIAS_BOUND`, derived where it is defined.

use crate::common::angle_between;
use crate::devices;
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::filter::Batch;
use quatflux::filter::vqf::{VqfConfig, VqfParams, f32 as v32, f64 as v64};
use quatflux::gpu::Gpu;
use quatflux::imu::EarthFrame;

/// Orientation bound, degrees, at every sample.
pub(crate) const ANGLE_BOUND: f64 = 0.2;

/// Bias bound, °/s. The GPU and the f64 CPU see the same samples; their biases part through
/// rounding, which the Kalman filter averages: each update rounds the estimate (f32, u = 6e-8
/// of |b| ≤ the 2 °/s clip: 1.2e-7 °/s) and the measurement (in motion −ê_y/T_acc, so a
/// rounding-level tilt difference of 1e-6 rad makes 0.016 °/s at 285 Hz), and a first-order
/// filter of gain K turns independent noise σ per update into σ·√(K/2) at its output; K ≈
/// √(v/w) = 3.5e-5 per sample at the default σ_motion = 0.1 °/s (v = 0.01²·T_acc/100 s,
/// w = σ_motion⁴/v), so the motion term is about 7e-5 °/s, the rest term far less. The bound is
/// 15 times that: a wrong update (a covariance term, a lost rest phase) shows at 0.01 °/s and
/// more.
pub(crate) const BIAS_BOUND: f64 = 1e-3;

/// A fixture of tests/vqf.rs (the reference here is the f64 CPU, which tests/vqf.rs holds to
/// the package, so only the inputs are used).
pub(crate) use crate::common::vqf_fixture as fixture;

/// f32 copies of f64 vectors.
pub(crate) use crate::common::to_f32_vecs as to32;

/// The f64 CPU VQF over packed recordings from their first sample: orientations, biases, final
/// states.
pub(crate) fn cpu64(
    cfg: &VqfConfig,
    offsets: &[usize],
    g: &[DVec3],
    a: &[DVec3],
    m: Option<&[DVec3]>,
) -> (Vec<DQuat>, Vec<DVec3>, Vec<v64::VqfState>) {
    let n = g.len();
    let (mut out, mut bias) = (vec![DQuat::NAN; n], vec![DVec3::NAN; n]);
    let mut states = vec![v64::VqfState::new(cfg); offsets.len() - 1];
    let batch = Batch {
        offsets,
        gyro: g,
        accel: a,
        mag: m,
    };
    v64::run(cfg, &batch, &mut states, &mut out, Some(&mut bias)).unwrap();
    (out, bias, states)
}

/// The GPU VQF over packed recordings, continuing `states`: orientations and biases (outputs
/// poisoned first).
pub(crate) fn gpu_run(
    gpu: &Gpu,
    cfg: &VqfConfig,
    offsets: &[usize],
    (g, a, m): (&[Vec3], &[Vec3], Option<&[Vec3]>),
    states: &mut [v32::VqfState],
) -> (Vec<Quat>, Vec<Vec3>) {
    let n = g.len();
    let (mut out, mut bias) = (vec![Quat::NAN; n], vec![Vec3::NAN; n]);
    let batch = Batch {
        offsets,
        gyro: g,
        accel: a,
        mag: m,
    };
    gpu.vqf(cfg, &batch, states, &mut out, Some(&mut bias))
        .unwrap_or_else(|e| panic!("{}: {e}", gpu.adapter()));
    (out, bias)
}

/// Largest orientation (°) and bias (°/s) differences; a NaN anywhere makes them NaN.
pub(crate) fn worst(q: &[Quat], want_q: &[DQuat], b: &[Vec3], want_b: &[DVec3]) -> (f64, f64) {
    let nan_max = |m: f64, e: f64| if e.is_nan() || e > m { e } else { m };
    let dq = q
        .iter()
        .zip(want_q)
        .map(|(x, w)| angle_between(x.as_dquat(), *w).to_degrees())
        .fold(0.0, nan_max);
    let db = b
        .iter()
        .zip(want_b)
        .map(|(x, w)| (x.as_dvec3() - *w).abs().max_element().to_degrees())
        .fold(0.0, nan_max);
    (dq, db)
}

pub(crate) fn check(
    gpu: &Gpu,
    what: &str,
    q: &[Quat],
    want_q: &[DQuat],
    b: &[Vec3],
    want_b: &[DVec3],
) {
    let (dq, db) = worst(q, want_q, b, want_b);
    crate::say(&format!(
        "VQF {what} on {}: worst {dq:.2e}°, bias {db:.2e} °/s",
        gpu.adapter()
    ));
    assert!(
        dq < ANGLE_BOUND && db < BIAS_BOUND,
        "{}: {what}: {dq}° {db} °/s",
        gpu.adapter()
    );
}

#[test]
fn broad_trials_on_the_gpu_match_the_f64_cpu_in_9d_and_6d() {
    for name in ["broad07_head", "broad30_dec3"] {
        let f = fixture(name);
        let n = f.gyro.len();
        let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
        let (g, a, m) = (to32(&f.gyro), to32(&f.accel), to32(&f.mag));
        let (q9, b9, _) = cpu64(&cfg, &[0, n], &f.gyro, &f.accel, Some(&f.mag));
        let (q6, b6, _) = cpu64(&cfg, &[0, n], &f.gyro, &f.accel, None);
        for d in devices() {
            // The small-chunk device: windows of 1,000 steps, the state carried between them.
            for gpu in [&d.full, &d.small] {
                let mut s = [v32::VqfState::new(&cfg)];
                let (q, b) = gpu_run(gpu, &cfg, &[0, n], (&g, &a, Some(&m)), &mut s);
                check(gpu, &format!("{name} 9D"), &q, &q9, &b, &b9);
            }
            let mut s = [v32::VqfState::new(&cfg)];
            let (q, b) = gpu_run(&d.full, &cfg, &[0, n], (&g, &a, None), &mut s);
            check(&d.full, &format!("{name} 6D"), &q, &q6, &b, &b6);
        }
    }
}

#[test]
fn other_sample_times_and_parameters_reach_the_kernel() {
    // The fixture run with VQF(ts, 2 ts, 3 ts, tauAcc=1.5, tauMag=5, magCurrentTau=0,
    // biasSigmaInit=1, restThGyr=3, magNormTh=0.2) (tests/vqf.rs), in NED.
    let f = fixture("broad03_params");
    let n = f.gyro.len();
    let params = VqfParams {
        tau_acc: 1.5,
        tau_mag: 5.0,
        mag_current_tau: 0.0,
        bias_sigma_init: 1.0,
        rest_th_gyr: 3.0,
        mag_norm_th: 0.2,
        ..VqfParams::default()
    };
    let cfg = VqfConfig {
        params,
        gyr_ts: f.ts,
        acc_ts: 2.0 * f.ts,
        mag_ts: 3.0 * f.ts,
        frame: EarthFrame::Ned,
    };
    let (want_q, want_b, _) = cpu64(&cfg, &[0, n], &f.gyro, &f.accel, Some(&f.mag));
    let (g, a, m) = (to32(&f.gyro), to32(&f.accel), to32(&f.mag));
    for d in devices() {
        let mut s = [v32::VqfState::new(&cfg)];
        let (q, b) = gpu_run(&d.full, &cfg, &[0, n], (&g, &a, Some(&m)), &mut s);
        check(&d.full, "broad03_params 9D NED", &q, &want_q, &b, &want_b);
    }
}

#[test]
fn chunked_calls_and_windows_continue_a_recording_as_one_call() {
    let f = fixture("broad30_dec3");
    let n = f.gyro.len();
    let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (want_q, want_b, _) = cpu64(&cfg, &[0, n], &f.gyro, &f.accel, Some(&f.mag));
    let (g, a, m) = (to32(&f.gyro), to32(&f.accel), to32(&f.mag));
    for d in devices() {
        let mut whole_state = [v32::VqfState::new(&cfg)];
        let (whole, whole_b) =
            gpu_run(&d.full, &cfg, &[0, n], (&g, &a, Some(&m)), &mut whole_state);
        // Separate calls of 1, 255, 256, 257 and 5,000 samples and the rest, the state carried
        // (on the small-chunk device each call in windows of 1,000 steps besides).
        for gpu in [&d.full, &d.small] {
            let mut s = [v32::VqfState::new(&cfg)];
            let (mut q, mut b) = (Vec::new(), Vec::new());
            let mut start = 0usize;
            for len in [1, 255, 256, 257, 5000, usize::MAX] {
                let end = start.saturating_add(len).min(n);
                let part = (&g[start..end], &a[start..end], Some(&m[start..end]));
                let (pq, pb) = gpu_run(gpu, &cfg, &[0, end - start], part, &mut s);
                q.extend(pq);
                b.extend(pb);
                start = end;
            }
            check(gpu, "broad30 in six calls", &q, &want_q, &b, &want_b);
            let whole64: Vec<DQuat> = whole.iter().map(|q| q.as_dquat()).collect();
            let whole64_b: Vec<DVec3> = whole_b.iter().map(|b| b.as_dvec3()).collect();
            let (dq, db) = worst(&q, &whole64, &b, &whole64_b);
            crate::say(&format!(
                "VQF six calls vs one call on {}: {dq:.1e}°, bias {db:.1e} °/s",
                gpu.adapter()
            ));
            // The same arithmetic in the same order (the state round-trips as f32 words): only
            // the comparison's own rounding (measured 1e-14°), far below what a state partly
            // lost at a call boundary would give.
            assert!(dq < 1e-6 && db < 1e-6, "{dq}° {db} °/s");
        }
        // The first half on the CPU (f32), the rest on the GPU: the state is one type.
        let half = n / 2;
        let mut s = [v32::VqfState::new(&cfg)];
        let mut first = vec![Quat::NAN; half];
        let batch = Batch {
            offsets: &[0, half],
            gyro: &g[..half],
            accel: &a[..half],
            mag: Some(&m[..half]),
        };
        v32::run(&cfg, &batch, &mut s, &mut first, None).unwrap();
        let part = (&g[half..], &a[half..], Some(&m[half..]));
        let (q, b) = gpu_run(&d.full, &cfg, &[0, n - half], part, &mut s);
        check(
            &d.full,
            "broad30 CPU then GPU",
            &q,
            &want_q[half..],
            &b,
            &want_b[half..],
        );
    }
}

#[test]
fn many_recordings_of_different_lengths_in_one_call_equal_each_alone() {
    let f = fixture("broad07_head");
    let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (g, a, m) = (to32(&f.gyro), to32(&f.accel), to32(&f.mag));
    // Lengths at the edges (empty, one, a window's minimum ±1) and long ones, cut from the
    // trial at different places.
    let cuts = [
        (0, 3000),
        (500, 500),
        (900, 901),
        (1000, 1255),
        (1500, 1756),
        (2000, 2257),
        (2000, 9000),
        (4000, 20_000),
    ];
    let mut offsets = vec![0];
    let (mut pg, mut pa, mut pm) = (Vec::new(), Vec::new(), Vec::new());
    for &(s, e) in &cuts {
        pg.extend_from_slice(&g[s..e]);
        pa.extend_from_slice(&a[s..e]);
        pm.extend_from_slice(&m[s..e]);
        offsets.push(pg.len());
    }
    for d in devices() {
        for gpu in [&d.full, &d.small] {
            let mut states = vec![v32::VqfState::new(&cfg); cuts.len()];
            let (q, b) = gpu_run(gpu, &cfg, &offsets, (&pg, &pa, Some(&pm)), &mut states);
            for (r, &(s, e)) in cuts.iter().enumerate() {
                let mut alone = [v32::VqfState::new(&cfg)];
                let one = (&g[s..e], &a[s..e], Some(&m[s..e]));
                let (qa, ba) = gpu_run(gpu, &cfg, &[0, e - s], one, &mut alone);
                let (lo, hi) = (offsets[r], offsets[r + 1]);
                // One thread's arithmetic whatever its neighbours: the same bits.
                assert_eq!(&q[lo..hi], &qa[..], "{}: recording {r}", gpu.adapter());
                assert_eq!(&b[lo..hi], &ba[..], "{}: recording {r}", gpu.adapter());
                assert_eq!(states[r], alone[0], "{}: recording {r}", gpu.adapter());
                let (wq, wb, _) = cpu64(
                    &cfg,
                    &[0, e - s],
                    &f.gyro[s..e],
                    &f.accel[s..e],
                    Some(&f.mag[s..e]),
                );
                check(
                    gpu,
                    &format!("recording {r} of {}", cuts.len()),
                    &qa,
                    &wq,
                    &ba,
                    &wb,
                );
            }
        }
    }
}

#[test]
fn bad_input_is_refused_as_the_cpu_refuses_it() {
    let f = fixture("broad07_head");
    let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (g, a, m) = (
        to32(&f.gyro[..60]),
        to32(&f.accel[..60]),
        to32(&f.mag[..60]),
    );
    let offsets = [0, 10, 30, 60];
    for d in devices() {
        let gpu = &d.full;
        let mut states = vec![v32::VqfState::new(&cfg); 3];
        gpu_run(gpu, &cfg, &offsets, (&g, &a, Some(&m)), &mut states);
        let before = states.clone();
        // Each case: the GPU's error is the CPU's, and no state changes.
        let refuse = |what: &str,
                      cfg: &VqfConfig,
                      batch: &Batch<'_, Vec3>,
                      states: &[v32::VqfState],
                      out: usize,
                      bias: Option<usize>| {
            let (mut sg, mut sc) = (states.to_vec(), states.to_vec());
            let (mut og, mut oc) = (vec![Quat::NAN; out], vec![Quat::NAN; out]);
            let (mut bg, mut bc) = (
                vec![Vec3::NAN; bias.unwrap_or(0)],
                vec![Vec3::NAN; bias.unwrap_or(0)],
            );
            let eg = gpu
                .vqf(cfg, batch, &mut sg, &mut og, bias.map(|_| &mut bg[..]))
                .expect_err(what);
            let ec =
                v32::run(cfg, batch, &mut sc, &mut oc, bias.map(|_| &mut bc[..])).expect_err(what);
            assert_eq!(eg, ec, "{}: {what}", gpu.adapter());
            assert_eq!(sg, states, "{what}: a state changed");
        };
        let good = Batch {
            offsets: &offsets,
            gyro: &g,
            accel: &a,
            mag: Some(&m),
        };
        let mut nan = g.clone();
        nan[30 + 4].y = f32::NAN;
        let nan_gyro = Batch { gyro: &nan, ..good };
        refuse("NaN gyro", &cfg, &nan_gyro, &before, 60, None);
        let mut bad_mag = m.clone();
        bad_mag[3].z = f32::INFINITY;
        refuse(
            "infinite mag",
            &cfg,
            &Batch {
                mag: Some(&bad_mag),
                ..good
            },
            &before,
            60,
            None,
        );
        refuse(
            "short accel",
            &cfg,
            &Batch {
                accel: &a[..59],
                ..good
            },
            &before,
            60,
            None,
        );
        refuse("short out", &cfg, &good, &before, 59, None);
        refuse("short bias", &cfg, &good, &before, 60, Some(59));
        refuse("two states", &cfg, &good, &before[..2], 60, None);
        refuse(
            "decreasing offsets",
            &cfg,
            &Batch {
                offsets: &[0, 40, 30, 60],
                ..good
            },
            &before,
            60,
            None,
        );
        let mut zero_ts = cfg;
        zero_ts.acc_ts = 0.0;
        refuse("zero acc_ts", &zero_ts, &good, &before, 60, None);
        let mut nan_tau = cfg;
        nan_tau.params.tau_mag = f64::NAN;
        refuse("NaN tau_mag", &nan_tau, &good, &before, 60, None);
        let mut bad_state = before.clone();
        bad_state[1].acc_lp.z[0][1] = f64::INFINITY;
        refuse("infinite state", &cfg, &good, &bad_state, 60, None);
        assert_eq!(states, before);
        // No recordings, or only empty ones: nothing runs, and it succeeds.
        let empty = Batch {
            offsets: &[0],
            gyro: &[],
            accel: &[],
            mag: None,
        };
        gpu.vqf(&cfg, &empty, &mut [], &mut [], None).unwrap();
        let mut two = vec![v32::VqfState::new(&cfg); 2];
        let empties = Batch {
            offsets: &[0, 0, 0],
            ..empty
        };
        gpu.vqf(&cfg, &empties, &mut two, &mut [], Some(&mut []))
            .unwrap();
        assert_eq!(two, vec![v32::VqfState::new(&cfg); 2]);
    }
}
