//! The buffers the elementwise dispatch reuses across calls: [`SETS`] chunk sets and the
//! staging belt that uploads into them.

use super::kernels::Params;
use super::{CHUNK_BYTES, Gpu};

/// Chunk sets of the elementwise dispatch: chunk k + 1 (and k + 2) is uploaded and submitted
/// before chunk k is read back, so the device always has a chunk queued while the host copies.
pub(super) const SETS: usize = 3;

/// One set of pooled buffers: a chunk's inputs, output, status and readback, and their bind group.
pub(super) struct BufferSet {
    pub(super) capacity: [u64; 3], // bytes of a, b, out
    pub(super) a: wgpu::Buffer,
    pub(super) b: wgpu::Buffer,
    pub(super) out: wgpu::Buffer,
    pub(super) params: wgpu::Buffer,
    pub(super) status: wgpu::Buffer,
    pub(super) readback: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
    /// Submission of the chunk in flight in this set.
    pub(super) pending: Option<(wgpu::SubmissionIndex, usize, usize)>, // (index, first row, rows)
}

/// The buffers reused across calls: the chunk sets and the staging belt that uploads into them
/// (`queue.write_buffer` would allocate a staging buffer per call).
pub(super) struct Pool {
    pub(super) sets: [Option<BufferSet>; SETS],
    pub(super) belt: wgpu::util::StagingBelt,
    /// Sets of buffers built by the pooled drivers (elementwise and IMU) since the context was
    /// made.
    pub(super) built: u64,
    /// Chunks the elementwise driver keeps in flight, 1 to [`SETS`] (measurements set 2 to
    /// compare with the two-set driver).
    pub(super) depth: usize,
}

impl Pool {
    /// An empty pool whose belt stages in pieces of [`CHUNK_BYTES`].
    pub(super) fn new(device: &wgpu::Device) -> Pool {
        Pool {
            sets: Default::default(),
            belt: wgpu::util::StagingBelt::new(device.clone(), CHUNK_BYTES),
            built: 0,
            depth: SETS,
        }
    }
}

impl Gpu {
    /// How many sets of device buffers (with their bind groups) the elementwise and IMU drivers
    /// have built since this context was made: a call that finds its buffers pooled adds none,
    /// so a repeated call of the same size leaves it unchanged.
    pub fn pooled_builds(&self) -> u64 {
        self.pool.lock().unwrap_or_else(|p| p.into_inner()).built
    }

    /// Keeps `chunks` (1 to 3, clamped) chunks of an elementwise call in flight: 3 by default; 2
    /// is the two-set driver this replaced, for before/after measurements in one process; 1
    /// waits for each chunk before the next is uploaded.
    #[doc(hidden)]
    pub fn set_chunks_in_flight(&self, chunks: usize) {
        self.pool.lock().unwrap_or_else(|p| p.into_inner()).depth = chunks.clamp(1, SETS);
    }

    /// Rows per chunk for rows of these sizes: within one binding and CHUNK_BYTES.
    pub(super) fn chunk_rows(&self, row_bytes: usize) -> usize {
        let limit = self.report.max_binding.min(CHUNK_BYTES) / row_bytes as u64;
        let rows = self
            .options
            .chunk_rows
            .map_or(limit, |r| (r as u64).min(limit));
        rows.max(1) as usize
    }

    pub(super) fn new_set(&self, capacity: [u64; 3]) -> BufferSet {
        let storage = |label, size| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let a = storage("a", capacity[0]);
        let b = storage("b", capacity[1]);
        let out = storage("out", capacity[2]);
        let status = storage("status", 16);
        let params = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // Never MAP_WRITE on a readback buffer: it would land in memory the CPU reads slowly.
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: 16 + capacity[2],
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quatflux elementwise"),
            layout: &self.layout,
            entries: &[
                entry(0, &params),
                entry(1, &a),
                entry(2, &b),
                entry(3, &out),
                entry(4, &status),
            ],
        });
        BufferSet {
            capacity,
            a,
            b,
            out,
            params,
            status,
            readback,
            bind_group,
            pending: None,
        }
    }
}
