//! The f32 engine: glam's `Quat`, `Vec3` (packed, 12 bytes), `Mat3`.
//!
//! This file is the precision contract of the shared sources in `batch/`: the types, the
//! thresholds, the conversions to and from f64, the row loop of `rotate_each` (SSE2 here) and the
//! constants of the lane trigonometry.

pub use glam::{Mat2, Mat3, Quat, Vec2, Vec3, Vec4};

/// The scalar type of this module.
pub type Real = f32;

/// Half-width (rad) of the band around a singular middle angle reported as gimbal lock: f32
/// resolves a quaternion's components to about 6e-8, so the first and third angles of a
/// middle angle below about 1e-4 rad are rounding noise.
pub const GIMBAL_EPS: Real = 1e-4;

/// Largest entry of `mᵀm − I` accepted as orthogonal without projection.
pub const ORTHOGONAL_TOL: Real = 1e-5;

/// The unsigned integer of the same width as [`Real`] (its bit pattern).
type Bits = u32;

/// The constants of `batch/trig.rs` in f32 (minimax fits by mpmath's `chebyfit`, highest degree
/// first; tests/trig.rs measures the accuracy they give).
// The digits are the exact values of the rounded coefficients, kept as the fit printed them.
#[allow(clippy::excessive_precision)]
mod trig_poly {
    /// Largest |x| the reduction by π/2 keeps exact (n·PIO2[0], n·PIO2[1] exact for n < 2^13).
    pub(super) const TRIG_LIMIT: f32 = 8192.0;
    /// 1.5·2^23: adding and subtracting it rounds an f32 to an integer.
    pub(super) const ROUND_MAGIC: f32 = 12_582_912.0;
    /// π/2 as 11 + 11 + 24 bits.
    pub(super) const PIO2: [f32; 3] = [
        1.570_312_5,
        4.837_512_969_970_703e-4,
        7.549_790_126_404_332e-8,
    ];
    /// sin r = r + r·z·SIN(z), z = r², |r| ≤ π/4.
    pub(super) const SIN: [f32; 4] = [
        2.724_992_555_158_678_4e-6,
        -1.984_008_704_312_145_7e-4,
        8.333_331_905_305_386e-3,
        -1.666_666_716_337_204e-1,
    ];
    /// cos r = 1 − z/2 + z²·COS(z).
    pub(super) const COS: [f32; 3] = [
        2.454_794_230_288_826e-5,
        -1.388_830_249_197_781e-3,
        4.166_666_418_313_98e-2,
    ];
    /// atan t = t + t·z·ATAN(z), z = t², 0 ≤ t ≤ 1 (one range: a second reduction would cost
    /// f32 more rounding than a longer polynomial).
    pub(super) const ATAN: [f32; 10] = [
        1.488_691_894_337_535e-3,
        -9.144_629_351_794_72e-3,
        2.630_500_122_904_777_5e-2,
        -4.896_051_436_662_674e-2,
        7.031_914_591_789_246e-2,
        -8.931_826_800_107_956e-2,
        1.108_826_175_332_069_4e-1,
        -1.428_400_427_103_042_6e-1,
        1.999_994_963_407_516_5e-1,
        -3.333_333_432_674_408e-1,
    ];
    /// Above t = ATAN_SPLIT, atan t = π/4 + atan((t − 1)/(t + 1)): never in f32.
    pub(super) const ATAN_SPLIT: f32 = 1.0;
}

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

/// The row loop of `inverse` (AVX here, `simd_quat.rs`; its portable twin in `batch/inverse.rs`),
/// `NT`: with non-temporal stores.
fn inverse_each<const NT: bool>(q: &[Quat], out: &mut [Quat]) -> bool {
    super::simd_quat::inverse::<NT>(q, out, inverse::inverse_portable)
}

/// The N-against-N row loops of `compose`, `compose_each` and `relative` (`OP` as in
/// `batch/inverse.rs`), AVX here.
fn pair_each<const OP: u8, const NT: bool>(a: &[Quat], b: &[Quat], out: &mut [Quat]) -> bool {
    use super::simd_quat::Pair;
    let kind = match OP {
        inverse::COMPOSE => Pair::Compose,
        inverse::RELATIVE_BODY => Pair::RelativeBody,
        _ => Pair::RelativeWorld,
    };
    super::simd_quat::pair::<NT>(kind, a, b, out, inverse::pair_portable::<OP>)
}

/// The row loop of `quat_to_matrix` (AVX here, `simd_matrix.rs`), `NT`: non-temporal stores.
fn quat_to_matrix_each<const NT: bool>(q: &[Quat], out: &mut [Mat3]) -> bool {
    super::simd_matrix::quat_to_matrix::<NT>(q, out, matrix::quat_to_matrix_kernel)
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
#[path = "batch/columns.rs"]
mod columns;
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
#[path = "batch/rates.rs"]
mod rates;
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
#[allow(clippy::duplicate_mod)]
#[path = "batch/trig.rs"]
mod trig;

pub use angle::*;
/// The row check of a quaternion (finite, a norm the precision can normalize), shared with the GPU.
pub(crate) use check::check_quat;
pub use columns::rotate_each_columns;
pub use euler::*;
pub use inverse::{compose, inverse, relative, rotate, rotate_vector, rotate_vector_inverse};
pub use matrix::*;
pub use plane::*;
pub use pose::*;
pub use product::*;
pub use random::*;
pub use rates::*;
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
/// The per-group solvers from their sums, shared with the GPU.
pub(crate) use align::align_from_sums;
pub use align::{align, align_groups};
pub(crate) use mean::mean_from_sums;
pub use mean::{mean, mean_groups};
pub use sign::*;
pub use slerp::slerp;
/// The check of a slerp query time and the arc of a key pair, shared with the GPU.
pub(crate) use slerp::{query_time, rotvec_of_unit};
#[doc(hidden)]
pub use trig::{trig_atan2, trig_sin_cos};
