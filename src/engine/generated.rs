//! The facades' elementwise methods, generated from the operation table (`src/ops.rs`): on the
//! f32 facade the GPU's method when there is one, else the CPU engine's; on the f64 facade the
//! CPU engine's.

use super::{F32, F64};
use crate::error::Result;
use crate::{AngleUnit, EulerSeq, Frame};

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
            /// As [`crate::cpu::f32`]'s function of the same name, plus [`crate::Error::Gpu`] on the GPU.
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
