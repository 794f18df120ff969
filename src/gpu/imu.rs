//! The IMU pipeline on the GPU, resident on the device from the upload of the raw samples to the
//! readback of the results: per chunk, one submission runs the orientation scan (gyro → q), the
//! earth-frame rotation of the accelerometer (minus gravity) and magnetometer, then the two
//! trapezoid sums (velocity, position). Nothing returns to the host between stages; the running
//! orientation, velocity and position cross chunks in device buffers.
//!
//! Accuracy: everything that accumulates is double-f32 on the device (shaders/df32.wgsl): the
//! orientation scan, the earth-frame rotation and the removal of gravity (from the df32
//! orientation, written by the scan as pairs), both trapezoid sums and every carry across chunks;
//! the time step and gravity travel as df32 pairs. Results are rounded to f32 once, so the error
//! is that of the f32 inputs, as on the CPU path (docs/accuracy.md).
//!
//! Streaming: chunk k + 1 is uploaded and submitted before chunk k is read back (two pooled
//! readback buffers; the device buffers are reused in queue order, which the carries need
//! anyway), and the host copies run on the rayon threads when large (host_copy.rs). Every buffer
//! and bind group is pooled across calls and rebuilt only for larger chunks.
//!
//! Per-sample time steps ([`Gpu::imu_steps`]) travel with the samples: each chunk's steps are
//! uploaded beside its rates as df32 pairs (binding 6 of the scan and sum passes), read by the
//! gyro scan (ω_k·dt_k) and by both trapezoid sums (dt_k/2); the uniform path reads
//! `params.s0`, `s1`.

use glam::{Quat, Vec3};
use rayon::prelude::*;

use super::host_copy;
pub(super) use super::imu_pool::ImuBuffers;
use super::kernels::{Kernel, Params, Status};
use super::{Gpu, WORKGROUP};
use crate::cpu::f32 as cpu;
use crate::error::{Result, check_len};
use crate::imu::{ImuConfig, ImuTrack, Orientation};

/// Rows per scan block, as in the prefix product (scan.rs; the sums' blocks are the same size).
const BLOCK: usize = super::scan::BLOCK;
/// The largest chunk: 4,194,304 rows (the passes could take `MAX_BLOCKS · BLOCK`; this keeps the
/// pipeline's buffers, 80 bytes a row of readback alone, as they were).
pub(super) const MAX_CHUNK: usize = 4_194_304;
/// Rows per chunk when streaming: small enough that two readbacks (80 bytes a row) take less
/// host-visible memory than one chunk of [`MAX_CHUNK`] did, large enough that a submission per
/// chunk is amortized (80 MiB moved per chunk).
const STREAM_CHUNK: usize = 1 << 20;
impl Gpu {
    /// The IMU pipeline of [`crate::imu::process`] on the GPU, with the same contract; scan,
    /// rotation and sums run in double-f32 on the device.
    ///
    /// # Errors
    /// As [`crate::imu::process`], plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn imu(
        &self,
        orientation: Orientation<'_, Quat>,
        gyro: &[Vec3],
        accel: &[Vec3],
        mag: Option<&[Vec3]>,
        cfg: &ImuConfig,
    ) -> Result<ImuTrack<Quat, Vec3>> {
        let mut track = ImuTrack::default();
        self.imu_into(orientation, gyro, accel, mag, cfg, &mut track)?;
        Ok(track)
    }

    /// [`Gpu::imu`] into `track`, whose buffers are reused (resized to the recording).
    ///
    /// # Errors
    /// As [`Gpu::imu`].
    pub fn imu_into(
        &self,
        orientation: Orientation<'_, Quat>,
        gyro: &[Vec3],
        accel: &[Vec3],
        mag: Option<&[Vec3]>,
        cfg: &ImuConfig,
        track: &mut ImuTrack<Quat, Vec3>,
    ) -> Result<()> {
        self.imu_timed(orientation, gyro, accel, mag, cfg, None, track, None)?;
        Ok(())
    }

    /// The IMU pipeline with each sample's own time step (`steps[k]` = t_k − t_{k−1} for k ≥ 1,
    /// `steps[0]` = t_1 − t_0, seconds; `cfg.dt` not used), the contract of
    /// [`crate::imu::f32::process_steps`]: the steps are uploaded with the samples, as f32.
    ///
    /// # Errors
    /// As [`crate::imu::f32::process_steps`], plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn imu_steps(
        &self,
        orientation: Orientation<'_, Quat>,
        gyro: &[Vec3],
        accel: &[Vec3],
        mag: Option<&[Vec3]>,
        cfg: &ImuConfig,
        steps: &[f64],
    ) -> Result<ImuTrack<Quat, Vec3>> {
        let mut track = ImuTrack::default();
        self.imu_steps_into(orientation, gyro, accel, mag, cfg, steps, &mut track)?;
        Ok(track)
    }

    /// [`Gpu::imu_steps`] into `track`, whose buffers are reused (resized to the recording).
    ///
    /// # Errors
    /// As [`Gpu::imu_steps`].
    #[allow(clippy::too_many_arguments)]
    pub fn imu_steps_into(
        &self,
        orientation: Orientation<'_, Quat>,
        gyro: &[Vec3],
        accel: &[Vec3],
        mag: Option<&[Vec3]>,
        cfg: &ImuConfig,
        steps: &[f64],
        track: &mut ImuTrack<Quat, Vec3>,
    ) -> Result<()> {
        self.imu_timed(orientation, gyro, accel, mag, cfg, Some(steps), track, None)?;
        Ok(())
    }

    /// [`Gpu::imu`] (`steps` None) or [`Gpu::imu_steps`]; with `reps`, the first chunk's passes
    /// then run `reps` more times in one submission, timed (seconds per run).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn imu_timed(
        &self,
        orientation: Orientation<'_, Quat>,
        gyro: &[Vec3],
        accel: &[Vec3],
        mag: Option<&[Vec3]>,
        cfg: &ImuConfig,
        steps: Option<&[f64]>,
        track: &mut ImuTrack<Quat, Vec3>,
        reps: Option<u32>,
    ) -> Result<Option<f64>> {
        let mut timed = None;
        // The settings, checked as the CPU path checks them.
        crate::imu::check_config(cfg)?;
        let n = accel.len();
        match orientation {
            Orientation::Gyro => check_len("gyro", gyro.len(), "accel", n)?,
            Orientation::Given(q) => check_len("orientation", q.len(), "accel", n)?,
        }
        if let Some(m) = mag {
            check_len("mag", m.len(), "accel", n)?;
        }
        if let Some(s) = steps {
            crate::imu::check_steps(s, n)?;
        }
        for column in [&mut track.accel, &mut track.velocity, &mut track.position] {
            column.resize(n, Vec3::ZERO);
        }
        track.orientation.resize(n, Quat::IDENTITY);
        match (mag, &mut track.mag) {
            (Some(_), Some(m)) => m.resize(n, Vec3::ZERO),
            (Some(_), slot) => *slot = Some(vec![Vec3::ZERO; n]),
            (None, slot) => *slot = None,
        }
        if n == 0 {
            return Ok(None);
        }
        // A given orientation: checked as the CPU checks it, then uploaded as the df32 pairs of
        // its f64 normalization (what the scan writes for imu_earth).
        let given = match orientation {
            Orientation::Given(q) => {
                let mut unit = vec![Quat::IDENTITY; n];
                cpu::normalize(q, &mut unit)?;
                Some(
                    q.iter()
                        .flat_map(|q| super::scan::quat_pair(q.as_dquat()))
                        .collect::<Vec<Quat>>(),
                )
            }
            Orientation::Gyro => None,
        };
        let limit = (self.report.max_binding / 16) as usize;
        // The timed path measures one chunk's passes: as large as the scan allows.
        let chunk = if reps.is_some() {
            MAX_CHUNK
        } else {
            STREAM_CHUNK
        };
        let chunk = chunk
            .min(limit)
            .min(self.options.chunk_rows.unwrap_or(usize::MAX))
            .max(1)
            .min(n);

        let mut pooled = self.imu_pool.lock().unwrap_or_else(|p| p.into_inner());
        let stepped = steps.is_some();
        let rebuild = pooled
            .as_ref()
            .is_none_or(|b| b.chunk < chunk || (stepped && !b.stepped));
        if rebuild {
            // A call with steps keeps the room for them, so calls of both kinds share buffers.
            let keep = pooled.as_ref().is_some_and(|b| b.stepped);
            let grown = pooled.as_ref().map_or(chunk, |b| b.chunk.max(chunk));
            *pooled = None;
            *pooled = Some(self.imu_buffers(grown, stepped || keep));
        }
        // Taken out of the pool while in use: a call that fails midway (a readback may be left
        // mid-map) drops them, and the next call builds fresh ones.
        let taken = pooled.take().expect("made above");
        let bufs = &taken;
        let ImuBuffers {
            gyro: gyro_buf,
            accel: accel_buf,
            mag: mag_buf,
            q: q_buf,
            a: a_buf,
            v: v_buf,
            p: p_buf,
            m: m_buf,
            steps: steps_buf,
            carry_q,
            carry_sum,
            status,
            params,
            readbacks,
            scan_group,
            accel_group,
            mag_group,
            v_group,
            p_group,
            ..
        } = bufs;

        let g = cfg.frame.gravity_reading(cfg.gravity);
        let dt = cfg.dt;
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        pool.built += u64::from(rebuild);
        let belt = &mut pool.belt;
        let mut start = 0;
        let mut turn = 0u32;
        let mut flagged = false;
        // The chunk in flight: its submission, rows and readback.
        let mut pending: Option<Pending> = None;
        let finish = |(index, range, set): Pending, track: &mut ImuTrack<Quat, Vec3>| {
            let rows = range.len();
            let readback = &readbacks[set];
            let slice = readback.slice(..16 + 80 * rows as u64);
            let bad;
            {
                let view = self.map_read(slice, index)?;
                let st: Status = bytemuck::pod_read_unaligned(&view[..16]);
                bad = st.first_bad != u32::MAX;
                let (q_bytes, rest) = view[16..].split_at(32 * rows);
                track.orientation[range.clone()]
                    .par_iter_mut()
                    .zip(q_bytes.par_chunks_exact(32))
                    .with_min_len(1 << 14)
                    .for_each(|(o, pair)| *o = bytemuck::pod_read_unaligned(&pair[..16]));
                let mut vectors = rest.chunks_exact(12 * rows);
                for dst in [&mut track.accel, &mut track.velocity, &mut track.position] {
                    host_copy::copy_out(
                        bytemuck::cast_slice_mut::<Vec3, u8>(&mut dst[range.clone()]),
                        vectors.next().expect("four blocks"),
                    );
                }
                if let Some(m) = track.mag.as_mut() {
                    host_copy::copy_out(
                        bytemuck::cast_slice_mut::<Vec3, u8>(&mut m[range.clone()]),
                        vectors.next().expect("four blocks"),
                    );
                }
            }
            readback.unmap();
            self.device_error()?;
            Ok::<bool, crate::Error>(bad)
        };
        while start < n {
            let rows = chunk.min(n - start);
            let blocks = rows.div_ceil(BLOCK) as u32;
            let groups = (rows as u32)
                .div_ceil(WORKGROUP)
                .clamp(1, self.report.max_workgroups.clamp(1, 65_535));
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("imu") });
            let range = start..start + rows;
            if let Some(s) = steps {
                let size = wgpu::BufferSize::new(super::scan::STEP_BYTES * rows as u64)
                    .expect("non-empty");
                super::scan::write_steps(
                    &mut belt.write_buffer(&mut encoder, steps_buf, 0, size),
                    &s[range.clone()],
                );
            }
            let mut upload = |target: &wgpu::Buffer, data: &[u8]| {
                let size = wgpu::BufferSize::new(data.len() as u64).expect("non-empty");
                host_copy::copy_in(
                    belt.write_buffer(&mut encoder, target, 0, size).slice(..),
                    data,
                );
            };
            upload(accel_buf, bytemuck::cast_slice(&accel[range.clone()]));
            if let Some(m) = mag {
                upload(mag_buf, bytemuck::cast_slice(&m[range.clone()]));
            }
            match &given {
                Some(q) => upload(
                    q_buf,
                    bytemuck::cast_slice(&q[2 * start..2 * (start + rows)]),
                ),
                None => upload(gyro_buf, bytemuck::cast_slice(&gyro[range.clone()])),
            }
            let (first, bank) = (start == 0, turn % 2);
            let b = blocks as usize;
            let (scan, half_dt) = match steps {
                Some(_) => (Params::imu_scan(rows, b, None), None),
                None => (Params::imu_scan(rows, b, Some(dt)), Some(0.5 * dt)),
            };
            let earth_a = Params::imu_earth(rows, g);
            let earth_m = Params::imu_earth(rows, glam::DVec3::ZERO);
            let sum = |stage: u32| Params::sum(rows, b, half_dt, first, stage, bank);
            let col = |v: Vec3| [v.x, v.y, v.z, 0.0];
            for (buffer, p) in params.iter().zip([scan, earth_a, earth_m, sum(0), sum(1)]) {
                upload(buffer, bytemuck::bytes_of(&p));
            }
            upload(status, bytemuck::bytes_of(&Status::INITIAL));
            if start == 0 {
                upload(
                    carry_q,
                    bytemuck::cast_slice(&super::scan::quat_pair(cfg.initial)),
                );
                // Bank 0 of sum_common.wgsl's carries: v0 and p0 as df32 pairs.
                let mut carries = [[0.0f32; 4]; 16];
                for (slot, y) in [(0, cfg.v0), (4, cfg.p0)] {
                    let hi = y.as_vec3();
                    carries[slot] = col(hi);
                    carries[slot + 1] = col((y - hi.as_dvec3()).as_vec3());
                }
                upload(carry_sum, bytemuck::cast_slice(&carries));
            }
            belt.finish();
            let mut passes: Vec<(Kernel, &wgpu::BindGroup, u32)> = Vec::new();
            if given.is_none() {
                passes.extend([
                    (Kernel::ScanReduce, scan_group, blocks),
                    (Kernel::ScanPartials, scan_group, 1),
                    (Kernel::ScanDownsweep, scan_group, blocks),
                ]);
            }
            passes.push((Kernel::ImuEarth, accel_group, groups));
            if mag.is_some() {
                passes.push((Kernel::ImuEarth, mag_group, groups));
            }
            for g in [v_group, p_group] {
                passes.extend([
                    (Kernel::SumReduce, g, blocks),
                    (Kernel::SumPartials, g, 1),
                    (Kernel::SumDownsweep, g, blocks),
                ]);
            }
            self.encode_passes(&mut encoder, &passes);
            let r = rows as u64;
            let set = turn as usize % 2;
            let readback = &readbacks[set];
            encoder.copy_buffer_to_buffer(status, 0, readback, 0, 16);
            // The orientations as df32 pairs (32 bytes a row); the f32 result is each pair's hi.
            encoder.copy_buffer_to_buffer(q_buf, 0, readback, 16, 32 * r);
            for (i, b) in [&a_buf, &v_buf, &p_buf, &m_buf].into_iter().enumerate() {
                encoder.copy_buffer_to_buffer(
                    b,
                    0,
                    readback,
                    16 + 32 * r + 12 * r * i as u64,
                    12 * r,
                );
            }
            let index = self.queue.submit([encoder.finish()]);
            belt.recall();
            // While this chunk runs, read back the previous one.
            let previous = pending.replace((index.clone(), range.clone(), set));
            if let Some(p) = previous {
                flagged |= finish(p, track)?;
                if flagged {
                    break;
                }
            }
            if let (Some(reps), 0) = (reps, start) {
                let mut encoder = self.device.create_command_encoder(&Default::default());
                for _ in 0..reps {
                    self.encode_passes(&mut encoder, &passes);
                }
                // The chunk itself first, so the clock times only the repetitions.
                self.wait(index)?;
                let clock = std::time::Instant::now();
                let index = self.queue.submit([encoder.finish()]);
                self.wait(index)?;
                timed = Some(clock.elapsed().as_secs_f64() / reps as f64);
            }
            start += rows;
            turn += 1;
        }
        if let Some(p) = pending.take().filter(|_| !flagged) {
            flagged |= finish(p, track)?;
        }
        *pooled = Some(taken);
        if flagged {
            // A kernel flagged a row: the CPU path names the error (or, for a GPU artefact, gives
            // the result).
            drop(pool);
            drop(pooled);
            match steps {
                Some(s) => crate::imu::f32::process_steps_into(
                    orientation,
                    gyro,
                    accel,
                    mag,
                    cfg,
                    s,
                    track,
                )?,
                None => crate::imu::process_into(orientation, gyro, accel, mag, cfg, track)?,
            }
            return Ok(None);
        }
        Ok(timed)
    }
}

/// A chunk in flight: its submission, its rows, its readback buffer.
type Pending = (wgpu::SubmissionIndex, std::ops::Range<usize>, usize);
