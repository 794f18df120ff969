//! The per-group reductions' sums kernel with its data resident on the device.

use crate::cpu::groups::Groups;
use crate::error::Result;
use crate::gpu::groups::{PARTIAL_FLOATS, TILE_ROWS, Tiles};
use crate::gpu::kernels::{Kernel, Params, Status};
use crate::gpu::{Gpu, WORKGROUP};

use super::Measured;

impl Gpu {
    /// The sums kernel of `mean` (of `align` when `align`) with its data resident on the device:
    /// `rows` valid rows (every float 0.5) in groups of `group_rows`, capped to one chunk, and
    /// `reps` dispatches in one submission. Returns seconds per dispatch and the rows' bytes read
    /// (16 a row for `mean`, 24 for `align`).
    ///
    /// # Errors
    /// [`crate::Error::Gpu`] when the device fails.
    pub fn measure_group_sums(
        &self,
        align: bool,
        rows: usize,
        group_rows: usize,
        reps: u32,
    ) -> Result<Measured> {
        let (kernel, row_bytes) = if align {
            (Kernel::AlignPartials, 24)
        } else {
            (Kernel::MeanPartials, 16)
        };
        let labels: Vec<i64> = (0..rows.max(1))
            .map(|i| (i / group_rows.max(1)) as i64)
            .collect();
        let tiles = Tiles::of(&Groups::of(&labels));
        let row_limit = self.chunk_rows(row_bytes).max(TILE_ROWS);
        let chunk = tiles.chunks(row_limit, self.chunk_rows(PARTIAL_FLOATS * 4))[0].clone();
        let rows = tiles.starts[chunk.end];
        let bytes = |b: usize| (b as u64).max(16).next_multiple_of(4);
        let set = self.group_buffers([
            bytes(rows * row_bytes),
            16,
            bytes((chunk.len() + 1) * 4),
            bytes(chunk.len() * PARTIAL_FLOATS * 4),
        ]);
        let half = vec![0.5f32; rows * row_bytes / 4];
        self.queue
            .write_buffer(&set.rows, 0, bytemuck::cast_slice(&half));
        let bounds: Vec<u32> = tiles.starts[..=chunk.end]
            .iter()
            .map(|&p| p as u32)
            .collect();
        self.queue
            .write_buffer(&set.tiles, 0, bytemuck::cast_slice(&bounds));
        let params = Params {
            n: rows as u32,
            k: chunk.len() as u32,
            ..Default::default()
        };
        self.queue
            .write_buffer(&set.params, 0, bytemuck::bytes_of(&params));
        self.queue
            .write_buffer(&set.status, 0, bytemuck::bytes_of(&Status::INITIAL));
        let workgroups = (chunk.len() as u32)
            .div_ceil(WORKGROUP)
            .clamp(1, self.report.max_workgroups.clamp(1, 65_535));
        let run = |reps: u32| -> Result<f64> {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(self.pipeline(kernel));
                pass.set_bind_group(0, &set.bind_group, &[]);
                for _ in 0..reps {
                    pass.dispatch_workgroups(workgroups, 1, 1);
                }
            }
            let start = std::time::Instant::now();
            let index = self.queue.submit([encoder.finish()]);
            self.wait(index)?;
            Ok(start.elapsed().as_secs_f64())
        };
        run(1)?;
        let reps = reps.max(1);
        Ok(Measured {
            seconds: run(reps)? / f64::from(reps),
            bytes: (rows * row_bytes) as u64,
        })
    }
}
