//! `quatflux compose`: quaternions multiplied row by row.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, check_columns, quats_expect};
use super::stream::{Input, QUATS, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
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
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. quats.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux compose`.
pub fn compose(ctx: &Context, args: ComposeArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.left, &args.right])?;
    let expect = quats_expect();
    check_columns(&args.columns, &[("left", &expect), ("right", &expect)])?;
    let left = ctx.open_input(&args.left, &expect, "left", &args.columns)?;
    let right = ctx.open_input(&args.right, &expect, "right", &args.columns)?;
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
