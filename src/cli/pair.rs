//! Inputs of the broadcasting commands: each opened, and found to hold one row or many; one row
//! is read up front and stands for every row of the others, the rest stream in lockstep.

use std::path::Path;

use anyhow::Result;

use super::context::Context;
use super::stream::{Input, RowKind};
use quatflux::io::{Expect, Source};

/// One input of a broadcasting command: its file, and its one row when it holds exactly one
/// (x, y, z, w for a quaternion).
pub struct Opened {
    pub source: Source,
    pub one: Option<Vec<f64>>,
    pub kind: RowKind,
    pub field: &'static str,
}

/// Opens input `field` at `path`, looking whether it holds one row (from its header's row count,
/// else by reading up to two rows; then opened again, as `rotate` does, so that a pipe is never
/// read twice). A bad one row is an error naming its file.
pub fn open_maybe_one(
    ctx: &Context,
    path: &Path,
    expect: &Expect,
    kind: RowKind,
    field: &'static str,
    columns: &[(String, String)],
) -> Result<Opened> {
    let mut single = expect.clone();
    single.single = true;
    let mut source = ctx.open_input(path, &single, field, columns)?;
    let mut first = Vec::new();
    let is_one = match source.rows() {
        Some(n) => n == 1,
        None => source.read(2, &mut first)? == 1,
    };
    if !is_one {
        let source = match source.rows() {
            Some(_) => source,
            None => ctx.open_input(path, expect, field, columns)?,
        };
        return Ok(Opened {
            source,
            one: None,
            kind,
            field,
        });
    }
    if first.is_empty() {
        source.read(1, &mut first)?;
    }
    let row = if kind == RowKind::Quat {
        let q = ctx.quat_xyzw(&source, &first);
        let n2: f64 = q.iter().map(|x| x * x).sum();
        if !(q.iter().all(|x| x.is_finite()) && n2 > 0.0 && n2.is_finite()) {
            return Err(source
                .error_at(0, None, "quaternion is not finite or has zero norm")
                .into());
        }
        q.to_vec()
    } else {
        if !first.iter().all(|x| x.is_finite()) {
            return Err(source.error_at(0, None, "value is not finite").into());
        }
        first
    };
    Ok(Opened {
        source,
        one: Some(row),
        kind,
        field,
    })
}

/// Opens input `field`, to stream whatever its row count (the other input of a pair whose first
/// is one row).
pub fn open_streamed(
    ctx: &Context,
    path: &Path,
    expect: &Expect,
    kind: RowKind,
    field: &'static str,
    columns: &[(String, String)],
) -> Result<Opened> {
    Ok(Opened {
        source: ctx.open_input(path, expect, field, columns)?,
        one: None,
        kind,
        field,
    })
}

/// The inputs that stream (those that are not one row), in order.
pub fn streamed(opened: Vec<Opened>) -> (Vec<Input>, Vec<Option<Vec<f64>>>) {
    let mut inputs = Vec::new();
    let mut ones = Vec::new();
    for o in opened {
        if o.one.is_none() {
            inputs.push(Input {
                source: o.source,
                kind: o.kind,
                field: o.field,
            });
        }
        ones.push(o.one);
    }
    (inputs, ones)
}

/// Opens two inputs of which either may be one row standing for every row of the other (the
/// first is looked at first; when it is one row the second streams whatever its length).
#[allow(clippy::too_many_arguments)]
pub fn open_pair(
    ctx: &Context,
    a: (&Path, &Expect, RowKind, &'static str),
    b: (&Path, &Expect, RowKind, &'static str),
    columns: &[(String, String)],
) -> Result<[Opened; 2]> {
    let first = open_maybe_one(ctx, a.0, a.1, a.2, a.3, columns)?;
    let second = if first.one.is_some() {
        open_streamed(ctx, b.0, b.1, b.2, b.3, columns)?
    } else {
        open_maybe_one(ctx, b.0, b.1, b.2, b.3, columns)?
    };
    Ok([first, second])
}

/// A quaternion of the precision `$m` from a row read as x, y, z, w.
macro_rules! quat_of {
    ($m:ident, $row:expr) => {{
        let r = $row;
        $m::Quat::from_xyzw(
            r[0] as $m::Real,
            r[1] as $m::Real,
            r[2] as $m::Real,
            r[3] as $m::Real,
        )
    }};
}

/// A vector of the precision `$m` from a row.
macro_rules! vec3_of {
    ($m:ident, $row:expr) => {{
        let r = $row;
        $m::Vec3::new(r[0] as $m::Real, r[1] as $m::Real, r[2] as $m::Real)
    }};
}

/// The rows of the next input of a chunk: its one row (`Some`), or the next streamed buffer
/// (`$k` counts the buffers taken).
macro_rules! rows_or_one {
    ($one:expr, $bufs:expr, $k:ident, $scratch:expr) => {
        match $one {
            Some(x) => &x[..],
            None => {
                $k += 1;
                rows_of(&$bufs[$k - 1], $scratch)
            }
        }
    };
}

pub(crate) use {quat_of, rows_or_one, vec3_of};
