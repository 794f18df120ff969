//! `quatflux imu`: a log reprocessed into the earth frame, the sample log's known motion, the
//! orientation filters through the command.

use std::path::Path;

use crate::{
    Refused, bin, check_refused, close, csv, dir, err, max_diff, ok, p, run, run_cpu, table, write,
};

/// Logs `imu` must refuse, each named in the message with what is wrong.
const BAD_LOGS: &[Refused] = &[
    Refused {
        name: "a missing column",
        files: &[("bad.csv", "t,gx,gy,ax,ay,az\n0,0,0,0,0,9.8\n")],
        args: &[
            "imu",
            "--input",
            "{d}/bad.csv",
            "--dt",
            "0.01",
            "--out",
            "{d}/out.csv",
        ],
        want: &["no column \"gz\"", "--columns"],
    },
    Refused {
        name: "a time that does not increase",
        files: &[(
            "still.csv",
            "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n",
        )],
        args: &["imu", "--input", "{d}/still.csv", "--out", "{d}/out.csv"],
        want: &["still.csv: line 4", "does not increase"],
    },
    Refused {
        name: "--dt with uneven time stamps",
        files: &[(
            "uneven.csv",
            "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n0.03,0,0,0,0,0,9.8\n",
        )],
        args: &[
            "imu",
            "--input",
            "{d}/uneven.csv",
            "--dt",
            "0.01",
            "--out",
            "{d}/out.csv",
        ],
        want: &["uneven.csv: line 2", "not evenly spaced", "--force-dt"],
    },
    Refused {
        name: "a sample that is not finite",
        files: &[(
            "nan.csv",
            "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,nan,9.8\n",
        )],
        args: &["imu", "--input", "{d}/nan.csv", "--out", "{d}/out.csv"],
        want: &["nan.csv: line 3 (data row 2): accel is not finite"],
    },
    Refused {
        name: "a t column in milliseconds",
        files: &[(
            "ms.csv",
            "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n20,0,0,0,0,0,9.8\n40,0,0,0,0,0,9.8\n",
        )],
        args: &["imu", "--input", "{d}/ms.csv", "--out", "{d}/out.csv"],
        want: &["time step is 20 s", "is that t in ms? give --time-unit ms"],
    },
    Refused {
        name: "a --dt that is not in seconds",
        files: &[("g.csv", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n")],
        args: &[
            "imu",
            "--input",
            "{d}/g.csv",
            "--dt",
            "20",
            "--out",
            "{d}/out.csv",
        ],
        want: &["--dt 20 s is outside [1 µs, 10 s]: --dt is in seconds"],
    },
];

#[test]
fn imu_reprocesses_a_log_into_the_earth_frame() {
    let d = dir("imu");
    // A sensor tilted 30° about x, still, moving at constant velocity v0 (given): a = 0, p = v0·t.
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let g = 9.80665;
    // The accelerometer reads R(q)ᵀ·(0, 0, g) and the magnetometer R(q)ᵀ·m in the sensor frame.
    let body = |v: [f64; 3]| [v[0], c * v[1] + s * v[2], -s * v[1] + c * v[2]];
    let (a, m) = (body([0.0, 0.0, g]), body([0.2, 0.4, -0.3]));
    let mut log = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..400 {
        log += &format!(
            "{},0,0,0,{},{},{},{},{},{}\n",
            0.01 * k as f64,
            a[0],
            a[1],
            a[2],
            m[0],
            m[1],
            m[2]
        );
    }
    let input = write(&d.join("log.csv"), &log);
    let out = d.join("track.csv");
    let half = (15f64.to_radians().sin(), 15f64.to_radians().cos());
    let initial = format!("--initial={},0,0,{}", half.0, half.1);
    let o = run(&[
        "imu",
        "--input",
        p(&input),
        "--out",
        p(&out),
        &initial,
        "--v0=-0.3,0,1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = table(&out);
    assert_eq!(header, "t,qx,qy,qz,qw,ax,ay,az,vx,vy,vz,px,py,pz,mx,my,mz");
    assert_eq!(rows.len(), 400);
    for (k, r) in rows.iter().enumerate() {
        let t = 0.01 * k as f64;
        assert!((r[0] - t).abs() < 1e-12);
        close(&r[5..8], &[0.0, 0.0, 0.0], 1e-12); // earth-frame linear acceleration
        close(&r[8..11], &[-0.3, 0.0, 1.0], 1e-12);
        close(&r[11..14], &[-0.3 * t, 0.0, t], 1e-11);
        close(&r[14..17], &[0.2, 0.4, -0.3], 1e-12); // earth-frame magnetic field
    }
    // Separate files, f32 on the chosen engine, NED: the level sensor reads −g on z.
    let a_ned = write(
        &d.join("a.csv"),
        &format!("ax,ay,az\n{}", "0,0,-9.80665\n".repeat(100)),
    );
    let g_ned = write(
        &d.join("g.csv"),
        &format!("gx,gy,gz\n{}", "0,0,0\n".repeat(100)),
    );
    let out2 = d.join("ned.csv");
    let o = bin()
        .args([
            "imu",
            "--gyro",
            p(&g_ned),
            "--accel",
            p(&a_ned),
            "--dt",
            "0.01",
            "--frame",
            "ned",
            "--out",
            p(&out2),
            "--precision",
            "f32",
        ])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = table(&out2);
    assert_eq!(header, "t,qx,qy,qz,qw,ax,ay,az,vx,vy,vz,px,py,pz");
    assert!(rows.iter().all(|r| r[5..14].iter().all(|x| x.abs() < 1e-5)));
    // Errors: a missing column, uneven time stamps, a bad sample named by line and column.
    check_refused("imu-bad", BAD_LOGS, &[]);
    // Renamed columns through --columns.
    let renamed = write(
        &d.join("renamed.csv"),
        "time,GyroX,gy,gz,AccX,ay,az\n0,0,0,0,0,0,9.80665\n0.5,0,0,0,0,0,9.80665\n",
    );
    let o = run(&[
        "imu",
        "--input",
        p(&renamed),
        "--columns",
        "t=time,gx=GyroX,ax=AccX",
        "--out",
        p(&d.join("r.csv")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!((table(&d.join("r.csv")).1[1][0] - 0.5).abs() < 1e-12);
}

#[test]
fn the_sample_log_gives_back_its_known_motion() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let truth = csv(&root.join("data/sample_imu_truth.csv"));
    let d = dir("sample");
    // (precision, orientation, velocity m/s, position m, magnetic field µT) bounds over 60 s.
    for (precision, bq, bv, bp, bm) in [
        ("f64", 1e-9, 1e-5, 1e-4, 1e-9),
        ("f32", 1e-5, 1e-3, 1e-2, 1e-3),
    ] {
        let out = d.join(format!("track-{precision}.csv"));
        ok(&run_cpu(&[
            "imu",
            "--input",
            p(&root.join("data/sample_imu.csv")),
            "--out",
            p(&out),
            "--precision",
            precision,
        ]));
        let track = csv(&out);
        assert_eq!(track.len(), truth.len());
        for (got, want) in track.iter().zip(&truth) {
            assert!((got[0] - want[0]).abs() < 1e-9, "t");
            let q = max_diff(&got[1..5], &want[1..5]).min(max_diff(
                &got[1..5].iter().map(|x| -x).collect::<Vec<_>>(),
                &want[1..5],
            ));
            assert!(
                q < bq,
                "{precision} t = {}: orientation off by {q}",
                want[0]
            );
            assert!(
                max_diff(&got[8..11], &want[5..8]) < bv,
                "{precision} t = {}: velocity",
                want[0]
            );
            assert!(
                max_diff(&got[11..14], &want[8..11]) < bp,
                "{precision} t = {}: position",
                want[0]
            );
            assert!(
                max_diff(&got[14..17], &[0.0, 22.0, -42.0]) < bm,
                "{precision}: magnetic field"
            );
        }
    }
}

#[test]
fn imu_with_an_orientation_filter_tracks_a_turning_sensor() {
    use glam::{DQuat, DVec3};
    // A turning sensor with noise and a gyro bias (tests/common), as a CSV log.
    let bias = DVec3::new(0.005, -0.004, 0.003);
    let rec = crate::common::filter_recording(6000, 0.01, 0.0, bias, (0.01, 0.05, 0.5), 3);
    let d = dir("filter");
    let log = d.join("log.csv");
    let mut text = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..rec.gyro.len() {
        let (g, a, m) = (rec.gyro[k], rec.accel[k], rec.mag[k]);
        text += &format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            k as f64 * 0.01,
            g.x,
            g.y,
            g.z,
            a.x,
            a.y,
            a.z,
            m.x,
            m.y,
            m.z
        );
    }
    std::fs::write(&log, text).unwrap();
    let q0 = rec.truth[0];
    let initial = format!("--initial={},{},{},{}", q0.x, q0.y, q0.z, q0.w);
    for (orientation, gains) in [
        ("madgwick", vec!["--beta", "0.1"]),
        ("mahony", vec!["--kp", "0.5", "--ki", "0.1"]),
    ] {
        let mut tracks = Vec::new();
        for chunk in ["100000", "7"] {
            let out = d.join(format!("{orientation}-{chunk}.csv"));
            let mut args = vec![
                "imu",
                "--input",
                p(&log),
                "--out",
                p(&out),
                "--orientation",
                orientation,
                &initial,
                "--chunk-rows",
                chunk,
            ];
            args.extend(&gains);
            ok(&run_cpu(&args));
            tracks.push(csv(&out));
        }
        let track = &tracks[0];
        assert_eq!(track.len(), 6000);
        // After 20 s: tilt < 1°, heading < 2° (the known answer, through the command).
        for (row, truth) in track.iter().zip(&rec.truth).skip(2000) {
            let q = DQuat::from_xyzw(row[1], row[2], row[3], row[4]);
            let (t, h) = (
                crate::common::tilt_error(*truth, q).to_degrees(),
                crate::common::heading_error(*truth, q).to_degrees(),
            );
            assert!(
                t < 1.0 && h < 2.0,
                "{orientation}: tilt {t}°, heading {h}° at t = {}",
                row[0]
            );
        }
        // The filter state crosses 7-row chunks exactly (f64).
        for (a, b) in tracks[0].iter().zip(&tracks[1]) {
            assert!(
                max_diff(&a[1..5], &b[1..5]) < 1e-12,
                "{orientation}: {a:?} vs {b:?}"
            );
            assert!(max_diff(a, b) < 1e-6, "{orientation}: {a:?} vs {b:?}");
        }
    }
    // Separate files work too, and a bad sample is named in its file.
    let g = d.join("g.csv");
    let a = d.join("a.csv");
    std::fs::write(&g, "gx,gy,gz\n0,0,0\n0,0,0\nnan,0,0\n").unwrap();
    std::fs::write(&a, "ax,ay,az\n0,0,9.8\n0,0,9.8\n0,0,9.8\n").unwrap();
    let e = err(&run_cpu(&[
        "imu",
        "--gyro",
        p(&g),
        "--accel",
        p(&a),
        "--dt",
        "0.01",
        "--out",
        p(&d.join("x.csv")),
        "--orientation",
        "mahony",
    ]));
    assert!(
        e.contains("g.csv: line 4 (data row 3): gyro is not finite"),
        "{e}"
    );
}

/// The per-sample rules written out in f64 over a log of `t` (s), gyro (rad/s), accel (m/s²):
/// rows of q (x, y, z, w), a, v, p.
fn per_sample_track(t: &[f64], gyro: &[[f64; 3]], accel: &[[f64; 3]]) -> Vec<[f64; 13]> {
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

#[test]
fn jittered_nanosecond_stamps_give_each_sample_its_own_step() {
    let d = dir("jitter");
    let n = 2000usize;
    // ±20 % jitter around 10 ms, epoch nanoseconds; gyro in °/s, accelerometer in g.
    let mut stamps = vec![1_700_000_000_000_000_000i64];
    for k in 1..n {
        let jitter = ((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0;
        stamps.push(stamps[k - 1] + (10_000_000.0 * (1.0 + 0.2 * jitter)).round() as i64);
    }
    let t: Vec<f64> = stamps
        .iter()
        .map(|s| (s - stamps[0]) as f64 * 1e-9)
        .collect();
    let gyro_dps = |s: f64| [20.0 * (0.7 * s).sin(), 10.0, 30.0 * (1.3 * s).cos() - 5.0];
    let accel_g = |s: f64| [0.05 * s.cos(), -0.02, 1.0 + 0.01 * (2.0 * s).sin()];
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..n {
        let (g, a) = (gyro_dps(t[k]), accel_g(t[k]));
        log += &format!(
            "{},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            stamps[k], g[0], g[1], g[2], a[0], a[1], a[2]
        );
    }
    let input = write(&d.join("log.csv"), &log);
    let gyro: Vec<[f64; 3]> = t
        .iter()
        .map(|&s| gyro_dps(s).map(|x| x * (std::f64::consts::PI / 180.0)))
        .collect();
    let accel: Vec<[f64; 3]> = t.iter().map(|&s| accel_g(s).map(|x| x * 9.80665)).collect();
    let want = per_sample_track(&t, &gyro, &accel);
    // f64 within 1e-9 (relative to each vector's size); f32 within the library's f32 bounds.
    for (precision, bounds) in [("f64", [1e-9; 4]), ("f32", [2e-4, 2e-3, 1e-2, 3e-2])] {
        let out = d.join(format!("{precision}.csv"));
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
            precision,
            "--chunk-rows",
            "333",
        ]);
        ok(&o);
        let note = String::from_utf8_lossy(&o.stderr);
        assert!(note.contains("each sample's own step"), "{note}");
        let rows = csv(&out);
        assert_eq!(rows.len(), n);
        let mut worst = [0.0f64; 4];
        for (k, (got, want)) in rows.iter().zip(&want).enumerate() {
            // t as written: the first stamp in seconds plus the exact offset.
            // (f32 output holds an epoch time to 128 s only: checked in f64.)
            if precision == "f64" {
                assert!((got[0] - (1.7e9 + t[k])).abs() < 1e-6, "t row {k}");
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
                "{precision} {name}: {:e} (bound {:e})",
                worst[i],
                bounds[i]
            );
        }
    }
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
    assert!(note.contains("the first at line 22"), "{note}");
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
fn uneven_stamps_on_the_gpu_backend_run_on_the_cpu_engine_with_a_note() {
    let d = dir("jitter-gpu");
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    let mut t = 0.0;
    for k in 0..300 {
        t += 0.01 * (1.0 + 0.2 * (((k * 7919 + 13) % 1000) as f64 / 500.0 - 1.0));
        log += &format!("{t},0.1,0.2,0.3,0,0.1,9.8\n");
    }
    let input = write(&d.join("log.csv"), &log);
    let (gpu, cpu) = (d.join("gpu.csv"), d.join("cpu.csv"));
    let args = |backend: &'static str, out: &Path| {
        run(&[
            "imu",
            "--input",
            p(&input),
            "--out",
            p(out),
            "--precision",
            "f32",
            "--backend",
            backend,
            "--chunk-rows",
            "100",
        ])
    };
    let o = args("gpu", &gpu);
    if String::from_utf8_lossy(&o.stderr).contains("no GPU adapter found") {
        // No adapter here: the CPU engine's run is the other tests'.
        return;
    }
    ok(&o);
    let note = String::from_utf8_lossy(&o.stderr);
    assert!(
        note.contains("on the CPU engine (the GPU kernels take one even step)"),
        "{note}"
    );
    ok(&args("cpu", &cpu));
    assert_eq!(csv(&gpu), csv(&cpu));
}
