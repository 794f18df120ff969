//! One API over both engines, chosen once: [`Engine::f32`] runs on the GPU or the CPU engine,
//! [`Engine::f64`] on the CPU engine, with the same method names and contracts.
//!
//! The facades are generated from the operation table (`src/ops.rs`), so the f32 and f64 APIs
//! cannot drift apart, and an operation added to the table is on both. The library never prints: what a front-end may want to show (the engine chosen, why a
//! software adapter was passed over) is in [`Engine::notes`] and goes to the `log` facade.

use crate::error::{Error, Result};
use crate::filter::{Batch, FilterConfig, FilterState};
use crate::gpu::{Gpu, GpuOptions};
use crate::imu::{ImuConfig, ImuTrack, Orientation, Recording};
use crate::{AngleUnit, EulerSeq, Frame};

/// The work (rows) below which [`Backend::Auto`] takes the CPU engine without creating a GPU
/// instance, when told the size ([`Engine::auto_for`]): opening a GPU costs more than the CPU
/// engine's whole run of fewer rows on any operation (derivation in docs/gpu.md).
pub const AUTO_GPU_MIN_ROWS: usize = 1 << 18;

/// Which engine runs the f32 calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// A real GPU when one is found; otherwise the CPU engine, with a note saying why. A software
    /// adapter (lavapipe, llvmpipe, WARP) is not chosen automatically: on the same cores the CPU
    /// engine is much faster (measured 14× on `rotate_each`); [`Backend::Gpu`] forces it. Told a
    /// work size under [`AUTO_GPU_MIN_ROWS`] ([`Engine::auto_for`]), it looks for no GPU at all.
    #[default]
    Auto,
    /// The GPU, or an error when there is no adapter.
    Gpu,
    /// The CPU engine.
    Cpu,
}

/// The engines, chosen once: the GPU context when the f32 calls run there, and the notes of
/// that choice.
pub struct Engine {
    gpu: Option<Gpu>,
    notes: Vec<String>,
}

/// The f32 operations, on the GPU when the [`Engine`] has one, else on [`crate::cpu::f32`].
#[derive(Clone, Copy)]
pub struct F32<'a> {
    gpu: Option<&'a Gpu>,
}

/// The f64 operations, on [`crate::cpu::f64`] (the GPU kernels are f32).
#[derive(Clone, Copy, Debug, Default)]
pub struct F64;

impl Engine {
    /// An engine on `backend`, with the default GPU options.
    ///
    /// # Errors
    /// [`Backend::Gpu`] without an adapter: [`Error::NoAdapter`]; a device that fails: [`Error::Gpu`].
    pub fn new(backend: Backend) -> Result<Engine> {
        Engine::with_options(backend, GpuOptions::default())
    }

    /// The CPU engine: no GPU instance is created.
    pub fn cpu() -> Engine {
        Engine {
            gpu: None,
            notes: Vec::new(),
        }
    }

    /// An engine whose f32 calls run on `gpu`, a context the caller built (on an adapter of its
    /// choice, e.g. from [`Gpu::adapters`]).
    pub fn from_gpu(gpu: Gpu) -> Engine {
        let mut engine = Engine {
            gpu: Some(gpu),
            notes: Vec::new(),
        };
        engine.notes.push(engine.describe());
        engine
    }

    /// An engine on `backend`, choosing the adapter with `options`.
    ///
    /// # Errors
    /// As [`Engine::new`].
    pub fn with_options(backend: Backend, options: GpuOptions) -> Result<Engine> {
        Engine::with_options_for(backend, options, None)
    }

    /// [`Backend::Auto`] for a job of `rows` rows: the CPU engine, with no GPU instance created,
    /// under [`AUTO_GPU_MIN_ROWS`]; else as [`Engine::new`].
    ///
    /// # Errors
    /// As [`Engine::new`].
    pub fn auto_for(rows: usize) -> Result<Engine> {
        Engine::with_options_for(Backend::Auto, GpuOptions::default(), Some(rows))
    }

    /// An engine on `backend` for a job of `rows` rows when known (the hint only changes
    /// [`Backend::Auto`]: see [`Engine::auto_for`]), choosing the adapter with `options`.
    ///
    /// # Errors
    /// As [`Engine::new`].
    pub fn with_options_for(
        backend: Backend,
        options: GpuOptions,
        rows: Option<usize>,
    ) -> Result<Engine> {
        let (gpu, note) = match backend {
            Backend::Cpu => (None, None),
            Backend::Gpu => (Some(Gpu::new(options)?), None),
            // Creating an instance alone costs tens of milliseconds and tens of MB (the drivers
            // load): more than the CPU engine needs for the whole job.
            Backend::Auto if rows.is_some_and(|n| n < AUTO_GPU_MIN_ROWS) => {
                let n = rows.unwrap_or(0);
                let note = format!(
                    "{n} row{} too few for a GPU to gain (under {AUTO_GPU_MIN_ROWS} rows): the CPU \
                     engine, no GPU looked for",
                    if n == 1 { " is" } else { "s are" }
                );
                (None, Some(note))
            }
            // The adapter is looked at before a device is opened or a kernel built: a software
            // one is passed over at the cost of the look alone.
            Backend::Auto => match Gpu::choose_adapter(&options) {
                Ok(adapter) if adapter.get_info().device_type == wgpu::DeviceType::Cpu => {
                    let note = format!(
                        "only a software GPU adapter ({}), using the CPU engine, which is faster on the same cores \
                         (Backend::Gpu, or --backend gpu in the command, forces the adapter)",
                        adapter.get_info().name
                    );
                    (None, Some(note))
                }
                Ok(adapter) => (Some(Gpu::from_adapter(adapter, options)?), None),
                Err(Error::NoAdapter(why)) => (
                    None,
                    Some(format!("no GPU adapter, using the CPU engine ({why})")),
                ),
                Err(e) => return Err(e),
            },
        };
        let mut engine = Engine {
            gpu,
            notes: Vec::new(),
        };
        if let Some(note) = note {
            log::info!("{note}");
            engine.notes.push(note);
        }
        let chosen = engine.describe();
        log::info!("{chosen}");
        engine.notes.push(chosen);
        Ok(engine)
    }

    /// What the choice of engine has to say, in order: why a GPU was passed over, if it was, then
    /// the engine in use ([`Engine::describe`]). Also sent to the `log` facade at `info` level.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The GPU context, when the f32 calls run on the GPU.
    pub fn gpu(&self) -> Option<&Gpu> {
        self.gpu.as_ref()
    }

    /// Which engine runs the f32 calls, in words.
    pub fn describe(&self) -> String {
        match &self.gpu {
            Some(gpu) => format!("GPU: {}", gpu.adapter()),
            None => format!("CPU: {} threads", rayon::current_num_threads()),
        }
    }

    /// The f32 operations, on the engine chosen at creation.
    pub fn f32(&self) -> F32<'_> {
        F32 {
            gpu: self.gpu.as_ref(),
        }
    }

    /// The f64 operations (the CPU engine).
    pub fn f64(&self) -> F64 {
        F64
    }
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe())
    }
}

/// Emits the f32 facade's methods: the GPU's when there is one, else the CPU engine's.
macro_rules! emit_f32 {
    ($({ $($entry:tt)* })*) => {
        $(emit_f32! { @one $($entry)* })*
    };
    (@one $(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* ; $($out:ident: $oty:ty),+) -> $ret:ty $(=> $($gpu:tt)*)?) => {
        impl F32<'_> {
            $(#[$doc])*
            ///
            /// # Errors
            /// As [`crate::cpu::f32`]'s function of the same name, plus [`Error::Gpu`] on the GPU.
            pub fn $name(&self, $($arg: $ty,)* $($out: $oty),+) -> Result<$ret> {
                match self.gpu {
                    Some(gpu) => gpu.$name($($arg,)* $($out),+),
                    None => crate::cpu::f32::$name($($arg,)* $($out),+),
                }
            }
        }
    };
}

/// Emits the f64 facade's methods: the CPU engine's.
macro_rules! emit_f64 {
    ($({ $($entry:tt)* })*) => {
        $(emit_f64! { @one $($entry)* })*
    };
    (@one $(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* ; $($out:ident: $oty:ty),+) -> $ret:ty $(=> $($gpu:tt)*)?) => {
        impl F64 {
            $(#[$doc])*
            ///
            /// # Errors
            /// As [`crate::cpu::f64`]'s function of the same name.
            pub fn $name(&self, $($arg: $ty,)* $($out: $oty),+) -> Result<$ret> {
                crate::cpu::f64::$name($($arg,)* $($out),+)
            }
        }
    };
}

mod f32_facade {
    use super::*;
    use glam::{Mat3, Quat, Vec3, Vec4};
    type Real = f32;
    crate::elementwise_ops!(emit_f32);
}

mod f64_facade {
    use super::*;
    use glam::{DMat3 as Mat3, DQuat as Quat, DVec3 as Vec3, DVec4 as Vec4};
    type Real = f64;
    crate::elementwise_ops!(emit_f64);
}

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
}

// Interpolation and the per-group reductions (slerp, mean, align). slerp runs on the
// GPU when the f32 facade has one; the reductions run on the CPU engine in both facades (their
// groups are small f64 eigen problems: see docs/library.md).
impl F32<'_> {
    /// Rotations at times `at` interpolated between `keys` at strictly increasing `times`, as
    /// scipy's `Slerp`: see [`crate::cpu::f32::slerp`] (on the GPU, [`Gpu::slerp`]).
    ///
    /// # Errors
    /// As [`crate::cpu::f32::slerp`], plus [`Error::Gpu`].
    pub fn slerp(
        &self,
        times: &[f64],
        keys: &[glam::Quat],
        at: &[f64],
        clamp: bool,
        out: &mut [glam::Quat],
    ) -> Result<()> {
        match self.gpu {
            Some(gpu) => gpu.slerp(times, keys, at, clamp, out),
            None => crate::cpu::f32::slerp(times, keys, at, clamp, out),
        }
    }
}

impl F64 {
    /// Rotations at times `at` interpolated between `keys` at strictly increasing `times`, as
    /// scipy's `Slerp`: see [`crate::cpu::f64::slerp`].
    ///
    /// # Errors
    /// As [`crate::cpu::f64::slerp`].
    pub fn slerp(
        &self,
        times: &[f64],
        keys: &[glam::DQuat],
        at: &[f64],
        clamp: bool,
        out: &mut [glam::DQuat],
    ) -> Result<()> {
        crate::cpu::f64::slerp(times, keys, at, clamp, out)
    }
}

macro_rules! interp_methods {
    ($facade:ty, $m:ident, $Quat:ty, $Vec3:ty, $Real:ty) => {
        impl $facade {
            /// The chordal mean rotation, as scipy's `Rotation.mean`: see
            /// [`crate::cpu::f64::mean`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::mean`].
            pub fn mean(&self, quats: &[$Quat], weights: Option<&[$Real]>) -> Result<$Quat> {
                crate::cpu::$m::mean(quats, weights)
            }

            /// One mean per integer group label, labels ascending: see
            /// [`crate::cpu::f64::mean_groups`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::mean_groups`].
            pub fn mean_groups(
                &self,
                quats: &[$Quat],
                weights: Option<&[$Real]>,
                groups: &[i64],
            ) -> Result<(Vec<i64>, Vec<$Quat>)> {
                crate::cpu::$m::mean_groups(quats, weights, groups)
            }

            /// The rotation best mapping `b` onto `a` and its rssd, as scipy's
            /// `Rotation.align_vectors`: see [`crate::cpu::f64::align`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::align`].
            pub fn align(
                &self,
                a: &[$Vec3],
                b: &[$Vec3],
                weights: Option<&[$Real]>,
            ) -> Result<($Quat, $Real)> {
                crate::cpu::$m::align(a, b, weights)
            }

            /// One alignment per integer group label, labels ascending: see
            /// [`crate::cpu::f64::align_groups`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::align_groups`].
            #[allow(clippy::type_complexity)]
            pub fn align_groups(
                &self,
                a: &[$Vec3],
                b: &[$Vec3],
                weights: Option<&[$Real]>,
                groups: &[i64],
            ) -> Result<(Vec<i64>, Vec<$Quat>, Vec<$Real>)> {
                crate::cpu::$m::align_groups(a, b, weights, groups)
            }
        }
    };
}

interp_methods!(F32<'_>, f32, glam::Quat, glam::Vec3, f32);
interp_methods!(F64, f64, glam::DQuat, glam::DVec3, f64);
