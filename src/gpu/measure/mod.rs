//! Ceilings and kernel-only timings, measured by the same binary that runs the kernels: the
//! device's copy bandwidth, the host↔device transfer rate, and `rotate_each` with its data
//! resident on the device. Each runs many operations between two synchronizations, so the
//! submission and wait overheads are amortized; times are wall-clock around submit + wait.
//!
//! Two transfer ceilings: [`Gpu::measure_transfer`], one buffer moved up and back by one thread
//! with a fresh staging buffer per call (what a naive caller gets), and
//! [`Gpu::measure_transfer_streamed`], the engine's own elementwise driver with the kernel
//! taken out: the same pooled staging and readback, the same rotating chunk
//! sets with uploads and readbacks in flight at once, the same host threads. An end-to-end
//! elementwise figure is fairly compared with the second: what the engine could reach if its
//! kernels took no time.

mod groups;
mod resident;

use std::time::Instant;

use super::Gpu;
use crate::error::{Error, Result};

/// One kernel-only or ceiling measurement.
#[derive(Clone, Copy, Debug)]
pub struct Measured {
    /// Seconds per repetition.
    pub seconds: f64,
    /// Bytes read + written per repetition.
    pub bytes: u64,
}

impl Measured {
    /// Bytes read + written per second, in GB/s (10⁹).
    pub fn gb_per_s(&self) -> f64 {
        self.bytes as f64 / self.seconds / 1e9
    }
}

impl Gpu {
    fn buffer(&self, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("measure"),
            size,
            usage,
            mapped_at_creation: false,
        })
    }

    /// Device copy bandwidth: `reps` buffer-to-buffer copies of `bytes` (capped at one binding),
    /// counting bytes read + written.
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails.
    pub fn measure_device_copy(&self, bytes: u64, reps: u32) -> Result<Measured> {
        let bytes = bytes.min(self.report.max_binding).next_multiple_of(4);
        let usage = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let (src, dst) = (self.buffer(bytes, usage), self.buffer(bytes, usage));
        let run = |reps: u32| -> Result<f64> {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for _ in 0..reps {
                encoder.copy_buffer_to_buffer(&src, 0, &dst, 0, bytes);
            }
            let start = Instant::now();
            let index = self.queue.submit([encoder.finish()]);
            self.wait(index)?;
            Ok(start.elapsed().as_secs_f64())
        };
        run(1)?; // warm-up: first use of the buffers
        Ok(Measured {
            seconds: run(reps)? / reps as f64,
            bytes: 2 * bytes,
        })
    }

    /// Host↔device transfer rate: upload `bytes` with `queue.write_buffer`, copy them back into a
    /// mapped readback buffer and read them out; counts bytes moved each way.
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails.
    pub fn measure_transfer(&self, bytes: u64, reps: u32) -> Result<Measured> {
        let bytes = bytes.min(self.report.max_binding).next_multiple_of(4);
        let device_buf = self.buffer(
            bytes,
            wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        );
        let readback = self.buffer(
            bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let host = vec![0x3cu8; bytes as usize];
        let mut back = vec![0u8; bytes as usize];
        let mut once = || -> Result<f64> {
            let start = Instant::now();
            self.queue.write_buffer(&device_buf, 0, &host);
            let mut encoder = self.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&device_buf, 0, &readback, 0, bytes);
            let index = self.queue.submit([encoder.finish()]);
            let slice = readback.slice(..);
            back.copy_from_slice(&self.map_read(slice, index)?);
            readback.unmap();
            Ok(start.elapsed().as_secs_f64())
        };
        once()?;
        let mut total = 0.0;
        for _ in 0..reps {
            total += once()?;
        }
        if back != host {
            return Err(Error::Gpu(
                "transfer measurement read back different bytes".into(),
            ));
        }
        Ok(Measured {
            seconds: total / reps as f64,
            bytes: 2 * bytes,
        })
    }

    /// The engine's transfer ceiling: `bytes` (of 16-byte rows) streamed through the
    /// elementwise driver with the kernel taken out: each chunk uploaded through the pooled
    /// staging belt into its input buffer and read back from there through the pooled readback,
    /// the uploads of later chunks in flight while earlier ones are read back, the host copies on
    /// the same threads as the engine. Counts bytes moved each way.
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails, or the bytes read back differ.
    pub fn measure_transfer_streamed(&self, bytes: u64, reps: u32) -> Result<Measured> {
        let rows = (bytes / 16).max(1) as usize;
        let host: Vec<u8> = (0..16 * rows).map(|i| (i % 251) as u8).collect();
        let mut back = vec![0u8; host.len()];
        let job = super::dispatch::Job {
            // Only its name labels the command buffers: no kernel runs.
            kernel: super::Kernel::Inverse,
            params: Default::default(),
            n: rows,
            a: (&host, 16),
            b: None,
            out_row: 16,
        };
        let mut once = || -> Result<f64> {
            let start = Instant::now();
            self.stream(&job, super::dispatch::Work::CopyOnly, |first, chunk| {
                super::host_copy::copy_out(&mut back[16 * first..][..chunk.len()], chunk);
            })?;
            Ok(start.elapsed().as_secs_f64())
        };
        once()?;
        let total: f64 = (0..reps.max(1)).map(|_| once()).sum::<Result<f64>>()?;
        if back != host {
            return Err(Error::Gpu(
                "streamed transfer measurement read back different bytes".into(),
            ));
        }
        Ok(Measured {
            seconds: total / reps.max(1) as f64,
            bytes: 2 * 16 * rows as u64,
        })
    }

    /// Host copies alone, `bytes` into a mapped upload buffer and `bytes` out of a mapped
    /// readback buffer (both mapped once, outside the timing), in `pieces` rayon tasks (1: one
    /// thread, as before the copies were split); returns (into staging, out of readback), each
    /// counting the bytes once. How the threshold of the split was chosen.
    ///
    /// # Errors
    /// [`Error::Gpu`] when a buffer cannot be mapped.
    #[doc(hidden)]
    pub fn measure_host_copies(
        &self,
        bytes: u64,
        reps: u32,
        pieces: usize,
    ) -> Result<(Measured, Measured)> {
        use super::host_copy::{copy_in_pieces, copy_out_pieces};
        let bytes = bytes.clamp(4, self.report.max_binding).next_multiple_of(4);
        let len = bytes as usize;
        let size = len.div_ceil(pieces.max(1)).next_multiple_of(64);
        let upload = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("measure upload"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_WRITE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: true,
        });
        let readback = self.buffer(
            bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let index = self.queue.submit([]);
        let read = self.map_read(readback.slice(..), index)?;
        let host = vec![0x3cu8; len];
        let mut back = vec![0u8; len];
        let mut view = upload
            .slice(..)
            .get_mapped_range_mut()
            .map_err(|e| Error::Gpu(format!("mapping the measuring upload: {e}")))?;
        let reps = reps.max(1);
        let time = |f: &mut dyn FnMut()| {
            f();
            let start = Instant::now();
            for _ in 0..reps {
                f();
            }
            start.elapsed().as_secs_f64() / reps as f64
        };
        let into = time(&mut || copy_in_pieces(view.slice(..), &host, size));
        let out = time(&mut || copy_out_pieces(&mut back, &read, size));
        Ok((
            Measured {
                seconds: into,
                bytes,
            },
            Measured {
                seconds: out,
                bytes,
            },
        ))
    }

    /// Upload alone: `bytes` written to a device buffer through the staging belt the engine uses,
    /// from submit to completion. Bytes counted once (host → device).
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails.
    pub fn measure_upload(&self, bytes: u64, reps: u32) -> Result<Measured> {
        let bytes = bytes.clamp(4, self.report.max_binding).next_multiple_of(4);
        let target = self.buffer(
            bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let host = vec![0x3cu8; bytes as usize];
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        let mut once = || -> Result<f64> {
            let start = Instant::now();
            let mut encoder = self.device.create_command_encoder(&Default::default());
            let size = wgpu::BufferSize::new(bytes).expect("at least 4 bytes");
            pool.belt
                .write_buffer(&mut encoder, &target, 0, size)
                .copy_from_slice(&host);
            pool.belt.finish();
            let index = self.queue.submit([encoder.finish()]);
            pool.belt.recall();
            self.wait(index)?;
            Ok(start.elapsed().as_secs_f64())
        };
        once()?;
        let total: f64 = (0..reps.max(1)).map(|_| once()).sum::<Result<f64>>()?;
        Ok(Measured {
            seconds: total / reps.max(1) as f64,
            bytes,
        })
    }

    /// Readback alone: `bytes` copied from a device buffer into a mapped readback buffer and out
    /// into host memory, as the engine reads its results. Bytes counted once (device → host).
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails.
    pub fn measure_readback(&self, bytes: u64, reps: u32) -> Result<Measured> {
        let bytes = bytes.clamp(4, self.report.max_binding).next_multiple_of(4);
        let source = self.buffer(
            bytes,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
        );
        let readback = self.buffer(
            bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        self.queue
            .write_buffer(&source, 0, &vec![0x5au8; bytes as usize]);
        let mut host = vec![0u8; bytes as usize];
        let mut once = || -> Result<f64> {
            let start = Instant::now();
            let mut encoder = self.device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&source, 0, &readback, 0, bytes);
            let index = self.queue.submit([encoder.finish()]);
            let slice = readback.slice(..);
            host.copy_from_slice(&self.map_read(slice, index)?);
            readback.unmap();
            Ok(start.elapsed().as_secs_f64())
        };
        once()?;
        let total: f64 = (0..reps.max(1)).map(|_| once()).sum::<Result<f64>>()?;
        if host.iter().any(|b| *b != 0x5a) {
            return Err(Error::Gpu(
                "readback measurement read different bytes".into(),
            ));
        }
        Ok(Measured {
            seconds: total / reps.max(1) as f64,
            bytes,
        })
    }
}
