//! The facades' interpolation and per-group reductions (slerp, mean, align).

use super::{F32, F64};
use crate::error::Result;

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
