//! VQF in f32: the fast CPU path (recordings in parallel).
//!
//! This file is the precision contract of the shared code (`state.rs`, `step.rs`): the types
//! it computes in.

use glam::{Mat3, Quat, Vec3};

/// The scalar type.
pub type Real = f32;
type Q = Quat;
type V = Vec3;
type M = Mat3;

/// A value widened to the f64 of the low-pass filters.
fn wide(x: Real) -> f64 {
    f64::from(x)
}

// The state and step code, loaded here and in `f64.rs` (clippy's `duplicate_mod` is about
// loading one file twice by mistake; here it is the point).
#[allow(clippy::duplicate_mod)]
#[path = "state.rs"]
mod state;
#[allow(clippy::duplicate_mod)]
#[path = "step.rs"]
mod step;

pub use state::VqfState;
pub use step::run;
