//! The batch operations on the GPU, with the CPU engine's f32 signatures and errors.
//!
//! Each kernel flags the first row whose input or result fails its check; that one row is then
//! handed to the CPU engine, whose error (field and row) is the call's error. A row the CPU finds
//! fine (a GPU artefact, such as a denormal flushed to zero) makes the whole call run on the CPU,
//! so a result is never wrong and an error never invented.

use bytemuck::Pod;
use glam::{Mat3, Quat, Vec3, Vec4};

use super::kernels::{Kernel, Params};
use super::{Gpu, Job, RunReport};
use crate::convention::{AngleUnit, EulerSeq};
use crate::cpu::f32 as cpu;
use crate::error::{Result, check_len, check_positive};

/// The CPU engine's verdict on the row a kernel flagged: its error, offset to the row; or, when
/// the CPU finds the row fine, the whole call on the CPU.
fn confirm(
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

fn to_radians_factor(unit: AngleUnit) -> f32 {
    match unit {
        AngleUnit::Radians => 1.0,
        AngleUnit::Degrees => 1.0f32.to_radians(),
    }
}

fn from_radians_factor(unit: AngleUnit) -> f32 {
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
    fn elementwise<A: Pod, B: Pod, O: Pod>(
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
            dst[..chunk.len()].copy_from_slice(chunk);
        })
    }
}

/// No second input.
const NONE: Option<&[u8]> = None;

impl Gpu {
    fn rotate_each_impl(
        &self,
        quats: &[Quat],
        vectors: &[Vec3],
        out: &mut [Vec3],
        inverse: bool,
    ) -> Result<()> {
        check_len("quats", quats.len(), "vectors", vectors.len())?;
        check_len("vectors", vectors.len(), "out", out.len())?;
        let report = self.elementwise(
            Kernel::RotateEach,
            Params::rotate_each(inverse),
            quats,
            Some(vectors),
            out,
        )?;
        let cpu_fn = if inverse {
            cpu::rotate_each_inverse
        } else {
            cpu::rotate_each
        };
        confirm(
            report.first_bad,
            |r| cpu_fn(&quats[r..=r], &vectors[r..=r], &mut [Vec3::ZERO]),
            || cpu_fn(quats, vectors, out),
        )
    }

    /// Rotates each vector by its own quaternion: `out[i] = q[i] ⊗ v[i] ⊗ q[i]*`.
    ///
    /// # Errors
    /// As [`cpu::f32::rotate_each`](crate::cpu::f32::rotate_each), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn rotate_each(&self, quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
        self.rotate_each_impl(quats, vectors, out, false)
    }

    /// Rotates each vector by the inverse of its quaternion: `out[i] = q[i]* ⊗ v[i] ⊗ q[i]`.
    ///
    /// # Errors
    /// As [`Gpu::rotate_each`].
    pub fn rotate_each_inverse(
        &self,
        quats: &[Quat],
        vectors: &[Vec3],
        out: &mut [Vec3],
    ) -> Result<()> {
        self.rotate_each_impl(quats, vectors, out, true)
    }

    fn rotate_all_impl(
        &self,
        quat: Quat,
        vectors: &[Vec3],
        out: &mut [Vec3],
        inverse: bool,
    ) -> Result<()> {
        check_len("vectors", vectors.len(), "out", out.len())?;
        // The matrix is computed once, by the CPU engine (which also validates the quaternion).
        let mut m = [Mat3::IDENTITY];
        cpu::quat_to_matrix(&[quat], &mut m).map_err(|e| e.with_field("quat"))?;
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

    /// The raw Hamilton product of each pair: `out[i] = a[i] ⊗ b[i]` (`b[i]` applied first).
    ///
    /// # Errors
    /// As [`cpu::f32::compose_each`](crate::cpu::f32::compose_each), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn compose_each(&self, a: &[Quat], b: &[Quat], out: &mut [Quat]) -> Result<()> {
        check_len("left", a.len(), "right", b.len())?;
        check_len("right", b.len(), "out", out.len())?;
        let report = self.elementwise(Kernel::ComposeEach, Params::default(), a, Some(b), out)?;
        confirm(
            report.first_bad,
            |r| cpu::compose_each(&a[r..=r], &b[r..=r], &mut [Quat::IDENTITY]),
            || cpu::compose_each(a, b, out),
        )
    }

    /// Chains each row of `k` quaternions, the first applied first (raw product).
    ///
    /// # Errors
    /// As [`cpu::f32::chain`](crate::cpu::f32::chain), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn chain(&self, quats: &[Quat], k: usize, out: &mut [Quat]) -> Result<()> {
        if k == 0 || quats.len() % k != 0 {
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

    /// Turns angular rates ω (rad/s) into increments: the rotation of |ω|·dt about ω.
    ///
    /// # Errors
    /// As [`cpu::f32::gyro_to_delta`](crate::cpu::f32::gyro_to_delta), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn gyro_to_delta(&self, omega: &[Vec3], dt: f32, out: &mut [Quat]) -> Result<()> {
        check_positive("dt", dt)?;
        check_len("gyro", omega.len(), "out", out.len())?;
        let report = self.elementwise(
            Kernel::GyroToDelta,
            Params::gyro_to_delta(dt),
            omega,
            NONE,
            out,
        )?;
        confirm(
            report.first_bad,
            |r| cpu::gyro_to_delta(&omega[r..=r], dt, &mut [Quat::IDENTITY]),
            || cpu::gyro_to_delta(omega, dt, out),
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

    /// Converts quaternions to rotation matrices (glam's column-major `Mat3`).
    ///
    /// # Errors
    /// As [`cpu::f32::quat_to_matrix`](crate::cpu::f32::quat_to_matrix), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn quat_to_matrix(&self, quats: &[Quat], out: &mut [Mat3]) -> Result<()> {
        check_len("quats", quats.len(), "out", out.len())?;
        let report = self.elementwise(Kernel::QuatToMatrix, Params::default(), quats, NONE, out)?;
        confirm(
            report.first_bad,
            |r| cpu::quat_to_matrix(&quats[r..=r], &mut [Mat3::IDENTITY]),
            || cpu::quat_to_matrix(quats, out),
        )
    }

    /// Converts matrices to quaternions, and returns how many rows had to be projected onto the
    /// nearest rotation first. Orthogonal rows are converted on the GPU; the others (and bad rows)
    /// go to the CPU engine, which projects them or names the first error.
    ///
    /// # Errors
    /// As [`cpu::f32::matrix_to_quat`](crate::cpu::f32::matrix_to_quat), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn matrix_to_quat(&self, matrices: &[Mat3], out: &mut [Quat]) -> Result<usize> {
        check_len("matrices", matrices.len(), "out", out.len())?;
        let params = Params::matrix_to_quat(cpu::ORTHOGONAL_TOL);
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

    /// Converts quaternions to rotation vectors (angle in [0, π]).
    ///
    /// # Errors
    /// As [`cpu::f32::quat_to_rotvec`](crate::cpu::f32::quat_to_rotvec), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn quat_to_rotvec(&self, quats: &[Quat], unit: AngleUnit, out: &mut [Vec3]) -> Result<()> {
        check_len("quats", quats.len(), "out", out.len())?;
        let params = Params::angle_factor(from_radians_factor(unit));
        let report = self.elementwise(Kernel::QuatToRotvec, params, quats, NONE, out)?;
        confirm(
            report.first_bad,
            |r| cpu::quat_to_rotvec(&quats[r..=r], unit, &mut [Vec3::ZERO]),
            || cpu::quat_to_rotvec(quats, unit, out),
        )
    }

    /// Converts rotation vectors to unit quaternions, exact for tiny angles.
    ///
    /// # Errors
    /// As [`cpu::f32::rotvec_to_quat`](crate::cpu::f32::rotvec_to_quat), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn rotvec_to_quat(
        &self,
        rotvecs: &[Vec3],
        unit: AngleUnit,
        out: &mut [Quat],
    ) -> Result<()> {
        check_len("rotvecs", rotvecs.len(), "out", out.len())?;
        let params = Params::angle_factor(to_radians_factor(unit));
        let report = self.elementwise(Kernel::RotvecToQuat, params, rotvecs, NONE, out)?;
        confirm(
            report.first_bad,
            |r| cpu::rotvec_to_quat(&rotvecs[r..=r], unit, &mut [Quat::IDENTITY]),
            || cpu::rotvec_to_quat(rotvecs, unit, out),
        )
    }

    /// Converts quaternions to axis–angle rows `(ux, uy, uz, angle)`.
    ///
    /// # Errors
    /// As [`cpu::f32::quat_to_axis_angle`](crate::cpu::f32::quat_to_axis_angle), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn quat_to_axis_angle(
        &self,
        quats: &[Quat],
        unit: AngleUnit,
        out: &mut [Vec4],
    ) -> Result<()> {
        check_len("quats", quats.len(), "out", out.len())?;
        let params = Params::angle_factor(from_radians_factor(unit));
        let report = self.elementwise(Kernel::QuatToAxisAngle, params, quats, NONE, out)?;
        confirm(
            report.first_bad,
            |r| cpu::quat_to_axis_angle(&quats[r..=r], unit, &mut [Vec4::ZERO]),
            || cpu::quat_to_axis_angle(quats, unit, out),
        )
    }

    /// Converts axis–angle rows `(ux, uy, uz, angle)` to unit quaternions.
    ///
    /// # Errors
    /// As [`cpu::f32::axis_angle_to_quat`](crate::cpu::f32::axis_angle_to_quat), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn axis_angle_to_quat(
        &self,
        axis_angle: &[Vec4],
        unit: AngleUnit,
        out: &mut [Quat],
    ) -> Result<()> {
        check_len("axis_angle", axis_angle.len(), "out", out.len())?;
        let params = Params::angle_factor(to_radians_factor(unit));
        let report = self.elementwise(Kernel::AxisAngleToQuat, params, axis_angle, NONE, out)?;
        confirm(
            report.first_bad,
            |r| cpu::axis_angle_to_quat(&axis_angle[r..=r], unit, &mut [Quat::IDENTITY]),
            || cpu::axis_angle_to_quat(axis_angle, unit, out),
        )
    }

    /// Converts Euler angles (sequence order) to unit quaternions.
    ///
    /// # Errors
    /// As [`cpu::f32::euler_to_quat`](crate::cpu::f32::euler_to_quat), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn euler_to_quat(
        &self,
        angles: &[Vec3],
        seq: EulerSeq,
        unit: AngleUnit,
        out: &mut [Quat],
    ) -> Result<()> {
        check_len("angles", angles.len(), "out", out.len())?;
        let params = Params::euler(seq, to_radians_factor(unit), 0.0);
        let report = self.elementwise(Kernel::EulerToQuat, params, angles, NONE, out)?;
        confirm(
            report.first_bad,
            |r| cpu::euler_to_quat(&angles[r..=r], seq, unit, &mut [Quat::IDENTITY]),
            || cpu::euler_to_quat(angles, seq, unit, out),
        )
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
                        l[first + i] = r[3] != 0.0;
                    }
                }
            },
        )?;
        let mut count = report.count as usize;
        confirm(
            report.first_bad,
            |r| cpu::quat_to_euler(&quats[r..=r], seq, unit, &mut [Vec3::ZERO], None).map(|_| ()),
            || cpu::quat_to_euler(quats, seq, unit, out, locked).map(|c| count = c),
        )?;
        Ok(count)
    }
}
