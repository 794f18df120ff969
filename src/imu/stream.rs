//! Streaming, written once for both precisions (loaded as `imu::f32::stream` and
//! `imu::f64::stream`): a recording fed chunk by chunk gives the one-call result.
//!
//! [`ImuStream`] carries the IMU pipeline across chunks: each call prepends the previous chunk's
//! last sample, starting from the orientation before it and from its velocity and position, so
//! the trapezoid terms that straddle the seam are the ones a single call would have used.
//! [`GyroStream`] carries the integrated orientation.

use super::{Facade, Quat, Real, Vec3, narrow_quat, widen, widen_quat};
use crate::convention::Frame;
use crate::error::{Error, Result, check_len, check_positive};
use crate::filter::{Batch, FilterConfig, FilterState};
use crate::imu::{ImuConfig, ImuRows, ImuTrack, Orientation, StreamOrientation};

/// The last sample of the previous chunk and the state around it.
#[derive(Clone, Copy, Debug)]
struct Seam {
    gyro: Vec3,
    accel: Vec3,
    mag: Option<Vec3>,
    /// The orientation after the sample, and before it.
    q: Quat,
    q_before: Quat,
    velocity: Vec3,
    position: Vec3,
    /// The sample's own time step (the one before it).
    step: f64,
}

/// The IMU pipeline over a recording that arrives in chunks.
#[derive(Debug)]
pub struct ImuStream {
    cfg: ImuConfig,
    source: StreamOrientation,
    filter: Option<(FilterConfig, FilterState<Quat, Vec3>)>,
    with_mag: Option<bool>,
    seam: Option<Seam>,
    samples: usize,
    // Reused from chunk to chunk.
    gyro: Vec<Vec3>,
    accel: Vec<Vec3>,
    mag: Vec<Vec3>,
    quats: Vec<Quat>,
    filtered: Vec<Quat>,
    steps: Vec<f64>,
    track: ImuTrack<Quat, Vec3>,
}

impl ImuStream {
    /// A stream of one recording with settings `cfg`, its orientation from `source`.
    ///
    /// # Errors
    /// A bad `dt`, gravity, v0 or p0; a filter's bad gains.
    pub fn new(cfg: ImuConfig, source: StreamOrientation) -> Result<ImuStream> {
        crate::imu::check_config(&cfg)?;
        let filter = match source {
            StreamOrientation::Filter(kind) => {
                let fc = FilterConfig::new(kind, cfg.dt, cfg.frame);
                fc.check()?;
                Some((fc, FilterState::<Quat, Vec3>::new(narrow_quat(cfg.initial))))
            }
            _ => None,
        };
        Ok(ImuStream {
            cfg,
            source,
            filter,
            with_mag: None,
            seam: None,
            samples: 0,
            gyro: Vec::new(),
            accel: Vec::new(),
            mag: Vec::new(),
            quats: Vec::new(),
            filtered: Vec::new(),
            steps: Vec::new(),
            track: ImuTrack::default(),
        })
    }

    /// Samples consumed so far.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Runs the next chunk on `engine` (`Engine::f32()` or `Engine::f64()`): `accel` (m/s², sensor frame) and, as the source needs them, `gyro`
    /// (rad/s; not with [`StreamOrientation::Given`]), `quats` (only with `Given`) and `mag`
    /// (in every chunk or in none). Returns one row per sample of this chunk. Error rows count
    /// from the start of the recording; a chunk that fails changes nothing, so the next push
    /// continues from the last chunk that succeeded.
    ///
    /// # Errors
    /// Mismatched lengths, an input the source does not take or lacks, a magnetometer in some
    /// chunks only; a bad sample as the pipeline and the filters report it; [`Error::Gpu`].
    pub fn push(
        &mut self,
        engine: Facade<'_>,
        gyro: &[Vec3],
        accel: &[Vec3],
        mag: Option<&[Vec3]>,
        quats: Option<&[Quat]>,
    ) -> Result<ImuRows<'_, Quat, Vec3>> {
        self.push_steps(engine, gyro, accel, mag, quats, None)
    }

    /// [`ImuStream::push`] with each sample's own time step (`steps[k]`: t_k − t_{k−1}, seconds;
    /// for the recording's first sample, t_1 − t_0), or the configuration's dt (`None`): chunks
    /// of either kind may follow one another, on either engine (on the GPU the steps travel with
    /// the samples, as f32).
    ///
    /// # Errors
    /// As [`ImuStream::push`]; `steps` of another length than `accel`, a step not finite and
    /// above 0 (its row counted from the start of the recording).
    pub fn push_steps(
        &mut self,
        engine: Facade<'_>,
        gyro: &[Vec3],
        accel: &[Vec3],
        mag: Option<&[Vec3]>,
        quats: Option<&[Quat]>,
        steps: Option<&[f64]>,
    ) -> Result<ImuRows<'_, Quat, Vec3>> {
        let n = accel.len();
        if let Some(s) = steps {
            crate::imu::check_steps_at(s, "accel", n, self.samples)?;
        }
        let given = matches!(self.source, StreamOrientation::Given);
        match (given, quats) {
            (true, Some(q)) => check_len("quats", q.len(), "accel", n)?,
            (true, None) => return Err(missing("quats", "a given orientation")),
            (false, Some(_)) => return Err(unexpected("quats", "an orientation of its own")),
            (false, None) => check_len("gyro", gyro.len(), "accel", n)?,
        }
        if let Some(m) = mag {
            check_len("mag", m.len(), "accel", n)?;
        }
        match self.with_mag {
            Some(had) if had != mag.is_some() => {
                return Err(Error::InvalidParameter {
                    name: "mag",
                    reason: "given in some chunks of a stream but not in others".into(),
                });
            }
            _ => {}
        }
        if n == 0 {
            return Ok(ImuRows::empty());
        }
        let base = self.samples;
        let e = engine;
        // The filtered orientation of this chunk's samples, from a copy of the filter's state:
        // nothing of the stream changes unless the whole chunk succeeds, so a caller may catch
        // an error and go on (the failed chunk leaves no trace).
        let mut filter_state = self.filter.map(|(_, state)| state);
        if let (Some((fc, _)), Some(state)) = (&self.filter, &mut filter_state) {
            self.filtered.clear();
            self.filtered.resize(n, Quat::IDENTITY);
            let offsets = [0, n];
            let batch = Batch {
                offsets: &offsets,
                gyro,
                accel,
                mag,
            };
            let state = std::slice::from_mut(state);
            match steps {
                Some(s) => e.filter_steps(fc, &batch, s, state, &mut self.filtered),
                None => e.filter(fc, &batch, state, &mut self.filtered),
            }
            .map_err(|err| match err {
                Error::InRecording { source, .. } => *source,
                other => other,
            })
            .map_err(|err| err.map_row(|r| r + base))?;
        }
        // This chunk's samples, the previous chunk's last one first.
        let skip = usize::from(self.seam.is_some());
        fill(&mut self.accel, self.seam.map(|s| s.accel), accel);
        if !given {
            fill(&mut self.gyro, self.seam.map(|s| s.gyro), gyro);
        }
        if let Some(m) = mag {
            fill(&mut self.mag, self.seam.and_then(|s| s.mag), m);
        }
        let orientation_rows = match (quats, &self.filter) {
            (Some(q), _) => Some(q),
            (None, Some(_)) => Some(&self.filtered[..]),
            (None, None) => None,
        };
        if let Some(q) = orientation_rows {
            fill(&mut self.quats, self.seam.map(|s| s.q), q);
        }
        let mut cfg = self.cfg;
        if let Some(s) = &self.seam {
            cfg.initial = widen_quat(s.q_before);
            cfg.v0 = widen(s.velocity);
            cfg.p0 = widen(s.position);
        }
        // Each sample's step, the seam's own first, when this chunk or the seam is not on the
        // configuration's dt (the seam's orientation is recomputed with its own step).
        let seam_step = self.seam.map(|s| s.step);
        let uneven = steps.is_some() || seam_step.is_some_and(|s| s != self.cfg.dt);
        if uneven {
            self.steps.clear();
            self.steps.extend(seam_step);
            match steps {
                Some(s) => self.steps.extend_from_slice(s),
                None => self.steps.resize(n + skip, self.cfg.dt),
            }
        }
        let orientation = match orientation_rows {
            Some(_) => Orientation::Given(&self.quats[..]),
            None => Orientation::Gyro,
        };
        let gyro_rows: &[Vec3] = if orientation_rows.is_some() {
            &[]
        } else {
            &self.gyro
        };
        let mag_rows = mag.map(|_| &self.mag[..]);
        match uneven {
            true => e.imu_steps(
                orientation,
                gyro_rows,
                &self.accel,
                mag_rows,
                &cfg,
                &self.steps,
                &mut self.track,
            ),
            false => e.imu(
                orientation,
                gyro_rows,
                &self.accel,
                mag_rows,
                &cfg,
                &mut self.track,
            ),
        }
        .map_err(|err| err.map_row(|r| (r + base).saturating_sub(skip)))?;
        let m = n + skip;
        let t = &self.track;
        if let (Some((_, state)), Some(new)) = (&mut self.filter, filter_state) {
            *state = new;
        }
        self.with_mag = Some(mag.is_some());
        self.seam = Some(Seam {
            gyro: gyro.last().copied().unwrap_or(Vec3::ZERO),
            accel: accel[n - 1],
            mag: mag.map(|m| m[n - 1]),
            q: t.orientation[m - 1],
            q_before: if m >= 2 {
                t.orientation[m - 2]
            } else {
                narrow_quat(cfg.initial)
            },
            velocity: t.velocity[m - 1],
            position: t.position[m - 1],
            step: steps.map_or(self.cfg.dt, |s| s[n - 1]),
        });
        self.samples += n;
        Ok(ImuRows {
            orientation: &t.orientation[skip..],
            accel: &t.accel[skip..],
            velocity: &t.velocity[skip..],
            position: &t.position[skip..],
            mag: t.mag.as_deref().map(|m| &m[skip..]),
        })
    }
}

/// `buf` = the seam's sample (if any) followed by `rows`, reusing its memory.
fn fill<T: Copy>(buf: &mut Vec<T>, seam: Option<T>, rows: &[T]) {
    buf.clear();
    buf.extend(seam);
    buf.extend_from_slice(rows);
}

fn missing(name: &'static str, what: &str) -> Error {
    Error::InvalidParameter {
        name,
        reason: format!("{what} needs them in every chunk"),
    }
}

fn unexpected(name: &'static str, what: &str) -> Error {
    Error::InvalidParameter {
        name,
        reason: format!("not taken: the stream computes {what}"),
    }
}

/// Gyro integration over a recording that arrives in chunks: `q_k = q_{k−1} ⊗ dq_k` (body) or
/// `dq_k ⊗ q_{k−1}` (world), carried across calls.
#[derive(Clone, Copy, Debug)]
pub struct GyroStream {
    q: Quat,
    dt: Real,
    frame: Frame,
    samples: usize,
}

impl GyroStream {
    /// A stream from orientation `initial` (`q_{−1}`), rates sampled every `dt` seconds.
    ///
    /// # Errors
    /// A bad `dt`.
    pub fn new(initial: Quat, dt: Real, frame: Frame) -> Result<GyroStream> {
        check_positive("dt", dt)?;
        Ok(GyroStream {
            q: initial,
            dt,
            frame,
            samples: 0,
        })
    }

    /// The orientation after the last sample pushed (`initial` before any).
    pub fn orientation(&self) -> Quat {
        self.q
    }

    /// Integrates the next chunk of rates (rad/s) into `out`, one orientation per rate. Error
    /// rows count from the start of the recording.
    ///
    /// # Errors
    /// Mismatched lengths, a non-finite rate, a zero-norm initial orientation; [`Error::Gpu`].
    pub fn push(&mut self, engine: Facade<'_>, omega: &[Vec3], out: &mut [Quat]) -> Result<()> {
        let base = self.samples;
        engine
            .integrate_gyro(omega, self.dt, self.q, self.frame, out)
            .map_err(|e| e.map_row(|r| r + base))?;
        if let Some(last) = out.last() {
            self.q = *last;
        }
        self.samples += omega.len();
        Ok(())
    }

    /// [`GyroStream::push`] with each rate's own time step `steps[k]` (seconds) instead of the
    /// stream's dt, on either engine (on the GPU the steps travel with the rates, as f32).
    ///
    /// # Errors
    /// As [`GyroStream::push`]; `steps` of another length, a step not finite and above 0.
    pub fn push_steps(
        &mut self,
        engine: Facade<'_>,
        omega: &[Vec3],
        steps: &[f64],
        out: &mut [Quat],
    ) -> Result<()> {
        let base = self.samples;
        crate::imu::check_steps_at(steps, "omega", omega.len(), base)?;
        engine
            .integrate_gyro_steps(omega, steps, self.q, self.frame, out)
            .map_err(|e| e.map_row(|r| r + base))?;
        if let Some(last) = out.last() {
            self.q = *last;
        }
        self.samples += omega.len();
        Ok(())
    }
}
