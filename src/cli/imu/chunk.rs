//! One chunk through the IMU pipeline: the time step of a `t` column, the orientation filter,
//! the track in the run's precision, and what is carried to the next chunk.

use std::path::Path;

use anyhow::{Result, bail};
use glam::{DQuat, DVec3};

use crate::cli::Precision;
use crate::cli::context::Context;
use quatflux::filter::FilterConfig;
use quatflux::imu::{ImuConfig, ImuTrack};

/// Where a library error of this chunk is in the files.
pub type Locate<'a> = &'a dyn Fn(quatflux::Error) -> anyhow::Error;

/// The last sample of a chunk, prepended to the next chunk so that the trapezoid sums and the
/// orientation continue across it exactly as they would within one chunk.
pub struct ImuCarry {
    /// Its raw inputs (one row per input, as read).
    pub rows: Vec<Vec<f64>>,
    /// The orientation before it (x, y, z, w), for the gyro integration of the overlap.
    pub q_before: [f64; 4],
    /// Its orientation (x, y, z, w), the overlap's given orientation under a filter.
    pub q: [f64; 4],
    /// Its velocity and position.
    pub v: [f64; 3],
    pub p: [f64; 3],
}

/// The running states of the orientation filter across chunks, in the precision of the run.
pub enum Filtering {
    F64(quatflux::filter::FilterState<DQuat, DVec3>),
    F32(quatflux::filter::FilterState<glam::Quat, glam::Vec3>),
}

/// A track as rows of f64: q (x, y, z, w), a, v, p, then m (zero without a magnetometer).
pub fn track_rows<Q: Copy, V: Copy>(
    t: &quatflux::imu::ImuTrack<Q, V>,
    q: impl Fn(Q) -> [f64; 4],
    v: impl Fn(V) -> [f64; 3],
) -> Vec<[f64; 17]> {
    (0..t.orientation.len())
        .map(|k| {
            let mut r = [0.0; 17];
            r[..4].copy_from_slice(&q(t.orientation[k]));
            r[4..7].copy_from_slice(&v(t.accel[k]));
            r[7..10].copy_from_slice(&v(t.velocity[k]));
            r[10..13].copy_from_slice(&v(t.position[k]));
            if let Some(m) = &t.mag {
                r[13..16].copy_from_slice(&v(m[k]));
            }
            r
        })
        .collect()
}

/// The time step of a log's `t` column: the mean step of the first chunk, every later step
/// checked against it (unless `--dt` gave the step).
pub struct TimeStep {
    given: bool,
    step: Option<f64>,
    last: Option<f64>,
}

impl TimeStep {
    /// Starts from `--dt`, if given.
    pub fn new(dt: Option<f64>) -> TimeStep {
        TimeStep {
            given: dt.is_some(),
            step: dt,
            last: None,
        }
    }

    /// The step, once known.
    pub fn step(&self) -> Option<f64> {
        self.step
    }

    /// Reads one chunk's times (`start`: the file row of the first), refusing an uneven step.
    pub fn observe(&mut self, t: &[f64], path: &Path, start: u64) -> Result<()> {
        let n = t.len();
        if self.step.is_none() && n >= 2 {
            self.step = Some((t[n - 1] - t[0]) / (n - 1) as f64);
        }
        if !self.given
            && let Some(step) = self.step
        {
            let mut prev = self.last;
            for (k, &tk) in t.iter().enumerate() {
                if let Some(tp) = prev {
                    let d = tk - tp;
                    if !step.is_finite() || step <= 0.0 || !(d - step).abs().le(&(0.01 * step)) {
                        bail!(
                            "{}: line {}: the time step {d} differs from the first steps' mean {step} by more than 1%; the pipeline needs a constant rate (give --dt to use one anyway)",
                            path.display(),
                            start + k as u64 + 2
                        );
                    }
                }
                prev = Some(tk);
            }
        }
        self.last = t.last().copied();
        Ok(())
    }
}

/// The filtered orientations (x, y, z, w) of a chunk's new samples, the filter's state carried
/// in `state`: on the GPU when the f32 engine has one.
pub fn filter_chunk(
    ctx: &Context,
    state: &mut Filtering,
    cfg: &FilterConfig,
    gyro: &[DVec3],
    accel: &[DVec3],
    mag: Option<&[DVec3]>,
    locate: Locate,
) -> Result<Vec<[f64; 4]>> {
    let n = accel.len();
    let offsets = [0, n];
    Ok(match state {
        Filtering::F64(s) => {
            let batch = quatflux::filter::Batch {
                offsets: &offsets,
                gyro,
                accel,
                mag,
            };
            let mut out = vec![DQuat::IDENTITY; n];
            quatflux::filter::f64::run(cfg, &batch, std::slice::from_mut(s), &mut out)
                .map_err(locate)?;
            out.iter().map(|q| q.to_array()).collect()
        }
        Filtering::F32(s) => {
            let v32 = |v: &[DVec3]| v.iter().map(|x| x.as_vec3()).collect::<Vec<_>>();
            let (g, acc, mg) = (v32(gyro), v32(accel), mag.map(v32));
            let batch = quatflux::filter::Batch {
                offsets: &offsets,
                gyro: &g,
                accel: &acc,
                mag: mg.as_deref(),
            };
            let mut out = vec![glam::Quat::IDENTITY; n];
            let states = std::slice::from_mut(s);
            match ctx.engine()?.gpu() {
                Some(gpu) => gpu.filter(cfg, &batch, states, &mut out),
                None => quatflux::filter::f32::run(cfg, &batch, states, &mut out),
            }
            .map_err(locate)?;
            out.iter().map(|q| q.to_array().map(|x| x as f64)).collect()
        }
    })
}

/// One chunk's samples, the carried overlap first, as rows of f64.
pub struct Samples {
    pub gyro: Option<Vec<Vec<f64>>>,
    pub accel: Vec<Vec<f64>>,
    pub mag: Option<Vec<Vec<f64>>>,
    /// The given or filtered orientations (x, y, z, w); `None`: integrate the gyro.
    pub quats: Option<Vec<Vec<f64>>>,
}

/// The track of one chunk as rows of f64 (see [`track_rows`]), in the run's precision; in f32 on
/// the GPU when the engine has one, else on the CPU into `cpu_track`'s reused buffers.
pub fn chunk_track(
    ctx: &Context,
    p: Precision,
    samples: &Samples,
    cfg: &ImuConfig,
    cpu_track: &mut ImuTrack<glam::Quat, glam::Vec3>,
    locate: Locate,
) -> Result<Vec<[f64; 17]>> {
    Ok(match p {
        Precision::F64 => {
            let v3 = |v: &Vec<Vec<f64>>| {
                v.iter()
                    .map(|r| DVec3::new(r[0], r[1], r[2]))
                    .collect::<Vec<_>>()
            };
            let q: Option<Vec<DQuat>> = samples.quats.as_ref().map(|q| {
                q.iter()
                    .map(|r| DQuat::from_xyzw(r[0], r[1], r[2], r[3]))
                    .collect()
            });
            let orientation = match &q {
                Some(q) => quatflux::imu::Orientation::Given(&q[..]),
                None => quatflux::imu::Orientation::Gyro,
            };
            let g = if samples.quats.is_some() {
                Vec::new()
            } else {
                samples.gyro.as_ref().map(v3).unwrap_or_default()
            };
            let mg = samples.mag.as_ref().map(v3);
            let t = quatflux::imu::process_f64(
                orientation,
                &g,
                &v3(&samples.accel),
                mg.as_deref(),
                cfg,
            )
            .map_err(locate)?;
            track_rows(&t, |q: DQuat| q.to_array(), |v: DVec3| v.to_array())
        }
        Precision::F32 => {
            let v3 = |v: &Vec<Vec<f64>>| {
                v.iter()
                    .map(|r| glam::Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32))
                    .collect::<Vec<_>>()
            };
            let q: Option<Vec<glam::Quat>> = samples.quats.as_ref().map(|q| {
                q.iter()
                    .map(|r| {
                        glam::Quat::from_xyzw(r[0] as f32, r[1] as f32, r[2] as f32, r[3] as f32)
                    })
                    .collect()
            });
            let orientation = match &q {
                Some(q) => quatflux::imu::Orientation::Given(&q[..]),
                None => quatflux::imu::Orientation::Gyro,
            };
            let g = if samples.quats.is_some() {
                Vec::new()
            } else {
                samples.gyro.as_ref().map(v3).unwrap_or_default()
            };
            let mg = samples.mag.as_ref().map(v3);
            let acc = v3(&samples.accel);
            let gpu_track;
            let t = match ctx.engine()?.gpu() {
                Some(gpu) => {
                    gpu_track = gpu
                        .imu(orientation, &g, &acc, mg.as_deref(), cfg)
                        .map_err(locate)?;
                    &gpu_track
                }
                None => {
                    // The CPU path reuses one track's buffers from chunk to chunk.
                    quatflux::imu::process_into(
                        orientation,
                        &g,
                        &acc,
                        mg.as_deref(),
                        cfg,
                        cpu_track,
                    )
                    .map_err(locate)?;
                    cpu_track
                }
            };
            track_rows(
                t,
                |q: glam::Quat| q.to_array().map(|x| x as f64),
                |v: glam::Vec3| v.to_array().map(|x| x as f64),
            )
        }
    })
}
