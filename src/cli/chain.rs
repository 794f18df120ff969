//! `quatflux chain`: K quaternions per row multiplied into one, the first applied first.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, dtype};
use super::stream::{Input, RowKind, stream_rows};
use quatflux::io::{self, Expect, Sink};

/// The options of `quatflux chain`.
#[derive(Args, Debug)]
pub struct ChainArgs {
    /// Rows of K quaternions, 4·K columns.
    #[arg(long)]
    pub quats: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `quatflux chain`.
pub fn chain(ctx: &Context, args: ChainArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.quats])?;
    let expect = Expect {
        what: "chains of quaternions".into(),
        dims: vec![None, Some(4)],
        single: false,
    };
    let source = ctx.open(&args.quats, &expect)?;
    let k = source.dims()[0];
    let p = ctx.precision(&[&source])?;
    let mut sink = Sink::create(&args.out, &ctx.quat_header(), &[4], dtype(p))?;
    let mut inputs = [Input {
        source,
        kind: RowKind::Values,
        field: "quats",
    }];
    let order = ctx.order;
    let done = by_precision!(ctx, p, m, engine => {
        let mut quats = Vec::new();
        stream_rows(ctx, p, &mut inputs, &mut sink, 4, |bufs, n, out| {
            quats.clear();
            quats.extend(bufs[0].chunks_exact(4).map(|c| m::Quat::from_array(ctx.quat_xyzw(c).map(|x| x as m::Real))));
            let mut res = vec![m::Quat::IDENTITY; n];
            // The library counts quaternions; the file counts rows of k.
            engine.chain(&quats, k, &mut res).map_err(|err| match err {
                quatflux::Error::NonFinite { row, .. } => quatflux::Error::NonFinite { field: "quats", row: row / k },
                quatflux::Error::ZeroNorm { row, .. } => quatflux::Error::ZeroNorm { field: "quats", row: row / k },
                quatflux::Error::NormOverflow { row, .. } => quatflux::Error::NormOverflow { field: "quats", row: row / k },
                other => other,
            })?;
            out.extend(res.iter().flat_map(|q| order.from_xyzw(q.to_array())).map(|x| x as f64));
            Ok(())
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "chained {} rows of {k} into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
