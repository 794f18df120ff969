//! `quatflux inverse`: the inverse rotation of each quaternion (unit).

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, check_columns, quats_expect};
use super::stream::{Input, QUATS, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
use quatflux::io;

/// The options of `quatflux inverse`.
#[derive(Args, Debug)]
pub struct InverseArgs {
    /// Quaternions.
    #[arg(long)]
    pub quats: PathBuf,
    /// Output: q*/|q| per row.
    #[arg(long)]
    pub out: PathBuf,
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. quats.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux inverse`.
pub fn inverse(ctx: &Context, args: InverseArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.quats])?;
    let expect = quats_expect();
    check_columns(&args.columns, &[("quats", &expect)])?;
    let source = ctx.open_input(&args.quats, &expect, "quats", &args.columns)?;
    let p = ctx.precision(&[&source])?;
    let mut sink = ctx.create(&args.out, &ctx.quat_header(), &[4], p)?;
    let mut inputs = [Input {
        source,
        kind: RowKind::Quat,
        field: "quats",
    }];
    let done = by_precision!(ctx, p, m, engine => {
        let (mut qs, mut os) = (Vec::new(), Vec::new());
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let quats: &[m::Quat] = rows_of(&bufs[0], &mut qs);
            fill_rows(out, n, &mut os, |res| engine.inverse(quats, res))
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "inverted {} rotations into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
