//! `quatflux convert`: rotations from one form to another (quaternion, matrix, rotation vector,
//! axis–angle, Euler angles), through quaternions.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use super::context::{Context, by_precision, dtype, header};
use super::stream::{Input, RowKind, stream_rows};
use super::values::InvalidValue;
use quatflux::io::{self, Expect, Sink};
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

    /// The columns of one row: its dimensions, rows first.
    fn dims(self) -> Vec<usize> {
        match self {
            Form::Quat | Form::AxisAngle => vec![4],
            Form::Matrix => vec![3, 3],
            Form::Rotvec | Form::Euler(_) => vec![3],
        }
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
    let unit = if args.degrees {
        AngleUnit::Degrees
    } else {
        AngleUnit::Radians
    };
    let expect = Expect {
        what: format!("{} rows", args.from),
        dims: from.dims().into_iter().map(Some).collect(),
        single: false,
    };
    let source = ctx.open(&args.input, &expect)?;
    let p = ctx.precision(&[&source])?;
    let mut sink = Sink::create(&args.out, &to.header(ctx), &to.dims(), dtype(p))?;
    let width: usize = to.dims().iter().product();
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
    let done = by_precision!(ctx, p, m, engine => {
        stream_rows(ctx, p, &mut inputs, &mut sink, width, |bufs, n, out| {
            let buf = &bufs[0];
            let real = |i: usize| buf[i] as m::Real;
            let mut quats = vec![m::Quat::IDENTITY; n];
            match from {
                Form::Quat => {
                    for (q, c) in quats.iter_mut().zip(buf.chunks_exact(4)) {
                        *q = m::Quat::from_array(ctx.quat_xyzw(c).map(|x| x as m::Real));
                    }
                }
                Form::Matrix => {
                    let mats: Vec<m::Mat3> = (0..n).map(|i| m::Mat3::from_cols_array(&std::array::from_fn(|k| real(9 * i + k))).transpose()).collect();
                    projected += engine.matrix_to_quat(&mats, &mut quats)?;
                }
                Form::Rotvec => {
                    let r: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| real(3 * i + k)))).collect();
                    engine.rotvec_to_quat(&r, unit, &mut quats)?;
                }
                Form::AxisAngle => {
                    let r: Vec<m::Vec4> = (0..n).map(|i| m::Vec4::from_array(std::array::from_fn(|k| real(4 * i + k)))).collect();
                    engine.axis_angle_to_quat(&r, unit, &mut quats)?;
                }
                Form::Euler(seq) => {
                    let r: Vec<m::Vec3> = (0..n).map(|i| m::Vec3::from_array(std::array::from_fn(|k| real(3 * i + k)))).collect();
                    engine.euler_to_quat(&r, seq, unit, &mut quats)?;
                }
            }
            match to {
                Form::Quat => {
                    engine.normalize(&quats.clone(), &mut quats)?;
                    out.extend(quats.iter().flat_map(|q| ctx.order.from_xyzw(q.to_array())).map(|x| x as f64));
                }
                Form::Matrix => {
                    let mut mats = vec![m::Mat3::IDENTITY; n];
                    engine.quat_to_matrix(&quats, &mut mats)?;
                    out.extend(mats.iter().flat_map(|x| x.transpose().to_cols_array()).map(|x| x as f64));
                }
                Form::Rotvec => {
                    let mut r = vec![m::Vec3::ZERO; n];
                    engine.quat_to_rotvec(&quats, unit, &mut r)?;
                    out.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
                }
                Form::AxisAngle => {
                    let mut r = vec![m::Vec4::ZERO; n];
                    engine.quat_to_axis_angle(&quats, unit, &mut r)?;
                    out.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
                }
                Form::Euler(seq) => {
                    let mut r = vec![m::Vec3::ZERO; n];
                    locked += engine.quat_to_euler(&quats, seq, unit, &mut r, None)?;
                    out.extend(r.iter().flat_map(|x| x.to_array()).map(|x| x as f64));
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
