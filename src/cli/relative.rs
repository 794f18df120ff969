//! `quatflux relative`: the rotation of each `to` relative to its `from` (body `from⁻¹ ⊗ to`,
//! world `to ⊗ from⁻¹`), one row of either standing for every row of the other.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};

use super::context::{Context, by_precision, check_columns, quats_expect};
use super::pair::{open_pair, quat_of, rows_or_one, streamed};
use super::stream::{QUATS, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
use quatflux::Frame;
use quatflux::io;

/// The frame a relative rotation is expressed in.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameArg {
    /// `from⁻¹ ⊗ to`: `to` seen from `from` (scipy `a.inv() * b`).
    Body,
    /// `to ⊗ from⁻¹`: the turn from `from` to `to` in the fixed frame (scipy `b * a.inv()`).
    World,
}

/// The options of `quatflux relative`.
#[derive(Args, Debug)]
pub struct RelativeArgs {
    /// Reference orientations: N rows, or one row for every `to`.
    #[arg(long)]
    pub from: PathBuf,
    /// Orientations: N rows, or one row for every `from`.
    #[arg(long)]
    pub to: PathBuf,
    /// Output (unit quaternions, qx,qy,qz,qw).
    #[arg(long)]
    pub out: PathBuf,
    /// body: from⁻¹ ⊗ to; world: to ⊗ from⁻¹.
    #[arg(long, value_enum, default_value_t = FrameArg::Body)]
    pub frame: FrameArg,
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. from.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux relative`.
pub fn relative(ctx: &Context, args: RelativeArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.from, &args.to])?;
    let expect = quats_expect();
    check_columns(&args.columns, &[("from", &expect), ("to", &expect)])?;
    let frame = match args.frame {
        FrameArg::Body => Frame::Body,
        FrameArg::World => Frame::World,
    };
    let opened = open_pair(
        ctx,
        (&args.from, &expect, RowKind::Quat, "from"),
        (&args.to, &expect, RowKind::Quat, "to"),
        &args.columns,
    )?;
    let p = ctx.precision(&[&opened[0].source, &opened[1].source])?;
    let mut sink = ctx.create(&args.out, &ctx.quat_header(), &[4], p)?;
    let (mut inputs, ones) = streamed(opened.into());
    let done = by_precision!(ctx, p, m, engine => {
        let one: Vec<Option<[m::Quat; 1]>> = ones.iter().map(|o| o.as_ref().map(|r| [quat_of!(m, r)])).collect();
        let (mut fs, mut ts, mut os) = (Vec::new(), Vec::new(), Vec::new());
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let mut k = 0;
            let from: &[m::Quat] = rows_or_one!(&one[0], bufs, k, &mut fs);
            let to: &[m::Quat] = rows_or_one!(&one[1], bufs, k, &mut ts);
            fill_rows(out, n, &mut os, |res| engine.relative(from, to, frame, res))
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "{} relative rotations into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
