//! The f32 accuracy cases of docs/accuracy.md ("f32 results limited by the data"): gyro-only
//! dead reckoning of a slowly turning sensor that stays within 9 m, at 200 Hz, and the errors
//! that say what f32 inputs allow.
//!
//! The reference is the f64 pipeline on the exact (f64) inputs. What the data allows is the f64
//! pipeline on the same inputs rounded to f32, its results rounded to f32 too (an f32 result can
//! be no closer than its own rounding). An f32 path is held to a multiple of that.

#![allow(dead_code)]

use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::Frame;
use quatflux::imu::{ImuConfig, ImuTrack, Orientation, process_f64};

/// Sample period of the case: 200 Hz.
pub const DT: f64 = 0.005;

/// One recording: exact f64 inputs, their f32 roundings, the settings.
pub struct Case {
    pub gyro: Vec<DVec3>,
    pub accel: Vec<DVec3>,
    pub gyro32: Vec<Vec3>,
    pub accel32: Vec<Vec3>,
    /// Per-sample steps (jittered around DT) for the `_steps` variants; `None`: uniform DT.
    pub steps: Option<Vec<f64>>,
    /// Each sample's time, seconds.
    pub times: Vec<f64>,
    pub cfg: ImuConfig,
}

fn position(t: f64) -> DVec3 {
    use std::f64::consts::TAU;
    DVec3::new(
        4.0 * (TAU * t / 600.0).sin(),
        3.0 * ((TAU * t / 900.0).cos() - 1.0),
        0.5 * (TAU * t / 300.0).sin(),
    )
}

fn velocity(t: f64) -> DVec3 {
    use std::f64::consts::TAU;
    DVec3::new(
        4.0 * TAU / 600.0 * (TAU * t / 600.0).cos(),
        -3.0 * TAU / 900.0 * (TAU * t / 900.0).sin(),
        0.5 * TAU / 300.0 * (TAU * t / 300.0).cos(),
    )
}

fn acceleration(t: f64) -> DVec3 {
    use std::f64::consts::TAU;
    let w = |p: f64| TAU / p;
    DVec3::new(
        -4.0 * w(600.0).powi(2) * (TAU * t / 600.0).sin(),
        -3.0 * w(900.0).powi(2) * (TAU * t / 900.0).cos(),
        -0.5 * w(300.0).powi(2) * (TAU * t / 300.0).sin(),
    )
}

/// Body rates (rad/s): a slow tumble, every axis varying.
fn rate(t: f64) -> DVec3 {
    DVec3::new(
        0.4 * (0.011 * t).sin(),
        0.3 * (0.017 * t + 1.0).cos(),
        0.2 + 0.1 * (0.005 * t).sin(),
    )
}

/// The dead-reckoning case: `n` samples (10⁶ is 5,000 s), orientation from the gyro; the
/// accelerometer reads the specific force of the motion above in the orientation the f64
/// integration of the exact gyro gives (so the f64 pipeline on exact inputs is the truth to its
/// own rounding). `stepped`: timestamps jittered by up to ±20 % of DT.
pub fn dead_reckoning(n: usize, stepped: bool) -> Case {
    let steps: Option<Vec<f64>> = stepped.then(|| {
        (0..n)
            .map(|k| DT * (1.0 + 0.2 * (0.37 * k as f64).sin()))
            .collect()
    });
    let mut t = vec![0.0; n];
    if let Some(s) = &steps {
        for k in 1..n {
            t[k] = t[k - 1] + s[k];
        }
    } else {
        for (k, t) in t.iter_mut().enumerate() {
            *t = k as f64 * DT;
        }
    }
    let gyro: Vec<DVec3> = t.iter().map(|&t| rate(t)).collect();
    let initial = DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.2, 0.4);
    let mut q = vec![DQuat::IDENTITY; n];
    match &steps {
        None => quatflux::cpu::f64::integrate_gyro(&gyro, DT, initial, Frame::Body, &mut q),
        Some(s) => quatflux::imu::f64::integrate_steps(&gyro, s, initial, Frame::Body, &mut q),
    }
    .unwrap();
    let cfg = ImuConfig {
        dt: DT,
        initial,
        v0: velocity(0.0),
        p0: position(0.0),
        ..Default::default()
    };
    let g = cfg.frame.gravity_reading(cfg.gravity);
    let accel: Vec<DVec3> = (0..n)
        .map(|k| q[k].conjugate() * (acceleration(t[k]) + g))
        .collect();
    Case {
        gyro32: gyro.iter().map(|v| v.as_vec3()).collect(),
        accel32: accel.iter().map(|v| v.as_vec3()).collect(),
        gyro,
        accel,
        steps,
        times: t,
        cfg,
    }
}

/// The f64 pipeline on f64 inputs (`stepped` per the case).
pub fn run_f64(case: &Case, gyro: &[DVec3], accel: &[DVec3]) -> ImuTrack<DQuat, DVec3> {
    let cfg = &case.cfg;
    match &case.steps {
        None => process_f64(Orientation::Gyro, gyro, accel, None, cfg),
        Some(s) => quatflux::imu::f64::process_steps(Orientation::Gyro, gyro, accel, None, cfg, s),
    }
    .unwrap()
}

/// The largest position error of `got` against `want`.
pub fn worst_position(got: &[DVec3], want: &[DVec3]) -> f64 {
    got.iter()
        .zip(want)
        .map(|(g, w)| (*g - *w).length())
        .fold(0.0, f64::max)
}

pub fn widen(v: &[Vec3]) -> Vec<DVec3> {
    v.iter().map(|v| v.as_dvec3()).collect()
}

/// Positions rounded to f32 and back.
pub fn through_f32(v: &[DVec3]) -> Vec<DVec3> {
    v.iter().map(|v| v.as_vec3().as_dvec3()).collect()
}

/// The figures every f32 path is compared with: the truth (the f64 pipeline on the exact
/// inputs) and the largest position error the f32 data allows.
pub struct Limits {
    pub truth: Vec<DVec3>,
    /// The f64 pipeline on the exact inputs against the motion itself (the method's own error).
    pub exact: f64,
    /// The f64 pipeline on the f32-rounded inputs, results rounded to f32, against the truth.
    pub data: f64,
}

pub fn limits(case: &Case) -> Limits {
    let truth = run_f64(case, &case.gyro, &case.accel).position;
    let rounded = run_f64(case, &widen(&case.gyro32), &widen(&case.accel32)).position;
    let motion: Vec<DVec3> = case.times.iter().map(|&t| position(t)).collect();
    let exact = worst_position(&truth, &motion);
    let data = worst_position(&through_f32(&rounded), &truth);
    Limits { truth, exact, data }
}

/// The largest angle between f32 orientations and f64 ones (atan2 form, exact for small angles).
pub fn worst_angle(got: &[Quat], want: &[DQuat]) -> f64 {
    got.iter()
        .zip(want)
        .map(|(g, w)| {
            let d = g.as_dquat().normalize().conjugate() * *w;
            2.0 * DVec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
        })
        .fold(0.0, f64::max)
}
