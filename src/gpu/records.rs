//! The driver of the one-recording-per-thread kernels (the orientation filters, the batched IMU
//! pipeline): recordings packed with offsets, each thread walking one recording's samples in
//! order from its state, the states carried from call to call.
//!
//! A call is cut into chunks of at most `budget` samples: recordings in groups of at most
//! `budget`, each group in time windows of `budget / group` samples per recording, and never more
//! than [`MAX_WINDOW`]: so thousands of short recordings go in one dispatch, and a long one is
//! streamed with its state uploaded with each window and read back with its results.

use super::Gpu;
use super::kernels::{Kernel, Params};
use crate::error::Result;

/// Samples per chunk when the options do not say.
const CHUNK_SAMPLES: usize = 1 << 20;
/// Threads per workgroup of these kernels (`@workgroup_size(64)`).
const WORKGROUP: usize = 64;
/// Samples of one recording per dispatch at most: llvmpipe and lavapipe end any shader loop
/// after 65,535 iterations (gallivm's guard against endless loops; measured here: a 100,000-
/// sample recording stopped at sample 65,535), so longer recordings go in several windows.
pub(super) const MAX_WINDOW: usize = 1 << 15;

/// One run of a per-recording kernel.
pub(super) struct PerRecording<'a> {
    pub kernel: Kernel,
    /// The kernel's parameters (`n`, the recordings of a chunk, is set here).
    pub params: Params,
    /// R + 1 sample offsets.
    pub offsets: &'a [usize],
    /// f32 values per sample in, per sample out, per recording of state (a multiple of 4).
    pub in_width: usize,
    pub out_width: usize,
    pub state_width: usize,
}

impl Gpu {
    /// Runs `job`: `fill(i, buf)` appends the `in_width` inputs of packed sample `i`; `states`
    /// holds `state_width` values per recording (read and updated); `out` receives `out_width`
    /// values per sample, packed as the inputs.
    pub(super) fn per_recording(
        &self,
        job: &PerRecording<'_>,
        fill: impl Fn(usize, &mut Vec<f32>),
        states: &mut [f32],
        out: &mut [f32],
    ) -> Result<()> {
        let r_total = job.offsets.len().saturating_sub(1);
        let widest = 4 * job.in_width.max(job.out_width);
        let budget = ((self.report.max_binding as usize) / widest)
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
        let (sw, ow) = (4 * job.state_width, 4 * job.out_width);
        let samples_buf = buffer("records in", 4 * job.in_width * budget, rw);
        let offsets_buf = buffer("records offsets", 4 * (group_max + 1), rw);
        let out_buf = buffer("records out", ow * budget, rw);
        let states_buf = buffer("records states", sw * group_max, rw);
        let status_buf = buffer("records status", 16, rw);
        // Binding 6 of the scan layout, unused here: these kernels read a sample's own step
        // from its row of samples.
        let unused_steps = buffer("records unused steps", 16, rw);
        let params_buf = buffer(
            "records params",
            std::mem::size_of::<Params>(),
            U::UNIFORM | U::COPY_DST,
        );
        let readback = buffer(
            "records readback",
            ow * budget + sw * group_max,
            U::MAP_READ | U::COPY_DST,
        );
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [
            (0, &params_buf),
            (1, &samples_buf),
            (2, &offsets_buf),
            (3, &out_buf),
            (4, &status_buf),
            (5, &states_buf),
            (6, &unused_steps),
        ]
        .into_iter()
        .map(|(binding, b)| wgpu::BindGroupEntry {
            binding,
            resource: b.as_entire_binding(),
        })
        .collect();
        let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(job.kernel.file()),
            layout: &self.scan_layout,
            entries: &entries,
        });
        let len = |r: usize| job.offsets[r + 1] - job.offsets[r];
        let mut params = job.params;
        let mut data: Vec<f32> = Vec::with_capacity(job.in_width * budget);
        let mut local: Vec<u32> = Vec::with_capacity(group_max + 1);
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
                let mut samples = 0;
                for r in start..end {
                    let (a, b) = (t0.min(len(r)), (t0 + window).min(len(r)));
                    for i in job.offsets[r] + a..job.offsets[r] + b {
                        fill(i, &mut data);
                    }
                    samples += b - a;
                    local.push(samples as u32);
                }
                debug_assert_eq!(data.len(), samples * job.in_width);
                params.n = g as u32;
                let state_range = start * job.state_width..end * job.state_width;
                self.queue
                    .write_buffer(&params_buf, 0, bytemuck::bytes_of(&params));
                if !data.is_empty() {
                    self.queue
                        .write_buffer(&samples_buf, 0, bytemuck::cast_slice(&data));
                }
                self.queue
                    .write_buffer(&offsets_buf, 0, bytemuck::cast_slice(&local));
                self.queue.write_buffer(
                    &states_buf,
                    0,
                    bytemuck::cast_slice(&states[state_range.clone()]),
                );
                let mut encoder =
                    self.device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some(job.kernel.file()),
                        });
                let workgroups = g
                    .div_ceil(WORKGROUP)
                    .min(self.report.max_workgroups.clamp(1, 65_535) as usize);
                self.encode_passes(&mut encoder, &[(job.kernel, &group, workgroups as u32)]);
                let out_bytes = ((ow * samples) as u64).max(16);
                let state_bytes = (sw * g) as u64;
                encoder.copy_buffer_to_buffer(&out_buf, 0, &readback, 0, out_bytes);
                encoder.copy_buffer_to_buffer(&states_buf, 0, &readback, out_bytes, state_bytes);
                let index = self.queue.submit([encoder.finish()]);
                {
                    let view = self.map_read(readback.slice(..out_bytes + state_bytes), index)?;
                    let values: &[f32] = bytemuck::cast_slice(&view);
                    for (j, r) in (start..end).enumerate() {
                        let a = t0.min(len(r));
                        let (la, lb) = (local[j] as usize, local[j + 1] as usize);
                        let at = (job.offsets[r] + a) * job.out_width;
                        out[at..at + (lb - la) * job.out_width]
                            .copy_from_slice(&values[la * job.out_width..lb * job.out_width]);
                    }
                    let s0 = out_bytes as usize / 4;
                    states[state_range].copy_from_slice(&values[s0..s0 + g * job.state_width]);
                }
                readback.unmap();
                self.device_error()?;
                t0 += window;
            }
            start = end;
        }
        Ok(())
    }
}
