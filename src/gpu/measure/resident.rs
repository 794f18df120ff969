//! Kernel-only timings with the data resident on the device: any elementwise kernel, and the
//! scan and IMU pipelines with all their passes, each checked against the CPU engine first.

use std::time::Instant;

use glam::{Quat, Vec3};

use super::Measured;
use crate::convention::Frame;
use crate::cpu::f32 as cpu;
use crate::error::{Error, Result};
use crate::gpu::kernels::{Kernel, Params, Status};
use crate::gpu::{Gpu, WORKGROUP, imu, scan};
use crate::imu::{ImuConfig, Orientation};

impl Gpu {
    /// Any elementwise kernel with its data resident on the device: `rows` rows (capped to one
    /// binding) of valid inputs (every float 0.5: unit quaternions, small vectors and angles),
    /// `reps` dispatches in one submission; `k` is the chain length for [`Kernel::Chain`].
    /// Returns seconds per dispatch and the kernel's bytes read + written.
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails, or for a scan kernel (not elementwise).
    pub fn measure_kernel(
        &self,
        kernel: Kernel,
        rows: usize,
        k: usize,
        reps: u32,
    ) -> Result<Measured> {
        let (a_row, b_row, out_row) = match kernel {
            Kernel::RotateEach => (16, 12, 12),
            Kernel::RotateAll | Kernel::ImuEarth => {
                (12, 16 * (kernel == Kernel::ImuEarth) as usize, 12)
            }
            Kernel::ComposeEach => (16, 16, 16),
            Kernel::Chain => (16 * k.max(1), 0, 16),
            Kernel::GyroToDelta | Kernel::RotvecToQuat | Kernel::EulerToQuat => (12, 0, 16),
            Kernel::Normalize
            | Kernel::QuatToAxisAngle
            | Kernel::AxisAngleToQuat
            | Kernel::QuatToEuler => (16, 0, 16),
            Kernel::QuatToMatrix => (16, 0, 36),
            Kernel::MatrixToQuat => (36, 0, 16),
            Kernel::QuatToRotvec => (16, 0, 12),
            // The broadcasting and transform kernels (their flags 0: compose, magnitude, the forward transform).
            Kernel::Inverse | Kernel::Canonical => (16, 0, 16),
            Kernel::Relative => (16, 16, 16),
            Kernel::Angle => (16, 16, 4),
            Kernel::RotateVector => (16, 0, 12),
            Kernel::Transform => (32, 12, 12),
            Kernel::TransformAll => (12, 0, 12),
            _ => {
                return Err(Error::Gpu(format!(
                    "{} is not an elementwise kernel",
                    kernel.file()
                )));
            }
        };
        let widest = a_row.max(b_row).max(out_row) as u64;
        let rows = rows.clamp(1, (self.report.max_binding / widest) as usize);
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let half = |row: usize| vec![0.5f32; (rows * row).max(4) / 4];
        let a = self.buffer(((rows * a_row) as u64).max(16), storage);
        let b = self.buffer(((rows * b_row) as u64).max(16), storage);
        let out = self.buffer(((rows * out_row) as u64).max(16), storage);
        let status = self.buffer(16, storage);
        let params = self.buffer(
            std::mem::size_of::<Params>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        self.queue
            .write_buffer(&a, 0, bytemuck::cast_slice(&half(a_row)));
        if b_row > 0 {
            self.queue
                .write_buffer(&b, 0, bytemuck::cast_slice(&half(b_row)));
        }
        let m = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ];
        let p = Params {
            n: rows as u32,
            k: k as u32,
            s0: 1.0,
            s1: 1e-4,
            m,
            ..Default::default()
        };
        self.queue.write_buffer(&params, 0, bytemuck::bytes_of(&p));
        self.queue
            .write_buffer(&status, 0, bytemuck::bytes_of(&Status::INITIAL));
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [&params, &a, &b, &out, &status]
            .iter()
            .enumerate()
            .map(|(i, buf)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: buf.as_entire_binding(),
            })
            .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("measure"),
            layout: &self.layout,
            entries: &entries,
        });
        let groups = (rows as u32)
            .div_ceil(WORKGROUP)
            .clamp(1, self.report.max_workgroups.clamp(1, 65_535));
        let run = |reps: u32| -> Result<f64> {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(self.pipeline(kernel));
                pass.set_bind_group(0, &bind_group, &[]);
                for _ in 0..reps {
                    pass.dispatch_workgroups(groups, 1, 1);
                }
            }
            let start = Instant::now();
            let index = self.queue.submit([encoder.finish()]);
            self.wait(index)?;
            Ok(start.elapsed().as_secs_f64())
        };
        run(1)?;
        let reps = reps.max(1);
        Ok(Measured {
            seconds: run(reps)? / reps as f64,
            bytes: (rows * (a_row + b_row + out_row)) as u64,
        })
    }

    /// `rotate_each` with its data resident on the device: `n` rows (capped so that every buffer
    /// fits one binding) uploaded once, then `reps` dispatches in one submission. Counts the
    /// kernel's bytes read + written (16 + 12 in, 12 out per row).
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails, or when the kernel's result differs from the CPU
    /// engine's (a wrong fast answer is not a result).
    pub fn measure_rotate_each_resident(&self, n: usize, reps: u32) -> Result<Measured> {
        let n = n.min((self.report.max_binding / 16) as usize).max(1);
        let quats: Vec<glam::Quat> = (0..n)
            .map(|i| {
                glam::Quat::from_euler(
                    glam::EulerRot::ZYX,
                    i as f32 * 1e-3,
                    0.5,
                    -(i as f32) * 7e-4,
                )
            })
            .collect();
        let vectors: Vec<glam::Vec3> = (0..n)
            .map(|i| glam::Vec3::new(1.0, (i % 13) as f32, -2.0))
            .collect();
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let a = self.buffer(16 * n as u64, storage);
        let b = self.buffer(12 * n as u64, storage);
        let out = self.buffer(12 * n as u64, storage);
        let status = self.buffer(16, storage);
        let params = self.buffer(
            std::mem::size_of::<Params>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let readback = self.buffer(
            12 * n as u64,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        self.queue.write_buffer(&a, 0, bytemuck::cast_slice(&quats));
        self.queue
            .write_buffer(&b, 0, bytemuck::cast_slice(&vectors));
        self.queue.write_buffer(
            &params,
            0,
            bytemuck::bytes_of(&Params {
                n: n as u32,
                ..Default::default()
            }),
        );
        self.queue
            .write_buffer(&status, 0, bytemuck::bytes_of(&Status::INITIAL));
        let entries: Vec<wgpu::BindGroupEntry<'_>> = [&params, &a, &b, &out, &status]
            .iter()
            .enumerate()
            .map(|(i, buf)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: buf.as_entire_binding(),
            })
            .collect();
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("measure"),
            layout: &self.layout,
            entries: &entries,
        });
        let groups = (n as u32)
            .div_ceil(WORKGROUP)
            .clamp(1, self.report.max_workgroups.clamp(1, 65_535));
        let run = |reps: u32| -> Result<f64> {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(self.pipeline(Kernel::RotateEach));
                pass.set_bind_group(0, &bind_group, &[]);
                for _ in 0..reps {
                    pass.dispatch_workgroups(groups, 1, 1);
                }
            }
            let start = Instant::now();
            let index = self.queue.submit([encoder.finish()]);
            self.wait(index)?;
            Ok(start.elapsed().as_secs_f64())
        };
        run(1)?;
        let seconds = run(reps)? / reps as f64;
        // Check the result against the CPU engine.
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&out, 0, &readback, 0, 12 * n as u64);
        let index = self.queue.submit([encoder.finish()]);
        let slice = readback.slice(..);
        let got: Vec<glam::Vec3> = bytemuck::cast_slice(&self.map_read(slice, index)?).to_vec();
        readback.unmap();
        let mut want = vec![glam::Vec3::ZERO; n];
        crate::cpu::f32::rotate_each(&quats, &vectors, &mut want)?;
        let worst = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (*g - *w).abs().max_element())
            .fold(0.0, f32::max);
        if worst.is_nan() || worst > 1e-4 {
            return Err(Error::Gpu(format!(
                "resident rotate_each differs from the CPU engine by {worst}"
            )));
        }
        Ok(Measured {
            seconds,
            bytes: 40 * n as u64,
        })
    }

    /// The gyro scan with its data resident on the device: `n` rates (capped at one chunk)
    /// uploaded once, then `reps` runs of the three passes in one submission; the first run is
    /// checked against the CPU engine (a wrong fast answer is not a result). Counts the bytes a
    /// reduce-then-scan moves per row: 12 read by the reduce, 12 again by the down-sweep, 16
    /// written.
    ///
    /// # Errors
    /// [`crate::Error::Gpu`] when the device fails or the result is wrong.
    #[doc(hidden)]
    pub fn measure_scan_resident(&self, n: usize, reps: u32) -> Result<Measured> {
        let limit = (self.report.max_binding / 16) as usize;
        let n = n.min(scan::MAX_BLOCKS * scan::BLOCK).min(limit).max(1);
        let dt = 0.005f32;
        let rates: Vec<Vec3> = (0..n)
            .map(|i| {
                Vec3::new(
                    0.3 * (i as f32 * 1e-3).sin(),
                    0.2,
                    -0.1 * (i as f32 * 7e-4).cos(),
                )
            })
            .collect();
        let bufs = self.scan_buffers(n, false);
        let blocks = n.div_ceil(scan::BLOCK);
        let params = Params::scan(n, blocks, Some(dt), false);
        self.queue
            .write_buffer(&bufs.input, 0, bytemuck::cast_slice(&rates));
        self.queue
            .write_buffer(&bufs.params, 0, bytemuck::bytes_of(&params));
        self.queue
            .write_buffer(&bufs.status, 0, bytemuck::bytes_of(&Status::INITIAL));
        self.queue
            .write_buffer(&bufs.carry, 0, bytemuck::bytes_of(&Quat::IDENTITY));
        let run = |reps: u32| -> Result<f64> {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for _ in 0..reps {
                self.encode_passes(&mut encoder, &scan::scan_passes(&bufs.bind_group, blocks));
            }
            let start = std::time::Instant::now();
            let index = self.queue.submit([encoder.finish()]);
            self.wait(index)?;
            Ok(start.elapsed().as_secs_f64())
        };
        // The first run, from the identity, checked.
        run(1)?;
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&bufs.out, 0, &bufs.readback, 0, 16 * n as u64);
        let index = self.queue.submit([encoder.finish()]);
        let got: Vec<Quat> = {
            let view = self.map_read(bufs.readback.slice(..16 * n as u64), index)?;
            bytemuck::cast_slice(&view).to_vec()
        };
        bufs.readback.unmap();
        let mut dq = vec![Quat::IDENTITY; n];
        let mut want = vec![Quat::IDENTITY; n];
        cpu::gyro_to_delta(&rates, dt, &mut dq)?;
        cpu::prefix_product(&dq, Quat::IDENTITY, Frame::Body, &mut want)?;
        let worst = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (*g - *w).length().min((*g + *w).length()))
            .fold(0.0f32, |m, e| if e.is_nan() || e > m { e } else { m });
        if worst.is_nan() || worst >= 1e-2 {
            return Err(crate::Error::Gpu(format!(
                "the resident scan differs from the CPU engine by {worst}"
            )));
        }
        let reps = reps.max(1);
        Ok(Measured {
            seconds: run(reps)? / reps as f64,
            bytes: 40 * n as u64,
        })
    }

    /// The IMU pipeline resident on the device: `n` samples of a turning, accelerating sensor
    /// (capped at one chunk), with a magnetometer or not, uploaded once, then `reps` runs of
    /// every stage in one submission; the result is checked against the CPU path. Counts the
    /// bytes the pipeline must move per sample: 24 in (gyro, accelerometer) and 52 out
    /// (orientation, acceleration, velocity, position), 12 more each way with a magnetometer.
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device fails or the result is wrong.
    #[doc(hidden)]
    pub fn measure_imu_resident(&self, n: usize, with_mag: bool, reps: u32) -> Result<Measured> {
        let limit = (self.report.max_binding / 16) as usize;
        let n = n
            .min(imu::MAX_CHUNK)
            .min(limit)
            .min(self.options.chunk_rows.unwrap_or(usize::MAX))
            .max(1);
        let gyro: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(0.3 * (i as f32 * 1e-3).sin(), 0.2, -0.1))
            .collect();
        let accel: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(0.1 * (i as f32 * 2e-3).cos(), 0.0, 9.8))
            .collect();
        let field = vec![Vec3::new(0.2, 0.1, -0.4); n];
        let mag = with_mag.then_some(&field[..]);
        let cfg = ImuConfig {
            dt: 0.005,
            ..Default::default()
        };
        let mut track = crate::imu::ImuTrack::default();
        let seconds = self.imu_timed(
            Orientation::Gyro,
            &gyro,
            &accel,
            mag,
            &cfg,
            None,
            &mut track,
            Some(reps.max(1)),
        )?;
        let want = crate::imu::process(Orientation::Gyro, &gyro, &accel, mag, &cfg)?;
        let worst = track
            .velocity
            .iter()
            .zip(&want.velocity)
            .map(|(g, w)| (*g - *w).length() / (1.0 + w.length()))
            .fold(0.0f32, |m, e| if e.is_nan() || e > m { e } else { m });
        if worst.is_nan() || worst >= 1e-2 {
            return Err(Error::Gpu(format!(
                "the resident IMU pipeline differs from the CPU path by {worst}"
            )));
        }
        Ok(Measured {
            seconds: seconds.expect("timed"),
            bytes: if with_mag { 100 } else { 76 } * n as u64,
        })
    }
}
