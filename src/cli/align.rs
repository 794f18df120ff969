//! `quatflux align`: the rotation that best maps vectors b onto vectors a, of all rows or one
//! per group (scipy's `Rotation.align_vectors`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use glam::{DVec3, Vec3};

use super::Precision;
use super::context::{Context, check_columns};
use super::values::{List, parse_columns};
use super::whole::{
    in_file, output_has_names, read_column, read_groups, read_vectors, require_every_row,
    same_rows, subject, write_rows,
};
use quatflux::io::{self, Expect};

/// The options of `quatflux align`.
#[derive(Args, Debug)]
pub struct AlignArgs {
    /// Vectors in frame A: `ax,ay,az` (or `x,y,z`) columns.
    #[arg(long)]
    pub a: PathBuf,
    /// The same vectors seen in frame B: `bx,by,bz` (or `x,y,z`); may be the --a file.
    #[arg(long)]
    pub b: PathBuf,
    /// Weights: a `weight` column, values ≥ 0, at most one `inf` per group (a primary vector,
    /// aligned exactly).
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// Group labels: a `group` column of integers; one rotation per label, ascending.
    #[arg(long)]
    pub groups: Option<PathBuf>,
    /// Output: qx,qy,qz,qw,rssd, with a `group` column first when grouped and the format
    /// names its columns (CSV, Parquet, Arrow).
    #[arg(long)]
    pub out: PathBuf,
    /// Input columns under other names: NAME=HEADER (ax=X1, weight=w, group=frame).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux align`.
pub fn align(ctx: &Context, args: AlignArgs) -> Result<()> {
    let mut inputs = vec![&args.a, &args.b];
    inputs.extend(args.weights.iter());
    inputs.extend(args.groups.iter());
    let inputs: Vec<&std::path::Path> = inputs.iter().map(|p| p.as_path()).collect();
    io::check_output(&args.out, &inputs)?;
    require_every_row(ctx, "align")?;
    let a_e = Expect::vectors("a", "a");
    let b_e = Expect::vectors("b", "b");
    let weight_e = Expect::named("weights", &[&["weight"]]);
    let group_e = Expect::named("groups", &[&["group"]]);
    check_columns(
        &args.columns,
        &[
            ("a", &a_e),
            ("b", &b_e),
            ("weights", &weight_e),
            ("groups", &group_e),
        ],
    )?;
    let (sa, a) = read_vectors(ctx, &args.a, "a", "a", &args.columns)?;
    let (sb, b) = read_vectors(ctx, &args.b, "b", "b", &args.columns)?;
    same_rows(("a", a.len()), ("b", b.len()))?;
    let weights = match &args.weights {
        Some(path) => {
            let (_, w) = read_column(ctx, path, "weights", "weight", &args.columns)?;
            same_rows(("a", a.len()), ("weights", w.len()))?;
            Some(w)
        }
        None => None,
    };
    let groups = match &args.groups {
        Some(path) => {
            let g = read_groups(ctx, path, &args.columns)?;
            same_rows(("a", a.len()), ("groups", g.len()))?;
            Some(g)
        }
        None => None,
    };
    let p = ctx.precision(&[&sa, &sb])?;
    let engine = match p {
        Precision::F32 => Some(ctx.engine()?.f32()),
        Precision::F64 => None,
    };
    let (labels, quats, rssd) = solve(engine, &a, &b, weights.as_deref(), groups.as_deref())
        .map_err(|e| {
            let path = match subject(&e) {
                Some("b") => &args.b,
                Some("weights") => args.weights.as_ref().unwrap_or(&args.a),
                _ => &args.a,
            };
            in_file(e, path)
        })?;
    let labelled = groups.is_some() && output_has_names(ctx, &args.out)?;
    let mut header = Vec::new();
    if labelled {
        header.push("group".to_string());
    }
    header.extend(ctx.quat_header());
    header.push("rssd".to_string());
    let mut rows = Vec::new();
    for ((label, q), r) in labels.iter().zip(&quats).zip(&rssd) {
        if labelled {
            rows.push(*label as f64);
        }
        rows.extend(ctx.order.from_xyzw(*q));
        rows.push(*r);
    }
    write_rows(ctx, &args.out, &header, &rows, p)?;
    ctx.note(format!(
        "{} rotation{} aligning {} vector pairs into {}",
        quats.len(),
        if quats.len() == 1 { "" } else { "s" },
        a.len(),
        args.out.display()
    ));
    Ok(())
}

/// Labels (0 when ungrouped), rotations (x, y, z, w) and rssd: on the f32 facade `engine` (the
/// GPU under `--backend gpu`), else in f64.
#[allow(clippy::type_complexity)]
fn solve(
    engine: Option<quatflux::F32<'_>>,
    a: &[[f64; 3]],
    b: &[[f64; 3]],
    weights: Option<&[f64]>,
    groups: Option<&[i64]>,
) -> quatflux::Result<(Vec<i64>, Vec<[f64; 4]>, Vec<f64>)> {
    Ok(match engine {
        None => {
            let a: Vec<DVec3> = a.iter().map(|v| DVec3::from_array(*v)).collect();
            let b: Vec<DVec3> = b.iter().map(|v| DVec3::from_array(*v)).collect();
            let (labels, quats, rssd) = match groups {
                Some(g) => quatflux::F64.align_groups(&a, &b, weights, g)?,
                None => {
                    let (q, r) = quatflux::F64.align(&a, &b, weights)?;
                    (vec![0], vec![q], vec![r])
                }
            };
            (labels, quats.iter().map(|q| q.to_array()).collect(), rssd)
        }
        Some(engine) => {
            let narrow = |v: &[[f64; 3]]| -> Vec<Vec3> {
                v.iter()
                    .map(|v| Vec3::from_array(v.map(|x| x as f32)))
                    .collect()
            };
            let (a, b) = (narrow(a), narrow(b));
            let w: Option<Vec<f32>> = weights.map(|w| w.iter().map(|x| *x as f32).collect());
            let (labels, quats, rssd) = match groups {
                Some(g) => engine.align_groups(&a, &b, w.as_deref(), g)?,
                None => {
                    let (q, r) = engine.align(&a, &b, w.as_deref())?;
                    (vec![0], vec![q], vec![r])
                }
            };
            let quats = quats.iter().map(|q| q.to_array().map(f64::from)).collect();
            (labels, quats, rssd.iter().map(|r| f64::from(*r)).collect())
        }
    })
}
