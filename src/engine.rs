//! One API over both engines: the same f32 calls on the GPU or the CPU, chosen once.

use glam::{Mat3, Quat, Vec3, Vec4};

use crate::convention::{AngleUnit, EulerSeq};
use crate::cpu::f32 as cpu;
use crate::error::{Error, Result};
use crate::gpu::{Gpu, GpuOptions};

/// Which engine runs the calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// A real GPU when one is found; otherwise the CPU engine, saying so on stderr. A software
    /// adapter (lavapipe, llvmpipe, WARP) is not chosen automatically: on the same cores the CPU
    /// engine is much faster (measured 14× on `rotate_each`); [`Backend::Gpu`] forces it.
    #[default]
    Auto,
    /// The GPU, or an error when there is no adapter.
    Gpu,
    /// The CPU engine.
    Cpu,
}

/// The f32 batch operations, on the engine chosen at creation (f64 is [`crate::cpu::f64`]).
pub struct Engine {
    gpu: Option<Gpu>,
}

macro_rules! delegate {
    ($($(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty;)*) => {
        $(
            $(#[$doc])*
            ///
            /// # Errors
            /// As the engine's function of the same name.
            pub fn $name(&self, $($arg: $ty),*) -> Result<$ret> {
                match &self.gpu {
                    Some(gpu) => gpu.$name($($arg),*),
                    None => cpu::$name($($arg),*),
                }
            }
        )*
    };
}

impl Engine {
    /// An engine on `backend`, with the default GPU options.
    ///
    /// # Errors
    /// [`Backend::Gpu`] without an adapter: [`Error::NoAdapter`]; a device that fails: [`Error::Gpu`].
    pub fn new(backend: Backend) -> Result<Engine> {
        Engine::with_options(backend, GpuOptions::default())
    }

    /// An engine on `backend`, choosing the adapter with `options`.
    ///
    /// # Errors
    /// As [`Engine::new`].
    pub fn with_options(backend: Backend, options: GpuOptions) -> Result<Engine> {
        match backend {
            Backend::Cpu => Ok(Engine { gpu: None }),
            Backend::Gpu => Ok(Engine {
                gpu: Some(Gpu::new(options)?),
            }),
            Backend::Auto => match Gpu::new(options) {
                Ok(gpu) if gpu.adapter().device_type == wgpu::DeviceType::Cpu => {
                    eprintln!(
                        "quatflux: only a software GPU adapter ({}), using the CPU engine, which is faster on the same cores \
                         (--backend gpu / Backend::Gpu forces the adapter)",
                        gpu.adapter().name
                    );
                    Ok(Engine { gpu: None })
                }
                Ok(gpu) => Ok(Engine { gpu: Some(gpu) }),
                Err(Error::NoAdapter(why)) => {
                    eprintln!("quatflux: no GPU adapter, using the CPU engine ({why})");
                    Ok(Engine { gpu: None })
                }
                Err(e) => Err(e),
            },
        }
    }

    /// The GPU context, when the engine runs on the GPU.
    pub fn gpu(&self) -> Option<&Gpu> {
        self.gpu.as_ref()
    }

    /// Which engine runs the calls, in words.
    pub fn describe(&self) -> String {
        match &self.gpu {
            Some(gpu) => format!("GPU: {}", gpu.adapter()),
            None => format!("CPU: {} threads", rayon::current_num_threads()),
        }
    }

    delegate! {
        /// Rotates each vector by its own quaternion: `out[i] = q[i] ⊗ v[i] ⊗ q[i]*`.
        fn rotate_each(quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> ();
        /// Rotates each vector by the inverse of its quaternion.
        fn rotate_each_inverse(quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> ();
        /// Rotates every vector by one quaternion.
        fn rotate_all(quat: Quat, vectors: &[Vec3], out: &mut [Vec3]) -> ();
        /// Rotates every vector by the inverse of one quaternion.
        fn rotate_all_inverse(quat: Quat, vectors: &[Vec3], out: &mut [Vec3]) -> ();
        /// Change of basis B → B_R: `orientation[i]` is r_BR→B.
        fn to_rotated_basis(orientation: &[Quat], v_fixed: &[Vec3], out: &mut [Vec3]) -> ();
        /// Change of basis B_R → B: `orientation[i]` is r_BR→B.
        fn to_fixed_basis(orientation: &[Quat], v_rotated: &[Vec3], out: &mut [Vec3]) -> ();
        /// The raw Hamilton product of each pair: `out[i] = a[i] ⊗ b[i]`.
        fn compose_each(a: &[Quat], b: &[Quat], out: &mut [Quat]) -> ();
        /// Chains each row of `k` quaternions, the first applied first.
        fn chain(quats: &[Quat], k: usize, out: &mut [Quat]) -> ();
        /// Turns angular rates into increments: the rotation of |ω|·dt about ω.
        fn gyro_to_delta(omega: &[Vec3], dt: f32, out: &mut [Quat]) -> ();
        /// Normalizes each quaternion; returns the largest |‖q‖ − 1| corrected.
        fn normalize(quats: &[Quat], out: &mut [Quat]) -> f32;
        /// Converts quaternions to rotation matrices.
        fn quat_to_matrix(quats: &[Quat], out: &mut [Mat3]) -> ();
        /// Converts matrices to quaternions (projecting non-orthogonal ones); returns how many were projected.
        fn matrix_to_quat(matrices: &[Mat3], out: &mut [Quat]) -> usize;
        /// Converts quaternions to rotation vectors.
        fn quat_to_rotvec(quats: &[Quat], unit: AngleUnit, out: &mut [Vec3]) -> ();
        /// Converts rotation vectors to unit quaternions.
        fn rotvec_to_quat(rotvecs: &[Vec3], unit: AngleUnit, out: &mut [Quat]) -> ();
        /// Converts quaternions to axis–angle rows.
        fn quat_to_axis_angle(quats: &[Quat], unit: AngleUnit, out: &mut [Vec4]) -> ();
        /// Converts axis–angle rows to unit quaternions.
        fn axis_angle_to_quat(axis_angle: &[Vec4], unit: AngleUnit, out: &mut [Quat]) -> ();
        /// Converts Euler angles to unit quaternions.
        fn euler_to_quat(angles: &[Vec3], seq: EulerSeq, unit: AngleUnit, out: &mut [Quat]) -> ();
        /// Converts quaternions to Euler angles; returns the rows at gimbal lock.
        fn quat_to_euler(quats: &[Quat], seq: EulerSeq, unit: AngleUnit, out: &mut [Vec3], locked: Option<&mut [bool]>) -> usize;
    }
}
