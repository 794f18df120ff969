//! `quatflux imu`: an IMU log reprocessed into orientation, earth-frame acceleration, velocity,
//! position and magnetic field, chunk by chunk with the state carried across.

mod chunk;
mod inputs;

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use glam::{DQuat, DVec3};

use super::Precision;
use super::context::{Context, Progress, check_interrupt, dtype};
use super::stream::{check_lengths, locate_error, read_lockstep};
use super::values::{List, parse_columns, parse_initial, parse_p0, parse_v0};
use chunk::{Filtering, ImuCarry, Samples, TimeStep, chunk_track, filter_chunk};
use inputs::imu_inputs;
use quatflux::io::{self, Sink, Source};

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
    /// Gyroscope CSV, gx,gy,gz rows (rad/s).
    #[arg(long)]
    pub gyro: Option<PathBuf>,
    /// Accelerometer CSV, ax,ay,az rows (m/s², specific force).
    #[arg(long)]
    pub accel: Option<PathBuf>,
    /// Magnetometer CSV, mx,my,mz rows.
    #[arg(long)]
    pub mag: Option<PathBuf>,
    /// Orientations CSV (qx,qy,qz,qw rows) for --orientation given without --input.
    #[arg(long)]
    pub quats: Option<PathBuf>,
    /// Sample period, seconds (default: from the log's t column).
    #[arg(long)]
    pub dt: Option<f64>,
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
}

/// Runs `quatflux imu`.
pub fn imu(ctx: &Context, args: ImuArgs) -> Result<()> {
    let paths: Vec<&Path> = [&args.input, &args.gyro, &args.accel, &args.mag, &args.quats]
        .into_iter()
        .flatten()
        .map(|p| p.as_path())
        .collect();
    io::check_output(&args.out, &paths)?;
    ctx.require_on_invalid_error("imu")?;
    if let Some(dt) = args.dt
        && !(dt.is_finite() && dt > 0.0)
    {
        bail!("invalid dt: {dt} is not a finite number above 0");
    }
    let (mut inputs, layout) = imu_inputs(ctx, &args)?;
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
    if !(args.gravity.is_finite()) {
        bail!("--gravity {}: not a finite number", args.gravity);
    }
    check_lengths(&inputs)?;
    let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
    let p = ctx.precision(&sources)?;
    let mut names = vec!["t".to_string()];
    names.extend(ctx.quat_header());
    names.extend(["ax", "ay", "az", "vx", "vy", "vz", "px", "py", "pz"].map(String::from));
    if layout.mag.is_some() {
        names.extend(["mx", "my", "mz"].map(String::from));
    }
    let width = names.len();
    let mut sink = Sink::create(&args.out, &names, &[width], dtype(p))?;
    let total: u64 = inputs.iter().map(|i| i.source.len()).sum();
    let progress = Progress::new(ctx, total);
    let fields: Vec<&str> = inputs.iter().map(|i| i.field).collect();
    let mut bufs = vec![Vec::new(); inputs.len()];
    let mut carry: Option<ImuCarry> = None;
    let mut cpu_track = quatflux::imu::ImuTrack::default();
    let filter_kind = match args.orientation {
        OrientationArg::Madgwick => {
            Some(quatflux::filter::FilterKind::Madgwick { beta: args.beta })
        }
        OrientationArg::Mahony => Some(quatflux::filter::FilterKind::Mahony {
            kp: args.kp,
            ki: args.ki,
        }),
        _ => None,
    };
    let mut filtering = filter_kind.map(|_| match p {
        Precision::F64 => Filtering::F64(quatflux::filter::FilterState::<DQuat, DVec3>::new(
            DQuat::from_array(initial),
        )),
        Precision::F32 => Filtering::F32(
            quatflux::filter::FilterState::<glam::Quat, glam::Vec3>::new(
                DQuat::from_array(initial).as_quat(),
            ),
        ),
    });
    let mut time_step = TimeStep::new(args.dt);
    let mut rows = 0u64;
    let mut out = Vec::new();
    loop {
        check_interrupt()?;
        let start = inputs[0].source.rows_read();
        // At least two rows, so that the first chunk gives the time step of a `t` column.
        let n = read_lockstep(ctx.chunk_rows.max(2), &mut inputs, &mut bufs)?;
        if n == 0 {
            break;
        }
        let widths: Vec<usize> = inputs.iter().map(|i| i.source.width()).collect();
        // The time column: the step from the first chunk, every step checked against it.
        let times: Option<Vec<f64>> = layout
            .time
            .map(|(i, c)| bufs[i].chunks_exact(widths[i]).map(|r| r[c]).collect());
        if let Some(t) = &times {
            time_step.observe(t, inputs[0].source.path(), start)?;
        }
        let Some(dt) = time_step.step() else {
            bail!("give --dt SECONDS (no evenly spaced t column to read it from)");
        };
        // This chunk's samples, the previous chunk's last one first.
        let skip = usize::from(carry.is_some());
        let m = n + skip;
        let columns_with_overlap = |idx: usize, cols: &[usize]| -> Vec<Vec<f64>> {
            let mut v = Vec::with_capacity(m);
            if let Some(c) = &carry {
                v.push(cols.iter().map(|&k| c.rows[idx][k]).collect());
            }
            v.extend(
                bufs[idx]
                    .chunks_exact(widths[idx])
                    .map(|r| cols.iter().map(|&k| r[k]).collect()),
            );
            v
        };
        let gyro = layout.gyro.map(|(i, c)| columns_with_overlap(i, &c));
        let accel = columns_with_overlap(layout.accel.0, &layout.accel.1);
        let mag = layout.mag.map(|(i, c)| columns_with_overlap(i, &c));
        let quats = match (filter_kind, &mut filtering) {
            (Some(kind), Some(state)) => {
                // The filter sees each sample once: the new rows only, the overlap's orientation
                // is the one carried.
                let fcfg = quatflux::filter::FilterConfig::new(kind, dt, frame);
                let new_rows = |layout: Option<(usize, [usize; 3])>| -> Vec<DVec3> {
                    layout.map_or_else(Vec::new, |(i, c)| {
                        bufs[i]
                            .chunks_exact(widths[i])
                            .map(|r| DVec3::new(r[c[0]], r[c[1]], r[c[2]]))
                            .collect()
                    })
                };
                let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
                let locate_filter_error = |e: quatflux::Error| {
                    let e = match e {
                        quatflux::Error::InRecording { source, .. } => *source,
                        e => e,
                    };
                    locate_error(e, &sources, &fields, start)
                };
                let mag = layout.mag.map(|m| new_rows(Some(m)));
                let filtered = filter_chunk(
                    ctx,
                    state,
                    &fcfg,
                    &new_rows(layout.gyro),
                    &new_rows(Some(layout.accel)),
                    mag.as_deref(),
                    &locate_filter_error,
                )?;
                let mut q: Vec<Vec<f64>> = Vec::with_capacity(m);
                if let Some(c) = &carry {
                    q.push(c.q.to_vec());
                }
                q.extend(filtered.iter().map(|r| r.to_vec()));
                Some(q)
            }
            _ => layout.quats.map(|(i, c)| columns_with_overlap(i, &c)),
        };

        let mut cfg = base;
        cfg.dt = dt;
        if let Some(c) = &carry {
            cfg.initial = DQuat::from_array(c.q_before);
            cfg.v0 = DVec3::from_array(c.v);
            cfg.p0 = DVec3::from_array(c.p);
        }
        let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
        // Library rows count from the overlap; the file's from `start`.
        let origin = start - skip as u64;
        let locate_imu_error = |e: quatflux::Error| {
            let field = match e.field() {
                Some("gyro") => layout.gyro.map(|g| g.0),
                Some("accel") => Some(layout.accel.0),
                Some("mag") => layout.mag.map(|g| g.0),
                Some("orientation") | Some("quats") => layout.quats.map(|g| g.0),
                _ => None,
            }
            .unwrap_or(0);
            match e.row() {
                Some(r) => anyhow::Error::new(sources[field].error_at(
                    origin + r as u64,
                    None,
                    format!("{} {}", e.field().unwrap_or("value"), e.detail()),
                )),
                None => locate_error(e, &sources, &fields, origin),
            }
        };
        let samples = Samples {
            gyro,
            accel,
            mag,
            quats,
        };
        let track = chunk_track(ctx, p, &samples, &cfg, &mut cpu_track, &locate_imu_error)?;
        out.clear();
        for (k, r) in track.iter().enumerate().skip(skip) {
            let row = k - skip;
            out.push(match &times {
                Some(t) => t[row],
                None => (start + row as u64) as f64 * dt,
            });
            let q: [f64; 4] = [r[0], r[1], r[2], r[3]];
            out.extend(ctx.order.from_xyzw(q));
            out.extend_from_slice(&r[4..13]);
            if layout.mag.is_some() {
                out.extend_from_slice(&r[13..16]);
            }
        }
        sink.write(&out)?;
        let last = &track[m - 1];
        let q_before = if m >= 2 {
            let b = &track[m - 2];
            [b[0], b[1], b[2], b[3]]
        } else {
            cfg.initial.to_array()
        };
        carry = Some(ImuCarry {
            rows: bufs
                .iter()
                .zip(&widths)
                .map(|(b, &w)| b[(n - 1) * w..n * w].to_vec())
                .collect(),
            q_before,
            q: [last[0], last[1], last[2], last[3]],
            v: [last[7], last[8], last[9]],
            p: [last[10], last[11], last[12]],
        });
        rows += n as u64;
        let pos: u64 = inputs.iter().map(|i| i.source.position()).sum();
        progress.update(pos, rows);
    }
    progress.finish();
    sink.finish()?;
    ctx.note(format!(
        "reprocessed {rows} samples ({frame:?} frame, dt {} s) into {}",
        time_step.step().unwrap_or(f64::NAN),
        args.out.display()
    ));
    Ok(())
}
