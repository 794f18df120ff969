//! The CPU engine: every batch operation in f32 ([`mod@f32`]) and f64 ([`mod@f64`]), multi-threaded with
//! rayon. It is the engine where no GPU is present and the reference every GPU result is checked
//! against.
//!
//! Both precisions run the same code (`batch.rs`, included into each module with its types), so
//! the f32 and f64 results differ only by rounding. The one exception is f32 `rotate_each`,
//! whose row loop runs in SSE2 on x86-64 (`simd.rs`), bit for bit the same operations.

mod simd;

/// The f32 engine: glam's `Quat`, `Vec3` (packed, 12 bytes), `Mat3`.
pub mod f32 {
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

    include!("batch.rs");
}

/// The f64 engine: glam's `DQuat`, `DVec3`, `DMat3`, under the same names as in [`mod@f32`].
pub mod f64 {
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

    fn narrow_quat(q: glam::DQuat) -> Quat {
        q
    }

    fn rotate_each_fast<const INVERSE: bool>(q: &[Quat], v: &[Vec3], out: &mut [Vec3]) -> bool {
        rotate_each_kernel::<INVERSE>(q, v, out)
    }

    include!("batch.rs");
}
