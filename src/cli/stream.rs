//! Row-by-row streaming: the inputs read in lockstep chunk by chunk, invalid rows handled by
//! `--on-invalid`, library errors placed at their file, line and field.

use anyhow::{Result, bail};

use super::context::{Context, Progress, check_interrupt};
use super::{OnInvalid, Precision};
use quatflux::QuatOrder;
use quatflux::io::{Sink, Source};

/// Turns a library error into an error of the input its field names (the first input when it
/// names none), at its row: `start` is the file row of the chunk's first row.
pub fn locate_error(
    e: quatflux::Error,
    sources: &[&Source],
    fields: &[&str],
    start: u64,
) -> anyhow::Error {
    let i = e
        .field()
        .and_then(|f| fields.iter().position(|g| *g == f))
        .unwrap_or(0);
    match (e.row(), e.field()) {
        (Some(row), Some(field)) => anyhow::Error::new(sources[i].error_at(
            start + row as u64,
            None,
            format!("{field} {}", e.detail()),
        )),
        _ => anyhow::anyhow!("{}: {e}", sources[i].path().display()),
    }
}

/// What an input's rows hold, which says when a row is invalid and what stands in for it.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// A quaternion: finite, with a norm that the precision can normalize.
    Quat,
    /// Other values (vectors, angles, matrices): finite.
    Values,
}

/// Whether a row of this kind can enter the engine in this precision: finite, and for a
/// quaternion a usable norm.
pub fn row_ok(kind: RowKind, row: &[f64], p: Precision) -> bool {
    if !row.iter().all(|x| x.is_finite()) {
        return false;
    }
    match (kind, p) {
        (RowKind::Values, _) => true,
        (RowKind::Quat, Precision::F64) => {
            let n2: f64 = row.iter().map(|x| x * x).sum();
            n2.is_finite() && n2 >= f64::MIN_POSITIVE
        }
        (RowKind::Quat, Precision::F32) => {
            let n2: f32 = row.iter().map(|&x| (x as f32) * (x as f32)).sum();
            n2.is_finite() && n2 >= f32::MIN_POSITIVE
        }
    }
}

/// A harmless row that stands in for an invalid one while the chunk runs.
pub fn stand_in_row(kind: RowKind, width: usize, order: QuatOrder) -> Vec<f64> {
    match kind {
        RowKind::Quat => order.from_xyzw([0.0, 0.0, 0.0, 1.0]).to_vec(),
        RowKind::Values if width == 9 => vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        RowKind::Values if width == 4 => vec![1.0, 0.0, 0.0, 0.0],
        RowKind::Values => vec![0.0; width],
    }
}

/// One input of a row-by-row operation: the file, what its rows are, the library's name for it.
pub struct Input {
    pub source: Source,
    pub kind: RowKind,
    pub field: &'static str,
}

/// Reads the next chunk of every input in lockstep; 0 at the end. Inputs of different lengths
/// are an error naming both files and their row counts.
pub fn read_lockstep(rows: usize, inputs: &mut [Input], bufs: &mut [Vec<f64>]) -> Result<usize> {
    let mut n = None;
    for i in 0..inputs.len() {
        let got = inputs[i].source.read(rows, &mut bufs[i])?;
        match n {
            None => n = Some(got),
            Some(m) if m != got => return Err(length_mismatch(inputs)),
            Some(_) => {}
        }
    }
    Ok(n.unwrap_or(0))
}

/// The error for inputs that ran out at different rows, with each one's row count.
pub fn length_mismatch(inputs: &mut [Input]) -> anyhow::Error {
    let mut counts = Vec::new();
    for input in inputs.iter_mut() {
        match input.source.count_rest() {
            Ok(n) => counts.push(n),
            Err(e) => return e.into(),
        }
    }
    let parts: Vec<String> = inputs
        .iter()
        .zip(&counts)
        .map(|(i, n)| format!("{} has {n} rows", i.source.path().display()))
        .collect();
    anyhow::anyhow!(
        "inputs of different lengths: {} (every input needs one row per record)",
        parts.join(" but ")
    )
}

/// Refuses inputs whose known row counts differ, before anything is read.
pub fn check_lengths(inputs: &[Input]) -> Result<()> {
    let known: Vec<(u64, &Source)> = inputs
        .iter()
        .filter_map(|i| i.source.rows().map(|n| (n, &i.source)))
        .collect();
    if let Some(&(n0, s0)) = known.first()
        && let Some(&(n, s)) = known.iter().find(|(n, _)| *n != n0)
    {
        bail!(
            "inputs of different lengths: {} has {n0} rows but {} has {n} (every input needs one row per record)",
            s0.path().display(),
            s.path().display()
        );
    }
    Ok(())
}

/// What a row-by-row run did.
pub struct Done {
    pub rows: u64,
    pub invalid: u64,
    pub first_invalid: Option<String>,
}

/// Streams row-by-row work: each chunk of the inputs goes through `compute` (input buffers, row
/// count, output values) and into the sink. Invalid rows follow `--on-invalid`: the first is an
/// error naming its locate_error, or each is skipped, or its output row is NaN.
pub fn stream_rows(
    ctx: &Context,
    p: Precision,
    inputs: &mut [Input],
    sink: &mut Sink,
    out_width: usize,
    mut compute: impl FnMut(&[Vec<f64>], usize, &mut Vec<f64>) -> quatflux::Result<()>,
) -> Result<Done> {
    check_lengths(inputs)?;
    let total: u64 = inputs.iter().map(|i| i.source.len()).sum();
    let progress = Progress::new(ctx, total);
    let mut bufs = vec![Vec::new(); inputs.len()];
    let mut out = Vec::new();
    let mut done = Done {
        rows: 0,
        invalid: 0,
        first_invalid: None,
    };
    let fields: Vec<&str> = inputs.iter().map(|i| i.field).collect();
    loop {
        check_interrupt()?;
        let start = inputs[0].source.rows_read();
        let n = read_lockstep(ctx.chunk_rows, inputs, &mut bufs)?;
        if n == 0 {
            break;
        }
        let mut bad = vec![false; n];
        if ctx.on_invalid != OnInvalid::Error {
            for (input, buf) in inputs.iter().zip(&mut bufs) {
                let w = input.source.width();
                let stand_in = stand_in_row(input.kind, w, ctx.order);
                for (r, row) in buf.chunks_exact_mut(w).enumerate() {
                    if !row_ok(input.kind, row, p) {
                        bad[r] = true;
                        row.copy_from_slice(&stand_in);
                    }
                }
            }
        }
        loop {
            out.clear();
            match compute(&bufs, n, &mut out) {
                Ok(()) => break,
                Err(e) => {
                    let sources: Vec<&Source> = inputs.iter().map(|i| &i.source).collect();
                    let (Some(row), OnInvalid::Skip | OnInvalid::Nan) = (e.row(), ctx.on_invalid)
                    else {
                        return Err(locate_error(e, &sources, &fields, start));
                    };
                    // What the engine still refuses (a singular matrix, …): stand it in, rerun.
                    let row = row.min(n - 1);
                    if bad[row] {
                        return Err(locate_error(e, &sources, &fields, start));
                    }
                    bad[row] = true;
                    for (input, buf) in inputs.iter().zip(&mut bufs) {
                        let w = input.source.width();
                        buf[row * w..(row + 1) * w]
                            .copy_from_slice(&stand_in_row(input.kind, w, ctx.order));
                    }
                }
            }
        }
        let invalid = bad.iter().filter(|b| **b).count();
        if invalid > 0 {
            if done.first_invalid.is_none() {
                let r = bad.iter().position(|b| *b).expect("one is bad");
                done.first_invalid = Some(inputs[0].source.at(start + r as u64, None));
            }
            done.invalid += invalid as u64;
            match ctx.on_invalid {
                OnInvalid::Nan => {
                    for (r, _) in bad.iter().enumerate().filter(|(_, b)| **b) {
                        out[r * out_width..(r + 1) * out_width].fill(f64::NAN);
                    }
                }
                _ => {
                    let kept: Vec<f64> = out
                        .chunks_exact(out_width)
                        .zip(&bad)
                        .filter(|(_, b)| !**b)
                        .flat_map(|(row, _)| row.iter().copied())
                        .collect();
                    out = kept;
                }
            }
        }
        sink.write(&out)?;
        done.rows += n as u64;
        let pos: u64 = inputs.iter().map(|i| i.source.position()).sum();
        progress.update(pos, done.rows);
    }
    progress.finish();
    if done.invalid > 0 {
        let what = match ctx.on_invalid {
            OnInvalid::Skip => "skipped (left out of the output)",
            _ => "written as NaN",
        };
        ctx.note(format!(
            "{} of {} rows were invalid (NaN, infinity, zero norm, not a rotation) and were {what}; the first: {}",
            done.invalid,
            done.rows,
            done.first_invalid.as_deref().unwrap_or("?")
        ));
    }
    Ok(done)
}
