//! Streaming in chunks: state carried across chunks, the same output whatever the chunk size,
//! interrupts and the progress bar.

use crate::{bin, csv, dir, f64_bytes, max_diff, npy, ok, only, p, run_cpu};
use std::process::Command;

fn sensor_log(n: usize) -> String {
    // A smooth rotation about a tilted axis with changing rate, and a moving accelerometer.
    let mut s = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..n {
        let t = k as f64 * 0.01;
        let (gx, gy, gz) = (0.3 * (0.7 * t).sin(), 0.2, 0.5 * (0.3 * t).cos());
        let (ax, ay, az) = (
            (1.1 * t).sin(),
            0.2 * (0.4 * t).cos(),
            9.80665 + 0.1 * t.sin(),
        );
        s += &format!("{t},{gx},{gy},{gz},{ax},{ay},{az},0.2,0.1,-0.4\n");
    }
    s
}

#[test]
fn integrate_and_imu_carry_their_state_across_chunks() {
    let d = dir("carry");
    let log = d.join("log.csv");
    std::fs::write(&log, sensor_log(1000)).unwrap();
    let g = d.join("g.csv");
    let text = std::fs::read_to_string(&log).unwrap();
    let gyro: String = text
        .lines()
        .map(|l| l.split(',').skip(1).take(3).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(&g, gyro).unwrap();
    for precision in ["f64", "f32"] {
        let whole = d.join(format!("whole-{precision}.csv"));
        let parts = d.join(format!("parts-{precision}.csv"));
        for (out, chunk) in [(&whole, "1000000"), (&parts, "7")] {
            ok(&run_cpu(&[
                "imu",
                "--input",
                p(&log),
                "--out",
                p(out),
                "--chunk-rows",
                chunk,
                "--precision",
                precision,
            ]));
        }
        let (a, b) = (csv(&whole), csv(&parts));
        assert_eq!(a.len(), 1000);
        assert_eq!(b.len(), a.len(), "{precision}: chunked imu rows");
        // f64: rounding only; f32: the chunk seams re-round the carried state (velocities ~10 m/s,
        // positions ~50 m here).
        let tol = if precision == "f64" { 1e-9 } else { 2e-3 };
        for (ra, rb) in a.iter().zip(&b) {
            assert!(max_diff(ra, rb) < tol, "{precision}: {ra:?} vs {rb:?}");
        }
        let whole = d.join(format!("qwhole-{precision}.csv"));
        let parts = d.join(format!("qparts-{precision}.csv"));
        for (out, chunk) in [(&whole, "1000000"), (&parts, "7")] {
            ok(&run_cpu(&[
                "integrate",
                "--gyro",
                p(&g),
                "--dt",
                "0.01",
                "--out",
                p(out),
                "--chunk-rows",
                chunk,
                "--precision",
                precision,
            ]));
        }
        let tol = if precision == "f64" { 1e-12 } else { 1e-5 };
        let (a, b) = (csv(&whole), csv(&parts));
        assert_eq!(a.len(), 1000, "{precision}: integrate rows");
        assert_eq!(b.len(), a.len(), "{precision}: chunked integrate rows");
        for (ra, rb) in a.iter().zip(&b) {
            assert!(max_diff(ra, rb) < tol, "{precision}: {ra:?} vs {rb:?}");
        }
    }
}

#[test]
fn chunked_runs_write_what_one_chunk_writes() {
    let d = dir("chunks");
    let v = d.join("v.csv");
    let q = d.join("q.csv");
    let (mut vt, mut qt) = (String::from("x,y,z\n"), String::from("qx,qy,qz,qw\n"));
    for i in 0..1001 {
        let f = i as f64;
        vt += &format!("{},{},{}\n", f.sin(), f.cos(), 0.5 * f);
        qt += &format!("{},{},{},{}\n", (0.3 * f).sin(), 0.2, (0.7 * f).cos(), 1.0);
    }
    std::fs::write(&v, vt).unwrap();
    std::fs::write(&q, qt).unwrap();
    for chunk in ["1", "10", "1000", "1001", "5000"] {
        let out = d.join(format!("o{chunk}.npy"));
        ok(&run_cpu(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(&out),
            "--chunk-rows",
            chunk,
        ]));
        let out = d.join(format!("e{chunk}.csv"));
        ok(&run_cpu(&[
            "convert",
            "--from",
            "quat",
            "--to",
            "euler:zyx",
            "--input",
            p(&q),
            "--out",
            p(&out),
            "--chunk-rows",
            chunk,
        ]));
    }
    // An output gets an ordinary file's permissions, as a file the user made there would.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::File::create(d.join("plain")).unwrap();
        let mode = |f: &str| std::fs::metadata(d.join(f)).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode("o1.npy"), mode("plain"));
        assert_eq!(mode("e1.csv"), mode("plain"));
    }
    let (_, shape, first) = npy(&d.join("o1.npy"));
    assert_eq!(shape, vec![1001, 3]);
    for chunk in ["10", "1000", "1001", "5000"] {
        assert_eq!(
            npy(&d.join(format!("o{chunk}.npy"))).2,
            first,
            "--chunk-rows {chunk}"
        );
        assert_eq!(
            std::fs::read(d.join(format!("e{chunk}.csv"))).unwrap(),
            std::fs::read(d.join("e1.csv")).unwrap()
        );
    }
}

#[test]
fn an_interrupt_leaves_no_output_and_no_temporary_file() {
    let d = dir("interrupt");
    let v = d.join("v.f64");
    let n = 4_000_000usize;
    let values: Vec<f64> = (0..3 * n).map(|i| (i % 97) as f64).collect();
    std::fs::write(&v, f64_bytes(&values)).unwrap();
    let q = d.join("q.csv");
    std::fs::write(&q, "qx,qy,qz,qw\n0,0,1,1\n").unwrap();
    let out = d.join("o.csv");
    let child = bin()
        .args([
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(&out),
            "--chunk-rows",
            "1000",
        ])
        .args(["--backend", "cpu"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it is writing (its temporary file exists), then Ctrl-C.
    let start = std::time::Instant::now();
    loop {
        let writing = std::fs::read_dir(&d).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".partial")
        });
        if writing {
            break;
        }
        assert!(
            start.elapsed().as_secs() < 60,
            "the run never started writing"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    // The shell's own `kill`: no separate binary needed.
    let status = Command::new("sh")
        .args(["-c", &format!("kill -INT {}", child.id())])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
    only(&d, &["v.f64", "q.csv"]);
    // Its input is ~90 MB: not left behind in the temporary folder.
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn progress_is_drawn_on_a_terminal_only() {
    let d = dir("progress");
    let v = d.join("v.csv");
    let mut text = String::from("x,y,z\n");
    for i in 0..200_000 {
        text += &format!("{i},1,2\n");
    }
    std::fs::write(&v, text).unwrap();
    let q = d.join("q.csv");
    std::fs::write(&q, "qx,qy,qz,qw\n0,0,1,1\n").unwrap();
    let cmd = |out: &str, extra: &str| {
        format!(
            "{} rotate --quats {} --vectors {} --out {} --backend cpu --chunk-rows 1000 {extra}",
            env!("CARGO_BIN_EXE_quatflux"),
            p(&q),
            p(&v),
            p(&d.join(out))
        )
    };
    // Not a terminal: no bar.
    let o = Command::new("sh")
        .args(["-c", &cmd("a.csv", "")])
        .output()
        .unwrap();
    ok(&o);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("rows/s"));
    // A terminal (`script` gives the command a pseudo-terminal): a bar with rows/s.
    let Ok(o) = Command::new("script")
        .args(["-qec", &cmd("b.csv", ""), "/dev/null"])
        .output()
    else {
        eprintln!("SKIPPED: no `script` command to make a terminal");
        return;
    };
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("rows/s"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = Command::new("script")
        .args(["-qec", &cmd("c.csv", "--quiet"), "/dev/null"])
        .output()
        .unwrap();
    ok(&o);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("rows/s"));
    assert_eq!(
        std::fs::read(d.join("a.csv")).unwrap(),
        std::fs::read(d.join("b.csv")).unwrap()
    );
}
