//! `quatflux angle`: the rotation angle of each quaternion, or the angle between two
//! orientations (one row of either standing for every row of the other), in [0, π].

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use super::context::{Context, by_precision, check_columns, header, quats_expect};
use super::pair::{open_pair, quat_of, rows_or_one, streamed};
use super::stream::{Input, Output, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
use quatflux::AngleUnit;
use quatflux::io;

/// Rows of one angle.
const ANGLES: Output = Output {
    width: 1,
    quats: false,
};

/// The options of `quatflux angle`.
#[derive(Args, Debug)]
pub struct AngleArgs {
    /// Quaternions whose rotation angle is wanted (scipy `magnitude()`).
    #[arg(long, conflicts_with_all = ["left", "right"], required_unless_present_all = ["left", "right"])]
    pub quats: Option<PathBuf>,
    /// First orientations (N rows, or one row for every right): the angle of left⁻¹ ⊗ right.
    #[arg(long, requires = "right")]
    pub left: Option<PathBuf>,
    /// Second orientations (N rows, or one row for every left).
    #[arg(long, requires = "left")]
    pub right: Option<PathBuf>,
    /// Output: one column, angle.
    #[arg(long)]
    pub out: PathBuf,
    /// Write degrees instead of radians.
    #[arg(long)]
    pub degrees: bool,
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. left.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux angle`.
pub fn angle(ctx: &Context, args: AngleArgs) -> Result<()> {
    let unit = if args.degrees {
        AngleUnit::Degrees
    } else {
        AngleUnit::Radians
    };
    let expect = quats_expect();
    let done = match (&args.quats, &args.left, &args.right) {
        (Some(quats), None, None) => {
            io::check_output(&args.out, &[quats])?;
            check_columns(&args.columns, &[("quats", &expect)])?;
            let source = ctx.open_input(quats, &expect, "quats", &args.columns)?;
            let p = ctx.precision(&[&source])?;
            let mut sink = ctx.create(&args.out, &header(&["angle"]), &[1], p)?;
            let mut inputs = [Input {
                source,
                kind: RowKind::Quat,
                field: "quats",
            }];
            let done = by_precision!(ctx, p, m, engine => {
                let (mut qs, mut os) = (Vec::new(), Vec::new());
                stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, ANGLES, |bufs, n, out| {
                    let quats: &[m::Quat] = rows_of(&bufs[0], &mut qs);
                    fill_rows(out, n, &mut os, |res: &mut [m::Real]| engine.magnitude(quats, unit, res))
                })?
            });
            sink.finish()?;
            done
        }
        (None, Some(left), Some(right)) => {
            io::check_output(&args.out, &[left, right])?;
            check_columns(&args.columns, &[("left", &expect), ("right", &expect)])?;
            let opened = open_pair(
                ctx,
                (left, &expect, RowKind::Quat, "left"),
                (right, &expect, RowKind::Quat, "right"),
                &args.columns,
            )?;
            let p = ctx.precision(&[&opened[0].source, &opened[1].source])?;
            let mut sink = ctx.create(&args.out, &header(&["angle"]), &[1], p)?;
            let (mut inputs, ones) = streamed(opened.into());
            let done = by_precision!(ctx, p, m, engine => {
                let one: Vec<Option<[m::Quat; 1]>> = ones.iter().map(|o| o.as_ref().map(|r| [quat_of!(m, r)])).collect();
                let (mut ls, mut rs, mut os) = (Vec::new(), Vec::new(), Vec::new());
                stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, ANGLES, |bufs, n, out| {
                    let mut k = 0;
                    let l: &[m::Quat] = rows_or_one!(&one[0], bufs, k, &mut ls);
                    let r: &[m::Quat] = rows_or_one!(&one[1], bufs, k, &mut rs);
                    fill_rows(out, n, &mut os, |res: &mut [m::Real]| engine.angle_between(l, r, unit, res))
                })?
            });
            sink.finish()?;
            done
        }
        _ => bail!(
            "give --quats (each rotation's angle), or --left and --right (the angle between them)"
        ),
    };
    ctx.note(format!("{} angles into {}", done.rows, args.out.display()));
    Ok(())
}
