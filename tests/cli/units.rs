//! Units on `imu` and `integrate`: the sample log in °/s, g and integer epoch nanoseconds gives
//! the same track, timestamps read exactly, implausible units refused or warned about.

use std::path::Path;

use crate::{close, csv, dir, err, ok, p, run_cpu, write};

/// The sample log rewritten in °/s, g and integer epoch nanoseconds (t·1e9 + 1.4e18).
fn sample_log_in_other_units(path: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("data/sample_imu.csv")).unwrap();
    let mut lines = text.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let t = 1_400_000_000_000_000_000i64 + (v[0] * 1e9).round() as i64;
        out += &t.to_string();
        for x in &v[1..4] {
            out += &format!(",{:?}", x.to_degrees());
        }
        for x in &v[4..7] {
            out += &format!(",{:?}", x / 9.80665);
        }
        for x in &v[7..] {
            out += &format!(",{x:?}");
        }
        out += "\n";
    }
    std::fs::write(path, out).unwrap();
}

#[test]
fn imu_units_give_back_the_same_track() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = dir("units");
    let log = d.join("units.csv");
    sample_log_in_other_units(&log);
    let (want, got) = (d.join("want.csv"), d.join("got.csv"));
    let base = |input: &Path, out: &Path| {
        vec![
            "imu".to_string(),
            "--input".into(),
            p(input).into(),
            "--out".into(),
            p(out).into(),
            "--precision".into(),
            "f64".into(),
        ]
    };
    let args = base(&root.join("data/sample_imu.csv"), &want);
    ok(&run_cpu(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
    ));
    let mut args = base(&log, &got);
    args.extend(
        [
            "--time-unit",
            "ns",
            "--gyro-unit",
            "deg/s",
            "--accel-unit",
            "g",
        ]
        .map(String::from),
    );
    let o = run_cpu(&args.iter().map(String::as_str).collect::<Vec<_>>());
    ok(&o);
    // In the right units the log is plausible: no warning.
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("warning:"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (want, got) = (csv(&want), csv(&got));
    assert_eq!(want.len(), got.len());
    for (w, g) in want.iter().zip(&got) {
        // The epoch in seconds (f64 keeps 0.24 µs of 1.4e9 s); the track to 1e-9 relative.
        assert!((g[0] - 1.4e9 - w[0]).abs() < 1e-6, "t {} vs {}", g[0], w[0]);
        for (a, b) in w[1..].iter().zip(&g[1..]) {
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-3),
                "t = {}: {w:?} vs {g:?}",
                w[0]
            );
        }
    }
    // Without --time-unit the nanoseconds are refused, naming the fix.
    let e = err(&run_cpu(
        &base(&log, &d.join("x.csv"))
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    ));
    assert!(e.contains("is that t in ns? give --time-unit ns"), "{e}");
    assert!(!d.join("x.csv").exists());
}

#[test]
fn integer_timestamps_lose_nothing() {
    // 1 kHz stamps at 1.4e18 ns: as f64 (256 ns apart there) the mean step would be off by up
    // to 1e-5; read as integers it is exactly 1 ms.
    let d = dir("stamps");
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..50i64 {
        log += &format!(
            "{},0,0,1,0,0,9.80665\n",
            1_400_000_000_000_000_123 + k * 1_000_000
        );
    }
    let input = write(&d.join("log.csv"), &log);
    let out = d.join("o.csv");
    let o = run_cpu(&[
        "imu",
        "--input",
        p(&input),
        "--out",
        p(&out),
        "--time-unit",
        "ns",
        "--precision",
        "f64",
    ]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("dt 0.001 s"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = csv(&out);
    // A constant 1 rad/s about z for 50 ms: the angle is 1 rad/s · 50 · 1 ms, exactly.
    let q = &rows[49][1..5];
    close(q, &[0.0, 0.0, (0.025f64).sin(), (0.025f64).cos()], 1e-12);
    // Epoch microseconds (1.4e15, below 2^53: exact as f64, but not once scaled to seconds):
    // the first is subtracted before scaling, so the step is 1 ms to the last bits.
    let mut us = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..50i64 {
        us += &format!("{},0,0,1,0,0,9.80665\n", 1_400_000_000_000_123 + k * 1000);
    }
    let us = write(&d.join("us.csv"), &us);
    let o = run_cpu(&[
        "imu",
        "--input",
        p(&us),
        "--out",
        p(&d.join("us-out.csv")),
        "--time-unit",
        "us",
        "--precision",
        "f64",
    ]);
    ok(&o);
    let note = String::from_utf8_lossy(&o.stderr);
    let dt: f64 = note
        .split("dt ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((dt - 1e-3).abs() < 1e-15, "{note}");
    // A later field that is not an integer is refused at its line.
    let bad = write(
        &d.join("bad.csv"),
        &log.replacen("1400000000000000123,", "x", 0)
            .replace("1400000000002000123,", "1400000000002000123.5,"),
    );
    let e = err(&run_cpu(&[
        "imu",
        "--input",
        p(&bad),
        "--out",
        p(&d.join("x.csv")),
        "--time-unit",
        "ns",
    ]));
    assert!(
        e.contains(
            "bad.csv: line 4 (data row 3), column t: \"1400000000002000123.5\" is not an integer"
        ),
        "{e}"
    );
}

#[test]
fn implausible_units_are_warned_about() {
    let d = dir("implausible");
    // The accelerometer in g and the gyroscope in °/s (1.5 rad/s), read as m/s² and rad/s.
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..100 {
        log += &format!("{},0,0,{:?},0,0,1\n", 0.01 * k as f64, 1.5f64.to_degrees());
    }
    let input = write(&d.join("log.csv"), &log);
    let (n, q) = (d.join("n.csv"), d.join("q.csv"));
    let o = run_cpu(&["imu", "--input", p(&input), "--out", p(&n)]);
    ok(&o);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("is the accelerometer in g? give --accel-unit g"),
        "{e}"
    );
    assert!(
        e.contains("is the gyroscope in deg/s? give --gyro-unit deg/s"),
        "{e}"
    );
    let o = run_cpu(&["imu", "--input", p(&input), "--out", p(&q), "--quiet"]);
    ok(&o);
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // With the units given, no warning.
    let o = run_cpu(&[
        "imu",
        "--input",
        p(&input),
        "--out",
        p(&d.join("u.csv")),
        "--gyro-unit",
        "deg/s",
        "--accel-unit",
        "g",
    ]);
    ok(&o);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!e.contains("warning:"), "{e}");
}

#[test]
fn integrate_reads_degrees_per_second() {
    let d = dir("integrate-deg");
    let deg = write(&d.join("deg.csv"), "gx,gy,gz\n0,0,90\n0,0,90\n");
    let rad = write(
        &d.join("rad.csv"),
        &format!(
            "gx,gy,gz\n0,0,{0:?}\n0,0,{0:?}\n",
            std::f64::consts::FRAC_PI_2
        ),
    );
    let (a, b) = (d.join("a.csv"), d.join("b.csv"));
    let common = ["--dt", "0.5", "--precision", "f64"];
    let mut args = vec![
        "integrate",
        "--gyro",
        p(&deg),
        "--gyro-unit",
        "deg/s",
        "--out",
        p(&a),
    ];
    args.extend(common);
    ok(&run_cpu(&args));
    let mut args = vec!["integrate", "--gyro", p(&rad), "--out", p(&b)];
    args.extend(common);
    ok(&run_cpu(&args));
    let (a, b) = (csv(&a), csv(&b));
    // Two steps of 90°/s · 0.5 s: 90° about z.
    close(
        &a[1],
        &[0.0, 0.0, 45f64.to_radians().sin(), 45f64.to_radians().cos()],
        1e-15,
    );
    for (x, y) in a.iter().zip(&b) {
        close(x, y, 1e-15);
    }
    // 1000 °/s read as rad/s is warned about.
    let fast = write(&d.join("fast.csv"), "gx,gy,gz\n0,0,1000\n");
    let o = run_cpu(&[
        "integrate",
        "--gyro",
        p(&fast),
        "--dt",
        "0.001",
        "--out",
        p(&d.join("f.csv")),
    ]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--gyro-unit deg/s"));
}
