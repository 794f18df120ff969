//! `quatflux compose`: quaternions multiplied row by row.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, dtype, quats_expect};
use super::stream::{Input, RowKind, stream_rows};
use quatflux::io::{self, Sink};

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
    let mut sink = Sink::create(&args.out, &ctx.quat_header(), &[4], dtype(p))?;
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
        let (mut left_quats, mut right_quats) = (Vec::new(), Vec::new());
        stream_rows(ctx, p, &mut inputs, &mut sink, 4, |bufs, n, out| {
            for (q, buf) in [(&mut left_quats, &bufs[0]), (&mut right_quats, &bufs[1])] {
                q.clear();
                q.extend(buf.chunks_exact(4).map(|c| m::Quat::from_array(ctx.quat_xyzw(c).map(|x| x as m::Real))));
            }
            let mut res = vec![m::Quat::IDENTITY; n];
            engine.compose_each(&left_quats, &right_quats, &mut res)?;
            out.extend(res.iter().flat_map(|q| ctx.order.from_xyzw(q.to_array())).map(|x| x as f64));
            Ok(())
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
