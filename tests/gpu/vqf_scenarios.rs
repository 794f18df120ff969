//! VQF on the GPU against the f64 CPU VQF on synthetic recordings (rest phases, a gyro bias, a
//! magnetic disturbance; the estimations and the rejection each switched off), through the
//! command with `--backend gpu`, and its timings (ignored). The bounds and helpers: `vqf.rs`.

use crate::common::{FIELD_ENU, angle_between, filter_recording, gaussian_dvec3, rng};
use crate::devices;
use crate::vqf::{ANGLE_BOUND, BIAS_BOUND, check, cpu64, fixture, gpu_run, to32, worst};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::filter::Batch;
use quatflux::filter::vqf::{VqfConfig, VqfParams, f32 as v32, f64 as v64};
use quatflux::gpu::Gpu;
use quatflux::imu::EarthFrame;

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
