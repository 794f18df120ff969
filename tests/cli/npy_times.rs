//! `--times` as numpy writes it: integer epoch nanoseconds (`np.save(df.index.asi8)`,
//! `t.astype(np.int64)`) read exactly, as a CSV's integer stamps are; 1-D arrays (`np.save(t)`);
//! floats beyond 2^53 read as the floats they are.

use std::path::{Path, PathBuf};

use crate::timestamps::{jitter_log, per_sample_track};
use crate::{csv, dir, f64_bytes, max_diff, ok, p, run_cpu, write, write_npy};

/// The jittered log of tests/cli/timestamps.rs as separate files in `d`: gyro (°/s) and
/// accelerometer (g) as NPY (N, 3) f64 arrays of the very values of the CSV log, the log itself,
/// its stamps, and t (s from the first).
struct Split {
    gyro: PathBuf,
    accel: PathBuf,
    stamps: Vec<i64>,
    t: Vec<f64>,
    /// The values in rad/s and m/s², for the reference.
    rates: Vec<[f64; 3]>,
    forces: Vec<[f64; 3]>,
}

impl Split {
    /// The per-sample rules in f64 over the files' own values at times `t` (s).
    fn reference(&self, t: &[f64]) -> Vec<[f64; 13]> {
        per_sample_track(t, &self.rates, &self.forces)
    }

    /// The stamps as a CSV `--times` file (integers, read exactly), in `d`.
    fn csv_times(&self, d: &Path) -> PathBuf {
        let text = self
            .stamps
            .iter()
            .fold(String::from("t\n"), |a, x| a + &format!("{x}\n"));
        write(&d.join("t.csv"), &text)
    }
}

fn split(d: &Path, n: usize) -> Split {
    let (stamps, t, log) = jitter_log(n);
    let (mut g, mut a, mut rates, mut forces) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for line in log.lines().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        g.extend_from_slice(&v[..3]);
        a.extend_from_slice(&v[3..]);
        // The command's factors (°/s → rad/s, g → m/s²).
        rates.push([v[0], v[1], v[2]].map(|x| x * (std::f64::consts::PI / 180.0)));
        forces.push([v[3], v[4], v[5]].map(|x| x * 9.80665));
    }
    let shape = format!("({n}, 3)");
    let (gyro, accel) = (d.join("g.npy"), d.join("a.npy"));
    write_npy(&gyro, "<f8", &shape, &f64_bytes(&g));
    write_npy(&accel, "<f8", &shape, &f64_bytes(&a));
    Split {
        gyro,
        accel,
        stamps,
        t,
        rates,
        forces,
    }
}

/// `imu` on the split log with `--times times` (and `extra`), in `precision`: the output rows.
fn imu_with_times(s: &Split, times: &Path, extra: &[&str], precision: &str) -> Vec<Vec<f64>> {
    imu_with_notes(s, times, extra, precision).0
}

/// [`imu_with_times`], and what the command wrote to standard error.
fn imu_with_notes(
    s: &Split,
    times: &Path,
    extra: &[&str],
    precision: &str,
) -> (Vec<Vec<f64>>, String) {
    let out = times.with_extension(format!("{precision}.csv"));
    let mut args = vec![
        "imu",
        "--gyro",
        p(&s.gyro),
        "--accel",
        p(&s.accel),
        "--times",
        p(times),
        "--out",
        p(&out),
        "--gyro-unit",
        "deg/s",
        "--accel-unit",
        "g",
        "--precision",
        precision,
        "--chunk-rows",
        "333",
    ];
    args.extend(extra);
    let o = run_cpu(&args);
    ok(&o);
    let note = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(note.contains("each sample's own step"), "{note}");
    (csv(&out), note)
}

/// The worst orientation distance (up to sign) and the worst a, v, p errors relative to size, of
/// output rows (t, q, a, v, p) against the reference rows (q, a, v, p).
fn worst(rows: &[Vec<f64>], want: &[[f64; 13]]) -> [f64; 4] {
    let mut worst = [0.0f64; 4];
    for (got, want) in rows.iter().zip(want) {
        let q = &got[1..5];
        let dist = |sign: f64| {
            q.iter()
                .zip(&want[..4])
                .map(|(a, b)| (a - sign * b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        worst[0] = worst[0].max(dist(1.0).min(dist(-1.0)));
        for (i, range) in [(1, 4..7), (2, 7..10), (3, 10..13)] {
            let (g, w) = (&got[range.start + 1..range.end + 1], &want[range]);
            let diff = g.iter().zip(w).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
            let size = w.iter().map(|x| x * x).sum::<f64>().sqrt();
            worst[i] = worst[i].max(diff.sqrt() / (1.0 + size));
        }
    }
    worst
}

#[test]
fn int64_nanosecond_npy_times_give_the_track_of_the_csv_integer_stamps() {
    let d = dir("npy-times");
    let n = 1500;
    let s = split(&d, n);
    let want = s.reference(&s.t);
    // The same stamps as a CSV --times file (integers, read exactly).
    let csv_times = s.csv_times(&d);
    let le: Vec<u8> = s.stamps.iter().flat_map(|x| x.to_le_bytes()).collect();
    let be: Vec<u8> = s.stamps.iter().flat_map(|x| x.to_be_bytes()).collect();
    let unsigned: Vec<u8> = s
        .stamps
        .iter()
        .flat_map(|&x| (x as u64).to_le_bytes())
        .collect();
    let flat = format!("({n},)");
    let column = format!("({n}, 1)");
    let ns = ["--time-unit", "ns"];
    // datetime64[ns] (`np.save(df.index.values)`) carries its unit: no --time-unit needed.
    let cases = [
        ("i8-flat", "<i8", &flat, &le, &ns[..]),
        ("i8-column", "<i8", &column, &le, &ns[..]),
        ("i8-big", ">i8", &flat, &be, &ns[..]),
        ("u8-flat", "<u8", &flat, &unsigned, &ns[..]),
        ("datetime64", "<M8[ns]", &flat, &le, &[][..]),
    ];
    for precision in ["f64", "f32"] {
        let base = imu_with_times(&s, &csv_times, &["--time-unit", "ns"], precision);
        assert_eq!(base.len(), n);
        for (name, descr, shape, data, unit) in cases {
            let times = d.join(format!("t-{name}.npy"));
            write_npy(&times, descr, shape, data);
            let (rows, note) = imu_with_notes(&s, &times, unit, precision);
            assert!(!note.contains("beyond 2^53"), "{name}: {note}");
            assert_eq!(rows.len(), n, "{name}");
            for (k, (a, b)) in rows.iter().zip(&base).enumerate() {
                assert!(
                    max_diff(a, b) == 0.0,
                    "{name} {precision} row {k}: {a:?} vs {b:?}"
                );
            }
        }
        // Both against the f64 formulas: f64 within 1e-9; f32 within the f32 bounds.
        let e = worst(&base, &want);
        let bound = if precision == "f64" {
            [1e-9; 4]
        } else {
            [2e-4, 2e-3, 1e-2, 3e-2]
        };
        for i in 0..4 {
            assert!(e[i] < bound[i], "{precision}: {e:?}");
        }
    }
    // A datetime64 array's own unit wins over a --time-unit that contradicts it: refused.
    let e = crate::err(&run_cpu(&[
        "imu",
        "--gyro",
        p(&s.gyro),
        "--accel",
        p(&s.accel),
        "--times",
        p(&d.join("t-datetime64.npy")),
        "--time-unit",
        "ms",
        "--out",
        p(&d.join("x.csv")),
    ]));
    assert!(e.contains("drop --time-unit"), "{e}");
    // integrate with int64 --times gives what its CSV integer stamps give.
    let npy_times = d.join("t-i8-flat.npy");
    let mut outs = Vec::new();
    for (tag, times) in [("csv", &csv_times), ("npy", &npy_times)] {
        let out = d.join(format!("q-{tag}.csv"));
        ok(&run_cpu(&[
            "integrate",
            "--gyro",
            p(&s.gyro),
            "--gyro-unit",
            "deg/s",
            "--times",
            p(times),
            "--time-unit",
            "ns",
            "--precision",
            "f64",
            "--chunk-rows",
            "100",
            "--out",
            p(&out),
        ]));
        outs.push(csv(&out));
    }
    assert_eq!(outs[0].len(), n);
    assert_eq!(outs[0], outs[1]);
    // The orientation is the reference's.
    for (k, (got, w)) in outs[1].iter().zip(&want).enumerate() {
        let d = |sign: f64| {
            (0..4)
                .map(|i| (got[i] - sign * w[i]).abs())
                .fold(0.0, f64::max)
        };
        assert!(d(1.0).min(d(-1.0)) < 1e-9, "integrate row {k}");
    }
}

#[test]
fn one_dimensional_and_small_integer_npy_times_are_read() {
    let d = dir("npy-times-1d");
    let n = 600;
    let s = split(&d, n);
    let want = s.reference(&s.t);
    // Seconds from the first sample as a 1-D float array (`np.save(t)`), and milliseconds as
    // int32 (N, 1): the stamps rounded to whole ms, read as what they are.
    let t1d = d.join("t-seconds.npy");
    write_npy(&t1d, "<f8", &format!("({n},)"), &f64_bytes(&s.t));
    let rows = imu_with_times(&s, &t1d, &[], "f64");
    let e = worst(&rows, &want);
    assert!(e.iter().all(|&e| e < 1e-9), "(N,) seconds: {e:?}");
    let ms: Vec<i32> = s
        .stamps
        .iter()
        .map(|&x| ((x - s.stamps[0]) / 1_000_000) as i32)
        .collect();
    let tms = d.join("t-ms.npy");
    let bytes: Vec<u8> = ms.iter().flat_map(|x| x.to_le_bytes()).collect();
    write_npy(&tms, "<i4", &format!("({n}, 1)"), &bytes);
    let rows = imu_with_times(&s, &tms, &["--time-unit", "ms"], "f64");
    let t_ms: Vec<f64> = ms.iter().map(|&m| m as f64 * 1e-3).collect();
    let e = worst(&rows, &s.reference(&t_ms));
    assert!(e.iter().all(|&e| e < 1e-9), "int32 ms: {e:?}");
    // A 1-D array of two values per row is still refused: (N,) is one value per row only.
    let e = crate::err(&run_cpu(&[
        "imu",
        "--gyro",
        p(&t1d),
        "--accel",
        p(&s.accel),
        "--out",
        p(&d.join("x.csv")),
    ]));
    assert!(e.contains("does not fit"), "{e}");
}

#[test]
fn float_epoch_nanoseconds_are_read_as_the_floats_they_are() {
    // A float64 array of epoch ns (what `t.astype(float)` gives) holds each stamp to 256 ns:
    // accepted (as float epoch seconds, which hold 238 ns, are), each step then off by up to
    // 256 ns, which the command neither adds to nor can undo (docs/imu.md).
    let d = dir("npy-times-float-ns");
    let n = 800;
    let s = split(&d, n);
    let floats: Vec<f64> = s.stamps.iter().map(|&x| x as f64).collect();
    assert!(floats.iter().zip(&s.stamps).any(|(f, i)| *f as i64 != *i));
    let times = d.join("t-float-ns.npy");
    write_npy(&times, "<f8", &format!("({n},)"), &f64_bytes(&floats));
    let (rows, note) = imu_with_notes(&s, &times, &["--time-unit", "ns"], "f64");
    // Said on standard error, with the fix.
    assert!(
        note.contains("t-float-ns.npy: the timestamps are floats beyond 2^53")
            && note.contains("held to 256 of its unit")
            && note.contains("save them as integers"),
        "{note}"
    );
    // The track of the rounded stamps, exactly as the command computes it (the first stamp
    // subtracted exactly, then scaled) ...
    let t_rounded: Vec<f64> = floats.iter().map(|f| (f - floats[0]) * 1e-9).collect();
    let e = worst(&rows, &s.reference(&t_rounded));
    assert!(e.iter().all(|&e| e < 1e-9), "rounded stamps: {e:?}");
    // ... and near the exact track, but not on it.
    let e = worst(&rows, &s.reference(&s.t));
    assert!(e[3] < 1e-5, "{e:?}");
    assert!(e[0] > 1e-12 || e[3] > 1e-12, "{e:?}");
    // integrate says it too; a CSV of the same floats as decimals as well.
    let o = run_cpu(&[
        "integrate",
        "--gyro",
        p(&s.gyro),
        "--times",
        p(&times),
        "--time-unit",
        "ns",
        "--out",
        p(&d.join("q.csv")),
    ]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("floats beyond 2^53"));
    let decimals = floats
        .iter()
        .fold(String::from("t\n"), |a, x| a + &format!("{x:e}\n"));
    let tcsv = write(&d.join("t-float.csv"), &decimals);
    let (_, note) = imu_with_notes(&s, &tcsv, &["--time-unit", "ns"], "f64");
    assert!(
        note.contains("t-float.csv: the timestamps are floats"),
        "{note}"
    );
}
