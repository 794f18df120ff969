//! Integration from gyro rates: the increments `exp(ω_k·dt_k)` made in f64 inside the lane scan of
//! `scan.rs` (never rounded to the engine's precision), with one step for every rate or each
//! rate's own.

use glam::DQuat;
use rayon::prelude::*;

use super::check::{check_quat, check_vec3};
use super::scan::{SCAN_BLOCK, SCAN_LANES, lane_carries, rotvec_to_dquat, sweep_block};
use super::{Quat, Real, Vec3, narrow_quat, widen_quat, widen_vec3};
use crate::convention::Frame;
use crate::error::{Result, check_len, check_positive};

/// The f64 increment of a rate: the rotation of |ω|·dt about ω.
#[inline(always)]
fn rate_increment(w: Vec3, dt: f64) -> DQuat {
    rotvec_to_dquat(widen_vec3(w) * dt)
}

/// Row k's verdict on rates: not finite, or an increment that overflows.
fn check_rate(omega: &[Vec3], k: usize, dt: f64) -> Result<()> {
    check_vec3("gyro", k, omega[k])?;
    if rate_increment(omega[k], dt).is_finite() {
        Ok(())
    } else {
        Err(crate::error::Error::NonFinite {
            field: "gyro",
            row: k,
        })
    }
}

/// Integrates angular rates (rad/s) into orientations in one pass over them: row k of `out` is
/// `q_k = q_{k−1} ⊗ exp(ω_k·dt)` ([`Frame::Body`]) or `exp(ω_k·dt) ⊗ q_{k−1}` ([`Frame::World`]),
/// from `q_{−1} = initial` — [`gyro_to_delta`] then [`prefix_product`], with the increments
/// made in f64 inside the scan (never rounded to the engine's precision).
///
/// # Errors
/// Mismatched lengths; `dt` not finite and positive; a rate that is not finite; an `initial`
/// that is not finite or has zero norm.
pub fn integrate_gyro(
    omega: &[Vec3],
    dt: Real,
    initial: Quat,
    frame: Frame,
    out: &mut [Quat],
) -> Result<()> {
    check_positive("dt", dt)?;
    check_len("gyro", omega.len(), "out", out.len())?;
    // The identity in the f64 engine, a widening in the f32 one.
    #[allow(clippy::useless_conversion)]
    let dt = f64::from(dt);
    integrate_rates(omega, RateSteps::Uniform(dt), initial, frame, out)
}

/// The time step of each rate of [`integrate_rates`].
#[derive(Clone, Copy)]
pub(crate) enum RateSteps<'a> {
    /// One step for every rate.
    Uniform(f64),
    /// Each rate's own step.
    PerSample(&'a [f64]),
}

impl RateSteps<'_> {
    #[inline(always)]
    pub(crate) fn at(&self, k: usize) -> f64 {
        match self {
            RateSteps::Uniform(dt) => *dt,
            RateSteps::PerSample(s) => s[k],
        }
    }
}

/// [`integrate_gyro`] with checked steps (uniform or per sample; lengths checked by the caller).
pub(crate) fn integrate_rates(
    omega: &[Vec3],
    steps: RateSteps<'_>,
    initial: Quat,
    frame: Frame,
    out: &mut [Quat],
) -> Result<()> {
    check_quat("initial", 0, initial)?;
    match frame {
        Frame::Body => integrate_rates_lanes::<false>(omega, steps, widen_quat(initial), out),
        Frame::World => integrate_rates_lanes::<true>(omega, steps, widen_quat(initial), out),
    }
}

fn integrate_rates_lanes<const WORLD: bool>(
    omega: &[Vec3],
    steps: RateSteps<'_>,
    initial: DQuat,
    out: &mut [Quat],
) -> Result<()> {
    let carries = rate_carries::<WORLD>(omega, steps, initial)?;
    out.par_chunks_mut(SCAN_BLOCK)
        .enumerate()
        .zip(carries.par_chunks(SCAN_LANES))
        .for_each(|((b, o), carry)| {
            let start = b * SCAN_BLOCK;
            sweep_block::<WORLD>(
                o.len(),
                carry,
                |i| rate_increment(omega[start + i], steps.at(start + i)),
                |i, q| o[i] = narrow_quat(q),
            )
        });
    Ok(())
}

/// The lane carries of a scan over rates (pass 1 of [`integrate_rates`]), for callers that
/// sweep the blocks themselves with [`sweep_rates_block`].
pub(crate) fn rate_carries<const WORLD: bool>(
    omega: &[Vec3],
    steps: RateSteps<'_>,
    initial: DQuat,
) -> Result<Vec<DQuat>> {
    lane_carries::<WORLD>(
        omega.len(),
        &|k| rate_increment(omega[k], steps.at(k)),
        |k| check_rate(omega, k, steps.at(k)),
        initial,
    )
}

/// Pass 2 of a scan over rates for block `b`: every orientation of the block, in f64, handed to
/// `emit` with its row in the block.
pub(crate) fn sweep_rates_block<const WORLD: bool>(
    omega: &[Vec3],
    steps: RateSteps<'_>,
    b: usize,
    carry: &[DQuat],
    emit: impl FnMut(usize, DQuat),
) {
    let start = b * SCAN_BLOCK;
    let len = SCAN_BLOCK.min(omega.len() - start);
    sweep_block::<WORLD>(
        len,
        carry,
        |i| rate_increment(omega[start + i], steps.at(start + i)),
        emit,
    )
}
