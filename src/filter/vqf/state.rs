//! One recording's VQF state, written once for both precisions (loaded beside `step.rs` as
//! `filter::vqf::f32::state` and `filter::vqf::f64::state`).

use super::{M, Q, Real, V};
use crate::filter::vqf::{LowPass, VqfConfig};

/// Degrees to radians in this precision.
pub(super) const DEG: Real = std::f64::consts::PI as Real / 180.0;

/// One recording's running VQF state, carried from call to call (so a recording can be
/// streamed in chunks and continue exactly).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VqfState {
    /// The gyroscope's integration: sensor → almost-inertial frame.
    pub gyr_quat: Q,
    /// The inclination correction: almost-inertial frame → 6D earth frame (z up).
    pub acc_quat: Q,
    /// The heading correction about z: 6D → 9D earth frame (east-north-up), rad.
    pub delta: Real,
    /// Whether rest is detected at the last sample.
    pub rest_detected: bool,
    /// Whether a magnetic disturbance is detected at the last sample.
    pub mag_dist_detected: bool,
    /// The low-pass accelerometer in the almost-inertial frame.
    pub last_acc_lp: V,
    /// Its filter.
    pub acc_lp: LowPass<3>,
    /// The smallest heading gain while the filter starts (1/N at the N-th sample; 0 after).
    pub k_mag_init: Real,
    /// The gyroscope bias estimate, rad/s, sensor frame.
    pub bias: V,
    /// Its covariance, in (0.01 °/s)² (the package's scaling).
    pub bias_p: M,
    /// The low-pass filter of the 6D orientation's rotation matrix (motion bias estimation).
    pub motion_r_lp: LowPass<9>,
    /// The low-pass filter of the bias's horizontal components in the 6D earth frame.
    pub motion_bias_lp: LowPass<2>,
    /// How long the rest thresholds have held, s.
    pub rest_t: Real,
    /// The low-pass gyro of the rest detection, rad/s.
    pub rest_last_gyr_lp: V,
    /// Its filter.
    pub rest_gyr_lp: LowPass<3>,
    /// The low-pass accelerometer of the rest detection.
    pub rest_last_acc_lp: V,
    /// Its filter.
    pub rest_acc_lp: LowPass<3>,
    /// The reference field norm (0: none yet).
    pub mag_ref_norm: Real,
    /// The reference dip angle, rad.
    pub mag_ref_dip: Real,
    /// How long the field has agreed with the reference, s.
    pub mag_undisturbed_t: Real,
    /// How long the heading correction has been rejected, s.
    pub mag_reject_t: Real,
    /// The candidate for a new reference norm (−1: none).
    pub mag_candidate_norm: Real,
    /// The candidate dip angle, rad.
    pub mag_candidate_dip: Real,
    /// How long the candidate has been steady in motion, s.
    pub mag_candidate_t: Real,
    /// The low-pass field norm and dip angle (rad).
    pub mag_norm_dip: [Real; 2],
    /// Their filter.
    pub mag_norm_dip_lp: LowPass<2>,
}

impl VqfState {
    /// The state before a recording's first sample: identity orientation, zero bias of the
    /// initial uncertainty, no magnetic reference.
    pub fn new(cfg: &VqfConfig) -> VqfState {
        let p0 = (cfg.params.bias_sigma_init * 100.0).powi(2) as Real;
        VqfState {
            gyr_quat: Q::IDENTITY,
            acc_quat: Q::IDENTITY,
            delta: 0.0,
            rest_detected: false,
            mag_dist_detected: true,
            last_acc_lp: V::ZERO,
            acc_lp: LowPass::default(),
            k_mag_init: 1.0,
            bias: V::ZERO,
            bias_p: M::from_diagonal(V::splat(p0)),
            motion_r_lp: LowPass::default(),
            motion_bias_lp: LowPass::default(),
            rest_t: 0.0,
            rest_last_gyr_lp: V::ZERO,
            rest_gyr_lp: LowPass::default(),
            rest_last_acc_lp: V::ZERO,
            rest_acc_lp: LowPass::default(),
            mag_ref_norm: 0.0,
            mag_ref_dip: 0.0,
            mag_undisturbed_t: 0.0,
            mag_reject_t: cfg.params.mag_max_rejection_time as Real,
            mag_candidate_norm: -1.0,
            mag_candidate_dip: 0.0,
            mag_candidate_t: 0.0,
            mag_norm_dip: [0.0; 2],
            mag_norm_dip_lp: LowPass::default(),
        }
    }

    /// The orientation from gyroscope and accelerometer (z up, heading not observed).
    pub fn quat_6d(&self) -> Q {
        self.acc_quat * self.gyr_quat
    }

    /// The orientation with the magnetometer's heading, sensor → east-north-up.
    pub fn quat_9d(&self) -> Q {
        let (s, c) = (self.delta / 2.0).sin_cos();
        Q::from_xyzw(0.0, 0.0, s, c) * self.quat_6d()
    }

    /// An upper bound of the bias estimate's standard deviation, rad/s (the covariance's
    /// largest row sum, at most the initial one).
    pub fn bias_sigma(&self, cfg: &VqfConfig) -> Real {
        let p0 = (cfg.params.bias_sigma_init * 100.0).powi(2) as Real;
        let t = self.bias_p.transpose();
        let rows = [t.x_axis, t.y_axis, t.z_axis].map(|r| r.abs().element_sum());
        let p = rows[0].max(rows[1]).max(rows[2]).min(p0);
        p.sqrt() * DEG / 100.0
    }

    pub(crate) fn is_finite(&self) -> bool {
        let reals = [
            self.delta,
            self.k_mag_init,
            self.rest_t,
            self.mag_ref_norm,
            self.mag_ref_dip,
            self.mag_undisturbed_t,
            self.mag_reject_t,
            self.mag_candidate_norm,
            self.mag_candidate_dip,
            self.mag_candidate_t,
            self.mag_norm_dip[0],
            self.mag_norm_dip[1],
        ];
        self.gyr_quat.is_finite()
            && self.acc_quat.is_finite()
            && self.last_acc_lp.is_finite()
            && self.bias.is_finite()
            && self.bias_p.is_finite()
            && self.rest_last_gyr_lp.is_finite()
            && self.rest_last_acc_lp.is_finite()
            && reals.iter().all(|v| v.is_finite())
            && self.acc_lp.is_finite()
            && self.motion_r_lp.is_finite()
            && self.motion_bias_lp.is_finite()
            && self.rest_gyr_lp.is_finite()
            && self.rest_acc_lp.is_finite()
            && self.mag_norm_dip_lp.is_finite()
    }
}
