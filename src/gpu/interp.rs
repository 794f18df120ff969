//! Interpolation on the GPU: `slerp` (`shaders/slerp.wgsl`), each query's segment found by
//! bisection on the device over a key table uploaded once per call.

use glam::Quat;

use super::Gpu;
use super::kernels::{Kernel, Params, Status};
use super::{CHUNK_BYTES, WORKGROUP};
use crate::error::{Error, Result, check_len};

/// f32s per segment of the key table: start key; arc xyz, 0; start hi, lo, end hi, lo; end key.
/// Keep in sync with `keys` in shaders/slerp.wgsl.
const SEGMENT_FLOATS: usize = 16;

/// A time after the first key as two f32s, hi + lo (an f32 alone keeps 1 µs of 10 s; the pair
/// keeps about 1e-14 of the span).
fn split(t: f64) -> [f32; 2] {
    let hi = t as f32;
    [hi, (t - f64::from(hi)) as f32]
}

/// The buffers of one `slerp` call: the scan layout's bindings, 2 and 5 bound to a stand-in.
struct SlerpBuffers {
    params: wgpu::Buffer,
    at: wgpu::Buffer,
    keys: wgpu::Buffer,
    out: wgpu::Buffer,
    status: wgpu::Buffer,
    readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl Gpu {
    /// Buffers for queries of `at_bytes`, a key table of `keys_bytes`, outputs of `out_bytes`.
    fn slerp_buffers(&self, at_bytes: u64, keys_bytes: u64, out_bytes: u64) -> SlerpBuffers {
        let storage = |label, size: u64| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16).next_multiple_of(4),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let params = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("slerp params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (at, keys, out) = (
            storage("slerp at", at_bytes),
            storage("slerp keys", keys_bytes),
            storage("slerp out", out_bytes),
        );
        let (status, unused) = (storage("slerp status", 16), storage("slerp unused", 16));
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("slerp readback"),
            size: 16 + out_bytes.max(16),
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
            label: Some("slerp"),
            layout: &self.scan_layout,
            entries: &[
                entry(0, &params),
                entry(1, &at),
                entry(2, &unused),
                entry(3, &out),
                entry(4, &status),
                entry(5, &unused),
                entry(6, &keys),
            ],
        });
        SlerpBuffers {
            params,
            at,
            keys,
            out,
            status,
            readback,
            bind_group,
        }
    }

    /// [`crate::cpu::f32::slerp`] on the GPU, with the same contract and errors: the key table
    /// (start, arc, times, end per segment) built on the host in f32, the queries checked and
    /// clamped on the host and sent as hi + lo f32 pairs, the bisection and the interpolation
    /// on the device. A key table over one binding (about 2 million keys) runs on the CPU.
    ///
    /// # Errors
    /// As [`crate::cpu::f32::slerp`], plus [`Error::Gpu`].
    pub fn slerp(
        &self,
        times: &[f64],
        keys: &[Quat],
        at: &[f64],
        clamp: bool,
        out: &mut [Quat],
    ) -> Result<()> {
        // The key checks, the CPU engine's own (no query).
        crate::cpu::f32::slerp(times, keys, &[], clamp, &mut [])?;
        check_len("at", at.len(), "out", out.len())?;
        if at.is_empty() {
            return Ok(());
        }
        let table_bytes = ((keys.len() - 1) * SEGMENT_FLOATS * 4) as u64;
        if table_bytes > self.report.max_binding {
            return crate::cpu::f32::slerp(times, keys, at, clamp, out);
        }
        let (first, last) = (times[0], times[times.len() - 1]);
        let mut queries = Vec::with_capacity(at.len());
        for (row, &t) in at.iter().enumerate() {
            let t = crate::cpu::f32::query_time(t, row, first, last, clamp)?;
            queries.push(split(t - first));
        }
        let starts: Vec<Quat> = keys.iter().map(|q| q.normalize()).collect();
        let mut table = Vec::with_capacity((keys.len() - 1) * SEGMENT_FLOATS);
        for (i, w) in starts.windows(2).enumerate() {
            let relative = w[0].conjugate() * w[1];
            let arc = crate::cpu::f32::rotvec_of_unit(relative);
            let end = if relative.w < 0.0 { -w[1] } else { w[1] };
            let (s, e) = (split(times[i] - first), split(times[i + 1] - first));
            table.extend_from_slice(&w[0].to_array());
            table.extend_from_slice(&[arc.x, arc.y, arc.z, 0.0]);
            table.extend_from_slice(&[s[0], s[1], e[0], e[1]]);
            table.extend_from_slice(&end.to_array());
        }
        let chunk = self.chunk_rows(16).min((CHUNK_BYTES / 16) as usize);
        let set = self.slerp_buffers(
            (chunk * 8) as u64,
            (table.len() * 4) as u64,
            (chunk * 16) as u64,
        );
        self.queue
            .write_buffer(&set.keys, 0, bytemuck::cast_slice(&table));
        let groups_cap = self.report.max_workgroups.clamp(1, 65_535);
        for (c, (queries, out)) in queries.chunks(chunk).zip(out.chunks_mut(chunk)).enumerate() {
            let rows = queries.len();
            let params = Params {
                n: rows as u32,
                k: (keys.len() - 1) as u32,
                ..Default::default()
            };
            self.queue
                .write_buffer(&set.at, 0, bytemuck::cast_slice(queries));
            self.queue
                .write_buffer(&set.params, 0, bytemuck::bytes_of(&params));
            self.queue
                .write_buffer(&set.status, 0, bytemuck::bytes_of(&Status::INITIAL));
            if self.options.poison_outputs {
                let poison = vec![0xffu8; rows * 16];
                self.queue.write_buffer(&set.out, 0, &poison);
            }
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("slerp"),
                });
            let groups = (rows as u32).div_ceil(WORKGROUP).clamp(1, groups_cap);
            self.encode_passes(&mut encoder, &[(Kernel::Slerp, &set.bind_group, groups)]);
            encoder.copy_buffer_to_buffer(&set.out, 0, &set.readback, 16, (rows * 16) as u64);
            let index = self.queue.submit([encoder.finish()]);
            let slice = set.readback.slice(16..16 + (rows * 16) as u64);
            {
                let view = self.map_read(slice, index)?;
                out.copy_from_slice(bytemuck::cast_slice(&view));
            }
            set.readback.unmap();
            if let Some(i) = out.iter().position(|q| !q.is_finite()) {
                return Err(Error::Gpu(format!(
                    "{}: slerp wrote a non-finite rotation at row {}",
                    self.report.name,
                    c * chunk + i
                )));
            }
        }
        self.device_error()
    }
}
