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
        want: &["still.csv: line 4 (data row 3), column t: t 0.01 s does not increase"],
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
        want: &[
            "uneven.csv: line 2 (data row 1), column t: t is not evenly spaced",
            "--force-dt",
        ],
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
