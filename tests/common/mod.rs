//! Helpers shared by the integration tests: fixed-seed random inputs and comparisons.
#![allow(dead_code)]

use glam::{DQuat, DVec3, Quat, Vec3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

/// A fixed-seed generator, so every run tests the same inputs.
pub fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// A rotation drawn uniformly over SO(3): a normalized 4-D Gaussian.
pub fn uniform_dquat(rng: &mut Xoshiro256PlusPlus) -> DQuat {
    loop {
        let v: [f64; 4] = std::array::from_fn(|_| rng.sample(StandardNormal));
        let q = DQuat::from_array(v);
        if q.length() > 1e-6 {
            return q.normalize();
        }
    }
}

pub fn uniform_dquats(seed: u64, n: usize) -> Vec<DQuat> {
    let mut r = rng(seed);
    (0..n).map(|_| uniform_dquat(&mut r)).collect()
}

pub fn gaussian_dvec3(rng: &mut Xoshiro256PlusPlus) -> DVec3 {
    DVec3::new(
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
    )
}

pub fn gaussian_dvec3s(seed: u64, n: usize) -> Vec<DVec3> {
    let mut r = rng(seed);
    (0..n).map(|_| gaussian_dvec3(&mut r)).collect()
}

pub fn to_f32_quats(q: &[DQuat]) -> Vec<Quat> {
    q.iter().map(|q| q.as_quat()).collect()
}

pub fn to_f32_vecs(v: &[DVec3]) -> Vec<Vec3> {
    v.iter().map(|v| v.as_vec3()).collect()
}

/// The angle (rad) of the rotation between two quaternions, by the atan2 form that resolves
/// small angles (acos of a dot product cannot go below about 1e-8).
pub fn angle_between(a: DQuat, b: DQuat) -> f64 {
    let d = a.normalize().conjugate() * b.normalize();
    2.0 * DVec3::new(d.x, d.y, d.z).length().atan2(d.w.abs())
}

/// Largest component difference between two quaternions taken up to sign (q and −q are one rotation).
pub fn quat_diff_up_to_sign(a: DQuat, b: DQuat) -> f64 {
    let plus = (a - b)
        .to_array()
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    let minus = (a + b)
        .to_array()
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    plus.min(minus)
}

pub fn assert_vec_close(got: DVec3, want: DVec3, tol: f64, what: &str) {
    let err = (got - want).abs().max_element();
    assert!(
        err <= tol,
        "{what}: got {got}, want {want}, error {err:e} > {tol:e}"
    );
}

pub fn assert_quat_close(got: DQuat, want: DQuat, tol: f64, what: &str) {
    let err = quat_diff_up_to_sign(got, want);
    assert!(
        err <= tol,
        "{what}: got {got}, want {want} (up to sign), error {err:e} > {tol:e}"
    );
}

/// The analytic motion: orientation q(t) = q0 ⊗ exp(ω·t) with a constant body rate ω, and
/// p(t) = (sin t, 2·cos(t/2) − 2, 0.1·t²) in the earth frame.
pub struct Motion {
    pub q0: DQuat,
    pub omega: DVec3,
}

impl Motion {
    pub fn q(&self, t: f64) -> DQuat {
        self.q0 * DQuat::from_scaled_axis(self.omega * t)
    }
    pub fn p(&self, t: f64) -> DVec3 {
        DVec3::new(t.sin(), 2.0 * (0.5 * t).cos() - 2.0, 0.1 * t * t)
    }
    pub fn v(&self, t: f64) -> DVec3 {
        DVec3::new(t.cos(), -(0.5 * t).sin(), 0.2 * t)
    }
    pub fn a(&self, t: f64) -> DVec3 {
        DVec3::new(-t.sin(), -0.5 * (0.5 * t).cos(), 0.2)
    }
}

pub const M_EARTH: DVec3 = DVec3::new(0.21, 0.43, -0.35);

/// Samples of the motion: gyro, accelerometer (specific force in the sensor frame), magnetometer.
pub fn sensors(
    m: &Motion,
    n: usize,
    dt: f64,
    frame: quatflux::imu::EarthFrame,
    g: f64,
) -> (Vec<DVec3>, Vec<DVec3>, Vec<DVec3>) {
    let reading = frame.gravity_reading(g);
    let gyro = vec![m.omega; n];
    let accel = (0..n)
        .map(|k| m.q(k as f64 * dt).conjugate() * (m.a(k as f64 * dt) + reading))
        .collect();
    let mag = (0..n)
        .map(|k| m.q(k as f64 * dt).conjugate() * M_EARTH)
        .collect();
    (gyro, accel, mag)
}
