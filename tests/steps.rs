//! The IMU pipeline with each sample's own time step (real loggers' jittered timestamps):
//! against an f64 reference written from the formulas, in both precisions, on the CPU engine and
//! on a GPU facade.

mod common;

use common::{angle_between, assert_track_near_f64};
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Error;
use quatflux::imu::{ImuConfig, Orientation, process_f64};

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
fn per_sample_steps_run_on_a_gpu_facade_and_on_its_cpu_twin() {
    // Only where a GPU adapter (a software one included) is found; tests/gpu/steps.rs checks
    // every adapter, and fails without one under QUATFLUX_REQUIRE_GPU=1.
    let Ok(engine) = quatflux::Engine::new(quatflux::Backend::Gpu) else {
        eprintln!("no GPU adapter: the GPU facade's steps are not checked here");
        return;
    };
    let log = jittered(3000);
    let (g32, a32): (Vec<Vec3>, Vec<Vec3>) = (
        log.gyro.iter().map(|v| v.as_vec3()).collect(),
        log.accel.iter().map(|v| v.as_vec3()).collect(),
    );
    let cfg = ImuConfig::default();
    let want = per_sample_reference(&log, &cfg);
    let f = engine.f32();
    assert!(f.on_gpu());
    for (facade, what) in [(f, "the GPU facade"), (f.cpu(), "its CPU twin")] {
        let mut track = quatflux::imu::ImuTrack::default();
        facade
            .imu_steps(
                Orientation::Gyro,
                &g32,
                &a32,
                None,
                &cfg,
                &log.steps,
                &mut track,
            )
            .unwrap();
        assert_track_near_f64(&track, &want, what);
        let mut out = vec![Quat::NAN; 3000];
        facade
            .integrate_gyro_steps(
                &g32,
                &log.steps,
                cfg.initial.as_quat(),
                quatflux::Frame::Body,
                &mut out,
            )
            .unwrap();
        let q = (0..3000)
            .map(|k| angle_between(out[k].as_dquat(), want.orientation[k]))
            .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m });
        // The f32 orientation bound of the tracks (2e-4 rad).
        assert!(q < 2e-4, "{what}: integrate_gyro_steps {q:e}");
    }
    assert!(!f.cpu().on_gpu());
}
