//! The per-group reductions on the GPU (`mean`, `align` and their per-group forms): the device
//! sums, the host solves. The rows, in group order ([`Groups`], gathered as they are uploaded),
//! are cut into tiles of at most [`TILE_ROWS`] rows of one group; one thread per tile adds its
//! rows' terms in df32 (`shaders/mean_partials.wgsl`, `shaders/align_partials.wgsl`) and writes
//! one partial; the host adds each group's partials in f64 and solves its small problem with
//! the CPU engine's f64 solver, so the answer is the CPU engine's up to the sums' rounding
//! (about 2^-44 of the terms' magnitudes instead of f64's 2^-53).
//!
//! A thread per tile rather than a workgroup: most groups are small (a point set per frame),
//! and a workgroup's tree reduction over a dozen rows would leave most of its threads idle; a
//! long group is many tiles, added on the host.
//!
//! What the sums cannot carry, the CPU engine decides for the whole call: a row it refuses (so
//! the error is its own, naming the row), a row outside the sums' range (see the shaders), a
//! group whose weights sum to 0. scipy's special cases of `align` (a single pair, an infinite
//! weight) need the rows themselves: those groups are solved by the CPU engine from their rows.

use std::ops::Range;

use glam::{Quat, Vec3};
use rayon::prelude::*;

use super::Gpu;
use super::kernels::{Kernel, Params, Status};
use crate::cpu::f32 as cpu;
use crate::cpu::groups::Groups;
use crate::error::{Error, Result};

/// Most rows of one tile (one thread's sequential df32 sum).
pub(super) const TILE_ROWS: usize = 64;
/// f32s of one tile's partial: value v as hi `[2v]`, lo `[2v + 1]`. Keep in sync with `PARTIAL`
/// in shaders/mean_partials.wgsl and shaders/align_partials.wgsl.
pub(super) const PARTIAL_FLOATS: usize = 24;
/// Values of a partial. mean: the upper triangle of `Σ wᵢ qᵢ qᵢᵀ / |qᵢ|²` (00 01 02 03 11 12 13
/// 22 23 33), then `Σ wᵢ`; align: `Σ wᵢ aᵢ bᵢᵀ` row-major, `Σ wᵢ (|aᵢ|² + |bᵢ|²)`, then the
/// count of infinite weights.
const VALUES: usize = 11;

/// One group's sums, in f64.
type Sums = [f64; VALUES];

/// One set of the reductions' device buffers; two alternate, so that a chunk's upload and sums
/// overlap the previous chunk's readback.
pub(super) struct GroupBuffers {
    /// Bytes of rows, weights, tiles, out.
    capacity: [u64; 4],
    pub(super) rows: wgpu::Buffer,
    weights: wgpu::Buffer,
    pub(super) tiles: wgpu::Buffer,
    out: wgpu::Buffer,
    pub(super) params: wgpu::Buffer,
    pub(super) status: wgpu::Buffer,
    /// Slot 5 of the scan layout, which these kernels do not use.
    _unused: wgpu::Buffer,
    readback: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
    /// The chunk in flight in this set: submission, first tile, tiles.
    pending: Option<(wgpu::SubmissionIndex, usize, usize)>,
}

/// The two buffer sets, kept across calls (grown when a call needs more).
#[derive(Default)]
pub(super) struct GroupPool {
    sets: [Option<GroupBuffers>; 2],
}

thread_local! {
    static ON_CPU: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// How many `mean`/`align` calls (and their per-group forms) made on this thread a GPU context
/// handed whole to the CPU engine: a refused or out-of-range row, weights summing to 0, an
/// input the sums do not serve (empty, mismatched, a single pair or an infinite weight without
/// groups). A diagnostic for tests and benchmarks, which check that the GPU did the work.
pub fn reductions_on_cpu() -> u64 {
    ON_CPU.with(|n| n.get())
}

/// What the kernel sums: quaternions (mean) or vector pairs (align).
#[derive(Clone, Copy)]
enum Terms<'a> {
    Mean(&'a [Quat]),
    Align(&'a [Vec3], &'a [Vec3]),
}

impl Terms<'_> {
    fn kernel(self) -> Kernel {
        match self {
            Terms::Mean(_) => Kernel::MeanPartials,
            Terms::Align(..) => Kernel::AlignPartials,
        }
    }

    /// Bytes of one row in the rows binding.
    fn row_bytes(self) -> usize {
        match self {
            Terms::Mean(_) => 16,
            Terms::Align(..) => 24,
        }
    }
}

/// Each group's rows cut into tiles: tile t is positions `starts[t] .. starts[t + 1]` of the
/// grouped order, all of group `group[t]`.
pub(super) struct Tiles {
    pub(super) starts: Vec<usize>,
    group: Vec<u32>,
}

impl Tiles {
    pub(super) fn of(groups: &Groups) -> Tiles {
        let mut tiles = Tiles {
            starts: Vec::new(),
            group: Vec::new(),
        };
        for (k, range) in groups.ranges.iter().enumerate() {
            for start in range.clone().step_by(TILE_ROWS) {
                tiles.starts.push(start);
                tiles.group.push(k as u32);
            }
        }
        tiles.starts.push(groups.ranges.last().map_or(0, |r| r.end));
        tiles
    }

    fn len(&self) -> usize {
        self.group.len()
    }

    /// Consecutive tiles in chunks of at most `rows` rows and `tiles` tiles (at least one tile).
    pub(super) fn chunks(&self, rows: usize, tiles: usize) -> Vec<Range<usize>> {
        let mut chunks = Vec::new();
        let mut first = 0;
        while first < self.len() {
            let mut end = first + 1;
            while end < self.len()
                && end - first < tiles
                && self.starts[end + 1] - self.starts[first] <= rows
            {
                end += 1;
            }
            chunks.push(first..end);
            first = end;
        }
        chunks
    }
}

/// Uploads the values at positions `range` of the grouped order into `target` at `offset`: one
/// slice copied when the groups are in row order, else gathered in pieces (the staging view is
/// write-only, and no copy of the whole input is made).
fn upload_grouped<T: bytemuck::Pod>(
    belt: &mut wgpu::util::StagingBelt,
    encoder: &mut wgpu::CommandEncoder,
    target: &wgpu::Buffer,
    offset: u64,
    values: &[T],
    groups: &Groups,
    range: Range<usize>,
) {
    let bytes = std::mem::size_of_val(&values[..range.len()]);
    let Some(size) = wgpu::BufferSize::new(bytes as u64) else {
        return;
    };
    let mut view = belt.write_buffer(encoder, target, offset, size);
    match &groups.order {
        None => view.copy_from_slice(bytemuck::cast_slice(&values[range])),
        Some(order) => {
            const PIECE: usize = 4096;
            let mut piece: Vec<T> = Vec::with_capacity(PIECE);
            let mut at = 0;
            for part in order[range].chunks(PIECE) {
                piece.clear();
                piece.extend(part.iter().map(|&row| values[row]));
                let b: &[u8] = bytemuck::cast_slice(&piece);
                view.slice(at..at + b.len()).copy_from_slice(b);
                at += b.len();
            }
        }
    }
}

impl Gpu {
    /// Counts a call handed to the CPU engine, then returns what `run` returns.
    fn on_cpu<T>(&self, run: impl FnOnce() -> T) -> T {
        ON_CPU.with(|n| n.set(n.get() + 1));
        run()
    }

    /// A buffer set of `capacity` bytes (rows, weights, tiles, out).
    pub(super) fn group_buffers(&self, capacity: [u64; 4]) -> GroupBuffers {
        let storage = |label, size: u64| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let rows = storage("groups rows", capacity[0]);
        let weights = storage("groups weights", capacity[1]);
        let tiles = storage("groups tiles", capacity[2]);
        let out = storage("groups out", capacity[3]);
        let status = storage("groups status", 16);
        let unused = storage("groups unused", 16);
        let params = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("groups params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("groups readback"),
            size: 16 + capacity[3],
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [
            (0, &params),
            (1, &rows),
            (2, &tiles),
            (3, &out),
            (4, &status),
            (5, &unused),
            (6, &weights),
        ]
        .into_iter()
        .map(|(binding, buffer)| wgpu::BindGroupEntry {
            binding,
            resource: buffer.as_entire_binding(),
        })
        .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quatflux groups"),
            layout: &self.scan_layout,
            entries: &entries,
        });
        GroupBuffers {
            capacity,
            rows,
            weights,
            tiles,
            out,
            params,
            status,
            _unused: unused,
            readback,
            bind_group,
            pending: None,
        }
    }

    /// Each group's sums (see [`VALUES`]), or `None` when the kernel flagged a row the CPU engine
    /// must decide (one it refuses, or one outside the sums' range).
    fn group_sums(
        &self,
        terms: Terms<'_>,
        weights: Option<&[f32]>,
        groups: &Groups,
    ) -> Result<Option<Vec<Sums>>> {
        let tiles = Tiles::of(groups);
        let mut sums = vec![[0.0f64; VALUES]; groups.labels.len()];
        if tiles.len() == 0 {
            return Ok(Some(sums));
        }
        let row_bytes = terms.row_bytes();
        let partial_bytes = PARTIAL_FLOATS * 4;
        // A chunk holds whole tiles, so at least one.
        let row_limit = self.chunk_rows(row_bytes).max(TILE_ROWS);
        let tile_limit = self.chunk_rows(partial_bytes);
        let chunks = tiles.chunks(row_limit, tile_limit);
        let (most_rows, most_tiles) = chunks.iter().fold((0, 0), |(r, t), c| {
            let rows = tiles.starts[c.end] - tiles.starts[c.start];
            (r.max(rows), t.max(c.len()))
        });
        let bytes = |b: usize| (b as u64).max(16).next_multiple_of(4);
        let capacity = [
            bytes(most_rows * row_bytes),
            bytes(weights.map_or(0, |_| most_rows * 4)),
            bytes((most_tiles + 1) * 4),
            bytes(most_tiles * partial_bytes),
        ];
        let mut pool = self.groups.lock().unwrap_or_else(|p| p.into_inner());
        for slot in pool.sets.iter_mut() {
            // A set still holding a chunk of a call that failed is rebuilt, not drained.
            let keep = slot.as_ref().is_some_and(|s| {
                s.pending.is_none() && s.capacity.iter().zip(&capacity).all(|(h, w)| h >= w)
            });
            if !keep {
                let grown = match slot.as_ref() {
                    Some(s) => std::array::from_fn(|i| s.capacity[i].max(capacity[i])),
                    None => capacity,
                };
                *slot = Some(self.group_buffers(grown));
            }
        }
        let mut belt_pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        let belt = &mut belt_pool.belt;
        let poison = if self.options.poison_outputs {
            vec![0xffu8; most_tiles * partial_bytes]
        } else {
            Vec::new()
        };
        let groups_cap = self.report.max_workgroups.clamp(1, 65_535);
        let (mut flagged, mut out_of_range) = (false, false);
        let mut finish = |set: &mut GroupBuffers, sums: &mut Vec<Sums>| -> Result<()> {
            let Some((index, first, count)) = set.pending.take() else {
                return Ok(());
            };
            let slice = set.readback.slice(..16 + (count * partial_bytes) as u64);
            {
                let view = self.map_read(slice, index)?;
                let status: Status = bytemuck::pod_read_unaligned(&view[..16]);
                flagged |= status.first_bad != u32::MAX;
                out_of_range |= status.count != 0;
                let partials: &[f32] = bytemuck::cast_slice(&view[16..]);
                for (t, partial) in partials.chunks_exact(PARTIAL_FLOATS).enumerate() {
                    let group = &mut sums[tiles.group[first + t] as usize];
                    for (v, sum) in group.iter_mut().enumerate() {
                        *sum += f64::from(partial[2 * v]) + f64::from(partial[2 * v + 1]);
                    }
                }
            }
            set.readback.unmap();
            Ok(())
        };
        for (turn, chunk) in chunks.iter().enumerate() {
            let [first_set, second_set] = &mut pool.sets;
            let (set, other) = if turn % 2 == 0 {
                (first_set, second_set)
            } else {
                (second_set, first_set)
            };
            let set = set.as_mut().expect("allocated above");
            finish(set, &mut sums)?;
            let positions = tiles.starts[chunk.start]..tiles.starts[chunk.end];
            let rows = positions.len();
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some(terms.kernel().file()),
                });
            match terms {
                Terms::Mean(quats) => upload_grouped(
                    belt,
                    &mut encoder,
                    &set.rows,
                    0,
                    quats,
                    groups,
                    positions.clone(),
                ),
                Terms::Align(a, b) => {
                    let b_at = (rows * 12) as u64;
                    upload_grouped(
                        belt,
                        &mut encoder,
                        &set.rows,
                        0,
                        a,
                        groups,
                        positions.clone(),
                    );
                    upload_grouped(
                        belt,
                        &mut encoder,
                        &set.rows,
                        b_at,
                        b,
                        groups,
                        positions.clone(),
                    );
                }
            }
            if let Some(w) = weights {
                upload_grouped(
                    belt,
                    &mut encoder,
                    &set.weights,
                    0,
                    w,
                    groups,
                    positions.clone(),
                );
            }
            let bounds: Vec<u32> = tiles.starts[chunk.start..=chunk.end]
                .iter()
                .map(|&p| (p - positions.start) as u32)
                .collect();
            let mut upload = |target: &wgpu::Buffer, data: &[u8]| {
                let size = wgpu::BufferSize::new(data.len() as u64).expect("not empty");
                belt.write_buffer(&mut encoder, target, 0, size)
                    .copy_from_slice(data);
            };
            upload(&set.tiles, bytemuck::cast_slice(&bounds));
            if self.options.poison_outputs {
                upload(&set.out, &poison[..chunk.len() * partial_bytes]);
            }
            let params = Params {
                n: rows as u32,
                k: chunk.len() as u32,
                flags: weights.is_some() as u32,
                ..Default::default()
            };
            upload(&set.params, bytemuck::bytes_of(&params));
            upload(&set.status, bytemuck::bytes_of(&Status::INITIAL));
            belt.finish();
            let workgroups = (chunk.len() as u32)
                .div_ceil(super::WORKGROUP)
                .clamp(1, groups_cap);
            self.encode_passes(
                &mut encoder,
                &[(terms.kernel(), &set.bind_group, workgroups)],
            );
            encoder.copy_buffer_to_buffer(&set.status, 0, &set.readback, 0, 16);
            let out_bytes = (chunk.len() * partial_bytes) as u64;
            encoder.copy_buffer_to_buffer(&set.out, 0, &set.readback, 16, out_bytes);
            let index = self.queue.submit([encoder.finish()]);
            belt.recall();
            set.pending = Some((index, chunk.start, chunk.len()));
            // While this chunk runs, read back the previous one.
            if let Some(other) = other.as_mut() {
                finish(other, &mut sums)?;
            }
        }
        for set in pool.sets.iter_mut().flatten() {
            finish(set, &mut sums)?;
        }
        self.device_error()?;
        if flagged || out_of_range {
            return Ok(None);
        }
        if let Some(k) = sums.iter().position(|s| s.iter().any(|x| !x.is_finite())) {
            return Err(Error::Gpu(format!(
                "{}: the sums of group {} are not finite though every row is in range",
                self.report.name, groups.labels[k]
            )));
        }
        Ok(Some(sums))
    }

    /// [`crate::cpu::f32::mean`] on the GPU (the sums; the eigenvector on the host), with the
    /// same contract and errors: see the module's notes on what the CPU engine decides.
    ///
    /// # Errors
    /// As [`crate::cpu::f32::mean`], plus [`Error::Gpu`].
    pub fn mean(&self, quats: &[Quat], weights: Option<&[f32]>) -> Result<Quat> {
        let cpu = || self.on_cpu(|| cpu::mean(quats, weights));
        if quats.is_empty() || weights.is_some_and(|w| w.len() != quats.len()) {
            return cpu();
        }
        match self.group_sums(Terms::Mean(quats), weights, &Groups::one(quats.len()))? {
            Some(sums) if sums[0][10] > 0.0 => Ok(mean_of_sums(&sums[0])),
            _ => cpu(),
        }
    }

    /// [`crate::cpu::f32::mean_groups`] on the GPU: the sums of every group in one pass over
    /// the rows, the eigenvectors on the host (in parallel over groups).
    ///
    /// # Errors
    /// As [`crate::cpu::f32::mean_groups`], plus [`Error::Gpu`].
    pub fn mean_groups(
        &self,
        quats: &[Quat],
        weights: Option<&[f32]>,
        labels: &[i64],
    ) -> Result<(Vec<i64>, Vec<Quat>)> {
        let cpu = || self.on_cpu(|| cpu::mean_groups(quats, weights, labels));
        if quats.is_empty()
            || labels.len() != quats.len()
            || weights.is_some_and(|w| w.len() != quats.len())
        {
            return cpu();
        }
        let groups = Groups::of(labels);
        match self.group_sums(Terms::Mean(quats), weights, &groups)? {
            Some(sums) if sums.iter().all(|s| s[10] > 0.0) => {
                let means = sums.par_iter().map(mean_of_sums).collect();
                Ok((groups.labels, means))
            }
            _ => cpu(),
        }
    }

    /// [`crate::cpu::f32::align`] on the GPU (the sums; Davenport's eigenvector and the rssd on
    /// the host), with the same contract and errors; a single pair or an infinite weight (scipy's
    /// primary vector) is solved by the CPU engine from the rows.
    ///
    /// # Errors
    /// As [`crate::cpu::f32::align`], plus [`Error::Gpu`].
    pub fn align(&self, a: &[Vec3], b: &[Vec3], weights: Option<&[f32]>) -> Result<(Quat, f32)> {
        let cpu = || self.on_cpu(|| cpu::align(a, b, weights));
        if a.len() < 2 || b.len() != a.len() || weights.is_some_and(|w| w.len() != a.len()) {
            return cpu();
        }
        match self.group_sums(Terms::Align(a, b), weights, &Groups::one(a.len()))? {
            Some(sums) if sums[0][10] == 0.0 => Ok(align_of_sums(&sums[0])),
            _ => cpu(),
        }
    }

    /// [`crate::cpu::f32::align_groups`] on the GPU: the sums of every group in one pass over
    /// the rows, each group's rotation and rssd on the host (in parallel over groups).
    ///
    /// # Errors
    /// As [`crate::cpu::f32::align_groups`], plus [`Error::Gpu`].
    #[allow(clippy::type_complexity)]
    pub fn align_groups(
        &self,
        a: &[Vec3],
        b: &[Vec3],
        weights: Option<&[f32]>,
        labels: &[i64],
    ) -> Result<(Vec<i64>, Vec<Quat>, Vec<f32>)> {
        let cpu = || self.on_cpu(|| cpu::align_groups(a, b, weights, labels));
        if a.is_empty()
            || b.len() != a.len()
            || labels.len() != a.len()
            || weights.is_some_and(|w| w.len() != a.len())
        {
            return cpu();
        }
        let groups = Groups::of(labels);
        let Some(sums) = self.group_sums(Terms::Align(a, b), weights, &groups)? else {
            return cpu();
        };
        let solved: Result<Vec<(Quat, f32)>> = sums
            .par_iter()
            .enumerate()
            .map(|(k, s)| {
                let range = groups.ranges[k].clone();
                if range.len() > 1 && s[10] == 0.0 {
                    return Ok(align_of_sums(s));
                }
                // scipy's special cases need the rows: the CPU engine's solver on this group.
                let rows: Vec<usize> = range.map(|p| groups.row(p)).collect();
                let ga: Vec<Vec3> = rows.iter().map(|&r| a[r]).collect();
                let gb: Vec<Vec3> = rows.iter().map(|&r| b[r]).collect();
                let gw: Option<Vec<f32>> = weights.map(|w| rows.iter().map(|&r| w[r]).collect());
                cpu::align(&ga, &gb, gw.as_deref())
            })
            .collect();
        match solved {
            Ok(solved) => {
                let (quats, rssd) = solved.into_iter().unzip();
                Ok((groups.labels, quats, rssd))
            }
            // The CPU engine's own error, naming the group.
            Err(_) => cpu(),
        }
    }
}

/// The mean from a group's sums: the upper triangle of the 4×4 matrix, then the CPU's solver.
fn mean_of_sums(s: &Sums) -> Quat {
    let mut m = [[0.0f64; 4]; 4];
    let mut values = s.iter();
    for (i, row) in m.iter_mut().enumerate() {
        for x in &mut row[i..] {
            *x = *values.next().expect("10 values");
        }
    }
    cpu::mean_from_sums(m)
}

/// The rotation and rssd from a group's sums (no infinite weight, at least two pairs).
fn align_of_sums(s: &Sums) -> (Quat, f32) {
    let m = [[s[0], s[1], s[2]], [s[3], s[4], s[5]], [s[6], s[7], s[8]]];
    let (q, rssd) = cpu::align_from_sums(m, s[9]);
    (q.as_quat(), rssd as f32)
}
