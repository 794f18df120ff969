//! The f64 engine: glam's `DQuat`, `DVec3`, `DMat3`, under the same names as in [`mod@super::f32`].
//!
//! This file is the precision contract of the shared sources in `batch/`: the types, the
//! thresholds, the conversions to and from f64 (the identity here), the row loop of
//! `rotate_each` (the portable one, vectorized by the compiler, AVX2 where present) and the
//! constants of the lane trigonometry.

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

/// The unsigned integer of the same width as [`Real`] (its bit pattern).
type Bits = u64;

/// The constants of `batch/trig.rs` in f64 (minimax fits by mpmath's `chebyfit`, highest degree
/// first; tests/trig.rs measures the accuracy they give).
// The digits are the exact values of the rounded coefficients, kept as the fit printed them.
#[allow(clippy::excessive_precision)]
mod trig_poly {
    /// Largest |x| the reduction by π/2 keeps exact (n·PIO2[0], n·PIO2[1] exact for n < 2^20).
    pub(super) const TRIG_LIMIT: f64 = 1e6;
    /// 1.5·2^52: adding and subtracting it rounds an f64 to an integer.
    pub(super) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
    /// π/2 as 33 + 33 + 53 bits.
    pub(super) const PIO2: [f64; 3] = [
        1.570_796_326_734_125_6,
        6.077_100_506_303_966e-11,
        2.022_266_248_795_950_6e-21,
    ];
    /// sin r = r + r·z·SIN(z), z = r², |r| ≤ π/4.
    pub(super) const SIN: [f64; 7] = [
        -7.586_697_117_706_918e-13,
        1.605_853_161_898_614_7e-10,
        -2.505_210_623_244_757_8e-8,
        2.755_731_921_933_916_7e-6,
        -1.984_126_984_126_506_5e-4,
        8.333_333_333_333_331e-3,
        -1.666_666_666_666_666_6e-1,
    ];
    /// cos r = 1 − z/2 + z²·COS(z).
    pub(super) const COS: [f64; 7] = [
        4.745_871_902_043_291_5e-14,
        -1.147_046_088_760_995_9e-11,
        2.087_675_579_108_042e-9,
        -2.755_731_922_140_282_4e-7,
        2.480_158_730_158_464_5e-5,
        -1.388_888_888_888_888_7e-3,
        4.166_666_666_666_666_4e-2,
    ];
    /// atan t = t + t·z·ATAN(z), z = t², |t| ≤ tan(π/8).
    pub(super) const ATAN: [f64; 12] = [
        1.628_575_685_522_102_8e-2,
        -3.457_056_198_142_774_4e-2,
        4.551_593_220_626_549e-2,
        -5.230_454_270_650_244e-2,
        5.878_928_997_834_775e-2,
        -6.666_424_885_738_255e-2,
        7.692_296_375_032_143e-2,
        -9.090_908_753_500_877e-2,
        1.111_111_110_515_544_7e-1,
        -1.428_571_428_565_982_8e-1,
        1.999_999_999_999_980_4e-1,
        -3.333_333_333_333_333e-1,
    ];
    /// Above t = ATAN_SPLIT (tan π/8), atan t = π/4 + atan((t − 1)/(t + 1)).
    pub(super) const ATAN_SPLIT: f64 = 0.414_213_562_373_095_03;
}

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
    rotate::rotate_each_wide::<INVERSE>(q, v, out)
}

/// The row loop of `inverse` (the portable one; f32 has an AVX twin, and `NT` stores).
fn inverse_each<const NT: bool>(q: &[Quat], out: &mut [Quat]) -> bool {
    inverse::inverse_portable(q, out)
}

/// The N-against-N row loops of `compose`, `compose_each` and `relative`.
fn pair_each<const OP: u8, const NT: bool>(a: &[Quat], b: &[Quat], out: &mut [Quat]) -> bool {
    inverse::pair_portable::<OP>(a, b, out)
}

/// The row loop of `quat_to_matrix` (the portable one; f32 has an AVX twin).
fn quat_to_matrix_each<const NT: bool>(q: &[Quat], out: &mut [Mat3]) -> bool {
    matrix::quat_to_matrix_kernel(q, out)
}

/// The portable row loop of `rotate_each` (the vectorized kernel's twin), for tests.
#[doc(hidden)]
pub fn rotate_each_scalar(quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> bool {
    rotate::rotate_each_kernel::<false>(quats, vectors, out)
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
pub use columns::rotate_each_columns;
pub use euler::*;
pub use inverse::{compose, inverse, relative, rotate, rotate_vector, rotate_vector_inverse};
pub use matrix::*;
pub use plane::*;
pub use pose::*;
pub use product::*;
pub use random::*;
pub use rates::*;
pub use rotate::*;
pub use rotvec::*;
pub use scan::*;
#[doc(hidden)]
pub use trig::{trig_atan2, trig_sin_cos};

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
