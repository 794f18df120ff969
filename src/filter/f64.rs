//! The filters in f64: the sequential reference.
//!
//! This file is the precision contract of the shared step code (`step.rs`): the types and the
//! engine whose exponential map is the gyro step's.

use glam::{DQuat, DVec3};

/// The engine of this precision (its exponential map is the gyro step's).
use crate::cpu::f64 as cpu;

/// The scalar type.
pub type Real = f64;
type Q = DQuat;
type V = DVec3;

// The step code, loaded here and in `f32.rs` (clippy's `duplicate_mod` is about loading one file
// twice by mistake; here it is the point).
#[allow(clippy::duplicate_mod)]
#[path = "step.rs"]
mod step;

pub use step::{gradient, run, run_steps};
