//! The GPU context: the adapter chosen, the device and queue, every pipeline built once, and the
//! waits and error reports every driver shares.

use std::sync::{Arc, Mutex};

use super::kernels::Layout;
use super::pool::Pool;
use super::{Kernel, imu, scan};
use crate::error::{Error, Result};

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
    /// Refuse a software (CPU-type) adapter: a benchmark or a run on a GPU machine must not time
    /// lavapipe because the vendor's driver is missing. `None` reads `QUATFLUX_REQUIRE_GPU`
    /// (`discrete` refuses one), else any adapter is taken.
    pub hardware_only: Option<bool>,
}

impl GpuOptions {
    /// Whether a software adapter is refused (see [`GpuOptions::hardware_only`]).
    pub fn refuses_software(&self) -> bool {
        self.hardware_only.unwrap_or_else(|| {
            std::env::var("QUATFLUX_REQUIRE_GPU").is_ok_and(|v| v.eq_ignore_ascii_case("discrete"))
        })
    }
}

/// What kind of device an adapter is, in words (`discrete GPU`, `CPU (software)`).
pub fn device_kind(device_type: wgpu::DeviceType) -> &'static str {
    match device_type {
        wgpu::DeviceType::DiscreteGpu => "discrete GPU",
        wgpu::DeviceType::IntegratedGpu => "integrated GPU",
        wgpu::DeviceType::VirtualGpu => "virtual GPU",
        wgpu::DeviceType::Cpu => "CPU (software)",
        wgpu::DeviceType::Other => "other device",
    }
}

/// Why a software adapter was refused, and how to get the vendor's.
const SOFTWARE_REFUSED: &str = "a hardware GPU was required (QUATFLUX_REQUIRE_GPU=discrete, or \
     GpuOptions::hardware_only), but the only adapter found runs on the CPU: the vendor's Vulkan \
     driver is missing or not visible. Install it (NVIDIA: the driver's libnvidia-gl package, which \
     puts nvidia_icd.json in /usr/share/vulkan/icd.d; in a container, the NVIDIA Container Toolkit \
     with NVIDIA_DRIVER_CAPABILITIES including graphics), then check with `quatflux info`";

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
            "{} ({:?}, {}",
            self.name,
            self.backend,
            device_kind(self.device_type)
        )?;
        if !self.driver.is_empty() {
            write!(f, ", driver {}", self.driver)?;
        }
        write!(f, ")")
    }
}

/// The largest binding a buffer may have: within both limits, rounded down to a multiple of 4
/// (a binding of 2^31 − 1 bytes, as some drivers state, would otherwise be exceeded by the
/// rounding of a buffer's size up to whole 4-byte words).
pub(crate) fn binding_limit(max_storage_binding: u64, max_buffer: u64) -> u64 {
    max_storage_binding.min(max_buffer) & !3
}

/// How to get an adapter when there is none.
const NO_ADAPTER_HINT: &str = "no GPU adapter found. On Debian/Ubuntu, Mesa's software Vulkan adapter \
     installs with `apt-get install mesa-vulkan-drivers libvulkan1`; GL through EGL needs libegl1 and \
     Mesa's llvmpipe (WGPU_BACKEND=gl). WGPU_BACKEND and WGPU_ADAPTER_NAME choose among several.";

/// The GPU engine's context: created once, reused for every call.
pub struct Gpu {
    pub(super) device: wgpu::Device,
    pub(super) queue: wgpu::Queue,
    pub(super) report: AdapterReport,
    pub(super) layout: wgpu::BindGroupLayout,
    pub(super) scan_layout: wgpu::BindGroupLayout,
    pub(super) scan: Mutex<Option<scan::ScanBuffers>>,
    pub(super) imu_pool: Mutex<Option<imu::ImuBuffers>>,
    pub(super) records: Mutex<Option<super::records::RecordsBuffers>>,
    pub(super) groups: Mutex<super::groups::GroupPool>,
    pub(super) pipelines: Vec<(Kernel, wgpu::ComputePipeline)>,
    /// The kernels built on first use, not with the context ([`Kernel::LAZY`]).
    pub(super) lazy: Vec<(Kernel, std::sync::OnceLock<wgpu::ComputePipeline>)>,
    pub(super) pool: Mutex<Pool>,
    pub(super) options: GpuOptions,
    pub(super) device_error: Arc<Mutex<Option<String>>>,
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
        let adapter = Gpu::choose_any_adapter(options)?;
        if options.refuses_software() && adapter.get_info().device_type == wgpu::DeviceType::Cpu {
            // The high-performance request may still have taken the software one: look at all.
            return Gpu::adapters(options)
                .into_iter()
                .find(|a| a.get_info().device_type != wgpu::DeviceType::Cpu)
                .ok_or_else(|| {
                    Error::NoAdapter(format!(
                        "{SOFTWARE_REFUSED} (found: {})",
                        adapter.get_info().name
                    ))
                });
        }
        Ok(adapter)
    }

    /// The adapter chosen by name or preference, software ones included.
    fn choose_any_adapter(options: &GpuOptions) -> Result<wgpu::Adapter> {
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
        // Subgroups where the adapter has them: the prefix product's block scan uses them.
        let wanted = wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::SUBGROUP;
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
            // A multiple of 4, so that a binding rounded up to whole words stays within it.
            max_binding: binding_limit(
                limits.max_storage_buffer_binding_size,
                limits.max_buffer_size,
            ),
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
                storage(6, true),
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
            .filter(|k| !Kernel::LAZY.contains(k))
            .map(|&kernel| {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(kernel.file()),
                    source: wgpu::ShaderSource::Wgsl(
                        kernel
                            .module_source_for(features.contains(wgpu::Features::SUBGROUP))
                            .into(),
                    ),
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
                    compilation_options: wgpu::PipelineCompilationOptions {
                        // The scan and sum passes write each word of their workgroup memory before
                        // reading it: zeroing it costs every workgroup a pass and a barrier (on GL
                        // an array constructor of every element, which Mesa compiles slowly).
                        zero_initialize_workgroup_memory: !matches!(
                            kernel.prelude(),
                            super::kernels::Prelude::Scan | super::kernels::Prelude::Sum
                        ),
                        ..Default::default()
                    },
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
        let pool = Pool::new(&device);
        Ok(Gpu {
            device,
            queue,
            report,
            layout,
            scan_layout,
            scan: Mutex::new(None),
            imu_pool: Mutex::new(None),
            records: Mutex::new(None),
            groups: Mutex::new(Default::default()),
            pipelines,
            lazy: Kernel::LAZY
                .iter()
                .map(|&k| (k, std::sync::OnceLock::new()))
                .collect(),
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

    pub(super) fn pipeline(&self, kernel: Kernel) -> &wgpu::ComputePipeline {
        if let Some((_, lazy)) = self.lazy.iter().find(|(k, _)| *k == kernel) {
            // A build error reaches the device's error sink, which the call's wait reports.
            return lazy.get_or_init(|| {
                let module = self
                    .device
                    .create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some(kernel.file()),
                        source: wgpu::ShaderSource::Wgsl(kernel.module_source().into()),
                    });
                let layout = self
                    .device
                    .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("quatflux"),
                        bind_group_layouts: &[Some(&self.scan_layout)],
                        ..Default::default()
                    });
                self.device
                    .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(kernel.file()),
                        layout: Some(&layout),
                        module: &module,
                        entry_point: Some("main"),
                        compilation_options: Default::default(),
                        cache: None,
                    })
            });
        }
        &self
            .pipelines
            .iter()
            .find(|(k, _)| *k == kernel)
            .expect("every kernel has a pipeline")
            .1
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

    pub(super) fn device_error(&self) -> Result<()> {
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
}

#[cfg(test)]
mod tests {
    use super::binding_limit;

    #[test]
    fn buffers_rounded_to_whole_words_stay_within_a_binding_limit_of_2_31_minus_1() {
        // Some drivers state 2^31 − 1 bytes; a chunk sized to it and rounded up to 4 bytes
        // would be one binding too large.
        let limit = binding_limit((1 << 31) - 1, u64::MAX);
        assert_eq!(limit, (1 << 31) - 4);
        assert_eq!(binding_limit(1 << 30, (1 << 31) - 1), 1 << 30);
        // Every row size the kernels use (f32 vectors, quaternions, matrices, 4·K chains, filter
        // samples), rows = limit / row as the pool sizes them, then rounded as dispatch does.
        for row in [12u64, 16, 36, 40, 48, 64, 4 * 4 * 7] {
            let rows = limit / row;
            let bytes = (rows * row).max(16).next_multiple_of(4);
            assert!(bytes <= limit, "row {row}: {bytes} > {limit}");
        }
        // The measuring helpers clamp to the limit, then round up.
        for want in [1u64, 5, limit - 1, limit, limit + 3, u64::MAX / 2] {
            assert!(want.clamp(4, limit).next_multiple_of(4) <= limit, "{want}");
        }
    }
}
