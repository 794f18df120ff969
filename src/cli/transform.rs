//! `quatflux transform`: points moved by rigid transforms, `p′ = R(q)·p + t` (scipy
//! `RigidTransform.apply`), one pose for every point or one pose per point.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use super::context::{Context, by_precision, check_columns, header, quats_expect};
use super::pair::{open_maybe_one, open_streamed, quat_of, rows_or_one, streamed, vec3_of};
use super::stream::{Output, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};
use quatflux::io::{self, Expect};

/// Rows of moved points.
const POINTS: Output = Output {
    width: 3,
    quats: false,
};

/// What a translations input holds: `tx,ty,tz` (`x,y,z` also accepted).
pub fn translations_expect() -> Expect {
    Expect::named("translations", &[&["tx", "x"], &["ty", "y"], &["tz", "z"]])
}

/// The options of `quatflux transform`.
#[derive(Args, Debug)]
pub struct TransformArgs {
    /// The poses' rotations: one row per point, or one row for every point.
    #[arg(long)]
    pub quats: PathBuf,
    /// The poses' translations, tx,ty,tz: as many rows as --quats.
    #[arg(long)]
    pub translations: PathBuf,
    /// Points, x,y,z rows.
    #[arg(long)]
    pub points: PathBuf,
    /// Output: x,y,z rows.
    #[arg(long)]
    pub out: PathBuf,
    /// Apply the inverse transforms, R(q)⁻¹·(p − t).
    #[arg(long)]
    pub inverse: bool,
    /// Input columns under other names: NAME=HEADER (tx=X), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. points.x=px).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux transform`.
pub fn transform(ctx: &Context, args: TransformArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.quats, &args.translations, &args.points])?;
    let (qe, te, pe) = (
        quats_expect(),
        translations_expect(),
        Expect::vectors("points", ""),
    );
    check_columns(
        &args.columns,
        &[("quats", &qe), ("translations", &te), ("points", &pe)],
    )?;
    let quats = open_maybe_one(ctx, &args.quats, &qe, RowKind::Quat, "quats", &args.columns)?;
    let translations = if quats.one.is_some() {
        let t = open_maybe_one(
            ctx,
            &args.translations,
            &te,
            RowKind::Values,
            "translations",
            &args.columns,
        )?;
        if t.one.is_none() {
            bail!(
                "{} holds one pose's rotation but {} more than one translation: give one translation for one pose, or one pose per point",
                args.quats.display(),
                args.translations.display()
            );
        }
        t
    } else {
        open_streamed(
            ctx,
            &args.translations,
            &te,
            RowKind::Values,
            "translations",
            &args.columns,
        )?
    };
    let points = open_streamed(
        ctx,
        &args.points,
        &pe,
        RowKind::Values,
        "points",
        &args.columns,
    )?;
    let p = ctx.precision(&[&quats.source, &translations.source, &points.source])?;
    let mut sink = ctx.create(&args.out, &header(&["x", "y", "z"]), &[3], p)?;
    let (mut inputs, ones) = streamed(vec![quats, translations, points]);
    let done = by_precision!(ctx, p, m, engine => {
        let q1: Option<[m::Quat; 1]> = ones[0].as_ref().map(|r| [quat_of!(m, r)]);
        let t1: Option<[m::Vec3; 1]> = ones[1].as_ref().map(|r| [vec3_of!(m, r)]);
        let (mut qs, mut ts, mut ps, mut os) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, POINTS, |bufs, n, out| {
            let mut k = 0;
            let q: &[m::Quat] = rows_or_one!(&q1, bufs, k, &mut qs);
            let t: &[m::Vec3] = rows_or_one!(&t1, bufs, k, &mut ts);
            let pts: &[m::Vec3] = rows_or_one!(&None::<[m::Vec3; 1]>, bufs, k, &mut ps);
            fill_rows(out, n, &mut os, |res| {
                if args.inverse { engine.transform_inverse(q, t, pts, res) } else { engine.transform(q, t, pts, res) }
            })
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "moved {} points into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
