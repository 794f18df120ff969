//! VQF: orientation with gyroscope-bias estimation and magnetic-disturbance rejection, for many
//! recordings at once (one recording is sequential; rayon runs the recordings in parallel).
//!
//! Followed: D. Laidig, T. Seel, "VQF: Highly accurate IMU orientation estimation with bias
//! estimation and magnetic disturbance rejection", Information Fusion 91, 2023, and the facts of
//! its MIT-licensed reference implementation (the `vqf` package), whose online output the tests
//! match: the gyroscope is integrated into an almost-inertial frame; the accelerometer, brought
//! into that frame, is low-pass filtered there (second-order Butterworth, `tau_acc`) and corrects
//! the inclination; the magnetometer corrects the heading through a first-order filter
//! (`tau_mag`) unless a disturbance of its norm or dip angle is detected; a Kalman filter
//! estimates the gyroscope bias, from the low-pass gyro at rest and from the accelerometer
//! correction in motion.
//!
//! The orientation maps the sensor frame to the earth frame, the package's east-north-up
//! (9D: the field's horizontal part points north; 6D: z up, heading where the integration
//! left it), turned into [`FilterConfig`](crate::filter::FilterConfig)'s other frames on output.
//! Each recording starts at the identity, as the package does (the accelerometer's first
//! samples are averaged and the magnetometer gain starts at 1/N, so the first second converges).
//! A zero accelerometer or magnetometer sample is skipped, as the package does.

use crate::error::{Error, Result, check_positive};
use crate::imu::EarthFrame;

/// VQF's parameters, named after the paper's and the package's (`VQFParams`), with its
/// defaults ([`VqfParams::default`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VqfParams {
    /// Time constant of the accelerometer low-pass filter, s (default 3).
    pub tau_acc: f64,
    /// Time constant of the magnetometer heading correction, s (default 9; < 0: no correction).
    pub tau_mag: f64,
    /// Estimate the gyro bias in motion too (default true).
    pub motion_bias_est_enabled: bool,
    /// Estimate the gyro bias at rest (default true).
    pub rest_bias_est_enabled: bool,
    /// Detect and reject magnetic disturbances (default true).
    pub mag_dist_rejection_enabled: bool,
    /// Standard deviation of the initial bias estimate, °/s (default 0.5).
    pub bias_sigma_init: f64,
    /// Time in which the bias uncertainty grows from 0 to 0.1 °/s without updates, s (default 100).
    pub bias_forgetting_time: f64,
    /// Largest bias (and bias error) taken, °/s: larger estimates are clipped (default 2).
    pub bias_clip: f64,
    /// Standard deviation of the converged bias estimate in motion, °/s (default 0.1).
    pub bias_sigma_motion: f64,
    /// How much slower the vertical bias component is updated in motion than the others
    /// (a factor, default 0.0001).
    pub bias_vertical_forgetting_factor: f64,
    /// Standard deviation of the converged bias estimate at rest, °/s (default 0.03).
    pub bias_sigma_rest: f64,
    /// Time the rest thresholds must hold before rest is detected, s (default 1.5).
    pub rest_min_t: f64,
    /// Time constant of the rest detection's low-pass filters, s (default 0.5).
    pub rest_filter_tau: f64,
    /// Rest threshold of the gyro's deviation from its low-pass value, °/s (default 2).
    pub rest_th_gyr: f64,
    /// Rest threshold of the accelerometer's deviation from its low-pass value, m/s² (default 0.5).
    pub rest_th_acc: f64,
    /// Time constant of the low-pass filter of the field's norm and dip angle, s (default 0.05;
    /// ≤ 0: unfiltered).
    pub mag_current_tau: f64,
    /// Time constant of the reference norm and dip angle's adaptation, s (default 20).
    pub mag_ref_tau: f64,
    /// Relative threshold of the field norm's deviation from the reference (default 0.1).
    pub mag_norm_th: f64,
    /// Threshold of the dip angle's deviation from the reference, ° (default 10).
    pub mag_dip_th: f64,
    /// Time a new, steady field must be seen in motion to become the reference, s (default 20).
    pub mag_new_time: f64,
    /// [`VqfParams::mag_new_time`] for the first reference, s (default 5).
    pub mag_new_first_time: f64,
    /// Smallest low-pass angular rate for which a new field's time counts, °/s (default 20).
    pub mag_new_min_gyr: f64,
    /// Time the field must agree with the reference before it is undisturbed again, s (default 0.5).
    pub mag_min_undisturbed_time: f64,
    /// Longest time the heading correction is switched off by a disturbance, s (default 60).
    pub mag_max_rejection_time: f64,
    /// Factor by which the heading gain is lowered after that time, and the rejection time
    /// is paid back when undisturbed (default 2).
    pub mag_rejection_factor: f64,
}

impl Default for VqfParams {
    /// The published defaults (the package's `VQFParams()`).
    fn default() -> Self {
        VqfParams {
            tau_acc: 3.0,
            tau_mag: 9.0,
            motion_bias_est_enabled: true,
            rest_bias_est_enabled: true,
            mag_dist_rejection_enabled: true,
            bias_sigma_init: 0.5,
            bias_forgetting_time: 100.0,
            bias_clip: 2.0,
            bias_sigma_motion: 0.1,
            bias_vertical_forgetting_factor: 0.0001,
            bias_sigma_rest: 0.03,
            rest_min_t: 1.5,
            rest_filter_tau: 0.5,
            rest_th_gyr: 2.0,
            rest_th_acc: 0.5,
            mag_current_tau: 0.05,
            mag_ref_tau: 20.0,
            mag_norm_th: 0.1,
            mag_dip_th: 10.0,
            mag_new_time: 20.0,
            mag_new_first_time: 5.0,
            mag_new_min_gyr: 20.0,
            mag_min_undisturbed_time: 0.5,
            mag_max_rejection_time: 60.0,
            mag_rejection_factor: 2.0,
        }
    }
}

/// VQF's settings, shared by all the recordings of a call: its parameters, the sample times of
/// the three sensors (the package's `VQF(gyrTs, accTs, magTs)`) and the output's earth frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VqfConfig {
    /// The filter's parameters.
    pub params: VqfParams,
    /// Gyroscope sample time, s.
    pub gyr_ts: f64,
    /// Accelerometer sample time, s.
    pub acc_ts: f64,
    /// Magnetometer sample time, s.
    pub mag_ts: f64,
    /// The earth frame of the orientation.
    pub frame: EarthFrame,
}

impl VqfConfig {
    /// `params` with every sensor sampled at `ts` seconds, in `frame`.
    pub fn new(params: VqfParams, ts: f64, frame: EarthFrame) -> VqfConfig {
        VqfConfig {
            params,
            gyr_ts: ts,
            acc_ts: ts,
            mag_ts: ts,
            frame,
        }
    }

    /// Fails on a sample time or time constant the filter cannot run with.
    pub(crate) fn check(&self) -> Result<()> {
        let p = &self.params;
        check_positive("gyr_ts", self.gyr_ts)?;
        check_positive("acc_ts", self.acc_ts)?;
        check_positive("mag_ts", self.mag_ts)?;
        check_positive("tau_acc", p.tau_acc)?;
        check_positive("rest_filter_tau", p.rest_filter_tau)?;
        check_positive("bias_forgetting_time", p.bias_forgetting_time)?;
        check_positive("mag_rejection_factor", p.mag_rejection_factor)?;
        let finite = [
            ("tau_mag", p.tau_mag),
            ("bias_sigma_init", p.bias_sigma_init),
            ("bias_clip", p.bias_clip),
            ("bias_sigma_motion", p.bias_sigma_motion),
            (
                "bias_vertical_forgetting_factor",
                p.bias_vertical_forgetting_factor,
            ),
            ("bias_sigma_rest", p.bias_sigma_rest),
            ("rest_min_t", p.rest_min_t),
            ("rest_th_gyr", p.rest_th_gyr),
            ("rest_th_acc", p.rest_th_acc),
            ("mag_current_tau", p.mag_current_tau),
            ("mag_ref_tau", p.mag_ref_tau),
            ("mag_norm_th", p.mag_norm_th),
            ("mag_dip_th", p.mag_dip_th),
            ("mag_new_time", p.mag_new_time),
            ("mag_new_first_time", p.mag_new_first_time),
            ("mag_new_min_gyr", p.mag_new_min_gyr),
            ("mag_min_undisturbed_time", p.mag_min_undisturbed_time),
            ("mag_max_rejection_time", p.mag_max_rejection_time),
        ];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(Error::InvalidParameter {
                    name,
                    reason: format!("{v} is not finite"),
                });
            }
        }
        Ok(())
    }
}

/// A second-order low-pass filter's running state for `N` channels (kept in f64 in both
/// precisions, as the package does): before it starts, the mean of the samples seen (so that
/// it does not start from one sample), then the two delay values of each channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass<const N: usize> {
    /// Samples averaged so far (the filter starts once they span its time constant).
    pub count: f64,
    /// Their sum, while warming up.
    pub sum: [f64; N],
    /// The delay line of each channel, once started.
    pub z: [[f64; 2]; N],
    /// Whether the filter has started.
    pub started: bool,
}

impl<const N: usize> Default for LowPass<N> {
    /// A filter that has seen no sample.
    fn default() -> Self {
        LowPass {
            count: 0.0,
            sum: [0.0; N],
            z: [[0.0; 2]; N],
            started: false,
        }
    }
}

impl<const N: usize> LowPass<N> {
    pub(crate) fn is_finite(&self) -> bool {
        self.count.is_finite()
            && self.sum.iter().all(|v| v.is_finite())
            && self.z.iter().flatten().all(|v| v.is_finite())
    }
}

/// A second-order Butterworth low-pass filter's coefficients (b0, b1, b2; a1, a2 with a0 = 1),
/// its step response's non-oscillating part having time constant `tau` at sample time `ts`;
/// a pass-through where `tau` is under half a sample (the cut-off beyond Nyquist).
pub(crate) fn butterworth(tau: f64, ts: f64) -> ([f64; 3], [f64; 2]) {
    if tau < ts / 2.0 {
        return ([1.0, 0.0, 0.0], [0.0, 0.0]);
    }
    let fc = (std::f64::consts::SQRT_2 / (2.0 * std::f64::consts::PI)) / tau;
    let c = (std::f64::consts::PI * fc * ts).tan();
    let d = c * c + std::f64::consts::SQRT_2 * c + 1.0;
    let b0 = c * c / d;
    (
        [b0, 2.0 * b0, b0],
        [
            2.0 * (c * c - 1.0) / d,
            (1.0 - std::f64::consts::SQRT_2 * c + c * c) / d,
        ],
    )
}

/// The gain of a first-order filter of time constant `tau` at sample time `ts`
/// (0 for `tau` < 0: no update; 1 for `tau` = 0).
pub(crate) fn gain_from_tau(tau: f64, ts: f64) -> f64 {
    if tau < 0.0 {
        0.0
    } else if tau == 0.0 {
        1.0
    } else {
        1.0 - (-ts / tau).exp()
    }
}

pub mod f32;
pub mod f64;

#[cfg(test)]
mod tests {
    use super::*;

    /// The filter's steady state passes a constant through, as a low-pass filter must.
    #[test]
    fn the_butterworth_filter_has_unit_dc_gain() {
        let (b, a) = butterworth(3.0, 1.0 / 285.7);
        // Both sums are about 1e-6 (the poles sit close to 1), so the ratio keeps ~1e-10.
        let dc = (b[0] + b[1] + b[2]) / (1.0 + a[0] + a[1]);
        assert!((dc - 1.0).abs() < 1e-9, "{dc}");
        assert_eq!(butterworth(0.001, 0.01), ([1.0, 0.0, 0.0], [0.0, 0.0]));
    }

    #[test]
    fn first_order_gains() {
        assert_eq!(gain_from_tau(-1.0, 0.01), 0.0);
        assert_eq!(gain_from_tau(0.0, 0.01), 1.0);
        assert!((gain_from_tau(9.0, 0.01) - (1.0 - (-0.01f64 / 9.0).exp())).abs() < 1e-15);
    }
}
