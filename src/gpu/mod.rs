//! The GPU engine: every data-parallel operation of the CPU engine as a WGSL compute kernel
//! through wgpu, in f32, checked against the CPU engine in the tests.
//!
//! One [`Gpu`] owns the instance's adapter, the device and queue, every pipeline (built once) and
//! a pool of buffers reused across calls. A call only writes buffers, encodes, submits and reads
//! back. Inputs of any length are cut into chunks that fit one storage binding (128 MiB on both
//! Mesa adapters) and at most 32 MiB each; three sets of buffers rotate, so a chunk is submitted
//! before the one two turns older is read back, the host copies split over the rayon threads, and
//! the host memory beyond the caller's slices stays at three chunks of staging and of readback.

mod context;
mod dispatch;
mod filter;
mod groups;
mod host_copy;
mod imu;
mod imu_many;
mod imu_pool;
mod interp;
pub(crate) mod kernels;
#[cfg(feature = "measure")]
mod measure;
mod ops;
mod ops_broadcast;
mod pool;
mod records;
mod scan;
mod vqf;

pub use crate::ops::Kernel;
pub use context::{AdapterReport, Gpu, GpuOptions, device_kind};
pub use groups::reductions_on_cpu;
pub use imu_many::BATCH_MAX;
pub use kernels::{Binding, Layout, Prelude, Row};
#[cfg(feature = "measure")]
pub use measure::Measured;
/// The wgpu this engine is built with (its types appear in [`AdapterReport`] and [`GpuOptions`]).
pub use wgpu;

/// The largest input or output chunk (bytes of one binding) a dispatch handles at once.
pub(crate) const CHUNK_BYTES: u64 = 32 << 20;

/// Workgroup size of every kernel (`WG` in shaders/common.wgsl).
pub(crate) const WORKGROUP: u32 = 256;
