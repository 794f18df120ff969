//! Standard input for every input of every command, read as its file would be; the inputs read
//! twice (the IMU log and `--times`, whose integer timestamps are read a second time, exactly)
//! spooled into a temporary file that is removed whatever the outcome, and a large NPY read once.

use std::io::Write;
use std::path::Path;
use std::process::{Output, Stdio};

use crate::{bin, dir, ok, p, run_cpu, write};

/// Runs the command on the CPU engine with `input` on its standard input and `tmp` as its
/// temporary folder (`TMPDIR`).
fn piped_in(args: &[&str], input: &[u8], tmp: &Path) -> Output {
    let mut child = bin()
        .args(args)
        .args(["--backend", "cpu", "--quiet"])
        .env("TMPDIR", tmp)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_vec();
    // Written from a thread, so that a child that stops reading cannot block the test.
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    out
}

/// Arguments as the command takes them.
fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

/// The spools left in folder `d` (the command may make its runtime folder there too).
fn left(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with(".quatflux-stdin-"))
        .collect()
}

/// `n` samples of a jittered log in epoch nanoseconds (beyond 2^53: read exactly only as
/// integers): the stamps, the gyroscope rows, the accelerometer rows, as CSV lines.
fn log(n: usize) -> (Vec<String>, Vec<String>, Vec<String>) {
    let mut t = 1_700_000_000_000_000_000i64;
    let (mut stamps, mut gyro, mut accel) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..n {
        let jitter = ((k * 7919 + 13) % 1000) as i64 - 500;
        t += 10_000_000 + jitter * 4000;
        let s = k as f64 * 0.01;
        stamps.push(t.to_string());
        gyro.push(format!("{},{},{}", 0.3 * s.sin(), 0.1, 0.5 * s.cos()));
        accel.push(format!(
            "{},{},{}",
            0.2 * s.cos(),
            -0.1,
            9.8 + 0.05 * s.sin()
        ));
    }
    (stamps, gyro, accel)
}

/// A CSV file of `header` then `rows`.
fn table(header: &str, rows: &[String]) -> String {
    let mut text = format!("{header}\n");
    for r in rows {
        text.push_str(r);
        text.push('\n');
    }
    text
}

#[test]
fn an_imu_log_on_standard_input_is_spooled_and_read_as_from_a_file() {
    let d = dir("spool-imu");
    let tmp = d.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let (stamps, gyro, accel) = log(500);
    let rows: Vec<String> = (0..stamps.len())
        .map(|k| format!("{},{},{}", stamps[k], gyro[k], accel[k]))
        .collect();
    let text = table("t,gx,gy,gz,ax,ay,az", &rows);
    let file = write(&d.join("log.csv"), &text);
    let (want, got) = (d.join("want.csv"), d.join("got.csv"));
    let args = |input: &str, out: &Path| -> Vec<String> {
        [
            "imu",
            "--input",
            input,
            "--time-unit",
            "ns",
            "--out",
            p(out),
            // Chunks of 64 rows (the rows cross many reads of the pipe), in both runs alike.
            "--chunk-rows",
            "64",
        ]
        .map(String::from)
        .to_vec()
    };
    let a = args(p(&file), &want);
    ok(&run_cpu(&strs(&a)));
    let mut a = args("-", &got);
    a.extend(["--format-in", "csv"].map(String::from));
    let o = piped_in(&strs(&a), text.as_bytes(), &tmp);
    ok(&o);
    let want = std::fs::read_to_string(&want).unwrap();
    assert_eq!(std::fs::read_to_string(&got).unwrap(), want);
    assert_eq!(want.lines().count(), 501, "a header and every sample");
    assert_eq!(left(&tmp), Vec::<String>::new(), "the spool is removed");
    // A bad stamp is named in standard input's own lines, and the spool removed too.
    let bad = text.replacen(&stamps[299], &format!("{}.5", stamps[299]), 1);
    let o = piped_in(&strs(&a), bad.as_bytes(), &tmp);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("standard input: line 301 (data row 300), column t: \"")
            && e.contains("is not an integer"),
        "{e}"
    );
    assert_eq!(
        left(&tmp),
        Vec::<String>::new(),
        "the spool is removed after an error"
    );
    // A temporary folder that cannot take the copy is refused, naming the fix.
    let gone = d.join("no-such-folder");
    let o = piped_in(&strs(&a), text.as_bytes(), &gone);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    let want = format!("standard input: cannot make its copy in {}", p(&gone));
    assert!(e.contains(&want), "{e}");
    assert!(
        e.contains("set TMPDIR to a folder with room, or save the input to a file"),
        "{e}"
    );
}

#[test]
fn times_on_standard_input_are_spooled_for_integrate_and_imu() {
    let d = dir("spool-times");
    let tmp = d.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let (stamps, gyro, accel) = log(300);
    let t = table("t", &stamps);
    let (tf, gf, af) = (
        write(&d.join("t.csv"), &t),
        write(&d.join("g.csv"), &table("gx,gy,gz", &gyro)),
        write(&d.join("a.csv"), &table("ax,ay,az", &accel)),
    );
    let (want, got) = (d.join("want.csv"), d.join("got.csv"));
    let unit = ["--time-unit", "ns", "--format-in", "csv"];
    // integrate: --times from a file, then from standard input.
    let integrate = |times: &str, out: &Path| -> Vec<String> {
        let mut a = vec![
            "integrate",
            "--gyro",
            p(&gf),
            "--times",
            times,
            "--out",
            p(out),
        ];
        a.extend(unit);
        a.into_iter().map(String::from).collect()
    };
    ok(&run_cpu(&strs(&integrate(p(&tf), &want))));
    ok(&piped_in(&strs(&integrate("-", &got)), t.as_bytes(), &tmp));
    assert_eq!(std::fs::read(&got).unwrap(), std::fs::read(&want).unwrap());
    assert_eq!(left(&tmp), Vec::<String>::new(), "the spool is removed");
    // imu with one file per sensor: --times, then --gyro, then --accel from standard input.
    let imu = |times: &str, gyro: &str, accel: &str, out: &Path| -> Vec<String> {
        let mut a: Vec<String> = ["imu", "--gyro", gyro, "--accel", accel, "--times", times]
            .map(String::from)
            .to_vec();
        a.extend(["--out", p(out)].map(String::from));
        a.extend(unit.map(String::from));
        a
    };
    let want_imu = d.join("want-imu.csv");
    let a = imu(p(&tf), p(&gf), p(&af), &want_imu);
    ok(&run_cpu(&strs(&a)));
    let want_imu = std::fs::read(&want_imu).unwrap();
    for (which, input) in [
        ("times", t.clone()),
        ("gyro", std::fs::read_to_string(&gf).unwrap()),
        ("accel", std::fs::read_to_string(&af).unwrap()),
    ] {
        let args = match which {
            "times" => imu("-", p(&gf), p(&af), &got),
            "gyro" => imu(p(&tf), "-", p(&af), &got),
            _ => imu(p(&tf), p(&gf), "-", &got),
        };
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(&piped_in(&args, input.as_bytes(), &tmp));
        assert_eq!(std::fs::read(&got).unwrap(), want_imu, "--{which} -");
        assert_eq!(
            left(&tmp),
            Vec::<String>::new(),
            "--{which} -: nothing left"
        );
    }
    // An NPY of times is spooled as a CSV is (an array of integers is read a second time,
    // exactly), and the spool removed.
    let secs: Vec<f64> = (0..300)
        .map(|k| k as f64 * 0.01 + (k % 3) as f64 * 1e-4)
        .collect();
    let tn = d.join("t.npy");
    crate::write_npy(&tn, "<f8", "(300, 1)", &crate::f64_bytes(&secs));
    let integrate = |times: &str, out: &Path| -> Vec<String> {
        let a = [p(&gf), times, p(out)];
        let a = [
            "integrate",
            "--gyro",
            a[0],
            "--times",
            a[1],
            "--out",
            a[2],
            "--format-in",
            "npy",
        ];
        a.map(String::from).to_vec()
    };
    ok(&run_cpu(&strs(&integrate(p(&tn), &want))));
    let npy = std::fs::read(&tn).unwrap();
    ok(&piped_in(&strs(&integrate("-", &got)), &npy, &tmp));
    assert_eq!(std::fs::read(&got).unwrap(), std::fs::read(&want).unwrap());
    assert_eq!(left(&tmp), Vec::<String>::new());
    // Epoch nanoseconds as int64 on standard input: what the CSV stamps give, every ns kept.
    let ns: Vec<u8> = stamps
        .iter()
        .flat_map(|s| s.parse::<i64>().unwrap().to_le_bytes())
        .collect();
    let ti = d.join("t-ns.npy");
    crate::write_npy(&ti, "<i8", "(300,)", &ns);
    let with_ns = |times: &str, format: &str, out: &Path| -> Vec<String> {
        let mut a = integrate(times, out);
        *a.last_mut().unwrap() = format.into();
        a.extend(["--time-unit", "ns"].map(String::from));
        a
    };
    let want_ns = d.join("want-ns.csv");
    ok(&run_cpu(&strs(&with_ns(p(&tf), "csv", &want_ns))));
    ok(&piped_in(
        &strs(&with_ns("-", "npy", &got)),
        &std::fs::read(&ti).unwrap(),
        &tmp,
    ));
    assert_eq!(
        std::fs::read(&got).unwrap(),
        std::fs::read(&want_ns).unwrap()
    );
    assert_eq!(left(&tmp), Vec::<String>::new());
}

#[test]
fn rotate_reads_a_large_fortran_order_npy_from_standard_input_once() {
    // 300,000 quaternions (9.6 MB, over the 8 MiB of standard input kept for a second reading):
    // the header gives their count, so `rotate` needs no look at the rows and reads them once.
    let d = dir("spool-rotate");
    let n = 300_000usize;
    let q = |i: usize| {
        let f = i as f64;
        let r = [
            (f * 0.37).sin(),
            (f * 0.11).cos(),
            0.25,
            1.0 + (f * 0.03).sin(),
        ];
        let s = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        r.map(|x| x / s)
    };
    // Fortran order: every row's x, then every y, …
    let fortran: Vec<f64> = (0..4).flat_map(|c| (0..n).map(move |i| q(i)[c])).collect();
    let mut dict = format!("{{'descr': '<f8', 'fortran_order': True, 'shape': ({n}, 4), }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    npy.extend((dict.len() as u16).to_le_bytes());
    npy.extend(dict.as_bytes());
    npy.extend(crate::f64_bytes(&fortran));
    let qf = d.join("q.npy");
    std::fs::write(&qf, &npy).unwrap();
    let v: Vec<f64> = (0..3 * n).map(|k| (k % 7) as f64 - 3.0).collect();
    let vf = d.join("v.npy");
    crate::write_npy(&vf, "<f8", &format!("({n}, 3)"), &crate::f64_bytes(&v));
    let (want, got) = (d.join("want.npy"), d.join("got.npy"));
    let rotate = |quats: &str, out: &Path| -> Vec<String> {
        let a = [
            "rotate",
            "--quats",
            quats,
            "--vectors",
            p(&vf),
            "--out",
            p(out),
        ];
        [&a[..], &["--format-in", "npy"]]
            .concat()
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    ok(&run_cpu(&strs(&rotate(p(&qf), &want))));
    ok(&piped_in(&strs(&rotate("-", &got)), &npy, &d));
    assert_eq!(std::fs::read(&got).unwrap(), std::fs::read(&want).unwrap());
}

#[test]
fn every_input_of_every_command_reads_standard_input_as_its_file() {
    let d = dir("stdin-every");
    let (stamps, gyro, accel) = log(40);
    let quats: Vec<String> = (0..40)
        .map(|k| {
            let a = k as f64 * 0.05;
            format!(
                "{},{},{},{}",
                0.1 * a.sin(),
                0.2,
                (0.5 * a).sin(),
                (0.5 * a).cos()
            )
        })
        .collect();
    let files = [
        ("q.csv", table("qx,qy,qz,qw", &quats)),
        ("g.csv", table("gx,gy,gz", &gyro)),
        ("a.csv", table("ax,ay,az", &accel)),
        ("m.csv", table("mx,my,mz", &gyro)),
        ("t.csv", table("t", &stamps)),
    ];
    for (name, text) in &files {
        write(&d.join(name), text);
    }
    let f = |name: &str| p(&d.join(name)).to_string();
    let imu = |rest: &[&str]| -> Vec<String> {
        let mut a = vec!["imu", "--time-unit", "ns", "--times", "{t.csv}"];
        a.extend(rest);
        a.into_iter().map(String::from).collect()
    };
    let runs: Vec<(&str, Vec<String>)> = vec![
        (
            "q.csv",
            ["compose", "--left", "{q.csv}", "--right", "{q2}"]
                .map(String::from)
                .to_vec(),
        ),
        (
            "q.csv",
            ["compose", "--left", "{q2}", "--right", "{q.csv}"]
                .map(String::from)
                .to_vec(),
        ),
        (
            "q.csv",
            ["chain", "--quats", "{q.csv}"].map(String::from).to_vec(),
        ),
        (
            "q.csv",
            [
                "convert", "--from", "quat", "--to", "rotvec", "--input", "{q.csv}",
            ]
            .map(String::from)
            .to_vec(),
        ),
        (
            "g.csv",
            ["integrate", "--gyro", "{g.csv}", "--dt", "0.01"]
                .map(String::from)
                .to_vec(),
        ),
        (
            "m.csv",
            imu(&[
                "--gyro", "{g.csv}", "--accel", "{a.csv}", "--mag", "{m.csv}",
            ]),
        ),
        (
            "q.csv",
            imu(&[
                "--accel",
                "{a.csv}",
                "--quats",
                "{q.csv}",
                "--orientation",
                "given",
            ]),
        ),
    ];
    write(&d.join("q2.csv"), &files[0].1);
    for (piped, args) in runs {
        // The file run, then the same with `piped` on standard input.
        let (want, got) = (d.join("want.csv"), d.join("got.csv"));
        let fill = |stdin: bool, out: &Path| -> Vec<String> {
            let mut a: Vec<String> = args
                .iter()
                .map(
                    |a| match a.strip_prefix('{').and_then(|a| a.strip_suffix('}')) {
                        Some(name) if stdin && name == piped => "-".to_string(),
                        Some("q2") => f("q2.csv"),
                        Some(name) => f(name),
                        None => a.clone(),
                    },
                )
                .collect();
            a.extend(["--out", p(out), "--format-in", "csv"].map(String::from));
            a
        };
        ok(&run_cpu(&strs(&fill(false, &want))));
        let text = std::fs::read(d.join(piped)).unwrap();
        let o = piped_in(&strs(&fill(true, &got)), &text, &d);
        ok(&o);
        let want = std::fs::read_to_string(&want).unwrap();
        assert_eq!(
            std::fs::read_to_string(&got).unwrap(),
            want,
            "{args:?} with {piped} piped"
        );
        assert_eq!(want.lines().count(), 41, "{args:?}");
    }
}
