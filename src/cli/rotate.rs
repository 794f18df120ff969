//! `quatflux rotate`: vectors rotated by one quaternion each, or by one quaternion for all.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::context::{Context, by_precision, dtype, header, quats_expect};
use super::stream::{Input, RowKind, stream_rows};
use quatflux::io::{self, Expect, FileError, Sink};

/// The options of `quatflux rotate`.
#[derive(Args, Debug)]
pub struct RotateArgs {
    /// Quaternions: N rows, or one row applied to every vector.
    #[arg(long)]
    pub quats: PathBuf,
    /// Vectors, x,y,z rows.
    #[arg(long)]
    pub vectors: PathBuf,
    /// Output CSV (written atomically; never one of the inputs).
    #[arg(long)]
    pub out: PathBuf,
    /// Apply the inverse rotations (q* ⊗ v ⊗ q).
    #[arg(long)]
    pub inverse: bool,
}

/// Runs `quatflux rotate`.
pub fn rotate(ctx: &Context, args: RotateArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.quats, &args.vectors])?;
    let mut single = quats_expect();
    single.single = true;
    let mut quat_file = ctx.open(&args.quats, &single)?;
    let vector_file = ctx.open(&args.vectors, &Expect::rows("vectors", 3))?;
    // One quaternion for all vectors, or one per vector.
    let mut first = Vec::new();
    let broadcast = match quat_file.rows() {
        Some(n) => n == 1,
        None => quat_file.read(2, &mut first)? == 1,
    };
    let p = ctx.precision(&[&quat_file, &vector_file])?;
    let mut sink = Sink::create(&args.out, &header(&["x", "y", "z"]), &[3], dtype(p))?;
    let done = if broadcast {
        if first.is_empty() {
            quat_file.read(1, &mut first)?;
        }
        let quat = ctx.quat_xyzw(&first);
        let mut inputs = [Input {
            source: vector_file,
            kind: RowKind::Values,
            field: "vectors",
        }];
        by_precision!(ctx, p, m, engine => {
            let quat = m::Quat::from_array(quat.map(|x| x as m::Real));
            let mut vecs = Vec::new();
            stream_rows(ctx, p, &mut inputs, &mut sink, 3, |bufs, n, out| {
                vecs.clear();
                vecs.extend(bufs[0].chunks_exact(3).map(|c| m::Vec3::new(c[0] as m::Real, c[1] as m::Real, c[2] as m::Real)));
                let mut res = vec![m::Vec3::ZERO; n];
                if args.inverse { engine.rotate_all_inverse(quat, &vecs, &mut res) } else { engine.rotate_all(quat, &vecs, &mut res) }?;
                out.extend(res.iter().flat_map(|r| r.to_array()).map(|x| x as f64));
                Ok(())
            })
            .map_err(|err| match err.downcast_ref::<FileError>() {
                // The one quaternion is at fault: say so in its own file.
                Some(fe) if fe.msg.starts_with("quat ") => anyhow::Error::new(quat_file.error_at(0, None, fe.msg.clone())),
                _ => err,
            })?
        })
    } else {
        // Opened again: the look above may have read its first rows.
        let quat_file = ctx.open(&args.quats, &quats_expect())?;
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
            let (mut quats, mut vecs) = (Vec::new(), Vec::new());
            stream_rows(ctx, p, &mut inputs, &mut sink, 3, |bufs, n, out| {
                quats.clear();
                quats.extend(bufs[0].chunks_exact(4).map(|c| m::Quat::from_array(ctx.quat_xyzw(c).map(|x| x as m::Real))));
                vecs.clear();
                vecs.extend(bufs[1].chunks_exact(3).map(|c| m::Vec3::new(c[0] as m::Real, c[1] as m::Real, c[2] as m::Real)));
                let mut res = vec![m::Vec3::ZERO; n];
                if args.inverse { engine.rotate_each_inverse(&quats, &vecs, &mut res) } else { engine.rotate_each(&quats, &vecs, &mut res) }?;
                out.extend(res.iter().flat_map(|r| r.to_array()).map(|x| x as f64));
                Ok(())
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
