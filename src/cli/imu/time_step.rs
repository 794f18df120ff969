//! The time steps of an IMU log's `t` column, read chunk by chunk: one even step when the stamps
//! are evenly spaced, each sample's own step when they are not (loggers' jitter), gaps reported.

use anyhow::{Result, bail};
use quatflux::io::Place;

/// Steps within this fraction of the first chunk's mean count as even (the rounding of decimal
/// timestamps, not jitter): such a chunk runs on the even step, on any engine.
const EVEN: f64 = 1e-6;

/// A step longer than this many median steps is a gap (reported, not refused).
const GAP: f64 = 5.0;

/// The time steps of a log's `t` column.
pub struct TimeStep {
    /// `--dt`, and whether `--force-dt` lets it override an uneven `t`.
    given: Option<f64>,
    force: bool,
    /// The even step: `--dt`, or the first chunk's mean step.
    step: Option<f64>,
    /// The first chunk's mean and median steps.
    mean: Option<f64>,
    median: Option<f64>,
    last: Option<f64>,
    /// Whether some chunk so far had uneven steps.
    uneven: bool,
    gaps: u64,
    /// Where the first gap is, in words.
    first_gap: Option<String>,
}

impl TimeStep {
    /// Starts from `--dt` (if given) and `--force-dt`.
    pub fn new(dt: Option<f64>, force: bool) -> TimeStep {
        TimeStep {
            given: dt,
            force,
            step: dt,
            mean: None,
            median: None,
            last: None,
            uneven: false,
            gaps: 0,
            first_gap: None,
        }
    }

    /// The even step, once known.
    pub fn step(&self) -> Option<f64> {
        self.step
    }

    /// Whether some chunk so far ran on its samples' own steps.
    pub fn uneven(&self) -> bool {
        self.uneven
    }

    /// Reads one chunk's times (seconds; `start`: the 0-based data row of the first, `column`
    /// the value of `place`'s rows that holds them), refusing a time that does not increase;
    /// `steps` gets each sample's own step (`t_k − t_{k−1}`, the first sample's `t_1 − t_0`).
    /// Returns whether the chunk must run on those steps (they are not even and no `--dt`
    /// forces one).
    pub fn observe(
        &mut self,
        t: &[f64],
        place: &Place,
        column: usize,
        start: u64,
        steps: &mut Vec<f64>,
    ) -> Result<bool> {
        steps.clear();
        // The file's own numbering (its line and data row, or data row and index).
        let at = |k: usize| place.at(start + k as u64, Some(column));
        let mut prev = self.last;
        for (k, &tk) in t.iter().enumerate() {
            let d = match prev {
                Some(tp) => {
                    let d = tk - tp;
                    if !(d > 0.0 && d.is_finite()) {
                        bail!(
                            "{}: {}: t {tk} s does not increase (the row before has {tp} s); timestamps must increase",
                            place.path().display(),
                            at(k)
                        );
                    }
                    d
                }
                // The recording's first sample: the step to the second (filled in below).
                None => f64::NAN,
            };
            steps.push(d);
            prev = Some(tk);
        }
        if self.last.is_none() && steps.len() >= 2 {
            steps[0] = steps[1];
        }
        self.last = t.last().copied();
        if steps.iter().any(|d| d.is_nan()) {
            // A log of one row: no step to read.
            return Ok(false);
        }
        if self.mean.is_none() {
            let mean = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
            let mut sorted = steps.clone();
            sorted.sort_by(f64::total_cmp);
            self.mean = Some(mean);
            self.median = Some(sorted[sorted.len() / 2]);
            self.step.get_or_insert(mean);
        }
        let (mean, median) = (
            self.mean.unwrap_or(f64::NAN),
            self.median.unwrap_or(f64::NAN),
        );
        // The recording's first step is its second's: counted once.
        for (k, &d) in steps.iter().enumerate().skip(usize::from(start == 0)) {
            if d > GAP * median {
                self.gaps += 1;
                self.first_gap.get_or_insert_with(|| at(k));
            }
        }
        let Some(k) = steps.iter().position(|d| (d - mean).abs() > EVEN * mean) else {
            return Ok(false);
        };
        if self.given.is_some() {
            if !self.force {
                bail!(
                    "{}: {}: t is not evenly spaced (a step of {} s; the first steps' mean is {mean} s) and --dt forces one step: drop --dt to give each sample its own step, or add --force-dt",
                    place.path().display(),
                    at(k),
                    steps[k]
                );
            }
            return Ok(false);
        }
        self.uneven = true;
        Ok(true)
    }

    /// The note on gaps longer than [`GAP`] median steps, if there were any.
    pub fn gap_note(&self) -> Option<String> {
        let at = self.first_gap.as_ref()?;
        Some(format!(
            "t: {} gap(s) longer than {GAP}× the median step ({} s), the first at {at}",
            self.gaps,
            self.median.unwrap_or(f64::NAN)
        ))
    }
}
