//! Real timestamps through the command: jittered nanosecond stamps giving each sample its own
//! step, gaps reported, `--times` files, uneven stamps on the GPU backend.

use std::path::Path;

use crate::{csv, dir, err, max_diff, ok, p, run, run_cpu, write};

/// The per-sample rules written out in f64 over a log of `t` (s), gyro (rad/s), accel (m/s²):
/// rows of q (x, y, z, w), a, v, p.
pub(crate) fn per_sample_track(t: &[f64], gyro: &[[f64; 3]], accel: &[[f64; 3]]) -> Vec<[f64; 13]> {
    use glam::{DQuat, DVec3};
    let (mut q, mut v, mut p) = (DQuat::IDENTITY, DVec3::ZERO, DVec3::ZERO);
    let mut a_prev = DVec3::ZERO;
    let mut rows = Vec::new();
    for k in 0..t.len() {
        let dt = if k == 0 { t[1] - t[0] } else { t[k] - t[k - 1] };
        q = (q * DQuat::from_scaled_axis(DVec3::from_array(gyro[k]) * dt)).normalize();
        let a = q * DVec3::from_array(accel[k]) - DVec3::new(0.0, 0.0, 9.80665);
        if k > 0 {
            let v_next = v + (a_prev + a) * (0.5 * dt);
            p += (v + v_next) * (0.5 * dt);
            v = v_next;
        }
        a_prev = a;
        let mut row = [0.0; 13];
        row[..4].copy_from_slice(&q.to_array());
        row[4..7].copy_from_slice(&a.to_array());
        row[7..10].copy_from_slice(&v.to_array());
        row[10..].copy_from_slice(&p.to_array());
        rows.push(row);
    }
    rows
}

/// The jittered log of these tests (and of tests/data/columnar/jitter_log*.parquet, written by
/// tests/data/make_columnar_fixtures.py from the same formulas): ±20 % jitter around 10 ms,
/// epoch nanoseconds; gyro in °/s, accelerometer in g. Returns the stamps, t (s from the
/// first), and the log as CSV.
pub(crate) fn jitter_log(n: usize) -> (Vec<i64>, Vec<f64>, String) {
    let mut stamps = vec![1_700_000_000_000_000_000i64];
    for k in 1..n {
        let jitter = ((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0;
        stamps.push(stamps[k - 1] + (10_000_000.0 * (1.0 + 0.2 * jitter)).round() as i64);
    }
    let t: Vec<f64> = stamps
        .iter()
        .map(|s| (s - stamps[0]) as f64 * 1e-9)
        .collect();
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..n {
        let (g, a) = (gyro_dps(t[k]), accel_g(t[k]));
        log += &format!(
            "{},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            stamps[k], g[0], g[1], g[2], a[0], a[1], a[2]
        );
    }
    (stamps, t, log)
}

/// The jittered log's gyro rates (°/s) at `s` seconds.
fn gyro_dps(s: f64) -> [f64; 3] {
    [20.0 * (0.7 * s).sin(), 10.0, 30.0 * (1.3 * s).cos() - 5.0]
}

/// The jittered log's specific force (g) at `s` seconds.
fn accel_g(s: f64) -> [f64; 3] {
    [0.05 * s.cos(), -0.02, 1.0 + 0.01 * (2.0 * s).sin()]
}

/// The jittered log's track by the per-sample rules, from its converted values.
pub(crate) fn jitter_track(t: &[f64]) -> Vec<[f64; 13]> {
    let gyro: Vec<[f64; 3]> = t
        .iter()
        .map(|&s| gyro_dps(s).map(|x| x * (std::f64::consts::PI / 180.0)))
        .collect();
    let accel: Vec<[f64; 3]> = t.iter().map(|&s| accel_g(s).map(|x| x * 9.80665)).collect();
    per_sample_track(t, &gyro, &accel)
}

/// Runs `imu` on the jittered log `input` (with `extra` options) in both precisions and checks
/// the track against `want`: f64 within 1e-9 (relative to each vector's size), f32 within the
/// library's f32 bounds. With `--backend gpu` in `extra`: f32 only, on the GPU (SKIPPED without
/// an adapter, unless QUATFLUX_REQUIRE_GPU=1).
pub(crate) fn check_jitter_track(
    input: &Path,
    extra: &[&str],
    t: &[f64],
    want: &[[f64; 13]],
    tag: &str,
) {
    let n = t.len();
    let gpu = extra.windows(2).any(|w| w == ["--backend", "gpu"]);
    let runs: &[(&str, [f64; 4])] = if gpu {
        &[("f32", [2e-4, 2e-3, 1e-2, 3e-2])]
    } else {
        &[("f64", [1e-9; 4]), ("f32", [2e-4, 2e-3, 1e-2, 3e-2])]
    };
    for &(precision, bounds) in runs {
        let out = input.with_file_name(format!("{tag}-{precision}.csv"));
        let mut args = vec![
            "imu",
            "--input",
            p(input),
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
        let o = if gpu {
            crate::bin()
                .args(&args)
                .env("XDG_RUNTIME_DIR", std::env::temp_dir())
                .output()
                .unwrap()
        } else {
            run_cpu(&args)
        };
        let err = String::from_utf8_lossy(&o.stderr);
        if gpu && !o.status.success() && err.contains("no GPU adapter") {
            assert!(
                std::env::var("QUATFLUX_REQUIRE_GPU").as_deref() != Ok("1"),
                "QUATFLUX_REQUIRE_GPU=1: {err}"
            );
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "*** SKIPPED: {tag} on --backend gpu, no GPU adapter ***"
            );
            return;
        }
        ok(&o);
        let note = String::from_utf8_lossy(&o.stderr);
        assert!(note.contains("each sample's own step"), "{tag}: {note}");
        let rows = csv(&out);
        assert_eq!(rows.len(), n);
        let mut worst = [0.0f64; 4];
        for (k, (got, want)) in rows.iter().zip(want).enumerate() {
            // t as written: the first stamp in seconds plus the exact offset.
            // (f32 output holds an epoch time to 128 s only: checked in f64.)
            if precision == "f64" {
                assert!((got[0] - (1.7e9 + t[k])).abs() < 1e-6, "{tag}: t row {k}");
            }
            let q = &got[1..5];
            // |q − w| (or |q + w|, the same rotation): about half the angle between them.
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
                let diff = g
                    .iter()
                    .zip(w)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let size = w.iter().map(|x| x * x).sum::<f64>().sqrt();
                let e = if precision == "f64" {
                    diff / (1.0 + size)
                } else {
                    diff
                };
                worst[i] = worst[i].max(e);
            }
        }
        for (i, name) in ["q", "a", "v", "p"].iter().enumerate() {
            assert!(
                worst[i] < bounds[i],
                "{tag} {precision} {name}: {:e} (bound {:e})",
                worst[i],
                bounds[i]
            );
        }
    }
}

#[test]
fn jittered_nanosecond_stamps_give_each_sample_its_own_step() {
    let d = dir("jitter");
    let n = 2000usize;
    let (_, t, log) = jitter_log(n);
    let input = write(&d.join("log.csv"), &log);
    let want = jitter_track(&t);
    check_jitter_track(&input, &["--time-unit", "ns"], &t, &want, "csv");
    // The even step of the mean (what --dt --force-dt gives) is metres away.
    let out = d.join("forced.csv");
    let mean = t[n - 1] / (n - 1) as f64;
    let o = run_cpu(&[
        "imu",
        "--input",
        p(&input),
        "--out",
        p(&out),
        "--time-unit",
        "ns",
        "--gyro-unit",
        "deg/s",
        "--accel-unit",
        "g",
        "--precision",
        "f64",
        "--dt",
        &mean.to_string(),
        "--force-dt",
    ]);
    ok(&o);
    let last = &csv(&out)[n - 1];
    let off = (0..3)
        .map(|i| (last[11 + i] - want[n - 1][10 + i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        off > 0.1,
        "--force-dt lands {off} m from the per-sample track"
    );
}

#[test]
fn a_gap_in_the_stamps_is_reported() {
    let d = dir("gap");
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    let mut t = 0.0;
    for k in 0..40 {
        // Row 20 (line 22) comes 100 ms after row 19: ten steps.
        t += if k == 20 { 0.1 } else { 0.01 };
        log += &format!("{t},0,0,0.1,0,0,9.80665\n");
    }
    let input = write(&d.join("log.csv"), &log);
    let o = run_cpu(&["imu", "--input", p(&input), "--out", p(&d.join("o.csv"))]);
    ok(&o);
    let note = String::from_utf8_lossy(&o.stderr);
    assert!(
        note.contains("1 gap(s) longer than 5× the median step"),
        "{note}"
    );
    assert!(
        note.contains("the first at line 22 (data row 21), column t\n"),
        "{note}"
    );
    // No gap, no note.
    let even: String = (0..40).fold(String::from("t,gx,gy,gz,ax,ay,az\n"), |s, k| {
        s + &format!("{},0,0,0.1,0,0,9.80665\n", k as f64 * 0.01)
    });
    let even = write(&d.join("even.csv"), &even);
    let o = run_cpu(&["imu", "--input", p(&even), "--out", p(&d.join("e.csv"))]);
    ok(&o);
    let note = String::from_utf8_lossy(&o.stderr);
    assert!(!note.contains("gap(s)"), "{note}");
    assert!(note.contains("dt 0.01"), "{note}");
}

#[test]
fn times_files_give_integrate_and_separate_file_imu_their_own_steps() {
    use glam::{DQuat, DVec3};
    let d = dir("times");
    let n = 500usize;
    let mut stamps = vec![1_700_000_000_000_000_000i64];
    for k in 1..n {
        let jitter = ((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0;
        stamps.push(stamps[k - 1] + (10_000_000.0 * (1.0 + 0.2 * jitter)).round() as i64);
    }
    let t: Vec<f64> = stamps
        .iter()
        .map(|s| (s - stamps[0]) as f64 * 1e-9)
        .collect();
    let gyro: Vec<[f64; 3]> = t
        .iter()
        .map(|&s| [0.3 * s.sin(), 0.2, -0.4 + 0.1 * s.cos()])
        .collect();
    let accel: Vec<[f64; 3]> = t.iter().map(|&s| [0.1 * s, 0.0, 9.81]).collect();
    let rows = |v: &[[f64; 3]], head: &str| {
        v.iter().fold(format!("{head}\n"), |s, r| {
            s + &format!("{:?},{:?},{:?}\n", r[0], r[1], r[2])
        })
    };
    let g = write(&d.join("g.csv"), &rows(&gyro, "gx,gy,gz"));
    let a = write(&d.join("a.csv"), &rows(&accel, "ax,ay,az"));
    let times = write(
        &d.join("t.csv"),
        &stamps
            .iter()
            .fold(String::from("t\n"), |s, x| s + &format!("{x}\n")),
    );
    // integrate: q_k = q_{k−1} ⊗ exp(ω_k·dt_k).
    let out = d.join("q.csv");
    ok(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--times",
        p(&times),
        "--time-unit",
        "ns",
        "--precision",
        "f64",
        "--chunk-rows",
        "77",
        "--out",
        p(&out),
    ]));
    let got = csv(&out);
    assert_eq!(got.len(), n);
    let mut q = DQuat::IDENTITY;
    for k in 0..n {
        let dt = if k == 0 { t[1] - t[0] } else { t[k] - t[k - 1] };
        q = (q * DQuat::from_scaled_axis(DVec3::from_array(gyro[k]) * dt)).normalize();
        let w = q.to_array();
        let diff = (0..4).map(|i| (got[k][i] - w[i]).abs()).fold(0.0, f64::max);
        let flip = (0..4).map(|i| (got[k][i] + w[i]).abs()).fold(0.0, f64::max);
        assert!(
            diff.min(flip) < 1e-9,
            "integrate row {k}: {:?} vs {w:?}",
            got[k]
        );
    }
    // --dt with uneven --times is refused, unless --force-dt.
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--times",
        p(&times),
        "--time-unit",
        "ns",
        "--dt",
        "0.01",
        "--out",
        p(&d.join("x.csv")),
    ]));
    assert!(e.contains("t.csv: line") && e.contains("--force-dt"), "{e}");
    // Separate-file imu with --times gives what the one log with a t column gives.
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..n {
        let (g, a) = (gyro[k], accel[k]);
        log += &format!(
            "{},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            stamps[k], g[0], g[1], g[2], a[0], a[1], a[2]
        );
    }
    let log = write(&d.join("log.csv"), &log);
    let (one, two) = (d.join("one.csv"), d.join("two.csv"));
    let common = ["--time-unit", "ns", "--precision", "f64"];
    let mut args = vec!["imu", "--input", p(&log), "--out", p(&one)];
    args.extend(common);
    ok(&run_cpu(&args));
    let mut args = vec![
        "imu",
        "--gyro",
        p(&g),
        "--accel",
        p(&a),
        "--times",
        p(&times),
        "--out",
        p(&two),
    ];
    args.extend(common);
    let o = run_cpu(&args);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("each sample's own step"));
    let (one, two) = (csv(&one), csv(&two));
    assert_eq!(one.len(), n);
    for (k, (x, y)) in one.iter().zip(&two).enumerate() {
        assert!(max_diff(x, y) < 1e-12, "row {k}: {x:?} vs {y:?}");
    }
    // A times file shorter than the rates is refused.
    let short = write(
        &d.join("short.csv"),
        &stamps[..n - 1]
            .iter()
            .fold(String::from("t\n"), |s, x| s + &format!("{x}\n")),
    );
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--times",
        p(&short),
        "--time-unit",
        "ns",
        "--out",
        p(&d.join("y.csv")),
    ]));
    assert!(e.contains("short.csv"), "{e}");
}

#[test]
fn uneven_stamps_on_the_gpu_backend_run_on_the_gpu() {
    let d = dir("jitter-gpu");
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    let mut gyro = String::from("gx,gy,gz\n");
    let mut stamps = String::from("t\n");
    let mut t = 0.0;
    for k in 0..300 {
        t += 0.01 * (1.0 + 0.2 * (((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0));
        log += &format!("{t},0.1,0.2,0.3,0,0.1,9.8\n");
        gyro += &format!("{},0.2,-0.1\n", 0.3 * (k as f64 * 0.01).sin());
        stamps += &format!("{t}\n");
    }
    let input = write(&d.join("log.csv"), &log);
    let (g, times) = (
        write(&d.join("g.csv"), &gyro),
        write(&d.join("t.csv"), &stamps),
    );
    // (command, its arguments before --out, the largest difference from the CPU engine's
    // output: the tolerances of tests/cli/backends.rs for the even-step runs)
    let cases: [(&str, Vec<&str>, f64); 2] = [
        ("imu", vec!["imu", "--input", p(&input)], 1e-3),
        (
            "integrate",
            vec!["integrate", "--gyro", p(&g), "--times", p(&times)],
            1e-5,
        ),
    ];
    for (name, args, tol) in cases {
        let (gpu, cpu) = (
            d.join(format!("{name}-gpu.csv")),
            d.join(format!("{name}-cpu.csv")),
        );
        let on = |backend: &'static str, out: &Path| {
            let mut all = args.clone();
            all.extend([
                "--out",
                p(out),
                "--precision",
                "f32",
                "--backend",
                backend,
                "--chunk-rows",
                "100",
            ]);
            run(&all)
        };
        let o = on("gpu", &gpu);
        let note = String::from_utf8_lossy(&o.stderr).into_owned();
        if note.contains("no GPU adapter found") {
            assert!(
                std::env::var("QUATFLUX_REQUIRE_GPU").as_deref() != Ok("1"),
                "QUATFLUX_REQUIRE_GPU=1: {note}"
            );
            eprintln!("*** SKIPPED: --backend gpu, no GPU adapter ***");
            return;
        }
        ok(&o);
        // The stream stayed on the GPU: the engine note names it, and no fallback is noted.
        assert!(note.contains("GPU: "), "{name}: {note}");
        assert!(!note.contains("CPU engine"), "{name}: {note}");
        ok(&on("cpu", &cpu));
        let (a, b) = (csv(&gpu), csv(&cpu));
        assert_eq!(a.len(), 300, "{name}");
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| max_diff(x, y))
            .fold(0.0, f64::max);
        // Both engines now carry the running state beyond f32 (f64 on the CPU, double-f32 on the
        // GPU), so their rows may agree bit for bit: that the GPU ran is the note's to say.
        assert!(worst <= tol, "{name}: GPU and CPU differ by {worst:e}");
    }
}

#[test]
fn times_files_are_read_exactly_whatever_their_layout_and_refused_without_their_unit() {
    let d = dir("times-layout");
    let n = 300usize;
    let mut stamps = vec![1_700_000_000_000_000_000i64];
    for k in 1..n {
        let jitter = ((k * 7919 + 13) % 1000) as i64 - 500;
        stamps.push(stamps[k - 1] + 10_000_000 + jitter * 4_000);
    }
    let gyro = (0..n).fold(String::from("gx,gy,gz\n"), |s, k| {
        s + &format!("{},0.2,-0.1\n", 0.3 * (k as f64 * 0.01).sin())
    });
    let g = write(&d.join("g.csv"), &gyro);
    // The same stamps as a plain column, after a pandas index and another stamp column with `;`,
    // and headerless.
    let plain = stamps
        .iter()
        .fold(String::from("t\n"), |s, x| s + &format!("{x}\n"));
    let indexed = stamps
        .iter()
        .enumerate()
        .fold(String::from(";timestamp;t\n"), |s, (i, x)| {
            s + &format!("{i};{};{x}\n", x + 123_456_789)
        });
    let bare = stamps
        .iter()
        .fold(String::new(), |s, x| s + &format!("{x}\n"));
    let mut outs = Vec::new();
    for (name, text, extra) in [
        ("plain", plain, &[][..]),
        ("indexed", indexed, &[][..]),
        ("bare", bare, &["--no-header"][..]),
    ] {
        let times = write(&d.join(format!("t-{name}.csv")), &text);
        let out = d.join(format!("q-{name}.csv"));
        let mut args = vec![
            "integrate",
            "--gyro",
            p(&g),
            "--times",
            p(&times),
            "--time-unit",
            "ns",
            "--precision",
            "f64",
            "--out",
            p(&out),
        ];
        args.extend(extra);
        if name == "bare" {
            // Headerless: the gyroscope file too.
            let bare_g = write(&d.join("g-bare.csv"), gyro.split_once('\n').unwrap().1);
            args[2] = p(&bare_g);
            ok(&run_cpu(&args));
            outs.push(crate::csv(&out));
            continue;
        }
        ok(&run_cpu(&args));
        outs.push(crate::csv(&out));
    }
    for (name, got) in ["indexed", "bare"].iter().zip(&outs[1..]) {
        assert_eq!(got.len(), n, "{name}");
        for (k, (a, b)) in outs[0].iter().zip(got).enumerate() {
            assert!(max_diff(a, b) < 1e-12, "{name} row {k}: {a:?} vs {b:?}");
        }
    }
    // Nanoseconds read as seconds: refused, naming the unit.
    let times = write(
        &d.join("t-plain2.csv"),
        &stamps
            .iter()
            .fold(String::from("t\n"), |s, x| s + &format!("{x}\n")),
    );
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--times",
        p(&times),
        "--out",
        p(&d.join("bad.csv")),
    ]));
    assert!(e.contains("--time-unit ns"), "{e}");
    // A TUM output cannot carry --times's stamps: refused.
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--times",
        p(&times),
        "--time-unit",
        "ns",
        "--dt",
        "0.01",
        "--force-dt",
        "--out",
        p(&d.join("q.tum")),
        "--format-out",
        "tum",
    ]));
    assert!(
        e.to_lowercase().contains("tum") || e.contains("time"),
        "{e}"
    );
}

#[test]
fn an_f32_track_of_epoch_stamps_counts_its_t_from_the_first_sample() {
    let d = dir("epoch-f32");
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..200u64 {
        log += &format!(
            "{},0.1,0.2,0.3,0,0,9.81\n",
            1_700_000_000_000_000_000u64 + k * 10_000_000
        );
    }
    let l = write(&d.join("log.csv"), &log);
    let out = d.join("track.csv");
    let o = run_cpu(&[
        "imu",
        "--input",
        p(&l),
        "--time-unit",
        "ns",
        "--precision",
        "f32",
        "--out",
        p(&out),
    ]);
    ok(&o);
    let note = String::from_utf8_lossy(&o.stderr);
    assert!(
        note.contains("t is written from the first sample"),
        "{note}"
    );
    let rows = crate::csv(&out);
    assert_eq!(rows.len(), 200);
    for (k, r) in rows.iter().enumerate() {
        assert!((r[0] - k as f64 * 0.01).abs() < 1e-6, "row {k}: t {}", r[0]);
    }
}
