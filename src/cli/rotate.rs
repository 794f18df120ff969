//! `quatflux rotate`: vectors rotated by one quaternion each, by one quaternion for all, or one
//! vector by every quaternion.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, check_columns, header, quats_expect};
use super::pair::{open_maybe_one, open_streamed, vec3_of};
use super::stream::{Input, Output, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns};

/// Rows of rotated vectors.
const VECTORS: Output = Output {
    width: 3,
    quats: false,
};
use quatflux::io::{self, Expect, FileError};

/// The options of `quatflux rotate`.
#[derive(Args, Debug)]
pub struct RotateArgs {
    /// Quaternions: N rows, or one row applied to every vector.
    #[arg(long)]
    pub quats: PathBuf,
    /// Vectors, x,y,z rows: N rows, or one row rotated by every quaternion.
    #[arg(long)]
    pub vectors: PathBuf,
    /// Output CSV (written atomically; never one of the inputs).
    #[arg(long)]
    pub out: PathBuf,
    /// Apply the inverse rotations (q* ⊗ v ⊗ q).
    #[arg(long)]
    pub inverse: bool,
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. quats.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux rotate`.
pub fn rotate(ctx: &Context, args: RotateArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.quats, &args.vectors])?;
    let mut single = quats_expect();
    single.single = true;
    let vectors = Expect::vectors("vectors", "");
    check_columns(&args.columns, &[("quats", &single), ("vectors", &vectors)])?;
    let mut quat_file = ctx.open_input(&args.quats, &single, "quats", &args.columns)?;
    // One quaternion for all vectors, or one per vector.
    let mut first = Vec::new();
    let broadcast = match quat_file.rows() {
        Some(n) => n == 1,
        None => quat_file.read(2, &mut first)? == 1,
    };
    // Many quaternions: the vectors may be one row, for every quaternion.
    let vectors_in = if broadcast {
        open_streamed(
            ctx,
            &args.vectors,
            &vectors,
            RowKind::Values,
            "vectors",
            &args.columns,
        )?
    } else {
        open_maybe_one(
            ctx,
            &args.vectors,
            &vectors,
            RowKind::Values,
            "vectors",
            &args.columns,
        )?
    };
    let one_vector = vectors_in.one;
    let vector_file = vectors_in.source;
    let p = ctx.precision(&[&quat_file, &vector_file])?;
    let mut sink = ctx.create(&args.out, &header(&["x", "y", "z"]), &[3], p)?;
    let done = if broadcast {
        if first.is_empty() {
            quat_file.read(1, &mut first)?;
        }
        let quat = ctx.quat_xyzw(&quat_file, &first);
        let mut inputs = [Input {
            source: vector_file,
            kind: RowKind::Values,
            field: "vectors",
        }];
        by_precision!(ctx, p, m, engine => {
            let quat = m::Quat::from_array(quat.map(|x| x as m::Real));
            let (mut vs, mut os) = (Vec::new(), Vec::new());
            stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, VECTORS, |bufs, n, out| {
                let vecs: &[m::Vec3] = rows_of(&bufs[0], &mut vs);
                fill_rows(out, n, &mut os, |res| {
                    if args.inverse { engine.rotate_all_inverse(quat, vecs, res) } else { engine.rotate_all(quat, vecs, res) }
                })
            })
            .map_err(|err| match err.downcast_ref::<FileError>() {
                // The one quaternion is at fault: say so in its own file.
                Some(fe) if fe.msg.starts_with("quat ") => anyhow::Error::new(quat_file.error_at(0, None, fe.msg.clone())),
                _ => err,
            })?
        })
    } else if let Some(v) = one_vector {
        // One vector for every quaternion.
        let quat_file = match quat_file.rows() {
            Some(_) => quat_file,
            None => ctx.open_input(&args.quats, &quats_expect(), "quats", &args.columns)?,
        };
        let mut inputs = [Input {
            source: quat_file,
            kind: RowKind::Quat,
            field: "quats",
        }];
        by_precision!(ctx, p, m, engine => {
            let vector = vec3_of!(m, &v);
            let (mut qs, mut os) = (Vec::new(), Vec::new());
            stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, VECTORS, |bufs, n, out| {
                let quats: &[m::Quat] = rows_of(&bufs[0], &mut qs);
                fill_rows(out, n, &mut os, |res| {
                    if args.inverse { engine.rotate_vector_inverse(quats, vector, res) } else { engine.rotate_vector(quats, vector, res) }
                })
            })?
        })
    } else {
        // Opened again when the look above read its first rows (a file whose header gives the
        // row count was not read: kept, so that a pipe of it is never read twice).
        let quat_file = match quat_file.rows() {
            Some(_) => quat_file,
            None => ctx.open_input(&args.quats, &quats_expect(), "quats", &args.columns)?,
        };
        let mut inputs = [
            Input {
                source: quat_file,
                kind: RowKind::Quat,
                field: "quats",
            },
            Input {
                source: vector_file,
                kind: RowKind::Values,
                field: "vectors",
            },
        ];
        by_precision!(ctx, p, m, engine => {
            let (mut qs, mut vs, mut os) = (Vec::new(), Vec::new(), Vec::new());
            stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, VECTORS, |bufs, n, out| {
                let quats: &[m::Quat] = rows_of(&bufs[0], &mut qs);
                let vecs: &[m::Vec3] = rows_of(&bufs[1], &mut vs);
                fill_rows(out, n, &mut os, |res| {
                    if args.inverse { engine.rotate_each_inverse(quats, vecs, res) } else { engine.rotate_each(quats, vecs, res) }
                })
            })?
        })
    };
    let rows = sink.finish()?;
    ctx.note(format!(
        "rotated {} vectors into {} ({rows} rows)",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
