//! `quatflux compose`: quaternions multiplied row by row.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, quats_expect};
use super::stream::{Input, QUATS, RowKind, fill_rows, rows_of, stream_rows};
use quatflux::io::{self};

/// The options of `quatflux compose`.
#[derive(Args, Debug)]
pub struct ComposeArgs {
    /// Left factors (applied second).
    #[arg(long)]
    pub left: PathBuf,
    /// Right factors (applied first).
    #[arg(long)]
    pub right: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `quatflux compose`.
pub fn compose(ctx: &Context, args: ComposeArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.left, &args.right])?;
    let left = ctx.open(&args.left, &quats_expect())?;
    let right = ctx.open(&args.right, &quats_expect())?;
    let p = ctx.precision(&[&left, &right])?;
    let mut sink = ctx.create(&args.out, &ctx.quat_header(), &[4], p)?;
    let mut inputs = [
        Input {
            source: left,
            kind: RowKind::Quat,
            field: "left",
        },
        Input {
            source: right,
            kind: RowKind::Quat,
            field: "right",
        },
    ];
    let done = by_precision!(ctx, p, m, engine => {
        let (mut ls, mut rs, mut os) = (Vec::new(), Vec::new(), Vec::new());
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let left: &[m::Quat] = rows_of(&bufs[0], &mut ls);
            let right: &[m::Quat] = rows_of(&bufs[1], &mut rs);
            fill_rows(out, n, &mut os, |res| engine.compose_each(left, right, res))
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "composed {} pairs into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
