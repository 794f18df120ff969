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

/// A recording for the orientation filters: the true orientation of a smoothly turning sensor
/// (ENU; yaw, pitch and roll all moving, rates up to about 0.6 rad/s) and what its sensors read,
/// with white noise and a constant gyro bias.
pub struct FilterRecording {
    pub truth: Vec<DQuat>,
    pub gyro: Vec<DVec3>,
    pub accel: Vec<DVec3>,
    pub mag: Vec<DVec3>,
}

/// The earth's field in the ENU frame (µT): north and down.
pub const FIELD_ENU: DVec3 = DVec3::new(0.0, 22.0, -42.0);

/// Samples of the turning sensor at `dt`; `phase` varies the motion between recordings;
/// `gyro_noise` (rad/s), `accel_noise` (m/s²), `mag_noise` (µT) are standard deviations.
pub fn filter_recording(
    n: usize,
    dt: f64,
    phase: f64,
    bias: DVec3,
    noise: (f64, f64, f64),
    seed: u64,
) -> FilterRecording {
    let mut r = rng(seed);
    let q = |t: f64| {
        let t = t + phase;
        DQuat::from_euler(
            glam::EulerRot::ZYX,
            0.2 * t + 0.5 * (0.3 * t).sin(),
            0.3 * (0.5 * t).sin(),
            0.25 * (0.4 * t).cos(),
        )
    };
    // A small linear acceleration (up to 0.03 m/s², 0.2° of apparent tilt) to see through: the
    // accelerometer is trusted as the vertical, so more than that shows as tilt error by design.
    let linear = |t: f64| {
        DVec3::new(
            0.03 * (0.7 * t).sin(),
            0.02 * (0.3 * t).cos(),
            0.01 * t.sin(),
        )
    };
    let g = DVec3::new(0.0, 0.0, 9.80665);
    let mut out = FilterRecording {
        truth: Vec::with_capacity(n),
        gyro: Vec::with_capacity(n),
        accel: Vec::with_capacity(n),
        mag: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = k as f64 * dt;
        let qk = q(t);
        // The exact body-frame increment from the previous sample, over dt.
        let step = q(t - dt).conjugate() * qk;
        let w = step.to_scaled_axis() / dt;
        let mut noise3 = |s: f64| gaussian_dvec3(&mut r) * s;
        out.gyro.push(w + bias + noise3(noise.0));
        out.accel
            .push(qk.conjugate() * (linear(t) + g) + noise3(noise.1));
        out.mag.push(qk.conjugate() * FIELD_ENU + noise3(noise.2));
        out.truth.push(qk);
    }
    out
}

/// The angle (rad) between the true and estimated vertical, seen from the sensor.
pub fn tilt_error(truth: DQuat, est: DQuat) -> f64 {
    let (a, b) = (truth.conjugate() * DVec3::Z, est.conjugate() * DVec3::Z);
    a.cross(b).length().atan2(a.dot(b))
}

/// The angle (rad) between the true and estimated headings: the sensor's x axis in the earth
/// frame, projected on the horizontal plane.
pub fn heading_error(truth: DQuat, est: DQuat) -> f64 {
    let flat = |q: DQuat| {
        let x = q * DVec3::X;
        DVec3::new(x.x, x.y, 0.0).normalize()
    };
    let (a, b) = (flat(truth), flat(est));
    a.cross(b).length().atan2(a.dot(b))
}

/// The f32 bounds of `an_analytic_motion_is_recovered_by_both_paths` (10 s at 1 kHz, see there
/// for where they come from): orientation (rad), acceleration (m/s²), velocity (m/s), position (m).
/// The magnetometer's field (|m| ≈ 0.6 µT) turns with the orientation error: 2e-4 µT.
pub const F32_BOUNDS: [f64; 5] = [2e-4, 2e-3, 1e-2, 3e-2, 2e-4];

/// `track` holds exactly `want`'s rows (lengths equal, magnetometer present exactly when it is in
/// `want`) within [`F32_BOUNDS`].
pub fn assert_track_near_f64(
    track: &quatflux::imu::ImuTrack<Quat, Vec3>,
    want: &quatflux::imu::ImuTrack<DQuat, DVec3>,
    what: &str,
) {
    let n = want.position.len();
    let lengths = [
        track.orientation.len(),
        track.accel.len(),
        track.velocity.len(),
        track.position.len(),
    ];
    assert_eq!(lengths, [n; 4], "{what}: the track's lengths");
    assert_eq!(
        track.mag.as_ref().map(Vec::len),
        want.mag.as_ref().map(Vec::len),
        "{what}: the magnetometer's rows"
    );
    let q_err = (0..n)
        .map(|k| angle_between(track.orientation[k].as_dquat(), want.orientation[k]))
        .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m });
    let up = |v: &[Vec3]| v.iter().map(|x| x.as_dvec3()).collect::<Vec<DVec3>>();
    // A NaN (an element never written) fails the bound: NaN < x is false.
    let diff = |got: &[Vec3], want: &[DVec3]| {
        up(got)
            .iter()
            .zip(want)
            .map(|(g, w)| (*g - *w).length())
            .fold(0.0, |m, e| if e.is_nan() || e > m { e } else { m })
    };
    let errors = [
        ("orientation", q_err),
        ("accel", diff(&track.accel, &want.accel)),
        ("velocity", diff(&track.velocity, &want.velocity)),
        ("position", diff(&track.position, &want.position)),
        (
            "mag",
            match (&track.mag, &want.mag) {
                (Some(g), Some(w)) => diff(g, w),
                _ => 0.0,
            },
        ),
    ];
    for ((name, err), bound) in errors.into_iter().zip(F32_BOUNDS) {
        assert!(
            err < bound,
            "{what}: {name} off by {err:e} (bound {bound:e})"
        );
    }
}

/// One VQF fixture of tests/data/vqf (written by tests/data/make_vqf_fixtures.py): the sample
/// time, the inputs and the `vqf` package's outputs.
pub struct VqfFixture {
    pub ts: f64,
    pub gyro: Vec<DVec3>,
    pub accel: Vec<DVec3>,
    pub mag: Vec<DVec3>,
    pub quat_9d: Vec<DQuat>,
    pub quat_6d: Vec<DQuat>,
    pub bias: Vec<DVec3>,
}

/// Reads a little-endian float64 NPY matrix: its rows of `cols` values.
pub fn read_npy_f64(path: &str, cols: usize) -> Vec<f64> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(&bytes[..6], b"\x93NUMPY", "{path}: not NPY");
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
    assert!(header.contains("'<f8'") && header.contains("'fortran_order': False"));
    assert!(header.contains(&format!(", {cols})")), "{path}: {header}");
    let data: Vec<f64> = bytes[10 + header_len..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(data.len() % cols, 0);
    data
}

/// The VQF fixture `name` (21 columns: ts, gyro, accel, mag, quat9D and quat6D scalar-first,
/// bias).
pub fn vqf_fixture(name: &str) -> VqfFixture {
    let path = format!("{}/tests/data/vqf/{name}.npy", env!("CARGO_MANIFEST_DIR"));
    let data = read_npy_f64(&path, 21);
    let rows: Vec<&[f64]> = data.chunks_exact(21).collect();
    let v = |r: &[f64], c: usize| DVec3::new(r[c], r[c + 1], r[c + 2]);
    let q = |r: &[f64], c: usize| DQuat::from_xyzw(r[c + 1], r[c + 2], r[c + 3], r[c]);
    VqfFixture {
        ts: rows[0][0],
        gyro: rows.iter().map(|r| v(r, 1)).collect(),
        accel: rows.iter().map(|r| v(r, 4)).collect(),
        mag: rows.iter().map(|r| v(r, 7)).collect(),
        quat_9d: rows.iter().map(|r| q(r, 10)).collect(),
        quat_6d: rows.iter().map(|r| q(r, 14)).collect(),
        bias: rows.iter().map(|r| v(r, 18)).collect(),
    }
}
