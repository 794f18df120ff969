//! Parquet and Arrow tables through the command, from files that pandas and pyarrow wrote
//! (tests/data/columnar, made by tests/data/make_columnar_fixtures.py): columns by name, the
//! codecs pandas, polars and Spark write, datasets, pipes, timestamps, and the refusals.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Stdio;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type};
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::timestamps::{check_jitter_track, jitter_log, jitter_track};
use crate::{bin, csv, dir, err, ok, only, p, run_cpu};

fn columnar(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/columnar")
        .join(name)
}

/// A Parquet file read with the parquet crate alone: column names and types, rows, and the
/// codec of its first column chunk.
fn parquet_table(path: &Path) -> (Vec<(String, DataType)>, Vec<Vec<f64>>, String) {
    let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let codec = builder
        .metadata()
        .row_groups()
        .first()
        .map(|g| g.column(0).compression().to_string())
        .unwrap_or_default();
    let fields = builder
        .schema()
        .fields()
        .iter()
        .map(|f| (f.name().clone(), f.data_type().clone()))
        .collect();
    let mut rows = Vec::new();
    for batch in builder.build().unwrap() {
        let batch = batch.unwrap();
        for r in 0..batch.num_rows() {
            rows.push(
                batch
                    .columns()
                    .iter()
                    .map(|c| match c.data_type() {
                        DataType::Float32 => c.as_primitive::<Float32Type>().value(r) as f64,
                        DataType::Float64 => c.as_primitive::<Float64Type>().value(r),
                        other => panic!("an output column of {other}"),
                    })
                    .collect(),
            );
        }
    }
    (fields, rows, codec)
}

/// The rotations of the fixtures: 90° about z of (1, 0, 0), the identity of (0, 1, 0), 180° about
/// x of (0, 1, 2).
const ROTATED: [[f64; 3]; 3] = [[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, -2.0]];

fn near(rows: &[Vec<f64>], want: &[[f64; 3]], tol: f64) {
    assert_eq!(rows.len(), want.len(), "{rows:?}");
    for (g, w) in rows.iter().zip(want) {
        for (a, b) in g.iter().zip(w) {
            assert!((a - b).abs() <= tol, "{rows:?} vs {want:?}");
        }
    }
}

#[test]
fn pandas_parquet_and_feather_are_read_by_name_in_every_codec() {
    let d = dir("columnar-read");
    // w,x,y,z in the header (the order is the header's), pandas' index and a text column.
    let quats = columnar("quats_wxyz.parquet");
    for vectors in [
        "vectors_zstd.parquet",
        "vectors_gzip.parquet",
        "vectors.arrows",
        "dataset",
    ] {
        let out = d.join("out.csv");
        ok(&run_cpu(&[
            "rotate",
            "--quats",
            p(&quats),
            "--vectors",
            p(&columnar(vectors)),
            "--out",
            p(&out),
        ]));
        near(&csv(&out), &ROTATED, 1e-15);
    }
    // Feather as pandas writes it (lz4) and float32 Parquet (row groups of 2 rows).
    for quats in ["quats_wxyz.feather", "quats_f32.parquet"] {
        let out = d.join("out.csv");
        ok(&run_cpu(&[
            "rotate",
            "--quats",
            p(&columnar(quats)),
            "--vectors",
            p(&columnar("vectors_zstd.parquet")),
            "--out",
            p(&out),
        ]));
        near(&csv(&out), &ROTATED, 1e-7);
    }
}

#[test]
fn parquet_and_arrow_outputs_have_named_columns_of_the_inputs_precision() {
    let d = dir("columnar-write");
    let vectors = columnar("vectors_zstd.parquet");
    let q32 = columnar("quats_f32.parquet");
    // float32 inputs: the f32 engine, float32 columns; snappy unless asked.
    for (codec, want) in [
        (None, "SNAPPY"),
        (Some("zstd"), "ZSTD"),
        (Some("none"), "UNCOMPRESSED"),
    ] {
        let out = d.join("rotated.parquet");
        let mut args = vec![
            "rotate",
            "--quats",
            p(&q32),
            "--vectors",
            p(&vectors),
            "--out",
            p(&out),
        ];
        if let Some(c) = codec {
            args.extend(["--compression", c]);
        }
        ok(&run_cpu(&args));
        let (fields, rows, got) = parquet_table(&out);
        assert!(got.starts_with(want), "{got} for {codec:?}");
        let names: Vec<&str> = fields.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["x", "y", "z"]);
        // Mixed inputs (f32 quaternions, f64 vectors) run in f64.
        assert!(
            fields.iter().all(|(_, t)| *t == DataType::Float64),
            "{fields:?}"
        );
        near(&rows, &ROTATED, 1e-7);
    }
    // Matrices: m00…m22, f32 kept.
    let out = d.join("m.parquet");
    ok(&run_cpu(&[
        "convert",
        "--input",
        p(&columnar("quats_f32.parquet")),
        "--from",
        "quat",
        "--to",
        "matrix",
        "--out",
        p(&out),
    ]));
    let (fields, rows, _) = parquet_table(&out);
    let names: Vec<String> = fields.iter().map(|(n, _)| n.clone()).collect();
    let want: Vec<String> = (0..9).map(|i| format!("m{}{}", i / 3, i % 3)).collect();
    assert_eq!(names, want);
    assert!(
        fields.iter().all(|(_, t)| *t == DataType::Float32),
        "{fields:?}"
    );
    // 90° about z: [[0, -1, 0], [1, 0, 0], [0, 0, 1]].
    let m = &rows[0];
    for (got, want) in m.iter().zip([0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]) {
        assert!((got - want).abs() < 1e-6, "{m:?}");
    }
    // Arrow IPC file, read back through the command.
    let arrow = d.join("rotated.arrow");
    ok(&run_cpu(&[
        "rotate",
        "--quats",
        p(&columnar("quats_wxyz.parquet")),
        "--vectors",
        p(&vectors),
        "--out",
        p(&arrow),
        "--compression",
        "zstd",
    ]));
    assert_eq!(&std::fs::read(&arrow).unwrap()[..6], b"ARROW1");
    let back = d.join("back.csv");
    ok(&run_cpu(&[
        "rotate",
        "--quats",
        p(&columnar("quats_wxyz.parquet")),
        "--vectors",
        p(&arrow),
        "--out",
        p(&back),
        "--inverse",
    ]));
    near(
        &csv(&back),
        &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 2.0]],
        1e-15,
    );
    // Snappy is not an Arrow codec.
    let e = err(&run_cpu(&[
        "rotate",
        "--quats",
        p(&columnar("quats_wxyz.parquet")),
        "--vectors",
        p(&vectors),
        "--out",
        p(&d.join("x.arrow")),
        "--compression",
        "snappy",
    ]));
    assert!(e.contains("no snappy"), "{e}");
    assert!(!d.join("x.arrow").exists());
}

#[test]
fn arrow_streams_go_through_pipes_and_parquet_comes_out_of_one() {
    // An Arrow stream (and an Arrow file's bytes) on standard input; Parquet to standard output.
    let (quats, vectors) = (
        columnar("quats_wxyz.parquet"),
        columnar("vectors_zstd.parquet"),
    );
    for (file, format) in [
        ("vectors.arrows", "arrows"),
        ("quats_wxyz.feather", "arrow"),
    ] {
        let expect_quats = file.ends_with("feather");
        let mut child = bin()
            .args(if expect_quats {
                vec!["rotate", "--quats", "-", "--vectors", p(&vectors)]
            } else {
                vec!["rotate", "--quats", p(&quats), "--vectors", "-"]
            })
            .args([
                "--format-in",
                format,
                "--out",
                "-",
                "--format-out",
                "parquet",
            ])
            .args(["--backend", "cpu"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let bytes = std::fs::read(columnar(file)).unwrap();
        let mut stdin = child.stdin.take().unwrap();
        let writer = std::thread::spawn(move || stdin.write_all(&bytes));
        let o = child.wait_with_output().unwrap();
        writer.join().unwrap().unwrap();
        ok(&o);
        let d = dir(&format!("columnar-pipe-{format}"));
        let out = d.join("out.parquet");
        std::fs::write(&out, &o.stdout).unwrap();
        let (_, rows, _) = parquet_table(&out);
        near(&rows, &ROTATED, 1e-15);
    }
    // Parquet cannot come from a pipe: its schema is at its end.
    let o = bin()
        .args(["rotate", "--quats", "-", "--format-in", "parquet"])
        .args(["--vectors", p(&columnar("vectors_zstd.parquet"))])
        .args(["--out", "-", "--format-out", "csv", "--backend", "cpu"])
        .stdin(File::open(columnar("quats_wxyz.parquet")).unwrap())
        .output()
        .unwrap();
    let e = err(&o);
    assert!(e.contains("cannot be read from a stream"), "{e}");
}

#[test]
fn tables_that_cannot_be_read_unambiguously_are_refused() {
    let d = dir("columnar-refused");
    let out = d.join("out.csv");
    let quats = columnar("quats_wxyz.parquet");
    let vectors = columnar("vectors_zstd.parquet");
    let null = columnar("vectors_null.parquet");
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        // A null value: the row (and its index, as pandas counts) and the column.
        (
            vec!["--quats", p(&quats), "--vectors", p(&null)],
            &[
                "vectors_null.parquet",
                "data row 2 (index 1), column y",
                "null",
            ],
        ),
        // A text column where numbers are needed.
        (
            vec![
                "--quats",
                p(&quats),
                "--vectors",
                p(&vectors),
                "--columns",
                "quats.qw=label",
            ],
            &["column label holds text", "not numbers"],
        ),
        // Quaternions without their names: refused, naming what is expected and found.
        (
            vec!["--quats", p(&vectors), "--vectors", p(&vectors)],
            &["qx,qy,qz,qw", "x,y,z"],
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["rotate"];
        all.extend(args);
        all.extend(["--out", p(&out)]);
        let e = err(&run_cpu(&all));
        for w in want {
            assert!(e.contains(w), "no {w:?} in {e}");
        }
        only(&d, &[]);
    }
    // A dataset whose files disagree, and a partitioned one.
    let set = d.join("set");
    std::fs::create_dir(&set).unwrap();
    std::fs::copy(columnar("vectors_zstd.parquet"), set.join("a.parquet")).unwrap();
    std::fs::copy(columnar("quats_f32.parquet"), set.join("b.parquet")).unwrap();
    let e = err(&run_cpu(&[
        "rotate",
        "--quats",
        p(&quats),
        "--vectors",
        p(&set),
        "--out",
        p(&out),
    ]));
    assert!(
        e.contains("b.parquet") && e.contains("every file of a dataset"),
        "{e}"
    );
    std::fs::remove_file(set.join("b.parquet")).unwrap();
    std::fs::create_dir(set.join("day=1")).unwrap();
    let e = err(&run_cpu(&[
        "rotate",
        "--quats",
        p(&quats),
        "--vectors",
        p(&set),
        "--out",
        p(&out),
    ]));
    assert!(e.contains("partitioned"), "{e}");
    assert!(!out.exists());
}

#[test]
fn a_jittered_parquet_log_with_nanosecond_timestamps_gives_the_per_sample_track() {
    let d = dir("columnar-jitter");
    let n = 2000;
    let (_, t, _) = jitter_log(n);
    let want = jitter_track(&t);
    // timestamp[ns] carries its unit; plain int64 needs --time-unit ns. Both are epoch
    // nanoseconds, read exactly as integers. The files are copied so that the outputs go beside.
    for (name, extra) in [
        ("jitter_log.parquet", &[][..]),
        ("jitter_log_int.parquet", &["--time-unit", "ns"][..]),
    ] {
        let input = d.join(name);
        std::fs::copy(columnar(name), &input).unwrap();
        check_jitter_track(&input, extra, &t, &want, name);
    }
    // The same track on the GPU engine (each sample's step travels with it there too).
    let input = d.join("jitter_log.parquet");
    check_jitter_track(&input, &["--backend", "gpu"], &t, &want, "parquet-gpu");
    // A timestamp column's own unit is not contradicted.
    let input = d.join("jitter_log.parquet");
    let e = err(&run_cpu(&[
        "imu",
        "--input",
        p(&input),
        "--out",
        p(&d.join("x.csv")),
        "--time-unit",
        "ms",
    ]));
    assert!(e.contains("drop --time-unit"), "{e}");
}

#[test]
fn an_arrow_log_on_standard_input_gives_the_parquet_files_track_exactly() {
    let d = dir("columnar-stdin-log");
    let args = |input: &str, out: &Path| -> Vec<String> {
        [
            "imu",
            "--input",
            input,
            "--out",
            p(out),
            "--gyro-unit",
            "deg/s",
            "--accel-unit",
            "g",
            "--precision",
            "f64",
            "--backend",
            "cpu",
        ]
        .map(String::from)
        .to_vec()
    };
    let from_file = d.join("file.csv");
    let o = bin()
        .args(args(p(&columnar("jitter_log.parquet")), &from_file))
        .output()
        .unwrap();
    ok(&o);
    // The Arrow stream on standard input: spooled, its timestamp[ns] column read again exactly.
    let from_pipe = d.join("pipe.csv");
    let o = bin()
        .args(args("-", &from_pipe))
        .args(["--format-in", "arrows"])
        .stdin(File::open(columnar("jitter_log.arrows")).unwrap())
        .output()
        .unwrap();
    ok(&o);
    let (a, b) = (
        std::fs::read_to_string(&from_file).unwrap(),
        std::fs::read_to_string(&from_pipe).unwrap(),
    );
    assert_eq!(a.lines().count(), 2001);
    assert!(
        a == b,
        "the piped Arrow log's track differs from the Parquet file's"
    );
}
