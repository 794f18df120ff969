//! Typed option values: the parsers of the options that hold lists of numbers.

use anyhow::{Context, Result, bail};

pub fn parse_list<const N: usize>(what: &str, text: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!("{what} needs {N} comma-separated numbers, got {text:?}");
    }
    let mut out = [0.0f64; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p
            .parse()
            .with_context(|| format!("{what}: {p:?} is not a number"))?;
        if !o.is_finite() {
            bail!("{what}: {p:?} is not a finite number");
        }
    }
    Ok(out)
}

/// Parses `--shape` (`-1,3`, `1000,4`, `-1,8,4`).
pub fn parse_shape(text: &str) -> Result<Vec<i64>> {
    let dims: Vec<i64> = text
        .split(',')
        .map(|d| d.trim().parse::<i64>())
        .collect::<Result<_, _>>()
        .with_context(|| {
            format!("--shape {text:?}: expected comma-separated integers, e.g. -1,3")
        })?;
    if dims.len() < 2 || dims[0] < -1 || dims[1..].iter().any(|&d| d <= 0) {
        bail!(
            "--shape {text:?}: expected the row count (or -1 for all) then the row's dimensions, e.g. -1,3 or -1,8,4"
        );
    }
    Ok(dims)
}
