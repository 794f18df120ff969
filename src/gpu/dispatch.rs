//! The elementwise dispatch: a job's rows in chunks through [`SETS`] rotating buffer sets.
//! Chunk k is uploaded, dispatched and submitted before chunk k − 2 is waited on and read back,
//! so the device has work queued while the host copies; the host copies into the staging belt
//! and out of the mapped readback split over the rayon threads when large (host_copy.rs).

use super::host_copy;
use super::kernels::{Kernel, Params, Status};
use super::pool::{BufferSet, Pool, SETS};
use super::{Gpu, WORKGROUP};
use crate::error::Result;

/// What one call's dispatches reported, over all its chunks.
pub(crate) struct RunReport {
    /// The first row (of the whole call) a kernel flagged.
    pub first_bad: Option<usize>,
    /// The largest `max_bits` of all chunks, as f32.
    pub max_value: f32,
    /// The sum of `count` over all chunks.
    pub count: u64,
}

/// One call of an elementwise kernel over `n` rows.
pub(crate) struct Job<'a> {
    pub kernel: Kernel,
    pub params: Params,
    pub n: usize,
    /// First input: bytes, and bytes per row.
    pub a: (&'a [u8], usize),
    /// Second input, if the kernel has one.
    pub b: Option<(&'a [u8], usize)>,
    /// Bytes per output row.
    pub out_row: usize,
}

/// What runs on the device between a chunk's upload and its readback.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Work {
    /// The job's kernel.
    Kernel,
    /// Input `a` read back as the output (`a`'s rows must be output rows): the engine's
    /// transfers with the kernel taken out, the fair ceiling of `measure`.
    #[cfg_attr(not(feature = "measure"), allow(dead_code))]
    CopyOnly,
}

impl Gpu {
    /// Runs `job` over all its rows in chunks, handing each chunk's output bytes to `sink`
    /// (first row of the chunk, bytes) in order.
    pub(crate) fn run(&self, job: &Job<'_>, sink: impl FnMut(usize, &[u8])) -> Result<RunReport> {
        self.stream(job, Work::Kernel, sink)
    }

    /// [`Gpu::run`] with `work` on the device per chunk.
    pub(super) fn stream(
        &self,
        job: &Job<'_>,
        work: Work,
        mut sink: impl FnMut(usize, &[u8]),
    ) -> Result<RunReport> {
        let mut report = RunReport {
            first_bad: None,
            max_value: 0.0,
            count: 0,
        };
        if job.n == 0 {
            return Ok(report);
        }
        let b_row = job.b.map_or(0, |b| b.1);
        let chunk = self.chunk_rows(job.a.1.max(b_row).max(job.out_row));
        let need = |row: usize| ((chunk * row) as u64).max(16).next_multiple_of(4);
        let capacity = [need(job.a.1), need(b_row), need(job.out_row)];
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        let Pool {
            sets,
            belt,
            built,
            depth,
        } = &mut *pool;
        let depth = (*depth).clamp(1, SETS);
        for slot in sets.iter_mut() {
            let fits = slot.as_ref().is_some_and(|s| {
                s.capacity
                    .iter()
                    .zip(&capacity)
                    .all(|(have, want)| have >= want)
            });
            // A set still holding a chunk of an earlier call that failed (its readback may be
            // mid-map) is rebuilt rather than drained into this call.
            let stale = slot.as_ref().is_some_and(|s| s.pending.is_some());
            if !fits || stale {
                let grown = match slot.as_ref() {
                    Some(s) => std::array::from_fn(|i| s.capacity[i].max(capacity[i])),
                    None => capacity,
                };
                *slot = Some(self.new_set(grown));
                *built += 1;
            }
        }
        let poison = if self.options.poison_outputs {
            vec![0xffu8; chunk * job.out_row]
        } else {
            Vec::new()
        };
        let groups_cap = self.report.max_workgroups.clamp(1, 65_535);
        let mut finish = |set: &mut BufferSet, report: &mut RunReport| -> Result<()> {
            let Some((index, first, rows)) = set.pending.take() else {
                return Ok(());
            };
            let bytes = (rows * job.out_row) as u64;
            let slice = set.readback.slice(..16 + bytes);
            {
                let view = self.map_read(slice, index)?;
                let status: Status = bytemuck::pod_read_unaligned(&view[..16]);
                if status.first_bad != u32::MAX && report.first_bad.is_none() {
                    report.first_bad = Some(first + status.first_bad as usize);
                }
                report.max_value = report.max_value.max(f32::from_bits(status.max_bits));
                report.count += status.count as u64;
                sink(first, &view[16..]);
            }
            set.readback.unmap();
            Ok(())
        };
        let mut start = 0;
        let mut turn = 0;
        while start < job.n {
            let rows = chunk.min(job.n - start);
            let set = sets[turn % depth].as_mut().expect("allocated above");
            // Read back by the previous turn's wait in steady state; a call with fewer chunks
            // than sets never waits here.
            finish(set, &mut report)?;
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some(job.kernel.file()),
                });
            let mut upload = |target: &wgpu::Buffer, data: &[u8]| {
                let size =
                    wgpu::BufferSize::new(data.len() as u64).expect("a chunk has at least one row");
                host_copy::copy_in(
                    belt.write_buffer(&mut encoder, target, 0, size).slice(..),
                    data,
                );
            };
            upload(&set.a, &job.a.0[start * job.a.1..(start + rows) * job.a.1]);
            if let Some((b, row)) = job.b {
                upload(&set.b, &b[start * row..(start + rows) * row]);
            }
            if self.options.poison_outputs {
                upload(&set.out, &poison[..rows * job.out_row]);
            }
            let params = Params {
                n: rows as u32,
                ..job.params
            };
            upload(&set.params, bytemuck::bytes_of(&params));
            upload(&set.status, bytemuck::bytes_of(&Status::INITIAL));
            belt.finish();
            let out_bytes = (rows * job.out_row) as u64;
            match work {
                Work::Kernel => {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some(job.kernel.file()),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(self.pipeline(job.kernel));
                    pass.set_bind_group(0, &set.bind_group, &[]);
                    let groups = (rows as u32).div_ceil(WORKGROUP).clamp(1, groups_cap);
                    pass.dispatch_workgroups(groups, 1, 1);
                }
                Work::CopyOnly => {}
            }
            encoder.copy_buffer_to_buffer(&set.status, 0, &set.readback, 0, 16);
            // Without a kernel the input goes straight to the readback: the engine's copies,
            // none added.
            let result = match work {
                Work::Kernel => &set.out,
                Work::CopyOnly => &set.a,
            };
            encoder.copy_buffer_to_buffer(result, 0, &set.readback, 16, out_bytes);
            let index = self.queue.submit([encoder.finish()]);
            belt.recall();
            set.pending = Some((index, start, rows));
            // While this chunk and the one before it run, read back the oldest in flight, which
            // frees the set the next turn takes.
            if let Some(oldest) = sets[(turn + 1) % depth].as_mut() {
                finish(oldest, &mut report)?;
            }
            start += rows;
            turn += 1;
        }
        // The rest in submission order (the sink sees chunks in order).
        for i in 1..=depth {
            if let Some(set) = sets[(turn + i) % depth].as_mut() {
                finish(set, &mut report)?;
            }
        }
        self.device_error()?;
        Ok(report)
    }
}
