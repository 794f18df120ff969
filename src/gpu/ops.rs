//! The batch operations on the GPU, with the CPU engine's f32 signatures and errors.
//!
//! Each kernel flags the first row whose input or result fails its check; that one row is then
//! handed to the CPU engine, whose error (field and row) is the call's error. A row the CPU finds
//! fine (a GPU artefact, such as a denormal flushed to zero) makes the whole call run on the CPU,
//! so a result is never wrong and an error never invented.

use bytemuck::Pod;
use glam::{Mat3, Quat, Vec3, Vec4};

use super::Gpu;
use super::dispatch::{Job, RunReport};
use super::kernels::{Kernel, Params};
use crate::convention::{AngleUnit, EulerSeq};
use crate::cpu::f32 as cpu;
use crate::error::{Result, check_len, check_positive};

/// The CPU engine's verdict on the row a kernel flagged: its error, offset to the row; or, when
/// the CPU finds the row fine, the whole call on the CPU.
pub(super) fn confirm(
    first_bad: Option<usize>,
    row: impl FnOnce(usize) -> Result<()>,
    whole_on_cpu: impl FnOnce() -> Result<()>,
) -> Result<()> {
    match first_bad {
        None => Ok(()),
        Some(r) => match row(r) {
            Err(e) => Err(e.offset_row(r)),
            Ok(()) => whole_on_cpu(),
        },
    }
}

/// How far below the CPU's orthogonality tolerance the GPU converts a matrix itself.
const ORTHOGONAL_MARGIN: f32 = 1e-6;

fn to_radians_factor(unit: AngleUnit) -> f32 {
    match unit {
        AngleUnit::Radians => 1.0,
        AngleUnit::Degrees => 1.0f32.to_radians(),
    }
}

pub(super) fn from_radians_factor(unit: AngleUnit) -> f32 {
    match unit {
        AngleUnit::Radians => 1.0,
        AngleUnit::Degrees => 1.0f32.to_degrees(),
    }
}

/// Bytes per row of `kernel`'s binding `slot`, from the operation table.
fn row_bytes(kernel: Kernel, slot: u32, k: usize) -> usize {
    kernel
        .bindings()
        .iter()
        .find(|b| b.slot == slot)
        .and_then(|b| b.row.bytes(k))
        .unwrap_or_else(|| panic!("{}: binding {slot} has no rows in the table", kernel.file()))
}

impl Gpu {
    /// Runs the elementwise `kernel` over `n` rows of `a` (and `b`), handing each chunk's output
    /// bytes to `sink` (first row, bytes). The slices' sizes must be what the operation table
    /// says the kernel reads (`params.k` quaternions per row for a chain): a mismatch is a bug
    /// in the caller and panics.
    fn elementwise_rows<A: Pod, B: Pod>(
        &self,
        kernel: Kernel,
        params: Params,
        n: usize,
        a: &[A],
        b: Option<&[B]>,
        sink: impl FnMut(usize, &[u8]),
    ) -> Result<RunReport> {
        let k = params.k.max(1) as usize;
        let (a_row, out_row) = (row_bytes(kernel, 1, k), row_bytes(kernel, 3, k));
        assert_eq!(
            std::mem::size_of_val(a),
            n * a_row,
            "{}: binding 1",
            kernel.file()
        );
        let b = b.map(|b| {
            let row = row_bytes(kernel, 2, k);
            assert_eq!(
                std::mem::size_of_val(b),
                n * row,
                "{}: binding 2",
                kernel.file()
            );
            (bytemuck::cast_slice(b), row)
        });
        let job = Job {
            kernel,
            params,
            n,
            a: (bytemuck::cast_slice(a), a_row),
            b,
            out_row,
        };
        self.run(&job, sink)
    }

    /// [`Gpu::elementwise_rows`] into `out`, one output row per element of `out`.
    pub(super) fn elementwise<A: Pod, B: Pod, O: Pod>(
        &self,
        kernel: Kernel,
        params: Params,
        a: &[A],
        b: Option<&[B]>,
        out: &mut [O],
    ) -> Result<RunReport> {
        let k = params.k.max(1) as usize;
        assert_eq!(
            std::mem::size_of::<O>(),
            row_bytes(kernel, 3, k),
            "{}: binding 3",
            kernel.file()
        );
        let n = out.len();
        self.elementwise_rows(kernel, params, n, a, b, |first, chunk| {
            let dst: &mut [u8] = bytemuck::cast_slice_mut(&mut out[first..]);
            super::host_copy::copy_out(&mut dst[..chunk.len()], chunk);
        })
    }
}

/// No second input.
pub(super) const NONE: Option<&[u8]> = None;

/// An argument of an operation narrowed to one row, for the CPU engine's verdict on a row a
/// kernel flagged: a slice to its row, a parameter unchanged.
trait AtRow: Copy {
    fn at_row(self, row: usize) -> Self;
}

impl<T> AtRow for &[T] {
    fn at_row(self, row: usize) -> Self {
        &self[row..=row]
    }
}

macro_rules! parameter_at_row {
    ($($t:ty),*) => {$(
        impl AtRow for $t {
            fn at_row(self, _: usize) -> Self {
                self
            }
        }
    )*};
}

parameter_at_row!(f32, AngleUnit, EulerSeq);

/// `Some(b)`, or [`NONE`] without a second input.
macro_rules! second_input {
    () => {
        NONE
    };
    ($b:ident) => {
        Some($b)
    };
}

/// The CPU engine's length checks, in its order and with its names: the inputs, then the output.
macro_rules! check_lengths {
    ($out:ident; $a:ident) => {
        check_len(stringify!($a), $a.len(), "out", $out.len())?;
    };
    ($out:ident; $a:ident, $b:ident) => {
        check_len(stringify!($a), $a.len(), stringify!($b), $b.len())?;
        check_len(stringify!($b), $b.len(), "out", $out.len())?;
    };
}

/// The GPU method of an operation of the table that is one kernel over one or two inputs:
/// checks, the kernel over every row, the CPU engine's verdict on a flagged row. Operations
/// without a kernel in the table have their GPU method written below.
macro_rules! emit_gpu {
    ($({ $($entry:tt)* })*) => {
        $(emit_gpu! { @one $($entry)* })*
    };
    (@one $(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* ; $($out:ident: $oty:ty),+) -> $ret:ty) => {};
    (@one $(#[$doc:meta])* fn $name:ident($($arg:ident: $ty:ty),* ; out: $oty:ty) -> $ret:ty
        => $kernel:ident($a:ident $(, $b:ident)?), $params:expr $(, checking $check:expr)?) => {
        impl Gpu {
            $(#[$doc])*
            ///
            /// # Errors
            #[doc = concat!("As [`cpu::f32::", stringify!($name), "`](crate::cpu::f32::", stringify!($name), "), plus [`Error::Gpu`](crate::Error::Gpu).")]
            pub fn $name(&self, $($arg: $ty,)* out: $oty) -> Result<$ret> {
                $($check?;)?
                check_lengths!(out; $a $(, $b)?);
                let report =
                    self.elementwise(Kernel::$kernel, $params, $a, second_input!($($b)?), out)?;
                confirm(
                    report.first_bad,
                    |r| cpu::$name($($arg.at_row(r),)* &mut [bytemuck::Zeroable::zeroed()]),
                    || cpu::$name($($arg,)* out),
                )
            }
        }
    };
}

mod generated {
    use super::*;
    /// The GPU engine's scalar type.
    type Real = f32;
    crate::elementwise_ops!(emit_gpu);
}

impl Gpu {
    fn rotate_all_impl(
        &self,
        quat: Quat,
        vectors: &[Vec3],
        out: &mut [Vec3],
        inverse: bool,
    ) -> Result<()> {
        // The matrix is computed once, by the CPU engine (which also validates the quaternion,
        // first, as the CPU's rotate_all does).
        let mut m = [Mat3::IDENTITY];
        cpu::quat_to_matrix(&[quat], &mut m).map_err(|e| e.with_field("quat"))?;
        check_len("vectors", vectors.len(), "out", out.len())?;
        let m = if inverse { m[0].transpose() } else { m[0] };
        let report =
            self.elementwise(Kernel::RotateAll, Params::rotate_all(m), vectors, NONE, out)?;
        let cpu_fn = if inverse {
            cpu::rotate_all_inverse
        } else {
            cpu::rotate_all
        };
        confirm(
            report.first_bad,
            |r| cpu_fn(quat, &vectors[r..=r], &mut [Vec3::ZERO]),
            || cpu_fn(quat, vectors, out),
        )
    }

    /// Rotates every vector by one quaternion, turned once into a matrix: `out[i] = q ⊗ v[i] ⊗ q*`.
    ///
    /// # Errors
    /// As [`cpu::f32::rotate_all`](crate::cpu::f32::rotate_all), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn rotate_all(&self, quat: Quat, vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
        self.rotate_all_impl(quat, vectors, out, false)
    }

    /// Rotates every vector by the inverse of one quaternion: `out[i] = q* ⊗ v[i] ⊗ q`.
    ///
    /// # Errors
    /// As [`Gpu::rotate_all`].
    pub fn rotate_all_inverse(&self, quat: Quat, vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
        self.rotate_all_impl(quat, vectors, out, true)
    }

    /// Change of basis B → B_R, `v_BR = r* ⊗ v_B ⊗ r`: `orientation[i]` is r_BR→B.
    ///
    /// # Errors
    /// As [`Gpu::rotate_each`].
    pub fn to_rotated_basis(
        &self,
        orientation: &[Quat],
        v_fixed: &[Vec3],
        out: &mut [Vec3],
    ) -> Result<()> {
        self.rotate_each_inverse(orientation, v_fixed, out)
    }

    /// Change of basis B_R → B, `v_B = r ⊗ v_BR ⊗ r*`: `orientation[i]` is r_BR→B.
    ///
    /// # Errors
    /// As [`Gpu::rotate_each`].
    pub fn to_fixed_basis(
        &self,
        orientation: &[Quat],
        v_rotated: &[Vec3],
        out: &mut [Vec3],
    ) -> Result<()> {
        self.rotate_each(orientation, v_rotated, out)
    }

    /// Chains each row of `k` quaternions, the first applied first (raw product).
    ///
    /// # Errors
    /// As [`cpu::f32::chain`](crate::cpu::f32::chain), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn chain(&self, quats: &[Quat], k: usize, out: &mut [Quat]) -> Result<()> {
        if k == 0 || !quats.len().is_multiple_of(k) {
            // The CPU engine words these parameter errors.
            return cpu::chain(quats, k, out);
        }
        check_len("chains", quats.len() / k, "out", out.len())?;
        let report = self.elementwise(Kernel::Chain, Params::chain(k), quats, NONE, out)?;
        confirm(
            report.first_bad,
            |r| {
                cpu::chain(&quats[r * k..(r + 1) * k], k, &mut [Quat::IDENTITY])
                    .map_err(|e| e.offset_row(r * k - r))
            },
            || cpu::chain(quats, k, out),
        )
    }

    /// Normalizes each quaternion, and returns the largest |‖q‖ − 1| it corrected.
    ///
    /// # Errors
    /// As [`cpu::f32::normalize`](crate::cpu::f32::normalize), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn normalize(&self, quats: &[Quat], out: &mut [Quat]) -> Result<f32> {
        check_len("quats", quats.len(), "out", out.len())?;
        let report = self.elementwise(Kernel::Normalize, Params::default(), quats, NONE, out)?;
        let mut worst = report.max_value;
        confirm(
            report.first_bad,
            |r| cpu::normalize(&quats[r..=r], &mut [Quat::IDENTITY]).map(|_| ()),
            || cpu::normalize(quats, out).map(|w| worst = w),
        )?;
        Ok(worst)
    }

    /// Converts matrices to quaternions, and returns how many rows had to be projected onto the
    /// nearest rotation first. Orthogonal rows are converted on the GPU; the others (and bad rows)
    /// go to the CPU engine, which projects them or names the first error.
    ///
    /// # Errors
    /// As [`cpu::f32::matrix_to_quat`](crate::cpu::f32::matrix_to_quat), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn matrix_to_quat(&self, matrices: &[Mat3], out: &mut [Quat]) -> Result<usize> {
        check_len("matrices", matrices.len(), "out", out.len())?;
        // The kernel's mᵀm − I is within 4e-7 of the CPU's for matrices this close to a rotation
        // (each a sum of three products of entries ≤ 1, within 3u of exact, fused or not): rows
        // within 1e-6 of the tolerance go to the CPU, which classes them itself.
        let params = Params::matrix_to_quat(cpu::ORTHOGONAL_TOL - ORTHOGONAL_MARGIN);
        let report = self.elementwise(Kernel::MatrixToQuat, params, matrices, NONE, out)?;
        let mut projected = 0;
        if report.count > 0 {
            for i in 0..out.len() {
                if out[i].x.is_nan() {
                    projected += cpu::matrix_to_quat(&matrices[i..=i], &mut out[i..=i])
                        .map_err(|e| e.offset_row(i))?;
                }
            }
        }
        Ok(projected)
    }

    /// Converts quaternions to Euler angles in scipy's ranges, and returns how many rows are at
    /// gimbal lock (flags per row in `locked`, when given), as
    /// [`cpu::f32::quat_to_euler`](crate::cpu::f32::quat_to_euler) does.
    ///
    /// # Errors
    /// As the CPU engine's, plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn quat_to_euler(
        &self,
        quats: &[Quat],
        seq: EulerSeq,
        unit: AngleUnit,
        out: &mut [Vec3],
        mut locked: Option<&mut [bool]>,
    ) -> Result<usize> {
        check_len("quats", quats.len(), "out", out.len())?;
        if let Some(l) = &locked {
            check_len("quats", quats.len(), "locked", l.len())?;
        }
        let params = Params::euler(seq, from_radians_factor(unit), cpu::GIMBAL_EPS);
        let mut undecided = Vec::new();
        let report = self.elementwise_rows(
            Kernel::QuatToEuler,
            params,
            quats.len(),
            quats,
            NONE,
            |first, chunk| {
                let rows: &[[f32; 4]] = bytemuck::cast_slice(chunk);
                for (i, r) in rows.iter().enumerate() {
                    out[first + i] = Vec3::new(r[0], r[1], r[2]);
                    if let Some(l) = locked.as_deref_mut() {
                        l[first + i] = r[3] == 1.0;
                    }
                    if r[3] == 2.0 {
                        undecided.push(first + i);
                    }
                }
            },
        )?;
        let mut count = report.count as usize;
        if report.first_bad.is_none() {
            // Rows the kernel left to the CPU (flag 2): at the lock threshold within the two
            // engines' rounding, where only the CPU's answer is the CPU's lock decision.
            for &r in &undecided {
                let mut angles = [Vec3::ZERO];
                let mut lock = [false];
                count += cpu::quat_to_euler(&quats[r..=r], seq, unit, &mut angles, Some(&mut lock))
                    .map_err(|e| e.offset_row(r))?;
                out[r] = angles[0];
                if let Some(l) = locked.as_deref_mut() {
                    l[r] = lock[0];
                }
            }
        }
        confirm(
            report.first_bad,
            |r| cpu::quat_to_euler(&quats[r..=r], seq, unit, &mut [Vec3::ZERO], None).map(|_| ()),
            || cpu::quat_to_euler(quats, seq, unit, out, locked).map(|c| count = c),
        )?;
        Ok(count)
    }
}
