//! `quatflux imu --orientation vqf|vqf6d`: VQF's options (named after the paper's parameters)
//! and the filter run chunk by chunk ahead of the pipeline, its state carried across chunks.

use clap::Args;
use glam::{DQuat, DVec3, Quat, Vec3};
use quatflux::filter::Batch;
use quatflux::filter::vqf::{VqfConfig, VqfParams, f32 as v32, f64 as v64};

/// VQF's parameters (defaults: the paper's and the `vqf` package's).
#[derive(Args, Debug, Clone)]
pub struct VqfArgs {
    /// Add the gyro bias estimate bx,by,bz (rad/s, sensor frame) to the output (vqf, vqf6d).
    #[arg(long)]
    pub bias: bool,
    /// VQF: time constant of the accelerometer low-pass filter (tauAcc), s.
    #[arg(long, default_value_t = 3.0)]
    pub tau_acc: f64,
    /// VQF: time constant of the magnetometer heading correction (tauMag), s.
    #[arg(long, default_value_t = 9.0, allow_hyphen_values = true)]
    pub tau_mag: f64,
    /// VQF: no gyro bias estimation in motion (motionBiasEstEnabled off).
    #[arg(long)]
    pub no_motion_bias_est: bool,
    /// VQF: no gyro bias estimation at rest (restBiasEstEnabled off).
    #[arg(long)]
    pub no_rest_bias_est: bool,
    /// VQF: no magnetic disturbance rejection (magDistRejectionEnabled off).
    #[arg(long)]
    pub no_mag_dist_rejection: bool,
    /// VQF: standard deviation of the initial bias estimate (biasSigmaInit), °/s.
    #[arg(long, default_value_t = 0.5)]
    pub bias_sigma_init: f64,
    /// VQF: time for the bias uncertainty to grow by 0.1 °/s (biasForgettingTime), s.
    #[arg(long, default_value_t = 100.0)]
    pub bias_forgetting_time: f64,
    /// VQF: largest bias estimate (biasClip), °/s.
    #[arg(long, default_value_t = 2.0)]
    pub bias_clip: f64,
    /// VQF: standard deviation of the converged bias in motion (biasSigmaMotion), °/s.
    #[arg(long, default_value_t = 0.1)]
    pub bias_sigma_motion: f64,
    /// VQF: relative update rate of the vertical bias in motion (biasVerticalForgettingFactor).
    #[arg(long, default_value_t = 0.0001)]
    pub bias_vertical_forgetting_factor: f64,
    /// VQF: standard deviation of the converged bias at rest (biasSigmaRest), °/s.
    #[arg(long, default_value_t = 0.03)]
    pub bias_sigma_rest: f64,
    /// VQF: time the rest thresholds must hold (restMinT), s.
    #[arg(long, default_value_t = 1.5)]
    pub rest_min_t: f64,
    /// VQF: time constant of the rest detection's low-pass filters (restFilterTau), s.
    #[arg(long, default_value_t = 0.5)]
    pub rest_filter_tau: f64,
    /// VQF: rest threshold of the gyro (restThGyr), °/s.
    #[arg(long, default_value_t = 2.0)]
    pub rest_th_gyr: f64,
    /// VQF: rest threshold of the accelerometer (restThAcc), m/s².
    #[arg(long, default_value_t = 0.5)]
    pub rest_th_acc: f64,
    /// VQF: time constant of the field norm and dip filter (magCurrentTau), s.
    #[arg(long, default_value_t = 0.05)]
    pub mag_current_tau: f64,
    /// VQF: time constant of the reference field's adaptation (magRefTau), s.
    #[arg(long, default_value_t = 20.0)]
    pub mag_ref_tau: f64,
    /// VQF: relative threshold of the field norm (magNormTh).
    #[arg(long, default_value_t = 0.1)]
    pub mag_norm_th: f64,
    /// VQF: threshold of the dip angle (magDipTh), °.
    #[arg(long, default_value_t = 10.0)]
    pub mag_dip_th: f64,
    /// VQF: time a new field must be steady in motion to be accepted (magNewTime), s.
    #[arg(long, default_value_t = 20.0)]
    pub mag_new_time: f64,
    /// VQF: the same for the first field (magNewFirstTime), s.
    #[arg(long, default_value_t = 5.0)]
    pub mag_new_first_time: f64,
    /// VQF: smallest angular rate for a new field's time to count (magNewMinGyr), °/s.
    #[arg(long, default_value_t = 20.0)]
    pub mag_new_min_gyr: f64,
    /// VQF: time the field must agree before it is undisturbed (magMinUndisturbedTime), s.
    #[arg(long, default_value_t = 0.5)]
    pub mag_min_undisturbed_time: f64,
    /// VQF: longest rejection of the heading correction (magMaxRejectionTime), s.
    #[arg(long, default_value_t = 60.0)]
    pub mag_max_rejection_time: f64,
    /// VQF: gain reduction after that time (magRejectionFactor).
    #[arg(long, default_value_t = 2.0)]
    pub mag_rejection_factor: f64,
}

impl VqfArgs {
    /// The library's parameters.
    pub fn params(&self) -> VqfParams {
        VqfParams {
            tau_acc: self.tau_acc,
            tau_mag: self.tau_mag,
            motion_bias_est_enabled: !self.no_motion_bias_est,
            rest_bias_est_enabled: !self.no_rest_bias_est,
            mag_dist_rejection_enabled: !self.no_mag_dist_rejection,
            bias_sigma_init: self.bias_sigma_init,
            bias_forgetting_time: self.bias_forgetting_time,
            bias_clip: self.bias_clip,
            bias_sigma_motion: self.bias_sigma_motion,
            bias_vertical_forgetting_factor: self.bias_vertical_forgetting_factor,
            bias_sigma_rest: self.bias_sigma_rest,
            rest_min_t: self.rest_min_t,
            rest_filter_tau: self.rest_filter_tau,
            rest_th_gyr: self.rest_th_gyr,
            rest_th_acc: self.rest_th_acc,
            mag_current_tau: self.mag_current_tau,
            mag_ref_tau: self.mag_ref_tau,
            mag_norm_th: self.mag_norm_th,
            mag_dip_th: self.mag_dip_th,
            mag_new_time: self.mag_new_time,
            mag_new_first_time: self.mag_new_first_time,
            mag_new_min_gyr: self.mag_new_min_gyr,
            mag_min_undisturbed_time: self.mag_min_undisturbed_time,
            mag_max_rejection_time: self.mag_max_rejection_time,
            mag_rejection_factor: self.mag_rejection_factor,
        }
    }
}

/// A precision VQF runs in: its vector type (the implementor), quaternion, state and the
/// library's facade of that precision (f32: the engine `--backend` chose, GPU or CPU).
pub trait VqfPrecision: Sized + Copy + Default {
    /// The quaternion type.
    type Q: Copy + Default;
    /// The filter's running state.
    type State: Copy;
    /// The facade that runs it.
    type Engine<'e>;
    /// The state before the first sample.
    fn start(cfg: &VqfConfig) -> Self::State;
    /// One recording's chunk through the facade.
    fn run(
        engine: &Self::Engine<'_>,
        cfg: &VqfConfig,
        batch: &Batch<'_, Self>,
        state: &mut Self::State,
        out: &mut [Self::Q],
        bias: &mut [Self],
    ) -> quatflux::Result<()>;
}

impl VqfPrecision for Vec3 {
    type Q = Quat;
    type State = v32::VqfState;
    type Engine<'e> = quatflux::F32<'e>;
    fn start(cfg: &VqfConfig) -> Self::State {
        v32::VqfState::new(cfg)
    }
    fn run(
        engine: &quatflux::F32<'_>,
        cfg: &VqfConfig,
        batch: &Batch<'_, Self>,
        state: &mut Self::State,
        out: &mut [Quat],
        bias: &mut [Vec3],
    ) -> quatflux::Result<()> {
        engine.vqf(cfg, batch, std::slice::from_mut(state), out, Some(bias))
    }
}

impl VqfPrecision for DVec3 {
    type Q = DQuat;
    type State = v64::VqfState;
    type Engine<'e> = quatflux::F64;
    fn start(cfg: &VqfConfig) -> Self::State {
        v64::VqfState::new(cfg)
    }
    fn run(
        engine: &quatflux::F64,
        cfg: &VqfConfig,
        batch: &Batch<'_, Self>,
        state: &mut Self::State,
        out: &mut [DQuat],
        bias: &mut [DVec3],
    ) -> quatflux::Result<()> {
        engine.vqf(cfg, batch, std::slice::from_mut(state), out, Some(bias))
    }
}

/// VQF over one recording, chunk by chunk: the orientations of the last chunk (the pipeline's
/// given orientation) and its bias estimates.
pub struct VqfRun<V: VqfPrecision> {
    cfg: VqfConfig,
    state: V::State,
    /// Samples consumed so far (error rows count from the recording's start).
    samples: usize,
    /// Whether the magnetometer is used (vqf: 9D) or not (vqf6d).
    use_mag: bool,
    /// The last chunk's orientations and bias estimates.
    pub quats: Vec<V::Q>,
    /// The last chunk's bias estimates, rad/s.
    pub bias: Vec<V>,
}

impl<V: VqfPrecision> VqfRun<V> {
    /// A run of `cfg` from the first sample, 9D when `use_mag`.
    pub fn new(cfg: VqfConfig, use_mag: bool) -> VqfRun<V> {
        VqfRun {
            state: V::start(&cfg),
            cfg,
            samples: 0,
            use_mag,
            quats: Vec::new(),
            bias: Vec::new(),
        }
    }

    /// Runs the next chunk on `engine`; a bad sample is reported at its row from the
    /// recording's start.
    pub fn push(
        &mut self,
        engine: &V::Engine<'_>,
        gyro: &[V],
        accel: &[V],
        mag: Option<&[V]>,
    ) -> quatflux::Result<()> {
        let n = accel.len();
        self.quats.clear();
        self.quats.resize(n, V::Q::default());
        self.bias.clear();
        self.bias.resize(n, V::default());
        let batch = Batch {
            offsets: &[0, n],
            gyro,
            accel,
            mag: if self.use_mag { mag } else { None },
        };
        let r = V::run(
            engine,
            &self.cfg,
            &batch,
            &mut self.state,
            &mut self.quats,
            &mut self.bias,
        );
        match r {
            Err(quatflux::Error::InRecording { source, .. }) => match *source {
                quatflux::Error::NonFinite { field, row } => Err(quatflux::Error::NonFinite {
                    field,
                    row: self.samples + row,
                }),
                e => Err(e),
            },
            Err(e) => Err(e),
            Ok(()) => {
                self.samples += n;
                Ok(())
            }
        }
    }
}
