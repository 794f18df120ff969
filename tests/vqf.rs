//! VQF on the CPU: against the `vqf` package's online output on real BROAD recordings
//! (tests/data/vqf, written by tests/data/make_vqf_fixtures.py), the f32 path against it, the
//! bias estimate's known answers (a stationary sensor with 0.5 °/s per axis; a moving one
//! against Madgwick), chunked streaming, many recordings at once, frames, bad input.

mod common;

use common::{
    FIELD_ENU, filter_recording, gaussian_dvec3, heading_error, rng, vqf_fixture as fixture,
};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;
use quatflux::filter::vqf::{VqfConfig, VqfParams, f32 as v32, f64 as v64};
use quatflux::filter::{Batch, FilterConfig, FilterKind, FilterState};
use quatflux::imu::EarthFrame;

/// The angle between two rotations, degrees (q and −q are one rotation).
fn angle_deg(a: DQuat, b: DQuat) -> f64 {
    let d = a.conjugate() * b;
    (2.0 * d.xyz().length().atan2(d.w.abs())).to_degrees()
}

/// Runs one recording in f64 from the start: orientations and bias estimates.
fn run64(
    cfg: &VqfConfig,
    g: &[DVec3],
    a: &[DVec3],
    m: Option<&[DVec3]>,
) -> (Vec<DQuat>, Vec<DVec3>) {
    let n = g.len();
    let (mut out, mut bias) = (vec![DQuat::IDENTITY; n], vec![DVec3::ZERO; n]);
    let mut states = [v64::VqfState::new(cfg)];
    let batch = Batch {
        offsets: &[0, n],
        gyro: g,
        accel: a,
        mag: m,
    };
    v64::run(cfg, &batch, &mut states, &mut out, Some(&mut bias)).unwrap();
    (out, bias)
}

fn to32(v: &[DVec3]) -> Vec<Vec3> {
    v.iter().map(|x| x.as_vec3()).collect()
}

/// Largest orientation and bias differences to the package, degrees and degrees/s.
fn worst(q: &[DQuat], want_q: &[DQuat], b: &[DVec3], want_b: &[DVec3]) -> (f64, f64) {
    let dq = q.iter().zip(want_q).map(|(a, b)| angle_deg(*a, *b));
    let db = b
        .iter()
        .zip(want_b)
        .map(|(a, b)| (*a - *b).abs().max_element().to_degrees());
    (dq.fold(0.0, f64::max), db.fold(0.0, f64::max))
}

#[test]
fn broad_recordings_match_the_vqf_package_in_9d_and_6d() {
    for name in ["broad07_head", "broad30_dec3"] {
        let f = fixture(name);
        let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
        let (q, b) = run64(&cfg, &f.gyro, &f.accel, Some(&f.mag));
        let (dq, db) = worst(&q, &f.quat_9d, &b, &f.bias);
        eprintln!("{name} 9D, f64: worst {dq:.2e}°, bias {db:.2e} °/s");
        assert!(dq < 0.1 && db < 0.01, "{name} 9D: {dq}° {db} °/s");
        // 6D: the magnetometer changes neither the inclination nor the bias.
        let (q, b) = run64(&cfg, &f.gyro, &f.accel, None);
        let (dq, db) = worst(&q, &f.quat_6d, &b, &f.bias);
        eprintln!("{name} 6D, f64: worst {dq:.2e}°, bias {db:.2e} °/s");
        assert!(dq < 0.1 && db < 0.01, "{name} 6D: {dq}° {db} °/s");
    }
}

#[test]
fn other_sample_times_and_parameters_match_the_package() {
    // tests/data/make_vqf_fixtures.py: VQF(ts, 2 ts, 3 ts, tauAcc=1.5, tauMag=5,
    // magCurrentTau=0, biasSigmaInit=1, restThGyr=3, magNormTh=0.2).
    let f = fixture("broad03_params");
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
        frame: EarthFrame::Enu,
    };
    let (q, b) = run64(&cfg, &f.gyro, &f.accel, Some(&f.mag));
    let (dq, db) = worst(&q, &f.quat_9d, &b, &f.bias);
    eprintln!("broad03_params 9D, f64: worst {dq:.2e}°, bias {db:.2e} °/s");
    assert!(dq < 0.1 && db < 0.01, "{dq}° {db} °/s");
    // The defaults would not match: the parameters do reach the filter.
    let defaults = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (q, _) = run64(&defaults, &f.gyro, &f.accel, Some(&f.mag));
    assert!(worst(&q, &f.quat_9d, &b, &f.bias).0 > 0.1);
}

#[test]
fn the_f32_path_matches_the_vqf_package_within_0_2_degrees() {
    for name in ["broad07_head", "broad30_dec3"] {
        let f = fixture(name);
        let n = f.gyro.len();
        let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
        let (g, a, m) = (to32(&f.gyro), to32(&f.accel), to32(&f.mag));
        let mut out = vec![Quat::IDENTITY; n];
        let mut bias = vec![Vec3::ZERO; n];
        let mut states = [v32::VqfState::new(&cfg)];
        let batch = Batch {
            offsets: &[0, n],
            gyro: &g,
            accel: &a,
            mag: Some(&m),
        };
        v32::run(&cfg, &batch, &mut states, &mut out, Some(&mut bias)).unwrap();
        let q: Vec<DQuat> = out.iter().map(|q| q.as_dquat()).collect();
        let b: Vec<DVec3> = bias.iter().map(|b| b.as_dvec3()).collect();
        let (dq, db) = worst(&q, &f.quat_9d, &b, &f.bias);
        eprintln!("{name} 9D, f32: worst {dq:.2e}°, bias {db:.2e} °/s");
        assert!(dq < 0.2 && db < 0.02, "{name} f32: {dq}° {db} °/s");
    }
}

/// A stationary, tilted sensor at 100 Hz with a gyro bias of 0.5 °/s on each axis and noise.
fn stationary(n: usize, seed: u64) -> (Vec<DVec3>, Vec<DVec3>, Vec<DVec3>) {
    let mut r = rng(seed);
    let q = DQuat::from_euler(glam::EulerRot::ZYX, 1.0, 0.2, -0.3);
    let bias = DVec3::splat(0.5f64.to_radians());
    let g = DVec3::new(0.0, 0.0, 9.80665);
    let mut out = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n {
        out.0.push(bias + gaussian_dvec3(&mut r) * 0.005);
        out.1
            .push(q.conjugate() * g + gaussian_dvec3(&mut r) * 0.03);
        out.2
            .push(q.conjugate() * FIELD_ENU + gaussian_dvec3(&mut r) * 0.3);
    }
    out
}

#[test]
fn a_stationary_bias_of_half_a_degree_per_second_is_estimated_within_0_05() {
    let dt = 0.01;
    let (g, a, m) = stationary(6000, 11);
    let cfg = VqfConfig::new(VqfParams::default(), dt, EarthFrame::Enu);
    let (_, b) = run64(&cfg, &g, &a, Some(&m));
    let truth = DVec3::splat(0.5f64.to_radians());
    let err = |k: usize| (b[k] - truth).abs().max_element().to_degrees();
    // The first sample from which the estimate stays within 0.05 °/s to the end.
    let settled = (0..b.len())
        .rev()
        .take_while(|&k| err(k) < 0.05)
        .last()
        .unwrap_or(b.len());
    eprintln!(
        "stationary 0.5 °/s bias: within 0.05 °/s from {:.2} s on, final error {:.4} °/s",
        settled as f64 * dt,
        err(b.len() - 1)
    );
    assert!(err(b.len() - 1) < 0.05);
    assert!(
        settled as f64 * dt < 10.0,
        "settled only at {} s",
        settled as f64 * dt
    );
}

/// RMS heading errors (degrees) of VQF and Madgwick over samples `from..to`, and VQF's final
/// bias error (°/s), on the turning sensor with 0.5 °/s of gyro bias per axis.
fn vqf_and_madgwick_headings(
    rec: &common::FilterRecording,
    from: usize,
    to: usize,
) -> (f64, f64, f64) {
    let dt = 0.01;
    let bias = DVec3::splat(0.5f64.to_radians());
    let cfg = VqfConfig::new(VqfParams::default(), dt, EarthFrame::Enu);
    let (q, b) = run64(&cfg, &rec.gyro, &rec.accel, Some(&rec.mag));
    let n = rec.gyro.len();
    let mut madgwick = vec![DQuat::IDENTITY; n];
    let mcfg = FilterConfig::new(FilterKind::MADGWICK, dt, EarthFrame::Enu);
    let batch = Batch {
        offsets: &[0, n],
        gyro: &rec.gyro,
        accel: &rec.accel,
        mag: Some(&rec.mag),
    };
    let mut states = [FilterState::<DQuat, DVec3>::new(rec.truth[0])];
    quatflux::filter::f64::run(&mcfg, &batch, &mut states, &mut madgwick).unwrap();
    let rms = |est: &[DQuat]| {
        let s: f64 = (from..to)
            .map(|k| heading_error(rec.truth[k], est[k]).powi(2))
            .sum();
        (s / (to - from) as f64).sqrt().to_degrees()
    };
    let bias_err = (b[n - 1] - bias).abs().max_element().to_degrees();
    (rms(&q), rms(&madgwick), bias_err)
}

#[test]
fn a_moving_sensor_with_bias_near_a_magnet_has_a_smaller_heading_error_than_madgwick() {
    // 180 s at 100 Hz, gyro bias 0.5 °/s per axis; from 100 s to 130 s a magnet adds 25 µT
    // (a third of the earth's field) to the field: VQF detects it and holds its heading on the
    // gyro with the bias removed, Madgwick follows the field. RMS heading error 100–160 s.
    let bias = DVec3::splat(0.5f64.to_radians());
    let mut rec = filter_recording(18_000, 0.01, 0.0, bias, (0.005, 0.05, 0.5), 5);
    let magnet = DVec3::new(15.0, -10.0, 17.0);
    for k in 10_000..13_000 {
        rec.mag[k] += rec.truth[k].conjugate() * magnet;
    }
    let (hv, hm, bias_err) = vqf_and_madgwick_headings(&rec, 10_000, 16_000);
    eprintln!(
        "moving, 0.5 °/s bias, magnet 100–130 s: RMS heading error 100–160 s VQF {hv:.3}°, Madgwick {hm:.3}°; VQF bias error {bias_err:.3} °/s"
    );
    assert!(hv < hm / 2.0, "VQF {hv}° vs Madgwick {hm}°");
    assert!(bias_err < 0.3, "{bias_err} °/s");
    // Undisturbed, Madgwick's β = 0.1 follows a clean field closely, while VQF's slow heading
    // gain (tau_mag 9 s) lets the little-observed vertical bias show: both stay within 3°.
    let clean = filter_recording(18_000, 0.01, 0.0, bias, (0.005, 0.05, 0.5), 5);
    let (hv, hm, _) = vqf_and_madgwick_headings(&clean, 10_000, 16_000);
    eprintln!("moving, 0.5 °/s bias, no magnet: VQF {hv:.3}°, Madgwick {hm:.3}°");
    assert!(hv < 3.0 && hm < 3.0, "VQF {hv}°, Madgwick {hm}°");
}

#[test]
fn a_recording_streamed_in_chunks_continues_exactly() {
    let f = fixture("broad30_dec3");
    let n = f.gyro.len();
    let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (whole, whole_bias) = run64(&cfg, &f.gyro, &f.accel, Some(&f.mag));
    let mut state = [v64::VqfState::new(&cfg)];
    let (mut q, mut b) = (Vec::new(), Vec::new());
    let mut start = 0usize;
    for len in [1, 255, 256, 257, 5000, usize::MAX].into_iter().cycle() {
        let end = start.saturating_add(len).min(n);
        let (mut out, mut bias) = (
            vec![DQuat::IDENTITY; end - start],
            vec![DVec3::ZERO; end - start],
        );
        let batch = Batch {
            offsets: &[0, end - start],
            gyro: &f.gyro[start..end],
            accel: &f.accel[start..end],
            mag: Some(&f.mag[start..end]),
        };
        v64::run(&cfg, &batch, &mut state, &mut out, Some(&mut bias)).unwrap();
        q.extend(out);
        b.extend(bias);
        start = end;
        if start == n {
            break;
        }
    }
    assert_eq!(q, whole);
    assert_eq!(b, whole_bias);
}

#[test]
fn many_recordings_in_one_call_equal_each_alone() {
    let f = fixture("broad07_head");
    let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (g, a, m) = (to32(&f.gyro), to32(&f.accel), to32(&f.mag));
    // Different lengths (0 and 1 included) cut from the same data at different places.
    let cuts = [
        (0, 3000),
        (500, 500),
        (1000, 1001),
        (2000, 7000),
        (4000, 4257),
    ];
    let mut offsets = vec![0];
    let (mut pg, mut pa, mut pm) = (Vec::new(), Vec::new(), Vec::new());
    for &(s, e) in &cuts {
        pg.extend_from_slice(&g[s..e]);
        pa.extend_from_slice(&a[s..e]);
        pm.extend_from_slice(&m[s..e]);
        offsets.push(pg.len());
    }
    let total = pg.len();
    let mut out = vec![Quat::from_xyzw(f32::NAN, 0.0, 0.0, 0.0); total];
    let mut states = vec![v32::VqfState::new(&cfg); cuts.len()];
    let batch = Batch {
        offsets: &offsets,
        gyro: &pg,
        accel: &pa,
        mag: Some(&pm),
    };
    v32::run(&cfg, &batch, &mut states, &mut out, None).unwrap();
    for (r, &(s, e)) in cuts.iter().enumerate() {
        let mut alone = vec![Quat::IDENTITY; e - s];
        let mut state = [v32::VqfState::new(&cfg)];
        let one = Batch {
            offsets: &[0, e - s],
            gyro: &g[s..e],
            accel: &a[s..e],
            mag: Some(&m[s..e]),
        };
        v32::run(&cfg, &one, &mut state, &mut alone, None).unwrap();
        assert_eq!(
            &out[offsets[r]..offsets[r + 1]],
            &alone[..],
            "recording {r}"
        );
        assert_eq!(states[r], state[0], "recording {r}");
    }
}

#[test]
fn other_earth_frames_are_the_enu_result_turned() {
    let f = fixture("broad07_head");
    let n = 3000;
    let (g, a, m) = (&f.gyro[..n], &f.accel[..n], &f.mag[..n]);
    let enu = run64(
        &VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu),
        g,
        a,
        Some(m),
    )
    .0;
    let nwu = run64(
        &VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Nwu),
        g,
        a,
        Some(m),
    )
    .0;
    let ned = run64(
        &VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Ned),
        g,
        a,
        Some(m),
    )
    .0;
    for k in (0..n).step_by(97) {
        // A vector east in ENU is west's opposite in NWU (−y) and east in NED (+y).
        let v = DVec3::new(0.3, -0.5, 0.8);
        let e = enu[k] * v;
        let w = nwu[k] * v;
        let d = ned[k] * v;
        assert!((w - DVec3::new(e.y, -e.x, e.z)).length() < 1e-12);
        assert!((d - DVec3::new(e.y, e.x, -e.z)).length() < 1e-12);
    }
}

#[test]
fn bad_input_is_named_by_recording_and_row() {
    let f = fixture("broad07_head");
    let cfg = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (mut g, a, m) = (
        to32(&f.gyro[..60]),
        to32(&f.accel[..60]),
        to32(&f.mag[..60]),
    );
    let offsets = [0, 10, 30, 60];
    let mut states = vec![v32::VqfState::new(&cfg); 3];
    // Run a little first, so that "left as it was" means something.
    let mut out = vec![Quat::IDENTITY; 60];
    let good = Batch {
        offsets: &offsets,
        gyro: &g.clone(),
        accel: &a,
        mag: Some(&m),
    };
    v32::run(&cfg, &good, &mut states, &mut out, None).unwrap();
    let before = states.clone();
    g[30 + 4].y = f32::NAN;
    let batch = Batch {
        offsets: &offsets,
        gyro: &g,
        accel: &a,
        mag: Some(&m),
    };
    let e = v32::run(&cfg, &batch, &mut states, &mut out, None).unwrap_err();
    assert_eq!(
        e,
        Error::InRecording {
            index: 2,
            source: Box::new(Error::NonFinite {
                field: "gyro",
                row: 4
            })
        }
    );
    assert_eq!(states[2], before[2], "a failed recording keeps its state");
    let mut bad_mag = m.clone();
    bad_mag[3].z = f32::INFINITY;
    let e = v32::run(
        &cfg,
        &Batch {
            mag: Some(&bad_mag),
            ..good
        },
        &mut states,
        &mut out,
        None,
    );
    assert!(matches!(
        e,
        Err(Error::InRecording { index: 0, source }) if *source == Error::NonFinite { field: "mag", row: 3 }
    ));
    let short = Batch {
        accel: &a[..59],
        ..good
    };
    assert!(matches!(
        v32::run(&cfg, &short, &mut states, &mut out, None),
        Err(Error::LengthMismatch { .. })
    ));
    let mut bias = vec![Vec3::ZERO; 59];
    assert!(matches!(
        v32::run(&cfg, &good, &mut states, &mut out, Some(&mut bias)),
        Err(Error::LengthMismatch { a_name: "bias", .. })
    ));
    let bad_offsets = Batch {
        offsets: &[0, 40, 30, 60],
        ..good
    };
    assert!(matches!(
        v32::run(&cfg, &bad_offsets, &mut states, &mut out, None),
        Err(Error::InvalidParameter {
            name: "offsets",
            ..
        })
    ));
    let mut zero_ts = cfg;
    zero_ts.acc_ts = 0.0;
    assert!(matches!(
        v32::run(&zero_ts, &good, &mut states, &mut out, None),
        Err(Error::InvalidParameter { name: "acc_ts", .. })
    ));
    let mut nan_tau = cfg;
    nan_tau.params.tau_mag = f64::NAN;
    assert!(matches!(
        v32::run(&nan_tau, &good, &mut states, &mut out, None),
        Err(Error::InvalidParameter {
            name: "tau_mag",
            ..
        })
    ));
    let mut bad_state = states.clone();
    bad_state[1].bias.x = f32::NAN;
    assert!(matches!(
        v32::run(&cfg, &good, &mut bad_state, &mut out, None),
        Err(Error::InRecording { index: 1, .. })
    ));
}

#[test]
fn every_parameter_reaches_the_filter() {
    // Switching the bias estimation off leaves the bias at zero; a shorter tau_acc changes
    // the result; switching the rejection off changes it on the disturbed trial.
    let f = fixture("broad30_dec3");
    let base = VqfConfig::new(VqfParams::default(), f.ts, EarthFrame::Enu);
    let (q0, _) = run64(&base, &f.gyro, &f.accel, Some(&f.mag));
    let mut off = base;
    off.params.motion_bias_est_enabled = false;
    off.params.rest_bias_est_enabled = false;
    let (_, b) = run64(&off, &f.gyro, &f.accel, Some(&f.mag));
    assert!(b.iter().all(|b| *b == DVec3::ZERO));
    let mut fast = base;
    fast.params.tau_acc = 0.5;
    assert_ne!(run64(&fast, &f.gyro, &f.accel, Some(&f.mag)).0, q0);
    let mut no_rejection = base;
    no_rejection.params.mag_dist_rejection_enabled = false;
    let (q1, _) = run64(&no_rejection, &f.gyro, &f.accel, Some(&f.mag));
    let worst = q0
        .iter()
        .zip(&q1)
        .map(|(a, b)| angle_deg(*a, *b))
        .fold(0.0, f64::max);
    eprintln!("disturbed trial, rejection off: up to {worst:.2}° apart");
    assert!(worst > 1.0, "{worst}°");
}
