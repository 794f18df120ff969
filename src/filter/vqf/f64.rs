//! VQF in f64: the reference (recordings in parallel).
//!
//! This file is the precision contract of the shared code (`state.rs`, `step.rs`): the types
//! it computes in.

use glam::{DMat3, DQuat, DVec3};

/// The scalar type.
pub type Real = f64;
type Q = DQuat;
type V = DVec3;
type M = DMat3;

/// A value widened to the f64 of the low-pass filters.
fn wide(x: Real) -> f64 {
    x
}

// The state and step code, loaded here and in `f32.rs` (clippy's `duplicate_mod` is about
// loading one file twice by mistake; here it is the point).
#[allow(clippy::duplicate_mod)]
#[path = "state.rs"]
mod state;
#[allow(clippy::duplicate_mod)]
#[path = "step.rs"]
mod step;

pub use state::VqfState;
pub use step::run;
/// The coefficients in f64, for the GPU twin (`src/gpu/vqf.rs`), which uploads them.
pub(crate) use step::{Coeffs, Filter};
