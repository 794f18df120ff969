//! CSV columns by name: any order, any case, aliases, extra columns ignored, `--columns`; and what
//! is refused rather than read wrongly: a missing column, no header, `--scalar-first` against a
//! header, a blank line, an unknown `--columns` key.

use std::path::{Path, PathBuf};

use crate::{close, dir, err, ok, p, run_cpu, table, write};

const H: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// 90° about z, as `w,x,y,z`.
const WXYZ: &str = "w,x,y,z\n0.7071067811865476,0,0,0.7071067811865476\n";

/// Rotates `vectors` by `quats` (with `extra` options) and returns the output rows.
fn rotate(d: &Path, quats: &Path, vectors: &Path, extra: &[&str]) -> Vec<Vec<f64>> {
    let out = d.join("out.csv");
    let mut args = vec![
        "rotate",
        "--quats",
        p(quats),
        "--vectors",
        p(vectors),
        "--out",
        p(&out),
    ];
    args.extend(extra);
    ok(&run_cpu(&args));
    table(&out).1
}

/// The error of rotating `vectors` by `quats` (with `extra` options); nothing is written.
fn refused(d: &Path, quats: &Path, vectors: &Path, extra: &[&str]) -> String {
    let out = d.join("refused.csv");
    let mut args = vec![
        "rotate",
        "--quats",
        p(quats),
        "--vectors",
        p(vectors),
        "--out",
        p(&out),
    ];
    args.extend(extra);
    let e = err(&run_cpu(&args));
    assert!(!out.exists(), "nothing written");
    e
}

fn files(d: &Path, quats: &str, vectors: &str) -> (PathBuf, PathBuf) {
    (
        write(&d.join("q.csv"), quats),
        write(&d.join("v.csv"), vectors),
    )
}

#[test]
fn a_scalar_first_header_gives_the_order() {
    let d = dir("cols-wxyz");
    let (q, v) = files(&d, WXYZ, "x,y,z\n1,0,0\n");
    close(&rotate(&d, &q, &v, &[])[0], &[0.0, 1.0, 0.0], 1e-15);
    // The flag agrees with the header: the same answer.
    close(
        &rotate(&d, &q, &v, &["--scalar-first"])[0],
        &[0.0, 1.0, 0.0],
        1e-15,
    );
    // 90° about x, but the header says it all: the order of the file is the header's.
    let q2 = write(
        &d.join("q2.csv"),
        "qw,qx,qy,qz\n0.7071067811865476,0.7071067811865476,0,0\n",
    );
    close(&rotate(&d, &q2, &v, &[])[0], &[1.0, 0.0, 0.0], 1e-15);
    let v2 = write(&d.join("v2.csv"), "x,y,z\n0,1,0\n");
    close(&rotate(&d, &q2, &v2, &[])[0], &[0.0, 0.0, 1.0], 1e-15);
}

#[test]
fn columns_in_another_order_in_upper_case_with_an_index_and_text_are_read_by_name() {
    let d = dir("cols-order");
    // pandas' to_csv(): an unnamed index column first; a text column the command does not need.
    let (q, v) = files(
        &d,
        ",label,QZ,Qw,QY,qx\n0,turn,0.7071067811865476,0.7071067811865476,0,0\n1,\"a, b\",0,1,0,0\n",
        "Unnamed: 0,Z,note,Y,X\n0,0,first,0,1\n1,3,second,2,1\n",
    );
    let rows = rotate(&d, &q, &v, &[]);
    assert_eq!(rows.len(), 2);
    close(&rows[0], &[0.0, 1.0, 0.0], 1e-15);
    close(&rows[1], &[1.0, 2.0, 3.0], 1e-15);
}

#[test]
fn a_missing_column_is_refused_naming_those_expected_and_found() {
    let d = dir("cols-missing");
    let (q, v) = files(&d, "qx,qy,qw,label\n0,0,1,a\n", "x,y,z\n1,0,0\n");
    let e = refused(&d, &q, &v, &[]);
    assert!(e.contains("q.csv: no column qz"), "{e}");
    assert!(e.contains("qx,qy,qz,qw (or x,y,z,w)"), "{e}");
    assert!(e.contains("the header has qx,qy,qw,label"), "{e}");
    // Four unknown names are not read as quaternions by position: the order would be a guess.
    let q = write(&d.join("q4.csv"), "a,b,c,d\n0,0,0,1\n");
    let e = refused(&d, &q, &v, &[]);
    assert!(e.contains("no column qx, qy, qz, qw"), "{e}");
}

#[test]
fn a_headerless_csv_is_refused_and_read_with_no_header() {
    let d = dir("cols-headerless");
    let (q, v) = files(
        &d,
        "0,0,0.7071067811865476,0.7071067811865476\n",
        "1,0,0\n2,0,0\n",
    );
    let e = refused(&d, &q, &v, &[]);
    assert!(
        e.contains("q.csv: the first line (0,0,0.7071067811865476,0.7071067811865476) is numbers"),
        "{e}"
    );
    assert!(e.contains("add a header such as `qx,qy,qz,qw`"), "{e}");
    assert!(e.contains("--no-header"), "{e}");
    // By position: no row lost, x, y, z, w unless --scalar-first.
    let rows = rotate(&d, &q, &v, &["--no-header"]);
    assert_eq!(rows.len(), 2, "the first row is a row");
    close(&rows[0], &[0.0, 1.0, 0.0], 1e-15);
    close(&rows[1], &[0.0, 2.0, 0.0], 1e-15);
    let q = write(
        &d.join("qw.csv"),
        "0.7071067811865476,0,0,0.7071067811865476\n",
    );
    let rows = rotate(&d, &q, &v, &["--no-header", "--scalar-first"]);
    close(&rows[1], &[0.0, 2.0, 0.0], 1e-15);
    // Errors count the lines of a file without a header from 1.
    let bad = write(&d.join("bad.csv"), "1,0,0\n1,x,0\n");
    let e = refused(&d, &q, &bad, &["--no-header", "--scalar-first"]);
    assert!(
        e.contains("bad.csv: line 2 (data row 2), column 2: \"x\" is not a number"),
        "{e}"
    );
}

#[test]
fn scalar_first_against_a_header_is_refused() {
    let d = dir("cols-against");
    let (q, v) = files(
        &d,
        "qx,qy,qz,qw\n0,0,0.7071067811865476,0.7071067811865476\n",
        "x,y,z\n1,0,0\n",
    );
    let e = refused(&d, &q, &v, &["--scalar-first"]);
    assert!(
        e.contains("q.csv: the header puts w after x (qx,qy,qz,qw)"),
        "{e}"
    );
    assert!(e.contains("drop --scalar-first"), "{e}");
}

#[test]
fn semicolons_and_tabs_are_delimiters() {
    let d = dir("cols-delimiters");
    let (q, v) = files(
        &d,
        "w;x;y;z\n0,7071067811865476;0;0;0,7071067811865476\n",
        "x\ty\tz\n1\t0\t0\n",
    );
    // A decimal comma is not a number: refused, naming the place.
    let e = refused(&d, &q, &v, &[]);
    assert!(
        e.contains("q.csv: line 2 (data row 1), column z: \"0,7071067811865476\" is not a number"),
        "{e}"
    );
    let q = write(
        &d.join("q.csv"),
        "w;x;y;z\n0.7071067811865476;0;0;0.7071067811865476\n",
    );
    close(&rotate(&d, &q, &v, &[])[0], &[0.0, 1.0, 0.0], 1e-15);
    // --delimiter overrides the guess: a header of one name is then no quaternion header.
    let e = refused(&d, &q, &v, &["--delimiter", ","]);
    assert!(e.contains("q.csv: no column"), "{e}");
    // It is one for every input: the tab-separated vectors then have one column.
    let e = refused(&d, &q, &v, &["--delimiter", ";"]);
    assert!(e.contains("v.csv: the header has 1 columns"), "{e}");
    let v = write(&d.join("v.csv"), "x;y;z\n1;0;0\n");
    close(
        &rotate(&d, &q, &v, &["--delimiter", ";"])[0],
        &[0.0, 1.0, 0.0],
        1e-15,
    );
}

#[test]
fn a_blank_line_between_rows_is_refused_naming_it() {
    let d = dir("cols-blank");
    let (q, v) = files(&d, WXYZ, "x,y,z\n1,0,0\n\n2,0,0\n");
    let e = refused(&d, &q, &v, &[]);
    assert!(
        e.contains("v.csv: line 3: a blank line between rows"),
        "{e}"
    );
    // Blank lines after the last row hold no row.
    let v = write(&d.join("v.csv"), "x,y,z\n1,0,0\n2,0,0\n\n");
    assert_eq!(rotate(&d, &q, &v, &[]).len(), 2);
}

#[test]
fn columns_maps_names_for_every_input_or_one_and_refuses_unknown_keys() {
    let d = dir("cols-map");
    let (q, v) = files(
        &d,
        "A,B,C,D\n0,0,0.7071067811865476,0.7071067811865476\n",
        "A,B,C\n1,0,0\n",
    );
    // Without a prefix, a key maps that name in every input that has it: here x of both.
    let map = "--columns=qx=A,qy=B,qz=C,qw=D,y=B,z=C,x=A";
    close(&rotate(&d, &q, &v, &[map])[0], &[0.0, 1.0, 0.0], 1e-15);
    // With one, only in that input: vectors' x is column A, the quaternion's w stays D.
    let q2 = write(
        &d.join("q2.csv"),
        "X,Y,Z,W\n0,0,0.7071067811865476,0.7071067811865476\n",
    );
    let v2 = write(&d.join("v2.csv"), "W,X,Y\n0,1,0\n");
    let map = "--columns=vectors.x=X,vectors.y=Y,vectors.z=W";
    close(&rotate(&d, &q2, &v2, &[map])[0], &[0.0, 1.0, 0.0], 1e-15);
    for bad in [
        "--columns=q=A",
        "--columns=vectors.qw=A",
        "--columns=points.x=A",
    ] {
        let e = refused(&d, &q, &v, &[bad]);
        assert!(e.contains("--columns: unknown key"), "{bad}: {e}");
        assert!(
            e.contains("qx,qy,qz,qw (--quats; also as quats.NAME)"),
            "{e}"
        );
        assert!(e.contains("x,y,z (--vectors; also as vectors.NAME)"), "{e}");
    }
    // A mapped name that is not in the header is named as such.
    let e = refused(&d, &q, &v, &["--columns=qx=A,qy=B,qz=C,qw=E,x=A,y=B,z=C"]);
    assert!(e.contains("no column E (for qw)"), "{e}");
}

#[test]
fn euler_columns_match_the_case_of_the_sequence() {
    let d = dir("cols-euler");
    let q = d.join("q.csv");
    let convert = |input: &Path, seq: &str| {
        run_cpu(&[
            "convert",
            "--from",
            seq,
            "--to",
            "quat",
            "--degrees",
            "--input",
            p(input),
            "--out",
            p(&q),
        ])
    };
    // Named in another order: angle3_X first. 90° about Z (intrinsic ZYX: yaw first).
    let e = write(&d.join("e.csv"), "angle3_X,angle1_Z,angle2_Y\n0,90,0\n");
    ok(&convert(&e, "euler:ZYX"));
    close(&table(&q).1[0], &[0.0, 0.0, H, H], 1e-15);
    // The same names in lower case are another sequence's: refused, never read by position.
    let lower = write(&d.join("lower.csv"), "angle1_z,angle2_y,angle3_x\n90,0,0\n");
    let msg = err(&convert(&lower, "euler:ZYX"));
    assert!(
        msg.contains("no column angle1_Z, angle2_Y, angle3_X"),
        "{msg}"
    );
    assert!(msg.contains("names match in case"), "{msg}");
    // What convert writes reads back.
    let back = d.join("back.csv");
    ok(&run_cpu(&[
        "convert",
        "--from",
        "quat",
        "--to",
        "euler:zyx",
        "--input",
        p(&q),
        "--out",
        p(&back),
    ]));
    assert_eq!(table(&back).0, "angle1_z,angle2_y,angle3_x");
    ok(&run_cpu(&[
        "convert",
        "--from",
        "euler:zyx",
        "--to",
        "quat",
        "--input",
        p(&back),
        "--out",
        p(&q),
    ]));
    close(&table(&q).1[0], &[0.0, 0.0, H, H], 1e-15);
}

#[test]
fn what_convert_writes_is_read_back_by_name() {
    let d = dir("cols-forms");
    let q = write(&d.join("q.csv"), "qw,qx,qy,qz\n0.5,0.5,0.5,-0.5\n");
    let mut from = q.clone();
    for (i, form) in ["matrix", "rotvec", "axis-angle", "quat"]
        .iter()
        .enumerate()
    {
        let out = d.join(format!("f{i}.csv"));
        ok(&run_cpu(&[
            "convert",
            "--from",
            if i == 0 {
                "quat"
            } else {
                ["matrix", "rotvec", "axis-angle"][i - 1]
            },
            "--to",
            form,
            "--input",
            p(&from),
            "--out",
            p(&out),
        ]));
        from = out;
    }
    close(&table(&from).1[0], &[0.5, 0.5, -0.5, 0.5], 1e-15);
}

#[test]
fn compose_maps_each_input_by_its_option_name() {
    let d = dir("cols-compose");
    // Both files name w "s", the left one its z "k".
    let l = write(
        &d.join("l.csv"),
        "s,i,j,k\n0.7071067811865476,0,0,0.7071067811865476\n",
    );
    let r = write(
        &d.join("r.csv"),
        "qx,qy,qz,s\n0,0,0.7071067811865476,0.7071067811865476\n",
    );
    let out = d.join("lr.csv");
    let args = |cols: &str| {
        run_cpu(&[
            "compose",
            "--left",
            p(&l),
            "--right",
            p(&r),
            "--out",
            p(&out),
            "--columns",
            cols,
        ])
    };
    ok(&args("qw=s,left.qx=i,left.qy=j,left.qz=k"));
    // 90° then 90° about z: 180° about z.
    close(&table(&out).1[0], &[0.0, 0.0, 1.0, 0.0], 1e-15);
    let e = err(&args("qw=s,left.qx=i,left.qy=j,left.qz=k,right.angle=s"));
    assert!(e.contains("--columns: unknown key \"right.angle\""), "{e}");
    assert!(e.contains("(--left; also as left.NAME)"), "{e}");
}

#[test]
fn integrate_and_imu_read_sensor_columns_by_name() {
    let d = dir("cols-sensors");
    // Rates named x, y, z (an alias), in another order, with a time column it does not need.
    let g = write(&d.join("g.csv"), "t,Z,Y,X\n0,1.5707963267948966,0,0\n");
    let out = d.join("q.csv");
    ok(&run_cpu(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "1",
        "--out",
        p(&out),
    ]));
    close(&table(&out).1[0], &[0.0, 0.0, H, H], 1e-12);
    // A log whose names differ in case; separate files with gyroscope names in another order.
    let log = write(
        &d.join("log.csv"),
        "T,GX,GY,GZ,AX,AY,AZ\n0,0,0,0,0,0,9.80665\n0.5,0,0,0,0,0,9.80665\n",
    );
    ok(&run_cpu(&[
        "imu",
        "--input",
        p(&log),
        "--out",
        p(&d.join("t1.csv")),
    ]));
    assert!(
        (table(&d.join("t1.csv")).1[1][0] - 0.5).abs() < 1e-12,
        "t read"
    );
    let a = write(&d.join("a.csv"), "az,ay,ax\n9.80665,0,0\n9.80665,0,0\n");
    let q = write(
        &d.join("o.csv"),
        &format!(
            "w,x,y,z\n{}",
            "0.7071067811865476,0,0,0.7071067811865476\n".repeat(2)
        ),
    );
    let track = d.join("t2.csv");
    ok(&run_cpu(&[
        "imu",
        "--accel",
        p(&a),
        "--quats",
        p(&q),
        "--orientation",
        "given",
        "--dt",
        "0.5",
        "--out",
        p(&track),
    ]));
    // The orientation read w first, written x, y, z, w; gravity removed on z.
    let rows = table(&track).1;
    close(&rows[0][1..5], &[0.0, 0.0, H, H], 1e-12);
    close(&rows[0][5..8], &[0.0, 0.0, 0.0], 1e-12);
    let e = err(&run_cpu(&[
        "imu",
        "--accel",
        p(&a),
        "--quats",
        p(&q),
        "--orientation",
        "given",
        "--dt",
        "0.5",
        "--out",
        p(&track),
        "--columns",
        "accel.qw=w",
    ]));
    assert!(e.contains("--columns: unknown key \"accel.qw\""), "{e}");
}
