//! The `quatflux` binary end to end: CSV in, CSV out, errors that name file, line and column,
//! nothing half written, inputs never overwritten.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quatflux"))
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quatflux-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(path: &Path, text: &str) -> PathBuf {
    std::fs::write(path, text).unwrap();
    path.to_path_buf()
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn table(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    (
        header,
        lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect(),
    )
}

fn close(got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= tol, "{got:?} vs {want:?}");
    }
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn rotate_answers_the_seed_example_and_inverts() {
    let d = dir("rotate");
    let s = (std::f64::consts::PI / 4.0).sin();
    let q = write(
        &d.join("q.csv"),
        &format!(
            "qx,qy,qz,qw\n{},{},{},{s}\n",
            2.0 / 3.0 * s,
            s / 3.0,
            2.0 / 3.0 * s
        ),
    );
    let v = write(&d.join("v.csv"), "x,y,z\n1,-1,3\n2,0,0\n");
    let out = d.join("out.csv");
    // One quaternion for two vectors: rotate_all.
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&v),
        "--out",
        p(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = table(&out);
    assert_eq!(header, "x,y,z");
    close(&rows[0], &[29.0 / 9.0, -5.0 / 9.0, 5.0 / 9.0], 1e-14);
    // And back with --inverse, in f32.
    let back = d.join("back.csv");
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&out),
        "--out",
        p(&back),
        "--inverse",
        "--precision",
        "f32",
    ]);
    assert!(o.status.success());
    let (_, rows) = table(&back);
    close(&rows[0], &[1.0, -1.0, 3.0], 1e-5);
    close(&rows[1], &[2.0, 0.0, 0.0], 1e-5);
}

#[test]
fn convert_euler_to_scalar_first_quaternions_and_back() {
    let d = dir("convert");
    let e = write(&d.join("e.csv"), "yaw,pitch,roll\n-60,90,30\n10,20,30\n");
    let q = d.join("q.csv");
    let o = run(&[
        "convert",
        "--from",
        "euler:ZYX",
        "--to",
        "quat",
        "--degrees",
        "--input",
        p(&e),
        "--out",
        p(&q),
        "--scalar-first",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = table(&q);
    assert_eq!(header, "qw,qx,qy,qz");
    // Seed example 4: 1/2 + i/2 + j/2 − k/2.
    close(&rows[0], &[0.5, 0.5, 0.5, -0.5], 1e-15);
    let back = d.join("back.csv");
    let o = run(&[
        "convert",
        "--from",
        "quat",
        "--to",
        "euler:ZYX",
        "--degrees",
        "--input",
        p(&q),
        "--out",
        p(&back),
        "--scalar-first",
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 2 rows are at gimbal lock"));
    let (header, rows) = table(&back);
    assert_eq!(header, "angle1_Z,angle2_Y,angle3_X");
    close(&rows[0], &[-90.0, 90.0, 0.0], 1e-6);
    close(&rows[1], &[10.0, 20.0, 30.0], 1e-12);
    // A matrix that is not quite orthogonal is projected, and the user is told.
    let m = write(
        &d.join("m.csv"),
        "m00,m01,m02,m10,m11,m12,m20,m21,m22\n1.01,0,0,0,1,0,0,0,1\n",
    );
    let mq = d.join("mq.csv");
    let o = run(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "quat",
        "--input",
        p(&m),
        "--out",
        p(&mq),
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("1 of 1 matrices were not orthogonal"));
    close(&table(&mq).1[0], &[0.0, 0.0, 0.0, 1.0], 1e-12);
}

#[test]
fn integrate_and_chain() {
    let d = dir("integrate");
    let g = write(&d.join("g.csv"), "gx,gy,gz\n0,0,1\n0,0,1\n0,0,1\n");
    let out = d.join("o.csv");
    // Start at −90° about z (a value that begins with a minus sign, in the --opt=value form).
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let initial = format!("--initial=0,0,{},{h}", -h);
    let o = run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.5",
        "--out",
        p(&out),
        &initial,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, rows) = table(&out);
    for (k, row) in rows.iter().enumerate() {
        let angle = -std::f64::consts::FRAC_PI_2 + 0.5 * (k + 1) as f64;
        close(
            row,
            &[0.0, 0.0, (angle / 2.0).sin(), (angle / 2.0).cos()],
            1e-15,
        );
    }
    // chain of two per row = compose.
    let c = write(
        &d.join("c.csv"),
        "ax,ay,az,aw,bx,by,bz,bw\n1,0,0,1,0,1,0,1\n",
    );
    let out = d.join("chain.csv");
    assert!(
        run(&["chain", "--quats", p(&c), "--out", p(&out)])
            .status
            .success()
    );
    // (0,1,0,1) ⊗ (1,0,0,1): the second applied after the first.
    close(&table(&out).1[0], &[1.0, 1.0, -1.0, 1.0], 1e-15);
}

#[test]
fn bad_input_names_file_line_and_column_and_writes_nothing() {
    let d = dir("bad");
    let q = write(&d.join("q.csv"), "qx,qy,qz,qw\n0,0,0,1\n0,0,0,1\n");
    let v = write(&d.join("v.csv"), "x,y,z\n1,2,3\n1,abc,3\n");
    let out = d.join("out.csv");
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&v),
        "--out",
        p(&out),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("v.csv: line 3 (data row 2), column y: \"abc\" is not a number"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written on error");
    // A zero quaternion: the file and line are named, and an existing output is left untouched.
    let zq = write(&d.join("zq.csv"), "qx,qy,qz,qw\n0,0,0,1\n0,0,0,0\n");
    let v = write(&d.join("v.csv"), "x,y,z\n1,2,3\n4,5,6\n");
    std::fs::write(&out, "previous content\n").unwrap();
    let o = run(&[
        "rotate",
        "--quats",
        p(&zq),
        "--vectors",
        p(&v),
        "--out",
        p(&out),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("zq.csv: line 3 (data row 2): quats has zero norm"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous content\n");
    // Wrong column count, ragged rows, unknown forms, bad dt.
    let two = write(&d.join("two.csv"), "a,b\n1,2\n");
    let err = String::from_utf8_lossy(
        &run(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&two),
            "--out",
            p(&out),
        ])
        .stderr,
    )
    .to_string();
    assert!(
        err.contains("two.csv: the header has 2 columns (a,b), but vectors need 3"),
        "{err}"
    );
    let ragged = write(&d.join("ragged.csv"), "x,y,z\n1,2,3\n1,2\n");
    let err = String::from_utf8_lossy(
        &run(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&ragged),
            "--out",
            p(&out),
        ])
        .stderr,
    )
    .to_string();
    assert!(
        err.contains("ragged.csv") && err.contains("line 3"),
        "{err}"
    );
    let o = run(&[
        "convert",
        "--from",
        "euler:ZZY",
        "--to",
        "quat",
        "--input",
        p(&v),
        "--out",
        p(&out),
    ]);
    assert!(
        !o.status.success()
            && String::from_utf8_lossy(&o.stderr).contains("invalid Euler sequence \"ZZY\"")
    );
    let o = run(&["integrate", "--gyro", p(&v), "--dt", "0", "--out", p(&out)]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("invalid dt"));
}

#[test]
fn an_input_is_never_overwritten() {
    let d = dir("overwrite");
    let q = write(&d.join("q.csv"), "qx,qy,qz,qw\n0,0,0,1\n");
    let v = write(&d.join("v.csv"), "x,y,z\n1,2,3\n");
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&v),
        "--out",
        p(&v),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is also an input"));
    assert_eq!(std::fs::read_to_string(&v).unwrap(), "x,y,z\n1,2,3\n");
}

#[test]
fn every_subcommand_has_help_with_an_example() {
    for sub in ["rotate", "compose", "chain", "integrate", "convert"] {
        let o = run(&[sub, "--help"]);
        assert!(o.status.success());
        assert!(
            String::from_utf8_lossy(&o.stdout).contains(&format!("quatflux {sub} ")),
            "{sub} --help shows an example"
        );
    }
}

#[test]
fn backend_choice_gpu_and_cpu_give_the_same_rotation() {
    let d = dir("backend");
    let s = (std::f64::consts::PI / 4.0).sin();
    let q = write(
        &d.join("q.csv"),
        &format!(
            "qx,qy,qz,qw\n{},{},{},{s}\n",
            2.0 / 3.0 * s,
            s / 3.0,
            2.0 / 3.0 * s
        ),
    );
    let v = write(&d.join("v.csv"), "x,y,z\n1,-1,3\n2,0,0\n");
    let want = [29.0 / 9.0, -5.0 / 9.0, 5.0 / 9.0];
    for backend in ["cpu", "auto", "gpu"] {
        let out = d.join(format!("out_{backend}.csv"));
        let o = bin()
            .args([
                "rotate",
                "--quats",
                p(&q),
                "--vectors",
                p(&v),
                "--out",
                p(&out),
                "--precision",
                "f32",
                "--backend",
                backend,
            ])
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        if backend == "gpu" && !o.status.success() && err.contains("no GPU adapter") {
            assert!(
                std::env::var("QUATFLUX_REQUIRE_GPU").as_deref() != Ok("1"),
                "QUATFLUX_REQUIRE_GPU=1: {err}"
            );
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "*** SKIPPED: --backend gpu, no GPU adapter ***"
            );
            continue;
        }
        assert!(o.status.success(), "--backend {backend}: {err}");
        if backend == "gpu" {
            assert!(
                err.contains("quatflux: GPU: "),
                "the adapter is reported: {err}"
            );
        }
        close(&table(&out).1[0], &want, 2e-6);
    }
    // f64 has no GPU kernels: asking for both is a clear error.
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&v),
        "--out",
        p(&d.join("x.csv")),
        "--backend",
        "gpu",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--precision f64 runs on the CPU engine"));
}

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
    let bad = write(&d.join("bad.csv"), "t,gx,gy,ax,ay,az\n0,0,0,0,0,9.8\n");
    let err = String::from_utf8_lossy(
        &run(&[
            "imu",
            "--input",
            p(&bad),
            "--dt",
            "0.01",
            "--out",
            p(&d.join("x.csv")),
        ])
        .stderr,
    )
    .to_string();
    assert!(
        err.contains("no column \"gz\"") && err.contains("--columns"),
        "{err}"
    );
    let uneven = write(
        &d.join("uneven.csv"),
        "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n0.03,0,0,0,0,0,9.8\n",
    );
    let err = String::from_utf8_lossy(
        &run(&["imu", "--input", p(&uneven), "--out", p(&d.join("x.csv"))]).stderr,
    )
    .to_string();
    assert!(
        err.contains("uneven.csv: line 3") && err.contains("constant rate"),
        "{err}"
    );
    let nan = write(
        &d.join("nan.csv"),
        "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,nan,9.8\n",
    );
    let err = String::from_utf8_lossy(
        &run(&["imu", "--input", p(&nan), "--out", p(&d.join("x.csv"))]).stderr,
    )
    .to_string();
    assert!(
        err.contains("nan.csv: line 3 (data row 2): accel is not finite"),
        "{err}"
    );
    assert!(!d.join("x.csv").exists());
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
fn bench_writes_checked_records_as_json() {
    let d = dir("bench");
    let json = d.join("bench.json");
    let o = run(&[
        "bench",
        "--sizes",
        "1024,4096",
        "--reps",
        "2",
        "--ops",
        "rotate_each,compose_each,integrate,imu",
        "--backends",
        "cpu",
        "--json",
        p(&json),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("copy bandwidth") && stdout.contains("rotate_each"),
        "{stdout}"
    );
    let records: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let records = records.as_array().unwrap();
    assert_eq!(records.len(), 2 * 4);
    for r in records {
        for key in [
            "op",
            "backend",
            "adapter",
            "n",
            "median_s",
            "elements_per_s",
            "bytes_per_element",
            "gb_per_s",
            "copy_gb_per_s",
        ] {
            assert!(r.get(key).is_some(), "record lacks {key}: {r}");
        }
        let (n, median) = (r["n"].as_f64().unwrap(), r["median_s"].as_f64().unwrap());
        assert!(
            median > 0.0
                && (r["elements_per_s"].as_f64().unwrap() - n / median).abs() < 1e-6 * n / median
        );
        assert!(r["copy_gb_per_s"].as_f64().unwrap() > 0.0);
    }
    let err = String::from_utf8_lossy(
        &run(&[
            "bench",
            "--ops",
            "nope",
            "--backends",
            "cpu",
            "--sizes",
            "16",
        ])
        .stderr,
    )
    .to_string();
    assert!(err.contains("unknown operation \"nope\""), "{err}");
}
