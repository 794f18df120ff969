//! IMU reprocessing (seed §4): every sample brought from the sensor frame B_R into the earth
//! frame B (seed eq. 32 with eq. 23) before the acceleration is integrated twice — integrating in
//! the sensor frame is "a small catastrophe".
//!
//! For sample k: the orientation q_k (given, or integrated from the gyro: `q_k = q_{k−1} ⊗ dq_k`),
//! the earth-frame linear acceleration `a_k = q_k ⊗ f_k ⊗ q_k* − g` (f_k the accelerometer's
//! specific force, g what a level stationary accelerometer reads: +g on z in the z-up frames ENU
//! and NWU, −g on z in NED), then velocity and position by the trapezoid rule from v0 and p0 at
//! sample 0: `v_k = v_{k−1} + dt/2·(a_{k−1} + a_k)`, `p_k = p_{k−1} + dt/2·(v_{k−1} + v_k)`; and
//! the earth-frame magnetic field `q_k ⊗ m_k ⊗ q_k*` when a magnetometer is given.
//!
//! Two paths with the same contract: [`process_f64`], the sequential f64 reference, and
//! [`process`], the fast f32 path (parallel scan and rotation, sums accumulated in f64 so that
//! position stays accurate over millions of samples).

use glam::{DQuat, DVec3, Quat, Vec3};
use rayon::prelude::*;

use crate::convention::Frame;
use crate::cpu::{f32 as c32, f64 as c64};
use crate::error::{Error, Result, check_len};

/// The earth frame the results are expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EarthFrame {
    /// East, north, up (z up: a level stationary accelerometer reads +g on z). The default.
    #[default]
    Enu,
    /// North, west, up (z up).
    Nwu,
    /// North, east, down (z down: a level stationary accelerometer reads −g on z).
    Ned,
}

impl EarthFrame {
    /// What a level, stationary accelerometer reads in this frame, for gravity `g` (m/s²).
    pub fn gravity_reading(self, g: f64) -> DVec3 {
        match self {
            EarthFrame::Enu | EarthFrame::Nwu => DVec3::new(0.0, 0.0, g),
            EarthFrame::Ned => DVec3::new(0.0, 0.0, -g),
        }
    }
}

/// Where the orientation of each sample comes from.
#[derive(Clone, Copy, Debug)]
pub enum Orientation<'a, Q> {
    /// Integrated from the gyroscope (rad/s, sensor frame) from the initial orientation.
    Gyro,
    /// Given per sample (sensor → earth).
    Given(&'a [Q]),
}

/// The settings of one recording.
#[derive(Clone, Copy, Debug)]
pub struct ImuConfig {
    /// Sample period, seconds.
    pub dt: f64,
    /// Orientation before sample 0, `q_{−1}` (x, y, z, w), for gyro integration.
    pub initial: DQuat,
    /// Velocity at sample 0 (earth frame, m/s).
    pub v0: DVec3,
    /// Position at sample 0 (earth frame, m).
    pub p0: DVec3,
    /// Gravity, m/s² (9.80665 by default).
    pub gravity: f64,
    /// The earth frame.
    pub frame: EarthFrame,
}

impl Default for ImuConfig {
    fn default() -> Self {
        ImuConfig {
            dt: 0.01,
            initial: DQuat::IDENTITY,
            v0: DVec3::ZERO,
            p0: DVec3::ZERO,
            gravity: 9.80665,
            frame: EarthFrame::Enu,
        }
    }
}

/// One recording's results, one row per sample.
#[derive(Clone, Debug, Default)]
pub struct ImuTrack<Q, V> {
    /// Orientation after each sample (sensor → earth).
    pub orientation: Vec<Q>,
    /// Earth-frame linear acceleration, gravity removed.
    pub accel: Vec<V>,
    /// Earth-frame velocity.
    pub velocity: Vec<V>,
    /// Earth-frame position.
    pub position: Vec<V>,
    /// Earth-frame magnetic field, when a magnetometer was given.
    pub mag: Option<Vec<V>>,
}

fn check_config(cfg: &ImuConfig) -> Result<()> {
    if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
        return Err(Error::InvalidParameter {
            name: "dt",
            reason: format!("{} is not a finite number above 0", cfg.dt),
        });
    }
    if !cfg.gravity.is_finite() || !cfg.v0.is_finite() || !cfg.p0.is_finite() {
        return Err(Error::InvalidParameter {
            name: "gravity, v0 or p0",
            reason: "must be finite".into(),
        });
    }
    Ok(())
}

/// The sequential f64 reference of the pipeline (module docs give the equations).
///
/// # Errors
/// Mismatched lengths (gyro or given orientation, accelerometer, magnetometer); a non-finite
/// sample; a zero-norm given orientation; a bad `dt`, gravity, v0 or p0.
pub fn process_f64(
    orientation: Orientation<'_, DQuat>,
    gyro: &[DVec3],
    accel: &[DVec3],
    mag: Option<&[DVec3]>,
    cfg: &ImuConfig,
) -> Result<ImuTrack<DQuat, DVec3>> {
    check_config(cfg)?;
    let n = accel.len();
    let mut q = vec![DQuat::IDENTITY; n];
    match orientation {
        Orientation::Gyro => {
            check_len("gyro", gyro.len(), "accel", n)?;
            let mut dq = vec![DQuat::IDENTITY; n];
            c64::gyro_to_delta(gyro, cfg.dt, &mut dq)?;
            c64::prefix_product_sequential(&dq, cfg.initial, Frame::Body, &mut q)?;
        }
        Orientation::Given(given) => {
            check_len("orientation", given.len(), "accel", n)?;
            c64::normalize(given, &mut q)?;
        }
    }
    let mut a = vec![DVec3::ZERO; n];
    c64::to_fixed_basis(&q, accel, &mut a).map_err(|e| rename(e, "vectors", "accel"))?;
    let g = cfg.frame.gravity_reading(cfg.gravity);
    for x in &mut a {
        *x -= g;
    }
    let (mut v, mut p) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n]);
    let half = 0.5 * cfg.dt;
    for k in 0..n {
        if k == 0 {
            v[0] = cfg.v0;
            p[0] = cfg.p0;
        } else {
            v[k] = v[k - 1] + (a[k - 1] + a[k]) * half;
            p[k] = p[k - 1] + (v[k - 1] + v[k]) * half;
        }
    }
    let mag = match mag {
        Some(m) => {
            check_len("mag", m.len(), "accel", n)?;
            let mut out = vec![DVec3::ZERO; n];
            c64::to_fixed_basis(&q, m, &mut out).map_err(|e| rename(e, "vectors", "mag"))?;
            Some(out)
        }
        None => None,
    };
    Ok(ImuTrack {
        orientation: q,
        accel: a,
        velocity: v,
        position: p,
        mag,
    })
}

/// Names the input a generic batch error is about.
fn rename(e: Error, from: &'static str, to: &'static str) -> Error {
    match e {
        Error::NonFinite { field, row } if field == from => Error::NonFinite { field: to, row },
        e => e,
    }
}

/// Rows per block of the fused trapezoid integration (fixed: results do not depend on threads).
const SUM_BLOCK: usize = 1 << 14;

/// Subtracts gravity from the earth-frame acceleration and integrates it twice by the trapezoid
/// rule, in two parallel passes with f64 accumulation: pass 1 subtracts g and reduces each block
/// to the sums the carries need; the carries are chained in order; pass 2 sweeps v and p.
///
/// With `v_k = V + L_k` inside a block (V the velocity before it, L the block's own running sum
/// of terms), the block adds `m·V·dt + Σ (L_{k−1} + L_k)·dt/2` to the position (m terms): so
/// both carries follow from per-block sums alone.
fn remove_gravity_and_integrate(
    a: &mut [Vec3],
    g: Vec3,
    cfg: &ImuConfig,
    velocity: &mut [Vec3],
    position: &mut [Vec3],
) {
    let n = a.len();
    let half = 0.5 * cfg.dt;
    a.par_chunks_mut(SUM_BLOCK)
        .for_each(|block| block.iter_mut().for_each(|x| *x -= g));
    let a = &*a;
    // Pass 1: per block, Σ term (velocity increase), Σ (L_{k−1} + L_k)·dt/2, and the term count.
    let sums: Vec<(DVec3, DVec3, f64)> = (0..n.div_ceil(SUM_BLOCK))
        .into_par_iter()
        .map(|b| {
            let (mut l, mut sl, mut m) = (DVec3::ZERO, DVec3::ZERO, 0.0);
            for k in (b * SUM_BLOCK).max(1)..((b + 1) * SUM_BLOCK).min(n) {
                let next = l + (a[k - 1].as_dvec3() + a[k].as_dvec3()) * half;
                sl += (l + next) * half;
                l = next;
                m += 1.0;
            }
            (l, sl, m)
        })
        .collect();
    // The carries: velocity and position before each block.
    let (mut v, mut p) = (cfg.v0, cfg.p0);
    let carries: Vec<(DVec3, DVec3)> = sums
        .iter()
        .map(|(sa, sl, m)| {
            let c = (v, p);
            p += v * (m * cfg.dt) + *sl;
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
                    let next = v + (a[k - 1].as_dvec3() + a[k].as_dvec3()) * half;
                    p += (v + next) * half;
                    v = next;
                }
                *vo = v.as_vec3();
                *po = p.as_vec3();
            }
        });
}

/// The fast f32 pipeline: the parallel gyro scan, the parallel rotation, then gravity removal and
/// both trapezoid sums fused into two parallel passes accumulated in f64. The same contract as
/// [`process_f64`].
///
/// # Errors
/// As [`process_f64`].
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
/// As [`process_f64`].
pub fn process_into(
    orientation: Orientation<'_, Quat>,
    gyro: &[Vec3],
    accel: &[Vec3],
    mag: Option<&[Vec3]>,
    cfg: &ImuConfig,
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
    let q = &mut track.orientation;
    q.resize(n, Quat::IDENTITY);
    match orientation {
        Orientation::Gyro => {
            c32::gyro_to_delta(gyro, cfg.dt as f32, q)?;
            c32::prefix_product_in_place(q, cfg.initial.as_quat(), Frame::Body)?;
        }
        Orientation::Given(given) => {
            c32::normalize(given, q)?;
        }
    }
    track.accel.resize(n, Vec3::ZERO);
    c32::to_fixed_basis(&track.orientation, accel, &mut track.accel)
        .map_err(|e| rename(e, "vectors", "accel"))?;
    let g = cfg.frame.gravity_reading(cfg.gravity).as_vec3();
    track.velocity.resize(n, Vec3::ZERO);
    track.position.resize(n, Vec3::ZERO);
    remove_gravity_and_integrate(
        &mut track.accel,
        g,
        cfg,
        &mut track.velocity,
        &mut track.position,
    );
    match mag {
        Some(m) => {
            let out = track.mag.get_or_insert_with(Vec::new);
            out.resize(n, Vec3::ZERO);
            c32::to_fixed_basis(&track.orientation, m, out)
                .map_err(|e| rename(e, "vectors", "mag"))?;
        }
        None => track.mag = None,
    }
    Ok(())
}

/// One recording's inputs, for [`process_many`] and [`crate::gpu::Gpu::imu_many`].
#[derive(Clone, Copy, Debug)]
pub struct Recording<'a> {
    /// Where the orientation comes from.
    pub orientation: Orientation<'a, Quat>,
    /// Angular rates (rad/s, sensor frame); empty with a given orientation.
    pub gyro: &'a [Vec3],
    /// Accelerometer specific force (m/s², sensor frame).
    pub accel: &'a [Vec3],
    /// Magnetometer, if any (sensor frame).
    pub mag: Option<&'a [Vec3]>,
    /// The recording's settings.
    pub config: ImuConfig,
}

/// Runs [`process`] on many independent recordings (of any lengths), in parallel across them.
///
/// # Errors
/// The first failing recording's error, as [`Error::InRecording`] naming its index.
pub fn process_many(recordings: &[Recording<'_>]) -> Result<Vec<ImuTrack<Quat, Vec3>>> {
    recordings
        .par_iter()
        .enumerate()
        .map(|(i, r)| {
            process(r.orientation, r.gyro, r.accel, r.mag, &r.config)
                .map_err(|e| Error::in_recording(i, e))
        })
        .collect()
}
