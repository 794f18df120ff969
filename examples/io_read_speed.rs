//! How fast an f32 NPY of quaternions streams in: `Source::read_as::<f32>` (straight into the
//! buffer) beside `Source::read` (converted to f64) and `cat file > /dev/null` (the page cache
//! alone), in chunks of 262,144 rows, each timed once after one warm-up pass.
//!
//! `cargo run --release --example io_read_speed [rows]` (10^7 rows by default). The input is
//! written to a temporary folder and removed at the end.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use quatflux::io::{Dtype, Expect, Sink, Source};

const CHUNK: usize = 262_144;

/// Reads every row of `path` as `T` in chunks; returns the rows and a sum that keeps the reads.
fn read_all<T: quatflux::io::Element>(path: &Path) -> (u64, f64) {
    let mut source = Source::open(path, &Expect::rows("quaternions", 4), None).unwrap();
    let mut buf = Vec::<T>::new();
    let mut sum = 0.0;
    while source.read_as(CHUNK, &mut buf).unwrap() > 0 {
        sum += buf[buf.len() - 1].to_f64();
    }
    (source.rows_read(), sum)
}

fn cat(path: &Path) {
    let status = Command::new("cat")
        .arg(path)
        .stdout(Stdio::null())
        .status()
        .expect("cat runs");
    assert!(status.success());
}

fn time(f: impl Fn()) -> Duration {
    f(); // warm-up
    let start = Instant::now();
    f();
    start.elapsed()
}

fn main() {
    let rows: usize = std::env::args()
        .nth(1)
        .map_or(10_000_000, |a| a.parse().expect("rows: a whole number"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("quats.npy");
    let header: Vec<String> = ["x", "y", "z", "w"].map(String::from).to_vec();
    let mut sink = Sink::create(&path, &header, &[4], Dtype::F32).unwrap();
    let mut chunk = Vec::with_capacity(CHUNK * 4);
    for start in (0..rows).step_by(CHUNK) {
        chunk.clear();
        for i in start..(start + CHUNK).min(rows) {
            let t = i as f32 * 1e-6;
            let (s, c) = t.sin_cos();
            chunk.extend([s * 0.6, s * 0.8, 0.0, c]);
        }
        sink.write_as(&chunk).unwrap();
    }
    sink.finish().unwrap();
    let bytes = std::fs::metadata(&path).unwrap().len();

    let report = |name: &str, d: Duration| {
        println!(
            "{name:<26} {:>8.1} ms  {:>6.2} GB/s",
            d.as_secs_f64() * 1e3,
            bytes as f64 / d.as_secs_f64() / 1e9
        );
    };
    println!("{rows} quaternions, {bytes} bytes, chunks of {CHUNK} rows");
    report(
        "read_as::<f32>",
        time(|| assert_eq!(read_all::<f32>(&path).0, rows as u64)),
    );
    report(
        "read (f64)",
        time(|| assert_eq!(read_all::<f64>(&path).0, rows as u64)),
    );
    report("cat file > /dev/null", time(|| cat(&path)));
}
