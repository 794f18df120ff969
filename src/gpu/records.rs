//! The driver of the one-recording-per-thread kernels (the orientation filters, the batched IMU
//! pipeline): each thread walks one recording's samples in order from its state, the states
//! carried from call to call.
//!
//! The recordings are sorted by length (longest first) and cut into groups; a group is streamed
//! in windows of time steps, its samples time-major (sample t of the group's recording j at row
//! `bases[t] + j`, the rows of step t holding only the recordings still running then, which the
//! sort makes a prefix), so that neighbouring threads read neighbouring rows. A group's states
//! are uploaded with its first window, stay on the device across its windows, and are read back
//! once, with its last. Windows are sized in bytes (at least 256 steps, or the whole group when
//! shorter), packed straight into a mapped upload buffer and double-buffered: window k + 1 is
//! packed and submitted before window k is read back. The buffers are pooled across calls.
//!
//! Mid-call states: [`Gpu::per_recording_observed`] also reads a group's states back after each
//! of its windows and hands them to an observer (recording, samples of it consumed so far in
//! this call, state), so a caller streaming a long recording can checkpoint or watch it without
//! cutting the call into pieces; without an observer the states cross the bus once per group.

use super::Gpu;
use super::kernels::{Kernel, Params};
use crate::error::{Error, Result};

/// Bytes of one window's samples (or results) at most, when the binding limit allows.
const WINDOW_BYTES: u64 = 32 << 20;
/// Time steps per window at least (unless the group is shorter): fewer would make a dispatch
/// per handful of samples.
const MIN_STEPS: usize = 256;
/// Threads per workgroup of these kernels (`@workgroup_size(64)`).
const WORKGROUP: usize = 64;
/// Time steps per dispatch at most: llvmpipe and lavapipe end any shader loop after 65,535
/// iterations (gallivm's guard against endless loops; measured here: a 100,000-sample
/// recording stopped at sample 65,535), so longer recordings go in several windows.
pub(super) const MAX_WINDOW: usize = 1 << 15;
/// Bytes of the parameters at the head of an upload (a multiple of 16).
const PARAMS_BYTES: u64 = std::mem::size_of::<Params>().next_multiple_of(16) as u64;

/// One run of a per-recording kernel.
pub(super) struct PerRecording<'a> {
    pub kernel: Kernel,
    /// The kernel's parameters (`n`, the recordings of a group, and `k`, the steps of a window,
    /// are set here).
    pub params: Params,
    /// R + 1 sample offsets.
    pub offsets: &'a [usize],
    /// f32 values per sample in, per sample out, per recording of state (a multiple of 4).
    pub in_width: usize,
    pub out_width: usize,
    pub state_width: usize,
    /// Values every thread reads (binding 6: a kernel's coefficients), or none.
    pub constants: &'a [f32],
}

/// Byte sizes of a window's buffers.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Caps {
    samples: u64,
    out: u64,
    bases: u64,
    states: u64,
    constants: u64,
}

impl Caps {
    fn holds(&self, other: &Caps) -> bool {
        self.samples >= other.samples
            && self.out >= other.out
            && self.bases >= other.bases
            && self.states >= other.states
            && self.constants >= other.constants
    }

    fn max(&self, other: &Caps) -> Caps {
        Caps {
            samples: self.samples.max(other.samples),
            out: self.out.max(other.out),
            bases: self.bases.max(other.bases),
            states: self.states.max(other.states),
            constants: self.constants.max(other.constants),
        }
    }

    /// Offsets in an upload: parameters, bases, states, samples.
    fn upload_at(&self) -> [u64; 3] {
        [
            PARAMS_BYTES,
            PARAMS_BYTES + self.bases,
            PARAMS_BYTES + self.bases + self.states,
        ]
    }
}

/// The buffers of one window in flight.
struct WindowSet {
    /// Parameters, bases, states (a group's first window) and samples, packed on the host.
    upload: wgpu::Buffer,
    /// Whether `upload` is mapped for writing.
    mapped: bool,
    params: wgpu::Buffer,
    samples: wgpu::Buffer,
    bases: wgpu::Buffer,
    out: wgpu::Buffer,
    /// Results, then the states (a group's last window).
    readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// The pooled buffers of the per-recording driver: two window sets and the group's states.
pub(super) struct RecordsBuffers {
    caps: Caps,
    states: wgpu::Buffer,
    /// Binding 6: the job's constants.
    constants: wgpu::Buffer,
    sets: [WindowSet; 2],
}

/// A group of recordings (`order[start..start + len]`, longest first) and its steps per window.
#[derive(Clone, Copy)]
struct Group {
    start: usize,
    len: usize,
    steps: usize,
}

/// The groups of recordings of lengths `lens` (longest first) for windows of `budget` samples.
fn plan(lens: &[usize], budget: usize) -> Vec<Group> {
    let mut groups = Vec::new();
    let mut start = 0;
    while start < lens.len() {
        let longest = lens[start];
        let min_steps = MIN_STEPS.min(longest);
        let len = (budget / min_steps).clamp(1, lens.len() - start);
        let steps = (budget / len).max(min_steps).min(MAX_WINDOW).min(longest);
        groups.push(Group { start, len, steps });
        start += len;
    }
    groups
}

/// A window submitted and not yet read back.
struct Pending {
    index: wgpu::SubmissionIndex,
    group: Group,
    t0: usize,
    bases: Vec<u32>,
    last: bool,
    /// Whether the group's states were copied back after this window (its last, or every one
    /// when observed).
    states_back: bool,
}

/// What an observer of a per-recording run is handed after each window: the recording (the
/// caller's index), how many of its samples this call has consumed, and its `state_width`
/// state values after them.
pub(super) type Observer<'o> = &'o mut dyn FnMut(usize, usize, &[f32]);

impl Gpu {
    /// Runs `job`: `fill(r, k, row)` writes the `in_width` inputs of sample `k` of recording `r`;
    /// `states` holds `state_width` values per recording (read and updated); `out` receives
    /// `out_width` values per sample, packed as the inputs.
    pub(super) fn per_recording(
        &self,
        job: &PerRecording<'_>,
        fill: impl Fn(usize, usize, &mut [f32]),
        states: &mut [f32],
        out: &mut [f32],
    ) -> Result<()> {
        self.per_recording_observed(job, fill, states, out, None)
    }

    /// [`Gpu::per_recording`], and with `observe`, each running recording's state read back
    /// after every window of its group and handed to it (see [`Observer`]), in window order: a
    /// recording's states arrive with increasing sample counts, the last equal to its length.
    pub(super) fn per_recording_observed(
        &self,
        job: &PerRecording<'_>,
        fill: impl Fn(usize, usize, &mut [f32]),
        states: &mut [f32],
        out: &mut [f32],
        mut observe: Option<Observer<'_>>,
    ) -> Result<()> {
        let r_total = job.offsets.len().saturating_sub(1);
        let len = |r: usize| job.offsets[r + 1] - job.offsets[r];
        // Recordings without samples keep their states and are not sent.
        let mut order: Vec<usize> = (0..r_total).filter(|&r| len(r) > 0).collect();
        order.sort_by_key(|&r| std::cmp::Reverse(len(r)));
        let lens: Vec<usize> = order.iter().map(|&r| len(r)).collect();
        let (iw, ow, sw) = (job.in_width, job.out_width, job.state_width);
        let widest = 4 * iw.max(ow) as u64;
        let budget = (self.report.max_binding.min(WINDOW_BYTES) / widest) as usize;
        let budget = budget
            .min(self.options.chunk_rows.unwrap_or(usize::MAX))
            .max(1);
        let groups = plan(&lens, budget);
        let Some(caps) = groups
            .iter()
            .map(|g| {
                let rows = (g.len * g.steps) as u64;
                Caps {
                    samples: (4 * iw as u64 * rows).next_multiple_of(16),
                    out: (4 * ow as u64 * rows).next_multiple_of(16),
                    bases: (4 * (g.steps as u64 + 1)).next_multiple_of(16),
                    states: (4 * (sw * g.len) as u64).next_multiple_of(16),
                    constants: (4 * job.constants.len() as u64).next_multiple_of(16),
                }
            })
            .reduce(|a, b| a.max(&b))
        else {
            return Ok(());
        };
        let mut pooled = self.records.lock().unwrap_or_else(|p| p.into_inner());
        if !pooled.as_ref().is_some_and(|b| b.caps.holds(&caps)) {
            let caps = pooled.as_ref().map_or(caps, |b| b.caps.max(&caps));
            *pooled = None;
            *pooled = Some(self.records_buffers(caps));
        }
        // Taken out of the pool while in use: a call that fails midway drops them (a window may
        // be left in flight, an upload half mapped), and the next call builds fresh ones.
        let mut taken = pooled.take().expect("allocated above");
        let bufs = &mut taken;
        if !job.constants.is_empty() {
            // Staged by the queue ahead of the first window's commands.
            self.queue
                .write_buffer(&bufs.constants, 0, bytemuck::cast_slice(job.constants));
        }
        let mut pending: [Option<Pending>; 2] = [None, None];
        let mut window = 0;
        let mut params = job.params;
        let mut scratch: Vec<f32> = Vec::new();
        for group in &groups {
            // Recordings of the group running at the current step: a prefix (longest first).
            let mut running = group.len;
            let mut t0 = 0;
            while t0 < lens[group.start] {
                let steps = group.steps.min(lens[group.start] - t0);
                let (first, last) = (t0 == 0, t0 + steps == lens[group.start]);
                let s = window % 2;
                window += 1;
                if let Some(p) = pending[s].take() {
                    self.finish_window(job, bufs, s, p, &order, states, out, &mut observe)?;
                }
                let set = &mut bufs.sets[s];
                if !set.mapped {
                    self.map_upload(&set.upload, None)?;
                    set.mapped = true;
                }
                let mut bases = Vec::with_capacity(steps + 1);
                bases.push(0u32);
                for t in t0..t0 + steps {
                    while running > 0 && lens[group.start + running - 1] <= t {
                        running -= 1;
                    }
                    bases.push(bases.last().expect("one") + running as u32);
                }
                let rows = *bases.last().expect("one") as usize;
                params.n = group.len as u32;
                params.k = steps as u32;
                let [at_bases, at_states, at_samples] = bufs.caps.upload_at();
                {
                    let mut view = set
                        .upload
                        .slice(..)
                        .get_mapped_range_mut()
                        .map_err(|e| Error::Gpu(format!("writing the upload: {e}")))?;
                    // The view is write-only (mapped memory may be write-combining): each piece
                    // is assembled in `scratch` and copied in once.
                    view.slice(..std::mem::size_of::<Params>())
                        .copy_from_slice(bytemuck::bytes_of(&params));
                    let b = at_bases as usize;
                    view.slice(b..b + 4 * bases.len())
                        .copy_from_slice(bytemuck::cast_slice(&bases));
                    if first {
                        scratch.clear();
                        for &r in &order[group.start..group.start + group.len] {
                            scratch.extend_from_slice(&states[r * sw..(r + 1) * sw]);
                        }
                        let at = at_states as usize;
                        view.slice(at..at + 4 * scratch.len())
                            .copy_from_slice(bytemuck::cast_slice(&scratch));
                    }
                    for (t, w) in bases.windows(2).enumerate() {
                        let (a, b) = (w[0] as usize, w[1] as usize);
                        scratch.clear();
                        scratch.resize(iw * (b - a), 0.0);
                        for (j, x) in scratch.chunks_exact_mut(iw).enumerate() {
                            fill(order[group.start + j], t0 + t, x);
                        }
                        let at = at_samples as usize + 4 * iw * a;
                        view.slice(at..at + 4 * scratch.len())
                            .copy_from_slice(bytemuck::cast_slice(&scratch));
                    }
                }
                set.upload.unmap();
                set.mapped = false;
                let mut encoder =
                    self.device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some(job.kernel.file()),
                        });
                let copy = |e: &mut wgpu::CommandEncoder, to: &wgpu::Buffer, at, bytes| {
                    e.copy_buffer_to_buffer(&set.upload, at, to, 0, bytes)
                };
                copy(&mut encoder, &set.params, 0, PARAMS_BYTES);
                copy(&mut encoder, &set.bases, at_bases, 4 * bases.len() as u64);
                if first {
                    copy(
                        &mut encoder,
                        &bufs.states,
                        at_states,
                        (4 * sw * group.len) as u64,
                    );
                }
                copy(
                    &mut encoder,
                    &set.samples,
                    at_samples,
                    (4 * iw * rows) as u64,
                );
                let workgroups = group
                    .len
                    .div_ceil(WORKGROUP)
                    .min(self.report.max_workgroups.clamp(1, 65_535) as usize);
                self.encode_passes(
                    &mut encoder,
                    &[(job.kernel, &set.bind_group, workgroups as u32)],
                );
                encoder.copy_buffer_to_buffer(
                    &set.out,
                    0,
                    &set.readback,
                    0,
                    (4 * ow * rows) as u64,
                );
                let states_back = last || observe.is_some();
                if states_back {
                    let bytes = (4 * sw * group.len) as u64;
                    encoder.copy_buffer_to_buffer(
                        &bufs.states,
                        0,
                        &set.readback,
                        bufs.caps.out,
                        bytes,
                    );
                }
                let index = self.queue.submit([encoder.finish()]);
                pending[s] = Some(Pending {
                    index,
                    group: *group,
                    t0,
                    bases,
                    last,
                    states_back,
                });
                t0 += steps;
            }
        }
        // The older of the two windows in flight first.
        for s in [window % 2, (window + 1) % 2] {
            if let Some(p) = pending[s].take() {
                self.finish_window(job, bufs, s, p, &order, states, out, &mut observe)?;
            }
        }
        *pooled = Some(taken);
        Ok(())
    }

    /// Waits for window `p` in set `s`, scatters its results (and, after a group's last window,
    /// its states) into the caller's order, hands the states to `observe` when they came back,
    /// and maps the set's upload again.
    #[expect(clippy::too_many_arguments)]
    fn finish_window(
        &self,
        job: &PerRecording<'_>,
        bufs: &mut RecordsBuffers,
        s: usize,
        p: Pending,
        order: &[usize],
        states: &mut [f32],
        out: &mut [f32],
        observe: &mut Option<Observer<'_>>,
    ) -> Result<()> {
        let (ow, sw) = (job.out_width, job.state_width);
        let set = &mut bufs.sets[s];
        // Mapped for the next window by the same wait as the readback.
        let (tx, rx) = std::sync::mpsc::channel();
        set.upload
            .slice(..)
            .map_async(wgpu::MapMode::Write, move |r| {
                let _ = tx.send(r);
            });
        let rows = *p.bases.last().expect("one") as usize;
        let out_bytes = (4 * ow * rows) as u64;
        let state_bytes = if p.states_back {
            (4 * sw * p.group.len) as u64
        } else {
            0
        };
        let end = if p.states_back {
            bufs.caps.out + state_bytes
        } else {
            out_bytes
        };
        {
            let view = self.map_read(
                set.readback.slice(..end.next_multiple_of(8)),
                p.index.clone(),
            )?;
            let values: &[f32] = bytemuck::cast_slice(&view);
            for (t, w) in p.bases.windows(2).enumerate() {
                let rows = &values[ow * w[0] as usize..ow * w[1] as usize];
                for (j, v) in rows.chunks_exact(ow).enumerate() {
                    let at = ow * (job.offsets[order[p.group.start + j]] + p.t0 + t);
                    out[at..at + ow].copy_from_slice(v);
                }
            }
            if p.states_back {
                let s0 = bufs.caps.out as usize / 4;
                let words = &values[s0..s0 + sw * p.group.len];
                // Samples of every recording consumed after this window (a shorter one stops
                // at its length; one that ended before the window is not reported again).
                let end = p.t0 + p.bases.len() - 1;
                for (j, w) in words.chunks_exact(sw).enumerate() {
                    let r = order[p.group.start + j];
                    if p.last {
                        states[r * sw..(r + 1) * sw].copy_from_slice(w);
                    }
                    let len = job.offsets[r + 1] - job.offsets[r];
                    if let Some(f) = observe.as_mut().filter(|_| len > p.t0) {
                        f(r, len.min(end), w);
                    }
                }
            }
        }
        set.readback.unmap();
        self.map_upload_wait(rx, Some(p.index))?;
        set.mapped = true;
        Ok(())
    }

    /// Maps `upload` for writing and waits for it (`after`: the submission that last used it).
    fn map_upload(
        &self,
        upload: &wgpu::Buffer,
        after: Option<wgpu::SubmissionIndex>,
    ) -> Result<()> {
        let (tx, rx) = std::sync::mpsc::channel();
        upload.slice(..).map_async(wgpu::MapMode::Write, move |r| {
            let _ = tx.send(r);
        });
        self.map_upload_wait(rx, after)
    }

    fn map_upload_wait(
        &self,
        rx: std::sync::mpsc::Receiver<std::result::Result<(), wgpu::BufferAsyncError>>,
        after: Option<wgpu::SubmissionIndex>,
    ) -> Result<()> {
        let result = match rx.try_recv() {
            Ok(r) => r,
            Err(_) => {
                self.device
                    .poll(wgpu::PollType::Wait {
                        submission_index: after,
                        timeout: None,
                    })
                    .map_err(|e| Error::Gpu(format!("waiting for {}: {e}", self.report.name)))?;
                rx.recv()
                    .map_err(|_| Error::Gpu("upload mapping callback never ran".into()))?
            }
        };
        result.map_err(|e| Error::Gpu(format!("mapping the upload buffer: {e}")))?;
        self.device_error()
    }

    /// The pooled buffers for windows of sizes `caps`.
    fn records_buffers(&self, caps: Caps) -> RecordsBuffers {
        use wgpu::BufferUsages as U;
        let buffer = |label, size: u64, usage, mapped| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage,
                mapped_at_creation: mapped,
            })
        };
        let rw = U::STORAGE | U::COPY_DST | U::COPY_SRC;
        let states = buffer("records states", caps.states, rw, false);
        let status = buffer("records status", 16, rw, false);
        // Binding 6 of the scan layout: a job's constants (the filters read a sample's own
        // step from its row of samples, not from here).
        let constants = buffer("records constants", caps.constants, rw, false);
        let set = || {
            let upload_bytes = caps.upload_at()[2] + caps.samples;
            let upload = buffer(
                "records upload",
                upload_bytes,
                U::MAP_WRITE | U::COPY_SRC,
                true,
            );
            let params = buffer(
                "records params",
                PARAMS_BYTES,
                U::UNIFORM | U::COPY_DST,
                false,
            );
            let samples = buffer("records in", caps.samples, rw, false);
            let bases = buffer("records bases", caps.bases, rw, false);
            let out = buffer("records out", caps.out, rw, false);
            let readback = buffer(
                "records readback",
                caps.out + caps.states,
                U::MAP_READ | U::COPY_DST,
                false,
            );
            let entries: Vec<wgpu::BindGroupEntry<'_>> = [
                (0, &params),
                (1, &samples),
                (2, &bases),
                (3, &out),
                (4, &status),
                (5, &states),
                (6, &constants),
            ]
            .into_iter()
            .map(|(binding, b)| wgpu::BindGroupEntry {
                binding,
                resource: b.as_entire_binding(),
            })
            .collect();
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("quatflux per-recording"),
                layout: &self.scan_layout,
                entries: &entries,
            });
            WindowSet {
                upload,
                mapped: true,
                params,
                samples,
                bases,
                out,
                readback,
                bind_group,
            }
        };
        RecordsBuffers {
            caps,
            sets: [set(), set()],
            states,
            constants,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{MAX_WINDOW, MIN_STEPS, plan};

    #[test]
    fn groups_cover_every_recording_with_windows_of_at_least_256_steps() {
        // A million recordings of 64 samples: windows the whole recordings, the budget filled.
        let lens = vec![64; 1_000_000];
        let groups = plan(&lens, 1 << 20);
        assert_eq!(groups.iter().map(|g| g.len).sum::<usize>(), lens.len());
        assert_eq!(groups[0].len, (1 << 20) / 64);
        assert!(groups.iter().all(|g| g.steps == 64));
        // Long and short recordings, a small budget: never under 256 steps, never over the
        // shader's loop limit, the groups consecutive.
        let mut lens: Vec<usize> = (0..1000).map(|i| 1 + (i * 7919) % 100_000).collect();
        lens.sort_by(|a, b| b.cmp(a));
        let groups = plan(&lens, 1000);
        let mut next = 0;
        for g in &groups {
            assert_eq!(g.start, next);
            next += g.len;
            assert!(g.steps >= MIN_STEPS.min(lens[g.start]) && g.steps <= MAX_WINDOW);
        }
        assert_eq!(next, lens.len());
    }
}
