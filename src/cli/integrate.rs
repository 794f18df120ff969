//! `quatflux integrate`: gyroscope rates integrated into orientations, the running orientation
//! carried from chunk to chunk.

// `by_precision!` expands each body for f32 and f64; its `as f64` casts are no-ops in the f64 copy.
#![allow(clippy::unnecessary_cast)]

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};

use super::context::check_columns;
use super::context::{Context, by_precision};
use super::imu::inputs::{times_column, times_expect};
use super::imu::stamps::{IntegerStamps, float_stamps_note};
use super::imu::time_step::TimeStep;
use super::imu::units::{self, GyroUnit, TimeUnit};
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
    /// Sample period in seconds (with --times: forces one even step).
    #[arg(long, required_unless_present = "times")]
    pub dt: Option<f64>,
    /// Timestamps (one t column, in --time-unit), one per rate: each sample's own step where they
    /// are not evenly spaced.
    #[arg(long)]
    pub times: Option<PathBuf>,
    /// Unit of the --times column (integer timestamps are read exactly, the first subtracted).
    #[arg(long, value_enum, default_value_t = TimeUnit::S)]
    pub time_unit: TimeUnit,
    /// Let --dt override --times that are not evenly spaced.
    #[arg(long, requires = "dt")]
    pub force_dt: bool,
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
    let mut paths = vec![args.gyro.as_path()];
    paths.extend(args.times.as_deref());
    io::check_output(&args.out, &paths)?;
    ctx.require_on_invalid_error("integrate")?;
    if let Some(dt) = args.dt {
        quatflux::imu::check_time_step(dt)?;
    }
    let initial = ctx.order.to_xyzw(args.initial);
    let expect = Expect::vectors("angular rates", "g");
    check_columns(
        &args.columns,
        &[("gyro", &expect), ("times", &times_expect())],
    )?;
    let gyro = ctx.open_input(&args.gyro, &expect, "gyro", &args.columns)?;
    let mut times = match &args.times {
        Some(path) => {
            let (source, again) =
                ctx.open_input_twice(path, &times_expect(), "times", &args.columns)?;
            let stamps = match again {
                Some(file) => IntegerStamps::open(&file, &source, times_column(&source))?,
                None => None,
            };
            Some(Times {
                factor: units::time_factor(args.time_unit, &source, 0)?,
                source,
                stamps,
                step: TimeStep::new(args.dt, args.force_dt),
                base: None,
                raw: Vec::new(),
                seconds: Vec::new(),
                steps: Vec::new(),
            })
        }
        None => None,
    };
    let frame = match args.frame {
        FrameArg::Body => Frame::Body,
        FrameArg::World => Frame::World,
    };
    let p = ctx.precision(&[&gyro])?;
    // A TUM output's times come from --dt (t = (k+1)·dt); with --times (whose stamps it would
    // not carry) the output has no time column to give, and a TUM output is refused.
    let mut sink = match (args.dt, &args.times) {
        (Some(dt), None) => ctx.create_timed(&args.out, &ctx.quat_header(), &[4], p, dt)?,
        _ => ctx.create(&args.out, &ctx.quat_header(), &[4], p)?,
    };
    let mut inputs = [Input {
        source: gyro,
        kind: RowKind::Values,
        field: "gyro",
    }];
    // An error reading --times, handed out of the library's callback.
    let mut times_error: Option<anyhow::Error> = None;
    let done = by_precision!(ctx, p, m, imu, engine => {
        // The orientation carried from chunk to chunk, in the library's stream (made on the
        // first chunk, once --times has given the step).
        let initial = m::Quat::from_array(initial.map(|x| x as m::Real));
        let mut stream: Option<imu::GyroStream> = None;
        let (mut rs, mut os, mut scaled) = (Vec::new(), Vec::new(), Vec::<m::Vec3>::new());
        let factor = args.gyro_unit.factor();
        let mut first = true;
        let mut row = 0u64;
        let result = stream_rows::<m::Real>(ctx, &mut inputs, &mut sink, QUATS, |bufs, n, out| {
            let uneven = match &mut times {
                Some(t) => match t.next(n, row) {
                    Ok(u) => {
                        if row == 0
                            && t.stamps.is_none()
                            && let Some(note) =
                                float_stamps_note(t.source.path(), t.raw[0])
                        {
                            ctx.note(note);
                        }
                        u
                    }
                    Err(e) => {
                        times_error = Some(e);
                        return Err(quatflux::Error::InvalidParameter {
                            name: "times",
                            reason: "unreadable".into(),
                        });
                    }
                },
                None => false,
            };
            row += n as u64;
            let dt = match (args.dt, &times) {
                (Some(dt), _) => dt,
                (None, Some(t)) => t.step.step().unwrap_or(f64::NAN),
                (None, None) => f64::NAN,
            };
            if stream.is_none() {
                // The step's plausibility, as `imu` checks it (a t column in ns read as seconds
                // would otherwise integrate with steps of days).
                if let Err(e) = units::check_step(dt, args.dt.is_none(), args.time_unit) {
                    times_error = Some(e);
                    return Err(quatflux::Error::InvalidParameter {
                        name: "dt",
                        reason: "implausible".into(),
                    });
                }
                stream = Some(imu::GyroStream::new(initial, dt as m::Real, frame)?);
            }
            let stream = stream.as_mut().expect("made above");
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
            // Uneven chunks run where even ones do (the GPU takes each sample's own step too).
            match (&times, uneven) {
                (Some(t), true) => fill_rows(out, n, &mut os, |res| {
                    stream.push_steps(engine, rates, &t.steps, res)
                }),
                _ => fill_rows(out, n, &mut os, |res| stream.push(engine, rates, res)),
            }
        });
        match (result, times_error.take()) {
            (Err(_), Some(e)) => return Err(e),
            (result, _) => result?,
        }
    });
    if let Some(t) = &mut times {
        // As many timestamps as rates.
        let mut rest = Vec::<f64>::new();
        if t.source.read_as(1, &mut rest)? > 0 {
            anyhow::bail!(
                "{}: more timestamps than the {} rows of {}",
                t.source.path().display(),
                done.rows,
                args.gyro.display()
            );
        }
        if let Some(note) = t.step.gap_note() {
            ctx.note(note);
        }
    }
    sink.finish()?;
    ctx.note(format!(
        "integrated {} samples into {}",
        done.rows,
        args.out.display()
    ));
    Ok(())
}

/// The `--times` of `integrate`, read in step with the rates.
struct Times {
    source: io::Source,
    stamps: Option<IntegerStamps>,
    /// Seconds per unit.
    factor: f64,
    step: TimeStep,
    /// The first timestamp, subtracted from integer timestamps before scaling.
    base: Option<f64>,
    raw: Vec<f64>,
    seconds: Vec<f64>,
    steps: Vec<f64>,
}

impl Times {
    /// Reads the next `n` timestamps (`start`: the data row of the first) into steps; returns
    /// whether this chunk runs on them (not evenly spaced, no --dt forcing one step).
    fn next(&mut self, n: usize, start: u64) -> Result<bool> {
        let path = self.source.path().to_path_buf();
        match &mut self.stamps {
            Some(s) => {
                s.read(n, self.factor, start, &mut self.seconds)?;
                // The integer reader stays in step with the rows it hands out.
                self.source.read_as(n, &mut self.raw)?;
            }
            None => {
                let got = self.source.read_as(n, &mut self.raw)?;
                if got != n {
                    anyhow::bail!(
                        "{}: {} timestamps for {} rates",
                        path.display(),
                        start + got as u64,
                        start + n as u64
                    );
                }
                // Integer timestamps lose nothing scaled after the first is subtracted.
                let t0 = self.raw[0];
                let base = *self
                    .base
                    .get_or_insert(if t0.fract() == 0.0 && self.factor != 1.0 {
                        t0
                    } else {
                        0.0
                    });
                self.seconds.clear();
                self.seconds
                    .extend(self.raw.iter().map(|&t| (t - base) * self.factor));
            }
        }
        self.step.observe(
            &self.seconds,
            &self.source.place(),
            0,
            start,
            &mut self.steps,
        )
    }
}
