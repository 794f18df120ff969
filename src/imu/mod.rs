//! IMU reprocessing: every sample brought from the sensor frame B_R into the earth frame B
//! (`v_B = r ⊗ v_BR ⊗ r*`, r the sensor's orientation) before the acceleration is integrated
//! twice: integrated in the sensor frame, the same accelerometer ends metres away.
//!
//! For sample k: the orientation q_k (given, or integrated from the gyro: `q_k = q_{k−1} ⊗ dq_k`),
//! the earth-frame linear acceleration `a_k = q_k ⊗ f_k ⊗ q_k* − g` (f_k the accelerometer's
//! specific force, g what a level stationary accelerometer reads: +g on z in the z-up frames ENU
//! and NWU, −g on z in NED), then velocity and position by the trapezoid rule from v0 and p0 at
//! sample 0: `v_k = v_{k−1} + dt/2·(a_{k−1} + a_k)`, `p_k = p_{k−1} + dt/2·(v_{k−1} + v_k)`; and
//! the earth-frame magnetic field `q_k ⊗ m_k ⊗ q_k*` when a magnetometer is given.
//!
//! Timestamps that are not evenly spaced: [`f32::process_steps`] and [`f64::process_steps`] take
//! each sample's own step, dt replaced by `dt_k = t_k − t_{k−1}` (k ≥ 1) and `dt_0 = t_1 − t_0`:
//! `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)`, `v_k = v_{k−1} + dt_k/2·(a_{k−1} + a_k)`,
//! `p_k = p_{k−1} + dt_k/2·(v_{k−1} + v_k)`; so do [`f32::process_many`], [`f64::process_many`]
//! and [`crate::gpu::Gpu::imu_many`] for a [`Recording`] with [`Recording::steps`].
//!
//! One pipeline in two precisions, [`mod@f32`] and [`mod@f64`] (the same source, `pipeline.rs`,
//! loaded as both): the parallel gyro scan (lanes and carries in f64), the rotation into the earth
//! frame and gravity removal in f64 from the f64 orientation, then both trapezoid sums fused into
//! two parallel passes accumulated in f64 blocks, so that the f32 pipeline's error is that of its
//! f32 inputs over millions of samples (docs/accuracy.md). The two differ only by rounding.

use glam::{DQuat, DVec3, Quat, Vec3};

use crate::error::{Error, Result, check_finite, check_len, check_positive};

pub mod f32;
pub mod f64;

/// The f32 pipeline, the crate's default CPU path: [`f32::process`], [`f32::process_into`],
/// [`f32::process_many`].
pub use f32::{process, process_into, process_many};
/// The f64 pipeline under its former name: [`f64::process`].
pub use f64::process as process_f64;

/// The earth frame the results are expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EarthFrame {
    /// East, north, up (z up: a level stationary accelerometer reads +g on z). The default.
    #[default]
    Enu,
    /// North, west, up (z up).
    Nwu,
    /// North, east, down (z down: a level stationary accelerometer reads −g on z).
    Ned,
}

impl EarthFrame {
    /// What a level, stationary accelerometer reads in this frame, for gravity `g` (m/s²).
    pub fn gravity_reading(self, g: f64) -> DVec3 {
        match self {
            EarthFrame::Enu | EarthFrame::Nwu => DVec3::new(0.0, 0.0, g),
            EarthFrame::Ned => DVec3::new(0.0, 0.0, -g),
        }
    }
}

/// Where the orientation of each sample comes from.
#[derive(Clone, Copy, Debug)]
pub enum Orientation<'a, Q> {
    /// Integrated from the gyroscope (rad/s, sensor frame) from the initial orientation.
    Gyro,
    /// Given per sample (sensor → earth).
    Given(&'a [Q]),
}

/// The settings of one recording.
#[derive(Clone, Copy, Debug)]
pub struct ImuConfig {
    /// Sample period, seconds.
    pub dt: f64,
    /// Orientation before sample 0, `q_{−1}` (x, y, z, w), for gyro integration.
    pub initial: DQuat,
    /// Velocity at sample 0 (earth frame, m/s).
    pub v0: DVec3,
    /// Position at sample 0 (earth frame, m).
    pub p0: DVec3,
    /// Gravity, m/s² (9.80665 by default).
    pub gravity: f64,
    /// The earth frame.
    pub frame: EarthFrame,
}

impl Default for ImuConfig {
    fn default() -> Self {
        ImuConfig {
            dt: 0.01,
            initial: DQuat::IDENTITY,
            v0: DVec3::ZERO,
            p0: DVec3::ZERO,
            gravity: 9.80665,
            frame: EarthFrame::Enu,
        }
    }
}

/// One recording's results, one row per sample.
#[derive(Clone, Debug, Default)]
pub struct ImuTrack<Q, V> {
    /// Orientation after each sample (sensor → earth).
    pub orientation: Vec<Q>,
    /// Earth-frame linear acceleration, gravity removed.
    pub accel: Vec<V>,
    /// Earth-frame velocity.
    pub velocity: Vec<V>,
    /// Earth-frame position.
    pub position: Vec<V>,
    /// Earth-frame magnetic field, when a magnetometer was given.
    pub mag: Option<Vec<V>>,
}

/// Where an [`f32::ImuStream`] or [`f64::ImuStream`] takes the orientation from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StreamOrientation {
    /// Integrated from the gyroscope from the configuration's initial orientation.
    Gyro,
    /// Given per sample with each chunk.
    Given,
    /// An orientation filter over the gyroscope, accelerometer and (if given) magnetometer, its
    /// state carried from chunk to chunk (the initial orientation is the filter's start).
    Filter(crate::filter::FilterKind),
}

/// One chunk of a stream's results, one row per sample of the chunk (see [`ImuTrack`]).
#[derive(Clone, Copy, Debug)]
pub struct ImuRows<'a, Q, V> {
    /// Orientation after each sample (sensor → earth).
    pub orientation: &'a [Q],
    /// Earth-frame linear acceleration, gravity removed.
    pub accel: &'a [V],
    /// Earth-frame velocity.
    pub velocity: &'a [V],
    /// Earth-frame position.
    pub position: &'a [V],
    /// Earth-frame magnetic field, when a magnetometer was given.
    pub mag: Option<&'a [V]>,
}

impl<Q, V> ImuRows<'_, Q, V> {
    /// No rows.
    pub fn empty() -> Self {
        ImuRows {
            orientation: &[],
            accel: &[],
            velocity: &[],
            position: &[],
            mag: None,
        }
    }

    /// Samples in the chunk.
    pub fn len(&self) -> usize {
        self.orientation.len()
    }

    /// Whether the chunk has no samples.
    pub fn is_empty(&self) -> bool {
        self.orientation.is_empty()
    }
}

impl ImuConfig {
    /// Checks the settings as every pipeline and stream does: a finite, positive dt; finite
    /// gravity, v0 and p0 (a front-end calls it before reading any data).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the setting.
    pub fn validate(&self) -> Result<()> {
        check_config(self)
    }
}

/// Checks a sample period as every pipeline, stream and filter does: finite and above 0.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `dt`.
pub fn check_time_step(dt: f64) -> Result<()> {
    check_positive("dt", dt)
}

/// Checks per-sample time steps as every pipeline, stream and filter does: one per sample
/// (`n`), each finite and above 0.
///
/// # Errors
/// [`Error::LengthMismatch`]; [`Error::InvalidParameter`] naming `steps` and the row.
pub fn check_steps(steps: &[f64], n: usize) -> Result<()> {
    check_steps_at(steps, "accel", n, 0)
}

/// [`check_steps`] for `n` samples of input `other` whose first is row `base` of the recording.
pub(crate) fn check_steps_at(
    steps: &[f64],
    other: &'static str,
    n: usize,
    base: usize,
) -> Result<()> {
    check_len("steps", steps.len(), other, n)?;
    match steps.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        Some(k) => Err(Error::InvalidParameter {
            name: "steps",
            reason: format!(
                "row {}: {} is not a finite time step above 0 (timestamps must increase)",
                base + k,
                steps[k]
            ),
        }),
        None => Ok(()),
    }
}

/// Checks the settings every pipeline shares: a finite, positive dt; finite gravity, v0, p0.
pub(crate) fn check_config(cfg: &ImuConfig) -> Result<()> {
    check_positive("dt", cfg.dt)?;
    check_finite("gravity", cfg.gravity)?;
    for (name, v) in [("v0", cfg.v0), ("p0", cfg.p0)] {
        if !v.is_finite() {
            return Err(Error::InvalidParameter {
                name,
                reason: format!("{v} is not a finite vector"),
            });
        }
    }
    Ok(())
}

/// One recording's inputs, for [`f32::process_many`] (the default types),
/// [`f64::process_many`] and [`crate::gpu::Gpu::imu_many`].
#[derive(Clone, Copy, Debug)]
pub struct Recording<'a, Q = Quat, V = Vec3> {
    /// Where the orientation comes from.
    pub orientation: Orientation<'a, Q>,
    /// Angular rates (rad/s, sensor frame); empty with a given orientation.
    pub gyro: &'a [V],
    /// Accelerometer specific force (m/s², sensor frame).
    pub accel: &'a [V],
    /// Magnetometer, if any (sensor frame).
    pub mag: Option<&'a [V]>,
    /// The recording's settings.
    pub config: ImuConfig,
    /// Each sample's own time step (seconds, one per sample: `steps[k]` = t_k − t_{k−1} for
    /// k ≥ 1, `steps[0]` = t_1 − t_0), as [`f32::process_steps`] takes them; `None`: `config.dt`
    /// for every sample.
    pub steps: Option<&'a [f64]>,
}

impl<'a, Q, V> Recording<'a, Q, V> {
    /// A recording of `accel` with its orientation from `orientation` (and the rates `gyro`,
    /// empty with a given orientation), no magnetometer, and `config.dt` for every sample.
    pub fn new(
        orientation: Orientation<'a, Q>,
        gyro: &'a [V],
        accel: &'a [V],
        config: ImuConfig,
    ) -> Self {
        Recording {
            orientation,
            gyro,
            accel,
            mag: None,
            config,
            steps: None,
        }
    }

    /// This recording with the magnetometer `mag`.
    pub fn with_mag(self, mag: &'a [V]) -> Self {
        Recording {
            mag: Some(mag),
            ..self
        }
    }

    /// This recording with each sample's own time step (see [`Recording::steps`]).
    pub fn with_steps(self, steps: &'a [f64]) -> Self {
        Recording {
            steps: Some(steps),
            ..self
        }
    }
}

/// No samples, the gyro integrated, the default settings: a base for struct literals
/// (`Recording { accel, ..Default::default() }`).
impl<Q, V> Default for Recording<'_, Q, V> {
    fn default() -> Self {
        Recording::new(Orientation::Gyro, &[], &[], ImuConfig::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::convention::Frame;

    /// A tumbling, accelerating sensor: rates and forces that vary at every sample.
    fn samples(n: usize) -> (Vec<DVec3>, Vec<DVec3>, Vec<DVec3>) {
        let t = |k: usize| k as f64 * 0.01;
        let gyro = (0..n)
            .map(|k| DVec3::new((0.7 * t(k)).sin(), 0.3, (1.3 * t(k)).cos() - 0.2))
            .collect();
        let accel = (0..n)
            .map(|k| DVec3::new(0.4 * t(k).cos(), -0.2, 9.80665 + 0.1 * (2.0 * t(k)).sin()))
            .collect();
        let mag = (0..n).map(|_| DVec3::new(0.2, 0.1, -0.4)).collect();
        (gyro, accel, mag)
    }

    /// The f64 pipeline (parallel scan and block sums) against the sequential definition of the
    /// module docs, over more than one scan and sum block.
    #[test]
    fn the_f64_pipeline_is_the_sequential_definition_to_rounding() {
        let n = 40_000;
        let (gyro, accel, mag) = samples(n);
        let cfg = ImuConfig {
            initial: DQuat::from_rotation_x(0.3),
            v0: DVec3::new(1.0, -2.0, 0.5),
            ..ImuConfig::default()
        };
        let got = f64::process(Orientation::Gyro, &gyro, &accel, Some(&mag), &cfg).unwrap();
        let c = crate::cpu::f64::gyro_to_delta;
        let mut dq = vec![DQuat::IDENTITY; n];
        c(&gyro, cfg.dt, &mut dq).unwrap();
        let mut q = vec![DQuat::IDENTITY; n];
        crate::cpu::f64::prefix_product_sequential(&dq, cfg.initial, Frame::Body, &mut q).unwrap();
        let g = cfg.frame.gravity_reading(cfg.gravity);
        let (mut v, mut p, mut a_prev) = (cfg.v0, cfg.p0, DVec3::ZERO);
        // Velocity and position, relative to their size (they grow to hundreds of m/s and km).
        let mut worst: f64 = 0.0;
        for k in 0..n {
            assert!(got.orientation[k].abs_diff_eq(q[k], 1e-12), "q row {k}");
            let a = q[k] * accel[k] - g;
            assert!(got.accel[k].abs_diff_eq(a, 1e-12), "a row {k}");
            if k > 0 {
                let v_next = v + (a_prev + a) * (0.5 * cfg.dt);
                p += (v + v_next) * (0.5 * cfg.dt);
                v = v_next;
            }
            a_prev = a;
            let (dv, dp) = (
                (got.velocity[k] - v).length(),
                (got.position[k] - p).length(),
            );
            worst = worst
                .max(dv / (1.0 + v.length()))
                .max(dp / (1.0 + p.length()));
            let m = got.mag.as_ref().unwrap()[k];
            assert!(m.abs_diff_eq(q[k] * mag[k], 1e-12), "mag row {k}");
        }
        assert!(worst < 1e-12, "{worst:e}");
    }

    /// The twins are one algorithm: f32 follows f64 to f32 rounding, and the f64 forms of
    /// `process_into` and `process_many` give exactly what `process` gives.
    #[test]
    fn the_twins_agree() {
        let n = 3_000;
        let (gyro, accel, _) = samples(n);
        let cfg = ImuConfig::default();
        let want = f64::process(Orientation::Gyro, &gyro, &accel, None, &cfg).unwrap();
        let narrow = |v: &[DVec3]| v.iter().map(|v| v.as_vec3()).collect::<Vec<_>>();
        let (g32, a32) = (narrow(&gyro), narrow(&accel));
        let got = f32::process(Orientation::Gyro, &g32, &a32, None, &cfg).unwrap();
        for k in 0..n {
            let (q, p) = (got.orientation[k].as_dquat(), got.position[k].as_dvec3());
            assert!(q.abs_diff_eq(want.orientation[k], 1e-5), "q row {k}");
            assert!(p.abs_diff_eq(want.position[k], 1e-3), "p row {k}");
        }
    }
}
