//! The IMU pipeline in f64: the same algorithm as [`mod@super::f32`], to f64 rounding.
//!
//! This file is the precision contract of the shared source (`pipeline.rs`): the types, the
//! engine, and the conversions to and from f64 (the identity here).

use glam::{DQuat as Quat, DVec3 as Vec3};

/// The engine of this precision.
use crate::cpu::f64 as cpu;

/// The scalar type.
pub type Real = f64;

fn widen(v: Vec3) -> glam::DVec3 {
    v
}

fn narrow(v: glam::DVec3) -> Vec3 {
    v
}

fn narrow_quat(q: glam::DQuat) -> Quat {
    q
}

fn widen_quat(q: Quat) -> glam::DQuat {
    q
}

/// The engine facade of this precision (the CPU engine).
pub type Facade<'a> = crate::engine::F64;

// The pipeline, loaded here and in `f32.rs` (clippy's `duplicate_mod` is about loading one file
// twice by mistake; here it is the point).
#[allow(clippy::duplicate_mod)]
#[path = "pipeline.rs"]
mod pipeline;

pub use pipeline::{
    integrate_steps, process, process_into, process_many, process_steps, process_steps_into,
};

// Streaming, loaded here and in the other precision's file.
#[allow(clippy::duplicate_mod)]
#[path = "stream.rs"]
mod stream;

pub use stream::{GyroStream, ImuStream};
