//! The f32 engine: glam's `Quat`, `Vec3` (packed, 12 bytes), `Mat3`.
//!
//! This file is the precision contract of the shared sources in `batch/`: the types, the
//! thresholds, the conversions to and from f64, and the row loop of `rotate_each` (SSE2 here).

pub use glam::{Mat2, Mat3, Quat, Vec2, Vec3, Vec4};

/// The scalar type of this module.
pub type Real = f32;

/// Half-width (rad) of the band around a singular middle angle reported as gimbal lock: f32
/// resolves a quaternion's components to about 6e-8, so the first and third angles of a
/// middle angle below about 1e-4 rad are rounding noise.
pub const GIMBAL_EPS: Real = 1e-4;

/// Largest entry of `mᵀm − I` accepted as orthogonal without projection.
pub const ORTHOGONAL_TOL: Real = 1e-5;

fn widen_mat3(m: Mat3) -> glam::DMat3 {
    m.as_dmat3()
}

fn widen_quat(q: Quat) -> glam::DQuat {
    q.as_dquat()
}

fn widen_vec3(v: Vec3) -> glam::DVec3 {
    v.as_dvec3()
}

fn narrow_quat(q: glam::DQuat) -> Quat {
    q.as_quat()
}

fn rotate_each_fast<const INVERSE: bool>(q: &[Quat], v: &[Vec3], out: &mut [Vec3]) -> bool {
    super::simd::rotate_each::<INVERSE>(q, v, out, rotate_each_kernel::<INVERSE>)
}

/// The portable row loop of `rotate_each` (the SIMD kernel's twin), for tests.
#[doc(hidden)]
pub fn rotate_each_scalar(quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> bool {
    rotate_each_kernel::<false>(quats, vectors, out)
}

// The shared sources, loaded here and in `f64.rs` (clippy's `duplicate_mod` is about loading one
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
/// The row check of a quaternion (finite, a norm the precision can normalize), shared with the GPU.
pub(crate) use check::check_quat;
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
