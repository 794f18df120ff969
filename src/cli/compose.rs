//! `quatflux compose`: quaternions multiplied row by row, one row of either side standing for
//! every row of the other.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, check_columns, quats_expect};
use super::pair::{open_pair, quat_of, rows_or_one, streamed};
use super::stream::{QUATS, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
use quatflux::io::{self};

/// The options of `quatflux compose`.
#[derive(Args, Debug)]
pub struct ComposeArgs {
    /// Left factors (applied second): N rows, or one row for every right factor.
    #[arg(long)]
    pub left: PathBuf,
    /// Right factors (applied first): N rows, or one row for every left factor.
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
    let opened = open_pair(
        ctx,
        (&args.left, &expect, RowKind::Quat, "left"),
        (&args.right, &expect, RowKind::Quat, "right"),
        &args.columns,
    )?;
    let p = ctx.precision(&[&opened[0].source, &opened[1].source])?;
    let mut sink = ctx.create(&args.out, &ctx.quat_header(), &[4], p)?;
    let (mut inputs, ones) = streamed(opened.into());
    let done = by_precision!(ctx, p, m, engine => {
        let one: Vec<Option<[m::Quat; 1]>> = ones.iter().map(|o| o.as_ref().map(|r| [quat_of!(m, r)])).collect();
        let (mut ls, mut rs, mut os) = (Vec::new(), Vec::new(), Vec::new());
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let mut k = 0;
            let left: &[m::Quat] = rows_or_one!(&one[0], bufs, k, &mut ls);
            let right: &[m::Quat] = rows_or_one!(&one[1], bufs, k, &mut rs);
            fill_rows(out, n, &mut os, |res| engine.compose(left, right, res))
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
