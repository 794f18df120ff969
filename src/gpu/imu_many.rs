//! Many short IMU recordings at once on the GPU: one recording per thread through the batched
//! kernel (`shaders/imu_batch.wgsl`), longer ones through the scans of [`Gpu::imu`] (or
//! [`Gpu::imu_steps`]). A recording's own time steps travel with its samples, as f32: an
//! eleventh value of each row.

use glam::{Quat, Vec3};

use super::Gpu;
use super::kernels::{Kernel, Params};
use super::records::PerRecording;
use crate::error::{Error, Result, check_len};
use crate::imu::{ImuTrack, Orientation, Recording};

/// The longest recording [`Gpu::imu_many`] sends through the batched kernel: below this the
/// three-pass scans would not fill the device, and sequential blocked f32 sums are accurate.
pub const BATCH_MAX: usize = 1 << 14;

/// The checks of [`crate::imu::process`] (or `process_steps`) without its work: settings,
/// lengths, steps, finite samples, a usable given orientation. A recording that fails gets the
/// CPU path's own error.
fn check_recording(r: &Recording<'_>) -> Result<()> {
    crate::imu::check_config(&r.config)?;
    let n = r.accel.len();
    let bad = match r.orientation {
        Orientation::Gyro => {
            check_len("gyro", r.gyro.len(), "accel", n)?;
            r.gyro.iter().any(|v| !v.is_finite())
        }
        Orientation::Given(q) => {
            check_len("orientation", q.len(), "accel", n)?;
            q.iter().any(|q| {
                let n2 = q.length_squared();
                !(q.is_finite() && n2.is_finite() && n2 >= f32::MIN_POSITIVE)
            })
        }
    };
    if let Some(m) = r.mag {
        check_len("mag", m.len(), "accel", n)?;
    }
    if let Some(s) = r.steps {
        crate::imu::check_steps(s, n)?;
    }
    let bad = bad
        || r.accel.iter().any(|v| !v.is_finite())
        || r.mag.is_some_and(|m| m.iter().any(|v| !v.is_finite()));
    if bad {
        match r.steps {
            None => crate::imu::process(r.orientation, r.gyro, r.accel, r.mag, &r.config)?,
            Some(s) => {
                crate::imu::f32::process_steps(r.orientation, r.gyro, r.accel, r.mag, &r.config, s)?
            }
        };
    }
    Ok(())
}

impl Gpu {
    /// The IMU pipeline on many independent recordings (of any lengths), each with its own
    /// settings and running state. Recordings of up to [`BATCH_MAX`] samples go together through
    /// one kernel that walks one recording per thread (`shaders/imu_batch.wgsl`: sequential, sums
    /// in blocked f32), thousands per dispatch; longer ones through the three-pass scans
    /// of [`Gpu::imu`], one after another. A recording with [`Recording::steps`] runs on them
    /// (the contract of [`crate::imu::f32::process_steps`]), sent to the device as f32 with its
    /// samples (through [`Gpu::imu_steps`] when long).
    ///
    /// # Errors
    /// The first failing recording's error (in index order), as [`Error::InRecording`] naming
    /// its index.
    pub fn imu_many(&self, recordings: &[Recording<'_>]) -> Result<Vec<ImuTrack<Quat, Vec3>>> {
        for (i, r) in recordings.iter().enumerate() {
            check_recording(r).map_err(|e| Error::in_recording(i, e))?;
        }
        let short: Vec<usize> = (0..recordings.len())
            .filter(|&i| recordings[i].accel.len() <= BATCH_MAX)
            .collect();
        let mut tracks: Vec<Option<ImuTrack<Quat, Vec3>>> = vec![None; recordings.len()];
        if !short.is_empty() {
            let picked: Vec<&Recording<'_>> = short.iter().map(|&i| &recordings[i]).collect();
            for (&i, t) in short.iter().zip(self.imu_batch(&picked)?) {
                tracks[i] = Some(t);
            }
        }
        for (i, r) in recordings.iter().enumerate() {
            if tracks[i].is_none() {
                let track = match r.steps {
                    None => self.imu(r.orientation, r.gyro, r.accel, r.mag, &r.config),
                    Some(s) => self.imu_steps(r.orientation, r.gyro, r.accel, r.mag, &r.config, s),
                };
                tracks[i] = Some(track.map_err(|e| Error::in_recording(i, e))?);
            }
        }
        Ok(tracks
            .into_iter()
            .map(|t| t.expect("every recording ran"))
            .collect())
    }

    /// Short recordings (already checked) through the one-recording-per-thread kernel.
    fn imu_batch(&self, recordings: &[&Recording<'_>]) -> Result<Vec<ImuTrack<Quat, Vec3>>> {
        let mut offsets = Vec::with_capacity(recordings.len() + 1);
        offsets.push(0);
        for r in recordings {
            offsets.push(offsets.last().expect("one") + r.accel.len());
        }
        let total = *offsets.last().expect("one");
        let mut states: Vec<f32> = Vec::with_capacity(32 * recordings.len());
        for r in recordings {
            let c = &r.config;
            let q0 = c.initial.as_quat().normalize();
            let flags = matches!(r.orientation, Orientation::Given(_)) as u32
                | (r.mag.is_some() as u32) << 1;
            let (v0, p0) = (c.v0.as_vec3(), c.p0.as_vec3());
            let g = c.frame.gravity_reading(c.gravity).as_vec3();
            states.extend_from_slice(&q0.to_array());
            states.extend_from_slice(&[v0.x, v0.y, v0.z, 0.0]);
            states.extend_from_slice(&[p0.x, p0.y, p0.z, 0.0]);
            states.extend_from_slice(&[0.0, 0.0, 0.0, flags as f32]);
            states.extend_from_slice(&[0.0; 8]);
            states.extend_from_slice(&[g.x, g.y, g.z, c.dt as f32]);
            states.extend_from_slice(&[0.0; 4]);
        }
        // Rows of 11 values, the 11th the sample's step, when any recording has its own steps
        // (the others then send their dt with every sample: the same f32 value the state holds).
        let stepped = recordings.iter().any(|r| r.steps.is_some());
        let job = PerRecording {
            kernel: Kernel::ImuBatch,
            // `flags` bit 0: rows of 11 (shaders/imu_batch.wgsl).
            params: Params {
                flags: stepped as u32,
                ..Params::default()
            },
            offsets: &offsets,
            in_width: if stepped { 11 } else { 10 },
            out_width: 16,
            state_width: 32,
            constants: &[],
        };
        let mut out = vec![0.0f32; 16 * total];
        self.per_recording(
            &job,
            |r, k, row| {
                let rec = recordings[r];
                match rec.orientation {
                    Orientation::Given(q) => row[..4].copy_from_slice(&q[k].to_array()),
                    Orientation::Gyro => {
                        row[..3].copy_from_slice(&rec.gyro[k].to_array());
                        row[3] = 0.0;
                    }
                }
                row[4..7].copy_from_slice(&rec.accel[k].to_array());
                row[7..10].copy_from_slice(&rec.mag.map_or(Vec3::ZERO, |m| m[k]).to_array());
                if stepped {
                    row[10] = rec.steps.map_or(rec.config.dt, |s| s[k]) as f32;
                }
            },
            &mut states,
            &mut out,
        )?;
        let v3 = |o: &[f32], at: usize| Vec3::new(o[at], o[at + 1], o[at + 2]);
        Ok(recordings
            .iter()
            .zip(offsets.windows(2))
            .map(|(r, w)| {
                let rows = &out[16 * w[0]..16 * w[1]];
                let mut t = ImuTrack {
                    orientation: Vec::with_capacity(w[1] - w[0]),
                    accel: Vec::with_capacity(w[1] - w[0]),
                    velocity: Vec::with_capacity(w[1] - w[0]),
                    position: Vec::with_capacity(w[1] - w[0]),
                    mag: r.mag.map(|_| Vec::with_capacity(w[1] - w[0])),
                };
                for o in rows.chunks_exact(16) {
                    t.orientation.push(Quat::from_xyzw(o[0], o[1], o[2], o[3]));
                    t.accel.push(v3(o, 4));
                    t.velocity.push(v3(o, 7));
                    t.position.push(v3(o, 10));
                    if let Some(m) = t.mag.as_mut() {
                        m.push(v3(o, 13));
                    }
                }
                t
            })
            .collect())
    }
}
