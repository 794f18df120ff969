//! The IMU pipeline, written once for both precisions: loaded as `imu::f32::pipeline` and
//! `imu::f64::pipeline`, each with its precision's `Quat`, `Vec3`, `Real`, engine `cpu` and the
//! conversions to and from f64 (the sums are accumulated in f64 in both).

use glam::DVec3;
use rayon::prelude::*;

use super::{Quat, Real, Vec3, cpu, narrow, narrow_quat, widen};
use crate::convention::Frame;
use crate::error::{Error, Result, check_len};
use crate::imu::{ImuConfig, ImuTrack, Orientation, Recording, check_config, check_steps};

/// Rows per block of the fused trapezoid integration (fixed: results do not depend on threads).
const SUM_BLOCK: usize = 1 << 14;

/// Subtracts gravity from the earth-frame acceleration and integrates it twice by the trapezoid
/// rule, in two parallel passes with f64 accumulation: pass 1 subtracts g and reduces each block
/// to the sums the carries need; the carries are chained in order; pass 2 sweeps v and p.
///
/// With `v_k = V + L_k` inside a block (V the velocity before it, L the block's own running sum
/// of terms), the block adds `m·V·dt + Σ (L_{k−1} + L_k)·dt/2` to the position (m terms): so
/// both carries follow from per-block sums alone.
///
/// `step(k)` is the step from sample k−1 to k: `cfg.dt` on the uniform path (`uniform` set, so
/// that a block spans `m·dt` exactly as before), or the sample's own step.
fn remove_gravity_and_integrate<F: Fn(usize) -> f64 + Sync>(
    a: &mut [Vec3],
    g: Vec3,
    cfg: &ImuConfig,
    (step, uniform): (F, Option<f64>),
    velocity: &mut [Vec3],
    position: &mut [Vec3],
) {
    let n = a.len();
    a.par_chunks_mut(SUM_BLOCK)
        .for_each(|block| block.iter_mut().for_each(|x| *x -= g));
    let a = &*a;
    // Pass 1: per block, Σ term (velocity increase), Σ (L_{k−1} + L_k)·dt_k/2, the term count
    // and the time the terms span.
    let sums: Vec<(DVec3, DVec3, f64)> = (0..n.div_ceil(SUM_BLOCK))
        .into_par_iter()
        .map(|b| {
            let (mut l, mut sl, mut m, mut w) = (DVec3::ZERO, DVec3::ZERO, 0.0, 0.0);
            for k in (b * SUM_BLOCK).max(1)..((b + 1) * SUM_BLOCK).min(n) {
                let (dt, half) = (step(k), 0.5 * step(k));
                let next = l + (widen(a[k - 1]) + widen(a[k])) * half;
                sl += (l + next) * half;
                l = next;
                m += 1.0;
                w += dt;
            }
            (l, sl, uniform.map_or(w, |dt| m * dt))
        })
        .collect();
    // The carries: velocity and position before each block.
    let (mut v, mut p) = (cfg.v0, cfg.p0);
    let carries: Vec<(DVec3, DVec3)> = sums
        .iter()
        .map(|(sa, sl, span)| {
            let c = (v, p);
            p += v * *span + *sl;
            v += *sa;
            c
        })
        .collect();
    // Pass 2: every v and p from its block's carry.
    velocity
        .par_chunks_mut(SUM_BLOCK)
        .zip(position.par_chunks_mut(SUM_BLOCK))
        .zip(carries)
        .enumerate()
        .for_each(|(b, ((vo, po), (mut v, mut p)))| {
            for (i, (vo, po)) in vo.iter_mut().zip(po.iter_mut()).enumerate() {
                let k = b * SUM_BLOCK + i;
                if k > 0 {
                    let half = 0.5 * step(k);
                    let next = v + (widen(a[k - 1]) + widen(a[k])) * half;
                    p += (v + next) * half;
                    v = next;
                }
                *vo = narrow(v);
                *po = narrow(p);
            }
        });
}

/// The pipeline in this precision (the [module docs](crate::imu) give the equations): the
/// parallel gyro scan, the parallel rotation, then gravity removal and both trapezoid sums fused
/// into two parallel passes accumulated in f64.
///
/// # Errors
/// Mismatched lengths (gyro or given orientation, accelerometer, magnetometer); a non-finite
/// sample; a zero-norm given orientation; a bad `dt`, gravity, v0 or p0.
pub fn process(
    orientation: Orientation<'_, Quat>,
    gyro: &[Vec3],
    accel: &[Vec3],
    mag: Option<&[Vec3]>,
    cfg: &ImuConfig,
) -> Result<ImuTrack<Quat, Vec3>> {
    let mut track = ImuTrack::default();
    process_into(orientation, gyro, accel, mag, cfg, &mut track)?;
    Ok(track)
}

/// [`process`] into `track`, whose buffers are resized and reused (no new memory for calls of
/// the same size: the chunks of a stream, recordings one after another). The orientation is
/// integrated in place in `track.orientation`. After an error `track` holds no meaningful data.
///
/// # Errors
/// As [`process`].
pub fn process_into(
    orientation: Orientation<'_, Quat>,
    gyro: &[Vec3],
    accel: &[Vec3],
    mag: Option<&[Vec3]>,
    cfg: &ImuConfig,
    track: &mut ImuTrack<Quat, Vec3>,
) -> Result<()> {
    run(orientation, gyro, accel, mag, cfg, None, track)
}

/// [`process`] with each sample's own time step (timestamps not evenly spaced): `steps[k]` =
/// t_k − t_{k−1} for k ≥ 1 and `steps[0]` = t_1 − t_0, in seconds; `cfg.dt` is not used.
///
/// # Errors
/// As [`process`]; `steps` of another length than `accel`, or a step not finite and above 0.
pub fn process_steps(
    orientation: Orientation<'_, Quat>,
    gyro: &[Vec3],
    accel: &[Vec3],
    mag: Option<&[Vec3]>,
    cfg: &ImuConfig,
    steps: &[f64],
) -> Result<ImuTrack<Quat, Vec3>> {
    let mut track = ImuTrack::default();
    process_steps_into(orientation, gyro, accel, mag, cfg, steps, &mut track)?;
    Ok(track)
}

/// [`process_steps`] into `track`, its buffers reused as [`process_into`] reuses them.
///
/// # Errors
/// As [`process_steps`].
pub fn process_steps_into(
    orientation: Orientation<'_, Quat>,
    gyro: &[Vec3],
    accel: &[Vec3],
    mag: Option<&[Vec3]>,
    cfg: &ImuConfig,
    steps: &[f64],
    track: &mut ImuTrack<Quat, Vec3>,
) -> Result<()> {
    run(orientation, gyro, accel, mag, cfg, Some(steps), track)
}

/// The pipeline, with `cfg.dt` for every sample (`steps` None) or each sample's own step.
fn run(
    orientation: Orientation<'_, Quat>,
    gyro: &[Vec3],
    accel: &[Vec3],
    mag: Option<&[Vec3]>,
    cfg: &ImuConfig,
    steps: Option<&[f64]>,
    track: &mut ImuTrack<Quat, Vec3>,
) -> Result<()> {
    check_config(cfg)?;
    let n = accel.len();
    match orientation {
        Orientation::Gyro => check_len("gyro", gyro.len(), "accel", n)?,
        Orientation::Given(given) => check_len("orientation", given.len(), "accel", n)?,
    }
    if let Some(m) = mag {
        check_len("mag", m.len(), "accel", n)?;
    }
    if let Some(s) = steps {
        check_steps(s, n)?;
    }
    let q = &mut track.orientation;
    q.resize(n, Quat::IDENTITY);
    track.accel.resize(n, Vec3::ZERO);
    match (orientation, steps) {
        (Orientation::Gyro, None) => {
            cpu::gyro_to_delta(gyro, cfg.dt as Real, q)?;
            cpu::prefix_product_in_place(q, narrow_quat(cfg.initial), Frame::Body)?;
        }
        (Orientation::Gyro, Some(s)) => {
            // ω_k·dt_k in the accel buffer (filled below), then the exponential map with a unit
            // step: the same rounding as `gyro_to_delta(ω, dt)` when every dt_k is dt.
            scale_rates(gyro, s, &mut track.accel);
            cpu::gyro_to_delta(&track.accel, 1.0, q)?;
            cpu::prefix_product_in_place(q, narrow_quat(cfg.initial), Frame::Body)?;
        }
        (Orientation::Given(given), _) => {
            cpu::normalize(given, q)?;
        }
    }
    cpu::to_fixed_basis(&track.orientation, accel, &mut track.accel)
        .map_err(|e| e.rename_field("vectors", "accel"))?;
    let g = narrow(cfg.frame.gravity_reading(cfg.gravity));
    track.velocity.resize(n, Vec3::ZERO);
    track.position.resize(n, Vec3::ZERO);
    let (a, v, p) = (&mut track.accel, &mut track.velocity, &mut track.position);
    match steps {
        None => {
            let dt = cfg.dt;
            remove_gravity_and_integrate(a, g, cfg, (|_| dt, Some(dt)), v, p);
        }
        Some(s) => remove_gravity_and_integrate(a, g, cfg, (|k| s[k], None), v, p),
    }
    match mag {
        Some(m) => {
            let out = track.mag.get_or_insert_with(Vec::new);
            out.resize(n, Vec3::ZERO);
            cpu::to_fixed_basis(&track.orientation, m, out)
                .map_err(|e| e.rename_field("vectors", "mag"))?;
        }
        None => track.mag = None,
    }
    Ok(())
}

/// `out[k] = ω_k·dt_k` (rotation vectors), in parallel.
pub(crate) fn scale_rates(gyro: &[Vec3], steps: &[f64], out: &mut [Vec3]) {
    out.par_iter_mut()
        .zip(gyro.par_iter().zip(steps.par_iter()))
        .for_each(|(o, (w, &dt))| *o = *w * (dt as Real));
}

/// Runs [`process`] on many independent recordings (of any lengths), in parallel across them:
/// [`process_steps`] for a recording with its own time steps ([`Recording::steps`]).
///
/// # Errors
/// The first failing recording's error, as [`Error::InRecording`] naming its index.
pub fn process_many(recordings: &[Recording<'_, Quat, Vec3>]) -> Result<Vec<ImuTrack<Quat, Vec3>>> {
    recordings
        .par_iter()
        .enumerate()
        .map(|(i, r)| {
            match r.steps {
                None => process(r.orientation, r.gyro, r.accel, r.mag, &r.config),
                Some(s) => process_steps(r.orientation, r.gyro, r.accel, r.mag, &r.config, s),
            }
            .map_err(|e| Error::in_recording(i, e))
        })
        .collect()
}

/// Integrates rates (rad/s) with each sample's own step (seconds) into orientations from
/// `initial`, in place in `out`: `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)` (body) or `exp(ω_k·dt_k) ⊗ q_{k−1}`
/// (world).
///
/// # Errors
/// Mismatched lengths; a step that is not finite and above 0, or a rate that is not finite,
/// named by row; a zero-norm `initial`.
pub fn integrate_steps(
    omega: &[Vec3],
    steps: &[f64],
    initial: Quat,
    frame: Frame,
    out: &mut [Quat],
) -> Result<()> {
    crate::imu::check_steps_at(steps, "omega", omega.len(), 0)?;
    let mut scaled = vec![Vec3::ZERO; omega.len()];
    scale_rates(omega, steps, &mut scaled);
    cpu::gyro_to_delta(&scaled, 1.0, out)?;
    cpu::prefix_product_in_place(out, initial, frame)
}
