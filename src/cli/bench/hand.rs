//! The bench entries of the operations whose GPU method is written by hand (two inputs
//! with broadcasting, rigid transforms, the per-group reductions), so not generated from the
//! table: each times the f32 engine against the f64 CPU engine's result, as the generated
//! entries do.

use glam::{DQuat, DVec3, Quat, Vec3};

use super::ops::{Inputs, Op, flat_f64, flat_reader, shared_output};
use quatflux::cpu::{f32 as c32, f64 as c64};
use quatflux::gpu::Kernel;
use quatflux::{AngleUnit, Frame};

/// An entry: its name, and how to prepare it at a size.
pub type Prepare = for<'a> fn(&'a Inputs) -> quatflux::Result<Op<'a>>;

/// The entries, in the order `quatflux bench` lists them.
pub const EXTRA: &[(&str, Prepare)] = &[
    ("relative", relative),
    ("angle_between", angle_between),
    ("rotate_vector", rotate_vector),
    ("transform", transform),
    ("mean_groups", mean_groups),
    ("align_groups", align_groups),
];

/// Rows per group of the per-group reductions' entries (n/10 groups: a point set per frame).
pub(super) const GROUP_ROWS: usize = 10;

fn group_labels(n: usize) -> Vec<i64> {
    (0..n).map(|i| (i / GROUP_ROWS) as i64).collect()
}

fn relative(input: &Inputs) -> quatflux::Result<Op<'_>> {
    let n = input.q.len();
    let mut r = vec![DQuat::IDENTITY; n];
    c64::relative(&input.q64, &input.b64, Frame::Body, &mut r)?;
    let buffer = shared_output(n, Quat::IDENTITY);
    let output = flat_reader(&buffer);
    Ok(Op {
        bytes: (32, 16),
        kernel: Some((Kernel::Relative, 1)),
        quats: true,
        tolerance: 2e-5,
        reference: flat_f64(&r),
        output,
        run: Box::new(move |gpu| {
            let mut o = buffer.borrow_mut();
            match gpu {
                Some(g) => g.relative(&input.q, &input.b, Frame::Body, &mut o[..]),
                None => c32::relative(&input.q, &input.b, Frame::Body, &mut o[..]),
            }
        }),
    })
}

fn angle_between(input: &Inputs) -> quatflux::Result<Op<'_>> {
    let n = input.q.len();
    let mut r = vec![0.0f64; n];
    c64::angle_between(&input.q64, &input.b64, AngleUnit::Radians, &mut r)?;
    let buffer = shared_output(n, 0.0f32);
    let output = flat_reader(&buffer);
    Ok(Op {
        bytes: (32, 4),
        kernel: Some((Kernel::Angle, 1)),
        quats: false,
        tolerance: 2e-5,
        reference: r,
        output,
        run: Box::new(move |gpu| {
            let mut o = buffer.borrow_mut();
            match gpu {
                Some(g) => g.angle_between(&input.q, &input.b, AngleUnit::Radians, &mut o[..]),
                None => c32::angle_between(&input.q, &input.b, AngleUnit::Radians, &mut o[..]),
            }
        }),
    })
}

fn rotate_vector(input: &Inputs) -> quatflux::Result<Op<'_>> {
    let n = input.q.len();
    let v = DVec3::new(0.3, -1.2, 2.5);
    let mut r = vec![DVec3::ZERO; n];
    c64::rotate_vector(&input.q64, v, &mut r)?;
    let buffer = shared_output(n, Vec3::ZERO);
    let output = flat_reader(&buffer);
    Ok(Op {
        bytes: (16, 12),
        kernel: Some((Kernel::RotateVector, 1)),
        quats: false,
        tolerance: 2e-5,
        reference: flat_f64(&r),
        output,
        run: Box::new(move |gpu| {
            let mut o = buffer.borrow_mut();
            match gpu {
                Some(g) => g.rotate_vector(&input.q, v.as_vec3(), &mut o[..]),
                None => c32::rotate_vector(&input.q, v.as_vec3(), &mut o[..]),
            }
        }),
    })
}

fn transform(input: &Inputs) -> quatflux::Result<Op<'_>> {
    let n = input.q.len();
    // The translations: the small rates, as vectors; the points: the Gaussian vectors.
    let mut r = vec![DVec3::ZERO; n];
    c64::transform(&input.q64, &input.w64, &input.v64, &mut r)?;
    let buffer = shared_output(n, Vec3::ZERO);
    let output = flat_reader(&buffer);
    Ok(Op {
        bytes: (40, 12),
        kernel: Some((Kernel::Transform, 1)),
        quats: false,
        tolerance: 2e-5,
        reference: flat_f64(&r),
        output,
        run: Box::new(move |gpu| {
            let mut o = buffer.borrow_mut();
            match gpu {
                Some(g) => g.transform(&input.q, &input.w, &input.v, &mut o[..]),
                None => c32::transform(&input.q, &input.w, &input.v, &mut o[..]),
            }
        }),
    })
}

fn mean_groups(input: &Inputs) -> quatflux::Result<Op<'_>> {
    let labels = group_labels(input.q.len());
    let (_, r) = c64::mean_groups(&input.q64, None, &labels)?;
    let buffer = shared_output(r.len(), Quat::IDENTITY);
    let output = flat_reader(&buffer);
    Ok(Op {
        // Per row: a quaternion and its label in, a tenth of a mean out.
        bytes: (24, 16 / GROUP_ROWS),
        kernel: None,
        quats: true,
        tolerance: 2e-5,
        reference: flat_f64(&r),
        output,
        run: Box::new(move |gpu| {
            let (_, means) = match gpu {
                Some(g) => g.mean_groups(&input.q, None, &labels)?,
                None => c32::mean_groups(&input.q, None, &labels)?,
            };
            buffer.borrow_mut().copy_from_slice(&means);
            Ok(())
        }),
    })
}

fn align_groups(input: &Inputs) -> quatflux::Result<Op<'_>> {
    // b: the Gaussian vectors; a: them rotated by the rates as rotation vectors, one per row
    // (each group a noisy set), so every group is a general Wahba problem.
    let labels = group_labels(input.v.len());
    let b64 = &input.v64;
    let a64: Vec<DVec3> = b64
        .iter()
        .zip(&input.w64)
        .map(|(b, w)| DQuat::from_scaled_axis(*w * 0.1 + DVec3::new(0.3, 0.2, 0.1)) * *b)
        .collect();
    let (_, r, _) = c64::align_groups(&a64, b64, None, &labels)?;
    let a: Vec<Vec3> = a64.iter().map(|v| v.as_vec3()).collect();
    let buffer = shared_output(r.len(), Quat::IDENTITY);
    let output = flat_reader(&buffer);
    Ok(Op {
        // Per row: two vectors and the label in, a tenth of a rotation and rssd out.
        bytes: (32, 20 / GROUP_ROWS),
        kernel: None,
        quats: true,
        tolerance: 2e-5,
        reference: flat_f64(&r),
        output,
        run: Box::new(move |gpu| {
            let (_, quats, _) = match gpu {
                Some(g) => g.align_groups(&a, &input.v, None, &labels)?,
                None => c32::align_groups(&a, &input.v, None, &labels)?,
            };
            buffer.borrow_mut().copy_from_slice(&quats);
            Ok(())
        }),
    })
}
