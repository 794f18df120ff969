//! `quatflux random`: uniform random rotations from the library's documented stream (the same
//! rows for a seed on every machine and thread count; see `cpu::f64::random_rotations`).

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::Precision;
use super::context::{Context, check_interrupt};
use super::stream::quats_from_xyzw;
use quatflux::cpu::{f32 as c32, f64 as c64};

/// The options of `quatflux random`.
#[derive(Args, Debug)]
pub struct RandomArgs {
    /// How many rotations.
    #[arg(long)]
    pub n: u64,
    /// The stream's seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output: qx,qy,qz,qw rows (f64 unless --precision f32).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `quatflux random`.
pub fn random(ctx: &Context, args: RandomArgs) -> Result<()> {
    // No input to take the precision from: f64 unless asked (f32 rows are the f64 ones rounded).
    let p = ctx.precision.unwrap_or(Precision::F64);
    let mut sink = ctx.create(&args.out, &ctx.quat_header(), &[4], p)?;
    let mut first = 0u64;
    while first < args.n {
        check_interrupt()?;
        let rows = (args.n - first).min(ctx.chunk_rows as u64) as usize;
        match p {
            Precision::F32 => {
                let mut q = vec![glam::Quat::IDENTITY; rows];
                c32::random_rotations(args.seed, first, &mut q)?;
                let mut values: Vec<f32> = bytemuck::cast_slice(&q).to_vec();
                quats_from_xyzw(ctx.order, &mut values);
                sink.write_as(&values)?;
            }
            Precision::F64 => {
                let mut q = vec![glam::DQuat::IDENTITY; rows];
                c64::random_rotations(args.seed, first, &mut q)?;
                let mut values: Vec<f64> = bytemuck::cast_slice(&q).to_vec();
                quats_from_xyzw(ctx.order, &mut values);
                sink.write_as(&values)?;
            }
        }
        first += rows as u64;
    }
    sink.finish()?;
    ctx.note(format!(
        "{} random rotations (seed {}) into {}",
        args.n,
        args.seed,
        args.out.display()
    ));
    Ok(())
}
