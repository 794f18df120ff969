//! The units of an IMU log (gyroscope, accelerometer, `t` column), and the checks, made once on
//! the first chunk, that its values are plausible in them.

use anyhow::{Result, bail};
use clap::ValueEnum;
use quatflux::io::Element;

/// Standard gravity, m/s²: what one g is (the unit, whatever `--gravity` says).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The unit of the gyroscope's rates.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroUnit {
    /// Radians per second.
    #[value(name = "rad/s")]
    RadPerS,
    /// Degrees per second.
    #[value(name = "deg/s")]
    DegPerS,
}

impl GyroUnit {
    /// Radians per second in one unit.
    pub fn factor(self) -> f64 {
        match self {
            GyroUnit::RadPerS => 1.0,
            GyroUnit::DegPerS => std::f64::consts::PI / 180.0,
        }
    }
}

/// The unit of the accelerometer's specific force.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelUnit {
    /// Metres per second squared.
    #[value(name = "m/s2")]
    MPerS2,
    /// Standard gravities (9.80665 m/s²).
    #[value(name = "g")]
    G,
}

impl AccelUnit {
    /// Metres per second squared in one unit.
    pub fn factor(self) -> f64 {
        match self {
            AccelUnit::MPerS2 => 1.0,
            AccelUnit::G => STANDARD_GRAVITY,
        }
    }
}

/// The unit of a log's `t` column.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeUnit {
    /// Seconds.
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

impl TimeUnit {
    /// Seconds in one unit.
    pub fn factor(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e-3,
            TimeUnit::Us => 1e-6,
            TimeUnit::Ns => 1e-9,
        }
    }

    /// The option's spelling.
    fn name(self) -> &'static str {
        match self {
            TimeUnit::S => "s",
            TimeUnit::Ms => "ms",
            TimeUnit::Us => "us",
            TimeUnit::Ns => "ns",
        }
    }
}

/// Seconds per unit of value `k` of `source`'s rows, a time column: the unit of an Arrow
/// timestamp or duration column (which carries it), else `--time-unit`'s.
///
/// # Errors
/// A `--time-unit` other than the default that contradicts the column's own unit.
pub fn time_factor(unit: TimeUnit, source: &quatflux::io::Source, k: usize) -> Result<f64> {
    let Some(own) = source.column_unit(k) else {
        return Ok(unit.factor());
    };
    if unit != TimeUnit::S && unit.factor() != own {
        bail!(
            "{}: column {} holds timestamps of {own} s each (its type says so), but --time-unit says {}: drop --time-unit",
            source.path().display(),
            source.header()[k],
            unit.name()
        );
    }
    Ok(own)
}

/// The shortest and longest time steps a log can plausibly have, seconds (1 MHz to 0.1 Hz).
pub const STEP_RANGE: (f64, f64) = (1e-6, 10.0);

/// Refuses a time step (seconds) outside [`STEP_RANGE`], naming the unit that would fit;
/// `from_t`: read from a `t` column in `unit` (else given by `--dt`).
pub fn check_step(step: f64, from_t: bool, unit: TimeUnit) -> Result<()> {
    let (lo, hi) = STEP_RANGE;
    if step >= lo && step <= hi {
        return Ok(());
    }
    if !from_t {
        bail!("--dt {step} s is outside [1 µs, 10 s]: --dt is in seconds");
    }
    // The step in the column's own numbers, and the unit that puts it at 1 Hz to 10 kHz.
    let raw = step / unit.factor();
    let fit = [TimeUnit::S, TimeUnit::Ms, TimeUnit::Us, TimeUnit::Ns]
        .into_iter()
        .find(|u| (1e-4..=1.0).contains(&(raw * u.factor())));
    let read = format!(
        "the t column's time step is {step} s (with --time-unit {}), outside [1 µs, 10 s]",
        unit.name()
    );
    match fit {
        Some(u) if u != unit => bail!(
            "{read}: is that t in {0}? give --time-unit {0} (or --dt SECONDS)",
            u.name()
        ),
        _ => bail!("{read}: give --time-unit s|ms|us|ns for the t column, or --dt SECONDS"),
    }
}

/// The median of the norms of columns `cols` of rows of `width` values, times `factor`; `None`
/// for no rows (measured once, on the first chunk: the scratch is allocated there only).
pub fn median_norm<T: Element>(
    values: &[T],
    width: usize,
    cols: [usize; 3],
    factor: f64,
) -> Option<f64> {
    let mut norms: Vec<f64> = values
        .chunks_exact(width)
        .map(|r| {
            let [x, y, z] = cols.map(|c| r[c].to_f64());
            (x * x + y * y + z * z).sqrt() * factor
        })
        .filter(|n| n.is_finite())
        .collect();
    if norms.is_empty() {
        return None;
    }
    let mid = norms.len() / 2;
    let (_, m, _) = norms.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// A warning when the accelerometer's median magnitude `median` (m/s²) is outside
/// [0.5 g, 1.5 g] of `gravity` (standard gravity when `gravity` is 0), naming the likely fix.
pub fn accel_warning(median: f64, gravity: f64, unit: AccelUnit, rows: usize) -> Option<String> {
    let g = if gravity.abs() > 0.0 {
        gravity.abs()
    } else {
        STANDARD_GRAVITY
    };
    if (0.5 * g..=1.5 * g).contains(&median) {
        return None;
    }
    let fix = match unit {
        AccelUnit::MPerS2 if (0.5..=1.5).contains(&(median * STANDARD_GRAVITY / g)) => {
            "is the accelerometer in g? give --accel-unit g"
        }
        AccelUnit::G if (0.5..=1.5).contains(&(median / (STANDARD_GRAVITY * g))) => {
            "is the accelerometer in m/s²? give --accel-unit m/s2"
        }
        _ => "check --accel-unit m/s2|g and --gravity",
    };
    Some(format!(
        "warning: the accelerometer's median magnitude over the first {rows} samples is {median:.4} m/s², not near gravity ({g} m/s²): {fix}"
    ))
}

/// The highest plausible median gyro rate, rad/s (about 1150 °/s).
pub const MAX_MEDIAN_RATE: f64 = 20.0;

/// A warning when the gyroscope's median rate `median` (rad/s) is above [`MAX_MEDIAN_RATE`].
pub fn gyro_warning(median: f64, unit: GyroUnit, rows: usize) -> Option<String> {
    if median <= MAX_MEDIAN_RATE {
        return None;
    }
    let fix = match unit {
        GyroUnit::RadPerS => "is the gyroscope in deg/s? give --gyro-unit deg/s",
        GyroUnit::DegPerS => "check --gyro-unit",
    };
    Some(format!(
        "warning: the gyroscope's median rate over the first {rows} samples is {median:.4} rad/s, above {MAX_MEDIAN_RATE} rad/s: {fix}"
    ))
}

/// `values` times `factor`, in place, in the engine's precision (nothing done for 1).
pub fn scale<V: Copy + std::ops::Mul<R, Output = V>, R: Element>(values: &mut [V], factor: f64) {
    if factor != 1.0 {
        let f = R::from_f64(factor);
        values.iter_mut().for_each(|v| *v = *v * f);
    }
}
