//! The GPU methods of the operations that the table cannot generate: the two-input ones
//! with broadcasting (one row of either input for every row of the other, passed to the kernel
//! in its parameters), the rigid transforms, and the ones that run on the CPU engine (signs made
//! continuous, poses composed, inverted and chained, random rotations: sequential or
//! memory-bound work whose upload would cost more than the CPU's pass).

use glam::{Quat, Vec3};

use super::Gpu;
use super::kernels::{Kernel, Params};
use super::ops::{NONE, confirm, from_radians_factor};
use crate::convention::{AngleUnit, Frame};
use crate::cpu::f32 as cpu;
use crate::error::{Error, Result, check_len};

/// The row count of a broadcast, with the CPU engine's errors (see `cpu::f32::relative`).
fn broadcast_len(a: (&'static str, usize), b: (&'static str, usize), out: usize) -> Result<usize> {
    let n = match (a.1, b.1) {
        (1, n) | (n, 1) => n,
        _ => {
            check_len(a.0, a.1, b.0, b.1)?;
            a.1
        }
    };
    check_len(if a.1 == n { a.0 } else { b.0 }, n, "out", out)?;
    Ok(n)
}

/// Row `r` of an input of a broadcast: its one row, or row `r`.
fn pick<T>(s: &[T], r: usize) -> &[T] {
    if s.len() == 1 { s } else { &s[r..=r] }
}

/// Which side of a broadcast is one row: kernel flag bit 3 (a) or 4 (b), or neither.
fn one_side(a: usize, b: usize, n: usize) -> u32 {
    if n == 0 || (a == n && b == n) {
        0
    } else if a == 1 {
        8
    } else {
        16
    }
}

impl Gpu {
    /// A two-quaternion kernel over a broadcast of `a` against `b` (lengths checked): the one
    /// row in the parameters, the other input at binding 1.
    fn quat_pair<O: bytemuck::Pod>(
        &self,
        kernel: Kernel,
        flags: u32,
        factor: f32,
        a: (&'static str, &[Quat]),
        b: (&'static str, &[Quat]),
        out: &mut [O],
    ) -> Result<Option<usize>> {
        if out.is_empty() {
            return Ok(None);
        }
        let side = one_side(a.1.len(), b.1.len(), out.len());
        let report = match side {
            0 => {
                let params = Params::broadcast(flags, [0.0; 4], [0.0; 4], factor);
                self.elementwise(kernel, params, a.1, Some(b.1), out)?
            }
            8 => {
                cpu::check_quat(a.0, 0, a.1[0])?;
                let params = Params::broadcast(flags | 8, a.1[0].to_array(), [0.0; 4], factor);
                self.elementwise(kernel, params, b.1, NONE, out)?
            }
            _ => {
                cpu::check_quat(b.0, 0, b.1[0])?;
                let params = Params::broadcast(flags | 16, b.1[0].to_array(), [0.0; 4], factor);
                self.elementwise(kernel, params, a.1, NONE, out)?
            }
        };
        Ok(report.first_bad)
    }

    /// The rotation of each `to` relative to its `from` (body `from⁻¹ ⊗ to`, world
    /// `to ⊗ from⁻¹`), unit; one row of either stands for every row of the other.
    ///
    /// # Errors
    /// As [`cpu::f32::relative`](crate::cpu::f32::relative), plus [`Error::Gpu`].
    pub fn relative(
        &self,
        from: &[Quat],
        to: &[Quat],
        frame: Frame,
        out: &mut [Quat],
    ) -> Result<()> {
        broadcast_len(("from", from.len()), ("to", to.len()), out.len())?;
        let flags = 1 | 2 | if frame == Frame::World { 4 } else { 0 };
        let bad = self.quat_pair(
            Kernel::Relative,
            flags,
            1.0,
            ("from", from),
            ("to", to),
            out,
        )?;
        confirm(
            bad,
            |r| cpu::relative(pick(from, r), pick(to, r), frame, &mut [Quat::IDENTITY]),
            || cpu::relative(from, to, frame, out),
        )
    }

    /// The raw product `left[i] ⊗ right[i]`, one row of either standing for every row of the other.
    ///
    /// # Errors
    /// As [`cpu::f32::compose`](crate::cpu::f32::compose), plus [`Error::Gpu`].
    pub fn compose(&self, left: &[Quat], right: &[Quat], out: &mut [Quat]) -> Result<()> {
        broadcast_len(("left", left.len()), ("right", right.len()), out.len())?;
        let bad = self.quat_pair(
            Kernel::Relative,
            0,
            1.0,
            ("left", left),
            ("right", right),
            out,
        )?;
        confirm(
            bad,
            |r| cpu::compose(pick(left, r), pick(right, r), &mut [Quat::IDENTITY]),
            || cpu::compose(left, right, out),
        )
    }

    /// The angle of `left⁻¹ ⊗ right` for each pair, in [0, π], in `unit`; one row of either
    /// stands for every row of the other.
    ///
    /// # Errors
    /// As [`cpu::f32::angle_between`](crate::cpu::f32::angle_between), plus [`Error::Gpu`].
    pub fn angle_between(
        &self,
        left: &[Quat],
        right: &[Quat],
        unit: AngleUnit,
        out: &mut [f32],
    ) -> Result<()> {
        broadcast_len(("left", left.len()), ("right", right.len()), out.len())?;
        let factor = from_radians_factor(unit);
        let bad = self.quat_pair(
            Kernel::Angle,
            1,
            factor,
            ("left", left),
            ("right", right),
            out,
        )?;
        confirm(
            bad,
            |r| cpu::angle_between(pick(left, r), pick(right, r), unit, &mut [0.0]),
            || cpu::angle_between(left, right, unit, out),
        )
    }

    /// Rotates vectors by quaternions, one row of either standing for every row of the other.
    ///
    /// # Errors
    /// As [`cpu::f32::rotate`](crate::cpu::f32::rotate), plus [`Error::Gpu`].
    pub fn rotate(&self, quats: &[Quat], vectors: &[Vec3], out: &mut [Vec3]) -> Result<()> {
        broadcast_len(
            ("quats", quats.len()),
            ("vectors", vectors.len()),
            out.len(),
        )?;
        match (quats.len(), vectors.len()) {
            (1, n) if n != 1 => self
                .rotate_all(quats[0], vectors, out)
                .map_err(|e| e.rename_field("quat", "quats")),
            (n, 1) if n != 1 => self
                .rotate_vector(quats, vectors[0], out)
                .map_err(|e| e.rename_field("vector", "vectors")),
            _ => self.rotate_each(quats, vectors, out),
        }
    }

    fn rotate_vector_impl(
        &self,
        quats: &[Quat],
        vector: Vec3,
        out: &mut [Vec3],
        inverse: bool,
    ) -> Result<()> {
        let cpu_fn = if inverse {
            cpu::rotate_vector_inverse
        } else {
            cpu::rotate_vector
        };
        // The vector first, then the lengths, as the CPU engine checks them.
        cpu_fn(&[], vector, &mut [])?;
        check_len("quats", quats.len(), "out", out.len())?;
        let params =
            Params::broadcast(inverse as u32, vector.extend(0.0).to_array(), [0.0; 4], 1.0);
        let report = self.elementwise(Kernel::RotateVector, params, quats, NONE, out)?;
        confirm(
            report.first_bad,
            |r| cpu_fn(&quats[r..=r], vector, &mut [Vec3::ZERO]),
            || cpu_fn(quats, vector, out),
        )
    }

    /// Rotates one vector by each quaternion: `out[i] = q[i] ⊗ v ⊗ q[i]*`.
    ///
    /// # Errors
    /// As [`cpu::f32::rotate_vector`](crate::cpu::f32::rotate_vector), plus [`Error::Gpu`].
    pub fn rotate_vector(&self, quats: &[Quat], vector: Vec3, out: &mut [Vec3]) -> Result<()> {
        self.rotate_vector_impl(quats, vector, out, false)
    }

    /// Rotates one vector by the inverse of each quaternion: `out[i] = q[i]* ⊗ v ⊗ q[i]`.
    ///
    /// # Errors
    /// As [`Gpu::rotate_vector`].
    pub fn rotate_vector_inverse(
        &self,
        quats: &[Quat],
        vector: Vec3,
        out: &mut [Vec3],
    ) -> Result<()> {
        self.rotate_vector_impl(quats, vector, out, true)
    }

    fn transform_impl(
        &self,
        quats: &[Quat],
        translations: &[Vec3],
        points: &[Vec3],
        out: &mut [Vec3],
        inverse: bool,
    ) -> Result<()> {
        let cpu_fn = if inverse {
            cpu::transform_inverse
        } else {
            cpu::transform
        };
        check_len("quats", quats.len(), "translations", translations.len())?;
        let n = broadcast_len(("quats", quats.len()), ("points", points.len()), out.len())?;
        if n == 0 {
            return Ok(());
        }
        let flag = inverse as u32;
        let report = match one_side(quats.len(), points.len(), n) {
            8 => {
                cpu::check_quat("quats", 0, quats[0])?;
                if !translations[0].is_finite() {
                    return Err(Error::NonFinite {
                        field: "translations",
                        row: 0,
                    });
                }
                let t = translations[0].extend(0.0).to_array();
                let params = Params::broadcast(flag, quats[0].to_array(), t, 1.0);
                self.elementwise(Kernel::TransformAll, params, points, NONE, out)?
            }
            side => {
                if side == 16 && !points[0].is_finite() {
                    return Err(Error::NonFinite {
                        field: "points",
                        row: 0,
                    });
                }
                // Pose rows as the kernel reads them: the quaternion, then the padded translation.
                let poses: Vec<[f32; 8]> = quats
                    .iter()
                    .zip(translations)
                    .map(|(q, t)| [q.x, q.y, q.z, q.w, t.x, t.y, t.z, 0.0])
                    .collect();
                if side == 16 {
                    let p = points[0].extend(0.0).to_array();
                    let params = Params::broadcast(flag | 2, p, [0.0; 4], 1.0);
                    self.elementwise(Kernel::Transform, params, &poses, NONE, out)?
                } else {
                    let params = Params::broadcast(flag, [0.0; 4], [0.0; 4], 1.0);
                    self.elementwise(Kernel::Transform, params, &poses, Some(points), out)?
                }
            }
        };
        confirm(
            report.first_bad,
            |r| {
                cpu_fn(
                    pick(quats, r),
                    pick(translations, r),
                    pick(points, r),
                    &mut [Vec3::ZERO],
                )
            },
            || cpu_fn(quats, translations, points, out),
        )
    }

    /// Applies each pose to its point, `R(q)·p + t`; one pose may stand for every point, or one
    /// point for every pose.
    ///
    /// # Errors
    /// As [`cpu::f32::transform`](crate::cpu::f32::transform), plus [`Error::Gpu`].
    pub fn transform(
        &self,
        quats: &[Quat],
        translations: &[Vec3],
        points: &[Vec3],
        out: &mut [Vec3],
    ) -> Result<()> {
        self.transform_impl(quats, translations, points, out, false)
    }

    /// Applies the inverse of each pose, `R(q)⁻¹·(p − t)`, broadcasting as [`Gpu::transform`].
    ///
    /// # Errors
    /// As [`Gpu::transform`].
    pub fn transform_inverse(
        &self,
        quats: &[Quat],
        translations: &[Vec3],
        points: &[Vec3],
        out: &mut [Vec3],
    ) -> Result<()> {
        self.transform_impl(quats, translations, points, out, true)
    }

    /// Normalizes each quaternion with signs made continuous along the track (on the CPU engine:
    /// a prefix of sign flips).
    ///
    /// # Errors
    /// As [`cpu::f32::continuous`](crate::cpu::f32::continuous).
    pub fn continuous(&self, quats: &[Quat], out: &mut [Quat]) -> Result<()> {
        cpu::continuous(quats, out)
    }

    /// Composes each pair of poses, `right` applied first (on the CPU engine).
    ///
    /// # Errors
    /// As [`cpu::f32::pose_compose`](crate::cpu::f32::pose_compose).
    pub fn pose_compose(
        &self,
        left_quats: &[Quat],
        left_translations: &[Vec3],
        right_quats: &[Quat],
        right_translations: &[Vec3],
        out_quats: &mut [Quat],
        out_translations: &mut [Vec3],
    ) -> Result<()> {
        cpu::pose_compose(
            left_quats,
            left_translations,
            right_quats,
            right_translations,
            out_quats,
            out_translations,
        )
    }

    /// The inverse of each pose (on the CPU engine).
    ///
    /// # Errors
    /// As [`cpu::f32::pose_invert`](crate::cpu::f32::pose_invert).
    pub fn pose_invert(
        &self,
        quats: &[Quat],
        translations: &[Vec3],
        out_quats: &mut [Quat],
        out_translations: &mut [Vec3],
    ) -> Result<()> {
        cpu::pose_invert(quats, translations, out_quats, out_translations)
    }

    /// Chains each row of `k` poses, the first applied first (on the CPU engine).
    ///
    /// # Errors
    /// As [`cpu::f32::pose_chain`](crate::cpu::f32::pose_chain).
    pub fn pose_chain(
        &self,
        quats: &[Quat],
        translations: &[Vec3],
        k: usize,
        out_quats: &mut [Quat],
        out_translations: &mut [Vec3],
    ) -> Result<()> {
        cpu::pose_chain(quats, translations, k, out_quats, out_translations)
    }

    /// Uniform random rotations from the documented stream of `seed` (on the CPU engine, so the
    /// bits are the CPU's).
    ///
    /// # Errors
    /// As [`cpu::f32::random_rotations`](crate::cpu::f32::random_rotations).
    pub fn random_rotations(&self, seed: u64, first: u64, out: &mut [Quat]) -> Result<()> {
        cpu::random_rotations(seed, first, out)
    }
}
