//! Bad input and bad options: named by file, line and column, nothing written, inputs never
//! overwritten, and the invalid-row policy.

use std::path::Path;

use crate::{
    Refused, check_refused, csv, dir, err, f64_bytes, fixture, max_diff, ok, only, p, run, run_cpu,
    write, write_npy,
};

const GOOD_QUATS: &str = "qx,qy,qz,qw\n0,0,0,1\n0,0,0,1\n";
const ROTATE: &[&str] = &[
    "rotate",
    "--quats",
    "{d}/q.csv",
    "--vectors",
    "{d}/v.csv",
    "--out",
    "{d}/out.csv",
];

const BAD_INPUT: &[Refused] = &[
    Refused {
        name: "a cell that is not a number",
        files: &[("q.csv", GOOD_QUATS), ("v.csv", "x,y,z\n1,2,3\n1,abc,3\n")],
        args: ROTATE,
        want: &["v.csv: line 3 (data row 2), column y: \"abc\" is not a number"],
    },
    Refused {
        name: "a zero quaternion",
        files: &[
            ("q.csv", "qx,qy,qz,qw\n0,0,0,1\n0,0,0,0\n"),
            ("v.csv", "x,y,z\n1,2,3\n4,5,6\n"),
        ],
        args: ROTATE,
        want: &["q.csv: line 3 (data row 2): quats has zero norm"],
    },
    Refused {
        name: "the wrong column count",
        files: &[("q.csv", GOOD_QUATS), ("v.csv", "a,b\n1,2\n")],
        args: ROTATE,
        want: &["v.csv: the header has 2 columns (a,b), but vectors need 3"],
    },
    Refused {
        name: "a ragged row",
        files: &[("q.csv", GOOD_QUATS), ("v.csv", "x,y,z\n1,2,3\n1,2\n")],
        args: ROTATE,
        want: &["v.csv", "line 3"],
    },
    Refused {
        name: "an unknown Euler sequence",
        files: &[("v.csv", "x,y,z\n1,2,3\n")],
        args: &[
            "convert",
            "--from",
            "euler:ZZY",
            "--to",
            "quat",
            "--input",
            "{d}/v.csv",
            "--out",
            "{d}/out.csv",
        ],
        want: &["invalid Euler sequence \"ZZY\""],
    },
    Refused {
        name: "dt = 0",
        files: &[("v.csv", "x,y,z\n1,2,3\n")],
        args: &[
            "integrate",
            "--gyro",
            "{d}/v.csv",
            "--dt",
            "0",
            "--out",
            "{d}/out.csv",
        ],
        want: &["invalid dt"],
    },
];

#[test]
fn bad_input_names_file_line_and_column_and_writes_nothing() {
    check_refused("bad", BAD_INPUT, &[]);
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

const GYRO: &[(&str, &str)] = &[("g.csv", "gx,gy,gz\n0,0,1\n0,0,1\n")];

/// `integrate` with one bad option or destination each (run on the CPU engine).
const BAD_OPTIONS: &[Refused] = &[
    Refused {
        name: "dt = 0",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0",
            "--out",
            "{d}/out.csv",
        ],
        want: &["invalid dt: 0"],
    },
    Refused {
        name: "a negative dt",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt=-0.1",
            "--out",
            "{d}/out.csv",
        ],
        want: &["invalid dt: -0.1"],
    },
    Refused {
        name: "dt = NaN",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "NaN",
            "--out",
            "{d}/out.csv",
        ],
        want: &["invalid dt"],
    },
    Refused {
        name: "--initial with three numbers",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--initial=1,2,3",
            "--out",
            "{d}/out.csv",
        ],
        want: &["--initial"],
    },
    Refused {
        name: "--initial not numbers",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--initial=a,b,c,d",
            "--out",
            "{d}/out.csv",
        ],
        want: &["--initial"],
    },
    Refused {
        name: "--initial of zero norm",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--initial=0,0,0,0",
            "--out",
            "{d}/out.csv",
        ],
        want: &["--initial"],
    },
    Refused {
        name: "--initial not finite",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--initial=1,0,0,inf",
            "--out",
            "{d}/out.csv",
        ],
        want: &["--initial"],
    },
    Refused {
        name: "an output folder that does not exist",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--out",
            "{d}/nowhere/o.csv",
        ],
        want: &["the output folder", "does not exist"],
    },
    Refused {
        name: "an output of unknown format",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--out",
            "{d}/o.txt",
        ],
        want: &["o.txt: unknown format"],
    },
    Refused {
        name: "--on-invalid, which integrate does not take",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--out",
            "{d}/out.csv",
            "--on-invalid",
            "skip",
        ],
        want: &["does not apply to integrate"],
    },
    Refused {
        name: "a --shape that is not numbers",
        files: GYRO,
        args: &[
            "integrate",
            "--gyro",
            "{d}/g.csv",
            "--dt",
            "0.1",
            "--out",
            "{d}/out.csv",
            "--shape",
            "x",
        ],
        want: &["--shape"],
    },
];

#[test]
fn options_and_destinations_are_checked() {
    check_refused("options", BAD_OPTIONS, &["--backend", "cpu"]);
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

#[test]
fn a_bad_row_has_the_same_data_row_in_csv_npy_and_raw() {
    // Index 12 (data row 13) holds a NaN; the CSV also says its line (a header, then row 1).
    let d = dir("row-numbers");
    let mut v: Vec<f64> = (0..60).map(|k| k as f64 * 0.5).collect();
    v[12 * 3 + 1] = f64::NAN;
    let mut text = String::from("x,y,z\n");
    for r in v.chunks(3) {
        text.push_str(&format!("{},{},{}\n", r[0], r[1], r[2]));
    }
    write(&d.join("v.csv"), &text);
    write_npy(&d.join("v.npy"), "<f8", "(20, 3)", &f64_bytes(&v));
    std::fs::write(d.join("v.f64"), f64_bytes(&v)).unwrap();
    write(&d.join("q.csv"), "qx,qy,qz,qw\n0,0,0,1\n");
    let rotate = |vectors: &str| {
        err(&run_cpu(&[
            "rotate",
            "--quats",
            p(&d.join("q.csv")),
            "--vectors",
            p(&d.join(vectors)),
            "--out",
            p(&d.join("out.csv")),
            "--chunk-rows",
            "5",
        ]))
    };
    let e = rotate("v.csv");
    assert!(
        e.contains("v.csv: line 14 (data row 13): vectors is not finite"),
        "{e}"
    );
    for name in ["v.npy", "v.f64"] {
        let e = rotate(name);
        let want = format!("{name}: data row 13 (index 12): vectors is not finite");
        assert!(e.contains(&want), "{e}");
    }
    // Timestamps that stop increasing at index 12: the same data row from a CSV and an NPY.
    let mut t: Vec<f64> = (0..20).map(|k| k as f64 * 0.01).collect();
    t[12] = t[11];
    let mut text = String::from("t\n");
    for x in &t {
        text.push_str(&format!("{x}\n"));
    }
    write(&d.join("t.csv"), &text);
    write_npy(&d.join("t.npy"), "<f8", "(20, 1)", &f64_bytes(&t));
    let mut g = String::from("gx,gy,gz\n");
    for _ in 0..20 {
        g.push_str("0,0,1\n");
    }
    write(&d.join("g.csv"), &g);
    let integrate = |times: &str| {
        err(&run_cpu(&[
            "integrate",
            "--gyro",
            p(&d.join("g.csv")),
            "--times",
            p(&d.join(times)),
            "--out",
            p(&d.join("out.csv")),
        ]))
    };
    let e = integrate("t.csv");
    assert!(
        e.contains("t.csv: line 14 (data row 13), column t: t 0.11 s does not increase"),
        "{e}"
    );
    let e = integrate("t.npy");
    assert!(
        e.contains("t.npy: data row 13 (index 12), column 1 (index 0): t 0.11 s does not increase"),
        "{e}"
    );
}
