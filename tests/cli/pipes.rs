//! Pipes (`-` for standard input and output, `--format-in`/`--format-out`) and TUM trajectories.

use std::io::{Read, Write};
use std::path::Path;
use std::process::{Output, Stdio};

use crate::{bin, dir, err, ok, p, run_cpu, write};

/// Runs the command on the CPU engine with `input` on its standard input.
fn piped(args: &[&str], input: &[u8]) -> Output {
    let mut child = bin()
        .args(args)
        .args(["--backend", "cpu", "--quiet"])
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

/// `n` quaternions and `n` vectors as CSV, deterministic and not unit.
fn quats_and_vectors(d: &Path, n: usize) -> (String, String) {
    let mut q = String::from("qx,qy,qz,qw\n");
    let mut v = String::from("x,y,z\n");
    for i in 0..n {
        let f = i as f64;
        q.push_str(&format!(
            "{},{},{},{}\n",
            (f * 0.37).sin(),
            (f * 0.11).cos(),
            0.25 - f * 0.01,
            1.0 + f * 0.03
        ));
        v.push_str(&format!("{},{},{}\n", f, 1.0 - f * 0.5, (f * 0.7).sin()));
    }
    write(&d.join("q.csv"), &q);
    write(&d.join("v.csv"), &v);
    (q, v)
}

#[test]
fn rotate_reads_quaternions_from_stdin_and_writes_csv_to_stdout_as_with_files() {
    let d = dir("pipe-rotate");
    let (q, _) = quats_and_vectors(&d, 300);
    let (qf, vf, out) = (d.join("q.csv"), d.join("v.csv"), d.join("out.csv"));
    ok(&run_cpu(&[
        "rotate",
        "--quats",
        p(&qf),
        "--vectors",
        p(&vf),
        "--out",
        p(&out),
    ]));
    let want = std::fs::read(&out).unwrap();
    // Chunks of 7 rows: the rows cross many reads of the pipe.
    let got = piped(
        &[
            "rotate",
            "--quats",
            "-",
            "--vectors",
            p(&vf),
            "--out",
            "-",
            "--format-in",
            "csv",
            "--format-out",
            "csv",
            "--chunk-rows",
            "7",
        ],
        q.as_bytes(),
    );
    ok(&got);
    assert_eq!(
        String::from_utf8_lossy(&got.stdout),
        String::from_utf8_lossy(&want)
    );
    // The vectors from the pipe, one quaternion for all of them.
    write(&d.join("one.csv"), "qx,qy,qz,qw\n0,0,0.6,0.8\n");
    let one = d.join("one.csv");
    ok(&run_cpu(&[
        "rotate",
        "--quats",
        p(&one),
        "--vectors",
        p(&vf),
        "--out",
        p(&out),
    ]));
    let vectors = std::fs::read(&vf).unwrap();
    let got = piped(
        &[
            "rotate",
            "--quats",
            p(&one),
            "--vectors",
            "-",
            "--out",
            "-",
            "--format-in",
            "csv",
            "--format-out",
            "csv",
        ],
        &vectors,
    );
    ok(&got);
    assert_eq!(got.stdout, std::fs::read(&out).unwrap());
}

#[test]
fn npy_to_stdout_is_held_until_its_row_count_is_known() {
    let d = dir("pipe-npy");
    let (q, _) = quats_and_vectors(&d, 50);
    let (qf, vf, out) = (d.join("q.csv"), d.join("v.csv"), d.join("out.npy"));
    ok(&run_cpu(&[
        "rotate",
        "--quats",
        p(&qf),
        "--vectors",
        p(&vf),
        "--out",
        p(&out),
    ]));
    let file = std::fs::read(&out).unwrap();
    let got = piped(
        &[
            "rotate",
            "--quats",
            "-",
            "--vectors",
            p(&vf),
            "--out",
            "-",
            "--format-in",
            "csv",
            "--format-out",
            "npy",
        ],
        q.as_bytes(),
    );
    ok(&got);
    let header = String::from_utf8_lossy(&got.stdout[..128.min(got.stdout.len())]).into_owned();
    assert!(got.stdout.starts_with(b"\x93NUMPY"), "{header}");
    assert!(header.contains("'shape': (50, 3)"), "{header}");
    let data = 50 * 3 * 8;
    assert!(got.stdout.len() > data);
    assert_eq!(
        got.stdout[got.stdout.len() - data..],
        file[file.len() - data..]
    );
    // Read back from the pipe: the same array.
    let back = piped(
        &[
            "convert",
            "--from",
            "rotvec",
            "--to",
            "quat",
            "--input",
            "-",
            "--format-in",
            "npy",
            "--out",
            "-",
            "--format-out",
            "csv",
        ],
        &got.stdout,
    );
    ok(&back);
    let again = run_cpu(&[
        "convert",
        "--from",
        "rotvec",
        "--to",
        "quat",
        "--input",
        p(&out),
        "--out",
        p(&d.join("back.csv")),
    ]);
    ok(&again);
    assert_eq!(back.stdout, std::fs::read(d.join("back.csv")).unwrap());
}

#[test]
fn two_stdin_inputs_and_a_pipe_without_format_are_refused() {
    let d = dir("pipe-two");
    quats_and_vectors(&d, 3);
    let e = err(&piped(
        &[
            "rotate",
            "--quats",
            "-",
            "--vectors",
            "-",
            "--out",
            "-",
            "--format-in",
            "csv",
            "--format-out",
            "csv",
        ],
        b"qx,qy,qz,qw\n0,0,0,1\n",
    ));
    assert!(e.contains("standard input: given for 2 inputs"), "{e}");
    let vf = d.join("v.csv");
    let e = err(&piped(
        &[
            "rotate",
            "--quats",
            "-",
            "--vectors",
            p(&vf),
            "--out",
            p(&d.join("o.csv")),
        ],
        b"qx,qy,qz,qw\n0,0,0,1\n",
    ));
    assert!(e.contains("give --format-in"), "{e}");
    let e = err(&piped(
        &[
            "rotate",
            "--quats",
            p(&d.join("q.csv")),
            "--vectors",
            p(&vf),
            "--out",
            "-",
        ],
        b"",
    ));
    assert!(e.contains("give --format-out"), "{e}");
}

#[test]
fn a_failure_midway_through_a_pipe_exits_non_zero() {
    let d = dir("pipe-fail");
    write(&d.join("one.csv"), "qx,qy,qz,qw\n0,0,0.6,0.8\n");
    let mut v = String::from("x,y,z\n");
    for i in 0..2000 {
        v.push_str(&format!("{i},1,2\n"));
    }
    v.insert_str(v.find("\n1000,").unwrap() + 1, "1,oops,3\n");
    let got = piped(
        &[
            "rotate",
            "--quats",
            p(&d.join("one.csv")),
            "--vectors",
            "-",
            "--out",
            "-",
            "--format-in",
            "csv",
            "--format-out",
            "csv",
            "--chunk-rows",
            "100",
        ],
        v.as_bytes(),
    );
    let e = err(&got);
    assert!(
        e.contains("standard input: line 1002 (data row 1001), column y: \"oops\" is not a number"),
        "{e}"
    );
    // What was written before the failure is not the whole output: the rows after it never
    // come.
    assert!(String::from_utf8_lossy(&got.stdout).lines().count() < 2001);
}

#[test]
fn a_closed_stdout_exits_non_zero() {
    let d = dir("pipe-closed");
    let (q, _) = quats_and_vectors(&d, 20_000);
    let mut child = bin()
        .args([
            "rotate",
            "--quats",
            "-",
            "--vectors",
            p(&d.join("v.csv")),
            "--out",
            "-",
            "--format-in",
            "csv",
            "--format-out",
            "csv",
            "--backend",
            "cpu",
            "--quiet",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before reading anything: the output (over a megabyte) cannot fit
    // in the pipe, so a write fails.
    drop(child.stdout.take());
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(q.as_bytes());
    });
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let status = child.wait().unwrap();
    writer.join().unwrap();
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("standard output: cannot write"), "{stderr}");
}

#[test]
fn integrate_writes_a_tum_trajectory_that_reads_back() {
    let d = dir("pipe-tum");
    let mut g = String::from("gx,gy,gz\n");
    for i in 0..40 {
        g.push_str(&format!("{},{},{}\n", 0.1 * i as f64, -0.2, 0.3));
    }
    write(&d.join("g.csv"), &g);
    let (gf, tum, csv) = (d.join("g.csv"), d.join("traj.tum"), d.join("traj.csv"));
    let common = ["integrate", "--gyro", p(&gf), "--dt", "0.25"];
    ok(&run_cpu(&[&common[..], &["--out", p(&tum)]].concat()));
    ok(&run_cpu(&[&common[..], &["--out", p(&csv)]].concat()));
    let text = std::fs::read_to_string(&tum).unwrap();
    let quats = crate::csv(&csv);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 40);
    for (k, (row, q)) in rows.iter().zip(&quats).enumerate() {
        assert_eq!(row.len(), 8, "{text}");
        assert_eq!(row[0], 0.25 + k as f64 * 0.25, "t of row {k}");
        assert_eq!(row[1..4], [0.0, 0.0, 0.0]);
        assert_eq!(row[4..], q[..], "row {k}");
    }
    // Read back as quaternions: the same rotations as from the CSV, by file and through a pipe
    // with comment lines and blank lines in it.
    write(
        &d.join("v.csv"),
        &format!("x,y,z\n{}", "1,2,3\n".repeat(40)),
    );
    let vf = d.join("v.csv");
    let from = |q: &Path, out: &str| {
        ok(&run_cpu(&[
            "rotate",
            "--quats",
            p(q),
            "--vectors",
            p(&vf),
            "--out",
            p(&d.join(out)),
        ]));
        std::fs::read(d.join(out)).unwrap()
    };
    let want = from(&csv, "a.csv");
    assert_eq!(from(&tum, "b.csv"), want);
    let commented = format!(
        "# timestamp tx ty tz qx qy qz qw\n\n{}",
        text.replace('\n', "\n# a note\n")
    );
    let got = piped(
        &[
            "rotate",
            "--quats",
            "-",
            "--vectors",
            p(&vf),
            "--out",
            "-",
            "--format-in",
            "tum",
            "--format-out",
            "csv",
        ],
        commented.as_bytes(),
    );
    ok(&got);
    assert_eq!(got.stdout, want);
    // Through standard output, and under a name without a known extension.
    let got = piped(
        &[&common[..], &["--out", "-", "--format-out", "tum"]].concat(),
        b"",
    );
    ok(&got);
    assert_eq!(String::from_utf8_lossy(&got.stdout), text);
    ok(&run_cpu(
        &[
            &common[..],
            &["--out", p(&d.join("t.txt")), "--format-out", "tum"],
        ]
        .concat(),
    ));
    assert_eq!(std::fs::read_to_string(d.join("t.txt")).unwrap(), text);
}

#[test]
fn bad_tum_lines_are_named_and_tum_without_times_is_refused() {
    let d = dir("pipe-tum-bad");
    write(&d.join("v.csv"), "x,y,z\n1,2,3\n1,2,3\n");
    let vf = d.join("v.csv");
    let cases = [
        (
            "# t x y z qx qy qz qw\n0 0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n",
            "line 3 (data row 2): 7 fields, but a TUM row has 8",
        ),
        (
            "0 0 0 0 0 0 0 1\n\n1 0 0 0 0 0 x 1\n",
            "line 3 (data row 2), column qz: \"x\" is not a number",
        ),
        (
            "0 0 0 0 0 0 0 1\n1 0 0 nan? 0 0 0 1\n",
            "line 2 (data row 2), column tz: \"nan?\" is not a number",
        ),
    ];
    for (text, want) in cases {
        write(&d.join("bad.tum"), text);
        let e = err(&run_cpu(&[
            "rotate",
            "--quats",
            p(&d.join("bad.tum")),
            "--vectors",
            p(&vf),
            "--out",
            p(&d.join("o.csv")),
        ]));
        assert!(e.contains(&format!("bad.tum: {want}")), "{e}");
        assert!(!d.join("o.csv").exists());
    }
    // Rows without times (compose has none) are not written as TUM.
    write(&d.join("q.csv"), "qx,qy,qz,qw\n0,0,0,1\n");
    let qf = d.join("q.csv");
    let e = err(&run_cpu(&[
        "compose",
        "--left",
        p(&qf),
        "--right",
        p(&qf),
        "--out",
        p(&d.join("o.tum")),
    ]));
    assert!(
        e.contains("o.tum: a TUM trajectory's rows need a time"),
        "{e}"
    );
    // A TUM file holds no gyroscope rates.
    write(&d.join("t.tum"), "0 0 0 0 0 0 0 1\n");
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&d.join("t.tum")),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(
        e.contains("t.tum: a TUM trajectory holds the columns"),
        "{e}"
    );
}
