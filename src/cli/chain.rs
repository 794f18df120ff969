//! `quatflux chain`: K quaternions per row multiplied into one, the first applied first.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, check_columns};
use super::stream::{Input, QUATS, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
use quatflux::io::{self, Expect};

/// The options of `quatflux chain`.
#[derive(Args, Debug)]
pub struct ChainArgs {
    /// Rows of K quaternions, 4·K columns.
    #[arg(long)]
    pub quats: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. quats.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux chain`.
pub fn chain(ctx: &Context, args: ChainArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.quats])?;
    let expect = Expect {
        what: "chains of quaternions".into(),
        dims: vec![None, Some(4)],
        single: false,
        columns: Vec::new(),
        exact_case: false,
    };
    // Chains are read by position: 4·K columns, whatever their names.
    check_columns(&args.columns, &[("quats", &expect)])?;
    let source = ctx.open(&args.quats, &expect)?;
    let k = source.dims()[0];
    let p = ctx.precision(&[&source])?;
    let mut sink = ctx.create(&args.out, &ctx.quat_header(), &[4], p)?;
    let mut inputs = [Input {
        source,
        kind: RowKind::Quats,
        field: "quats",
    }];
    let done = by_precision!(ctx, p, m, engine => {
        let (mut qs, mut os) = (Vec::new(), Vec::new());
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let quats: &[m::Quat] = rows_of(&bufs[0], &mut qs);
            // The library counts quaternions; the file counts rows of k.
            fill_rows(out, n, &mut os, |res| {
                engine.chain(quats, k, res).map_err(|err| err.map_row(|row| row / k).with_field("quats"))
            })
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
