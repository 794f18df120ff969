//! `quatflux normalize`: unit quaternions, with scipy's canonical sign or with signs made
//! continuous along the track.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, check_columns, quats_expect};
use super::stream::{Input, QUATS, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
use quatflux::io;

/// The options of `quatflux normalize`.
#[derive(Args, Debug)]
pub struct NormalizeArgs {
    /// Quaternions.
    #[arg(long)]
    pub quats: PathBuf,
    /// Output: unit quaternions.
    #[arg(long)]
    pub out: PathBuf,
    /// scipy's canonical sign (`as_quat(canonical=True)`): w > 0, or with w = 0 the first
    /// non-zero of x, y, z positive.
    #[arg(long, conflicts_with = "continuous")]
    pub canonical: bool,
    /// Flip signs along the track so that consecutive rows have a non-negative dot product (the
    /// first row keeps its sign): what plotting and interpolation need.
    #[arg(long)]
    pub continuous: bool,
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. quats.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux normalize`.
pub fn normalize(ctx: &Context, args: NormalizeArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.quats])?;
    if args.continuous {
        ctx.require_on_invalid_error("normalize --continuous")?;
    }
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
        // The last row written, whose sign the next chunk continues.
        let mut last: Option<m::Quat> = None;
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let quats: &[m::Quat] = rows_of(&bufs[0], &mut qs);
            fill_rows(out, n, &mut os, |res: &mut [m::Quat]| {
                if args.canonical {
                    engine.canonical(quats, res)
                } else if args.continuous {
                    engine.continuous(quats, res)?;
                    if let (Some(l), Some(first)) = (last, res.first())
                        && l.dot(*first) < 0.0
                    {
                        res.iter_mut().for_each(|q| *q = -*q);
                    }
                    last = res.last().copied().or(last);
                    Ok(())
                } else {
                    engine.normalize(quats, res).map(|_| ())
                }
            })
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "normalized {} quaternions into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
