//! Bad input and bad options: named by file, line and column, nothing written, inputs never
//! overwritten, and the invalid-row policy.

use std::path::Path;

use crate::{
    csv, dir, err, f64_bytes, fixture, max_diff, ok, only, p, run, run_cpu, write, write_npy,
};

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
fn inputs_of_different_lengths_are_named_with_both_counts() {
    let d = dir("lengths");
    // Streaming CSV: found in the chunk where one ends, counted to the end.
    let l = d.join("l.csv");
    let r = d.join("r.csv");
    std::fs::write(&l, format!("x,y,z,w\n{}", "0,0,0,1\n".repeat(10))).unwrap();
    std::fs::write(&r, format!("x,y,z,w\n{}", "0,0,0,1\n".repeat(13))).unwrap();
    let e = err(&run_cpu(&[
        "compose",
        "--left",
        p(&l),
        "--right",
        p(&r),
        "--out",
        p(&d.join("o.csv")),
        "--chunk-rows",
        "4",
    ]));
    assert!(
        e.contains("l.csv has 10 rows but") && e.contains("r.csv has 13 rows"),
        "{e}"
    );
    // NPY: refused before any work.
    let e = err(&run_cpu(&[
        "rotate",
        "--quats",
        p(&fixture("quats_f64.npy")),
        "--vectors",
        p(&fixture("matrices_f64.npy")),
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("does not fit vectors"), "{e}");
    let v2 = d.join("v2.npy");
    write_npy(&v2, "<f8", "(2, 3)", &f64_bytes(&[0.0; 6]));
    let e = err(&run_cpu(&[
        "rotate",
        "--quats",
        p(&fixture("quats_f64.npy")),
        "--vectors",
        p(&v2),
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(
        e.contains("quats_f64.npy has 5 rows but") && e.contains("v2.npy has 2"),
        "{e}"
    );
    only(&d, &["l.csv", "r.csv", "v2.npy"]);
}

#[test]
fn options_and_destinations_are_checked() {
    let d = dir("options");
    let g = d.join("g.csv");
    std::fs::write(&g, "gx,gy,gz\n0,0,1\n0,0,1\n").unwrap();
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0",
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("invalid dt: 0"), "{e}");
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt=-0.1",
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("invalid dt: -0.1"), "{e}");
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "NaN",
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("invalid dt"), "{e}");
    for bad in ["1,2,3", "a,b,c,d", "0,0,0,0", "1,0,0,inf"] {
        let e = err(&run_cpu(&[
            "integrate",
            "--gyro",
            p(&g),
            "--dt",
            "0.1",
            &format!("--initial={bad}"),
            "--out",
            p(&d.join("o.csv")),
        ]));
        assert!(e.contains("--initial"), "{bad}: {e}");
    }
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("nowhere/o.csv")),
    ]));
    assert!(
        e.contains("the output folder") && e.contains("does not exist"),
        "{e}"
    );
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("o.txt")),
    ]));
    assert!(e.contains("o.txt: unknown format"), "{e}");
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("o.csv")),
        "--on-invalid",
        "skip",
    ]));
    assert!(e.contains("does not apply to integrate"), "{e}");
    let e = err(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("o.csv")),
        "--shape",
        "x",
    ]));
    assert!(e.contains("--shape"), "{e}");
    only(&d, &["g.csv"]);
}

#[test]
fn invalid_rows_follow_the_policy() {
    let d = dir("policy");
    let q = d.join("q.csv");
    let v = d.join("v.csv");
    std::fs::write(
        &q,
        "qx,qy,qz,qw\n0,0,0,1\n0,0,0,0\n0,0,1,0\nnan,0,0,1\n0,0,0,1\n",
    )
    .unwrap();
    std::fs::write(&v, "x,y,z\n1,2,3\n1,2,3\n1,2,3\n1,2,3\n4,inf,6\n").unwrap();
    let args = |out: &Path, policy: &str| {
        run_cpu(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(out),
            "--on-invalid",
            policy,
            "--chunk-rows",
            "2",
        ])
    };
    let e = err(&args(&d.join("e.csv"), "error"));
    assert!(
        e.contains("q.csv: line 3 (data row 2): quats has zero norm"),
        "{e}"
    );
    let o = args(&d.join("s.csv"), "skip");
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("3 of 5 rows were invalid"));
    assert_eq!(
        csv(&d.join("s.csv")),
        vec![vec![1.0, 2.0, 3.0], vec![-1.0, -2.0, 3.0]]
    );
    ok(&args(&d.join("n.csv"), "nan"));
    let text = std::fs::read_to_string(d.join("n.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(
        rows,
        [
            "1.0,2.0,3.0",
            "NaN,NaN,NaN",
            "-1.0,-2.0,3.0",
            "NaN,NaN,NaN",
            "NaN,NaN,NaN"
        ]
    );
    // A singular matrix is caught by the engine itself, and stood in for the same way.
    let m = d.join("m.csv");
    std::fs::write(
        &m,
        "m00,m01,m02,m10,m11,m12,m20,m21,m22\n1,0,0,0,1,0,0,0,1\n0,0,0,0,0,0,0,0,0\n0,-1,0,1,0,0,0,0,1\n",
    )
    .unwrap();
    let o = run_cpu(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "quat",
        "--input",
        p(&m),
        "--out",
        p(&d.join("mq.csv")),
        "--on-invalid",
        "skip",
    ]);
    ok(&o);
    let rows = csv(&d.join("mq.csv"));
    assert_eq!(rows.len(), 2);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(max_diff(&rows[1], &[0.0, 0.0, h, h]) < 1e-12, "{rows:?}");
}
