//! The orientation filters on the GPU: one recording per thread (`shaders/filter.wgsl`).
//!
//! A call is cut into chunks of at most `budget` samples: recordings in groups of at most
//! `budget`, and each group in time windows of `budget / group` samples per recording, so that
//! thousands of short recordings go in one dispatch and a long one is streamed with its state
//! carried from window to window (uploaded with the chunk, read back with its results).

use glam::{Quat, Vec3};

use super::Gpu;
use super::kernels::{Kernel, Params};
use crate::error::{Error, Result};
use crate::filter::{Batch, FilterConfig, FilterKind, FilterState};

/// Samples per chunk when the options do not say (36 MiB of inputs, 16 MiB of outputs).
const CHUNK_SAMPLES: usize = 1 << 20;
const WORKGROUP: usize = 64;
/// Samples of one recording per dispatch at most: llvmpipe and lavapipe end any shader loop
/// after 65,535 iterations (gallivm's guard against endless loops; measured here: a 100,000-
/// sample recording stopped at sample 65,535), so longer recordings go in several windows.
const MAX_WINDOW: usize = 1 << 15;

impl Gpu {
    /// [`crate::filter::f32::run`] on the GPU, with the same contract: every recording of
    /// `batch` filtered from its state in `states` (updated), the orientation after each sample
    /// written to `out`.
    ///
    /// # Errors
    /// As [`crate::filter::f32::run`], plus [`Error::Gpu`].
    pub fn filter(
        &self,
        cfg: &FilterConfig,
        batch: &Batch<'_, Vec3>,
        states: &mut [FilterState<Quat, Vec3>],
        out: &mut [Quat],
    ) -> Result<()> {
        // Parameters, layout and states: the CPU path's verdict on the same call without samples.
        let empty = vec![0; batch.offsets.len()];
        let mut probe = states.to_vec();
        crate::filter::f32::run(
            cfg,
            &Batch {
                offsets: &empty,
                gyro: &[],
                accel: &[],
                mag: batch.mag.map(|_| &[][..]),
            },
            &mut probe,
            &mut [],
        )?;
        batch.check_layout(states.len(), out.len())?;
        for (field, data) in [
            ("gyro", Some(batch.gyro)),
            ("accel", Some(batch.accel)),
            ("mag", batch.mag),
        ] {
            if let Some(i) = data.and_then(|d| d.iter().position(|v| !v.is_finite())) {
                return Err(crate::filter::bad_sample(batch.offsets, field, i));
            }
        }
        let r_total = batch.recordings();
        let budget = (self.report.max_binding / 36) as usize;
        let budget = budget
            .min(self.options.chunk_rows.unwrap_or(CHUNK_SAMPLES))
            .max(1);
        let group_max = r_total.min(budget).max(1);

        let buffer = |label, size: usize, usage| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (size as u64).max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let rw = U::STORAGE | U::COPY_DST | U::COPY_SRC;
        let samples_buf = buffer("filter samples", 36 * budget, rw);
        let offsets_buf = buffer("filter offsets", 4 * (group_max + 1), rw);
        let out_buf = buffer("filter out", 16 * budget, rw);
        let states_buf = buffer("filter states", 32 * group_max, rw);
        let status_buf = buffer("filter status", 16, rw);
        let params_buf = buffer(
            "filter params",
            std::mem::size_of::<Params>(),
            U::UNIFORM | U::COPY_DST,
        );
        let readback = buffer(
            "filter readback",
            16 * budget + 32 * group_max,
            U::MAP_READ | U::COPY_DST,
        );
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [
            (0, &params_buf),
            (1, &samples_buf),
            (2, &offsets_buf),
            (3, &out_buf),
            (4, &status_buf),
            (5, &states_buf),
        ]
        .into_iter()
        .map(|(binding, b)| wgpu::BindGroupEntry {
            binding,
            resource: b.as_entire_binding(),
        })
        .collect();
        let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("filter"),
            layout: &self.scan_layout,
            entries: &entries,
        });

        let (flags, gain, ki) = match cfg.kind {
            FilterKind::Madgwick { beta } => (0u32, beta, 0.0),
            FilterKind::Mahony { kp, ki } => (1u32, kp, ki),
        };
        let up = cfg.frame.gravity_reading(1.0).as_vec3();
        let north = match cfg.frame {
            crate::imu::EarthFrame::Enu => Vec3::Y,
            _ => Vec3::X,
        };
        let mut params = Params {
            flags: flags | if batch.mag.is_some() { 2 } else { 0 },
            s0: cfg.dt as f32,
            s1: gain as f32,
            ..Default::default()
        };
        params.m[0] = [ki as f32, 0.0, 0.0, 0.0];
        params.m[1] = [up.x, up.y, up.z, 0.0];
        params.m[2] = [north.x, north.y, north.z, 0.0];

        let len = |r: usize| batch.offsets[r + 1] - batch.offsets[r];
        let mut data: Vec<f32> = Vec::with_capacity(9 * budget);
        let mut local: Vec<u32> = Vec::with_capacity(group_max + 1);
        let mut state_words: Vec<f32> = Vec::with_capacity(8 * group_max);
        let mut start = 0;
        while start < r_total {
            let end = (start + budget).min(r_total);
            let g = end - start;
            let window = (budget / g).clamp(1, MAX_WINDOW);
            let longest = (start..end).map(len).max().unwrap_or(0);
            let mut t0 = 0;
            while t0 < longest {
                data.clear();
                local.clear();
                local.push(0);
                for r in start..end {
                    let (a, b) = (t0.min(len(r)), (t0 + window).min(len(r)));
                    for i in batch.offsets[r] + a..batch.offsets[r] + b {
                        let m = batch.mag.map_or(Vec3::ZERO, |m| m[i]);
                        for v in [batch.gyro[i], batch.accel[i], m] {
                            data.extend_from_slice(&v.to_array());
                        }
                    }
                    local.push((data.len() / 9) as u32);
                }
                let n = data.len() / 9;
                state_words.clear();
                for s in &states[start..end] {
                    state_words.extend_from_slice(&s.q.to_array());
                    state_words.extend_from_slice(&s.integral.to_array());
                    state_words.push(0.0);
                }
                params.n = g as u32;
                self.queue
                    .write_buffer(&params_buf, 0, bytemuck::bytes_of(&params));
                self.queue
                    .write_buffer(&samples_buf, 0, bytemuck::cast_slice(&data));
                self.queue
                    .write_buffer(&offsets_buf, 0, bytemuck::cast_slice(&local));
                self.queue
                    .write_buffer(&states_buf, 0, bytemuck::cast_slice(&state_words));
                let mut encoder =
                    self.device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("filter"),
                        });
                {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("filter"),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(self.pipeline(Kernel::Filter));
                    pass.set_bind_group(0, &group, &[]);
                    let workgroups = g
                        .div_ceil(WORKGROUP)
                        .min(self.report.max_workgroups as usize);
                    pass.dispatch_workgroups(workgroups as u32, 1, 1);
                }
                let out_bytes = 16 * n as u64;
                let state_bytes = 32 * g as u64;
                encoder.copy_buffer_to_buffer(&out_buf, 0, &readback, 0, out_bytes.max(16));
                encoder.copy_buffer_to_buffer(
                    &states_buf,
                    0,
                    &readback,
                    out_bytes.max(16),
                    state_bytes,
                );
                let index = self.queue.submit([encoder.finish()]);
                {
                    let slice = readback.slice(..out_bytes.max(16) + state_bytes);
                    let view = self.map_read(slice, index)?;
                    let q: &[Quat] = bytemuck::cast_slice(&view[..out_bytes as usize]);
                    for (j, r) in (start..end).enumerate() {
                        let (a, b) = (t0.min(len(r)), (t0 + window).min(len(r)));
                        let (la, lb) = (local[j] as usize, local[j + 1] as usize);
                        out[batch.offsets[r] + a..batch.offsets[r] + b].copy_from_slice(&q[la..lb]);
                    }
                    let s: &[f32] = bytemuck::cast_slice(
                        &view[out_bytes.max(16) as usize
                            ..(out_bytes.max(16) + state_bytes) as usize],
                    );
                    for (state, w) in states[start..end].iter_mut().zip(s.chunks_exact(8)) {
                        state.q = Quat::from_xyzw(w[0], w[1], w[2], w[3]);
                        state.integral = Vec3::new(w[4], w[5], w[6]);
                    }
                }
                readback.unmap();
                t0 += window;
            }
            start = end;
        }
        if out.iter().any(|q| !q.is_finite()) {
            return Err(Error::Gpu(format!(
                "{}: the filter returned non-finite orientations",
                self.report.name
            )));
        }
        Ok(())
    }
}
