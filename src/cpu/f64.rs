//! The f64 engine: glam's `DQuat`, `DVec3`, `DMat3`, under the same names as in [`mod@super::f32`].
//!
//! This file is the precision contract of the shared sources in `batch/`: the types, the
//! thresholds, the conversions to and from f64 (the identity here), and the row loop of
//! `rotate_each` (the portable one).

pub use glam::{
    DMat2 as Mat2, DMat3 as Mat3, DQuat as Quat, DVec2 as Vec2, DVec3 as Vec3, DVec4 as Vec4,
};

/// The scalar type of this module.
pub type Real = f64;

/// Half-width (rad) of the band around a singular middle angle reported as gimbal lock:
/// scipy's 1e-7.
pub const GIMBAL_EPS: Real = 1e-7;

/// Largest entry of `mᵀm − I` accepted as orthogonal without projection (scipy: 1e-12).
pub const ORTHOGONAL_TOL: Real = 1e-12;

fn widen_mat3(m: Mat3) -> glam::DMat3 {
    m
}

fn widen_quat(q: Quat) -> glam::DQuat {
    q
}

fn widen_vec3(v: Vec3) -> glam::DVec3 {
    v
}

fn narrow_quat(q: glam::DQuat) -> Quat {
    q
}

fn rotate_each_fast<const INVERSE: bool>(q: &[Quat], v: &[Vec3], out: &mut [Vec3]) -> bool {
    rotate_each_kernel::<INVERSE>(q, v, out)
}

// The shared sources, loaded here and in `f32.rs` (clippy's `duplicate_mod` is about loading one
// file twice by mistake; here it is the point).
// Inverse, relative, angles, signs, broadcasting, poses, random.
#[allow(clippy::duplicate_mod)]
#[path = "batch/angle.rs"]
mod angle;
#[allow(clippy::duplicate_mod)]
#[path = "batch/check.rs"]
mod check;
#[allow(clippy::duplicate_mod)]
#[path = "batch/euler.rs"]
mod euler;
#[allow(clippy::duplicate_mod)]
#[path = "batch/inverse.rs"]
mod inverse;
#[allow(clippy::duplicate_mod)]
#[path = "batch/matrix.rs"]
mod matrix;
#[allow(clippy::duplicate_mod)]
#[path = "batch/plane.rs"]
mod plane;
#[allow(clippy::duplicate_mod)]
#[path = "batch/pose.rs"]
mod pose;
#[allow(clippy::duplicate_mod)]
#[path = "batch/product.rs"]
mod product;
#[allow(clippy::duplicate_mod)]
#[path = "batch/random.rs"]
mod random;
#[allow(clippy::duplicate_mod)]
#[path = "batch/rotate.rs"]
mod rotate;
#[allow(clippy::duplicate_mod)]
#[path = "batch/rotvec.rs"]
mod rotvec;
#[allow(clippy::duplicate_mod)]
#[path = "batch/scan.rs"]
mod scan;
#[allow(clippy::duplicate_mod)]
#[path = "batch/sign.rs"]
mod sign;

pub use angle::*;
pub use euler::*;
pub use inverse::{compose, inverse, relative, rotate, rotate_vector, rotate_vector_inverse};
pub use matrix::*;
pub use plane::*;
pub use pose::*;
pub use product::*;
pub use random::*;
use rotate::rotate_each_kernel;
pub use rotate::*;
pub use rotvec::*;
pub use scan::*;

// Interpolation and the per-group reductions (slerp, mean, align).
#[allow(clippy::duplicate_mod)]
#[path = "batch/align.rs"]
mod align;
#[allow(clippy::duplicate_mod)]
#[path = "batch/mean.rs"]
mod mean;
#[allow(clippy::duplicate_mod)]
#[path = "batch/slerp.rs"]
mod slerp;
pub use align::{align, align_groups};
pub use mean::{mean, mean_groups};
pub use sign::*;
pub use slerp::slerp;
