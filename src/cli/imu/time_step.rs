//! The time step of an IMU log's `t` column, read chunk by chunk.

use std::path::Path;

use anyhow::{Result, bail};

/// The time step of a log's `t` column: the mean step of the first chunk, every later step
/// checked against it (unless `--dt` gave the step).
pub struct TimeStep {
    given: bool,
    step: Option<f64>,
    last: Option<f64>,
}

impl TimeStep {
    /// Starts from `--dt`, if given.
    pub fn new(dt: Option<f64>) -> TimeStep {
        TimeStep {
            given: dt.is_some(),
            step: dt,
            last: None,
        }
    }

    /// The step, once known.
    pub fn step(&self) -> Option<f64> {
        self.step
    }

    /// Reads one chunk's times (`start`: the file row of the first), refusing an uneven step.
    pub fn observe(&mut self, t: &[f64], path: &Path, start: u64) -> Result<()> {
        let n = t.len();
        if self.step.is_none() && n >= 2 {
            self.step = Some((t[n - 1] - t[0]) / (n - 1) as f64);
        }
        if !self.given
            && let Some(step) = self.step
        {
            let mut prev = self.last;
            for (k, &tk) in t.iter().enumerate() {
                if let Some(tp) = prev {
                    let d = tk - tp;
                    if !step.is_finite() || step <= 0.0 || !(d - step).abs().le(&(0.01 * step)) {
                        bail!(
                            "{}: line {}: the time step {d} differs from the first steps' mean {step} by more than 1%; the pipeline needs a constant rate (give --dt to use one anyway)",
                            path.display(),
                            start + k as u64 + 2
                        );
                    }
                }
                prev = Some(tk);
            }
        }
        self.last = t.last().copied();
        Ok(())
    }
}
