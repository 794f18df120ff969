//! `quatflux slerp`: key rotations at key times interpolated at other times (scipy's `Slerp`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use glam::{DQuat, Quat};

use super::Precision;
use super::context::{Context, check_columns};
use super::imu::inputs::times_expect;
use super::imu::units::TimeUnit;
use super::values::{List, parse_columns};
use super::whole::{
    Times, in_file, read_quats, read_times, require_every_row, same_rows, write_rows,
};
use quatflux::io::{self, Expect};

/// The options of `quatflux slerp`.
#[derive(Args, Debug)]
pub struct SlerpArgs {
    /// Key times: a `t` column (also `time`, `timestamp`), strictly increasing.
    #[arg(long)]
    pub times: PathBuf,
    /// Key rotations, one per key time (may be the same file as --times).
    #[arg(long)]
    pub quats: PathBuf,
    /// Times to interpolate at: a `t` column, in any order, within the key times.
    #[arg(long)]
    pub at: PathBuf,
    /// Output: t,qx,qy,qz,qw, one row per --at row.
    #[arg(long)]
    pub out: PathBuf,
    /// Times outside the key times take the nearest end's rotation (else they are refused).
    #[arg(long)]
    pub clamp: bool,
    /// Unit of the t columns (a Parquet/Arrow timestamp column carries its own).
    #[arg(long, value_enum, default_value_t = TimeUnit::S)]
    pub time_unit: TimeUnit,
    /// Input columns under other names: NAME=HEADER (qw=W, t=Time), or INPUT.NAME=HEADER for
    /// one input (at.t=stamp).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux slerp`.
pub fn slerp(ctx: &Context, args: SlerpArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.times, &args.quats, &args.at])?;
    require_every_row(ctx, "slerp")?;
    let quats = Expect::quaternions();
    let times = times_expect();
    check_columns(
        &args.columns,
        &[("times", &times), ("quats", &quats), ("at", &times)],
    )?;
    let keys_t = read_times(ctx, &args.times, "times", args.time_unit, &args.columns)?;
    let (source, keys) = read_quats(ctx, &args.quats, "quats", &args.columns)?;
    same_rows(("times", keys_t.seconds.len()), ("quats", keys.len()))?;
    let at = read_times(ctx, &args.at, "at", args.time_unit, &args.columns)?;
    let p = ctx.precision(&[&source])?;
    let engine = match p {
        Precision::F32 => Some(ctx.engine()?.f32()),
        Precision::F64 => None,
    };
    let out = interpolate(engine, &keys_t, &keys, &at, args.clamp).map_err(|e| {
        let path = match super::whole::subject(&e) {
            Some("keys") => &args.quats,
            Some("at") => &args.at,
            _ => &args.times,
        };
        in_file(e, path)
    })?;
    let mut header = vec!["t".to_string()];
    header.extend(ctx.quat_header());
    let mut rows = Vec::with_capacity(out.len() * 5);
    for (t, q) in at.raw.iter().zip(&out) {
        rows.push(*t);
        rows.extend(ctx.order.from_xyzw(*q));
    }
    write_rows(ctx, &args.out, &header, &rows, p)?;
    ctx.note(format!(
        "interpolated {} rotations between {} keys into {}",
        out.len(),
        keys.len(),
        args.out.display()
    ));
    Ok(())
}

/// The interpolated rotations, x, y, z, w: on the f32 facade `engine` (the GPU under
/// `--backend gpu`), else in f64.
pub fn interpolate(
    engine: Option<quatflux::F32<'_>>,
    keys_t: &Times,
    keys: &[[f64; 4]],
    at: &Times,
    clamp: bool,
) -> quatflux::Result<Vec<[f64; 4]>> {
    let at_s = at.on_line_of(keys_t);
    Ok(match engine {
        None => {
            let keys: Vec<DQuat> = keys.iter().map(|q| DQuat::from_array(*q)).collect();
            let mut out = vec![DQuat::IDENTITY; at_s.len()];
            quatflux::F64.slerp(&keys_t.seconds, &keys, &at_s, clamp, &mut out)?;
            out.iter().map(|q| q.to_array()).collect()
        }
        Some(engine) => {
            let keys: Vec<Quat> = keys
                .iter()
                .map(|q| Quat::from_array(q.map(|x| x as f32)))
                .collect();
            let mut out = vec![Quat::IDENTITY; at_s.len()];
            engine.slerp(&keys_t.seconds, &keys, &at_s, clamp, &mut out)?;
            out.iter().map(|q| q.to_array().map(f64::from)).collect()
        }
    })
}
