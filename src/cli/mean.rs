//! `quatflux mean`: the mean rotation of all rows, or one per group (scipy's `Rotation.mean`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use glam::{DQuat, Quat};

use super::Precision;
use super::context::{Context, check_columns};
use super::values::{List, parse_columns};
use super::whole::{
    in_file, output_has_names, read_column, read_groups, read_quats, require_every_row, same_rows,
    write_rows,
};
use quatflux::io::{self, Expect};

/// The options of `quatflux mean`.
#[derive(Args, Debug)]
pub struct MeanArgs {
    /// Rotations to average (q and −q count alike).
    #[arg(long)]
    pub quats: PathBuf,
    /// Weights: a `weight` column, one finite value ≥ 0 per row (may be the --quats file).
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// Group labels: a `group` column of integers, one per row (may be the --quats file); one
    /// mean per label, in ascending label order.
    #[arg(long)]
    pub groups: Option<PathBuf>,
    /// Output: qx,qy,qz,qw (w ≥ 0), with a `group` column first when grouped and the format
    /// names its columns (CSV, Parquet, Arrow).
    #[arg(long)]
    pub out: PathBuf,
    /// Input columns under other names: NAME=HEADER (qw=W, weight=w, group=id).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux mean`.
pub fn mean(ctx: &Context, args: MeanArgs) -> Result<()> {
    let mut inputs = vec![&args.quats];
    inputs.extend(args.weights.iter());
    inputs.extend(args.groups.iter());
    let inputs: Vec<&std::path::Path> = inputs.iter().map(|p| p.as_path()).collect();
    io::check_output(&args.out, &inputs)?;
    require_every_row(ctx, "mean")?;
    let quats_e = Expect::quaternions();
    let weight_e = Expect::named("weights", &[&["weight"]]);
    let group_e = Expect::named("groups", &[&["group"]]);
    check_columns(
        &args.columns,
        &[
            ("quats", &quats_e),
            ("weights", &weight_e),
            ("groups", &group_e),
        ],
    )?;
    let (source, quats) = read_quats(ctx, &args.quats, "quats", &args.columns)?;
    let weights = match &args.weights {
        Some(path) => {
            let (_, w) = read_column(ctx, path, "weights", "weight", &args.columns)?;
            same_rows(("quats", quats.len()), ("weights", w.len()))?;
            Some(w)
        }
        None => None,
    };
    let groups = match &args.groups {
        Some(path) => {
            let g = read_groups(ctx, path, &args.columns)?;
            same_rows(("quats", quats.len()), ("groups", g.len()))?;
            Some(g)
        }
        None => None,
    };
    let p = ctx.precision(&[&source])?;
    let engine = match p {
        Precision::F32 => Some(ctx.engine()?.f32()),
        Precision::F64 => None,
    };
    let (labels, means) = average(engine, &quats, weights.as_deref(), groups.as_deref())
        .map_err(|e| in_file(e, &args.quats))?;
    let labelled = groups.is_some() && output_has_names(ctx, &args.out)?;
    let mut header = Vec::new();
    if labelled {
        header.push("group".to_string());
    }
    header.extend(ctx.quat_header());
    let mut rows = Vec::new();
    for (label, q) in labels.iter().zip(&means) {
        if labelled {
            rows.push(*label as f64);
        }
        rows.extend(ctx.order.from_xyzw(*q));
    }
    write_rows(ctx, &args.out, &header, &rows, p)?;
    ctx.note(format!(
        "{} mean{} of {} rotations into {}",
        means.len(),
        if means.len() == 1 { "" } else { "s" },
        quats.len(),
        args.out.display()
    ));
    Ok(())
}

/// The means (x, y, z, w) and their labels (0 when ungrouped): on the f32 facade `engine` (the
/// GPU under `--backend gpu`), else in f64.
fn average(
    engine: Option<quatflux::F32<'_>>,
    quats: &[[f64; 4]],
    weights: Option<&[f64]>,
    groups: Option<&[i64]>,
) -> quatflux::Result<(Vec<i64>, Vec<[f64; 4]>)> {
    Ok(match engine {
        None => {
            let q: Vec<DQuat> = quats.iter().map(|q| DQuat::from_array(*q)).collect();
            let (labels, means) = match groups {
                Some(g) => quatflux::F64.mean_groups(&q, weights, g)?,
                None => (vec![0], vec![quatflux::F64.mean(&q, weights)?]),
            };
            (labels, means.iter().map(|q| q.to_array()).collect())
        }
        Some(engine) => {
            let q: Vec<Quat> = quats
                .iter()
                .map(|q| Quat::from_array(q.map(|x| x as f32)))
                .collect();
            let w: Option<Vec<f32>> = weights.map(|w| w.iter().map(|x| *x as f32).collect());
            let (labels, means) = match groups {
                Some(g) => engine.mean_groups(&q, w.as_deref(), g)?,
                None => (vec![0], vec![engine.mean(&q, w.as_deref())?]),
            };
            let means = means.iter().map(|q| q.to_array().map(f64::from)).collect();
            (labels, means)
        }
    })
}
