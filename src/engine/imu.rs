//! The facades' integration, IMU pipeline and filter methods (whole recordings, many
//! recordings, per-sample steps), written by hand: they take configurations and states that the
//! operation table does not describe.

use super::{F32, F64};
use crate::Frame;
use crate::error::Result;
use crate::filter::vqf::VqfConfig;
use crate::filter::{Batch, FilterConfig, FilterState};
use crate::imu::{ImuConfig, ImuTrack, Orientation, Recording};

impl F32<'_> {
    /// Whether the calls run on the GPU.
    pub fn on_gpu(&self) -> bool {
        self.gpu.is_some()
    }

    /// This facade on the CPU engine, whatever engine was chosen.
    pub fn cpu(&self) -> F32<'static> {
        F32 { gpu: None }
    }

    /// Integrates angular rates (rad/s) with each sample's own time step `steps[k]` (seconds):
    /// `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)` (body) or `exp(ω_k·dt_k) ⊗ q_{k−1}` (world); on the GPU
    /// the steps travel with the rates, as f32.
    ///
    /// # Errors
    /// As [`F32::integrate_gyro`]; a bad step ([`crate::imu::check_steps`]).
    pub fn integrate_gyro_steps(
        &self,
        omega: &[glam::Vec3],
        steps: &[f64],
        initial: glam::Quat,
        frame: Frame,
        out: &mut [glam::Quat],
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.integrate_gyro_steps(omega, steps, initial, frame, out),
            None => crate::imu::f32::integrate_steps(omega, steps, initial, frame, out),
        }
    }

    /// The IMU pipeline with each sample's own time step: see
    /// [`crate::imu::f32::process_steps`] (on the GPU, [`Gpu::imu_steps`]).
    ///
    /// # Errors
    /// As [`crate::imu::f32::process_steps`], plus [`Error::Gpu`].
    #[allow(clippy::too_many_arguments)]
    pub fn imu_steps(
        &self,
        orientation: Orientation<'_, glam::Quat>,
        gyro: &[glam::Vec3],
        accel: &[glam::Vec3],
        mag: Option<&[glam::Vec3]>,
        cfg: &ImuConfig,
        steps: &[f64],
        track: &mut ImuTrack<glam::Quat, glam::Vec3>,
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.imu_steps_into(orientation, gyro, accel, mag, cfg, steps, track),
            None => crate::imu::f32::process_steps_into(
                orientation,
                gyro,
                accel,
                mag,
                cfg,
                steps,
                track,
            ),
        }
    }

    /// An orientation filter with each sample's own time step: see
    /// [`crate::filter::f32::run_steps`] (on the GPU, [`Gpu::filter_steps`]).
    ///
    /// # Errors
    /// As [`crate::filter::f32::run_steps`], plus [`Error::Gpu`].
    pub fn filter_steps(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, glam::Vec3>,
        steps: &[f64],
        states: &mut [FilterState<glam::Quat, glam::Vec3>],
        out: &mut [glam::Quat],
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.filter_steps(cfg, batch, steps, states, out),
            None => crate::filter::f32::run_steps(cfg, batch, steps, states, out),
        }
    }

    /// Integrates body- or world-frame angular rates (rad/s) into orientations from `initial`:
    /// [`F32::gyro_to_delta`] then [`F32::prefix_product`], in one pass over the rates on
    /// either engine (no increments buffer; on the CPU the increments and the running
    /// orientation are f64, on the GPU double-f32).
    ///
    /// # Errors
    /// A bad `dt`, mismatched lengths, a non-finite rate, a zero-norm `initial`; [`Error::Gpu`].
    pub fn integrate_gyro(
        &self,
        omega: &[glam::Vec3],
        dt: f32,
        initial: glam::Quat,
        frame: Frame,
        out: &mut [glam::Quat],
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.integrate_gyro(omega, dt, initial, frame, out),
            None => crate::cpu::f32::integrate_gyro(omega, dt, initial, frame, out),
        }
    }

    /// The IMU pipeline of one recording into `track` (its buffers reused): see
    /// [`crate::imu`] for the equations.
    ///
    /// # Errors
    /// As [`crate::imu::process_into`], plus [`Error::Gpu`].
    pub fn imu(
        &self,
        orientation: Orientation<'_, glam::Quat>,
        gyro: &[glam::Vec3],
        accel: &[glam::Vec3],
        mag: Option<&[glam::Vec3]>,
        cfg: &ImuConfig,
        track: &mut ImuTrack<glam::Quat, glam::Vec3>,
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.imu_into(orientation, gyro, accel, mag, cfg, track),
            None => crate::imu::process_into(orientation, gyro, accel, mag, cfg, track),
        }
    }

    /// The IMU pipeline of many independent recordings at once, each on its dt or on its own
    /// time steps ([`Recording::steps`]).
    ///
    /// # Errors
    /// The first failing recording's error, as [`Error::InRecording`]; [`Error::Gpu`].
    pub fn imu_many(
        &self,
        recordings: &[Recording<'_>],
    ) -> Result<Vec<ImuTrack<glam::Quat, glam::Vec3>>> {
        match self.gpu {
            Some(gpu) => gpu.imu_many(recordings),
            None => crate::imu::process_many(recordings),
        }
    }

    /// Runs an orientation filter (Madgwick, Mahony) over many recordings, continuing each from
    /// its state: see [`crate::filter`].
    ///
    /// # Errors
    /// As [`crate::filter::f32::run`], plus [`Error::Gpu`].
    pub fn filter(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, glam::Vec3>,
        states: &mut [FilterState<glam::Quat, glam::Vec3>],
        out: &mut [glam::Quat],
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.filter(cfg, batch, states, out),
            None => crate::filter::f32::run(cfg, batch, states, out),
        }
    }

    /// Runs VQF over many recordings, continuing each from its state, the bias estimate
    /// (rad/s) into `bias` if given: see [`crate::filter::vqf`] (on the GPU, [`Gpu::vqf`]).
    ///
    /// # Errors
    /// As [`crate::filter::vqf::f32::run`], plus [`Error::Gpu`].
    pub fn vqf(
        &self,
        cfg: &VqfConfig,
        batch: &Batch<'_, glam::Vec3>,
        states: &mut [crate::filter::vqf::f32::VqfState],
        out: &mut [glam::Quat],
        bias: Option<&mut [glam::Vec3]>,
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.vqf(cfg, batch, states, out, bias),
            None => crate::filter::vqf::f32::run(cfg, batch, states, out, bias),
        }
    }
}

impl F64 {
    /// Whether the calls run on the GPU: never (the GPU kernels are f32).
    pub fn on_gpu(&self) -> bool {
        false
    }

    /// This facade (the f64 operations always run on the CPU engine).
    pub fn cpu(&self) -> F64 {
        F64
    }

    /// Integrates angular rates (rad/s) with each sample's own time step `steps[k]` (seconds):
    /// `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)` (body) or `exp(ω_k·dt_k) ⊗ q_{k−1}` (world).
    ///
    /// # Errors
    /// As [`F64::integrate_gyro`]; a bad step ([`crate::imu::check_steps`]).
    pub fn integrate_gyro_steps(
        &self,
        omega: &[glam::DVec3],
        steps: &[f64],
        initial: glam::DQuat,
        frame: Frame,
        out: &mut [glam::DQuat],
    ) -> Result<()> {
        crate::imu::f64::integrate_steps(omega, steps, initial, frame, out)
    }

    /// The IMU pipeline with each sample's own time step: see
    /// [`crate::imu::f64::process_steps`].
    ///
    /// # Errors
    /// As [`crate::imu::f64::process_steps`].
    #[allow(clippy::too_many_arguments)]
    pub fn imu_steps(
        &self,
        orientation: Orientation<'_, glam::DQuat>,
        gyro: &[glam::DVec3],
        accel: &[glam::DVec3],
        mag: Option<&[glam::DVec3]>,
        cfg: &ImuConfig,
        steps: &[f64],
        track: &mut ImuTrack<glam::DQuat, glam::DVec3>,
    ) -> Result<()> {
        crate::imu::f64::process_steps_into(orientation, gyro, accel, mag, cfg, steps, track)
    }

    /// An orientation filter with each sample's own time step: see
    /// [`crate::filter::f64::run_steps`].
    ///
    /// # Errors
    /// As [`crate::filter::f64::run_steps`].
    pub fn filter_steps(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, glam::DVec3>,
        steps: &[f64],
        states: &mut [FilterState<glam::DQuat, glam::DVec3>],
        out: &mut [glam::DQuat],
    ) -> Result<()> {
        crate::filter::f64::run_steps(cfg, batch, steps, states, out)
    }

    /// Integrates body- or world-frame angular rates (rad/s) into orientations from `initial`,
    /// in one pass over the rates (no increments buffer).
    ///
    /// # Errors
    /// A bad `dt`, mismatched lengths, a non-finite rate, a zero-norm `initial`.
    pub fn integrate_gyro(
        &self,
        omega: &[glam::DVec3],
        dt: f64,
        initial: glam::DQuat,
        frame: Frame,
        out: &mut [glam::DQuat],
    ) -> Result<()> {
        crate::cpu::f64::integrate_gyro(omega, dt, initial, frame, out)
    }

    /// The IMU pipeline of one recording into `track`: see [`crate::imu`] for the equations.
    ///
    /// # Errors
    /// As [`crate::imu::f64::process_into`].
    pub fn imu(
        &self,
        orientation: Orientation<'_, glam::DQuat>,
        gyro: &[glam::DVec3],
        accel: &[glam::DVec3],
        mag: Option<&[glam::DVec3]>,
        cfg: &ImuConfig,
        track: &mut ImuTrack<glam::DQuat, glam::DVec3>,
    ) -> Result<()> {
        crate::imu::f64::process_into(orientation, gyro, accel, mag, cfg, track)
    }

    /// The IMU pipeline of many independent recordings at once, each on its dt or on its own
    /// time steps ([`Recording::steps`]).
    ///
    /// # Errors
    /// The first failing recording's error, as [`Error::InRecording`].
    pub fn imu_many(
        &self,
        recordings: &[Recording<'_, glam::DQuat, glam::DVec3>],
    ) -> Result<Vec<ImuTrack<glam::DQuat, glam::DVec3>>> {
        crate::imu::f64::process_many(recordings)
    }

    /// Runs an orientation filter (Madgwick, Mahony) over many recordings, continuing each from
    /// its state: see [`crate::filter`].
    ///
    /// # Errors
    /// As [`crate::filter::f64::run`].
    pub fn filter(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, glam::DVec3>,
        states: &mut [FilterState<glam::DQuat, glam::DVec3>],
        out: &mut [glam::DQuat],
    ) -> Result<()> {
        crate::filter::f64::run(cfg, batch, states, out)
    }

    /// Runs VQF over many recordings, continuing each from its state, the bias estimate
    /// (rad/s) into `bias` if given: see [`crate::filter::vqf`].
    ///
    /// # Errors
    /// As [`crate::filter::vqf::f64::run`].
    pub fn vqf(
        &self,
        cfg: &VqfConfig,
        batch: &Batch<'_, glam::DVec3>,
        states: &mut [crate::filter::vqf::f64::VqfState],
        out: &mut [glam::DQuat],
        bias: Option<&mut [glam::DVec3]>,
    ) -> Result<()> {
        crate::filter::vqf::f64::run(cfg, batch, states, out, bias)
    }
}
