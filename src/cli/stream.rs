//! Row-by-row streaming: the inputs read in lockstep chunk by chunk, invalid rows handled by
//! `--on-invalid`, library errors placed at their file, line and field.

use anyhow::{Result, bail};

use super::OnInvalid;
use super::context::{Context, Progress, check_interrupt};
use quatflux::QuatOrder;
use quatflux::io::{Place, Sink, Source};

/// Turns a library error into an error of the input its field names (the first input when it
/// names none), at its row: `start` is the file row of the chunk's first row.
pub fn locate_error(
    e: quatflux::Error,
    sources: &[Place],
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
    /// Rows of quaternions (a chain): finite (the engine checks the norms).
    Quats,
    /// Other values (vectors, angles, matrices): finite.
    Values,
}

/// The element type of a run's rows, `f32` or `f64`: what the checks of invalid rows need.
pub trait Real:
    quatflux::io::Element + std::ops::Mul<Output = Self> + std::ops::Add<Output = Self> + PartialOrd
{
    /// The smallest positive normal value.
    const MIN_POSITIVE: Self;
    /// 0 and 1.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Not a number.
    const NAN: Self;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;
}

macro_rules! real {
    ($($t:ty),*) => {$(
        impl Real for $t {
            const MIN_POSITIVE: $t = <$t>::MIN_POSITIVE;
            const ZERO: $t = 0.0;
            const ONE: $t = 1.0;
            const NAN: $t = <$t>::NAN;
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
        }
    )*};
}

real!(f32, f64);

/// Whether a row of this kind can enter the engine in its precision: finite, and for
/// quaternions a usable norm each.
pub fn row_ok<T: Real>(kind: RowKind, row: &[T]) -> bool {
    if !row.iter().all(|x| x.is_finite()) {
        return false;
    }
    let norm_ok = |q: &[T]| {
        let n2 = q.iter().fold(T::ZERO, |s, &x| s + x * x);
        n2.is_finite() && n2 >= T::MIN_POSITIVE
    };
    match kind {
        RowKind::Values => true,
        RowKind::Quat => norm_ok(row),
        RowKind::Quats => row.chunks_exact(4).all(norm_ok),
    }
}

/// A harmless row that stands in for an invalid one while the chunk runs, in `order`.
pub fn stand_in_row<T: Real>(kind: RowKind, width: usize, order: QuatOrder) -> Vec<T> {
    let (o, l) = (T::ZERO, T::ONE);
    match kind {
        RowKind::Quat => order.from_xyzw([o, o, o, l]).to_vec(),
        RowKind::Quats => (0..width / 4)
            .flat_map(|_| order.from_xyzw([o, o, o, l]))
            .collect(),
        RowKind::Values if width == 9 => vec![l, o, o, o, l, o, o, o, l],
        RowKind::Values if width == 4 => vec![l, o, o, o],
        RowKind::Values => vec![o; width],
    }
}

/// Quaternions in file order (`order`) turned into x, y, z, w in place.
pub fn quats_to_xyzw<T: Copy>(order: QuatOrder, values: &mut [T]) {
    if order == QuatOrder::Wxyz {
        values.chunks_exact_mut(4).for_each(|q| q.rotate_left(1));
    }
}

/// Quaternions x, y, z, w turned into file order (`order`) in place.
pub fn quats_from_xyzw<T: Copy>(order: QuatOrder, values: &mut [T]) {
    if order == QuatOrder::Wxyz {
        values.chunks_exact_mut(4).for_each(|q| q.rotate_right(1));
    }
}

/// `values` seen as rows of `R` (e.g. glam's `Quat` over `f32` values): the values themselves
/// when their address suits `R`, else a copy in `scratch`. No copy in practice: allocations are
/// 16-byte aligned.
pub fn rows_of<'a, T: bytemuck::Pod, R: bytemuck::Pod>(
    values: &'a [T],
    scratch: &'a mut Vec<R>,
) -> &'a [R] {
    let width = std::mem::size_of::<R>() / std::mem::size_of::<T>();
    assert_eq!(values.len() % width, 0, "rows_of: not whole rows");
    match bytemuck::try_cast_slice(values) {
        Ok(rows) => rows,
        Err(_) => {
            scratch.clear();
            scratch.extend(
                values
                    .chunks_exact(width)
                    .map(|c| bytemuck::pod_read_unaligned::<R>(bytemuck::cast_slice(c))),
            );
            scratch
        }
    }
}

/// `out` resized to `n` rows of `R` and filled by `f` (through `scratch` only when its address
/// does not suit `R`).
pub fn fill_rows<T: bytemuck::Pod, R: bytemuck::Pod, X>(
    out: &mut Vec<T>,
    n: usize,
    scratch: &mut Vec<R>,
    f: impl FnOnce(&mut [R]) -> quatflux::Result<X>,
) -> quatflux::Result<X> {
    let width = std::mem::size_of::<R>() / std::mem::size_of::<T>();
    out.resize(n * width, T::zeroed());
    match bytemuck::try_cast_slice_mut(&mut out[..]) {
        Ok(rows) => f(rows),
        Err(_) => {
            scratch.clear();
            scratch.resize(n, R::zeroed());
            let x = f(scratch)?;
            out.copy_from_slice(bytemuck::cast_slice(scratch));
            Ok(x)
        }
    }
}

/// The order of the quaternions of `source` as read: x, y, z, w when its header named the
/// columns (the source put them in that order), else the order of `--scalar-first`.
pub fn input_order(ctx: &Context, source: &Source) -> QuatOrder {
    if source.by_name() {
        QuatOrder::Xyzw
    } else {
        ctx.order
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
pub fn read_lockstep<T: Real>(
    rows: usize,
    inputs: &mut [Input],
    bufs: &mut [Vec<T>],
) -> Result<usize> {
    let mut n = None;
    for i in 0..inputs.len() {
        let got = inputs[i].source.read_as(rows, &mut bufs[i])?;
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

/// What a row-by-row run writes per row: its width, and whether it is quaternions (written in
/// the `--scalar-first` order).
#[derive(Clone, Copy)]
pub struct Output {
    pub width: usize,
    pub quats: bool,
}

/// Rows of quaternions.
pub const QUATS: Output = Output {
    width: 4,
    quats: true,
};

/// One chunk of every input, read ahead by the reading thread.
struct Chunk<T> {
    /// The file row of its first row.
    start: u64,
    rows: usize,
    bufs: Vec<Vec<T>>,
    /// Bytes of the inputs consumed once it was read (for progress).
    position: u64,
}

/// Streams row-by-row work in the run's element type `T`: each chunk of the inputs (read
/// straight into `T`, quaternions turned x, y, z, w) goes through `compute` (input buffers, row
/// count, output values, quaternions x, y, z, w) and into the sink. Reading, computing and
/// writing run on three threads with two buffer sets each, so the next chunk is read and the
/// previous one written while this one is computed; every buffer is reused. Invalid rows follow
/// `--on-invalid`: the first is an error naming its place, or each is skipped, or its output
/// row is NaN.
pub fn stream_rows<T: Real>(
    ctx: &Context,
    inputs: &mut [Input],
    sink: &mut Sink,
    output: Output,
    mut compute: impl FnMut(&[Vec<T>], usize, &mut Vec<T>) -> quatflux::Result<()>,
) -> Result<Done> {
    use std::sync::mpsc::{channel, sync_channel};
    check_lengths(inputs)?;
    let total: u64 = inputs.iter().map(|i| i.source.len()).sum();
    let progress = Progress::new(ctx, total);
    let places: Vec<Place> = inputs.iter().map(|i| i.source.place()).collect();
    // A CSV whose header named its columns holds quaternions x, y, z, w whatever the order of
    // `--scalar-first`, which orders the inputs read by position.
    let layout: Vec<(RowKind, usize, QuatOrder)> = inputs
        .iter()
        .map(|i| (i.kind, i.source.width(), input_order(ctx, &i.source)))
        .collect();
    let fields: Vec<&str> = inputs.iter().map(|i| i.field).collect();
    let out_width = output.width;
    let chunk_rows = ctx.chunk_rows;
    let mut done = Done {
        rows: 0,
        invalid: 0,
        first_invalid: None,
    };
    std::thread::scope(|scope| -> Result<()> {
        // Reading thread: fills the buffer sets handed back to it, in order, until the end.
        let (full_tx, full_rx) = sync_channel::<Result<Chunk<T>>>(1);
        let (empty_tx, empty_rx) = channel::<Vec<Vec<T>>>();
        for _ in 0..2 {
            empty_tx
                .send(vec![Vec::new(); inputs.len()])
                .expect("the receiver is here");
        }
        scope.spawn(move || {
            while let Ok(mut bufs) = empty_rx.recv() {
                let start = inputs[0].source.rows_read();
                let read = read_lockstep(chunk_rows, inputs, &mut bufs).map(|rows| Chunk {
                    start,
                    rows,
                    bufs,
                    position: inputs.iter().map(|i| i.source.position()).sum(),
                });
                let last = !matches!(read, Ok(Chunk { rows: 1.., .. }));
                if full_tx.send(read).is_err() || last {
                    return;
                }
            }
        });
        // Writing thread: writes the output buffers in order and hands them back.
        let (write_tx, write_rx) = sync_channel::<Vec<T>>(1);
        let (written_tx, written_rx) = channel::<Vec<T>>();
        let writer = scope.spawn(move || -> Result<()> {
            for out in write_rx {
                sink.write_as(&out)?;
                let _ = written_tx.send(out);
            }
            Ok(())
        });
        let mut spare_outs = vec![Vec::new(), Vec::new()];
        let mut bad: Vec<bool> = Vec::new();
        loop {
            check_interrupt()?;
            let Ok(chunk) = full_rx.recv() else {
                break;
            };
            let Chunk {
                start,
                rows: n,
                mut bufs,
                position,
            } = chunk?;
            if n == 0 {
                break;
            }
            bad.clear();
            bad.resize(n, false);
            if ctx.on_invalid != OnInvalid::Error {
                for (&(kind, w, order), buf) in layout.iter().zip(&mut bufs) {
                    let stand_in = stand_in_row(kind, w, order);
                    for (r, row) in buf.chunks_exact_mut(w).enumerate() {
                        if !row_ok(kind, row) {
                            bad[r] = true;
                            row.copy_from_slice(&stand_in);
                        }
                    }
                }
            }
            for (&(kind, _, order), buf) in layout.iter().zip(&mut bufs) {
                if matches!(kind, RowKind::Quat | RowKind::Quats) {
                    quats_to_xyzw(order, buf);
                }
            }
            let mut out = match spare_outs.pop() {
                Some(out) => out,
                None => match written_rx.recv() {
                    Ok(out) => out,
                    Err(_) => break, // the writer failed: its error is reported below
                },
            };
            loop {
                out.clear();
                match compute(&bufs, n, &mut out) {
                    Ok(()) => break,
                    Err(e) => {
                        let (Some(row), OnInvalid::Skip | OnInvalid::Nan) =
                            (e.row(), ctx.on_invalid)
                        else {
                            return Err(locate_error(e, &places, &fields, start));
                        };
                        // What the engine still refuses (a singular matrix, …): stand it in, rerun.
                        let row = row.min(n - 1);
                        if bad[row] {
                            return Err(locate_error(e, &places, &fields, start));
                        }
                        bad[row] = true;
                        for (&(kind, w, _), buf) in layout.iter().zip(&mut bufs) {
                            buf[row * w..(row + 1) * w].copy_from_slice(&stand_in_row(
                                kind,
                                w,
                                QuatOrder::Xyzw,
                            ));
                        }
                    }
                }
            }
            // The input buffers go back to be refilled while this chunk is written.
            let _ = empty_tx.send(bufs);
            if output.quats {
                quats_from_xyzw(ctx.order, &mut out);
            }
            let invalid = bad.iter().filter(|b| **b).count();
            if invalid > 0 {
                if done.first_invalid.is_none() {
                    let r = bad.iter().position(|b| *b).expect("one is bad");
                    done.first_invalid = Some(places[0].at(start + r as u64, None));
                }
                done.invalid += invalid as u64;
                match ctx.on_invalid {
                    OnInvalid::Nan => {
                        for (r, _) in bad.iter().enumerate().filter(|(_, b)| **b) {
                            out[r * out_width..(r + 1) * out_width].fill(T::NAN);
                        }
                    }
                    _ => {
                        let mut kept = 0;
                        for (r, _) in bad.iter().enumerate().filter(|(_, b)| !**b) {
                            out.copy_within(r * out_width..(r + 1) * out_width, kept * out_width);
                            kept += 1;
                        }
                        out.truncate(kept * out_width);
                    }
                }
            }
            if write_tx.send(out).is_err() {
                break; // the writer failed: its error is reported below
            }
            done.rows += n as u64;
            progress.update(position, done.rows);
        }
        drop(write_tx);
        writer
            .join()
            .map_err(|_| anyhow::anyhow!("the writing thread panicked"))?
    })?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_of_and_fill_rows_give_the_same_rows_from_a_misaligned_buffer() {
        // Values one f32 into an allocation: never 16-byte aligned, so glam's Quat view is copied.
        let values: Vec<f32> = (0..33).map(|i| i as f32).collect();
        let (aligned, shifted) = (&values[..32], &values[1..33]);
        let mut scratch = Vec::new();
        let direct: Vec<glam::Quat> = rows_of::<f32, glam::Quat>(aligned, &mut scratch).to_vec();
        assert_eq!(direct[1], glam::Quat::from_xyzw(4.0, 5.0, 6.0, 7.0));
        let copied: Vec<glam::Quat> = rows_of::<f32, glam::Quat>(shifted, &mut scratch).to_vec();
        assert_eq!(copied.len(), 8);
        assert_eq!(copied[1], glam::Quat::from_xyzw(5.0, 6.0, 7.0, 8.0));
        // fill_rows writes what the closure wrote, through the scratch when it must.
        let mut out: Vec<f32> = Vec::with_capacity(40);
        let mut rows: Vec<glam::Quat> = Vec::new();
        let n = fill_rows(&mut out, 3, &mut rows, |r: &mut [glam::Quat]| {
            for (i, q) in r.iter_mut().enumerate() {
                *q = glam::Quat::from_xyzw(i as f32, 0.5, -1.0, 2.0);
            }
            Ok(r.len())
        })
        .unwrap();
        assert_eq!(n, 3);
        assert_eq!(&out[8..12], &[2.0, 0.5, -1.0, 2.0]);
    }

    #[test]
    #[should_panic(expected = "not whole rows")]
    fn rows_of_refuses_a_partial_row() {
        let values = [0.0f32; 7];
        let _ = rows_of::<f32, glam::Quat>(&values, &mut Vec::new());
    }

    #[test]
    fn a_chain_row_with_a_zero_quaternion_is_invalid() {
        let row = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0f32];
        assert!(!row_ok(RowKind::Quats, &row));
        assert!(row_ok(RowKind::Values, &row));
        assert!(row_ok(RowKind::Quats, &row[..4]));
    }
}
