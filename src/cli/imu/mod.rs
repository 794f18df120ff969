//! `quatflux imu`: an IMU log reprocessed into orientation, earth-frame acceleration, velocity,
//! position and magnetic field, chunk by chunk with the state carried across.

pub mod inputs;
pub mod stamps;
pub mod time_step;
pub mod units;
pub mod vqf;

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use glam::{DQuat, DVec3};

use super::context::{Context, Progress, by_precision, check_interrupt};
use super::stream::{Input, Real, check_lengths, length_mismatch};
use super::values::{List, parse_columns, parse_initial, parse_p0, parse_v0};
use inputs::{ImuLayout, imu_inputs};
use quatflux::filter::FilterKind;
use quatflux::imu::{ImuConfig, StreamOrientation};
use quatflux::io::{self, Element, Source};
use stamps::IntegerStamps;
use time_step::TimeStep;
use units::{AccelUnit, GyroUnit, TimeUnit};

/// Where the IMU orientation comes from.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrientationArg {
    /// Integrate the gyroscope from --initial.
    Gyro,
    /// Read qx,qy,qz,qw columns of the log, or --quats.
    Given,
    /// Madgwick's filter: gyro + accelerometer (+ magnetometer for heading), gain --beta.
    Madgwick,
    /// Mahony's complementary filter: gains --kp, --ki.
    Mahony,
    /// VQF (Laidig & Seel 2023): gyro + accelerometer + magnetometer, with gyro bias estimation
    /// and magnetic disturbance rejection (--tau-acc, --tau-mag, …; fixed rate).
    Vqf,
    /// VQF without the magnetometer: inclination and bias, heading from the gyro alone.
    #[value(name = "vqf6d")]
    Vqf6d,
}

/// The earth frame of the results.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EarthFrameArg {
    /// East, north, up.
    Enu,
    /// North, west, up.
    Nwu,
    /// North, east, down.
    Ned,
}

/// The options of `quatflux imu`.
#[derive(Args, Debug)]
pub struct ImuArgs {
    /// One CSV log holding all the sensor columns (see below).
    #[arg(long, conflicts_with_all = ["gyro", "accel", "mag"])]
    pub input: Option<PathBuf>,
    /// Gyroscope CSV, gx,gy,gz rows (in --gyro-unit).
    #[arg(long)]
    pub gyro: Option<PathBuf>,
    /// Accelerometer CSV, ax,ay,az rows (specific force, in --accel-unit).
    #[arg(long)]
    pub accel: Option<PathBuf>,
    /// Magnetometer CSV, mx,my,mz rows.
    #[arg(long)]
    pub mag: Option<PathBuf>,
    /// Orientations CSV (qx,qy,qz,qw rows) for --orientation given without --input.
    #[arg(long)]
    pub quats: Option<PathBuf>,
    /// Timestamps (one t column, in --time-unit) for the separate sensor files: each sample's
    /// own step where they are not evenly spaced.
    #[arg(long, conflicts_with = "input")]
    pub times: Option<PathBuf>,
    /// Sample period, seconds (default: from the log's t column, each sample its own step where
    /// the stamps are not evenly spaced).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Let --dt override a t column that is not evenly spaced.
    #[arg(long, requires = "dt")]
    pub force_dt: bool,
    /// Unit of the gyroscope's rates.
    #[arg(long, value_enum, default_value_t = GyroUnit::RadPerS)]
    pub gyro_unit: GyroUnit,
    /// Unit of the accelerometer (g: 9.80665 m/s², whatever --gravity says).
    #[arg(long, value_enum, default_value_t = AccelUnit::MPerS2)]
    pub accel_unit: AccelUnit,
    /// Unit of the log's t column (integer timestamps are read exactly, the first subtracted).
    #[arg(long, value_enum, default_value_t = TimeUnit::S)]
    pub time_unit: TimeUnit,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Where the orientation comes from.
    #[arg(long, value_enum, default_value_t = OrientationArg::Gyro)]
    pub orientation: OrientationArg,
    /// Orientation before sample 0, x,y,z,w (w,x,y,z with --scalar-first).
    #[arg(long, default_value = "0,0,0,1", allow_hyphen_values = true, value_parser = parse_initial)]
    pub initial: [f64; 4],
    /// Velocity at sample 0, x,y,z (m/s, earth frame).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true, value_parser = parse_v0)]
    pub v0: [f64; 3],
    /// Position at sample 0, x,y,z (m, earth frame).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true, value_parser = parse_p0)]
    pub p0: [f64; 3],
    /// Gravity, m/s².
    #[arg(long, default_value_t = 9.80665)]
    pub gravity: f64,
    /// Earth frame of the results.
    #[arg(long, value_enum, default_value_t = EarthFrameArg::Enu)]
    pub frame: EarthFrameArg,
    /// Madgwick's gain β, rad/s (--orientation madgwick).
    #[arg(long, default_value_t = 0.1)]
    pub beta: f64,
    /// Mahony's proportional gain (--orientation mahony).
    #[arg(long, default_value_t = 0.5)]
    pub kp: f64,
    /// Mahony's integral gain, which estimates the gyro bias (--orientation mahony).
    #[arg(long, default_value_t = 0.0)]
    pub ki: f64,
    /// Column names of the log, as NAME=HEADER pairs (e.g. gx=GyroX,gy=GyroY,ax=AccX).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
    /// VQF's parameters and --bias (boxed: they are many, and `Command` holds every subcommand's options).
    #[command(flatten)]
    pub vqf: Box<vqf::VqfArgs>,
}

/// Runs `quatflux imu`.
pub fn imu(ctx: &Context, args: ImuArgs) -> Result<()> {
    let paths: Vec<&Path> = [
        &args.input,
        &args.gyro,
        &args.accel,
        &args.mag,
        &args.quats,
        &args.times,
    ]
    .into_iter()
    .flatten()
    .map(|p| p.as_path())
    .collect();
    io::check_output(&args.out, &paths)?;
    ctx.require_on_invalid_error("imu")?;
    if let Some(dt) = args.dt {
        quatflux::imu::check_time_step(dt)?;
    }
    let use_vqf = matches!(
        args.orientation,
        OrientationArg::Vqf | OrientationArg::Vqf6d
    );
    if args.vqf.bias && !use_vqf {
        bail!("--bias is the estimate of --orientation vqf or vqf6d");
    }
    if use_vqf && args.initial != [0.0, 0.0, 0.0, 1.0] {
        ctx.note("--initial is not used by VQF, which starts at the identity (as the vqf package does) and converges in its first seconds");
    }
    let (mut inputs, layout) = imu_inputs(ctx, &args)?;
    if args.orientation == OrientationArg::Vqf && layout.mag.is_none() {
        bail!(
            "--orientation vqf needs a magnetometer (--mag, or mx,my,mz columns); without one use --orientation vqf6d"
        );
    }
    let frame = match args.frame {
        EarthFrameArg::Enu => quatflux::imu::EarthFrame::Enu,
        EarthFrameArg::Nwu => quatflux::imu::EarthFrame::Nwu,
        EarthFrameArg::Ned => quatflux::imu::EarthFrame::Ned,
    };
    let initial = ctx.order.to_xyzw(args.initial);
    let base = quatflux::imu::ImuConfig {
        dt: args.dt.unwrap_or(1.0),
        initial: DQuat::from_array(initial),
        v0: DVec3::from_array(args.v0),
        p0: DVec3::from_array(args.p0),
        gravity: args.gravity,
        frame,
    };
    // The library's checks of the settings, before any data is read (the time step of a `t`
    // column is checked again once it is known).
    base.validate()?;
    check_lengths(&inputs)?;
    let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
    let p = ctx.precision(&sources)?;
    let mut names = vec!["t".to_string()];
    names.extend(ctx.quat_header());
    names.extend(["ax", "ay", "az", "vx", "vy", "vz", "px", "py", "pz"].map(String::from));
    if layout.mag.is_some() {
        names.extend(["mx", "my", "mz"].map(String::from));
    }
    if args.vqf.bias {
        names.extend(["bx", "by", "bz"].map(String::from));
    }
    let width = names.len();
    let mut sink = ctx.create(&args.out, &names, &[width], p)?;
    let total: u64 = inputs.iter().map(|i| i.source.len()).sum();
    let progress = Progress::new(ctx, total);
    let source = match args.orientation {
        OrientationArg::Gyro => StreamOrientation::Gyro,
        OrientationArg::Given => StreamOrientation::Given,
        OrientationArg::Madgwick => {
            StreamOrientation::Filter(FilterKind::Madgwick { beta: args.beta })
        }
        OrientationArg::Mahony => StreamOrientation::Filter(FilterKind::Mahony {
            kp: args.kp,
            ki: args.ki,
        }),
        // VQF runs here, ahead of the pipeline, which takes its orientation as given.
        OrientationArg::Vqf | OrientationArg::Vqf6d => StreamOrientation::Given,
    };
    let vqf_params = args.vqf.params();
    let widths: Vec<usize> = inputs.iter().map(|i| i.source.width()).collect();
    let mut time_step = TimeStep::new(args.dt, args.force_dt);
    let (gyro_factor, accel_factor) = (args.gyro_unit.factor(), args.accel_unit.factor());
    let time_factor = match layout.time {
        Some((i, c)) => units::time_factor(args.time_unit, &inputs[i].source, c)?,
        None => args.time_unit.factor(),
    };
    // A t column of integers beyond 2^53 (epoch nanoseconds) is read a second time, exactly.
    let mut stamps = match (layout.time, &layout.reread) {
        (Some((i, _)), Some((file, c))) => IntegerStamps::open(file, &inputs[i].source, *c)?,
        _ => None,
    };
    let mut time_base = 0.0;
    let mut t_offset = stamps
        .as_ref()
        .map_or(0.0, |s| s.first_seconds(time_factor));
    let mut rows = 0u64;
    // What the output's t column counts from (0: the stamps as they are).
    let mut t_origin = 0.0;
    by_precision!(ctx, p, m, imu_p, engine => {
        // The library's stream carries the pipeline (and the filter) across chunks; it is made
        // once the first chunk has given the time step. Every buffer is reused.
        let mut stream: Option<imu_p::ImuStream> = None;
        let mut vqf_run: Option<vqf::VqfRun<m::Vec3>> = None;
        let mut bufs: Vec<Vec<m::Real>> = vec![Vec::new(); inputs.len()];
        let (mut times, mut time_rows) = (Vec::<f64>::new(), Vec::<f64>::new());
        let mut steps = Vec::<f64>::new();
        let mut uneven = false;
        let (mut gyro, mut accel, mut mag) = (Vec::<m::Vec3>::new(), Vec::<m::Vec3>::new(), Vec::<m::Vec3>::new());
        let mut quats = Vec::<m::Quat>::new();
        let mut out = Vec::<m::Real>::new();
        loop {
            check_interrupt()?;
            let start = inputs[0].source.rows_read();
            // At least two rows, so that the first chunk gives the time step of a `t` column.
            let time_input = layout.time.map(|(i, _)| i);
            let n = read_chunk(&mut inputs, time_input, ctx.chunk_rows.max(2), &mut bufs, &mut time_rows)?;
            if n == 0 {
                break;
            }
            times.clear();
            if let Some((i, c)) = layout.time {
                match &mut stamps {
                    Some(s) => s.read(n, time_factor, start, &mut times)?,
                    None => {
                        // Integer timestamps (exact in f64 here) lose nothing scaled after the
                        // first is subtracted; other times are scaled as they are.
                        let t0 = time_rows[c];
                        if start == 0
                            && let Some(note) =
                                stamps::float_stamps_note(inputs[i].source.path(), t0)
                        {
                            ctx.note(note);
                        }
                        if start == 0 && t0.fract() == 0.0 && time_factor != 1.0 {
                            t_offset = t0 * time_factor;
                            time_base = t0;
                        }
                        times.extend(
                            time_rows
                                .chunks_exact(widths[i])
                                .map(|r| (r[c] - time_base) * time_factor),
                        );
                    }
                }
                uneven = time_step.observe(&times, &inputs[i].source.place(), c, start, &mut steps)?;
            }
            let Some(dt) = time_step.step() else {
                bail!("give --dt SECONDS (no evenly spaced t column to read it from)");
            };
            if stream.is_none() {
                // The units checked once, on the first chunk, after the conversions.
                units::check_step(dt, args.dt.is_none(), args.time_unit)?;
                let (i, c) = layout.accel;
                if let Some(m) = units::median_norm(&bufs[i], widths[i], c, accel_factor)
                    && let Some(w) = units::accel_warning(m, args.gravity, args.accel_unit, n)
                {
                    ctx.note(w);
                }
                if let Some((i, c)) = layout.gyro
                    && let Some(m) = units::median_norm(&bufs[i], widths[i], c, gyro_factor)
                    && let Some(w) = units::gyro_warning(m, args.gyro_unit, n)
                {
                    ctx.note(w);
                }
                // An f32 output cannot resolve steps of epoch times (1.4e9 s: 128 s apart): its
                // t column is then written from the first sample, said in a note.
                if std::mem::size_of::<m::Real>() == 4 && layout.time.is_some() {
                    let first = t_offset + times[0];
                    if first.abs() >= (1u64 << 24) as f64 * dt {
                        t_origin = first;
                        ctx.note(format!(
                            "t is written from the first sample ({first} s = 0): float32 cannot hold epoch times to the step; --precision f64 keeps them"
                        ));
                    }
                }
                let cfg = ImuConfig { dt, ..base };
                stream = Some(imu_p::ImuStream::new(cfg, source).map_err(|e| anyhow::anyhow!("{e}"))?);
                if use_vqf {
                    let vc = quatflux::filter::vqf::VqfConfig::new(vqf_params, dt, frame);
                    let with_mag = args.orientation == OrientationArg::Vqf;
                    vqf_run = Some(vqf::VqfRun::new(vc, with_mag));
                }
            }
            if use_vqf && uneven {
                bail!("VQF runs at a fixed rate and these timestamps are not evenly spaced: resample first (or give --dt with --force-dt)");
            }
            let stream = stream.as_mut().expect("made above");
            if let Some((i, c)) = layout.gyro {
                gather(&bufs[i], widths[i], c, &mut gyro);
                units::scale::<_, m::Real>(&mut gyro, gyro_factor);
            }
            gather(&bufs[layout.accel.0], widths[layout.accel.0], layout.accel.1, &mut accel);
            units::scale::<_, m::Real>(&mut accel, accel_factor);
            if let Some((i, c)) = layout.mag {
                gather(&bufs[i], widths[i], c, &mut mag);
            }
            if let Some((i, c)) = layout.quats {
                gather(&bufs[i], widths[i], c, &mut quats);
            }
            if let Some(run) = &mut vqf_run {
                run.push(&engine, &gyro, &accel, layout.mag.map(|_| &mag[..]))
                    .map_err(|e| locate_imu_error(e, &inputs, &layout))?;
            }
            let given = match &vqf_run {
                Some(run) => Some(&run.quats[..]),
                None => layout.quats.map(|_| &quats[..]),
            };
            // Uneven chunks run where even ones do (the GPU takes each sample's own step too).
            let track = stream
                .push_steps(
                    engine,
                    &gyro,
                    &accel,
                    layout.mag.map(|_| &mag[..]),
                    given,
                    uneven.then_some(&steps[..]),
                )
                .map_err(|e| locate_imu_error(e, &inputs, &layout))?;
            out.clear();
            for k in 0..n {
                let t = match layout.time {
                    Some(_) => t_offset + times[k] - t_origin,
                    None => (start + k as u64) as f64 * dt,
                };
                out.push(<m::Real as Element>::from_f64(t));
                out.extend(ctx.order.from_xyzw(track.orientation[k].to_array()));
                out.extend(track.accel[k].to_array());
                out.extend(track.velocity[k].to_array());
                out.extend(track.position[k].to_array());
                if let Some(m) = track.mag {
                    out.extend(m[k].to_array());
                }
                if let (true, Some(run)) = (args.vqf.bias, &vqf_run) {
                    out.extend(run.bias[k].to_array());
                }
            }
            sink.write_as(&out)?;
            rows += n as u64;
            let pos: u64 = inputs.iter().map(|i| i.source.position()).sum();
            progress.update(pos, rows);
        }
    });
    progress.finish();
    sink.finish()?;
    if let Some(note) = time_step.gap_note() {
        ctx.note(note);
    }
    let step = match time_step.uneven() {
        true => "each sample's own step from t".to_string(),
        false => format!("dt {} s", time_step.step().unwrap_or(f64::NAN)),
    };
    ctx.note(format!(
        "reprocessed {rows} samples ({frame:?} frame, {step}) into {}",
        args.out.display()
    ));
    Ok(())
}

/// Reads the next chunk of every input in lockstep, in the run's element type; the input holding
/// the `t` column in f64 (kept in `time_rows`), so that timestamps lose nothing. 0 at the end.
fn read_chunk<T: Real>(
    inputs: &mut [Input],
    time_input: Option<usize>,
    rows: usize,
    bufs: &mut [Vec<T>],
    time_rows: &mut Vec<f64>,
) -> Result<usize> {
    let mut n = None;
    for i in 0..inputs.len() {
        let got = if time_input == Some(i) {
            let got = inputs[i].source.read_as(rows, time_rows)?;
            bufs[i].clear();
            bufs[i].extend(time_rows.iter().map(|&x| T::from_f64(x)));
            got
        } else {
            inputs[i].source.read_as(rows, &mut bufs[i])?
        };
        match n {
            None => n = Some(got),
            Some(m) if m != got => return Err(length_mismatch(inputs)),
            Some(_) => {}
        }
    }
    Ok(n.unwrap_or(0))
}

/// Rows of `R` (a vector or quaternion of `N` values `T`) gathered from columns `cols` of rows
/// of `width` values, into `out` (reused).
fn gather<T: Real, R: bytemuck::Pod, const N: usize>(
    values: &[T],
    width: usize,
    cols: [usize; N],
    out: &mut Vec<R>,
) {
    out.clear();
    out.extend(
        values
            .chunks_exact(width)
            .map(|r| bytemuck::cast::<[T; N], R>(cols.map(|c| r[c]))),
    );
}

/// A library error of the stream placed in the input its field names, at its row (stream rows
/// count from the start of the recording, as the files' data rows do).
fn locate_imu_error(e: quatflux::Error, inputs: &[Input], layout: &ImuLayout) -> anyhow::Error {
    let input = match e.field() {
        Some("gyro") => layout.gyro.map(|g| g.0),
        Some("accel") => Some(layout.accel.0),
        Some("mag") => layout.mag.map(|g| g.0),
        Some("orientation") | Some("quats") => layout.quats.map(|g| g.0),
        _ => None,
    }
    .unwrap_or(0);
    let source = &inputs[input].source;
    match e.row() {
        Some(r) => anyhow::Error::new(source.error_at(
            r as u64,
            None,
            format!("{} {}", e.field().unwrap_or("value"), e.detail()),
        )),
        None => anyhow::anyhow!("{}: {e}", source.path().display()),
    }
}
