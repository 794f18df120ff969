//! Where the IMU inputs are: one CSV log with named columns, or one file per sensor.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

use super::{ImuArgs, OrientationArg};
use crate::cli::context::{Context, check_columns};
use crate::cli::stream::{Input, RowKind};
use quatflux::io::{self, Expect, Source};

/// Where each sensor's columns are in the inputs: (input index, first column or column list).
pub struct ImuLayout {
    pub time: Option<(usize, usize)>,
    pub gyro: Option<(usize, [usize; 3])>,
    pub accel: (usize, [usize; 3]),
    pub mag: Option<(usize, [usize; 3])>,
    pub quats: Option<(usize, [usize; 4])>,
    /// The file the `t` column is read again from (its integer stamps, exactly; standard input
    /// spooled), and its file column.
    pub reread: Option<(PathBuf, usize)>,
}

/// Opens the IMU inputs: one CSV log with named columns, or one file per sensor.
pub fn imu_inputs(ctx: &Context, args: &ImuArgs) -> Result<(Vec<Input>, ImuLayout)> {
    let given = args.orientation == OrientationArg::Given;
    if let Some(path) = &args.input {
        // A log's columns are found by name: a format without names cannot hold one.
        let named = [
            io::Format::Csv,
            io::Format::Parquet,
            io::Format::Arrow,
            io::Format::ArrowStream,
        ];
        if !named.contains(&ctx.input_format(path)?) {
            let name = match io::is_stdio(path) {
                true => "standard input".into(),
                false => path.display().to_string(),
            };
            bail!(
                "{name}: an IMU log is a table naming its columns (CSV with a header, Parquet or Arrow); for NPY or raw data give --gyro, --accel (and --mag, --quats) as separate files"
            );
        }
        let expect = Expect {
            what: "IMU log columns".into(),
            dims: vec![None],
            single: false,
            columns: Vec::new(),
            exact_case: false,
        };
        let (log, again) = ctx.open_input_twice(path, &expect, "", &[])?;
        let log_names: Vec<&[&str]> = vec![
            &["t"],
            &["gx"],
            &["gy"],
            &["gz"],
            &["ax"],
            &["ay"],
            &["az"],
            &["mx"],
            &["my"],
            &["mz"],
            &["qx"],
            &["qy"],
            &["qz"],
            &["qw"],
        ];
        check_columns(
            &args.columns,
            &[("input", &Expect::named("IMU log", &log_names))],
        )?;
        let find = |name: &str| {
            // The last pair naming it wins, as when the same option is given twice.
            let header = args
                .columns
                .iter()
                .rev()
                .find(|(n, _)| {
                    let n = n.strip_prefix("input.").unwrap_or(n);
                    n.eq_ignore_ascii_case(name)
                })
                .map_or(name, |(_, h)| h.as_str());
            // An exact name first, then one differing in case only.
            let names = log.header();
            names
                .iter()
                .position(|h| h == header)
                .or_else(|| names.iter().position(|h| h.eq_ignore_ascii_case(header)))
        };
        let need = |names: &[&str]| -> Result<Vec<usize>> {
            names
                .iter()
                .map(|name| {
                    find(name).ok_or_else(|| {
                        anyhow::anyhow!(
                            "{}: no column {name:?} (header: {}); --columns maps another name, e.g. --columns {name}=MyName",
                            log.path().display(),
                            log.header().join(",")
                        )
                    })
                })
                .collect()
        };
        let three = |v: Vec<usize>| [v[0], v[1], v[2]];
        let accel = (0, three(need(&["ax", "ay", "az"])?));
        let gyro = if given {
            None
        } else {
            Some((0, three(need(&["gx", "gy", "gz"])?)))
        };
        let mag = match ["mx", "my", "mz"].map(find) {
            [Some(x), Some(y), Some(z)] => Some((0, [x, y, z])),
            [None, None, None] => None,
            _ => bail!(
                "{}: a magnetometer needs all of mx, my, mz",
                log.path().display()
            ),
        };
        let quats = if given {
            let c = need(&["qx", "qy", "qz", "qw"]).map_err(|e| {
                anyhow::anyhow!("--orientation given needs qx,qy,qz,qw columns: {e}")
            })?;
            Some((0, [c[0], c[1], c[2], c[3]]))
        } else {
            None
        };
        let time = find("t").map(|c| (0, c));
        let layout = ImuLayout {
            time,
            gyro,
            accel,
            mag,
            quats,
            reread: again.zip(time.map(|(_, c)| c)),
        };
        return Ok((
            vec![Input {
                source: log,
                kind: RowKind::Values,
                field: "log",
            }],
            layout,
        ));
    }
    let Some(accel_path) = &args.accel else {
        bail!("give --input LOG.csv, or --accel (with --gyro, or --quats and --orientation given)");
    };
    let accel = Expect::vectors("accelerometer rows", "a");
    let gyro = Expect::vectors("gyroscope rows", "g");
    let mag = Expect::vectors("magnetometer rows", "m");
    let quats = crate::cli::context::quats_expect();
    let times = times_expect();
    check_columns(
        &args.columns,
        &[
            ("accel", &accel),
            ("gyro", &gyro),
            ("mag", &mag),
            ("quats", &quats),
            ("times", &times),
        ],
    )?;
    let mut inputs = vec![Input {
        source: ctx.open_input(accel_path, &accel, "accel", &args.columns)?,
        kind: RowKind::Values,
        field: "accel",
    }];
    let add = |inputs: &mut Vec<Input>,
               path: &Path,
               expect: &Expect,
               option: &str,
               field|
     -> Result<usize> {
        inputs.push(Input {
            source: ctx.open_input(path, expect, option, &args.columns)?,
            kind: RowKind::Values,
            field,
        });
        Ok(inputs.len() - 1)
    };
    let gyro = if given {
        None
    } else {
        let Some(path) = &args.gyro else {
            bail!("--orientation gyro needs --gyro (or --input)")
        };
        Some((add(&mut inputs, path, &gyro, "gyro", "gyro")?, [0, 1, 2]))
    };
    let mag = match &args.mag {
        Some(path) => Some((add(&mut inputs, path, &mag, "mag", "mag")?, [0, 1, 2])),
        None => None,
    };
    let quats = if given {
        let Some(path) = &args.quats else {
            bail!("--orientation given needs --quats (or qx,qy,qz,qw columns in --input)")
        };
        let i = add(&mut inputs, path, &quats, "quats", "orientation")?;
        let order = crate::cli::stream::input_order(ctx, &inputs[i].source);
        let c: [usize; 4] = order.to_xyzw([0, 1, 2, 3]);
        Some((i, c))
    } else {
        None
    };
    let (time, reread) = match &args.times {
        Some(path) => {
            let (source, again) = ctx.open_input_twice(path, &times, "times", &args.columns)?;
            let column = times_column(&source);
            inputs.push(Input {
                source,
                kind: RowKind::Values,
                field: "t",
            });
            (Some((inputs.len() - 1, 0)), again.map(|f| (f, column)))
        }
        None => (None, None),
    };
    let layout = ImuLayout {
        time,
        gyro,
        accel: (0, [0, 1, 2]),
        mag,
        quats,
        reread,
    };
    Ok((inputs, layout))
}

/// A timestamps file (`--times`): one `t` column (also named `time` or `timestamp`); an NPY
/// array of shape (N,) or (N, 1), of floats or integers.
pub fn times_expect() -> Expect {
    Expect::named("timestamps", &[&["t", "time", "timestamp"]])
}

/// The file column of a timestamps file's `t` (the column its header named, or the first read
/// by position), for reading integer stamps exactly.
pub fn times_column(source: &Source) -> usize {
    source.file_columns().map_or(0, |c| c[0])
}
