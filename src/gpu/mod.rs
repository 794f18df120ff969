//! The GPU engine: every data-parallel operation of the CPU engine as a WGSL compute kernel
//! through wgpu, in f32, checked against the CPU engine in the tests.
//!
//! One [`Gpu`] owns the instance's adapter, the device and queue, every pipeline (built once) and
//! a pool of buffers reused across calls. A call only writes buffers, encodes, submits and reads
//! back. Inputs of any length are cut into chunks that fit one storage binding (128 MiB on both
//! Mesa adapters) and at most 32 MiB each; two sets of buffers alternate, so the upload and
//! dispatch of one chunk overlap the readback of the previous one, and the host memory beyond the
//! caller's slices stays at two chunks of staging and two of readback.

mod filter;
mod imu;
pub(crate) mod kernels;
#[cfg(feature = "measure")]
mod measure;
mod ops;
mod records;
mod scan;

use std::sync::{Arc, Mutex};

pub use crate::ops::Kernel;
pub use imu::BATCH_MAX;
pub use kernels::{Binding, Layout, Prelude, Row};
use kernels::{Params, Status};
#[cfg(feature = "measure")]
pub use measure::Measured;
/// The wgpu this engine is built with (its types appear in [`AdapterReport`] and [`GpuOptions`]).
pub use wgpu;

use crate::error::{Error, Result};

/// The largest input or output chunk (bytes of one binding) a dispatch handles at once.
const CHUNK_BYTES: u64 = 32 << 20;

/// Workgroup size of every kernel (`WG` in shaders/common.wgsl).
const WORKGROUP: u32 = 256;

/// How to choose and drive the adapter.
#[derive(Clone, Debug, Default)]
pub struct GpuOptions {
    /// Backends to search; `None` reads `WGPU_BACKEND`, else Vulkan, Metal, DX12 and GL.
    pub backends: Option<wgpu::Backends>,
    /// Pick the first adapter whose name contains this (case-insensitive); `None` reads
    /// `WGPU_ADAPTER_NAME`, else the high-performance adapter.
    pub adapter_name: Option<String>,
    /// Rows per chunk (tests use small chunks to cross chunk boundaries); `None`: as large as the
    /// binding limit and 32 MiB allow.
    pub chunk_rows: Option<usize>,
    /// Fill output buffers with NaN before every dispatch, so an element a kernel fails to write
    /// shows (for tests; costs an extra upload).
    pub poison_outputs: bool,
}

/// Name, backend and kind of the adapter in use.
#[derive(Clone, Debug)]
pub struct AdapterReport {
    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)` or `NVIDIA H100`.
    pub name: String,
    /// Vulkan, GL, Metal, DX12.
    pub backend: wgpu::Backend,
    /// Discrete, integrated, CPU (software), …
    pub device_type: wgpu::DeviceType,
    /// Driver name and version, where the adapter says.
    pub driver: String,
    /// Largest storage buffer binding, bytes.
    pub max_binding: u64,
    /// Largest workgroup count per dispatch dimension.
    pub max_workgroups: u32,
    /// Whether timestamp queries are available.
    pub timestamps: bool,
}

impl std::fmt::Display for AdapterReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({:?}, {:?}",
            self.name, self.backend, self.device_type
        )?;
        if !self.driver.is_empty() {
            write!(f, ", driver {}", self.driver)?;
        }
        write!(f, ")")
    }
}

/// How to get an adapter when there is none.
const NO_ADAPTER_HINT: &str = "no GPU adapter found. On Debian/Ubuntu, Mesa's software Vulkan adapter \
     installs with `apt-get install mesa-vulkan-drivers libvulkan1`; GL through EGL needs libegl1 and \
     Mesa's llvmpipe (WGPU_BACKEND=gl). WGPU_BACKEND and WGPU_ADAPTER_NAME choose among several.";

/// One set of pooled buffers: a chunk's inputs, output, status and readback, and their bind group.
struct BufferSet {
    capacity: [u64; 3], // bytes of a, b, out
    a: wgpu::Buffer,
    b: wgpu::Buffer,
    out: wgpu::Buffer,
    params: wgpu::Buffer,
    status: wgpu::Buffer,
    readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Submission of the chunk in flight in this set.
    pending: Option<(wgpu::SubmissionIndex, usize, usize)>, // (index, first row, rows)
}

/// The buffers reused across calls: two chunk sets and the staging belt that uploads into them
/// (`queue.write_buffer` would allocate a staging buffer per call).
struct Pool {
    sets: [Option<BufferSet>; 2],
    belt: wgpu::util::StagingBelt,
}

/// The GPU engine's context: created once, reused for every call.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    report: AdapterReport,
    layout: wgpu::BindGroupLayout,
    scan_layout: wgpu::BindGroupLayout,
    scan: Mutex<Option<scan::ScanBuffers>>,
    imu_pool: Mutex<Option<imu::ImuBuffers>>,
    pipelines: Vec<(Kernel, wgpu::ComputePipeline)>,
    pool: Mutex<Pool>,
    options: GpuOptions,
    device_error: Arc<Mutex<Option<String>>>,
}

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

fn instance(backends: Option<wgpu::Backends>) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = wgpu::Backends::from_env()
        .or(backends)
        .unwrap_or(wgpu::Backends::all());
    wgpu::Instance::new(desc)
}

impl Gpu {
    /// Every adapter the backends offer (`WGPU_BACKEND` and `options.backends` as in [`Gpu::new`]).
    pub fn adapters(options: &GpuOptions) -> Vec<wgpu::Adapter> {
        pollster::block_on(instance(options.backends).enumerate_adapters(wgpu::Backends::all()))
    }

    /// Chooses an adapter (a real GPU when present, else a software one) and builds the context.
    ///
    /// # Errors
    /// [`Error::NoAdapter`] when no adapter matches; [`Error::Gpu`] when the device or a pipeline
    /// cannot be created.
    pub fn new(options: GpuOptions) -> Result<Gpu> {
        let adapter = Gpu::choose_adapter(&options)?;
        Gpu::from_adapter(adapter, options)
    }

    /// The adapter [`Gpu::new`] would build on (a real GPU when present, else a software one),
    /// without opening a device or building a kernel.
    ///
    /// # Errors
    /// [`Error::NoAdapter`] when no adapter matches.
    pub fn choose_adapter(options: &GpuOptions) -> Result<wgpu::Adapter> {
        let name = options
            .adapter_name
            .clone()
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok());
        let adapter = match name {
            Some(name) => {
                let want = name.to_lowercase();
                Gpu::adapters(options)
                    .into_iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&want))
                    .ok_or_else(|| {
                        Error::NoAdapter(format!(
                            "no adapter's name contains {name:?}; {NO_ADAPTER_HINT}"
                        ))
                    })?
            }
            None => {
                let instance = instance(options.backends);
                let request = wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    ..Default::default()
                };
                pollster::block_on(instance.request_adapter(&request))
                    .map_err(|_| Error::NoAdapter(NO_ADAPTER_HINT.into()))?
            }
        };
        Ok(adapter)
    }

    /// Builds the context on a given adapter (tests run on every adapter [`Gpu::adapters`] finds).
    ///
    /// # Errors
    /// [`Error::Gpu`] when the device or a pipeline cannot be created.
    pub fn from_adapter(adapter: wgpu::Adapter, options: GpuOptions) -> Result<Gpu> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        let wanted = wgpu::Features::TIMESTAMP_QUERY;
        let features = adapter.features() & wanted;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("quatflux"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open a device on {}: {e}", info.name)))?;
        let report = AdapterReport {
            name: info.name.clone(),
            backend: info.backend,
            device_type: info.device_type,
            driver: format!("{} {}", info.driver, info.driver_info)
                .trim()
                .to_string(),
            max_binding: limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size),
            max_workgroups: limits.max_compute_workgroups_per_dimension,
            timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
        };
        let device_error = Arc::new(Mutex::new(None));
        let sink = device_error.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| e.to_string());
        }));

        let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let uniform = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quatflux elementwise"),
            entries: &[
                uniform(0),
                storage(1, true),
                storage(2, true),
                storage(3, false),
                storage(4, false),
            ],
        });
        let scan_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quatflux scan"),
            entries: &[
                uniform(0),
                storage(1, true),
                storage(2, false),
                storage(3, false),
                storage(4, false),
                storage(5, false),
            ],
        });
        let pipeline_layout = |layout: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("quatflux"),
                bind_group_layouts: &[Some(layout)],
                ..Default::default()
            })
        };
        let (elementwise_layout, scan_pipeline_layout) =
            (pipeline_layout(&layout), pipeline_layout(&scan_layout));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pipelines = Kernel::ALL
            .iter()
            .map(|&kernel| {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(kernel.file()),
                    source: wgpu::ShaderSource::Wgsl(kernel.module_source().into()),
                });
                let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(kernel.file()),
                    layout: Some(if kernel.layout() == Layout::Scan {
                        &scan_pipeline_layout
                    } else {
                        &elementwise_layout
                    }),
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    cache: None,
                });
                (kernel, pipeline)
            })
            .collect();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "building the kernels on {}: {e}",
                info.name
            )));
        }
        let pool = Pool {
            sets: [None, None],
            belt: wgpu::util::StagingBelt::new(device.clone(), CHUNK_BYTES),
        };
        Ok(Gpu {
            device,
            queue,
            report,
            layout,
            scan_layout,
            scan: Mutex::new(None),
            imu_pool: Mutex::new(None),
            pipelines,
            pool: Mutex::new(pool),
            options,
            device_error,
        })
    }

    /// The adapter in use and its limits.
    pub fn adapter(&self) -> &AdapterReport {
        &self.report
    }

    /// Records one compute pass per (kernel, bind group, workgroups), in order.
    pub(super) fn encode_passes(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        passes: &[(Kernel, &wgpu::BindGroup, u32)],
    ) {
        for &(kernel, bind_group, workgroups) in passes {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(kernel.file()),
                timestamp_writes: None,
            });
            pass.set_pipeline(self.pipeline(kernel));
            pass.set_bind_group(0, bind_group, &[]);
            pass.dispatch_workgroups(workgroups, 1, 1);
        }
    }

    fn pipeline(&self, kernel: Kernel) -> &wgpu::ComputePipeline {
        &self
            .pipelines
            .iter()
            .find(|(k, _)| *k == kernel)
            .expect("every kernel has a pipeline")
            .1
    }

    /// Rows per chunk for rows of these sizes: within one binding and CHUNK_BYTES.
    fn chunk_rows(&self, row_bytes: usize) -> usize {
        let limit = self.report.max_binding.min(CHUNK_BYTES) / row_bytes as u64;
        let rows = self
            .options
            .chunk_rows
            .map_or(limit, |r| (r as u64).min(limit));
        rows.max(1) as usize
    }

    fn new_set(&self, capacity: [u64; 3]) -> BufferSet {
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

    /// Maps `slice` for reading once submission `index` has completed, and returns its view.
    pub(super) fn map_read(
        &self,
        slice: wgpu::BufferSlice<'_>,
        index: wgpu::SubmissionIndex,
    ) -> Result<wgpu::BufferView> {
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| Error::Gpu(format!("waiting for {}: {e}", self.report.name)))?;
        rx.recv()
            .map_err(|_| Error::Gpu("readback callback never ran".into()))?
            .map_err(|e| Error::Gpu(format!("mapping the readback buffer: {e}")))?;
        self.device_error()?;
        slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading back: {e}")))
    }

    /// Blocks until submission `index` has run, then reports any device error.
    pub(super) fn wait(&self, index: wgpu::SubmissionIndex) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| Error::Gpu(format!("waiting for {}: {e}", self.report.name)))?;
        self.device_error()
    }

    fn device_error(&self) -> Result<()> {
        match self
            .device_error
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
        {
            Some(e) => Err(Error::Gpu(format!("{}: {e}", self.report.name))),
            None => Ok(()),
        }
    }

    /// Runs `job` over all its rows in chunks, handing each chunk's output bytes to `sink`
    /// (first row of the chunk, bytes) in order.
    pub(crate) fn run(
        &self,
        job: &Job<'_>,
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
        let Pool { sets, belt } = &mut *pool;
        for slot in sets.iter_mut() {
            let fits = slot.as_ref().is_some_and(|s| {
                s.capacity
                    .iter()
                    .zip(&capacity)
                    .all(|(have, want)| have >= want)
            });
            if !fits {
                let grown = match slot.as_ref() {
                    Some(s) => std::array::from_fn(|i| s.capacity[i].max(capacity[i])),
                    None => capacity,
                };
                *slot = Some(self.new_set(grown));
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
            let [first_set, second_set] = &mut *sets;
            let (set, other) = if turn % 2 == 0 {
                (first_set, second_set)
            } else {
                (second_set, first_set)
            };
            let set = set.as_mut().expect("allocated above");
            finish(set, &mut report)?; // the chunk this set held two turns ago
            let mut encoder = self
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some(job.kernel.file()),
                });
            let mut upload = |target: &wgpu::Buffer, data: &[u8]| {
                let size =
                    wgpu::BufferSize::new(data.len() as u64).expect("a chunk has at least one row");
                belt.write_buffer(&mut encoder, target, 0, size)
                    .copy_from_slice(data);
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
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(job.kernel.file()),
                    timestamp_writes: None,
                });
                pass.set_pipeline(self.pipeline(job.kernel));
                pass.set_bind_group(0, &set.bind_group, &[]);
                let groups = (rows as u32).div_ceil(WORKGROUP).clamp(1, groups_cap);
                pass.dispatch_workgroups(groups, 1, 1);
            }
            encoder.copy_buffer_to_buffer(&set.status, 0, &set.readback, 0, 16);
            encoder.copy_buffer_to_buffer(
                &set.out,
                0,
                &set.readback,
                16,
                (rows * job.out_row) as u64,
            );
            let index = self.queue.submit([encoder.finish()]);
            belt.recall();
            set.pending = Some((index, start, rows));
            // While this chunk runs, read back the previous one.
            if let Some(other) = other.as_mut() {
                finish(other, &mut report)?;
            }
            start += rows;
            turn += 1;
        }
        for set in sets.iter_mut().flatten() {
            finish(set, &mut report)?;
        }
        self.device_error()?;
        Ok(report)
    }
}
