//! VQF on the GPU (`Gpu::vqf`, shaders/vqf.wgsl) against the f64 CPU VQF: the shipped BROAD
//! trials (tests/data/vqf, cut from data/broad by tests/data/make_vqf_fixtures.py) in 9D and 6D,
//! with other parameters and sample times, synthetic recordings with rest phases, a gyro bias
//! and a magnetic disturbance, the estimations switched off; chunked calls and many recordings
//! in one call; bad input refused as the CPU refuses it.
//!
//! The bounds: orientation within 0.2° of the f64 CPU at every sample (the bound for
//! the f32 and GPU paths); bias within `BIAS_BOUND`, derived where it is defined.

use crate::common::{FIELD_ENU, angle_between, filter_recording, gaussian_dvec3, rng};
use crate::devices;
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::filter::Batch;
use quatflux::filter::vqf::{VqfConfig, VqfParams, f32 as v32, f64 as v64};
use quatflux::gpu::Gpu;
use quatflux::imu::EarthFrame;

/// Orientation bound, degrees, at every sample.
const ANGLE_BOUND: f64 = 0.2;

/// Bias bound, °/s. The GPU and the f64 CPU see the same samples; their biases part through
/// rounding, which the Kalman filter averages: each update rounds the estimate (f32, u = 6e-8
/// of |b| ≤ the 2 °/s clip: 1.2e-7 °/s) and the measurement (in motion −ê_y/T_acc, so a
/// rounding-level tilt difference of 1e-6 rad makes 0.016 °/s at 285 Hz), and a first-order
/// filter of gain K turns independent noise σ per update into σ·√(K/2) at its output; K ≈
/// √(v/w) = 3.5e-5 per sample at the default σ_motion = 0.1 °/s (v = 0.01²·T_acc/100 s,
/// w = σ_motion⁴/v), so the motion term is about 7e-5 °/s, the rest term far less. The bound is
/// 15 times that: a wrong update (a covariance term, a lost rest phase) shows at 0.01 °/s and
/// more.
const BIAS_BOUND: f64 = 1e-3;

/// One fixture: the sample time, the inputs (f64, as the package read them).
struct Fixture {
    ts: f64,
    gyro: Vec<DVec3>,
    accel: Vec<DVec3>,
    mag: Vec<DVec3>,
}

/// A fixture of tests/vqf.rs (float64 NPY, 21 columns: ts, gyro, accel, mag, then the
/// package's outputs, not read here: the reference is the f64 CPU, which tests/vqf.rs holds to
/// the package).
fn fixture(name: &str) -> Fixture {
    let path = format!("{}/tests/data/vqf/{name}.npy", env!("CARGO_MANIFEST_DIR"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(&bytes[..6], b"\x93NUMPY", "{path}: not NPY");
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
    assert!(
        header.contains("'<f8'") && header.contains(", 21)"),
        "{path}: {header}"
    );
    let data: Vec<f64> = bytes[10 + header_len..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let rows: Vec<&[f64]> = data.chunks_exact(21).collect();
    let v = |r: &[f64], c: usize| DVec3::new(r[c], r[c + 1], r[c + 2]);
    Fixture {
        ts: rows[0][0],
        gyro: rows.iter().map(|r| v(r, 1)).collect(),
        accel: rows.iter().map(|r| v(r, 4)).collect(),
        mag: rows.iter().map(|r| v(r, 7)).collect(),
    }
}

fn to32(v: &[DVec3]) -> Vec<Vec3> {
    v.iter().map(|x| x.as_vec3()).collect()
}

/// The f64 CPU VQF over packed recordings from their first sample: orientations, biases, final
/// states.
fn cpu64(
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
fn gpu_run(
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
fn worst(q: &[Quat], want_q: &[DQuat], b: &[Vec3], want_b: &[DVec3]) -> (f64, f64) {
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

fn check(gpu: &Gpu, what: &str, q: &[Quat], want_q: &[DQuat], b: &[Vec3], want_b: &[DVec3]) {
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

/// At sample time `dt`: 2,000 samples at rest (tilted, 0.5 °/s of gyro bias per axis), 6,000
/// turning with a magnet adding a third of the earth's field to samples 2,000–4,000 of the
/// motion, 2,000 at rest again.
fn rest_motion_rest(dt: f64, seed: u64) -> (Vec<DVec3>, Vec<DVec3>, Vec<DVec3>) {
    let mut r = rng(seed);
    let bias = DVec3::splat(0.5f64.to_radians());
    let g = DVec3::new(0.0, 0.0, 9.80665);
    let moving = filter_recording(6000, dt, 0.0, bias, (0.005, 0.05, 0.5), seed);
    let (mut gyr, mut acc, mut mag) = (Vec::new(), Vec::new(), Vec::new());
    let mut rest =
        |q: DQuat, n: usize, gyr: &mut Vec<DVec3>, acc: &mut Vec<DVec3>, mag: &mut Vec<DVec3>| {
            for _ in 0..n {
                gyr.push(bias + gaussian_dvec3(&mut r) * 0.005);
                acc.push(q.conjugate() * g + gaussian_dvec3(&mut r) * 0.03);
                mag.push(q.conjugate() * FIELD_ENU + gaussian_dvec3(&mut r) * 0.3);
            }
        };
    rest(moving.truth[0], 2000, &mut gyr, &mut acc, &mut mag);
    let magnet = DVec3::new(15.0, -10.0, 17.0);
    for k in 0..6000 {
        gyr.push(moving.gyro[k]);
        acc.push(moving.accel[k]);
        let disturbed = (2000..4000).contains(&k);
        let extra = if disturbed {
            moving.truth[k].conjugate() * magnet
        } else {
            DVec3::ZERO
        };
        mag.push(moving.mag[k] + extra);
    }
    rest(moving.truth[5999], 2000, &mut gyr, &mut acc, &mut mag);
    (gyr, acc, mag)
}

#[test]
fn rest_phases_a_bias_and_a_magnetic_disturbance_with_the_estimations_on_and_off() {
    // 93.5 Hz: no timer threshold (rest 1.5 s, undisturbed 0.5 s, new field 5 s and 20 s,
    // rejection 60 s) is a whole number of samples. At one that is (1.5 s at 100 Hz) the f32
    // timers of the GPU and the CPU f32 path may cross a sample before or after the f64 CPU's,
    // and at rest's onset the first update moves the bias by a quarter of its error: that case
    // is below, against the CPU f32 path.
    let dt = 0.0107;
    let (g64, a64, m64) = rest_motion_rest(dt, 7);
    let n = g64.len();
    let (g, a, m) = (to32(&g64), to32(&a64), to32(&m64));
    // A new field counts in motion from 5 °/s (default 20): the synthetic sensor turns at
    // about 10 °/s, and the reference should be taken before the magnet comes.
    let params = VqfParams {
        mag_new_min_gyr: 5.0,
        ..VqfParams::default()
    };
    let base = VqfConfig::new(params, dt, EarthFrame::Enu);
    let variant = |f: fn(&mut VqfParams)| {
        let mut c = base;
        f(&mut c.params);
        c
    };
    let cases = [
        ("defaults", base),
        (
            "rest bias only",
            variant(|p| p.motion_bias_est_enabled = false),
        ),
        (
            "motion bias only",
            variant(|p| p.rest_bias_est_enabled = false),
        ),
        (
            "no bias estimation",
            variant(|p| {
                p.motion_bias_est_enabled = false;
                p.rest_bias_est_enabled = false;
            }),
        ),
        (
            "no rejection",
            variant(|p| p.mag_dist_rejection_enabled = false),
        ),
        (
            "unfiltered field norm",
            variant(|p| p.mag_current_tau = 0.0),
        ),
        ("no heading correction", variant(|p| p.tau_mag = -1.0)),
    ];
    for d in devices() {
        for (what, cfg) in cases {
            let (want_q, want_b, want_s) = cpu64(&cfg, &[0, n], &g64, &a64, Some(&m64));
            let gpus: &[&Gpu] = if what == "defaults" {
                &[&d.full, &d.small]
            } else {
                &[&d.full]
            };
            for gpu in gpus {
                let mut s = [v32::VqfState::new(&cfg)];
                let (q, b) = gpu_run(gpu, &cfg, &[0, n], (&g, &a, Some(&m)), &mut s);
                check(
                    gpu,
                    &format!("rest-motion-rest, {what}"),
                    &q,
                    &want_q,
                    &b,
                    &want_b,
                );
                assert_eq!(s[0].rest_detected, want_s[0].rest_detected, "{what}");
                if what == "no bias estimation" {
                    assert!(
                        b.iter().all(|b| *b == Vec3::ZERO),
                        "{what}: a bias appeared"
                    );
                }
            }
        }
        // The detections, from the states at the segments' ends (the same run in four calls):
        // at the end of the first rest, rest and no field reference yet (one is taken only in
        // motion); just before the magnet, the reference taken; in the middle of the magnet, the
        // disturbance; at the end, rest again and the field undisturbed.
        let cuts = [0, 2000, 2000 + 1900, 2000 + 3000, n];
        let mut s = [v32::VqfState::new(&base)];
        let mut s64 = [v64::VqfState::new(&base)];
        let mut seen = Vec::new();
        for w in cuts.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let part = (&g[lo..hi], &a[lo..hi], Some(&m[lo..hi]));
            gpu_run(&d.full, &base, &[0, hi - lo], part, &mut s);
            let batch = Batch {
                offsets: &[0, hi - lo],
                gyro: &g64[lo..hi],
                accel: &a64[lo..hi],
                mag: Some(&m64[lo..hi]),
            };
            let mut out = vec![DQuat::NAN; hi - lo];
            v64::run(&base, &batch, &mut s64, &mut out, None).unwrap();
            assert_eq!(
                (s[0].rest_detected, s[0].mag_dist_detected),
                (s64[0].rest_detected, s64[0].mag_dist_detected),
                "{}: detections at sample {hi}",
                d.full.adapter()
            );
            seen.push((s[0].rest_detected, s[0].mag_dist_detected));
        }
        assert_eq!(
            seen,
            [(true, true), (false, false), (false, true), (true, false)],
            "the scenario's phases"
        );
        // At the end of the last rest the bias is the true one, as on the CPU.
        let truth = 0.5f64.to_radians();
        let err = (s[0].bias.as_dvec3() - DVec3::splat(truth))
            .abs()
            .max_element();
        assert!(
            err.to_degrees() < 0.05,
            "bias off by {} °/s",
            err.to_degrees()
        );
    }
    // At 100 Hz rest is detected when 150 steps of 0.01 s reach 1.5 s: a tie that the f32
    // timers (GPU and CPU f32 alike) may decide a sample apart from the f64 CPU. Against the CPU
    // f32 path, whose timers are the same f32 sums, the bounds hold; against f64 the orientation.
    let (g64, a64, m64) = rest_motion_rest(0.01, 7);
    let n = g64.len();
    let (g, a, m) = (to32(&g64), to32(&a64), to32(&m64));
    let cfg = VqfConfig::new(VqfParams::default(), 0.01, EarthFrame::Enu);
    let (want_q, _, _) = cpu64(&cfg, &[0, n], &g64, &a64, Some(&m64));
    let mut sc = [v32::VqfState::new(&cfg)];
    let (mut qc, mut bc) = (vec![Quat::NAN; n], vec![Vec3::NAN; n]);
    let batch = Batch {
        offsets: &[0, n],
        gyro: &g,
        accel: &a,
        mag: Some(&m),
    };
    v32::run(&cfg, &batch, &mut sc, &mut qc, Some(&mut bc)).unwrap();
    let qc64: Vec<DQuat> = qc.iter().map(|q| q.as_dquat()).collect();
    let bc64: Vec<DVec3> = bc.iter().map(|b| b.as_dvec3()).collect();
    for d in devices() {
        let mut s = [v32::VqfState::new(&cfg)];
        let (q, b) = gpu_run(&d.full, &cfg, &[0, n], (&g, &a, Some(&m)), &mut s);
        check(
            &d.full,
            "rest-motion-rest at 100 Hz, vs CPU f32",
            &q,
            &qc64,
            &b,
            &bc64,
        );
        let (dq, _) = worst(&q, &want_q, &b, &bc64);
        assert!(
            dq < ANGLE_BOUND,
            "{}: {dq}° from the f64 CPU",
            d.full.adapter()
        );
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
            assert!(dq < ANGLE_BOUND && db < BIAS_BOUND, "{dq}° {db} °/s");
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

#[test]
fn the_command_runs_vqf_on_the_gpu_with_backend_gpu() {
    if devices().is_empty() {
        return; // SKIPPED, said by devices()
    }
    let f = fixture("broad07_head");
    let n = 3000;
    let dir = std::env::temp_dir().join(format!("quatflux-gpu-vqf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (log, out) = (dir.join("log.csv"), dir.join("out.csv"));
    let mut text = String::from("gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..n {
        let v = [f.gyro[k], f.accel[k], f.mag[k]].map(|v| v.to_array());
        let row: Vec<String> = v.iter().flatten().map(|x| format!("{x:?}")).collect();
        text += &(row.join(",") + "\n");
    }
    std::fs::write(&log, text).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_quatflux"))
        .args([
            "--backend",
            "gpu",
            "--precision",
            "f32",
            "--chunk-rows",
            "1000",
            "imu",
        ])
        .args([
            "--input",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args([
            "--orientation",
            "vqf",
            "--bias",
            "--dt",
            &format!("{:?}", f.ts),
        ])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("GPU: "), "not on the GPU: {err}");
    let table = std::fs::read_to_string(&out).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..5], ["t", "qx", "qy", "qz", "qw"]);
    assert_eq!(&header[header.len() - 3..], ["bx", "by", "bz"]);
    let rows: Vec<Vec<f32>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let q: Vec<Quat> = rows
        .iter()
        .map(|r| Quat::from_xyzw(r[1], r[2], r[3], r[4]))
        .collect();
    let b: Vec<Vec3> = rows
        .iter()
        .map(|r| Vec3::from_slice(&r[r.len() - 3..]))
        .collect();
    let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (want_q, want_b, _) = cpu64(
        &cfg,
        &[0, n],
        &f.gyro[..n],
        &f.accel[..n],
        Some(&f.mag[..n]),
    );
    let (dq, db) = worst(&q, &want_q, &b, &want_b);
    let engine = err
        .lines()
        .find(|l| l.contains("GPU: "))
        .unwrap_or_default();
    crate::say(&format!(
        "VQF through the command, chunks of 1,000 rows ({engine}): worst {dq:.2e}°, bias {db:.2e} °/s"
    ));
    assert!(dq < ANGLE_BOUND && db < BIAS_BOUND, "{dq}° {db} °/s");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The speed of the GPU path against the batched CPU path (f32, 9D, defaults), side by side on
/// the same data: R recordings of N samples in calls of C samples per recording, the states
/// carried; end to end (upload, kernel, readback) on the GPU, the filter alone on the CPU;
/// the median of 3 alternating runs. Ignored: run it in release,
/// `cargo test --release --test gpu vqf_speed -- --ignored --nocapture`;
/// `QUATFLUX_VQF_SPEED=R,N,C` sets the sizes (default 1000,10000,1000: 10⁷ samples).
#[test]
#[ignore = "a timing: run in release (see its docs)"]
fn vqf_speed_gpu_against_the_batched_cpu() {
    let sizes: Vec<usize> = std::env::var("QUATFLUX_VQF_SPEED")
        .unwrap_or_else(|_| "1000,10000,1000".into())
        .split(',')
        .map(|v| v.trim().parse().expect("R,N,C"))
        .collect();
    let (recordings, samples, chunk) = (sizes[0], sizes[1], sizes[2].min(sizes[1]));
    let cfg = VqfConfig::new(VqfParams::default(), 0.01, EarthFrame::Enu);
    // One chunk of a turning sensor per recording (each its own phase), reused for each call.
    let n = recordings * chunk;
    let (mut gyro, mut accel, mut mag) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..recordings {
        let phase = r as f32 * 0.37;
        for k in 0..chunk {
            let t = k as f32 * 0.01 + phase;
            let q = Quat::from_euler(glam::EulerRot::ZYX, 0.3 * t, 0.2 * t.sin(), 0.1 * t.cos());
            gyro.push(Vec3::new(0.1 * t.cos(), 0.2 * t.sin(), 0.3) + Vec3::splat(0.005));
            accel.push(q.conjugate() * Vec3::new(0.0, 0.0, 9.81));
            mag.push(q.conjugate() * Vec3::new(0.0, 22.0, -42.0));
        }
    }
    let offsets: Vec<usize> = (0..=recordings).map(|r| r * chunk).collect();
    let batch = Batch {
        offsets: &offsets,
        gyro: &gyro,
        accel: &accel,
        mag: Some(&mag),
    };
    let calls = samples / chunk;
    let total = (calls * n) as f64;
    let mut out = vec![Quat::NAN; n];
    let mut time = |run: &mut dyn FnMut(&mut [v32::VqfState], &mut [Quat])| {
        let mut states = vec![v32::VqfState::new(&cfg); recordings];
        let start = std::time::Instant::now();
        for _ in 0..calls {
            run(&mut states, &mut out);
        }
        let secs = start.elapsed().as_secs_f64();
        assert!(out.iter().all(|q| q.is_finite()));
        (secs, states)
    };
    for d in devices() {
        let gpu = &d.full;
        let (mut tc, mut tg) = (Vec::new(), Vec::new());
        let (mut last_c, mut last_g) = (Vec::new(), Vec::new());
        for _ in 0..3 {
            let (s, st) = time(&mut |st, out| v32::run(&cfg, &batch, st, out, None).unwrap());
            tc.push(s);
            last_c = st;
            let (s, st) = time(&mut |st, out| gpu.vqf(&cfg, &batch, st, out, None).unwrap());
            tg.push(s);
            last_g = st;
        }
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (c, g) = (median(&mut tc), median(&mut tg));
        println!(
            "VQF f32 9D, {recordings} recordings × {} samples (calls of {chunk} per recording): CPU batched ({} threads) {c:.2} s = {:.2} M samples/s; GPU {} {g:.2} s = {:.2} M samples/s (end to end); GPU/CPU time {:.2}",
            calls * chunk,
            rayon::current_num_threads(),
            total / c / 1e6,
            gpu.adapter(),
            total / g / 1e6,
            g / c
        );
        // The same work done: the final orientations agree.
        for (x, y) in last_c.iter().zip(&last_g) {
            assert!(
                angle_between(x.quat_9d().as_dquat(), y.quat_9d().as_dquat()).to_degrees()
                    < ANGLE_BOUND
            );
        }
    }
}

/// What the VQF kernel adds to every GPU context's start (each builds all its pipelines once):
/// the time to build vqf.wgsl's pipeline against filter.wgsl's, on a device of its own, and a
/// whole context's start. Ignored: a timing (`cargo test --release --test gpu vqf_build_time --
/// --ignored --nocapture`).
#[test]
#[ignore = "a timing"]
fn vqf_build_time() {
    use quatflux::gpu::{GpuOptions, Kernel, wgpu};
    let options = GpuOptions::default();
    for adapter in Gpu::adapters(&options) {
        let name = adapter.get_info().name;
        let (device, _queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
                required_limits: adapter.limits(),
                ..Default::default()
            }))
            .unwrap();
        let build = |kernel: Kernel| {
            let start = std::time::Instant::now();
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: None,
                source: wgpu::ShaderSource::Wgsl(kernel.module_source().into()),
            });
            let _pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: None,
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
            start.elapsed().as_secs_f64() * 1e3
        };
        let (filter, vqf) = (build(Kernel::Filter), build(Kernel::Vqf));
        let start = std::time::Instant::now();
        let _gpu = Gpu::from_adapter(adapter, options.clone()).unwrap();
        let context = start.elapsed().as_secs_f64() * 1e3;
        println!(
            "{name} ({:?}): pipeline build filter.wgsl {filter:.0} ms, vqf.wgsl {vqf:.0} ms; a whole context {context:.0} ms",
            _gpu.adapter().backend
        );
    }
}
