//! quatflux: batch quaternion rotation and chaining for millions of vectors and IMU samples.
//!
//! The CPU engine ([`cpu::f32`], [`cpu::f64`]) is built on glam and rayon; it is the engine
//! where no GPU is present and the reference that checks every GPU result. The GPU engine
//! ([`gpu::Gpu`]) runs WGSL kernels through wgpu; [`Engine`] puts one API over both. On top:
//! the IMU pipeline ([`imu`]), the Madgwick and Mahony filters for many recordings ([`filter`]),
//! and the chunked, atomic file I/O of the `quatflux` command ([`io`]).
//!
//! # Conventions
//! - Hamilton product (`i² = j² = k² = ijk = −1`); active rotations `v_r = r ⊗ v ⊗ r*`.
//! - Quaternions stored x, y, z, w (glam, scipy); scalar-first data through [`QuatOrder::Wxyz`].
//! - Euler sequences named as scipy names them: uppercase intrinsic (`"ZYX"` = z-y'-x''),
//!   lowercase extrinsic (`"xyz"`); all 12 of each kind ([`EulerSeq`]).
//! - A chain `r = r_n ⊗ … ⊗ r_1` applies `r_1` first; orientation integration from body-frame
//!   increments is `q_k = q_{k−1} ⊗ dq_k` ([`Frame::Body`]).
//! - A non-unit quaternion stands for the rotation of q/|q|; NaN, infinity and zero norm are
//!   errors that name the row.
//! - Matrices are glam's column-major `Mat3`: `m * v` rotates v.

#![warn(missing_docs)]

pub mod convention;
pub mod cpu;
pub mod engine;
pub mod error;
pub mod filter;
pub mod gpu;
pub mod imu;
pub mod io;
mod ops;

pub use convention::{AngleUnit, Axis, EulerSeq, Frame, QuatOrder};
pub use engine::{AUTO_GPU_MIN_ROWS, Backend, Engine, F32, F64};
pub use error::{Error, Result};
