//! `quatflux integrate`: gyroscope rates integrated into orientations, the running orientation
//! carried from chunk to chunk.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};

use super::context::check_columns;
use super::context::{Context, by_precision};
use super::imu::units::{self, GyroUnit};
use super::stream::{Input, QUATS, RowKind, fill_rows, rows_of, stream_rows};
use super::values::{List, parse_columns, parse_initial};
use quatflux::Frame;
use quatflux::io::{self, Expect};

/// Frame of integration increments.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameArg {
    /// q_k = q_{k−1} ⊗ dq_k (rates measured by the moving sensor).
    Body,
    /// q_k = dq_k ⊗ q_{k−1} (rates expressed in the fixed frame).
    World,
}

/// The options of `quatflux integrate`.
#[derive(Args, Debug)]
pub struct IntegrateArgs {
    /// Angular rates, gx,gy,gz rows (in --gyro-unit).
    #[arg(long)]
    pub gyro: PathBuf,
    /// Unit of the rates.
    #[arg(long, value_enum, default_value_t = GyroUnit::RadPerS)]
    pub gyro_unit: GyroUnit,
    /// Sample period in seconds.
    #[arg(long)]
    pub dt: f64,
    /// Output CSV of orientations.
    #[arg(long)]
    pub out: PathBuf,
    /// Frame of the rates.
    #[arg(long, value_enum, default_value_t = FrameArg::Body)]
    pub frame: FrameArg,
    /// Initial orientation q_{−1} as x,y,z,w (w,x,y,z with --scalar-first).
    #[arg(long, default_value = "0,0,0,1", allow_hyphen_values = true, value_parser = parse_initial)]
    pub initial: [f64; 4],
    /// Input columns under other names: NAME=HEADER (qw=W), or INPUT.NAME=HEADER for one input
    /// (INPUT: the option's name, e.g. quats.qw=W).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux integrate`.
pub fn integrate(ctx: &Context, args: IntegrateArgs) -> Result<()> {
    io::check_output(&args.out, &[&args.gyro])?;
    ctx.require_on_invalid_error("integrate")?;
    quatflux::imu::check_time_step(args.dt)?;
    let initial = ctx.order.to_xyzw(args.initial);
    let expect = Expect::vectors("angular rates", "g");
    check_columns(&args.columns, &[("gyro", &expect)])?;
    let gyro = ctx.open_input(&args.gyro, &expect, "gyro", &args.columns)?;
    let frame = match args.frame {
        FrameArg::Body => Frame::Body,
        FrameArg::World => Frame::World,
    };
    let p = ctx.precision(&[&gyro])?;
    let mut sink = ctx.create_timed(&args.out, &ctx.quat_header(), &[4], p, args.dt)?;
    let mut inputs = [Input {
        source: gyro,
        kind: RowKind::Values,
        field: "gyro",
    }];
    let done = by_precision!(ctx, p, m, imu, engine => {
        // The orientation carried from chunk to chunk, in the library's stream.
        let initial = m::Quat::from_array(initial.map(|x| x as m::Real));
        let mut stream = imu::GyroStream::new(initial, args.dt as m::Real, frame)?;
        let (mut rs, mut os, mut scaled) = (Vec::new(), Vec::new(), Vec::<m::Vec3>::new());
        let factor = args.gyro_unit.factor();
        let mut first = true;
        stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let mut rates: &[m::Vec3] = rows_of(&bufs[0], &mut rs);
            if std::mem::take(&mut first)
                && let Some(m) = units::median_norm(&bufs[0], 3, [0, 1, 2], factor)
                && let Some(w) = units::gyro_warning(m, args.gyro_unit, n)
            {
                ctx.note(w);
            }
            if factor != 1.0 {
                // Converted once into a reused buffer, in the engine's precision.
                scaled.clear();
                scaled.extend_from_slice(rates);
                units::scale::<_, m::Real>(&mut scaled, factor);
                rates = &scaled;
            }
            fill_rows(out, n, &mut os, |res| stream.push(engine, rates, res))
        })?
    });
    sink.finish()?;
    ctx.note(format!(
        "integrated {} samples into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}
