//! The IMU pipeline, written once for both precisions: loaded as `imu::f32::pipeline` and
//! `imu::f64::pipeline`, each with its precision's `Quat`, `Vec3`, `Real`, engine `cpu` and the
//! conversions to and from f64.
//!
//! Everything that accumulates is f64 in both: the gyro scan's lanes, carries and increments,
//! the earth-frame rotation of the accelerometer and the removal of gravity (from the f64
//! orientation, before anything is rounded), and both trapezoid sums. So the f32 pipeline's
//! error is that of its f32 inputs (docs/accuracy.md): f32 in, f32 out.

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use super::{Quat, Vec3, cpu, narrow, narrow_quat, widen, widen_quat};
use crate::convention::Frame;
use crate::error::{Error, Result, check_len};
use crate::imu::{ImuConfig, ImuTrack, Orientation, Recording, check_config, check_steps};

/// Rows per block of the fused trapezoid integration (fixed: results do not depend on threads).
const SUM_BLOCK: usize = 1 << 14;

/// Where the pipeline's f64 orientations come from, block by block of the gyro scan.
trait Orientations: Sync {
    /// Every orientation of block `b`, handed to `emit` with its row in the block.
    fn block(&self, b: usize, emit: impl FnMut(usize, DQuat));
}

/// Integrated from the gyro: the lane scan's pass 2, from the carries of pass 1.
struct GyroScan<'a> {
    gyro: &'a [Vec3],
    steps: cpu::RateSteps<'a>,
    carries: Vec<DQuat>,
}

impl Orientations for GyroScan<'_> {
    fn block(&self, b: usize, emit: impl FnMut(usize, DQuat)) {
        let carry = &self.carries[b * cpu::scan_lanes()..];
        let carry = &carry[..cpu::scan_lanes().min(carry.len())];
        cpu::sweep_rates_block::<false>(self.gyro, self.steps, b, carry, emit);
    }
}

/// Given per sample (already checked), normalized in f64.
struct Given<'a>(&'a [Quat]);

impl Orientations for Given<'_> {
    fn block(&self, b: usize, mut emit: impl FnMut(usize, DQuat)) {
        let start = b * cpu::scan_block();
        let end = (start + cpu::scan_block()).min(self.0.len());
        for (i, q) in self.0[start..end].iter().enumerate() {
            emit(i, widen_quat(*q).normalize());
        }
    }
}

/// Block by block, the orientation (rounded into `q`, unless `q` already holds it) and the
/// earth-frame linear acceleration `a_k = q_k ⊗ f_k ⊗ q_k* − g`, rotated and reduced by g in f64
/// from the f64 orientation, rounded once.
///
/// # Errors
/// A non-finite accelerometer sample (or one whose rotation overflows), named by row.
fn earth_frame(
    source: &impl Orientations,
    accel: &[Vec3],
    g: DVec3,
    write_q: bool,
    q: &mut [Quat],
    a: &mut [Vec3],
) -> Result<()> {
    let block = cpu::scan_block();
    let fine = q
        .par_chunks_mut(block)
        .zip(a.par_chunks_mut(block))
        .enumerate()
        .map(|(b, (q, a))| {
            let f = &accel[b * block..b * block + a.len()];
            let mut ok = true;
            source.block(b, |i, r| {
                if write_q {
                    q[i] = narrow_quat(r);
                }
                let x = r * widen(f[i]) - g;
                ok &= x.is_finite();
                a[i] = narrow(x);
            });
            ok
        })
        .reduce(|| true, |x, y| x & y);
    if fine {
        return Ok(());
    }
    let row = (0..a.len())
        .find(|&k| !accel[k].is_finite() || !a[k].is_finite())
        .unwrap_or(0);
    Err(Error::NonFinite {
        field: "accel",
        row,
    })
}

/// Integrates the earth-frame linear acceleration (gravity removed) twice by the trapezoid rule,
/// in two parallel passes with f64 accumulation: pass 1 reduces each block to the sums the
/// carries need; the carries are chained in order; pass 2 sweeps v and p.
///
/// With `v_k = V + L_k` inside a block (V the velocity before it, L the block's own running sum
/// of terms), the block adds `m·V·dt + Σ (L_{k−1} + L_k)·dt/2` to the position (m terms): so
/// both carries follow from per-block sums alone.
///
/// `step(k)` is the step from sample k−1 to k: `cfg.dt` on the uniform path (`uniform` set, so
/// that a block spans `m·dt` exactly as before), or the sample's own step.
fn integrate_twice<F: Fn(usize) -> f64 + Sync>(
    a: &[Vec3],
    cfg: &ImuConfig,
    (step, uniform): (F, Option<f64>),
    velocity: &mut [Vec3],
    position: &mut [Vec3],
) {
    let n = a.len();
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
    track.orientation.resize(n, Quat::IDENTITY);
    track.accel.resize(n, Vec3::ZERO);
    let g = cfg.frame.gravity_reading(cfg.gravity);
    let (q, a) = (&mut track.orientation, &mut track.accel);
    match orientation {
        Orientation::Gyro => {
            let steps = steps.map_or(cpu::RateSteps::Uniform(cfg.dt), cpu::RateSteps::PerSample);
            let carries = cpu::rate_carries::<false>(gyro, steps, cfg.initial)?;
            let scan = GyroScan {
                gyro,
                steps,
                carries,
            };
            earth_frame(&scan, accel, g, true, q, a)?;
        }
        Orientation::Given(given) => {
            cpu::normalize(given, q)?;
            earth_frame(&Given(given), accel, g, false, q, a)?;
        }
    }
    track.velocity.resize(n, Vec3::ZERO);
    track.position.resize(n, Vec3::ZERO);
    let (a, v, p) = (&track.accel, &mut track.velocity, &mut track.position);
    match steps {
        None => {
            let dt = cfg.dt;
            integrate_twice(a, cfg, (|_| dt, Some(dt)), v, p);
        }
        Some(s) => integrate_twice(a, cfg, (|k| s[k], None), v, p),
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
    check_len("gyro", omega.len(), "out", out.len())?;
    cpu::integrate_rates(omega, cpu::RateSteps::PerSample(steps), initial, frame, out)
}
