//! The CPU engine: every batch operation in f32 ([`mod@f32`]) and f64 ([`mod@f64`]), multi-threaded with
//! rayon. It is the engine where no GPU is present and the reference every GPU result is checked
//! against.
//!
//! Both precisions run the same code: the files of `batch/`, one per family of operations, are
//! loaded as modules of each precision, whose own file names the types, thresholds and helpers
//! they use. So the f32 and f64 results differ only by rounding. The exceptions are f32
//! `rotate_each`, whose row loop runs in SSE2 on x86-64 (`simd.rs`), and the f32 inverse,
//! relative rotation, product of two arrays and `quat_to_matrix`, in AVX with non-temporal
//! stores for large outputs (`simd_quat.rs`, `simd_matrix.rs`): bit for bit the same operations.
//!
//! The row loops are written so that the compiler vectorizes them across rows: the products
//! and rotations as counted loops over component arrays with software prefetch, the
//! conversions in blocks of 16 rows whose sines, cosines and arctangents are polynomials of our
//! own (`batch/trig.rs`: a libm call per row would not vectorize). Each is compiled for the
//! baseline and for AVX2, chosen at run time; Rust fuses no multiply-add on its own, so both
//! give the same bits. The validation is folded into the same pass (a flag per chunk, the
//! chunk re-read row by row only when it is raised).
//!
//! Every operation has the same shape: input slices, an output slice of the same length, a
//! `Result`. Quaternions stand for rotations: a non-unit quaternion is the rotation of q/|q|, and
//! NaN, infinity or a zero norm is an error naming the first bad row. On error the output's
//! content is unspecified.

pub mod f32;
pub mod f64;
mod simd;
mod simd_matrix;
mod simd_quat;
// The per-group reductions' shared parts (f64, precision-free).
mod eigen;
pub(crate) mod groups;
