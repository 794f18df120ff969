//! `quatflux convert`: rotations from one form to another (quaternion, matrix, rotation vector,
//! axis–angle, Euler angles), through quaternions.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};

use super::context::{Context, by_precision, check_columns, header};
use super::stream::{Input, Output, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{InvalidValue, List, parse_columns};
use quatflux::io::{self, Expect};
use quatflux::{AngleUnit, EulerSeq};

/// The options of `quatflux convert`.
#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// Input form: quat | matrix | rotvec | axis-angle | euler:SEQ.
    #[arg(long, value_parser = parse_form)]
    pub from: Form,
    /// Output form: quat | matrix | rotvec | axis-angle | euler:SEQ.
    #[arg(long, value_parser = parse_form)]
    pub to: Form,
    /// Input CSV.
    #[arg(long)]
    pub input: PathBuf,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Angles (Euler, rotation vector length, axis–angle angle) in degrees instead of radians.
    #[arg(long)]
    pub degrees: bool,
    /// The NPY shape of --to matrix: 3x3 for (N, 3, 3), as numpy and scipy hold matrices, or 9
    /// for (N, 9), each row-major [default: 3x3].
    #[arg(long, value_enum)]
    pub matrix_shape: Option<MatrixShape>,
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. quats.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// How a matrix output's rows are shaped (in NPY; a CSV row is `m00 … m22` either way).
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatrixShape {
    /// (N, 3, 3).
    #[value(name = "3x3")]
    Square,
    /// (N, 9), row-major.
    #[value(name = "9")]
    Flat,
}

/// A rotation form of `convert`.
#[derive(Clone, Copy, Debug)]
pub enum Form {
    Quat,
    Matrix,
    Rotvec,
    AxisAngle,
    Euler(EulerSeq),
}

impl Form {
    fn parse(s: &str) -> Result<Form> {
        Ok(match s {
            "quat" => Form::Quat,
            "matrix" => Form::Matrix,
            "rotvec" => Form::Rotvec,
            "axis-angle" => Form::AxisAngle,
            _ => match s.strip_prefix("euler:") {
                Some(seq) => Form::Euler(seq.parse()?),
                None => bail!(
                    "unknown form {s:?}: expected quat, matrix, rotvec, axis-angle or euler:SEQ (e.g. euler:ZYX)"
                ),
            },
        })
    }

    /// The columns of one row: its dimensions, rows first (a matrix's as `shape` says).
    fn dims(self, shape: MatrixShape) -> Vec<usize> {
        match self {
            Form::Quat | Form::AxisAngle => vec![4],
            Form::Matrix if shape == MatrixShape::Flat => vec![9],
            Form::Matrix => vec![3, 3],
            Form::Rotvec | Form::Euler(_) => vec![3],
        }
    }

    /// What an input of this form holds: its columns by the names `header` writes (and aliases).
    fn expect(self) -> Expect {
        let mut e = match self {
            Form::Quat => Expect::quaternions(),
            Form::Matrix => Expect::matrices(),
            Form::Rotvec => Expect::vectors("rotvec rows", "r"),
            Form::AxisAngle => Expect::named(
                "axis-angle rows",
                &[&["ux", "x"], &["uy", "y"], &["uz", "z"], &["angle"]],
            ),
            Form::Euler(seq) => Expect::euler(&seq.to_string()),
        };
        e.what = format!("{self} rows");
        e
    }

    fn header(self, ctx: &Context) -> Vec<String> {
        match self {
            Form::Quat => ctx.quat_header(),
            Form::Matrix => header(&[
                "m00", "m01", "m02", "m10", "m11", "m12", "m20", "m21", "m22",
            ]),
            Form::Rotvec => header(&["rx", "ry", "rz"]),
            Form::AxisAngle => header(&["ux", "uy", "uz", "angle"]),
            Form::Euler(seq) => {
                let s = seq.to_string();
                s.chars()
                    .enumerate()
                    .map(|(i, c)| format!("angle{}_{c}", i + 1))
                    .collect()
            }
        }
    }
}

/// Parses `--from` and `--to`.
fn parse_form(text: &str) -> Result<Form, InvalidValue> {
    Ok(Form::parse(text)?)
}

/// The form as the options spell it (`quat`, `euler:ZYX`, …).
impl std::fmt::Display for Form {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Form::Quat => f.write_str("quat"),
            Form::Matrix => f.write_str("matrix"),
            Form::Rotvec => f.write_str("rotvec"),
            Form::AxisAngle => f.write_str("axis-angle"),
            Form::Euler(seq) => write!(f, "euler:{seq}"),
        }
    }
}

/// Runs `quatflux convert`.
pub fn convert(ctx: &Context, args: ConvertArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.input])?;
    let (from, to) = (args.from, args.to);
    if args.matrix_shape.is_some() && !matches!(to, Form::Matrix) {
        bail!("--matrix-shape shapes a matrix output: it needs --to matrix (here --to {to})");
    }
    let dims = to.dims(args.matrix_shape.unwrap_or(MatrixShape::Square));
    let unit = if args.degrees {
        AngleUnit::Degrees
    } else {
        AngleUnit::Radians
    };
    let expect = from.expect();
    check_columns(&args.columns, &[("input", &expect)])?;
    let source = ctx.open_input(&args.input, &expect, "input", &args.columns)?;
    let p = ctx.precision(&[&source])?;
    let mut sink = ctx.create(&args.out, &to.header(ctx), &dims, p)?;
    let width: usize = dims.iter().product();
    let mut inputs = [Input {
        source,
        kind: if matches!(from, Form::Quat) {
            RowKind::Quat
        } else {
            RowKind::Values
        },
        field: "input",
    }];
    let (mut projected, mut locked) = (0usize, 0usize);
    let output = Output {
        width,
        quats: matches!(to, Form::Quat),
    };
    let done = by_precision!(ctx, p, m, engine => {
        // Every buffer reused from chunk to chunk.
        let mut quats: Vec<m::Quat> = Vec::new();
        let (mut qs, mut v3s, mut v4s, mut mats) = (Vec::new(), Vec::<m::Vec3>::new(), Vec::<m::Vec4>::new(), Vec::<m::Mat3>::new());
        let (mut o3, mut o4) = (Vec::<m::Vec3>::new(), Vec::<m::Vec4>::new());
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, output, |bufs, n, out| {
            let buf = &bufs[0];
            quats.clear();
            quats.resize(n, m::Quat::IDENTITY);
            match from {
                Form::Quat => quats.copy_from_slice(rows_of(buf, &mut qs)),
                Form::Matrix => {
                    // Files hold matrices row-major; glam's are column-major.
                    mats.clear();
                    mats.extend(buf.chunks_exact(9).map(|r| m::Mat3::from_cols_slice(r).transpose()));
                    projected += engine.matrix_to_quat(&mats, &mut quats)?;
                }
                Form::Rotvec => engine.rotvec_to_quat(rows_of(buf, &mut v3s), unit, &mut quats)?,
                Form::AxisAngle => engine.axis_angle_to_quat(rows_of(buf, &mut v4s), unit, &mut quats)?,
                Form::Euler(seq) => engine.euler_to_quat(rows_of(buf, &mut v3s), seq, unit, &mut quats)?,
            }
            match to {
                Form::Quat => {
                    fill_rows(out, n, &mut qs, |res| engine.normalize(&quats, res))?;
                }
                Form::Matrix => {
                    mats.clear();
                    mats.resize(n, m::Mat3::IDENTITY);
                    engine.quat_to_matrix(&quats, &mut mats)?;
                    out.clear();
                    out.extend(mats.iter().flat_map(|x| x.transpose().to_cols_array()));
                }
                Form::Rotvec => fill_rows(out, n, &mut o3, |res| engine.quat_to_rotvec(&quats, unit, res))?,
                Form::AxisAngle => fill_rows(out, n, &mut o4, |res| engine.quat_to_axis_angle(&quats, unit, res))?,
                Form::Euler(seq) => {
                    locked += fill_rows(out, n, &mut o3, |res| engine.quat_to_euler(&quats, seq, unit, res, None))?;
                }
            }
            Ok(())
        })?
    });
    sink.finish()?;
    let n = done.rows;
    if projected > 0 {
        ctx.note(format!(
            "{projected} of {n} matrices were not orthogonal and were projected onto the nearest rotation"
        ));
    }
    if locked > 0 {
        ctx.note(format!(
            "{locked} of {n} rows are at gimbal lock: their third angle is set to 0 and the first carries the rest"
        ));
    }
    ctx.note(format!(
        "converted {n} rows from {} to {} into {}",
        args.from,
        args.to,
        args.out.display()
    ));
    Ok(())
}
