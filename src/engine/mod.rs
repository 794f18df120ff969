//! One API over both engines, chosen once: [`Engine::f32`] runs on the GPU or the CPU engine,
//! [`Engine::f64`] on the CPU engine, with the same method names and contracts.
//!
//! The facades are generated from the operation table (`src/ops.rs`), so the f32 and f64 APIs
//! cannot drift apart, and an operation added to the table is on both. The library never prints: what a front-end may want to show (the engine chosen, why a
//! software adapter was passed over) is in [`Engine::notes`] and goes to the `log` facade.

use crate::error::{Error, Result};
use crate::gpu::{Gpu, GpuOptions};

mod generated;
mod imu;
mod interp;

/// The work (rows) below which [`Backend::Auto`] takes the CPU engine without creating a GPU
/// instance, when told the size ([`Engine::auto_for`]): opening a GPU costs more than the CPU
/// engine's whole run of fewer rows on any operation (derivation in docs/gpu.md).
pub const AUTO_GPU_MIN_ROWS: usize = 1 << 18;

/// Which engine runs the f32 calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// A real GPU when one is found; otherwise the CPU engine, with a note saying why. A software
    /// adapter (lavapipe, llvmpipe, WARP) is not chosen automatically: on the same cores the CPU
    /// engine is much faster (measured 14× on `rotate_each`); [`Backend::Gpu`] forces it. Told a
    /// work size under [`AUTO_GPU_MIN_ROWS`] ([`Engine::auto_for`]), it looks for no GPU at all.
    #[default]
    Auto,
    /// The GPU, or an error when there is no adapter.
    Gpu,
    /// The CPU engine.
    Cpu,
}

/// The engines, chosen once: the GPU context when the f32 calls run there, and the notes of
/// that choice.
pub struct Engine {
    gpu: Option<Gpu>,
    notes: Vec<String>,
}

/// The f32 operations, on the GPU when the [`Engine`] has one, else on [`crate::cpu::f32`].
#[derive(Clone, Copy)]
pub struct F32<'a> {
    gpu: Option<&'a Gpu>,
}

/// The f64 operations, on [`crate::cpu::f64`] (the GPU kernels are f32).
#[derive(Clone, Copy, Debug, Default)]
pub struct F64;

impl Engine {
    /// An engine on `backend`, with the default GPU options.
    ///
    /// # Errors
    /// [`Backend::Gpu`] without an adapter: [`Error::NoAdapter`]; a device that fails: [`Error::Gpu`].
    pub fn new(backend: Backend) -> Result<Engine> {
        Engine::with_options(backend, GpuOptions::default())
    }

    /// The CPU engine: no GPU instance is created.
    pub fn cpu() -> Engine {
        Engine {
            gpu: None,
            notes: Vec::new(),
        }
    }

    /// An engine whose f32 calls run on `gpu`, a context the caller built (on an adapter of its
    /// choice, e.g. from [`Gpu::adapters`]).
    pub fn from_gpu(gpu: Gpu) -> Engine {
        let mut engine = Engine {
            gpu: Some(gpu),
            notes: Vec::new(),
        };
        engine.notes.push(engine.describe());
        engine
    }

    /// An engine on `backend`, choosing the adapter with `options`.
    ///
    /// # Errors
    /// As [`Engine::new`].
    pub fn with_options(backend: Backend, options: GpuOptions) -> Result<Engine> {
        Engine::with_options_for(backend, options, None)
    }

    /// [`Backend::Auto`] for a job of `rows` rows: the CPU engine, with no GPU instance created,
    /// under [`AUTO_GPU_MIN_ROWS`]; else as [`Engine::new`].
    ///
    /// # Errors
    /// As [`Engine::new`].
    pub fn auto_for(rows: usize) -> Result<Engine> {
        Engine::with_options_for(Backend::Auto, GpuOptions::default(), Some(rows))
    }

    /// An engine on `backend` for a job of `rows` rows when known (the hint only changes
    /// [`Backend::Auto`]: see [`Engine::auto_for`]), choosing the adapter with `options`.
    ///
    /// # Errors
    /// As [`Engine::new`].
    pub fn with_options_for(
        backend: Backend,
        options: GpuOptions,
        rows: Option<usize>,
    ) -> Result<Engine> {
        let (gpu, note) = match backend {
            Backend::Cpu => (None, None),
            Backend::Gpu => (Some(Gpu::new(options)?), None),
            // Creating an instance alone costs tens of milliseconds and tens of MB (the drivers
            // load): more than the CPU engine needs for the whole job.
            Backend::Auto if rows.is_some_and(|n| n < AUTO_GPU_MIN_ROWS) => {
                let n = rows.unwrap_or(0);
                let note = format!(
                    "{n} row{} too few for a GPU to gain (under {AUTO_GPU_MIN_ROWS} rows): the CPU \
                     engine, no GPU looked for",
                    if n == 1 { " is" } else { "s are" }
                );
                (None, Some(note))
            }
            // The adapter is looked at before a device is opened or a kernel built: a software
            // one is passed over at the cost of the look alone.
            Backend::Auto => match Gpu::choose_adapter(&options) {
                Ok(adapter) if adapter.get_info().device_type == wgpu::DeviceType::Cpu => {
                    let note = format!(
                        "only a software GPU adapter ({}), using the CPU engine, which is faster on the same cores \
                         (Backend::Gpu, or --backend gpu in the command, forces the adapter)",
                        adapter.get_info().name
                    );
                    (None, Some(note))
                }
                Ok(adapter) => (Some(Gpu::from_adapter(adapter, options)?), None),
                Err(Error::NoAdapter(why)) => (
                    None,
                    Some(format!("no GPU adapter, using the CPU engine ({why})")),
                ),
                Err(e) => return Err(e),
            },
        };
        let mut engine = Engine {
            gpu,
            notes: Vec::new(),
        };
        if let Some(note) = note {
            log::info!("{note}");
            engine.notes.push(note);
        }
        let chosen = engine.describe();
        log::info!("{chosen}");
        engine.notes.push(chosen);
        Ok(engine)
    }

    /// What the choice of engine has to say, in order: why a GPU was passed over, if it was, then
    /// the engine in use ([`Engine::describe`]). Also sent to the `log` facade at `info` level.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The GPU context, when the f32 calls run on the GPU.
    pub fn gpu(&self) -> Option<&Gpu> {
        self.gpu.as_ref()
    }

    /// Which engine runs the f32 calls, in words.
    pub fn describe(&self) -> String {
        match &self.gpu {
            Some(gpu) => format!("GPU: {}", gpu.adapter()),
            None => format!("CPU: {} threads", rayon::current_num_threads()),
        }
    }

    /// The f32 operations, on the engine chosen at creation.
    pub fn f32(&self) -> F32<'_> {
        F32 {
            gpu: self.gpu.as_ref(),
        }
    }

    /// The f64 operations (the CPU engine).
    pub fn f64(&self) -> F64 {
        F64
    }
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe())
    }
}
