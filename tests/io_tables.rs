//! The library's Parquet and Arrow readers and writers (`io::Source`, `io::Sink`) on files that
//! pandas and pyarrow wrote (tests/data/columnar): what a table says of itself, exact integer
//! timestamps, and outputs read back by the parquet crate alone.

use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::cast::AsArray;
use arrow_array::types::Float32Type;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use quatflux::io::{Codec, CsvOptions, Dtype, Expect, Format, Sink, Source};

fn columnar(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/columnar")
        .join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quatflux-io-tables-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn a_table_says_its_columns_precision_rows_and_units() {
    let quats = Source::open(
        &columnar("quats_wxyz.parquet"),
        &Expect::quaternions(),
        None,
    )
    .unwrap();
    assert_eq!(quats.format(), Format::Parquet);
    // The header's names, in the expected order (x, y, z, w), from a file stored w, x, y, z.
    assert_eq!(quats.header(), ["x", "y", "z", "w"]);
    assert!(quats.by_name());
    assert_eq!(quats.file_columns(), Some(&[1, 2, 3, 0][..]));
    assert_eq!(quats.rows(), Some(3));
    assert_eq!(quats.dtype(), Some(Dtype::F64));
    let f32s = Source::open(&columnar("quats_f32.parquet"), &Expect::quaternions(), None).unwrap();
    assert_eq!(f32s.dtype(), Some(Dtype::F32));
    let mut q = Vec::<f32>::new();
    let mut f32s = f32s;
    // Row groups of 2 rows: a read of 3 spans two.
    assert_eq!(f32s.read_as(3, &mut q).unwrap(), 3);
    assert_eq!(q[..4], [0.0, 0.0, 0.5f32.sqrt(), 0.5f32.sqrt()]);
    assert_eq!(q[8..], [1.0, 0.0, 0.0, 0.0]);
    assert_eq!(f32s.read_as(3, &mut q).unwrap(), 0);
    // A dataset's rows are the sum of its files'.
    let set = Source::open(&columnar("dataset"), &Expect::vectors("vectors", ""), None).unwrap();
    assert_eq!(set.rows(), Some(3));
}

#[test]
fn epoch_nanosecond_timestamps_are_read_exactly_with_their_unit() {
    let times = Expect::named("timestamps", &[&["t"]]);
    let path = columnar("jitter_log.parquet");
    let mut t = Source::open(&path, &times, None).unwrap();
    assert_eq!(t.column_unit(0), Some(1e-9));
    assert!(t.is_integer(0));
    let mut stamps = Vec::new();
    let mut all = Vec::new();
    // Chunks across the file's row groups of 700 rows.
    while t.read_integers(333, &mut stamps).unwrap() > 0 {
        all.extend_from_slice(&stamps);
    }
    assert_eq!(all.len(), 2000);
    // The stamps as the fixture script computes them, integer arithmetic only.
    let mut want = 1_700_000_000_000_000_000i64;
    for (k, &got) in all.iter().enumerate() {
        if k > 0 {
            let jitter = ((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0;
            want += (10_000_000.0 * (1.0 + 0.2 * jitter)).round() as i64;
        }
        assert_eq!(got, want, "row {k}");
    }
    // Floats are not integers.
    let mut gx = Source::open(&path, &Expect::named("gyro x", &[&["gx"]]), None).unwrap();
    assert!(!gx.is_integer(0) && gx.column_unit(0).is_none());
    let e = gx.read_integers(10, &mut stamps).unwrap_err();
    assert!(e.msg.contains("integers"), "{e}");
}

#[test]
fn outputs_are_named_float_columns_read_back_by_the_parquet_crate() {
    let header: Vec<String> = ["qx", "qy", "qz", "qw"].map(String::from).to_vec();
    let values: Vec<f64> = (0..4000).map(|i| i as f64 * 0.25).collect();
    for (dtype, codec) in [(Dtype::F32, Codec::Zstd), (Dtype::F64, Codec::Lz4)] {
        let path = tmp(&format!("out-{dtype:?}.parquet"));
        let mut sink = Sink::create(&path, &header, &[4], dtype).unwrap();
        sink.set_codec(codec).unwrap();
        sink.write(&values[..2000]).unwrap();
        // The codec is fixed once rows are written.
        assert!(sink.set_codec(Codec::None).is_err());
        sink.write(&values[2000..]).unwrap();
        // Nothing in place before the end.
        assert!(!path.exists());
        assert_eq!(sink.finish().unwrap(), 1000);
        let reader = ParquetRecordBatchReaderBuilder::try_new(File::open(&path).unwrap()).unwrap();
        let names: Vec<&str> = reader
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().as_str())
            .collect();
        assert_eq!(names, ["qx", "qy", "qz", "qw"]);
        let mut got = Vec::new();
        for batch in reader.build().unwrap() {
            let batch = batch.unwrap();
            for r in 0..batch.num_rows() {
                for c in batch.columns() {
                    got.push(match dtype {
                        Dtype::F32 => c.as_primitive::<Float32Type>().value(r) as f64,
                        Dtype::F64 => c.as_primitive::<arrow_array::types::Float64Type>().value(r),
                    });
                }
            }
        }
        assert_eq!(got, values);
    }
    // An empty table still has its schema; the library reads it as zero rows.
    let path = tmp("empty.arrow");
    Sink::create(&path, &header, &[4], Dtype::F64)
        .unwrap()
        .finish()
        .unwrap();
    let mut back =
        Source::open_with(&path, &Expect::quaternions(), None, &CsvOptions::default()).unwrap();
    assert_eq!(back.header(), ["qx", "qy", "qz", "qw"]);
    assert_eq!(back.read(10, &mut Vec::new()).unwrap(), 0);
    // Snappy is Parquet's, and other formats are not compressed.
    let mut ipc = Sink::create(&tmp("x.arrow"), &header, &[4], Dtype::F64).unwrap();
    assert!(ipc.set_codec(Codec::Snappy).is_err());
    let mut csv = Sink::create(&tmp("x.csv"), &header, &[4], Dtype::F64).unwrap();
    assert!(csv.set_codec(Codec::Zstd).is_err());
}
