//! Orientation integration on the GPU: the prefix product `q_k = q_{k−1} ⊗ dq_k` (body frame) or
//! `q_k = dq_k ⊗ q_{k−1}` (world frame) as a three-pass scan — block totals, a scan of the totals
//! seeded with the orientation before the chunk, then a down-sweep — each its own dispatch, so no
//! workgroup ever waits on another. Rates can be turned into increments inside the passes, with
//! one time step or each rate's own (uploaded beside the rates as df32 pairs). A stream longer than
//! one chunk continues with the carried orientation, which stays on the device. Every running
//! orientation is double-f32 (shaders/df32.wgsl), so the result is limited by the f32 inputs and
//! not by an f32 chain; the outputs are rounded to f32 once.

use glam::{Quat, Vec3};

use super::kernels::{Kernel, Params, Status};
use super::{Gpu, WORKGROUP};
use crate::convention::Frame;
use crate::cpu::f32 as cpu;
use crate::error::{Result, check_len, check_positive};

/// Elements per thread (`ITEMS` in shaders/scan_common.wgsl).
const SCAN_ITEMS: usize = 16;
/// Elements per workgroup block.
pub(super) const BLOCK: usize = WORKGROUP as usize * SCAN_ITEMS;
/// Blocks whose totals one workgroup scans in pass 2, hence the largest chunk (16,777,216 rows; the binding limit is often lower).
pub(super) const MAX_BLOCKS: usize = WORKGROUP as usize * SCAN_ITEMS;

/// The scan's device buffers, kept and reused across calls (grown when a call needs more).
pub(super) struct ScanBuffers {
    rows: usize,
    /// Whether `steps` holds `rows` steps (else it is a 16-byte placeholder for the binding).
    stepped: bool,
    pub(super) input: wgpu::Buffer,
    steps: wgpu::Buffer,
    /// Bound in `bind_group` only; kept here so the pool's ownership of it is plain.
    _partials: wgpu::Buffer,
    pub(super) out: wgpu::Buffer,
    pub(super) status: wgpu::Buffer,
    pub(super) carry: wgpu::Buffer,
    pub(super) params: wgpu::Buffer,
    pub(super) readback: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
}

/// What the scan reads: increments, rates with their time step, or rates with one step each.
#[derive(Clone, Copy)]
enum ScanInput<'a> {
    Increments(&'a [Quat]),
    Rates(&'a [Vec3], f32),
    Stepped(&'a [Vec3], &'a [f64]),
}

impl ScanInput<'_> {
    fn len(&self) -> usize {
        match self {
            ScanInput::Increments(q) => q.len(),
            ScanInput::Rates(w, _) | ScanInput::Stepped(w, _) => w.len(),
        }
    }

    fn bytes(&self, start: usize, rows: usize) -> &[u8] {
        match self {
            ScanInput::Increments(q) => bytemuck::cast_slice(&q[start..start + rows]),
            ScanInput::Rates(w, _) | ScanInput::Stepped(w, _) => {
                bytemuck::cast_slice(&w[start..start + rows])
            }
        }
    }

    /// The increments of rows `range` on the CPU, rounded as the kernel rounds them (ω·dt_k
    /// once, as `imu::integrate_steps` does).
    fn increments_on_cpu(&self, range: std::ops::Range<usize>, out: &mut [Quat]) -> Result<()> {
        match *self {
            ScanInput::Increments(dq) => {
                out.copy_from_slice(&dq[range]);
                Ok(())
            }
            ScanInput::Rates(w, dt) => cpu::gyro_to_delta(&w[range], dt, out),
            ScanInput::Stepped(w, steps) => {
                let scaled: Vec<Vec3> = w[range.clone()]
                    .iter()
                    .zip(&steps[range])
                    .map(|(w, &dt)| *w * dt as f32)
                    .collect();
                cpu::gyro_to_delta(&scaled, 1.0, out)
            }
        }
    }
}

/// Bytes per uploaded time step: a df32 pair.
pub(super) const STEP_BYTES: u64 = 8;

/// Writes `steps` as df32 pairs (f32 rounding, then the remainder) into a staging view of
/// `STEP_BYTES · steps.len()` bytes (converted in pieces on the stack: the view is write-only,
/// and no chunk-sized copy is made).
pub(super) fn write_steps(view: &mut wgpu::BufferViewMut, steps: &[f64]) {
    const PIECE: usize = 1024;
    let mut piece = [0.0f32; 2 * PIECE];
    for (i, part) in steps.chunks(PIECE).enumerate() {
        for (p, &s) in piece.chunks_exact_mut(2).zip(part) {
            let (hi, lo) = super::kernels::split_f64(s);
            p[0] = hi;
            p[1] = lo;
        }
        let at = 8 * PIECE * i;
        view.slice(at..at + 8 * part.len())
            .copy_from_slice(bytemuck::cast_slice(&piece[..2 * part.len()]));
    }
}

/// A unit orientation as the scan's df32 pair (normalized in f64, then split), 32 bytes.
pub(super) fn quat_pair(q: glam::DQuat) -> [Quat; 2] {
    let q = q.normalize();
    let hi = q.as_quat();
    [hi, (q - hi.as_dquat()).as_quat()]
}

/// The three passes of one chunk's scan over `blocks` blocks.
pub(super) fn scan_passes(
    group: &wgpu::BindGroup,
    blocks: usize,
) -> [(Kernel, &wgpu::BindGroup, u32); 3] {
    [
        (Kernel::ScanReduce, group, blocks as u32),
        (Kernel::ScanPartials, group, 1),
        (Kernel::ScanDownsweep, group, blocks as u32),
    ]
}

impl Gpu {
    /// Buffers for chunks of `rows` rows; `stepped`: with room for one step per row.
    pub(super) fn scan_buffers(&self, rows: usize, stepped: bool) -> ScanBuffers {
        let storage = |label, size: u64| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let input = storage("scan input", 16 * rows as u64);
        let steps = storage(
            "scan steps",
            if stepped {
                STEP_BYTES * rows as u64
            } else {
                16
            },
        );
        // Block totals and the carry are df32 pairs: two vec4 each.
        let partials = storage("scan partials", 32 * MAX_BLOCKS as u64);
        let out = storage("scan out", 16 * rows as u64);
        let status = storage("scan status", 16);
        let carry = storage("scan carry", 32);
        let params = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scan params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scan readback"),
            size: 16 + 16 * rows as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [
            (0, &params),
            (1, &input),
            (2, &partials),
            (3, &out),
            (4, &status),
            (5, &carry),
            (6, &steps),
        ]
        .into_iter()
        .map(|(binding, buffer)| wgpu::BindGroupEntry {
            binding,
            resource: buffer.as_entire_binding(),
        })
        .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quatflux scan"),
            layout: &self.scan_layout,
            entries: &entries,
        });
        ScanBuffers {
            rows,
            stepped,
            input,
            steps,
            _partials: partials,
            out,
            status,
            carry,
            params,
            readback,
            bind_group,
        }
    }

    /// Integrates orientation increments: row k of `out` is the orientation after sample k,
    /// `q_k = q_{k−1} ⊗ dq_k` ([`Frame::Body`]) or `q_k = dq_k ⊗ q_{k−1}` ([`Frame::World`]),
    /// from `q_{−1} = initial`, renormalized. Deterministic: the same input gives bit-identical
    /// output on the same adapter.
    ///
    /// # Errors
    /// As [`cpu::f32::prefix_product`](crate::cpu::f32::prefix_product), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn prefix_product(
        &self,
        dq: &[Quat],
        initial: Quat,
        frame: Frame,
        out: &mut [Quat],
    ) -> Result<()> {
        check_len("increments", dq.len(), "out", out.len())?;
        self.scan(ScanInput::Increments(dq), initial, frame, out)
    }

    /// Integrates angular rates (rad/s) into orientations in one pass over them: the increments
    /// (rotation of |ω_k|·dt about ω_k) are made inside the scan, then chained as
    /// [`Gpu::prefix_product`] chains them.
    ///
    /// # Errors
    /// As [`cpu::f32::gyro_to_delta`](crate::cpu::f32::gyro_to_delta) and
    /// [`cpu::f32::prefix_product`](crate::cpu::f32::prefix_product), plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn integrate_gyro(
        &self,
        omega: &[Vec3],
        dt: f32,
        initial: Quat,
        frame: Frame,
        out: &mut [Quat],
    ) -> Result<()> {
        check_positive("dt", dt)?;
        check_len("gyro", omega.len(), "out", out.len())?;
        self.scan(ScanInput::Rates(omega, dt), initial, frame, out)
    }

    /// [`Gpu::integrate_gyro`] with each rate's own time step `steps[k]` (seconds, used as f32
    /// on the device): `q_k = q_{k−1} ⊗ exp(ω_k·dt_k)` (body) or `exp(ω_k·dt_k) ⊗ q_{k−1}`
    /// (world), the contract of [`crate::imu::f32::integrate_steps`].
    ///
    /// # Errors
    /// As [`crate::imu::f32::integrate_steps`], plus [`Error::Gpu`](crate::Error::Gpu).
    pub fn integrate_gyro_steps(
        &self,
        omega: &[Vec3],
        steps: &[f64],
        initial: Quat,
        frame: Frame,
        out: &mut [Quat],
    ) -> Result<()> {
        crate::imu::check_steps_at(steps, "omega", omega.len(), 0)?;
        check_len("gyro", omega.len(), "out", out.len())?;
        self.scan(ScanInput::Stepped(omega, steps), initial, frame, out)
    }

    fn scan(
        &self,
        source: ScanInput<'_>,
        initial: Quat,
        frame: Frame,
        out: &mut [Quat],
    ) -> Result<()> {
        cpu::check_quat("initial", 0, initial)?;
        let n = source.len();
        let limit = (self.report.max_binding / 16) as usize;
        let chunk = (MAX_BLOCKS * BLOCK)
            .min(limit)
            .min(self.options.chunk_rows.unwrap_or(usize::MAX))
            .max(1);
        let stepped = matches!(source, ScanInput::Stepped(..));
        let mut slot = self.scan.lock().unwrap_or_else(|p| p.into_inner());
        if slot
            .as_ref()
            .is_none_or(|b| b.rows < chunk.min(n.max(1)) || (stepped && !b.stepped))
        {
            // A call with steps keeps the room for them, so calls of both kinds share buffers.
            let keep = slot.as_ref().is_some_and(|b| b.stepped);
            *slot = Some(self.scan_buffers(chunk.min(n.max(1)), stepped || keep));
        }
        let bufs = slot.as_mut().expect("allocated above");
        let world = matches!(frame, Frame::World);
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        let belt = &mut pool.belt;
        let mut start = 0;
        while start < n {
            let rows = chunk.min(n - start);
            let blocks = rows.div_ceil(BLOCK);
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("prefix product"),
                });
            if let ScanInput::Stepped(_, steps) = source {
                let size = wgpu::BufferSize::new(STEP_BYTES * rows as u64).expect("non-empty");
                write_steps(
                    &mut belt.write_buffer(&mut encoder, &bufs.steps, 0, size),
                    &steps[start..start + rows],
                );
            }
            let mut upload = |target: &wgpu::Buffer, data: &[u8]| {
                let size = wgpu::BufferSize::new(data.len() as u64).expect("non-empty");
                belt.write_buffer(&mut encoder, target, 0, size)
                    .copy_from_slice(data);
            };
            upload(&bufs.input, source.bytes(start, rows));
            let params = match source {
                ScanInput::Increments(_) => Params::scan(rows, blocks, None, world),
                ScanInput::Rates(_, dt) => Params::scan(rows, blocks, Some(dt), world),
                ScanInput::Stepped(..) => Params::scan_steps(rows, blocks, world),
            };
            upload(&bufs.params, bytemuck::bytes_of(&params));
            upload(&bufs.status, bytemuck::bytes_of(&Status::INITIAL));
            if start == 0 {
                let pair = quat_pair(initial.as_dquat());
                upload(&bufs.carry, bytemuck::cast_slice(&pair));
            }
            belt.finish();
            self.encode_passes(&mut encoder, &scan_passes(&bufs.bind_group, blocks));
            encoder.copy_buffer_to_buffer(&bufs.status, 0, &bufs.readback, 0, 16);
            encoder.copy_buffer_to_buffer(&bufs.out, 0, &bufs.readback, 16, 16 * rows as u64);
            let index = self.queue.submit([encoder.finish()]);
            belt.recall();
            let slice = bufs.readback.slice(..16 + 16 * rows as u64);
            let first_bad = {
                let view = self.map_read(slice, index)?;
                let status: Status = bytemuck::pod_read_unaligned(&view[..16]);
                bytemuck::cast_slice_mut::<Quat, u8>(&mut out[start..start + rows])
                    .copy_from_slice(&view[16..]);
                status.first_bad
            };
            bufs.readback.unmap();
            self.device_error()?;
            if first_bad != u32::MAX {
                let r = start + first_bad as usize;
                let verdict = match source {
                    ScanInput::Increments(dq) => cpu::prefix_product_sequential(
                        &dq[r..=r],
                        Quat::IDENTITY,
                        frame,
                        &mut [Quat::IDENTITY],
                    ),
                    _ => source.increments_on_cpu(r..r + 1, &mut [Quat::IDENTITY]),
                };
                verdict.map_err(|e| e.offset_row(r))?;
                // The CPU finds the row fine (a GPU artefact): the whole call on the CPU.
                drop(pool);
                return match source {
                    ScanInput::Increments(dq) => cpu::prefix_product(dq, initial, frame, out),
                    ScanInput::Rates(w, dt) => cpu::integrate_gyro(w, dt, initial, frame, out),
                    ScanInput::Stepped(w, s) => {
                        crate::imu::f32::integrate_steps(w, s, initial, frame, out)
                    }
                };
            }
            start += rows;
        }
        Ok(())
    }
}
