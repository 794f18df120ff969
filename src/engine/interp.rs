//! The facades' interpolation and per-group reductions (slerp, mean, align).

use super::{F32, F64};
use crate::error::Result;

// Interpolation and the per-group reductions (slerp, mean, align). slerp runs on the
// GPU when the f32 facade has one; so do the reductions' sums, each group's small f64 eigen
// problem then solved on the host by the CPU engine's solver (src/gpu/groups.rs); the f64
// facade runs them on the CPU engine.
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

/// A reduction on the f32 facade's GPU when it has one (`gpu`), or on the CPU engine (`cpu`).
macro_rules! on_engine {
    (gpu, $s:ident, $m:ident, $call:ident($($arg:expr),*)) => {
        match $s.gpu {
            Some(gpu) => gpu.$call($($arg),*),
            None => crate::cpu::$m::$call($($arg),*),
        }
    };
    (cpu, $s:ident, $m:ident, $call:ident($($arg:expr),*)) => {
        crate::cpu::$m::$call($($arg),*)
    };
}

macro_rules! interp_methods {
    ($facade:ty, $m:ident, $Quat:ty, $Vec3:ty, $Real:ty, $on:ident) => {
        impl $facade {
            /// The chordal mean rotation, as scipy's `Rotation.mean`: see
            /// [`crate::cpu::f64::mean`]; on the f32 facade's GPU,
            /// [`crate::gpu::Gpu::mean`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::mean`] (plus [`crate::Error::Gpu`] on the GPU).
            pub fn mean(&self, quats: &[$Quat], weights: Option<&[$Real]>) -> Result<$Quat> {
                on_engine!($on, self, $m, mean(quats, weights))
            }

            /// One mean per integer group label, labels ascending: see
            /// [`crate::cpu::f64::mean_groups`]; on the f32 facade's GPU,
            /// [`crate::gpu::Gpu::mean_groups`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::mean_groups`] (plus [`crate::Error::Gpu`] on the GPU).
            pub fn mean_groups(
                &self,
                quats: &[$Quat],
                weights: Option<&[$Real]>,
                groups: &[i64],
            ) -> Result<(Vec<i64>, Vec<$Quat>)> {
                on_engine!($on, self, $m, mean_groups(quats, weights, groups))
            }

            /// The rotation best mapping `b` onto `a` and its rssd, as scipy's
            /// `Rotation.align_vectors`: see [`crate::cpu::f64::align`]; on the f32 facade's GPU,
            /// [`crate::gpu::Gpu::align`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::align`] (plus [`crate::Error::Gpu`] on the GPU).
            pub fn align(
                &self,
                a: &[$Vec3],
                b: &[$Vec3],
                weights: Option<&[$Real]>,
            ) -> Result<($Quat, $Real)> {
                on_engine!($on, self, $m, align(a, b, weights))
            }

            /// One alignment per integer group label, labels ascending: see
            /// [`crate::cpu::f64::align_groups`]; on the f32 facade's GPU,
            /// [`crate::gpu::Gpu::align_groups`].
            ///
            /// # Errors
            /// As [`crate::cpu::f64::align_groups`] (plus [`crate::Error::Gpu`] on the GPU).
            #[allow(clippy::type_complexity)]
            pub fn align_groups(
                &self,
                a: &[$Vec3],
                b: &[$Vec3],
                weights: Option<&[$Real]>,
                groups: &[i64],
            ) -> Result<(Vec<i64>, Vec<$Quat>, Vec<$Real>)> {
                on_engine!($on, self, $m, align_groups(a, b, weights, groups))
            }
        }
    };
}

interp_methods!(F32<'_>, f32, glam::Quat, glam::Vec3, f32, gpu);
interp_methods!(F64, f64, glam::DQuat, glam::DVec3, f64, cpu);
