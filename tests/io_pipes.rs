//! Streams (`Source::from_stream`, `Sink::to_stream`) and TUM trajectories in the library: what
//! a pipe can and cannot hold, and TUM written and read back.

use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex};

use quatflux::io::{CsvOptions, Dtype, Expect, Format, MAX_PIPE_NPY_BYTES, Sink, Source};

/// A writer whose bytes the test can look at afterwards.
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn name() -> &'static Path {
    Path::new("the pipe")
}

/// Every row of a stream of `bytes` in `format`, as f64.
fn read_stream(bytes: Vec<u8>, format: Format, expect: &Expect) -> Result<Vec<f64>, String> {
    let reader = Box::new(std::io::Cursor::new(bytes));
    let mut source =
        Source::from_stream(name(), reader, format, expect, None, &CsvOptions::default())
            .map_err(|e| e.to_string())?;
    let mut all = Vec::new();
    let mut chunk = Vec::new();
    // Small chunks, so that rows cross reads.
    while source.read(3, &mut chunk).map_err(|e| e.to_string())? > 0 {
        all.extend_from_slice(&chunk);
    }
    Ok(all)
}

#[test]
fn npy_to_a_stream_is_held_and_refused_past_its_limit() {
    assert_eq!(MAX_PIPE_NPY_BYTES, 1 << 30);
    let out = Shared::default();
    let header = ["x", "y", "z"].map(String::from);
    let mut sink = Sink::to_stream(
        name(),
        Box::new(out.clone()),
        Format::Npy,
        &header,
        &[3],
        Dtype::F64,
    )
    .unwrap();
    let values: Vec<f64> = (0..30).map(|i| i as f64 * 0.5).collect();
    sink.write(&values).unwrap();
    // Nothing goes out before the row count is known.
    assert!(out.0.lock().unwrap().is_empty());
    assert_eq!(sink.finish().unwrap(), 10);
    let bytes = out.0.lock().unwrap().clone();
    let back = read_stream(bytes, Format::Npy, &Expect::rows("vectors", 3)).unwrap();
    assert_eq!(back, values);

    let mut sink = Sink::to_stream(
        name(),
        Box::new(Shared::default()),
        Format::Npy,
        &header,
        &[3],
        Dtype::F64,
    )
    .unwrap();
    sink.set_memory_limit(200);
    sink.write(&values[..24]).unwrap();
    let e = sink.write(&values[24..]).unwrap_err().to_string();
    assert!(
        e.starts_with("the pipe: an NPY output to a pipe is held in memory"),
        "{e}"
    );
    assert!(
        e.contains("write it to a file, or stream it as raw f32/f64 or CSV"),
        "{e}"
    );
}

#[test]
fn raw_rows_stream_to_their_end_and_a_cut_row_is_named() {
    let values: Vec<f32> = (0..21).map(|i| i as f32 - 3.25).collect();
    let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
    let expect = Expect::rows("vectors", 3);
    let back = read_stream(bytes.clone(), Format::Raw(Dtype::F32), &expect).unwrap();
    assert_eq!(back, values.iter().map(|&x| x as f64).collect::<Vec<_>>());
    let e = read_stream(
        bytes[..bytes.len() - 2].to_vec(),
        Format::Raw(Dtype::F32),
        &expect,
    )
    .unwrap_err();
    assert!(
        e.starts_with(
            "the pipe: data row 7 (index 6): truncated: the input ends 10 bytes into a row of 12"
        ),
        "{e}"
    );
}

#[test]
fn tum_is_written_and_read_back() {
    let d = std::env::temp_dir().join(format!("quatflux-io-pipes-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("traj.tum");
    // Scalar-first rows: the names place each value.
    let header = ["qw", "qx", "qy", "qz"].map(String::from);
    let mut sink = Sink::create(&path, &header, &[4], Dtype::F64).unwrap();
    sink.set_times(10.0, 0.5);
    let rows = [
        [1.0, 0.0, 0.0, 0.0],
        [0.5, 0.5, -0.5, 0.5],
        [0.0, 0.6, 0.0, 0.8],
    ];
    sink.write(rows.as_flattened()).unwrap();
    assert_eq!(sink.finish().unwrap(), 3);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        text,
        "10.0 0 0 0 0.0 0.0 0.0 1.0\n10.5 0 0 0 0.5 -0.5 0.5 0.5\n11.0 0 0 0 0.6 0.0 0.8 0.0\n"
    );
    let mut source = Source::open(&path, &Expect::quaternions(), None).unwrap();
    assert_eq!(source.format(), Format::Tum);
    assert_eq!(source.header(), ["qx", "qy", "qz", "qw"]);
    let mut back = Vec::new();
    assert_eq!(source.read(10, &mut back).unwrap(), 3);
    let want: Vec<f64> = rows.iter().flat_map(|r| [r[1], r[2], r[3], r[0]]).collect();
    assert_eq!(back, want);
    // The translations, as vectors.
    let text = "# t tx ty tz qx qy qz qw\n\n1 2 3 4 0 0 0 1\n\t2  5\t6 7 0 0 0 1  \r\n# end\n";
    let got = read_stream(text.into(), Format::Tum, &Expect::vectors("vectors", "")).unwrap();
    assert_eq!(got, [2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_tum_lines_are_named_by_line_and_column() {
    let q = Expect::quaternions();
    let e = read_stream(
        "1 0 0 0 0 0 0 1\n# c\n2 0 0 0 0 0 1\n".into(),
        Format::Tum,
        &q,
    )
    .unwrap_err();
    assert_eq!(
        e,
        "the pipe: line 3 (data row 2): 7 fields, but a TUM row has 8 (t tx ty tz qx qy qz qw) separated by spaces"
    );
    let e = read_stream("1 0 0 0 0 0 0 1 9\n".into(), Format::Tum, &q).unwrap_err();
    assert!(e.contains("line 1 (data row 1): 9 fields"), "{e}");
    let e = read_stream("1,0,0,0,0,0,0,1\n".into(), Format::Tum, &q).unwrap_err();
    assert!(e.contains("line 1 (data row 1): 1 fields"), "{e}");
    let e = read_stream("1 0 0 0 0 0 0 1\nt 0 0 0 0 0 0 1\n".into(), Format::Tum, &q).unwrap_err();
    assert_eq!(
        e,
        "the pipe: line 2 (data row 2), column t: \"t\" is not a number"
    );
    let e = read_stream(
        "0 0 0 0 0 0 0 1\n".into(),
        Format::Tum,
        &Expect::vectors("rates", "g"),
    )
    .unwrap_err();
    assert!(
        e.contains("a TUM trajectory holds the columns t tx ty tz qx qy qz qw"),
        "{e}"
    );
}
