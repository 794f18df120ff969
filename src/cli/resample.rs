//! `quatflux resample`: a track (the `imu` output, or any file with `t` and named columns) at
//! new times: orientation columns by slerp, every other column linearly.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use super::context::Context;
use super::imu::units::TimeUnit;
use super::slerp::interpolate;
use super::values::{List, parse_columns};
use super::whole::{Times, in_file, read_times, read_whole, require_every_row, write_rows};
use quatflux::io::{self, Expect};

/// The options of `quatflux resample`.
#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("when").required(true).args(["rate", "at"])))]
pub struct ResampleArgs {
    /// The track: a `t` column (strictly increasing) and named columns; qx,qy,qz,qw (or
    /// x,y,z,w) interpolated by slerp, every other column linearly.
    #[arg(long)]
    pub input: PathBuf,
    /// New times evenly spaced at HZ per second, from the first t to the last.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// New times: a `t` column, in any order, within the track's.
    #[arg(long)]
    pub at: Option<PathBuf>,
    /// Output: t, then the track's other columns in its order.
    #[arg(long)]
    pub out: PathBuf,
    /// Times outside the track take its nearest end's values (else they are refused).
    #[arg(long)]
    pub clamp: bool,
    /// Unit of the t columns (a Parquet/Arrow timestamp column carries its own).
    #[arg(long, value_enum, default_value_t = TimeUnit::S)]
    pub time_unit: TimeUnit,
    /// Input columns under other names: t=HEADER for the time column (or at.t=HEADER).
    #[arg(long, default_value = "", value_parser = parse_columns)]
    pub columns: List<(String, String)>,
}

/// Runs `quatflux resample`.
pub fn resample(ctx: &Context, args: ResampleArgs) -> Result<()> {
    let mut inputs = vec![&args.input];
    inputs.extend(args.at.iter());
    let inputs: Vec<&std::path::Path> = inputs.iter().map(|p| p.as_path()).collect();
    io::check_output(&args.out, &inputs)?;
    require_every_row(ctx, "resample")?;
    if ctx.no_header {
        bail!("resample reads its columns by name: --no-header does not apply");
    }
    let keys = read_times(ctx, &args.input, "input", args.time_unit, &args.columns)?;
    // Every column, by the file's own names (a TUM trajectory's are fixed).
    let all = if ctx.input_format(&args.input)? == io::Format::Tum {
        let names: [&[&str]; 8] = [
            &["t"],
            &["tx"],
            &["ty"],
            &["tz"],
            &["qx"],
            &["qy"],
            &["qz"],
            &["qw"],
        ];
        Expect::named("track", &names)
    } else {
        let mut all = Expect::rows("track", 0);
        all.dims = vec![None];
        all
    };
    let mut source = ctx.open_input(&args.input, &all, "input", &[])?;
    let names: Vec<String> = source.header().to_vec();
    let width = names.len();
    if width == 0 {
        bail!("{}: no named columns", args.input.display());
    }
    let values = read_whole(ctx, &mut source)?;
    let rows = values.len() / width;
    if rows != keys.seconds.len() {
        bail!(
            "{}: {} rows of values but {} times",
            args.input.display(),
            rows,
            keys.seconds.len()
        );
    }
    let renamed_t = args
        .columns
        .iter()
        .find(|(k, _)| k == "t" || k == "input.t")
        .map(|(_, h)| h.clone());
    let is_time = |n: &str| match &renamed_t {
        Some(h) => n == h,
        None => ["t", "time", "timestamp"]
            .iter()
            .any(|t| n.eq_ignore_ascii_case(t)),
    };
    let find = |alias: &[&str]| {
        names
            .iter()
            .position(|n| alias.iter().any(|a| n.eq_ignore_ascii_case(a)))
    };
    let quat_cols: Option<[usize; 4]> = match (
        find(&["qx", "x"]),
        find(&["qy", "y"]),
        find(&["qz", "z"]),
        find(&["qw", "w"]),
    ) {
        (Some(x), Some(y), Some(z), Some(w)) => Some([x, y, z, w]),
        _ => None,
    };
    let linear: Vec<usize> = (0..width)
        .filter(|&c| !is_time(&names[c]) && !quat_cols.is_some_and(|q| q.contains(&c)))
        .collect();
    // The new times, in seconds on the track's time line, and as written.
    let (at_s, at_raw) = match (&args.at, args.rate) {
        (Some(path), _) => {
            let at: Times = read_times(ctx, path, "at", args.time_unit, &args.columns)?;
            (at.on_line_of(&keys), at.raw)
        }
        (None, Some(rate)) => {
            if !(rate.is_finite() && rate > 0.0) {
                bail!("--rate {rate}: give a number of samples per second above 0");
            }
            let (first, last) = match (keys.seconds.first(), keys.seconds.last()) {
                (Some(f), Some(l)) => (*f, *l),
                _ => bail!("{}: no rows to resample", args.input.display()),
            };
            let n = ((last - first) * rate * (1.0 + 1e-12)).floor() as usize + 1;
            let at_s: Vec<f64> = (0..n).map(|k| first + k as f64 / rate).collect();
            let raw0 = keys.raw[0];
            let raw = (0..n)
                .map(|k| raw0 + k as f64 / rate / keys.factor)
                .collect();
            (at_s, raw)
        }
        (None, None) => bail!("give --rate HZ or --at TIMES"),
    };
    let p = ctx.precision(&[&source])?;
    let out_quats = match quat_cols {
        Some(c) => {
            // Found by name, so in x, y, z, w order whatever --scalar-first says.
            let q: Vec<[f64; 4]> = values
                .chunks_exact(width)
                .map(|r| [r[c[0]], r[c[1]], r[c[2]], r[c[3]]])
                .collect();
            let at_times = Times {
                seconds: at_s.clone(),
                base: keys.base,
                factor: keys.factor,
                raw: Vec::new(),
            };
            let engine = match p {
                super::Precision::F32 => Some(ctx.engine()?.f32()),
                super::Precision::F64 => None,
            };
            Some(
                interpolate(engine, &keys, &q, &at_times, args.clamp)
                    .map_err(|e| in_file(e, &args.input))?,
            )
        }
        None => None,
    };
    // Linear columns: the same segment and fraction as slerp's.
    let times = &keys.seconds;
    let (first, last) = (times[0], times[times.len() - 1]);
    let mut header = vec!["t".to_string()];
    let mut out_cols: Vec<usize> = Vec::new();
    for (c, name) in names.iter().enumerate() {
        if is_time(name) {
            continue;
        }
        header.push(name.clone());
        out_cols.push(c);
    }
    let mut out = Vec::with_capacity(at_s.len() * header.len());
    for (k, &t) in at_s.iter().enumerate() {
        let t = if args.clamp { t.clamp(first, last) } else { t };
        if !(t >= first && t <= last) {
            bail!(
                "{}: time {} is outside the track's [{}, {}] (--clamp takes the nearest end)",
                args.at.as_ref().unwrap_or(&args.input).display(),
                at_raw[k],
                keys.raw[0],
                keys.raw[keys.raw.len() - 1]
            );
        }
        let i = times
            .partition_point(|&x| x < t)
            .saturating_sub(1)
            .min(times.len().saturating_sub(2));
        let alpha = if times.len() < 2 {
            0.0
        } else {
            (t - times[i]) / (times[i + 1] - times[i])
        };
        out.push(at_raw[k]);
        for &c in &out_cols {
            let value = match quat_cols.and_then(|q| q.iter().position(|&x| x == c)) {
                Some(j) => out_quats.as_ref().expect("slerped when present")[k][j],
                None if linear.contains(&c) => {
                    let (a, b) = (
                        values[i * width + c],
                        values[(i + 1).min(rows - 1) * width + c],
                    );
                    if alpha == 1.0 { b } else { a + alpha * (b - a) }
                }
                None => unreachable!("every column is the time, a quaternion's or linear"),
            };
            out.push(value);
        }
    }
    let n = write_rows(ctx, &args.out, &header, &out, p)?;
    ctx.note(format!(
        "resampled {rows} rows at {n} times into {}",
        args.out.display()
    ));
    Ok(())
}
