//! Inputs read whole, for the commands whose answer needs every row at once (`slerp`,
//! `resample`, `mean`, `align`): times (a `t` column, with the unit and integer-stamp rules of
//! `imu`), quaternions, vectors, weights and group labels, and the output's column names.

use std::path::Path;

use anyhow::{Context as _, Result, bail};
use quatflux::io::{self, Expect, Source};

use super::OnInvalid;
use super::context::{Context, check_interrupt};
use super::imu::inputs::{times_column, times_expect};
use super::imu::stamps::IntegerStamps;
use super::imu::units::{TimeUnit, time_factor};

/// Every row of `source`, `width` values each.
pub fn read_whole(ctx: &Context, source: &mut Source) -> Result<Vec<f64>> {
    let mut all = Vec::new();
    let mut buf = Vec::new();
    while source.read(ctx.chunk_rows, &mut buf)? > 0 {
        all.extend_from_slice(&buf);
        check_interrupt()?;
    }
    Ok(all)
}

/// A `t` column read whole, in seconds: from `base` (the first stamp, in the column's units)
/// when the column holds integers too large for f64 (epoch nanoseconds), else absolute.
pub struct Times {
    /// Seconds, after `base` when there is one.
    pub seconds: Vec<f64>,
    /// The first integer stamp, when the stamps are read as integers.
    pub base: Option<i64>,
    /// Seconds per unit of the column.
    pub factor: f64,
    /// The values as the column holds them (rounded to f64), for the output's `t`.
    pub raw: Vec<f64>,
}

impl Times {
    /// These times in seconds on the time line of `keys` (its base, if any): integer bases
    /// subtracted exactly.
    pub fn on_line_of(&self, keys: &Times) -> Vec<f64> {
        let shift = match (self.base, keys.base) {
            (Some(a), Some(b)) => ((i128::from(a) - i128::from(b)) as f64) * self.factor,
            (Some(a), None) => a as f64 * self.factor,
            (None, Some(b)) => -(b as f64 * keys.factor),
            (None, None) => 0.0,
        };
        self.seconds.iter().map(|s| s + shift).collect()
    }
}

/// The `t` column (also `time`, `timestamp`) of `path`, in `unit` unless its type carries
/// one; option `option` names it in messages.
pub fn read_times(
    ctx: &Context,
    path: &Path,
    option: &str,
    unit: TimeUnit,
    columns: &[(String, String)],
) -> Result<Times> {
    let (mut source, again) = ctx.open_input_twice(path, &times_expect(), option, columns)?;
    let column = times_column(&source);
    let factor = time_factor(unit, &source, 0)?;
    let stamps = match &again {
        Some(file) => IntegerStamps::open(file, &source, column)?,
        None => None,
    };
    let raw = read_whole(ctx, &mut source)?;
    for (row, t) in raw.iter().enumerate() {
        if !t.is_finite() {
            bail!(source.error_at(row as u64, Some(0), format!("time {t} is not finite")));
        }
    }
    let (seconds, base) = match stamps {
        Some(mut s) => {
            let mut seconds = Vec::new();
            s.read(raw.len(), factor, 0, &mut seconds)?;
            (seconds, Some(s.first()))
        }
        None => (raw.iter().map(|t| t * factor).collect(), None),
    };
    Ok(Times {
        seconds,
        base,
        factor,
        raw,
    })
}

/// Quaternions of `path` read whole, as x, y, z, w rows (whatever `--scalar-first` and the
/// header say).
pub fn read_quats(
    ctx: &Context,
    path: &Path,
    option: &str,
    columns: &[(String, String)],
) -> Result<(Source, Vec<[f64; 4]>)> {
    let mut source = ctx.open_input(path, &Expect::quaternions(), option, columns)?;
    let values = read_whole(ctx, &mut source)?;
    let quats = values
        .chunks_exact(4)
        .map(|r| ctx.quat_xyzw(&source, r))
        .collect();
    Ok((source, quats))
}

/// Vectors of `path` (columns `PREFIXx,PREFIXy,PREFIXz`, or `x,y,z`) read whole.
pub fn read_vectors(
    ctx: &Context,
    path: &Path,
    option: &str,
    prefix: &str,
    columns: &[(String, String)],
) -> Result<(Source, Vec<[f64; 3]>)> {
    let expect = Expect::vectors(&format!("{option} vectors"), prefix);
    let mut source = ctx.open_input(path, &expect, option, columns)?;
    let values = read_whole(ctx, &mut source)?;
    let vectors = values.chunks_exact(3).map(|r| [r[0], r[1], r[2]]).collect();
    Ok((source, vectors))
}

/// One value per row of column `name` of `path` (what: in messages), read whole.
pub fn read_column(
    ctx: &Context,
    path: &Path,
    option: &str,
    name: &str,
    columns: &[(String, String)],
) -> Result<(Source, Vec<f64>)> {
    let expect = Expect::named(option, &[&[name]]);
    let mut source = ctx.open_input(path, &expect, option, columns)?;
    let values = read_whole(ctx, &mut source)?;
    Ok((source, values))
}

/// The `group` column of `path`: one integer label per row.
pub fn read_groups(ctx: &Context, path: &Path, columns: &[(String, String)]) -> Result<Vec<i64>> {
    let (source, values) = read_column(ctx, path, "groups", "group", columns)?;
    values
        .iter()
        .enumerate()
        .map(|(row, &x)| {
            if x.fract() == 0.0 && x.abs() < (1u64 << 53) as f64 {
                Ok(x as i64)
            } else {
                Err(source
                    .error_at(
                        row as u64,
                        Some(0),
                        format!("group label {x} is not an integer"),
                    )
                    .into())
            }
        })
        .collect()
}

/// Refuses `--on-invalid skip|nan` for a command whose answer depends on every row together.
pub fn require_every_row(ctx: &Context, command: &str) -> Result<()> {
    if ctx.on_invalid != OnInvalid::Error {
        bail!(
            "--on-invalid {:?} does not apply to {command}: its answer depends on the rows together, so a bad one cannot be left out or made NaN; fix the input",
            ctx.on_invalid
        );
    }
    Ok(())
}

/// Refuses inputs of different row counts, naming both.
pub fn same_rows(a: (&str, usize), b: (&str, usize)) -> Result<()> {
    if a.1 != b.1 {
        bail!(
            "--{} has {} rows but --{} has {}: they must have one row each for the same thing",
            a.0,
            a.1,
            b.0,
            b.1
        );
    }
    Ok(())
}

/// Whether the output format of `path` names its columns (CSV, Parquet, Arrow), so that a label
/// column can go with the values.
pub fn output_has_names(ctx: &Context, path: &Path) -> Result<bool> {
    let format = ctx.output_format(path)?;
    Ok(matches!(
        format,
        io::Format::Csv | io::Format::Parquet | io::Format::Arrow | io::Format::ArrowStream
    ))
}

/// The input a library error is about: a row error's field or a refused parameter's name.
pub fn subject(e: &quatflux::Error) -> Option<&'static str> {
    match e {
        quatflux::Error::InvalidParameter { name, .. } => Some(name),
        other => other.field(),
    }
}

/// The library's error about a row, with the file it came from.
pub fn in_file(e: quatflux::Error, path: &Path) -> anyhow::Error {
    anyhow::Error::new(e).context(format!("{}", path.display()))
}

/// Writes `rows` (each `width` values) to `out` with `header`, in precision `p`.
pub fn write_rows(
    ctx: &Context,
    out: &Path,
    header: &[String],
    rows: &[f64],
    p: super::Precision,
) -> Result<u64> {
    let mut sink = ctx.create(out, header, &[header.len()], p)?;
    sink.write(rows)
        .with_context(|| format!("{}: cannot write", out.display()))?;
    Ok(sink.finish()?)
}
