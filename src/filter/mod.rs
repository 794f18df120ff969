//! Orientation filters that fuse the gyroscope with the accelerometer (gravity gives tilt) and the
//! magnetometer (heading): Madgwick's gradient-descent filter and Mahony's complementary filter
//! (and VQF, with gyro-bias estimation: [`vqf`]), for many recordings at once. Each recording is
//! sequential; the parallelism is across recordings (rayon on the CPU, one recording per thread
//! on the GPU: [`crate::gpu::Gpu::filter`]).
//!
//! Followed: S. Madgwick, "An efficient orientation filter for inertial and inertial/magnetic
//! sensor arrays" (2010), and R. Mahony, T. Hamel, J.-M. Pflimlin, "Nonlinear complementary
//! filters on the special orthogonal group", IEEE TAC 53(5), 2008, with the defaults of the
//! authors' open implementations (x-io Technologies' MadgwickAHRS and MahonyAHRS, 2011):
//! β = 0.1; Kp = 0.5 (their `twoKp` = 1), Ki = 0. Where those implementations are known to be
//! wrong or fragile, this code differs on purpose:
//! - no "fast inverse square root" (its 1e-3 relative error makes the filter drift and is
//!   unstable): norms are plain `sqrt`;
//! - the magnetometer term of the MARG gradient is not the hand-expanded polynomial (where ports
//!   commonly lose the factor of 2 of `2·bx`, `2·bz`) but the general gradient of the objective
//!   `f(q) = q* ⊗ d ⊗ q − s` for a reference direction d: `∇ = −2·(d ⊗ q ⊗ f)`, applied alike to
//!   gravity and to the field reference `b = (|h_horizontal| along north, h_z)`; a unit test
//!   checks it against finite differences;
//! - the gyro step is the exact rotation of |ω|·dt about ω (`q ⊗ exp(ω·dt/2)`), not the
//!   first-order `q + ½·q ⊗ ω·dt`; Madgwick's correction `−β·∇/|∇|·dt` is then added and the
//!   result renormalized;
//! - the filters work in any of the earth frames of [`crate::imu::EarthFrame`] (the authors'
//!   code is north-west-up): gravity's reference is what a level accelerometer reads, the
//!   field's horizontal part points north.
//!
//! Conventions as everywhere: q maps the sensor frame to the earth frame, `q_k = q_{k−1} ⊗ dq_k`.
//! A zero accelerometer sample (free fall) skips the correction; a zero magnetometer sample falls
//! back to the gyro + accelerometer update, as the authors do.

use glam::{DQuat, DVec3, Quat, Vec3};

use crate::error::{Error, Result, check_non_negative, check_positive};
use crate::imu::EarthFrame;

/// Which filter, with its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterKind {
    /// Madgwick's gradient descent; `beta` (rad/s) weighs the accelerometer and magnetometer.
    Madgwick {
        /// The gain β (the authors' default 0.1).
        beta: f64,
    },
    /// Mahony's complementary filter with proportional and integral feedback.
    Mahony {
        /// Proportional gain Kp (the authors' default 0.5).
        kp: f64,
        /// Integral gain Ki (the authors' default 0: no gyro bias estimate).
        ki: f64,
    },
}

impl FilterKind {
    /// Madgwick with the authors' default β = 0.1.
    pub const MADGWICK: FilterKind = FilterKind::Madgwick { beta: 0.1 };
    /// Mahony with the authors' defaults Kp = 0.5, Ki = 0.
    pub const MAHONY: FilterKind = FilterKind::Mahony { kp: 0.5, ki: 0.0 };
}

/// A filter's settings, shared by all the recordings of a call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterConfig {
    /// The filter and its gains.
    pub kind: FilterKind,
    /// Sample period, seconds.
    pub dt: f64,
    /// The earth frame of the orientation.
    pub frame: EarthFrame,
}

impl FilterConfig {
    /// `kind` at sample period `dt` in `frame`.
    pub fn new(kind: FilterKind, dt: f64, frame: EarthFrame) -> FilterConfig {
        FilterConfig { kind, dt, frame }
    }

    pub(crate) fn check(&self) -> Result<()> {
        check_positive("dt", self.dt)?;
        match self.kind {
            FilterKind::Madgwick { beta } => check_non_negative("beta", beta),
            FilterKind::Mahony { kp, ki } => {
                check_non_negative("kp", kp)?;
                check_non_negative("ki", ki)
            }
        }
    }

    /// What a level accelerometer reads, as a unit vector (z up: +z; NED: −z).
    fn up(&self) -> DVec3 {
        self.frame.gravity_reading(1.0)
    }

    /// The horizontal direction the magnetic field points to: north.
    fn north(&self) -> DVec3 {
        match self.frame {
            EarthFrame::Enu => DVec3::Y,
            EarthFrame::Nwu | EarthFrame::Ned => DVec3::X,
        }
    }
}

/// Many recordings packed in one set of arrays: recording r is samples `offsets[r]..offsets[r+1]`
/// of `gyro` (rad/s), `accel` (any unit: only its direction is used) and `mag` (idem).
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a, V> {
    /// R + 1 increasing sample offsets, from 0 to the number of samples.
    pub offsets: &'a [usize],
    /// Angular rates, sensor frame.
    pub gyro: &'a [V],
    /// Accelerometer, sensor frame.
    pub accel: &'a [V],
    /// Magnetometer, sensor frame (MARG), or none (gyro + accelerometer only).
    pub mag: Option<&'a [V]>,
}

impl<V> Batch<'_, V> {
    /// The number of recordings.
    pub fn recordings(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Checks the layout: offsets from 0 to the sample count, never decreasing; equal lengths.
    pub(crate) fn check_layout(&self, states: usize, out: usize) -> Result<()> {
        let n = self.accel.len();
        crate::error::check_len("gyro", self.gyro.len(), "accel", n)?;
        if let Some(m) = self.mag {
            crate::error::check_len("mag", m.len(), "accel", n)?;
        }
        crate::error::check_len("out", out, "accel", n)?;
        let r = self.recordings();
        crate::error::check_len("states", states, "recordings", r)?;
        let ok = self.offsets.first().is_some_and(|&o| o == 0)
            && self.offsets.last() == Some(&n)
            && self.offsets.windows(2).all(|w| w[0] <= w[1]);
        if !ok {
            return Err(Error::InvalidParameter {
                name: "offsets",
                reason: format!(
                    "{} offsets must run from 0 to the {n} samples without decreasing",
                    self.offsets.len()
                ),
            });
        }
        Ok(())
    }
}

/// Which recording sample `i` (a packed index) belongs to, and its row in it.
pub(crate) fn locate(offsets: &[usize], i: usize) -> (usize, usize) {
    let r = offsets.partition_point(|&o| o <= i).saturating_sub(1);
    (r, i - offsets[r])
}

/// The error of a non-finite sample at packed index `i`, in its recording.
pub(crate) fn bad_sample(offsets: &[usize], field: &'static str, i: usize) -> Error {
    let (r, row) = locate(offsets, i);
    Error::in_recording(r, Error::NonFinite { field, row })
}

pub mod f32;
pub mod f64;
pub mod vqf;

/// The running state of one recording's filter, carried from call to call (so a recording can
/// be streamed in chunks).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterState<Q, V> {
    /// The orientation after the last sample (before the first: the initial orientation).
    pub q: Q,
    /// Mahony's integral term (zero for Madgwick).
    pub integral: V,
}

impl FilterState<Quat, Vec3> {
    /// A state at orientation `q`.
    pub fn new(q: Quat) -> Self {
        FilterState {
            q,
            integral: Vec3::ZERO,
        }
    }
}

impl FilterState<DQuat, DVec3> {
    /// A state at orientation `q`.
    pub fn new(q: DQuat) -> Self {
        FilterState {
            q,
            integral: DVec3::ZERO,
        }
    }
}

/// The first of a sample's sensors whose reading is not finite (gyroscope, accelerometer, then
/// magnetometer when there is one), for the error that names it.
pub(crate) fn non_finite(gyro: bool, accel: bool, mag: Option<bool>) -> Option<&'static str> {
    if !gyro {
        Some("gyro")
    } else if !accel {
        Some("accel")
    } else if mag == Some(false) {
        Some("mag")
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic gradient of ½|q* ⊗ d ⊗ q − s|² against central differences.
    #[test]
    fn the_gradient_is_the_objectives() {
        let q = DQuat::from_xyzw(0.3, -0.2, 0.5, 0.78);
        let d = DVec3::new(0.2, 0.4, -0.9);
        let s = DVec3::new(-0.1, 0.7, 0.3);
        let objective = |q: DQuat| {
            let u = q.conjugate() * DQuat::from_xyzw(d.x, d.y, d.z, 0.0) * q;
            0.5 * (u.xyz() - s).length_squared()
        };
        let u = q.conjugate() * DQuat::from_xyzw(d.x, d.y, d.z, 0.0) * q;
        let grad = f64::gradient(q, d, u.xyz() - s);
        let h = 1e-6;
        for k in 0..4 {
            let mut e = [0.0; 4];
            e[k] = h;
            let plus = DQuat::from_array(std::array::from_fn(|i| q.to_array()[i] + e[i]));
            let minus = DQuat::from_array(std::array::from_fn(|i| q.to_array()[i] - e[i]));
            let numeric = (objective(plus) - objective(minus)) / (2.0 * h);
            assert!(
                (numeric - grad.to_array()[k]).abs() < 1e-8,
                "component {k}: {numeric} vs {}",
                grad.to_array()[k]
            );
        }
    }

    #[test]
    fn samples_are_located_in_their_recordings() {
        let offsets = [0, 3, 3, 7];
        assert_eq!(locate(&offsets, 0), (0, 0));
        assert_eq!(locate(&offsets, 2), (0, 2));
        assert_eq!(locate(&offsets, 3), (2, 0));
        assert_eq!(locate(&offsets, 6), (2, 3));
    }
}
