//! The IMU pipeline in f32: the fast CPU path, f32 in and out, its scan, rotation and sums carried
//! in f64.
//!
//! This file is the precision contract of the shared source (`pipeline.rs`): the types, the
//! engine, and the conversions to and from f64.

use glam::{DQuat, DVec3, Quat, Vec3};

/// The engine of this precision.
use crate::cpu::f32 as cpu;

/// The scalar type.
pub type Real = f32;

fn widen(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

fn narrow(v: DVec3) -> Vec3 {
    v.as_vec3()
}

fn narrow_quat(q: DQuat) -> Quat {
    q.as_quat()
}

fn widen_quat(q: Quat) -> DQuat {
    q.as_dquat()
}

/// The engine facade of this precision (the GPU or the CPU engine).
pub type Facade<'a> = crate::engine::F32<'a>;

// The pipeline, loaded here and in `f64.rs` (clippy's `duplicate_mod` is about loading one file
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
