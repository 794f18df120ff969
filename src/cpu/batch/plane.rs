//! Rotation in the plane: by a matrix and by a complex number.

use rayon::prelude::*;

use super::{Mat2, Real, Vec2};
use crate::error::{Result, check_finite, check_len};

/// Rotates 2D vectors by `angle` (counter-clockwise) with the matrix `R(φ) = [[cos φ, −sin φ], [sin φ, cos φ]]`.
///
/// # Errors
/// Mismatched lengths; a non-finite angle.
pub fn rotate_2d_matrix(angle: Real, vectors: &[Vec2], out: &mut [Vec2]) -> Result<()> {
    check_finite("angle", angle)?;
    check_len("vectors", vectors.len(), "out", out.len())?;
    let m = Mat2::from_angle(angle);
    out.par_iter_mut()
        .zip(vectors.par_iter())
        .for_each(|(o, v)| *o = m * *v);
    Ok(())
}

/// Rotates 2D vectors, read as complex numbers x + j·y, by multiplying them with `e^{jφ}`
/// (`x′ + j·y′ = e^{jφ}·(x + j·y)`).
///
/// # Errors
/// Mismatched lengths; a non-finite angle.
pub fn rotate_2d_complex(angle: Real, vectors: &[Vec2], out: &mut [Vec2]) -> Result<()> {
    check_finite("angle", angle)?;
    check_len("vectors", vectors.len(), "out", out.len())?;
    let rotor = Vec2::from_angle(angle);
    out.par_iter_mut()
        .zip(vectors.par_iter())
        .for_each(|(o, v)| *o = rotor.rotate(*v));
    Ok(())
}
